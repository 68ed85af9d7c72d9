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
// of a plane only one slab covers is collapsed on that slab. At high rates the overlay's Steiner
// points and the remaining contour vertices are then thinned along the contours (an error bound
// in the plane), which is the paper's contour thinning applied to the conforming level.
#pragma once

#include <cstddef>
#include <vector>

#include "tetlod/lod/slab_mesh.h"
#include "tetlod/lod/status.h"

namespace tetlod::lod {

struct PlaneCoarseningOptions {
  /// Stop once the slabs hold at most this many tets together.
  size_t target_tets = 0;
  /// Contour vertices are collapsed along their contour too (the paper's contour thinning, here
  /// on the conforming level) while the contour moves by at most this much in its plane (mm;
  /// a bound accumulated over the collapses). 0: contours are never touched, and the boundary
  /// geometry does not change.
  double contour_tolerance_mm = 0;
  /// Refuse the contour moves that could make the level's boundary pinch on a plane: a region
  /// one triangle wide collapsing to a ridge, or the regions of a shared plane coming to meet
  /// along an edge from opposite sides. Each slab stays valid either way; off, more moves are
  /// taken and the caller must check the assembled level (simplifyLayered does, and redoes the
  /// coarsening with this on when the check fails).
  bool keep_regions_apart = true;
};

struct PlaneCoarseningStats {
  size_t removed_shared = 0;  ///< vertices of shared planes collapsed on both slabs
  size_t removed_single = 0;  ///< vertices collapsed on the one slab covering them
  size_t removed_contour = 0; ///< of these, contour vertices collapsed along their contour
  size_t refused = 0;         ///< candidate collapses some slab refused
  size_t tets_before = 0;
  size_t tets_after = 0;
  double seconds = 0;
};

/// Collapses plane vertices of `slabs` (sorted bottom-up, conforming: conformSlabs succeeded)
/// until the slabs hold at most `options.target_tets` tets together or no collapse is accepted:
/// first the vertices inside the planes' regions, shortest in-plane edge first; when those are
/// exhausted, contour vertices along their contour, smallest contour error first, within
/// `options.contour_tolerance_mm`; then again, while either makes progress. A vertex of a shared
/// plane is collapsed on both slabs along the same edge; where it is on a contour of a slab it
/// must move along that contour. Vertices flagged in SlabMesh::vertex_flags never move.
/// Deterministic. Preconditions: as conformSlabs' postconditions; kInvalidArgument from the
/// collapse engine for a malformed slab, or for a negative or non-finite tolerance. After an
/// error other than a refused option the slabs are unspecified (the collapse engines hold each
/// slab's tets while they work).
Status coarsenLevelPlanes(std::vector<SlabMesh>& slabs, const PlaneCoarseningOptions& options,
                          PlaneCoarseningStats* stats = nullptr);

/// Sliver collapses on a conforming level: a vertex inside the kept planes' regions (off every
/// contour, not flagged) whose tets include one with a dihedral angle below `target_deg` is
/// collapsed into the plane neighbour whose collapse leaves the best smallest angle among the
/// renamed tets, when that is larger than the smallest angle of the vertex's tets before; on
/// both slabs of a shared plane at once, with the rules of coarsenLevelPlanes (so the boundary's
/// geometry does not change and the two sides stay identical). Worst star first, at most four
/// passes; a collapse that would leave fewer than `min_tets` tets (it removes the tets on its
/// edge) is not taken. With `contour_tolerance_mm` > 0, a contour vertex of a sliver may also be
/// collapsed along its contour, into a contour neighbour, with coarsenLevelPlanes' contour rules
/// (the contour moves by at most that much in its plane, the regions do not come to pinch). The
/// stats count the collapses (removed_shared, removed_single, removed_contour of them along a
/// contour, refused, tets_before, tets_after). Deterministic. kInvalidArgument for an angle
/// outside [0, 180], a negative or non-finite tolerance or a malformed slab (the slabs are then
/// unspecified, as with coarsenLevelPlanes).
Status collapsePlaneSlivers(std::vector<SlabMesh>& slabs, double target_deg, size_t min_tets = 0,
                            PlaneCoarseningStats* stats = nullptr,
                            double contour_tolerance_mm = 0);

}  // namespace tetlod::lod
