// Sampled two-sided surface distance (Hausdorff and mean distance) between triangle surfaces, in
// the manner of Metro (Cignoni, Rocchini, Scopigno 1998): dense samples on one surface, exact
// closest points on the other.
//
// Method:
// - Samples: every used vertex once, the interior points of every edge once (ceil(length / s)
//   equal parts), and the interior points of every triangle's barycentric grid of
//   n = ceil(longest edge / s) steps. Neighbouring samples are at most s apart, so every point of
//   the surface is within about s of a sample and, the distance to a set being 1-Lipschitz, the
//   sampled maximum is within about s below the true one-sided distance.
// - Closest point on a triangle: the Voronoi-region walk over vertices, edges and face (dot
//   products only; degenerate triangles fall back to their three segments).
// - Search: a uniform grid over the triangles of the other surface (each triangle in every cell
//   its bounding box meets), queried by rings of cells around the sample's cell. After ring r
//   every unsearched cell lies beyond one of the faces of the searched box, so the search stops
//   as soon as the best distance found is <= the distance from the sample to the nearest such
//   face (or the whole grid is searched): the result is the exact closest point.
// - Mean: per triangle, the trapezoid-rule average over its samples (its vertices, edge points
//   and interior points), weighted by the triangle's area.
// Deterministic: every sample's distance is stored per element and reduced in a fixed order; the
// threads only split the element range.
#include "tetlod/lod/surface_distance.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <functional>
#include <limits>
#include <thread>
#include <tuple>
#include <utility>

#include "tetlod/lod/mesh_check.h"
#include "triangle_closest.h"

namespace tetlod::lod {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

inline double dot(const double a[3], const double b[3]) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
inline double dist2(const double a[3], const double b[3]) {
  const double d[3] = {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
  return dot(d, d);
}

/// Closest point to p on the segment [a, b].
void closestOnSegment(const double p[3], const double a[3], const double b[3], double out[3]) {
  const double ab[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
  const double ap[3] = {p[0] - a[0], p[1] - a[1], p[2] - a[2]};
  const double len2 = dot(ab, ab);
  double t = len2 > 0 ? dot(ap, ab) / len2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  for (int k = 0; k < 3; ++k) out[k] = a[k] + t * ab[k];
}

/// Closest point to p on the three edges of the triangle (9 doubles): the answer for a flat one.
void closestOnSegments(const double p[3], const double* tri, double out[3]) {
  double best[3], cand[3];
  closestOnSegment(p, tri, tri + 3, best);
  double best_d = dist2(p, best);
  closestOnSegment(p, tri + 3, tri + 6, cand);
  if (double d = dist2(p, cand); d < best_d) {
    best_d = d;
    std::copy(cand, cand + 3, best);
  }
  closestOnSegment(p, tri + 6, tri, cand);
  if (dist2(p, cand) < best_d) std::copy(cand, cand + 3, best);
  std::copy(best, best + 3, out);
}

/// Closest point to p on the triangle (a, b, c) (9 doubles), by the Voronoi region of p.
void closestOnTriangle(const double p[3], const double* tri, double out[3]) {
  const double* a = tri;
  const double* b = tri + 3;
  const double* c = tri + 6;
  const double ab[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
  const double ac[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  const double ap[3] = {p[0] - a[0], p[1] - a[1], p[2] - a[2]};
  const double n[3] = {ab[1] * ac[2] - ab[2] * ac[1], ab[2] * ac[0] - ab[0] * ac[2],
                       ab[0] * ac[1] - ab[1] * ac[0]};
  if (!(dot(n, n) > 1e-12 * dot(ab, ab) * dot(ac, ac))) {
    closestOnSegments(p, tri, out);  // (nearly) flat: the region tests would cancel
    return;
  }
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) {
    std::copy(a, a + 3, out);
    return;
  }
  const double bp[3] = {p[0] - b[0], p[1] - b[1], p[2] - b[2]};
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) {
    std::copy(b, b + 3, out);
    return;
  }
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0 && d1 - d3 > 0) {
    const double v = d1 / (d1 - d3);
    for (int k = 0; k < 3; ++k) out[k] = a[k] + v * ab[k];
    return;
  }
  const double cp[3] = {p[0] - c[0], p[1] - c[1], p[2] - c[2]};
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) {
    std::copy(c, c + 3, out);
    return;
  }
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0 && d2 - d6 > 0) {
    const double w = d2 / (d2 - d6);
    for (int k = 0; k < 3; ++k) out[k] = a[k] + w * ac[k];
    return;
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0 && (d4 - d3) + (d5 - d6) > 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    for (int k = 0; k < 3; ++k) out[k] = b[k] + w * (c[k] - b[k]);
    return;
  }
  const double denom = va + vb + vc;
  if (denom > 0 && va >= 0 && vb >= 0 && vc >= 0) {
    const double v = vb / denom, w = vc / denom;
    for (int k = 0; k < 3; ++k) out[k] = a[k] + v * ab[k] + w * ac[k];
    return;
  }
  closestOnSegments(p, tri, out);  // rounding left no region: the boundary is the safe answer
}

