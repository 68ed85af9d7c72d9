// The voxel mesher: a segmented label volume becomes the paper's layered tetrahedral model.
// Each kept voxel is a hexahedron between two slice planes, split into 6 positive tets around
// its main diagonal (the same split everywhere, so neighbouring voxels agree on every face
// diagonal: Freudenthal/Kuhn subdivision). Before meshing, the voxel set is made
// "well-composed" (no two voxels touching only along an edge or at a corner, no pinched
// vertex) by filling critical 2x2x2 blocks, so that the boundary is a closed 2-manifold.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <vector>

#include "tetlod/lod/label_volume.h"
#include "tetlod/lod/status.h"
#include "tetlod/lod/tet_mesh.h"

namespace tetlod::lod {

/// Which voxels form the model: those whose value equals one of `labels`, or (when `threshold`
/// is set and labels is empty) those whose value is >= threshold.
struct VoxelSelection {
  std::vector<double> labels;
  std::optional<double> threshold;
};

/// Binary mask of the selected voxels. kInvalidArgument when the selection is empty or
/// ambiguous, or when no voxel is selected (the message lists the labels present).
StatusOr<VoxelMask> selectVoxels(const LabelVolume& volume, const VoxelSelection& selection);

/// Block-majority downsampling: output voxel (I, J, K) covers input voxels
/// [I*fx, (I+1)*fx) x ... (clipped at the volume's end) and is inside when strictly more than
/// half of the covered voxels are inside. Spacing is multiplied by the factors and the origin
/// moved to the centre of the first block. Factors must be >= 1.
StatusOr<VoxelMask> downsampleMajority(const VoxelMask& mask, std::array<int, 3> factors);

struct VoxelMesherOptions {
  /// Block-majority downsampling factors along x, y, z (1 = none).
  std::array<int, 3> downsample{1, 1, 1};
  /// Keep only the largest face-connected component (by voxel count; ties: lowest first voxel).
  bool largest_component = false;
  /// Fill enclosed cavities (background not face-connected to the outside). When false, each
  /// cavity becomes an inner boundary shell.
  bool fill_cavities = true;
  /// Fill critical 2x2x2 blocks until the voxel set is well-composed (needed for a manifold
  /// boundary; turn off only to study raw input).
  bool make_manifold = true;
};

/// What the preprocessing changed, for the report.
struct VoxelMeshStats {
  size_t input_voxels = 0;        ///< selected voxels before downsampling
  size_t downsampled_voxels = 0;  ///< after downsampling
  size_t critical_blocks_filled = 0;
  size_t manifold_voxels_added = 0;
  size_t components_found = 0;   ///< face-connected components after manifold repair
  size_t components_removed = 0;
  size_t component_voxels_removed = 0;
  size_t cavities_filled = 0;
  size_t cavity_voxels_added = 0;
  /// Enclosed cavities left open (fill_cavities false): each is one inner boundary shell.
  size_t cavities_kept = 0;
  size_t kept_voxels = 0;  ///< voxels meshed: tets == 6 * kept_voxels
  /// Slices (slabs between planes k and k+1) holding at least one kept voxel. When the kept
  /// slices are contiguous the mesh has layers + 1 distinct z planes.
  size_t layers = 0;
  std::array<double, 3> voxel_size{0, 0, 0};  ///< mm, after downsampling
  double preprocess_seconds = 0;  ///< wall time of downsampling and the repairs
  double meshing_seconds = 0;     ///< wall time of building the tet mesh from the final mask
  double meshing_cpu_seconds = 0; ///< process CPU time (std::clock) of the same step
};

struct VoxelMeshResult {
  TetMesh mesh;
  VoxelMeshStats stats;
  VoxelMask mask;  ///< the voxel set that was meshed (after all preprocessing)
};

/// Preprocesses `mask` as `options` say (downsample, manifold repair, component, cavities), then
/// meshes it. Vertices are the corners of kept voxels, at origin + (index - 0.5) * spacing mm,
/// numbered slice by slice (increasing z, then y, then x); tets voxel by voxel in the same order.
/// kInvalidArgument when nothing is left to mesh or a factor is < 1; kOutOfRange when the mesh
/// would exceed 2^32 - 1 vertices.
StatusOr<VoxelMeshResult> meshVoxels(const VoxelMask& mask, const VoxelMesherOptions& options);

/// meshVoxels for a mask the caller no longer needs: its storage becomes the working mask (no
/// copy of the grid), or is freed right after downsampling. `mask` is left empty or unspecified.
StatusOr<VoxelMeshResult> meshVoxels(VoxelMask&& mask, const VoxelMesherOptions& options);

/// selectVoxels + meshVoxels (the selected mask is handed over, not copied).
StatusOr<VoxelMeshResult> meshLabelVolume(const LabelVolume& volume,
                                          const VoxelSelection& selection,
                                          const VoxelMesherOptions& options);

}  // namespace tetlod::lod
