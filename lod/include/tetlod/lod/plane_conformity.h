// Conformity of slabs on their shared kept planes, and assembly of a level.
//
// The paper builds every slab alone, so the triangles that two slabs put on their common plane
// do not match (design/PAPER_NOTES.md). First the two sides are made to agree by flips where they
// can (each takes the other's plane vertices and is flipped to one perturbed constrained Delaunay
// triangulation; no new coordinates, lod/src/plane_flips.h). Then each shared plane is made
// conforming where they still differ: the
// two triangulations on it (the top faces of the slab below, the bottom faces of the slab above)
// are overlaid (all edge crossings and vertices of either side lying on the other side's edges
// become vertices of both), the overlay is triangulated once (constrained Delaunay,
// plane_triangulation.h), and every tet touching the plane is refined to it on both sides:
// a tet with a face on the plane becomes the cone from its opposite vertex over the overlay
// triangles in that face, a tet with an edge on the plane is split along that edge's pieces
// (the join of the pieces of its bottom edge and of its top edge). All new vertices lie on kept
// planes, so the level stays layered; both sides then carry identical triangles.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "tetlod/lod/slab_mesh.h"
#include "tetlod/lod/status.h"
#include "tetlod/lod/tet_mesh.h"

namespace tetlod::lod {

/// What the conformity step did.
struct PlaneConformityStats {
  size_t planes = 0;           ///< shared planes processed
  size_t planes_changed = 0;   ///< planes where the two sides differed
  size_t crossings = 0;        ///< edge crossings that became vertices
  size_t points_on_edges = 0;  ///< vertices of one side on an edge of the other
  size_t steiner_vertices = 0; ///< new vertices (crossings, after identification)
  /// Work caused by rounding crossing points to float: crossings rounded to another float
  /// neighbour than the nearest (which would have folded a face next to one of the two edges),
  /// plus points on edges and crossings found in a later detection round because a rounded
  /// point lies off its two edges (each is split again there).
  size_t rounding_repairs = 0;
  /// Agreement by flips before the overlay (plane_flips.h): vertices of one side inserted into
  /// the other, plane edge flips done and refused, contour edges recovered and left.
  size_t inserted_vertices = 0;
  size_t flips = 0;
  size_t flips_refused = 0;
  size_t constraints_recovered = 0;
  size_t constraints_left = 0;
  /// Shared planes left to the overlay alone: the flips or the overlay after them failed there
  /// (all of them when the overlay had to be tried on the slabs as given).
  size_t planes_overlay_only = 0;
  /// After an error: the input plane where the overlay or a refinement failed, else SIZE_MAX.
  size_t failed_plane = SIZE_MAX;
  size_t tets_before = 0;
  size_t tets_after = 0;
  double seconds = 0;
};

/// Makes every two consecutive slabs of `slabs` (sorted bottom-up; slabs i and i + 1 share a
/// plane when slabs[i].top_plane == slabs[i + 1].bottom_plane) carry the same triangles on that
/// plane, refining the tets of both. Vertices of the two sides are identified by exact equal
/// (x, y). Preconditions: every slab satisfies the SlabMesh invariants. Postcondition: they
/// still do, and assembleLevel(slabs) is conforming. kInternal if a refined tet would not be
/// positive (a bug, reported with the plane and position).
///
/// Details: vertices are classified by SlabMesh::vertex_plane (bottom_plane or top_plane; any
/// other plane, a tet not spanning both planes, two vertices of one side at the same (x, y), a
/// face degenerate in (x, y), bad sizes or indices: kInvalidArgument / kOutOfRange, non-finite
/// coordinates: kNonFinite; after any error every slab is as it was). New vertices are appended
/// (addVertex with kNoInputVertex, the plane, flags 0) at the slab's own z of that plane;
/// existing vertices and
/// the order of untouched tets are kept, each refined tet is replaced in place by its pieces.
/// Where both sides already agree nothing changes (planes_changed counts the others), so a
/// second call is a no-op. Rounding: a crossing point is the nearest float to the exact one
/// unless that would fold a face next to one of its edges (then another float neighbour);
/// with cells of only ~100 float steps (coordinates ~1e5 times the cell size) a fold can still
/// happen and is reported as kInternal naming the plane and position, never a bad mesh.
/// Cost: tets grow where the two triangulations differ (every crossing splits the touching
/// tets); slabs that triangulate a shared plane the same way cost nothing.
Status conformSlabs(std::vector<SlabMesh>& slabs, PlaneConformityStats* stats = nullptr);

/// One tet mesh from the slabs: vertices identified by (plane, exact x, y), numbered bottom-up in
/// slab order (a shared vertex takes its position from the lowest slab holding it); every tet
/// labelled `label`. Vertices no tet uses are left out; no tet is dropped.
TetMesh assembleLevel(const std::vector<SlabMesh>& slabs, int32_t label);

}  // namespace tetlod::lod
