// In-plane coarsening of a conforming level (the layered simplifier's last step before assembly).
//
// After plane conformity (plane_conformity.h) both slabs of a shared kept plane carry the same
// triangles there, and the insertions and overlay that made them agree left many small plane
// triangles. The paper's surface simplification (Hong, Yan, Shi 2000, section 3.2) removes
// vertices by collapsing them into a neighbour; here the same in-plane half-edge collapse is
// applied to the vertices inside the kept planes' regions (off every contour), so the boundary's
// geometry does not change. A vertex of a plane shared by two slabs is collapsed on both slabs at
// once, along the same edge, and only when both accept it (link condition, exact orientation,
// in-plane face orientation: tet_collapse.h), so the two sides stay identical; a vertex of a part
// of a plane only one slab covers is collapsed on that slab.
#pragma once

#include <cstddef>
#include <vector>

#include "tetlod/lod/slab_mesh.h"
#include "tetlod/lod/status.h"

namespace tetlod::lod {

struct PlaneCoarseningStats {
  size_t removed_shared = 0;  ///< vertices of shared planes collapsed on both slabs
  size_t removed_single = 0;  ///< vertices collapsed on the one slab covering them
  size_t refused = 0;         ///< candidate collapses some slab refused
  size_t tets_before = 0;
  size_t tets_after = 0;
  double seconds = 0;
};

/// Collapses plane vertices of `slabs` (sorted bottom-up, conforming: conformSlabs succeeded),
/// shortest in-plane edge first, until the slabs hold at most `target_tets` tets together or no
/// collapse is accepted. Vertices flagged in SlabMesh::vertex_flags and vertices on a slab's
/// lateral boundary (contours) are never moved. Deterministic. Preconditions: as conformSlabs'
/// postconditions; kInvalidArgument from the collapse engine for a malformed slab.
Status coarsenLevelPlanes(std::vector<SlabMesh>& slabs, size_t target_tets,
                          PlaneCoarseningStats* stats = nullptr);

}  // namespace tetlod::lod
