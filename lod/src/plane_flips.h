// Shared-plane agreement by vertex insertion and flips (internal to plane_conformity.cpp).
//
// Two slabs built alone put different triangles on their common kept plane. Before any overlay,
// each side here takes the other side's plane vertices that lie in its own plane region (a point
// strictly inside a face splits its tet in three, a point inside an edge splits every tet around
// the edge in two), recovers the other side's contour edges that run through its region (Sloan's
// edge recovery by flips), and is then flipped to the constrained Delaunay triangulation of its
// plane vertices with every contour edge of both sides as a constraint. Cocircular points (the
// grid squares of the core, the voxel lattice) are decided by a symbolic perturbation: the point
// first in (x, y) lexicographic order is lifted below the paraboloid, so a quad's Delaunay
// diagonal is the one through that point, which is the Kuhn diagonal (0,0)-(1,1) of a grid square.
// The constrained Delaunay triangulation of the perturbed points is unique and, inside the two
// regions' common part (bounded by constraints), depends only on the points there, so both
// sides end with identical triangles there wherever every flip they needed was possible.
//
// A flip of a plane edge (a, c) between plane faces (a, c, b) and (a, c, e) retetrahedralizes the
// star of the edge: the cones from one apex (e, b, then each other vertex of the edge's link)
// over the star's boundary faces not incident to it, with the plane quad split along (b, e).
// It is taken only when every cone is positive (exact orient3d), which makes the cones a tiling of
// the star; the lateral boundary and the other plane are unchanged. No new coordinates are made:
// every inserted vertex copies the other side's float (x, y) and the plane's z, so no rounding
// can fold a face. What the flips cannot reach is left to the exact overlay (plane_overlay.h),
// which then has few differences to resolve.
#pragma once

#include <cstddef>

#include "tetlod/lod/slab_mesh.h"
#include "tetlod/lod/status.h"

namespace tetlod::lod::detail {

struct PlaneFlipStats {
  size_t inserted_in_faces = 0;      ///< vertices of the other side inserted inside a face
  size_t inserted_on_edges = 0;      ///< ... inside an edge
  size_t constraints_recovered = 0;  ///< other side's contour edges made edges by flips
  size_t constraints_left = 0;       ///< ... that flips could not make (the overlay does)
  size_t flips = 0;                  ///< plane edge flips done (recovery and Delaunay)
  size_t flips_refused = 0;          ///< wanted Delaunay flips whose star has no positive tiling
};

/// Makes the top plane of `below` and the bottom plane of `above` (the same kept plane: below's
/// top_plane == above's bottom_plane) carry the same triangles where possible, as described
/// above. Both slabs keep the SlabMesh invariants; tets no step touched keep their order, the
/// others are replaced at the end. kInternal if a split would make a non-positive tet (cannot
/// happen with exact predicates: a bug). Deterministic.
Status flipSharedPlane(SlabMesh& below, SlabMesh& above, PlaneFlipStats* stats);

struct PlaneQualityStats {
  size_t candidates = 0;  ///< plane edges of tets below the target that were looked at
  size_t flips = 0;       ///< plane edges flipped (on every slab holding them)
};

/// The quality flips of one kept plane: `below` is the slab whose top plane it is, `above` the
/// one whose bottom plane it is; either may be null (the plane bounds one slab only), and where
/// both are given they must conform there (conformSlabs' postcondition). Each plane edge of a
/// tet with a dihedral angle below `target_deg` (worst first) is flipped, on every side that
/// has it, when it lies between two plane faces forming a strictly convex quad on each, each
/// side has a positive tiling of the edge's star with the other diagonal (the best by smallest
/// angle is taken), and the smallest angle of the new tets beats that of the stars they
/// replace. Contour edges never flip, so the boundary's geometry is unchanged, and both sides
/// make the same flip, so they still conform. Deterministic.
Status improvePlaneQuality(SlabMesh* below, SlabMesh* above, double target_deg,
                           PlaneQualityStats* stats);

}  // namespace tetlod::lod::detail
