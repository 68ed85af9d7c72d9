// Overlay of two triangulations of one plane (internal to plane_conformity.cpp).
//
// Both sides' edges are split where they cross, where a point of either side lies strictly
// inside an edge, and where two collinear edges overlap; a crossing point is computed in long
// double from the exact float inputs, rounded to float once and shared by both edges. Rounding
// can move it off its edges and create new crossings or points on edges, so detection is
// repeated on the sub-segments until none is left. The sub-segments are then the constraints of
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

/// One side's triangulation of the plane, as indices into PlaneOverlayInput::points.
struct PlaneOverlaySide {
  /// Every edge of the side lying on the plane (face edges and edges of tets touching the plane
  /// along an edge only), each once.
  std::vector<std::array<uint32_t, 2>> edges;
  /// Faces on the plane, counter-clockwise in (x, y); their edges must be in `edges`.
  std::vector<std::array<uint32_t, 3>> faces;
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
