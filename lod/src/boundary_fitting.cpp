// Boundary fitting: in-plane moves of a level's boundary vertices towards the input's boundary
// (boundary_fitting.h).
#include "tetlod/lod/boundary_fitting.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "compressed_lists.h"
#include "slab_quality.h"
#include "tet_collapse.h"
#include "tetlod/lod/mesh_check.h"
#include "tetlod/lod/predicates.h"
#include "tetlod/lod/surface_distance.h"
#include "triangle_closest.h"

namespace tetlod::lod {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
using detail::Tri;

inline double dist(const double a[3], const double b[3]) {
  return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                   (a[2] - b[2]) * (a[2] - b[2]));
}

/// A uniform grid of the level's boundary triangles, updated when a vertex moves.
class FaceGrid {
 public:
  FaceGrid(const double lo[3], const double hi[3], double cell) : cell_(cell) {
    for (int k = 0; k < 3; ++k) {
      lo_[k] = lo[k];
      n_[k] = std::max(1, int(std::ceil((hi[k] - lo[k]) / cell)));
    }
    slot_.assign(size_t(n_[0]) * n_[1] * n_[2], kEmpty);
  }
  void range(const double bmin[3], const double bmax[3], int a[3], int b[3]) const {
    for (int k = 0; k < 3; ++k) {
      a[k] = index(k, bmin[k]);
      b[k] = index(k, bmax[k]);
    }
  }
  /// Stores triangle f (corners `tri`) in every cell it meets (a long sloped triangle meets
  /// far fewer cells than its bounding box; the cells' boxes are grown a little, so that no
  /// cell it meets is missed by rounding).
  void insert(uint32_t f, const double tri[9]) {
    forCellsMet(tri, [&](size_t cell) {
      if (slot_[cell] == kEmpty) {
        slot_[cell] = uint32_t(lists_.size());
        lists_.emplace_back();
      }
      lists_[slot_[cell]].push_back(f);
    });
  }
  /// Takes triangle f out of the cells `insert` put it in (the same corners).
  void remove(uint32_t f, const double tri[9]) {
    forCellsMet(tri, [&](size_t cell) {
      auto& c = lists_[slot_[cell]];
      c.erase(std::find(c.begin(), c.end(), f));
    });
  }
  /// Visits every triangle stored in the cells the box overlaps (a triangle may repeat).
  template <class Visit>
  void visitBox(const double bmin[3], const double bmax[3], Visit&& visit) const {
    int a[3], b[3];
    range(bmin, bmax, a, b);
    for (int i = a[0]; i <= b[0]; ++i)
      for (int j = a[1]; j <= b[1]; ++j)
        for (int k = a[2]; k <= b[2]; ++k)
          if (const uint32_t s = slot_[at(i, j, k)]; s != kEmpty)
            for (uint32_t f : lists_[s]) visit(f);
  }
  /// Visits the cells at Chebyshev distance exactly r from the cell of p; false when there are
  /// none left inside the grid. A cell farther from p than `*within` (read before each cell;
  /// the visitor may lower it) is skipped.
  template <class Visit>
  bool visitShell(const double p[3], int r, const double* within, Visit&& visit) const {
    int c[3];
    for (int k = 0; k < 3; ++k) c[k] = index(k, p[k]);
    bool any = false;
    for (int i = c[0] - r; i <= c[0] + r; ++i) {
      if (i < 0 || i >= n_[0]) continue;
      for (int j = c[1] - r; j <= c[1] + r; ++j) {
        if (j < 0 || j >= n_[1]) continue;
        const bool edge_ij = std::abs(i - c[0]) == r || std::abs(j - c[1]) == r;
        // On the shell's side faces every k; inside them only the two ends k = c +- r.
        const int step = edge_ij || r == 0 ? 1 : 2 * r;
        for (int k = c[2] - r; k <= c[2] + r; k += step) {
          if (k < 0 || k >= n_[2]) continue;
          any = true;
          if (r > 0 && cellDistance2(p, i, j, k) > *within * *within) continue;
          if (const uint32_t s = slot_[at(i, j, k)]; s != kEmpty)
            for (uint32_t f : lists_[s]) visit(f);
        }
      }
    }
    return any || r <= std::max({n_[0], n_[1], n_[2]});
  }
  double cell() const { return cell_; }