/// The valid triangles of a TriangleMesh in double precision, with compacted vertices and unique
/// edges.
struct Surface {
  std::vector<double> pos;         ///< used vertices, xyz, in increasing input index
  std::vector<uint32_t> tris;      ///< 3 compact vertex ids per valid triangle
  std::vector<uint32_t> tri_input; ///< input index of each valid triangle
  std::vector<uint32_t> edges;     ///< 2 compact vertex ids per unique edge, (smaller, larger)
  std::vector<uint32_t> tri_edges; ///< the edges (b, c), (c, a), (a, b) of each triangle
  double bbox_min[3] = {0, 0, 0}, bbox_max[3] = {0, 0, 0};

  size_t vertexCount() const { return pos.size() / 3; }
  size_t edgeCount() const { return edges.size() / 2; }
  size_t triangleCount() const { return tris.size() / 3; }
  double diagonal() const {
    if (pos.empty()) return 0;
    const double d[3] = {bbox_max[0] - bbox_min[0], bbox_max[1] - bbox_min[1],
                         bbox_max[2] - bbox_min[2]};
    return std::sqrt(dot(d, d));
  }
  const double* vertex(uint32_t v) const { return &pos[3 * size_t(v)]; }
  double edgeLength(size_t e) const {
    return std::sqrt(dist2(vertex(edges[2 * e]), vertex(edges[2 * e + 1])));
  }
  double longestEdge(size_t t) const {
    const double* a = vertex(tris[3 * t]);
    const double* b = vertex(tris[3 * t + 1]);
    const double* c = vertex(tris[3 * t + 2]);
    return std::sqrt(std::max({dist2(a, b), dist2(b, c), dist2(c, a)}));
  }
  double area(size_t t) const {
    const double* a = vertex(tris[3 * t]);
    const double* b = vertex(tris[3 * t + 1]);
    const double* c = vertex(tris[3 * t + 2]);
    const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const double w[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const double n[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2],
                         u[0] * w[1] - u[1] * w[0]};
    return 0.5 * std::sqrt(dot(n, n));
  }
};

Surface makeSurface(const TriangleMesh& mesh) {
  Surface s;
  const size_t nv = mesh.vertexCount();
  auto finiteVertex = [&](uint32_t v) {
    return std::isfinite(mesh.positions[3 * size_t(v)]) &&
           std::isfinite(mesh.positions[3 * size_t(v) + 1]) &&
           std::isfinite(mesh.positions[3 * size_t(v) + 2]);
  };
  // Every list is made at its size (counted first): grown by doubling, they held up to three
  // times that while copied, and the input's surface is the largest a level's measurement holds.
  std::vector<uint32_t> compact(nv, UINT32_MAX);
  std::vector<uint32_t> valid;
  valid.reserve(mesh.triangleCount());
  for (size_t t = 0; t < mesh.triangleCount(); ++t) {
    const uint32_t* tv = &mesh.triangles[3 * t];
    if (tv[0] >= nv || tv[1] >= nv || tv[2] >= nv) continue;
    if (!finiteVertex(tv[0]) || !finiteVertex(tv[1]) || !finiteVertex(tv[2])) continue;
    valid.push_back(uint32_t(t));
    for (int k = 0; k < 3; ++k) compact[tv[k]] = 0;
  }
  size_t used = 0;
  for (size_t v = 0; v < nv; ++v) used += compact[v] != UINT32_MAX;
  s.pos.reserve(3 * used);
  uint32_t next = 0;
  for (size_t v = 0; v < nv; ++v) {
    if (compact[v] == UINT32_MAX) continue;
    compact[v] = next++;
    for (int k = 0; k < 3; ++k) {
      const double x = mesh.positions[3 * v + k];
      s.pos.push_back(x);
      if (next == 1 || x < s.bbox_min[k]) s.bbox_min[k] = x;
      if (next == 1 || x > s.bbox_max[k]) s.bbox_max[k] = x;
    }
  }
  s.tri_input = valid;
  s.tris.reserve(3 * valid.size());
  for (uint32_t t : valid)
    for (int k = 0; k < 3; ++k) s.tris.push_back(compact[mesh.triangles[3 * size_t(t) + k]]);

  // Unique edges through sorted (edge key, slot) pairs; slot 3t + k is the edge opposite k.
  std::vector<std::pair<uint64_t, uint32_t>> keyed;
  keyed.reserve(s.tris.size());
  for (size_t t = 0; t < valid.size(); ++t) {
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = s.tris[3 * t + (k + 1) % 3], b = s.tris[3 * t + (k + 2) % 3];
      keyed.emplace_back(edgeKey(a, b), uint32_t(3 * t + k));
    }
  }
  std::sort(keyed.begin(), keyed.end());
  size_t unique = 0;
  for (size_t i = 0; i < keyed.size(); ++i)
    unique += i == 0 || keyed[i].first != keyed[i - 1].first;
  s.edges.reserve(2 * unique);
  s.tri_edges.resize(s.tris.size());
  for (size_t i = 0; i < keyed.size(); ++i) {
    if (i == 0 || keyed[i].first != keyed[i - 1].first) {
      const auto ends = edgeKeyVertices(keyed[i].first);
      s.edges.push_back(ends[0]);
      s.edges.push_back(ends[1]);
    }
    s.tri_edges[keyed[i].second] = uint32_t(s.edgeCount() - 1);
  }
  return s;
}

/// Steps of a length at a spacing (>= 1); as a double so that huge counts do not overflow.
inline double steps(double length, double spacing) {
  const double q = length / spacing;
  return q <= 1 || !std::isfinite(spacing) ? 1.0 : std::ceil(q);
}

