// Plane triangulation (step 4 of lod/LAYERED_SIMPLIFIER_PLAN.md): the constrained Delaunay
// triangulation of a planar straight-line graph, without Steiner points, with exact predicates
// (orient2d, incircle). Points are inserted in lexicographic (x, y) order by a sweep that adds
// each point outside the current convex hull, followed by Lawson flips; constraint segments are
// then inserted one by one by removing the triangles they cross and retriangulating the two
// pseudo-polygons on either side (Anglada 1997); domain loops select the triangles inside.
//
// Tie-break for cocircular points (grid points are cocircular everywhere): an edge is flipped
// only when the opposite vertex is strictly inside the circumcircle (incircle > 0), and a
// pseudo-polygon keeps the first candidate apex in chain order among cocircular ones. The result
// is then "a" constrained Delaunay triangulation, the same for the same input.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "tetlod/lod/status.h"

namespace tetlod::lod {

/// A planar straight-line graph to triangulate.
struct PlaneTriangulationInput {
  /// Distinct finite points (x, y).
  std::vector<std::array<double, 2>> points;
  /// Constraint segments as pairs of point indices; each must appear as an edge. Segments may
  /// share endpoints but must not cross in their interiors, overlap, or pass through a point.
  std::vector<std::array<uint32_t, 2>> segments;
  /// Optional domain loops (closed vertex-index loops, the last vertex joins the first): outer
  /// boundaries counter-clockwise, holes clockwise. Their edges are constraints too. When given,
  /// the output holds only the triangles to the left of the loop edges bounding their region;
  /// when empty, the whole convex hull is triangulated.
  std::vector<std::vector<uint32_t>> loops;
};

/// The triangulation: counter-clockwise triangles as indices into the input points, each rotated
/// so its smallest index comes first, the list sorted (deterministic output).
struct PlaneTriangulation {
  std::vector<std::array<uint32_t, 3>> triangles;
  size_t flips = 0;                 ///< Lawson flips performed while building the Delaunay phase
  size_t constraints_inserted = 0;  ///< distinct constraints that were not already edges
};

/// Builds the constrained Delaunay triangulation of `input`.
/// Errors: kNonFinite for a NaN or infinite coordinate; kOutOfRange for an index outside the
/// points; kInvalidArgument for duplicate points (naming both), fewer than 3 non-collinear
/// points, a degenerate segment or loop, two constraints crossing (naming both), a constraint
/// passing through another input point (naming both), or loops whose orientations disagree.
StatusOr<PlaneTriangulation> triangulatePlane(const PlaneTriangulationInput& input);

}  // namespace tetlod::lod
