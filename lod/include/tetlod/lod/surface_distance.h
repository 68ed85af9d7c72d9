// Distances between the boundary surfaces of two meshes: the fidelity numbers of a level report
// (two-sided Hausdorff distance, mean distance) and the volume difference.
//
// The one-sided distance from A to B is max over points a of A of min over B of |a - b|. It is
// evaluated on a dense sample of A (every vertex, points along every edge and inside every
// triangle at a spacing of at most `sample_spacing`) against the exact closest point on B's
// triangles (found through a uniform grid), so it is a lower bound that converges to the true
// value as the spacing shrinks; the default spacing keeps it within 0.1 % of the bounding-box
// diagonal of A.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "tetlod/lod/tet_mesh.h"

namespace tetlod::lod {

/// Options of the surface distance.
struct SurfaceDistanceOptions {
  /// Largest distance between neighbouring samples on a triangle (mm). Non-positive: 0.1 % of the
  /// larger bounding-box diagonal of the two surfaces.
  double sample_spacing = -1.0;
  /// Upper bound on the samples per surface; the spacing grows to respect it.
  size_t max_samples = size_t(1) << 23;
  /// A surface of more samples than this: the maximum is found without evaluating the samples
  /// of the edges and triangles that cannot raise it (the distance to one triangle is convex,
  /// so its largest value on an element is at a corner; the result is within 1e-9 of the
  /// diagonal of evaluating all), and the mean comes from a coarser sampling of at most this
  /// many samples.
  size_t mean_samples = size_t(1) << 16;
  /// Threads for a surface of more than 20 000 samples: 0, one per hardware thread (at most
  /// 8). The distances do not depend on it.
  unsigned threads = 0;
};

/// Distances between two surfaces (mm).
struct SurfaceDistance {
  double a_to_b = 0;      ///< max over samples of A of the distance to B
  double b_to_a = 0;      ///< max over samples of B of the distance to A
  double hausdorff = 0;   ///< max(a_to_b, b_to_a)
  double mean_a_to_b = 0; ///< area-weighted mean over A's samples (see mean_samples)
  double mean_b_to_a = 0;
  /// Where each one-sided maximum is reached: the sample of A farthest from B, of B from A.
  std::array<double, 3> a_to_b_at{0, 0, 0};
  std::array<double, 3> b_to_a_at{0, 0, 0};
  double diagonal = 0;    ///< bounding-box diagonal of A (mm), the reference for percentages
  size_t samples_a = 0;
  size_t samples_b = 0;
  double spacing = 0;     ///< the sample spacing used (mm)
};

/// Two-sided distance between triangle surfaces. Either surface empty: all distances infinite.
SurfaceDistance surfaceDistance(const TriangleMesh& a, const TriangleMesh& b,
                                const SurfaceDistanceOptions& options = {});

/// The boundary surface of a tet mesh (extractBoundary) as a TriangleMesh with only the vertices
/// it uses.
TriangleMesh boundarySurface(const TetMesh& mesh);

/// surfaceDistance between the boundary surfaces of two tet meshes.
SurfaceDistance boundaryDistance(const TetMesh& a, const TetMesh& b,
                                 const SurfaceDistanceOptions& options = {});

/// The sample points surfaceDistance uses on `surface` at `spacing` (mm; non-positive or
/// infinite: vertices only), as x, y, z triples: every vertex used by a triangle (increasing
/// index), then the points dividing every edge into ceil(length / spacing) equal parts (edges in
/// increasing (smaller, larger) vertex order), then the interior points of every triangle's
/// barycentric grid of ceil(longest edge / spacing) steps (triangle order). Triangles with an
/// out-of-range index or a non-finite coordinate are ignored (here and in surfaceDistance).
std::vector<double> surfaceSamplePoints(const TriangleMesh& surface, double spacing);

/// The same samples, in the same order, handed to `visit` one at a time (x, y, z) instead of
/// stored: memory independent of their number.
void visitSurfaceSamples(const TriangleMesh& surface, double spacing,
                         const std::function<void(const double*)>& visit);

/// Exact closest points on a fixed triangle surface through a uniform grid, reused across
/// queries (the query side of surfaceDistance). Keeps its own copy of the triangles. Queries
/// keep per-query scratch in the object: use one object per thread.
class SurfaceClosestPoint {
 public:
  /// Builds the grid over the valid triangles of `surface` (see surfaceSamplePoints).
  explicit SurfaceClosestPoint(const TriangleMesh& surface);
  ~SurfaceClosestPoint();
  SurfaceClosestPoint(SurfaceClosestPoint&&) noexcept;
  SurfaceClosestPoint& operator=(SurfaceClosestPoint&&) noexcept;

  /// True when the surface has no valid triangle (every distance is then infinite).
  bool empty() const;
  /// Distance (mm) from `p` to the closest point of the surface; writes that point to `closest`
  /// and the index of its triangle in the input mesh to `triangle` when they are not null. The
  /// last answer's triangle is tried first (so queries near the previous one are fast); the
  /// distance does not depend on it. Not for several threads at once (one object each).
  double distance(const double p[3], double closest[3] = nullptr, uint32_t* triangle = nullptr);

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace tetlod::lod
