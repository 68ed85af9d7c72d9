// In-plane edge bisection of a conforming level: the layered simplifier's way to give tets back
// to the budget without touching the boundary's geometry.
//
// The sliver collapses (collapsePlaneSlivers, plane_coarsening.h) take tets away; the budget
// then wants them back, and a different core spacing would change the whole level. Here an edge
// that lies in a kept plane is split at its midpoint: every tet around it, on every slab that
// has the edge (both slabs of a shared plane, so the two sides stay identical), becomes two. The
// midpoint must lie exactly on the edge (exact orient2d, in float), so each child is a part of
// its parent: positive, the level's volume and its boundary's geometry are unchanged, and the
// level stays layered on the same planes. The longest edges are split first, and only where
// every child keeps a smallest dihedral angle of at least `min_dihedral_deg`; edges of the
// hexahedral core (both ends core vertices) are left alone, so the core stays regular.
#pragma once

#include <cstddef>
#include <vector>

#include "tetlod/lod/slab_mesh.h"
#include "tetlod/lod/status.h"

namespace tetlod::lod {

struct PlaneRefinementOptions {
  /// Split until the slabs hold at least this many tets together (a split adds the tets
  /// around its edge, so the count may end a few above).
  size_t target_tets = 0;
  /// Every child tet has a smallest dihedral angle of at least this (degrees).
  double min_dihedral_deg = 15.0;
  /// Rounds over the edges (a round splits each edge at most once, and no two edges of a tet).
  int max_rounds = 8;
};

struct PlaneRefinementStats {
  size_t tets_before = 0;
  size_t tets_after = 0;
  size_t edges_split = 0;       ///< distinct plane edges split (each on all its slabs)
  /// Summed over the rounds: edges whose children would be below the angle, and edges whose
  /// float midpoint is off the edge.
  size_t refused_quality = 0;
  size_t refused_midpoint = 0;
  int rounds = 0;
};

/// Splits plane edges of the conforming `slabs` (level order, as plane_conformity leaves them)
/// until they hold options.target_tets tets, or no edge is left that may be split. Vertices of
/// different slabs are the same when their plane and coordinates are equal (SlabMesh). The new
/// vertices have no input vertex and no flags. Deterministic. kInvalidArgument for an angle
/// outside [0, 90) or a malformed slab; the slabs are then unchanged.
Status refinePlaneEdges(std::vector<SlabMesh>& slabs, const PlaneRefinementOptions& options,
                        PlaneRefinementStats* stats = nullptr);

}  // namespace tetlod::lod
