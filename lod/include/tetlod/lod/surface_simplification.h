// Surface simplification of a slab (Hong, Yan, Shi 2000, section 3.2 and Fig. 4-5): the vertices
// on the slab's intermediate planes Layer1 .. Layer(M-1) are removed one by one and each hole is
// re-triangulated, until every vertex lies on Layer0 or LayerM; sharp edges survive. Removing a
// vertex and re-triangulating its hole is a half-edge collapse (design/PAPER_NOTES.md); it is done
// on the slab's tets, not only on its surface, so the result is a valid tet mesh between the two
// kept planes whose lateral boundary is the paper's simplified surface of T0- and T1-triangles.
//
// The same collapse engine thins the contours on the kept planes (the vertices contour thinning
// dropped are collapsed along the contour) and, as the fallback when the hexahedral core and hole
// filling do not apply to a slab, coarsens the vertices inside the slab's plane regions.
//
// Guarantees beyond the paper: every collapse is accepted only if the link condition holds (the
// mesh stays a combinatorial 3-manifold with boundary), every changed tet is positively oriented
// (exact orient3d) and spans both planes of its layer, no boundary face appears on or vanishes
// from a kept plane except the ones a contour thinning collapse is meant to change, and no new
// boundary triangle intersects another boundary triangle (exact test), so the slab stays
// checkTetMesh-valid throughout.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "tetlod/lod/section_slab.h"
#include "tetlod/lod/slab_mesh.h"
#include "tetlod/lod/status.h"

