// Contour thinning on a kept plane (step 2 of lod/LAYERED_SIMPLIFIER_PLAN.md): the contour loops
// of both regions of a plane section, R_p^- (below) and R_p^+ (above), are thinned together by
// greedy in-plane vertex removal (Hong, Yan, Shi 2000, section 3.2, applied in the plane), with a
// distance bound, sharp corners, junctions and pinches kept, and no crossing or touching created
// between any two contour segments of the plane. The result is the shared arrangement both
// slabs touching the plane must honour.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "tetlod/lod/plane_sections.h"
#include "tetlod/lod/status.h"
#include "tetlod/lod/tet_mesh.h"

namespace tetlod::lod {

struct ContourThinningOptions {
  /// Largest (x, y) distance, mm, from any removed contour vertex to the thinned segment that
  /// replaces the chain it was on. 0 removes only exactly collinear vertices.
  double tolerance_mm = 1.0;
  /// A vertex whose turning angle (degrees, 0 = straight on) is larger than this, and no smaller
  /// than at any vertex within feature_scale_mm along its loop (the peak of a corner), with its
  /// own two edges not collinear, is a sharp corner and is kept. 180 or more: none is sharp.
  double sharp_angle_deg = 60.0;
  /// The turning angle at a vertex is measured between the directions from it to the first
  /// contour vertices, one on each side, whose arc length along the contour from it is strictly
  /// greater than this (at most half the loop away), so that voxel staircases (unit steps) do not
  /// read as sharp while real corners do. Negative: use tolerance_mm.
  double feature_scale_mm = -1.0;
};

/// One thinned contour: the original loop with some vertices removed.
struct ThinnedLoop {
  /// A subsequence of the original ContourLoop::vertices, in the same order (its first vertex
  /// may be gone).
  std::vector<uint32_t> vertices;
  bool hole = false;   ///< as the original loop (orientation is preserved)
  int32_t parent = -1; ///< as the original loop (nesting is preserved), index in the same region
};

/// What the thinning did on one plane, for the level's report. Vertex counts are distinct
/// contour vertices of the plane (a vertex on contours of both regions counts once).
struct ContourThinningStats {
  size_t vertices_before = 0;
  size_t vertices_after = 0;
  size_t removed = 0;  ///< vertices_before - vertices_after
  /// Why the remaining vertices stay (each counted under the first reason that applies, in
  /// this order):
  size_t kept_junction = 0;   ///< contours of the two regions diverge there (> 2 neighbours)
  size_t kept_pinch = 0;      ///< on two loops of one region (the region touches itself)
  size_t kept_sharp = 0;      ///< turning angle above sharp_angle_deg
  size_t kept_degenerate = 0; ///< removal would leave a loop with < 3 vertices or a double edge
  size_t kept_error = 0;      ///< the replacing segment would be farther than the tolerance
  size_t kept_intersect = 0;  ///< the replacing segment would cross or touch another one, or
                              ///< sweep over a contour vertex
  double max_error_mm = 0;    ///< largest error of a removal performed
};

/// The thinned contours of one plane section.
struct ThinnedPlane {
  size_t plane = 0;                ///< PlaneSection::plane
  std::vector<ThinnedLoop> below;  ///< one per section.below.loops, same order
  std::vector<ThinnedLoop> above;  ///< one per section.above.loops, same order
  ContourThinningStats stats;
};

/// Thins the contours of `section` (both regions together). Only the loops of the regions and
/// the (x, y) of `mesh.positions` are used.
///
/// Method: the contour graph of the plane is the union of the edges of all loops of both
/// regions. A vertex with more than 2 distinct neighbours in it (junction), on two loops of one
/// region (pinch), or with a turning angle above sharp_angle_deg is fixed. Any other vertex v has
/// the same two neighbours a, b in every loop it is on; removing it replaces a-v-b by a-b in all
/// of them. Removals are greedy by smallest error (the largest distance of the original vertices
/// replaced by a-b to the segment a-b; ties by vertex index) while the error is <= tolerance, and
/// rejected when a loop would drop below 3 vertices, a-b is already an edge, a-b crosses or
/// touches another current segment (exact orient2d), or a contour vertex lies inside the
/// triangle a-v-b (which keeps every loop simple, its orientation, and the nesting of loops).
/// Rejected vertices are retried after later removals until nothing changes. Deterministic.
///
/// kInvalidArgument: a negative or non-finite option, a loop with fewer than 3 vertices, a
/// vertex index outside the mesh, or a non-finite position.
StatusOr<ThinnedPlane> thinPlaneContours(const PlaneSection& section, const TetMesh& mesh,
                                         const ContourThinningOptions& options = {});

}  // namespace tetlod::lod
