// Boundary fitting of a level (beyond the paper): its boundary vertices are moved in their
// planes so that the level's boundary comes closer to the input's.
//
// The paper keeps a subset of the input's vertices where they are. A contour thinned through
// kept voxel corners then cuts the dropped corners by a whole step (a staircase of 2 mm steps
// thinned to its diagonal misses every other corner by 1.41 mm), and the lateral surface between
// two kept planes misses the skipped sections' corners the same way. A kept vertex moved half
// way towards what it misses halves that. The fitting is a descent on the two-sided distance:
// - the input's boundary is sampled (every vertex, points along edges and inside triangles),
//   each sample assigned to the level's boundary triangle closest to it; the level's triangles
//   are sampled too, against the input's closest point;
// - a vertex's error is the largest distance among the samples of its triangles and the input
//   samples assigned to them; vertices are visited worst first;
// - a vertex tries moves in its plane (z never changes, so the level stays layered on the same
//   planes): towards its worst sample's counterpart, and a few fixed directions, at several
//   lengths. A move is taken when it lowers the vertex's error (or keeps it and lowers the sum
//   of the fourth powers of its distances), every tet around the vertex stays positive (exact
//   orient3d on the float coordinates), no tet around it gets a dihedral angle below
//   min(its smallest before, min_dihedral_deg), and none of its boundary triangles intersects
//   another boundary triangle (exact). Positive tets and a boundary that does not intersect
//   itself make a mesh that does not overlap itself; the topology does not change, so the level
//   stays conforming, closed, manifold and of the same parts.
// Deterministic: one thread, fixed orders.
#pragma once

#include <cstddef>

#include "tetlod/lod/status.h"
#include "tetlod/lod/tet_mesh.h"

namespace tetlod::lod {

struct BoundaryFittingOptions {
  /// Sample spacing on both surfaces (mm); non-positive: 0.5 % of the input's bounding-box
  /// diagonal.
  double sample_spacing = -1.0;
  /// At most this many steps along a level triangle's longest edge for its samples.
  int max_triangle_steps = 6;
  /// Sweeps over the vertices; a sweep that moves no vertex ends the fitting.
  int sweeps = 8;
  /// A sweep visits the vertices whose error is at least this fraction of the largest.
  double visit_fraction = 0.5;
  /// No tet around a moved vertex gets a smallest dihedral angle below min(its smallest
  /// before the move, this) (degrees).
  double min_dihedral_deg = 10.0;
};

struct BoundaryFittingStats {
  size_t movable_vertices = 0;       ///< boundary vertices with a boundary triangle off their plane
  size_t vertices_moved = 0;         ///< distinct vertices moved
  size_t moves = 0;                  ///< moves taken
  size_t rejected_inverted = 0;      ///< candidate moves refused: a tet not positive
  size_t rejected_quality = 0;       ///< a dihedral angle below the floor
  size_t rejected_intersection = 0;  ///< a boundary triangle would intersect another
  int sweeps = 0;
  /// The largest sampled distance before and after (mm; the fitting's own sampling, a lower
  /// bound of the Hausdorff distance).
  double before_mm = 0;
  double after_mm = 0;
};

/// Moves the boundary vertices of `level` in their planes towards the boundary of `input` (see
/// above). Both must be valid tet meshes (checkTetMesh) with finite coordinates; `level`'s tets
/// positive. kInvalidArgument when a surface is empty or a tet of `level` is not positive.
Status fitLevelBoundary(const TetMesh& input, TetMesh& level, const BoundaryFittingOptions& options,
                        BoundaryFittingStats* stats);

}  // namespace tetlod::lod