namespace tetlod::lod {

/// Options of the slab surface simplification.
struct SurfaceSimplificationOptions {
  /// A boundary edge whose two boundary faces meet at a dihedral angle sharper than this
  /// (degrees; 180 = flat) is a sharp edge: a vertex on sharp edges may only collapse along one of
  /// them, and a sharp corner (three or more sharp edges) is removed last. 0 turns it off.
  double sharp_angle_deg = 60.0;
  /// When the collapses get stuck, the slab is started again from its input in another visiting
  /// order, up to this many orders in all (1 .. 4): nearest a kept plane first, the reverse,
  /// bottom up, top down.
  int visiting_orders = 4;
};

/// What the steps did to one slab (summed over slabs for the level report).
struct SurfaceSimplificationStats {
  size_t intermediate_vertices = 0;  ///< vertices off the kept planes at the start
  /// Of those, removed (by collapse, or with a carved star: see carved_removed).
  size_t intermediate_removed = 0;
  size_t sharp_edges = 0;            ///< sharp boundary edges at the start
  /// Connected parts of the slab that touch only one of its kept planes (the end of a lobe inside
  /// the slab): they cannot be layered between the two planes and were removed, with their tets.
  size_t dropped_parts = 0;
  size_t dropped_tets = 0;
  size_t contour_removed = 0;      ///< contour vertices removed by thinSlabContours
  size_t contour_kept = 0;         ///< contour vertices thinning dropped that could not be removed
  size_t interior_removed = 0;     ///< plane vertices removed by coarsenSlabInterior
  size_t rejected_link = 0;        ///< collapses refused by the link condition
  size_t rejected_orientation = 0; ///< refused: a tet would be flat or inverted
  size_t rejected_plane_face = 0;  ///< refused: a face on a kept plane would appear or vanish
  size_t rejected_intersection = 0;///< refused: the boundary would intersect itself
  /// Refused: a vertex between the kept planes would be left with all its neighbours on one
  /// kept plane (hanging from it, it could never be removed).
  size_t rejected_dead_end = 0;
  /// coarsenSlabInterior: refused, a tet would fall below the star's worst angle and 5 degrees.
  size_t rejected_quality = 0;
  // Fallbacks of removeIntermediateVertices, used only when no collapse of any vertex left is
  // valid (each keeps the slab valid; see removeIntermediateVertices).
  /// Flips: interior edges of stuck vertices removed by 2-3 and 3-2 flips (no geometry changes),
  /// and the stuck vertices whose collapse they made valid.
  size_t unblock_edges = 0;
  size_t unblocked = 0;
  /// Carving: stars of stuck boundary vertices whose tets were removed.
  size_t carved_stars = 0;
  size_t carved_tets = 0;     ///< tets removed by carving
  size_t carved_removed = 0;  ///< intermediate vertices that vanished with carved stars
  /// (x, y) area (mm^2) of the faces carving removed from the bottom / top plane region.
  double carved_bottom_area = 0, carved_top_area = 0;
  /// Filling: tets added in a concavity next to a stuck vertex (when no carve was valid).
  size_t filled_tets = 0;
  size_t rejected_carve = 0;  ///< carves refused (the star's removal would not stay valid)
  /// Slabs started again from the input in the reverse visiting order (fallbacks stuck).
  size_t retries = 0;
  /// When removeIntermediateVertices is stuck (kUnreachable): the intermediate plane holding the
  /// most vertices left (ties: the one nearest the middle), where the caller should split the
  /// slab, since that makes those vertices kept-plane vertices. 0 otherwise.
  size_t stuck_plane = 0;
  /// Every intermediate plane holding a vertex left then, ascending (empty otherwise).
  std::vector<size_t> stuck_planes;
  /// Slabs the collapses could not layer that the caller built from their two sections
  /// instead (section_slab.h), and what that changed.
  SectionSlabStats sections;
  double seconds = 0;              ///< wall time of the calls that filled these stats
};

/// Section 3.2: removes every vertex of `slab` not on its bottom or top plane (vertex_plane
/// strictly between bottom_plane and top_plane), by half-edge collapses into neighbours closer to
/// a kept plane, choosing among valid targets the one that moves the boundary least (surface
/// vertices) or straight down/up (interior vertices), so regular voxel columns stay regular.
/// Parts of the slab that touch one kept plane only are dropped first (counted in the stats);
/// a part that touches neither, or whose removal would disconnect the model (it touches its
/// plane in more than one contour loop), is an error.
/// When no collapse of any vertex left is valid (typically the last vertex under an overhang or
/// on a ledge of the voxel staircase: every collapse would flatten a tet), fallbacks make
/// progress, in this order, and collapses resume after each:
///  1. carving: the tets of a stuck boundary vertex's star are removed when the faces they
///     shared with the rest form one disk, every vertex of the star keeps a one-disk boundary,
///     no new boundary face intersects another, and the part keeps faces on both planes;
///     first without, then with losing kept-plane faces of the star (carved_*_area);
///  2. filling: one tet is added on a boundary face of a stuck vertex and a vertex across the
///     concavity (positive, spanning two planes, glued or intersection-free, manifold).
/// Every fallback is counted in the stats; no vertex moves.
/// Postcondition on success: the SlabMesh invariants hold (all vertices on the two planes).
/// kUnreachable, naming the first vertex (input index and position) that cannot be removed and
/// why, when the slab cannot be layered between its two planes even with the fallbacks; the
/// slab is then unspecified (the caller splits it into thinner slabs and retries from the
/// input).
Status removeIntermediateVertices(SlabMesh& slab, const SurfaceSimplificationOptions& options,
                                  SurfaceSimplificationStats* stats = nullptr);

/// Contour thinning on the slab's two planes: `keep_bottom` / `keep_top` list the input vertex
/// indices contour thinning kept on the bottom plane (ThinnedPlane::above of that plane) and on
/// the top plane (ThinnedPlane::below). Every other contour vertex of the slab on that plane
/// (input_vertex not listed, not kSlabVertexLocked) is collapsed along its contour into a
/// neighbour, so the contour becomes the thinned polygon. A vertex whose collapse is refused is
/// kept and counted (contour_kept). Precondition: removeIntermediateVertices succeeded.
Status thinSlabContours(SlabMesh& slab, const std::vector<uint32_t>& keep_bottom,
                        const std::vector<uint32_t>& keep_top,
                        SurfaceSimplificationStats* stats = nullptr);

/// Fallback when the hexahedral core and hole filling do not apply: collapses vertices inside
/// the slab's plane regions (not on a contour, not flagged) into in-plane neighbours, least
/// distorting first, until the slab has at most `target_tets` tets or no collapse is valid.
/// Precondition: removeIntermediateVertices succeeded.
Status coarsenSlabInterior(SlabMesh& slab, size_t target_tets,
                           SurfaceSimplificationStats* stats = nullptr);

}  // namespace tetlod::lod