 private:
  // Squared distance from p to the box of cell (i, j, k); 0 inside it. The cells at the grid's
  // edges reach to infinity outwards (index clamps points beyond the grid into them).
  double cellDistance2(const double p[3], int i, int j, int k) const {
    const int c[3] = {i, j, k};
    double sum = 0;
    for (int a = 0; a < 3; ++a) {
      const double lo = c[a] == 0 ? -kInf : lo_[a] + c[a] * cell_;
      const double hi = c[a] == n_[a] - 1 ? kInf : lo_[a] + (c[a] + 1) * cell_;
      const double gap = p[a] < lo ? lo - p[a] : (p[a] > hi ? p[a] - hi : 0.0);
      sum += gap * gap;
    }
    return sum;
  }
  template <class Visit>
  void forCellsMet(const double tri[9], Visit&& visit) const {
    double bmin[3], bmax[3];
    for (int k = 0; k < 3; ++k) {
      bmin[k] = std::min({tri[k], tri[3 + k], tri[6 + k]});
      bmax[k] = std::max({tri[k], tri[3 + k], tri[6 + k]});
    }
    int a[3], b[3];
    range(bmin, bmax, a, b);
    const double half = 0.5 * cell_ * (1 + 1e-6);
    for (int i = a[0]; i <= b[0]; ++i)
      for (int j = a[1]; j <= b[1]; ++j)
        for (int k = a[2]; k <= b[2]; ++k) {
          // The cells at the grid's edges also hold what lies beyond it (index clamps).
          const bool edge =
              i == 0 || j == 0 || k == 0 || i == n_[0] - 1 || j == n_[1] - 1 || k == n_[2] - 1;
          const double centre[3] = {lo_[0] + (i + 0.5) * cell_, lo_[1] + (j + 0.5) * cell_,
                                    lo_[2] + (k + 0.5) * cell_};
          if (edge || triangleMeetsCube(tri, centre, half)) visit(at(i, j, k));
        }
  }
  // Separating-axis test of a triangle against the cube of half side `half` around `centre`:
  // false only when an axis separates them (the cube's normals, the triangle's normal, and
  // the nine products of its edges with the cube's axes).
  static bool triangleMeetsCube(const double tri[9], const double centre[3], double half) {
    double v[3][3];
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) v[i][k] = tri[3 * i + k] - centre[k];
    auto separates = [&](const double axis[3]) {
      double lo = kInf, hi = -kInf;
      for (int i = 0; i < 3; ++i) {
        const double p = axis[0] * v[i][0] + axis[1] * v[i][1] + axis[2] * v[i][2];
        lo = std::min(lo, p);
        hi = std::max(hi, p);
      }
      const double r = half * (std::abs(axis[0]) + std::abs(axis[1]) + std::abs(axis[2]));
      return lo > r || hi < -r;
    };
    for (int k = 0; k < 3; ++k) {
      const double axis[3] = {double(k == 0), double(k == 1), double(k == 2)};
      if (separates(axis)) return false;
    }
    double e[3][3];
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) e[i][k] = v[(i + 1) % 3][k] - v[i][k];
    const double n[3] = {e[0][1] * e[1][2] - e[0][2] * e[1][1],
                         e[0][2] * e[1][0] - e[0][0] * e[1][2],
                         e[0][0] * e[1][1] - e[0][1] * e[1][0]};
    if (separates(n)) return false;
    for (int i = 0; i < 3; ++i) {
      // e_i x x, e_i x y, e_i x z.
      const double ax[3] = {0, e[i][2], -e[i][1]};
      const double ay[3] = {-e[i][2], 0, e[i][0]};
      const double az[3] = {e[i][1], -e[i][0], 0};
      if (separates(ax) || separates(ay) || separates(az)) return false;
    }
    return true;
  }

  int index(int k, double x) const {
    const double t = std::floor((x - lo_[k]) / cell_);
    if (!(t >= 0)) return 0;
    return int(std::min<double>(t, n_[k] - 1));
  }
  size_t at(int i, int j, int k) const { return (size_t(i) * n_[1] + j) * n_[2] + k; }
  double lo_[3];
  int n_[3];
  double cell_;
  // Per cell the index of its list, or kEmpty: the surface meets few of the box's cells, and
  // an empty list per cell was 24 bytes each (the fitting's largest part at 2 x 2 x 2).
  static constexpr uint32_t kEmpty = UINT32_MAX;
  std::vector<uint32_t> slot_;
  std::vector<std::vector<uint32_t>> lists_;
};