/// Number of samples of `s` at `spacing` (as a double: it may be huge before the spacing grows).
double sampleCount(const Surface& s, double spacing) {
  double count = double(s.vertexCount());
  for (size_t e = 0; e < s.edgeCount(); ++e) count += steps(s.edgeLength(e), spacing) - 1;
  for (size_t t = 0; t < s.triangleCount(); ++t) {
    const double n = steps(s.longestEdge(t), spacing);
    count += (n - 1) * (n - 2) / 2;
  }
  return count;
}

/// How far `s`'s sample count at `spacing` exceeds `limit` (count / limit), or 1 when it fits
/// or is only its vertices.
double excessOver(const Surface& s, double spacing, double limit) {
  const double c = sampleCount(s, spacing);
  return c <= limit || c <= double(s.vertexCount()) ? 1.0 : c / limit;
}

/// `spacing` grown by the square root of the excess (the count falls like 1 / spacing^2, and by
/// at least 2 % a step) until excess(spacing) <= 1.
template <class Excess>
double growSpacing(double spacing, Excess&& excess) {
  for (int iteration = 0; iteration < 400 && std::isfinite(spacing); ++iteration) {
    const double e = excess(spacing);
    if (e <= 1.0) break;
    spacing *= std::max(1.02, std::sqrt(e));
  }
  return spacing;
}

/// Calls visit(point) for every sample of element `i` of `s` in the order of surfaceSamplePoints:
/// elements [0, V) are vertices, [V, V + E) edges, then triangles.
template <class Visit>
void forEachSample(const Surface& s, double spacing, size_t i, Visit&& visit) {
  const size_t nv = s.vertexCount(), ne = s.edgeCount();
  if (i < nv) {
    visit(s.vertex(uint32_t(i)));
    return;
  }
  if (i < nv + ne) {
    const size_t e = i - nv;
    const double* a = s.vertex(s.edges[2 * e]);
    const double* b = s.vertex(s.edges[2 * e + 1]);
    const size_t n = size_t(steps(s.edgeLength(e), spacing));
    for (size_t k = 1; k < n; ++k) {
      const double t = double(k) / double(n);
      const double p[3] = {a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]),
                           a[2] + t * (b[2] - a[2])};
      visit(p);
    }
    return;
  }
  const size_t t = i - nv - ne;
  const double* a = s.vertex(s.tris[3 * t]);
  const double* b = s.vertex(s.tris[3 * t + 1]);
  const double* c = s.vertex(s.tris[3 * t + 2]);
  const size_t n = size_t(steps(s.longestEdge(t), spacing));
  for (size_t j = 1; j + 1 < n; ++j) {
    for (size_t k = 1; j + k < n; ++k) {
      const double u = double(j) / double(n), w = double(k) / double(n);
      const double p[3] = {a[0] + u * (b[0] - a[0]) + w * (c[0] - a[0]),
                           a[1] + u * (b[1] - a[1]) + w * (c[1] - a[1]),
                           a[2] + u * (b[2] - a[2]) + w * (c[2] - a[2])};
      visit(p);
    }
  }
}

/// Per-query scratch: a stamp per triangle so that a triangle met in several cells is tested
/// once per query.
struct Scratch {
  std::vector<uint32_t> stamp;
  uint32_t query = 0;
};

