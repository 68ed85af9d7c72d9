// The surface voxelizer: a closed triangle surface (a bone or organ model) becomes a voxel mask
// on slice planes, so that the voxel mesher turns it into a layered model too.
#pragma once

#include "tetlod/lod/label_volume.h"
#include "tetlod/lod/status.h"
#include "tetlod/lod/tet_mesh.h"

namespace tetlod::lod {

struct SurfaceVoxelizerOptions {
  /// Distance between slice planes along z (mm); voxel centres lie on planes z0 + k * spacing.
  double slice_spacing = 1.0;
  /// In-plane voxel size along x and y (mm).
  double voxel_size = 1.0;
};

/// Voxelizes the solid bounded by `surface`: a voxel is inside when its centre is, decided
/// exactly by the winding number of the surface around the centre (rays along +x through voxel
/// centres, crossings counted with exact predicates and a consistent tie-break, so vertices and
/// edges hit by a ray are neither missed nor counted twice). The grid covers the surface's
/// bounding box with one empty voxel of margin on every side.
/// kInvalidArgument for spacing <= 0 or a grid over 2^31 voxels; kNonFinite for NaN/Inf
/// coordinates; kOutOfRange for bad indices; kInvalidMesh when the surface is not closed
/// (some edge not used an even number of times) or encloses nothing.
StatusOr<VoxelMask> voxelizeSurface(const TriangleMesh& surface,
                                    const SurfaceVoxelizerOptions& options);

}  // namespace tetlod::lod