struct Fitter {
  const BoundaryFittingOptions& opt;
  BoundaryFittingStats& st;
  std::vector<double> pos;  // the level's vertices (float values as doubles)
  const uint32_t* tets = nullptr;  // the level's (its connectivity does not change)
  std::vector<Tri> faces;  // the level's boundary triangles, outward
  detail::Csr vertex_tets, vertex_faces;
  std::vector<uint8_t> movable;
  SurfaceClosestPoint input_surface;
  double spacing = 0;
  // Input samples: position, distance to the level's boundary, and the triangle it is nearest.
  std::vector<double> samples;
  std::vector<double> sample_dist;
  std::vector<uint32_t> sample_face;
  std::vector<std::vector<uint32_t>> face_samples;
  std::vector<double> face_max;  // largest distance of a triangle's own samples to the input
  std::vector<std::array<double, 4>> sphere;  // a ball around each triangle: centre, radius
  std::unique_ptr<FaceGrid> grid;
  std::vector<uint32_t> stamp;
  uint32_t stamp_now = 0;
  std::vector<uint8_t> excluded;
  // evaluate's scratch: per input sample its distance, triangle (UINT32_MAX: another than v's)
  // and closest point.
  std::vector<double> near_best, near_closest;
  std::vector<uint32_t> near_face;

  Fitter(const BoundaryFittingOptions& o, BoundaryFittingStats& s, const TriangleMesh& input)
      : opt(o), st(s), input_surface(input) {}

  const double* P(uint32_t v) const { return &pos[3 * size_t(v)]; }