/// Uniform grid of triangle references over the bounding box of a surface.
class TriangleGrid {
 public:
  explicit TriangleGrid(const Surface& s) {
    const size_t nt = s.triangleCount();
    tri_.resize(9 * nt);
    tri_input_ = s.tri_input;
    // The corners as floats: the surface's coordinates come from float positions
    // (TriangleMesh), so this loses nothing and halves the grid's largest array.
    for (size_t t = 0; t < nt; ++t)
      for (int k = 0; k < 3; ++k)
        for (int c = 0; c < 3; ++c) tri_[9 * t + 3 * k + c] = float(s.vertex(s.tris[3 * t + k])[c]);
    if (nt == 0) return;
    double extent[3];
    for (int k = 0; k < 3; ++k) {
      origin_[k] = s.bbox_min[k];
      extent[k] = s.bbox_max[k] - s.bbox_min[k];
    }
    // Cell size: the mean longest edge, so a triangle meets few cells and a cell holds few
    // triangles; grown while the grid would have more than ~8 cells per triangle or the
    // references would overflow 32 bits.
    double mean_edge = 0;
    for (size_t t = 0; t < nt; ++t) mean_edge += s.longestEdge(t);
    mean_edge /= double(nt);
    const double max_extent = std::max({extent[0], extent[1], extent[2]});
    double h = mean_edge;
    if (!(h > 0)) h = max_extent > 0 ? max_extent : 1.0;
    const double max_cells = 8.0 * double(nt) + 4096;
    auto cellsAt = [&](double size) {
      double cells = 1;
      for (int k = 0; k < 3; ++k) cells *= std::max(1.0, std::ceil(extent[k] / size));
      return cells;
    };
    auto referencesAt = [&](double size) {
      double refs = 0;
      for (size_t t = 0; t < nt; ++t) {
        double cells = 1;
        for (int k = 0; k < 3; ++k) {
          const float* c = &tri_[9 * t + k];
          cells *= std::floor((std::max({c[0], c[3], c[6]}) - origin_[k]) / size) -
                   std::floor((std::min({c[0], c[3], c[6]}) - origin_[k]) / size) + 1;
        }
        refs += cells;
      }
      return refs;
    };
    while (cellsAt(h) > max_cells) h *= 1.25;
    while (referencesAt(h) > 2e9) h *= 1.5;
    h_ = h;
    inv_h_ = 1.0 / h;
    for (int k = 0; k < 3; ++k) n_[k] = int(std::max(1.0, std::ceil(extent[k] / h)));
    const size_t cells = size_t(n_[0]) * size_t(n_[1]) * size_t(n_[2]);

    // Two passes (count, fill) over the cells each triangle's bounding box meets.
    cell_start_.assign(cells + 1, 0);
    auto forCells = [&](size_t t, auto&& f) {
      int lo[3], hi[3];
      for (int k = 0; k < 3; ++k) {
        const double a = tri_[9 * t + k], b = tri_[9 * t + 3 + k], c = tri_[9 * t + 6 + k];
        lo[k] = cellCoord(std::min({a, b, c}), k);
        hi[k] = cellCoord(std::max({a, b, c}), k);
      }
      for (int z = lo[2]; z <= hi[2]; ++z)
        for (int y = lo[1]; y <= hi[1]; ++y)
          for (int x = lo[0]; x <= hi[0]; ++x) f(cellIndex(x, y, z));
    };
    for (size_t t = 0; t < nt; ++t) forCells(t, [&](size_t c) { ++cell_start_[c + 1]; });
    for (size_t c = 0; c < cells; ++c) cell_start_[c + 1] += cell_start_[c];
    cell_tris_.resize(cell_start_[cells]);
    std::vector<uint32_t> cursor(cell_start_.begin(), cell_start_.end() - 1);
    for (size_t t = 0; t < nt; ++t)
      forCells(t, [&](size_t c) { cell_tris_[cursor[c]++] = uint32_t(t); });
  }

  bool empty() const { return tri_.empty(); }
  size_t triangleCount() const { return tri_.size() / 9; }

  /// Squared distance from p to the grid's triangle `t` (grid index, as `found` gives it).
  double distanceTo(const double p[3], uint32_t t) const {
    double tri[9], q[3];
    corners(t, tri);
    closestOnTriangle(p, tri, q);
    return dist2(p, q);
  }
  /// The corners of triangle t, a, b, c (xyz each).
  void corners(uint32_t t, double out[9]) const {
    const float* c = &tri_[9 * size_t(t)];
    for (int k = 0; k < 9; ++k) out[k] = c[k];
  }

  /// Squared distance from p to the surface; the closest point and its (input) triangle.
  /// `hint`, when not UINT32_MAX, is a (grid) triangle index tried first: a near one (the answer
  /// of a neighbouring query) makes the cell and box tests prune most of the search; the
  /// distance returned does not depend on it. `found` receives the grid index of the answer.
  double query(const double p[3], Scratch& scratch, double closest[3], uint32_t* triangle,
               uint32_t hint = UINT32_MAX, uint32_t* found = nullptr) const {
    if (empty()) return kInf;
    if (scratch.stamp.size() != triangleCount()) {
      scratch.stamp.assign(triangleCount(), 0);
      scratch.query = 0;
    }
    if (++scratch.query == 0) {  // wrapped: clear the stamps
      std::fill(scratch.stamp.begin(), scratch.stamp.end(), 0);
      scratch.query = 1;
    }
    const uint32_t q = scratch.query;
    int c[3];
    for (int k = 0; k < 3; ++k) c[k] = cellCoord(p[k], k);
    double best = kInf, best_point[3] = {0, 0, 0};
    uint32_t best_tri = 0;
    auto axisGap = [](double x, double lo, double hi) {
      return x < lo ? lo - x : (x > hi ? x - hi : 0.0);
    };
    auto visitCell = [&](int x, int y, int z) {
      // Skip a cell that lies wholly beyond the best distance found.
      const double gx = axisGap(p[0], origin_[0] + x * h_, origin_[0] + (x + 1) * h_);
      const double gy = axisGap(p[1], origin_[1] + y * h_, origin_[1] + (y + 1) * h_);
      const double gz = axisGap(p[2], origin_[2] + z * h_, origin_[2] + (z + 1) * h_);
      if (gx * gx + gy * gy + gz * gz > best) return;
      const size_t cell = cellIndex(x, y, z);
      for (uint32_t i = cell_start_[cell]; i < cell_start_[cell + 1]; ++i) {
        const uint32_t t = cell_tris_[i];
        if (scratch.stamp[t] == q) continue;
        scratch.stamp[t] = q;
        // The triangle's bounding box first: a cheap, exact pre-test.
        const float* c = &tri_[9 * size_t(t)];
        const double bx = axisGap(p[0], std::min({c[0], c[3], c[6]}), std::max({c[0], c[3], c[6]}));
        const double by = axisGap(p[1], std::min({c[1], c[4], c[7]}), std::max({c[1], c[4], c[7]}));
        const double bz = axisGap(p[2], std::min({c[2], c[5], c[8]}), std::max({c[2], c[5], c[8]}));
        if (bx * bx + by * by + bz * bz > best) continue;
        double tri[9], point[3];
        corners(t, tri);
        closestOnTriangle(p, tri, point);
        const double d = dist2(p, point);
        if (d < best || (d == best && t < best_tri)) {
          best = d;
          best_tri = t;
          std::copy(point, point + 3, best_point);
        }
      }
    };
    if (hint < triangleCount()) {
      scratch.stamp[hint] = q;
      double tri[9];
      corners(hint, tri);
      closestOnTriangle(p, tri, best_point);
      best = dist2(p, best_point);
      best_tri = hint;
    }
    const int max_ring = std::max({n_[0], n_[1], n_[2]});
    for (int r = 0; r <= max_ring; ++r) {
      int lo[3], hi[3];
      for (int k = 0; k < 3; ++k) {
        lo[k] = std::max(0, c[k] - r);
        hi[k] = std::min(n_[k] - 1, c[k] + r);
      }
      // The shell of the box: cells at Chebyshev distance exactly r from c.
      for (int z = lo[2]; z <= hi[2]; ++z) {
        const bool z_face = z == c[2] - r || z == c[2] + r;
        for (int y = lo[1]; y <= hi[1]; ++y) {
          if (z_face || y == c[1] - r || y == c[1] + r) {
            for (int x = lo[0]; x <= hi[0]; ++x) visitCell(x, y, z);
          } else {
            if (c[0] - r >= 0) visitCell(c[0] - r, y, z);
            if (r > 0 && c[0] + r < n_[0]) visitCell(c[0] + r, y, z);
          }
        }
      }
      // Distance to the nearest face of the searched box beyond which cells remain.
      double bound = kInf;
      for (int k = 0; k < 3; ++k) {
        if (lo[k] > 0) bound = std::min(bound, p[k] - (origin_[k] + lo[k] * h_));
        if (hi[k] < n_[k] - 1) bound = std::min(bound, origin_[k] + (hi[k] + 1) * h_ - p[k]);
      }
      if (bound == kInf) break;  // the whole grid was searched
      bound = std::max(bound, 0.0);
      if (best <= bound * bound) break;
    }
    if (closest) std::copy(best_point, best_point + 3, closest);
    if (triangle) *triangle = tri_input_[best_tri];
    if (found) *found = best_tri;
    return best;
  }

