// Internal: repair of pinched vertices on a shared kept plane (the layered simplifier, after
// conformity).
//
// Two slabs meeting on a kept plane p each cover their own region of it (the lower slab's top
// cap, the upper slab's bottom cap). Where the regions differ near a vertex v of p on both sides
// (a notch in one region, taken by carving a stuck star, next to a notch in the other, from the
// input's sections), the level's boundary at v can be two cones meeting at the point: a
// non-manifold vertex, although each slab alone is valid.
//
// The repair fills one notch. A notch of slab S at v is a triangle (v, x, y) of the other
// slab's cap that S does not cover while S has both x and y. S's lateral boundary around v runs
// from its wall on edge v-x, over faces (v, p_i, p_i+1), to its wall on edge v-y; the polygon
// x, p_1 .. p_k, y is fanned from one of its corners and every fan triangle coned to v (k tets,
// k <= 3; at a pinched vertex where no such fill exists, k <= 5). The fill is kept only when
// every new tet is positive (exact orient3d), lies on the other side of every face of S it
// takes over, and the slab still passes the checker (self-intersections included); then the
// notch's plane triangle is shared by both slabs. The plane's triangles and every other slab
// stay as they are. One fill makes the boundary at v one disk when the two caps' fans at v
// overlap in one sector; where they overlap more widely, it takes fills at v or next to it in
// several rounds (repairPlanePinches).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "tetlod/lod/slab_mesh.h"

namespace tetlod::lod::detail {

struct PinchRepairStats {
  size_t pinched = 0;     ///< non-manifold boundary vertices found on shared planes
  size_t repaired = 0;    ///< of them, filled so that the level is manifold there
  size_t tets_added = 0;  ///< tets the fills added
  size_t notches_filled = 0;     ///< cap triangles given back by fillPlaneNotches
  size_t notch_tets = 0;         ///< tets those fills added
  double notch_area_mm2 = 0;     ///< (x, y) area of the triangles given back
  size_t notch_fills_undone = 0; ///< shared planes whose fills were undone (the level pinched)
};

/// Gives back to each slab the triangles of a shared plane that the other slab covers and this
/// one lost (a star carved next to a stuck intermediate vertex leaves a pit in the slab under
/// the other's cap): every such triangle whose three corners the slab still has is filled as a
/// notch (above), repeatedly while a fill succeeds. A plane's fills are made at once and the
/// two slabs checked once (only when that fails, fill by fill with a check after each). A plane
/// whose fills would add non-manifold edges or vertices or intersecting boundary faces to the
/// level around it (its two slabs and their neighbours) keeps its slabs as they were.
void fillPlaneNotches(std::vector<SlabMesh>& slabs, int32_t label, PinchRepairStats* stats);

/// Fills notches at the non-manifold boundary vertices of assembleLevel(slabs) that lie on a
/// plane shared by two consecutive slabs (at most `max_vertices` of them, first by index): one
/// notch per vertex and round, the level checked again after a round that filled (a vertex
/// where the two caps overlap in a wide fan needs a fill from each side), at most four rounds.
/// `slabs` are conforming (conformSlabs); they stay valid and conforming. Returns the number of
/// vertices repaired: those pinched at the start less those still pinched at the end.
size_t repairPlanePinches(std::vector<SlabMesh>& slabs, int32_t label, size_t max_vertices,
                          PinchRepairStats* stats);

}  // namespace tetlod::lod::detail