  void faceBox(uint32_t f, double bmin[3], double bmax[3]) const {
    for (int k = 0; k < 3; ++k) {
      bmin[k] = kInf;
      bmax[k] = -kInf;
    }
    for (uint32_t v : faces[f])
      for (int k = 0; k < 3; ++k) {
        bmin[k] = std::min(bmin[k], P(v)[k]);
        bmax[k] = std::max(bmax[k], P(v)[k]);
      }
  }
  void triangle(uint32_t f, double tri[9]) const {
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) tri[3 * i + k] = P(faces[f][i])[k];
  }
  void updateSphere(uint32_t f) {
    auto& b = sphere[f];
    for (int k = 0; k < 3; ++k)
      b[k] = (P(faces[f][0])[k] + P(faces[f][1])[k] + P(faces[f][2])[k]) / 3;
    b[3] = 0;
    for (uint32_t v : faces[f]) b[3] = std::max(b[3], dist(b.data(), P(v)));
    b[3] *= 1 + 1e-12;
  }
  /// A lower bound of the distance from p to triangle f.
  double lowerBound(uint32_t f, const double p[3]) const {
    return dist(sphere[f].data(), p) - sphere[f][3];
  }
  double faceDistance(uint32_t f, const double p[3], double closest[3]) const {
    double tri[9];
    triangle(f, tri);
    detail::closestPointOnTriangle(p, tri, closest);
    return dist(p, closest);
  }

  /// Distance from p to the level's boundary without the excluded triangles, when it is below
  /// `limit` (else kInf); the triangle in `face`. With `enough` >= 0 the search ends at the
  /// first triangle found within `enough` of p, whose distance is returned (for a caller that
  /// only asks whether the distance exceeds `enough`); the distance and triangle are then not
  /// the nearest ones.
  /// `hint`, with `enough`: a triangle tried first; when it is within `enough` the search ends
  /// there.
  double nearestFace(const double p[3], double limit, uint32_t* face, double enough = -1,
                     uint32_t hint = UINT32_MAX) {
    double closest[3];
    if (hint != UINT32_MAX && enough >= 0 && !excluded[hint]) {
      const double d = faceDistance(hint, p, closest);
      if (d <= enough) {
        if (face) *face = hint;
        return d <= limit ? d : kInf;
      }
    }
    ++stamp_now;
    double best = kInf;
    uint32_t best_f = UINT32_MAX;
    const double c = grid->cell();
    for (int r = 0;; ++r) {
      const bool more = grid->visitShell(p, r, &best, [&](uint32_t f) {
        if (stamp[f] == stamp_now) return;
        stamp[f] = stamp_now;
        if (excluded[f] || best <= enough) return;
        if (lowerBound(f, p) > best) return;
        const double d = faceDistance(f, p, closest);
        if (d < best || (d == best && f < best_f)) {
          best = d;
          best_f = f;
        }
      });
      // Triangles not seen yet lie in cells r + 1 or more away: at least r * cell from p.
      if (best <= r * c || r * c > limit || !more || best <= enough) break;
    }
    if (face) *face = best_f;
    return best <= limit ? best : kInf;
  }

  /// The largest distance of triangle f's samples to the input, and where (sample, closest).
  /// Stops at the first sample farther than `limit` (returning its distance, above the limit).
  double faceError(uint32_t f, double* worst_sample, double* worst_closest,
                   double limit = kInf) {
    double tri[9];
    triangle(f, tri);
    double longest = 0;
    for (int i = 0; i < 3; ++i)
      longest = std::max(longest, dist(tri + 3 * i, tri + 3 * ((i + 1) % 3)));
    const int n = std::clamp(int(std::ceil(longest / spacing)), 1, opt.max_triangle_steps);
    double best = 0;
    double q[3], c[3];
    for (int i = 0; i <= n; ++i)
      for (int j = 0; i + j <= n; ++j) {
        const double u = double(i) / n, w = double(j) / n, t = 1.0 - u - w;
        for (int k = 0; k < 3; ++k) q[k] = t * tri[k] + u * tri[3 + k] + w * tri[6 + k];
        const double d = input_surface.distance(q, c);
        if (d > best) {
          best = d;
          if (worst_sample) std::copy(q, q + 3, worst_sample);
          if (worst_closest) std::copy(c, c + 3, worst_closest);
          if (best > limit) return best;
        }
      }
    return best;
  }

  double vertexError(uint32_t v) const {
    double e = 0;
    for (const uint32_t* f = vertex_faces.begin(v); f != vertex_faces.end(v); ++f) {
      e = std::max(e, face_max[*f]);
      for (uint32_t s : face_samples[*f]) e = std::max(e, sample_dist[s]);
    }
    return e;
  }

  double globalError() const {
    double e = 0;
    for (double d : face_max) e = std::max(e, d);
    for (double d : sample_dist) e = std::max(e, d);
    return e;
  }

  void assign(uint32_t s, uint32_t f, double d) {
    if (sample_face[s] != UINT32_MAX) {
      auto& list = face_samples[sample_face[s]];
      list.erase(std::find(list.begin(), list.end(), s));
    }
    sample_face[s] = f;
    sample_dist[s] = d;
    if (f != UINT32_MAX) face_samples[f].push_back(s);
  }

  struct Local {
    double max = 0, power = 0;
    double worst_from[3] = {0, 0, 0}, worst_to[3] = {0, 0, 0};  // the worst pair
  };

  /// The vertex's objective at its current position over its triangles' samples and the input
  /// samples `near` (whose distance to the other triangles is `other`). It stops as soon as the
  /// maximum exceeds `abort_above` (such a position cannot be better): L.max is then above it
  /// and the rest of L is partial.
  /// The input samples are measured first: they need no search of the input (a distance to
  /// each of v's triangles), and most candidate positions that lose, lose there, so that the
  /// sampling of v's triangles against the input is skipped for them. The objective is then
  /// summed in the order triangles, then input samples, as if measured in that order.
  Local evaluate(uint32_t v, const std::vector<uint32_t>& near, const std::vector<double>& other,
                 double abort_above = kInf) {
    Local L;
    near_best.resize(near.size());
    near_face.resize(near.size());
    near_closest.resize(3 * near.size());
    for (size_t i = 0; i < near.size(); ++i) {
      const double* p = &samples[3 * size_t(near[i])];
      double best = other[i];
      uint32_t best_f = UINT32_MAX;  // UINT32_MAX: one of the other triangles
      double* best_c = &near_closest[3 * i];
      double c[3];
      for (const uint32_t* f = vertex_faces.begin(v); f != vertex_faces.end(v); ++f) {
        if (lowerBound(*f, p) >= best) continue;
        const double d = faceDistance(*f, p, c);
        if (d < best) {
          best = d;
          best_f = *f;
          std::copy(c, c + 3, best_c);
        }
      }
      if (best > abort_above) {
        L.max = best;
        return L;
      }
      near_best[i] = best;
      near_face[i] = best_f;
    }
    double from[3], to[3];
    for (const uint32_t* f = vertex_faces.begin(v); f != vertex_faces.end(v); ++f) {
      // A face past abort_above ends the evaluation below, so its sampling may stop there.
      const double e = faceError(*f, from, to, abort_above);
      L.power += e * e * e * e;
      if (e > L.max) {
        L.max = e;
        std::copy(from, from + 3, L.worst_from);
        std::copy(to, to + 3, L.worst_to);
        if (L.max > abort_above) return L;
      }
    }
    for (size_t i = 0; i < near.size(); ++i) {
      const double best = near_best[i];
      L.power += best * best * best * best;
      if (best > L.max && near_face[i] != UINT32_MAX) {
        L.max = best;
        std::copy(&near_closest[3 * i], &near_closest[3 * i] + 3, L.worst_from);
        const double* p = &samples[3 * size_t(near[i])];
        std::copy(p, p + 3, L.worst_to);
      } else if (best > L.max) {
        L.max = best;  // served by another triangle: no direction from it
      }
    }
    return L;
  }

  /// The smallest dihedral angle of the tets around v, or -1 when one is not positive.
  double starQuality(uint32_t v) const {
    double q = 180;
    for (const uint32_t* t = vertex_tets.begin(v); t != vertex_tets.end(v); ++t) {
      const uint32_t* c = &tets[4 * size_t(*t)];
      if (orient3d(P(c[0]), P(c[1]), P(c[2]), P(c[3])) <= 0) return -1;
      q = std::min(q, detail::minDihedralDeg(P(c[0]), P(c[1]), P(c[2]), P(c[3])));
    }
    return q;
  }

  bool boundaryIntersects(uint32_t v) {
    const uint32_t* fb = vertex_faces.begin(v);
    const uint32_t* fe = vertex_faces.end(v);
    for (const uint32_t* f = fb; f != fe; ++f) {
      for (const uint32_t* g = f + 1; g != fe; ++g)
        if (detail::trianglesIntersect(pos.data(), faces[*f], faces[*g])) return true;
      double bmin[3], bmax[3];
      faceBox(*f, bmin, bmax);
      ++stamp_now;
      bool hit = false;
      grid->visitBox(bmin, bmax, [&](uint32_t g) {
        if (hit || stamp[g] == stamp_now || excluded[g]) return;
        stamp[g] = stamp_now;
        double gmin[3], gmax[3];
        faceBox(g, gmin, gmax);
        for (int k = 0; k < 3; ++k)
          if (gmax[k] < bmin[k] || gmin[k] > bmax[k]) return;
        if (detail::trianglesIntersect(pos.data(), faces[*f], faces[g])) hit = true;
      });
      if (hit) return true;
    }
    return false;
  }

  /// Tries the moves of v; true when one was taken.
  bool fitVertex(uint32_t v) {
    // The triangles around v leave the grid's queries; their input samples get their distance
    // to the rest of the boundary.
    for (const uint32_t* f = vertex_faces.begin(v); f != vertex_faces.end(v); ++f) excluded[*f] = 1;
    std::vector<uint32_t> near;
    for (const uint32_t* f = vertex_faces.begin(v); f != vertex_faces.end(v); ++f)
      near.insert(near.end(), face_samples[*f].begin(), face_samples[*f].end());
    std::sort(near.begin(), near.end());
    const double e0 = vertexError(v);
    // Input samples whose distance to the other triangles is small cannot become the vertex's
    // worst: they are left out of the comparison (not out of the reassignment below).
    std::vector<uint32_t> relevant;
    std::vector<double> other;
    uint32_t last = UINT32_MAX;  // the triangle found for the previous sample (a near one)
    for (uint32_t sample : near) {
      // Only whether the distance exceeds 0.3 * e0 matters for the others: the search may stop
      // at a triangle within that, the last one found tried first.
      const double d = nearestFace(&samples[3 * size_t(sample)], 4.0 * e0 + 4.0 * spacing, &last,
                                   0.3 * e0, last);
      if (d > 0.3 * e0) {
        relevant.push_back(sample);
        other.push_back(d);
      }
    }
    const double old[3] = {pos[3 * v], pos[3 * v + 1], pos[3 * v + 2]};
    const Local base = evaluate(v, relevant, other);
    const double quality0 = starQuality(v);
    const double floor_deg = std::min(quality0, opt.min_dihedral_deg);

    // Towards the worst pair first; the fixed directions only when none of those is taken.
    std::vector<std::array<double, 2>> toward, around;
    const double dx = base.worst_to[0] - base.worst_from[0];
    const double dy = base.worst_to[1] - base.worst_from[1];
    if (std::hypot(dx, dy) > 1e-9 * spacing)
      for (double f : {2.0, 1.0, 0.5, 0.25}) toward.push_back({f * dx, f * dy});
    for (double f : {0.5, 0.2})
      for (int k = 0; k < 8; ++k) {
        const double a = k * M_PI / 4;
        around.push_back({f * base.max * std::cos(a), f * base.max * std::sin(a)});
      }
    Local best = base;
    std::array<double, 2> best_at = {old[0], old[1]};
    bool found = false;
    for (const auto* moves : {&toward, &around}) {
      if (found) break;
      for (const auto& m : *moves) {
        const double x = double(float(old[0] + m[0])), y = double(float(old[1] + m[1]));
        if (x == old[0] && y == old[1]) continue;
        pos[3 * v] = x;
        pos[3 * v + 1] = y;
        for (const uint32_t* f = vertex_faces.begin(v); f != vertex_faces.end(v); ++f)
          updateSphere(*f);
        const double q = starQuality(v);
        bool ok = true;
        if (q < 0) {
          ++st.rejected_inverted;
          ok = false;
        } else if (q < floor_deg) {
          ++st.rejected_quality;
          ok = false;
        }
        Local L;
        if (ok) {
          L = evaluate(v, relevant, other, best.max);
          const bool better = L.max < best.max * (1 - 1e-6) ||
                              (L.max <= best.max && L.power < best.power * (1 - 1e-3));
          if (!better) ok = false;
        }
        if (ok && boundaryIntersects(v)) {
          ++st.rejected_intersection;
          ok = false;
        }
        if (ok) {
          best = L;
          best_at = {x, y};
          found = true;
        }
      }
    }
    pos[3 * v] = old[0];
    pos[3 * v + 1] = old[1];
    for (const uint32_t* f = vertex_faces.begin(v); f != vertex_faces.end(v); ++f) {
      updateSphere(*f);
      excluded[*f] = 0;  // the candidates are done: queries see every triangle again
    }
    if (found) {
      // Take the move: the triangles leave the grid at their old place and come back at the new.
      double tri[9];
      for (const uint32_t* f = vertex_faces.begin(v); f != vertex_faces.end(v); ++f) {
        triangle(*f, tri);
        grid->remove(*f, tri);
      }
      pos[3 * v] = best_at[0];
      pos[3 * v + 1] = best_at[1];
      for (const uint32_t* f = vertex_faces.begin(v); f != vertex_faces.end(v); ++f) {
        updateSphere(*f);
        triangle(*f, tri);
        grid->insert(*f, tri);
        face_max[*f] = faceError(*f, nullptr, nullptr);
      }
      // Every input sample of the old triangles is assigned again (exactly: nearest of all).
      for (size_t i = 0; i < near.size(); ++i) {
        uint32_t f = UINT32_MAX;
        const double dd = nearestFace(&samples[3 * size_t(near[i])], kInf, &f);
        assign(near[i], f, dd);
      }
      ++st.moves;
    }
    return found;
  }
};

}  // namespace