 private:
  int cellCoord(double x, int k) const {
    const double f = std::floor((x - origin_[k]) * inv_h_);
    if (!(f >= 0)) return 0;  // also NaN
    return f >= n_[k] - 1 ? n_[k] - 1 : int(f);
  }
  size_t cellIndex(int x, int y, int z) const {
    return (size_t(z) * size_t(n_[1]) + size_t(y)) * size_t(n_[0]) + size_t(x);
  }

  std::vector<float> tri_;  ///< 9 floats per triangle (exact: see the constructor)
  std::vector<uint32_t> tri_input_;
  double origin_[3] = {0, 0, 0};
  double h_ = 1, inv_h_ = 1;
  int n_[3] = {1, 1, 1};
  std::vector<uint32_t> cell_start_;
  std::vector<uint32_t> cell_tris_;
};

/// Per-element results of one side: distance sum and maximum over the element's samples.
struct SideResult {
  double max = 0;
  double mean = 0;
  size_t samples = 0;
  std::array<double, 3> at{0, 0, 0};  ///< the sample farthest from the other surface
};

/// Distances of the samples of `from` at `spacing` to `to`, per element. With `prune`, the
/// maximum only (no mean): the vertices are evaluated, then every edge and then every triangle
/// whose bound (see below) could raise the largest distance met so far by more than 1e-9 of
/// the diagonal; the others are skipped.
SideResult measureSide(const Surface& from, const TriangleGrid& to, double spacing,
                       unsigned max_threads, bool prune = false) {
  const size_t nv = from.vertexCount(), ne = from.edgeCount(), nt = from.triangleCount();
  const size_t elements = nv + ne + nt;
  // Per element: its largest distance and sample count, and the sum of its distances for the
  // mean (not with `prune`). Where the largest is reached is found again at the end, for the
  // one element that holds the answer (its evaluation is deterministic), rather than stored
  // for all (3 doubles per element).
  std::vector<double> sum(prune ? 0 : elements, 0.0), max(elements, 0.0);
  std::vector<uint32_t> count(elements, 0);
  struct Eval {
    double sum = 0, max = 0;
    uint32_t count = 0;
    std::array<double, 3> at{0, 0, 0};
  };

  const double total_samples = sampleCount(from, spacing);
  unsigned threads = 1;
  if (total_samples > 20000)
    threads =
        std::clamp(max_threads == 0 ? std::thread::hardware_concurrency() : max_threads, 1u, 8u);
  constexpr size_t kChunk = 256;
  // eval(i, scratch) for the elements [begin, end), in chunks over the threads (deterministic:
  // each element alone, its results stored at its index).
  auto run = [&](size_t begin_all, size_t end_all,
                 const std::function<void(size_t, Scratch&)>& eval) {
    std::atomic<size_t> next_chunk{begin_all};
    auto work = [&]() {
      Scratch scratch;
      for (;;) {
        const size_t begin = next_chunk.fetch_add(kChunk);
        if (begin >= end_all) break;
        for (size_t i = begin; i < std::min(end_all, begin + kChunk); ++i) eval(i, scratch);
      }
    };
    const unsigned k_threads = end_all - begin_all > kChunk ? threads : 1u;
    if (k_threads <= 1) {
      work();
    } else {
      std::vector<std::thread> pool;
      for (unsigned k = 0; k < k_threads; ++k) pool.emplace_back(work);
      for (std::thread& t : pool) t.join();
    }
  };
  // Every sample of element i.
  auto evalSampled = [&](size_t i, Scratch& scratch) {
    Eval e;
    uint32_t hint = UINT32_MAX;  // per element, so that threads do not change the result
    forEachSample(from, spacing, i, [&](const double* p) {
      const double d = std::sqrt(to.query(p, scratch, nullptr, nullptr, hint, &hint));
      e.sum += d;
      if (d > e.max || e.count == 0) e.at = {p[0], p[1], p[2]};
      e.max = std::max(e.max, d);
      ++e.count;
    });
    return e;
  };
  auto sampled = [&](size_t i, Scratch& scratch) {
    const Eval e = evalSampled(i, scratch);
    if (!prune) sum[i] = e.sum;
    max[i] = e.max;
    count[i] = e.count;
  };
  std::function<Eval(size_t, Scratch&)> evalTriangle;  // prune: a triangle's evaluated blocks
  // With prune: the triangle of `to` closest to each vertex of `from`, and the largest
  // distance met so far (the threshold an element must be able to raise).
  std::vector<uint32_t> nearest(prune ? nv : 0, 0);
  double threshold = 0;
  // The distance to one triangle of `to` is convex, so on a segment or a triangle of `from` it
  // is at most its largest value at the corners: the bound is the smallest such over the
  // corners' nearest triangles (and never above the Lipschitz bound, corner distance plus the
  // farthest corner). An element whose bound is within `slack` of the largest distance met
  // (vertices, then edges) cannot raise it by more than that and is skipped.
  const double slack = 1e-9 * from.diagonal();
  auto convexBound = [&](const uint32_t* corners, int n) {
    double bound = INFINITY;
    for (int k = 0; k < n; ++k) {
      double worst = 0;
      for (int j = 0; j < n; ++j)
        worst = std::max(worst, to.distanceTo(from.vertex(corners[j]), nearest[corners[k]]));
      bound = std::min(bound, std::sqrt(worst));
    }
    for (int k = 0; k < n; ++k) {
      double far = 0;
      for (int j = 0; j < n; ++j)
        far = std::max(far, dist2(from.vertex(corners[k]), from.vertex(corners[j])));
      bound = std::min(bound, max[corners[k]] + std::sqrt(far));
    }
    return bound;
  };
  if (!prune) {
    run(0, elements, sampled);
  } else {
    {  // vertices first, with their nearest triangles
      Scratch scratch;
      for (size_t v = 0; v < nv; ++v) {
        const double* p = from.vertex(uint32_t(v));
        uint32_t found = 0;
        const double d = std::sqrt(to.query(p, scratch, nullptr, nullptr, UINT32_MAX, &found));
        max[v] = d;
        count[v] = 1;
        nearest[v] = found;
      }
    }
    for (size_t v = 0; v < nv; ++v) threshold = std::max(threshold, max[v]);
    run(nv, nv + ne, [&](size_t i, Scratch& scratch) {
      if (convexBound(&from.edges[2 * (i - nv)], 2) > threshold + slack) sampled(i, scratch);
    });
    for (size_t e = nv; e < nv + ne; ++e) threshold = std::max(threshold, max[e]);
    // Triangles: their interior grid in blocks of kBlock x kBlock steps; a block is skipped
    // when the bound over the parallelogram of its four corner points (convex, so the same
    // bounds hold there) cannot raise the threshold, otherwise its samples are evaluated.
    evalTriangle = [&](size_t i, Scratch& scratch) {
      constexpr size_t kBlock = 6;
      Eval e;
      const size_t t = i - nv - ne;
      const uint32_t* corners = &from.tris[3 * t];
      if (!(convexBound(corners, 3) > threshold + slack)) return e;
      const double* a = from.vertex(corners[0]);
      const double* b = from.vertex(corners[1]);
      const double* c = from.vertex(corners[2]);
      const size_t n = size_t(steps(from.longestEdge(t), spacing));
      auto point = [&](size_t j, size_t k, double p[3]) {
        const double u = double(j) / double(n), w = double(k) / double(n);
        for (int x = 0; x < 3; ++x) p[x] = a[x] + u * (b[x] - a[x]) + w * (c[x] - a[x]);
      };
      double m = 0;
      size_t n_eval = 0, best_j = 0, best_k = 0;
      std::array<double, 3> at{0, 0, 0};
      uint32_t hint = UINT32_MAX;
      for (size_t j0 = 1; j0 + 1 < n; j0 += kBlock) {
        for (size_t k0 = 1; j0 + k0 + 1 <= n; k0 += kBlock) {
          const size_t j1 = std::min(j0 + kBlock - 1, n - 2);
          const size_t k1 = std::min(k0 + kBlock - 1, n - 1 - j0);
          bool evaluate = true;
          if (j1 > j0 || k1 > k0) {
            double q[4][3];
            point(j0, k0, q[0]);
            point(j1, k0, q[1]);
            point(j0, k1, q[2]);
            point(j1, k1, q[3]);
            uint32_t near[4];
            double d[4];
            for (int x = 0; x < 4; ++x)
              d[x] = std::sqrt(to.query(q[x], scratch, nullptr, nullptr, hint, &near[x]));
            double bound = INFINITY;
            for (int x = 0; x < 4; ++x) {
              double worst = 0, far = 0;
              for (int y = 0; y < 4; ++y) {
                worst = std::max(worst, to.distanceTo(q[y], near[x]));
                far = std::max(far, dist2(q[x], q[y]));
              }
              bound = std::min({bound, std::sqrt(worst), d[x] + std::sqrt(far)});
            }
            evaluate = bound > threshold + slack;
          }
          if (!evaluate) continue;
          for (size_t j = j0; j <= j1; ++j)
            for (size_t k = k0; k <= k1 && j + k + 1 <= n; ++k) {
              double p[3];
              point(j, k, p);
              const double dd = std::sqrt(to.query(p, scratch, nullptr, nullptr, hint, &hint));
              // The first sample in the full order (j, then k) among the largest.
              if (n_eval == 0 || dd > m ||
                  (dd == m && std::tie(j, k) < std::tie(best_j, best_k))) {
                m = dd;
                best_j = j;
                best_k = k;
                at = {p[0], p[1], p[2]};
              }
              ++n_eval;
            }
        }
      }
      e.max = m;
      e.at = at;
      e.count = uint32_t(n_eval);
      return e;
    };
    run(nv + ne, elements, [&](size_t i, Scratch& scratch) {
      const Eval e = evalTriangle(i, scratch);
      max[i] = e.max;
      count[i] = e.count;
    });
  }

  SideResult r;
  size_t best = SIZE_MAX;  // the element whose farthest sample is r.at
  for (size_t i = 0; i < elements; ++i) {
    if (count[i] > 0 && (max[i] > r.max || r.samples == 0)) best = i;
    r.max = std::max(r.max, max[i]);
    r.samples += count[i];
  }
  if (best != SIZE_MAX) {
    Scratch scratch;
    if (prune && best < nv)
      r.at = {from.vertex(uint32_t(best))[0], from.vertex(uint32_t(best))[1],
              from.vertex(uint32_t(best))[2]};
    else if (prune && best >= nv + ne)
      r.at = evalTriangle(best, scratch).at;
    else
      r.at = evalSampled(best, scratch).at;
  }
  if (prune) {
    r.samples = size_t(total_samples);
    r.mean = std::numeric_limits<double>::quiet_NaN();
    return r;
  }
  // Area-weighted mean of the per-triangle means; plain mean if the area is zero. Within a
  // triangle of n grid steps the samples carry the weights of the trapezoid rule on its
  // barycentric grid (interior 1, corner 1/6, edge 1/2 per grid step: an edge's (n - 1) / 2 is
  // spread over its own points, or given to its ends when it has none); they sum to n^2 / 2.
  double weighted = 0, area = 0;
  for (size_t t = 0; t < nt; ++t) {
    const double n = steps(from.longestEdge(t), spacing);
    double s = sum[nv + ne + t];
    for (int k = 0; k < 3; ++k) {
      const uint32_t va = from.tris[3 * t + (k + 1) % 3], vb = from.tris[3 * t + (k + 2) % 3];
      s += sum[from.tris[3 * t + k]] / 6;
      const size_t e = nv + from.tri_edges[3 * t + k];  // the edge (va, vb)
      const double edge_weight = (n - 1) / 2;
      if (count[e] > 0)
        s += sum[e] * edge_weight / double(count[e]);
      else
        s += (sum[va] + sum[vb]) * edge_weight / 2;
    }
    s /= n * n / 2;
    const double a = from.area(t);
    weighted += a * s;
    area += a;
  }
  if (area > 0) {
    r.mean = weighted / area;
  } else {
    double s = 0;
    for (size_t i = 0; i < elements; ++i) s += sum[i];
    r.mean = r.samples > 0 ? s / double(r.samples) : 0.0;
  }
  return r;
}

}  // namespace

