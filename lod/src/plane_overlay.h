// Overlay of two triangulations of one plane (internal to plane_conformity.cpp).
//
// Both sides' edges are split where they cross, where a point of either side lies strictly
// inside an edge, and where two collinear edges overlap; a crossing point is computed in long
// double from the exact float inputs, rounded to float once and shared by both edges. A point
// only a few float steps from an edge (not exactly on it: floats on a line that is not axis
// parallel are rarely collinear) is treated as a point on it, the edge bending through it, so
// that no crossing point is made next to it (the pieces a float step long that would follow
// point anywhere and fold the tets next to them). Every split point (crossing, point on edge,
// near point) is accepted only where it keeps the faces next to the edge simple and the joins
// of the tets along the edge positive (PlaneOverlayJoin); a crossing tries the float points
// around the exact one, nearest first. Rounding can move a point off its edges and create new
// crossings or points on edges, so detection is repeated on the sub-segments until none is left
// (every crossing found in a round is split in that round, however many a segment has). The
// sub-segments are then the constraints of
// one constrained Delaunay triangulation (plane_triangulation.h), and every CDT triangle is
// labelled, per side, with the face of that side it lies in, by flood fill across the edges that
// are not sub-segments of that side, seeded from the two sides of every sub-segment: no inside
// test on rounded points is ever made.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "tetlod/lod/status.h"

namespace tetlod::lod::detail {

/// A tet of one side with only an edge on the plane: `edge` indexes PlaneOverlaySide::edges, and
/// (c, d) is the tet's opposite edge on the other plane, in the (x, y) of its vertices. Splitting
/// the edge into pieces p_k p_k+1 gives the joins (p_k, p_k+1, c, d); each is positive exactly
/// when cross(p_k+1 - p_k, d - c) has the sign the whole edge has, so every split point must lie
/// strictly between the lines through the edge's ends parallel to c - d (a thin strip when the
/// tet is a sliver whose two edges are nearly parallel).
struct PlaneOverlayJoin {
  uint32_t edge = 0;
  std::array<float, 2> c{0, 0}, d{0, 0};
};

/// One side's triangulation of the plane, as indices into PlaneOverlayInput::points.
struct PlaneOverlaySide {
  /// Every edge of the side lying on the plane (face edges and edges of tets touching the plane
  /// along an edge only), each once.
  std::vector<std::array<uint32_t, 2>> edges;
  /// Faces on the plane, counter-clockwise in (x, y); their edges must be in `edges`.
  std::vector<std::array<uint32_t, 3>> faces;
  /// Tets with an edge on the plane and one on the other plane (constraints on split points).
  std::vector<PlaneOverlayJoin> joins;
};

struct PlaneOverlayInput {
  /// Distinct (x, y) points of both sides (a point of both sides appears once).
  std::vector<std::array<float, 2>> points;
  PlaneOverlaySide sides[2];
  /// For messages: "plane 3 (z = 1.5)".
  std::string plane_name;
};

struct PlaneOverlay {
  /// The input points, then the new (Steiner) points in creation order.
  std::vector<std::array<float, 2>> points;
  /// Per side, per input edge (u, v): the points along it from u to v (u and v included).
  std::vector<std::vector<uint32_t>> edge_pieces[2];
  /// Per side, per input face: the CDT triangles (counter-clockwise) that tile it.
  std::vector<std::vector<std::array<uint32_t, 3>>> face_triangles[2];
  size_t crossings = 0;        ///< proper crossings of two sub-segments that were split
  size_t points_on_edges = 0;  ///< input points found strictly inside an edge of the other side
  /// Points within a few float steps of a segment they are not exactly on, which that segment
  /// was routed through (snapping: no crossing point is made a float step away from them).
  size_t near_points = 0;
  size_t rounding_repairs = 0; ///< new points found on, or crossings caused by, rounded points
  /// Crossings rounded to another float neighbour than the nearest, to keep faces simple.
  size_t rounding_choices = 0;
  size_t rounds = 0;           ///< detection passes (1 when nothing had to be split)
  /// True when some edge was split or some face is tiled by more than its own triangle.
  bool changed = false;
};

/// Overlays the two sides. kInvalidArgument for duplicate input points; kInternal (naming the
/// plane and a position) when the splitting does not converge or the labelling is inconsistent.
StatusOr<PlaneOverlay> overlayPlaneTriangulations(const PlaneOverlayInput& input);

}  // namespace tetlod::lod::detail
