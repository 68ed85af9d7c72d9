// Sliver smoothing of a level (beyond the paper): vertices of slivers move in their planes to
// raise the smallest dihedral angle, without changing the level's boundary.
//
// What the quality pass (flips inside the slabs) leaves are mostly tets with two vertices on
// each of two planes whose two plane edges are nearly parallel. Moving one of their vertices in
// its plane turns its edge and opens the tet. The vertices moved are those that do not shape the
// boundary: interior vertices, and boundary vertices whose boundary triangles all lie flat in
// their plane (inside a cap; positive tets keep the cap's triangles a fan of the same polygon,
// so the cap and the boundary do not change). z never changes, so the level stays layered on
// the same planes; the topology does not change.
//
// For each tet below target_deg, worst first, each of its movable vertices tries in-plane moves
// (towards the centroid of its neighbours in the plane, and 8 directions at 4 lengths scaled by
// its shortest edge in the plane); the move that raises the smallest dihedral angle of the tets
// around the vertex the most, without more of them below target_deg, is taken (every tet
// positive, exact orient3d on the float coordinates): the smallest angle of the level never
// drops and the count of tets below target_deg never grows. Deterministic: one thread, fixed
// orders. A vertex whose search found nothing is not searched again until a move changes a tet
// around it, and a pass that opens fewer than min_pass_gain of the tets it started from is the
// last: the cost is a few passes over the slivers' stars, whatever the level's size.
#pragma once

#include <cstddef>

#include "tetlod/lod/status.h"
#include "tetlod/lod/tet_mesh.h"

namespace tetlod::lod {

struct SliverSmoothingOptions {
  /// Tets with a dihedral angle below this (degrees) are worked on.
  double target_deg = 10.0;
  /// Most passes over those tets; a pass that moves nothing ends the smoothing.
  int passes = 4;
  /// A pass that lowers the count of tets below target_deg by less than this share of the count
  /// it started from is the last one (bounds the cost on large levels, where later passes open
  /// few tets). 0: every pass runs.
  double min_pass_gain = 0.05;
};

struct SliverSmoothingStats {
  double target_deg = 0;      ///< options.target_deg
  size_t slivers_before = 0;  ///< tets below target_deg
  size_t slivers_after = 0;
  size_t passes = 0;          ///< passes run
  size_t tries = 0;           ///< vertex positions searched (each up to 33 candidates)
  size_t moves = 0;           ///< vertex moves taken
  size_t vertices_moved = 0;  ///< distinct vertices moved
  double min_before_deg = 0;  ///< smallest dihedral angle of the level
  double min_after_deg = 0;
};

/// Smooths the slivers of `level` (see above). kInvalidArgument when a tet is not positive or
/// an option is out of range.
Status smoothLevelSlivers(TetMesh& level, const SliverSmoothingOptions& options,
                          SliverSmoothingStats* stats);

}  // namespace tetlod::lod