struct SurfaceClosestPoint::Impl {
  explicit Impl(const TriangleMesh& mesh) : grid(makeSurface(mesh)) {}
  TriangleGrid grid;
  Scratch scratch;
  // The triangle of the last answer, tried first by the next query: callers ask for points
  // near each other in turn (the samples of one triangle), and a near first answer lets the
  // cell and box tests prune most of the search.
  uint32_t last = UINT32_MAX;
};

SurfaceClosestPoint::SurfaceClosestPoint(const TriangleMesh& surface)
    : impl_(std::make_unique<Impl>(surface)) {}
SurfaceClosestPoint::~SurfaceClosestPoint() = default;
SurfaceClosestPoint::SurfaceClosestPoint(SurfaceClosestPoint&&) noexcept = default;
SurfaceClosestPoint& SurfaceClosestPoint::operator=(SurfaceClosestPoint&&) noexcept = default;

bool SurfaceClosestPoint::empty() const { return impl_->grid.empty(); }

double SurfaceClosestPoint::distance(const double p[3], double closest[3], uint32_t* triangle) {
  return std::sqrt(
      impl_->grid.query(p, impl_->scratch, closest, triangle, impl_->last, &impl_->last));
}

void visitSurfaceSamples(const TriangleMesh& surface, double spacing,
                         const std::function<void(const double*)>& visit) {
  const Surface s = makeSurface(surface);
  if (!(spacing > 0)) spacing = kInf;
  const size_t elements = s.vertexCount() + s.edgeCount() + s.triangleCount();
  for (size_t i = 0; i < elements; ++i) forEachSample(s, spacing, i, visit);
}