Status fitLevelBoundary(const TetMesh& input, TetMesh& level, const BoundaryFittingOptions& options,
                        BoundaryFittingStats* stats_out) {
  BoundaryFittingStats stats;
  const TriangleMesh input_boundary = boundarySurface(input);
  if (input_boundary.triangleCount() == 0)
    return Status(StatusCode::kInvalidArgument, "boundary fitting: the input has no boundary");
  Fitter fit(options, stats, input_boundary);
  fit.pos.assign(level.positions.begin(), level.positions.end());
  fit.tets = level.tets.data();
  const size_t nv = level.vertexCount(), nt = level.tetCount();
  for (size_t t = 0; t < nt; ++t) {
    const uint32_t* c = &fit.tets[4 * t];
    if (orient3d(fit.P(c[0]), fit.P(c[1]), fit.P(c[2]), fit.P(c[3])) <= 0)
      return Status(StatusCode::kInvalidArgument,
                    "boundary fitting: tet " + std::to_string(t) + " of the level is not positive");
  }
  for (const BoundaryFace& b : extractBoundary(level)) fit.faces.push_back(b.v);
  if (fit.faces.empty())
    return Status(StatusCode::kInvalidArgument, "boundary fitting: the level has no boundary");
  std::vector<std::pair<uint32_t, uint32_t>> pairs;
  pairs.reserve(4 * nt);
  for (size_t t = 0; t < nt; ++t)
    for (int k = 0; k < 4; ++k) pairs.push_back({fit.tets[4 * t + k], uint32_t(t)});
  fit.vertex_tets.build(nv, pairs);
  pairs.clear();
  for (size_t f = 0; f < fit.faces.size(); ++f)
    for (uint32_t v : fit.faces[f]) pairs.push_back({v, uint32_t(f)});
  fit.vertex_faces.build(nv, pairs);
  std::vector<std::pair<uint32_t, uint32_t>>().swap(pairs);  // 32 bytes a tet, not needed again
  fit.movable.assign(nv, 0);
  for (size_t v = 0; v < nv; ++v)
    for (const uint32_t* f = fit.vertex_faces.begin(v); f != fit.vertex_faces.end(v); ++f) {
      const Tri& tri = fit.faces[*f];
      if (!(fit.P(tri[0])[2] == fit.P(tri[1])[2] && fit.P(tri[1])[2] == fit.P(tri[2])[2]))
        fit.movable[v] = 1;
    }
  for (uint8_t m : fit.movable) stats.movable_vertices += m;

  // Bounds, spacing and the grid of the level's triangles.
  double lo[3] = {kInf, kInf, kInf}, hi[3] = {-kInf, -kInf, -kInf};
  auto extend = [&](const std::vector<float>& p) {
    for (size_t i = 0; i + 2 < p.size(); i += 3)
      for (int k = 0; k < 3; ++k) {
        lo[k] = std::min(lo[k], double(p[i + k]));
        hi[k] = std::max(hi[k], double(p[i + k]));
      }
  };
  extend(input_boundary.positions);
  const double diag =
      std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                (hi[2] - lo[2]) * (hi[2] - lo[2]));
  extend(level.positions);
  fit.spacing = options.sample_spacing > 0 ? options.sample_spacing : 0.005 * diag;
  if (!(fit.spacing > 0) || !std::isfinite(diag))
    return Status(StatusCode::kInvalidArgument, "boundary fitting: the input has no extent");
  double area = 0;
  for (size_t f = 0; f < fit.faces.size(); ++f) {
    double tri[9];
    fit.triangle(uint32_t(f), tri);
    const double u[3] = {tri[3] - tri[0], tri[4] - tri[1], tri[5] - tri[2]};
    const double w[3] = {tri[6] - tri[0], tri[7] - tri[1], tri[8] - tri[2]};
    const double n[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2],
                         u[0] * w[1] - u[1] * w[0]};
    area += 0.5 * std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  }
  // About one triangle per cell, at least 1 % of the diagonal.
  const double cell = std::max(0.01 * diag, std::sqrt(2.0 * area / double(fit.faces.size())));
  for (int k = 0; k < 3; ++k) {
    lo[k] -= 0.05 * diag;
    hi[k] += 0.05 * diag;
  }
  fit.grid = std::make_unique<FaceGrid>(lo, hi, cell);
  for (size_t f = 0; f < fit.faces.size(); ++f) {
    double tri[9];
    fit.triangle(uint32_t(f), tri);
    fit.grid->insert(uint32_t(f), tri);
  }
  fit.sphere.resize(fit.faces.size());
  for (size_t f = 0; f < fit.faces.size(); ++f) fit.updateSphere(uint32_t(f));
  fit.stamp.assign(fit.faces.size(), 0);
  fit.excluded.assign(fit.faces.size(), 0);
  fit.face_samples.resize(fit.faces.size());
  fit.face_max.resize(fit.faces.size());
  for (size_t f = 0; f < fit.faces.size(); ++f)
    fit.face_max[f] = fit.faceError(uint32_t(f), nullptr, nullptr);
  fit.samples = surfaceSamplePoints(input_boundary, fit.spacing);
  const size_t ns = fit.samples.size() / 3;
  fit.sample_dist.assign(ns, 0);
  fit.sample_face.assign(ns, UINT32_MAX);
  for (size_t s = 0; s < ns; ++s) {
    uint32_t f = UINT32_MAX;
    const double d = fit.nearestFace(&fit.samples[3 * s], kInf, &f);
    fit.assign(uint32_t(s), f, d);
  }
  stats.before_mm = fit.globalError();

  std::vector<uint8_t> moved(nv, 0);
  for (int sweep = 0; sweep < options.sweeps && stats.before_mm > 1e-9 * diag; ++sweep) {
    const double top = fit.globalError();
    std::vector<std::pair<double, uint32_t>> order;
    for (size_t v = 0; v < nv; ++v) {
      if (!fit.movable[v]) continue;
      const double e = fit.vertexError(uint32_t(v));
      if (e >= options.visit_fraction * top && e > 0) order.push_back({-e, uint32_t(v)});
    }
    std::sort(order.begin(), order.end());
    size_t taken = 0;
    for (const auto& [neg_e, v] : order)
      if (fit.fitVertex(v)) {
        ++taken;
        moved[v] = 1;
      }
    stats.sweeps = sweep + 1;
    if (taken == 0) break;
  }
  stats.after_mm = fit.globalError();
  for (uint8_t m : moved) stats.vertices_moved += m;
  for (size_t i = 0; i < level.positions.size(); ++i) level.positions[i] = float(fit.pos[i]);
  if (stats_out) *stats_out = stats;
  return Status::ok();
}

}  // namespace tetlod::lod
