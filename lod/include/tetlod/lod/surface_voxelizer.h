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
/// bounding box with one empty voxel of margin on every side: origin = bbox min - one step,
/// dims = ceil(extent / step) + 3 per axis, centre (i, j, k) at origin + (i*vs, j*vs, k*ss).
///
/// Rules, so that results are reproducible to the voxel:
/// - Inside means winding number != 0 (not parity): overlapping closed components form their
///   union, and a shell nested inside another counts as a cavity only when it faces inward
///   (winding 0 inside it); facing outward, its inside has winding 2 and stays solid.
/// - A centre exactly on the surface is decided as if moved to (x - delta, y + eps, z + eps^2),
///   delta >> eps > 0 infinitesimal: e.g. the box [0,4]^3 contains the centres (0,4] x [0,4) x
///   [0,4). (The crossing's x is computed in double, exact for faces of constant x.)
/// - Orientation need not be consistent: a component whose triangles disagree is re-oriented
///   to agree with the larger part of its area; consistently oriented components are kept as
///   given (inward-facing ones included).
/// - The surface must be closed as an index structure (vertices shared, as the STL reader
///   merges them); kInvalidMesh names the first edge (by vertex index) used an odd number of
///   times, or a component that cannot be oriented.
/// kInvalidArgument for spacing <= 0 or non-finite or a grid over 2^31 voxels; kNonFinite for
/// NaN/Inf coordinates; kOutOfRange for bad indices; kInvalidMesh when the surface is not closed
/// (some edge not used an even number of times) or encloses nothing (no voxel centre inside).
/// Cost: O(triangles * rows they span + voxels); about 0.5 s for 80 k triangles at 256^3.
StatusOr<VoxelMask> voxelizeSurface(const TriangleMesh& surface,
                                    const SurfaceVoxelizerOptions& options);

}  // namespace tetlod::lod