std::vector<double> surfaceSamplePoints(const TriangleMesh& surface, double spacing) {
  const Surface s = makeSurface(surface);
  if (!(spacing > 0)) spacing = kInf;
  // Counted first, so that the list is made at its size (grown by doubling, it peaked at three
  // times its size while it was copied: the fitting's largest allocation on large inputs).
  const size_t elements = s.vertexCount() + s.edgeCount() + s.triangleCount();
  size_t count = 0;
  for (size_t i = 0; i < elements; ++i)
    forEachSample(s, spacing, i, [&](const double*) { ++count; });
  std::vector<double> out;
  out.reserve(3 * count);
  for (size_t i = 0; i < elements; ++i)
    forEachSample(s, spacing, i, [&](const double* p) { out.insert(out.end(), p, p + 3); });
  return out;
}

SurfaceDistance surfaceDistance(const TriangleMesh& a, const TriangleMesh& b,
                                const SurfaceDistanceOptions& options) {
  const Surface sa = makeSurface(a), sb = makeSurface(b);
  SurfaceDistance r;
  r.diagonal = sa.diagonal();
  if (sa.triangleCount() == 0 || sb.triangleCount() == 0) {
    r.a_to_b = r.b_to_a = r.hausdorff = r.mean_a_to_b = r.mean_b_to_a = kInf;
    return r;
  }

  // Spacing: the option or 0.1 % of the larger diagonal, grown (by the square root of the excess,
  // as the count falls like 1 / spacing^2) until both sides respect max_samples or sample only
  // their vertices.
  double spacing = options.sample_spacing > 0
                       ? options.sample_spacing
                       : 1e-3 * std::max(sa.diagonal(), sb.diagonal());
  if (!(spacing > 0) || !std::isfinite(spacing)) spacing = kInf;
  const double limit = double(std::max<size_t>(options.max_samples, 1));
  spacing = growSpacing(spacing, [&](double h) {
    return std::max(excessOver(sa, h, limit), excessOver(sb, h, limit));
  });
  r.spacing = spacing;

  // A side of more samples than mean_samples: its maximum from the pruned evaluation, its mean
  // from a coarser sampling of at most that many.
  const double mean_limit = double(std::max<size_t>(options.mean_samples, 1));
  auto side = [&](const Surface& from, const TriangleGrid& to) {
    if (!std::isfinite(spacing) || sampleCount(from, spacing) <= mean_limit)
      return measureSide(from, to, spacing, options.threads);
    SideResult r = measureSide(from, to, spacing, options.threads, true);
    const double coarse =
        growSpacing(spacing, [&](double h) { return excessOver(from, h, mean_limit); });
    r.mean = measureSide(from, to, coarse, options.threads).mean;
    return r;
  };
  // Each grid only while it is measured against (on a large input, its grid and the per-element
  // results of its own side are the two largest parts of the measurement).
  SideResult ab, ba;
  {
    const TriangleGrid grid_b(sb);
    ab = side(sa, grid_b);
  }
  {
    const TriangleGrid grid_a(sa);
    ba = side(sb, grid_a);
  }
  r.a_to_b = ab.max;
  r.b_to_a = ba.max;
  r.hausdorff = std::max(ab.max, ba.max);
  r.mean_a_to_b = ab.mean;
  r.mean_b_to_a = ba.mean;
  r.a_to_b_at = ab.at;
  r.b_to_a_at = ba.at;
  r.samples_a = ab.samples;
  r.samples_b = ba.samples;
  return r;
}

TriangleMesh boundarySurface(const TetMesh& mesh) {
  const std::vector<BoundaryFace> faces = extractBoundary(mesh);
  const size_t nv = mesh.vertexCount();
  std::vector<uint32_t> compact(nv, UINT32_MAX);
  for (const BoundaryFace& f : faces)
    for (uint32_t v : f.v) compact[v] = 0;
  TriangleMesh out;
  size_t used = 0;
  for (size_t v = 0; v < nv; ++v) used += compact[v] != UINT32_MAX;
  out.positions.reserve(3 * used);
  uint32_t next = 0;
  for (size_t v = 0; v < nv; ++v) {
    if (compact[v] == UINT32_MAX) continue;
    compact[v] = next++;
    out.positions.insert(out.positions.end(), mesh.positions.begin() + 3 * v,
                         mesh.positions.begin() + 3 * v + 3);
  }
  out.triangles.reserve(3 * faces.size());
  for (const BoundaryFace& f : faces)
    for (uint32_t v : f.v) out.triangles.push_back(compact[v]);
  return out;
}

SurfaceDistance boundaryDistance(const TetMesh& a, const TetMesh& b,
                                 const SurfaceDistanceOptions& options) {
  return surfaceDistance(boundarySurface(a), boundarySurface(b), options);
}

namespace detail {
void closestPointOnTriangle(const double p[3], const double* tri, double out[3]) {
  closestOnTriangle(p, tri, out);
}
}  // namespace detail

}  // namespace tetlod::lod
