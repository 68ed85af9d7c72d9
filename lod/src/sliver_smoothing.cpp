// Sliver smoothing: in-plane moves of the vertices of slivers that do not shape the boundary
// (sliver_smoothing.h).
#include "tetlod/lod/sliver_smoothing.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "compressed_lists.h"
#include "slab_quality.h"
#include "tetlod/lod/mesh_check.h"
#include "tetlod/lod/predicates.h"

namespace tetlod::lod {

namespace {

struct Smoother {
  std::vector<double> pos;
  const std::vector<uint32_t>& tets;
  detail::Csr vertex_tets;
  std::vector<uint8_t> movable;

  explicit Smoother(const std::vector<uint32_t>& t) : tets(t) {}

  const double* P(uint32_t v) const { return &pos[3 * size_t(v)]; }
  const uint32_t* corners(uint32_t t) const { return &tets[4 * size_t(t)]; }

  double quality(uint32_t t) const {
    const uint32_t* c = corners(t);
    return detail::minDihedralDeg(P(c[0]), P(c[1]), P(c[2]), P(c[3]));
  }
  bool positive(uint32_t t) const {
    const uint32_t* c = corners(t);
    return orient3d(P(c[0]), P(c[1]), P(c[2]), P(c[3])) > 0;
  }
  /// The smallest dihedral angle of the tets [first, last) of a star (-1 when one is not
  /// positive), and how many are below `target`. It stops early (returning -1) as soon as a tet
  /// is at or below `floor` or more than `most_below` tets are below `target`: such a position
  /// cannot win. The order of the tets changes neither the result nor whether it stops early.
  std::pair<double, int> star(const uint32_t* first, const uint32_t* last, double target,
                              double floor, int most_below) const {
    double q = 180;
    int below = 0;
    for (const uint32_t* t = first; t != last; ++t) {
      if (!positive(*t)) return {-1.0, 0};
      const double a = quality(*t);
      if (a <= floor) return {-1.0, 0};
      q = std::min(q, a);
      below += a < target;
      if (below > most_below) return {-1.0, 0};
    }
    return {q, below};
  }

  /// Moves v in its plane to the position that raises its star's smallest angle the most
  /// without more of its tets below `target`.
  bool improve(uint32_t v, double target) {
    // Its neighbours in its plane: their centroid and the shortest edge to them.
    const double z = P(v)[2];
    double cx = 0, cy = 0, shortest = HUGE_VAL;
    size_t n = 0;
    for (const uint32_t* t = vertex_tets.begin(v); t != vertex_tets.end(v); ++t)
      for (int k = 0; k < 4; ++k) {
        const uint32_t w = corners(*t)[k];
        if (w == v || P(w)[2] != z) continue;
        cx += P(w)[0];
        cy += P(w)[1];
        ++n;
        shortest = std::min(shortest, std::hypot(P(w)[0] - P(v)[0], P(w)[1] - P(v)[1]));
      }
    if (n == 0 || !(shortest > 0)) return false;
    const double ox = P(v)[0], oy = P(v)[1];
    moves_.clear();
    moves_.push_back({cx / double(n), cy / double(n)});
    for (double f : {0.4, 0.2, 0.1, 0.05})
      for (int k = 0; k < 8; ++k) {
        const double a = k * M_PI / 4;
        moves_.push_back({ox + f * shortest * std::cos(a), oy + f * shortest * std::sin(a)});
      }
    // The star as it is (its smallest angle, -1 when a tet is not positive, and its tets below
    // target), and its tets worst first: a candidate's star is evaluated in that order, so that
    // one that cannot win stops at its first tet most of the time.
    order_.clear();
    double start = 180;
    int start_below = 0;
    for (const uint32_t* t = vertex_tets.begin(v); t != vertex_tets.end(v); ++t) {
      const double a = quality(*t);
      order_.push_back({a, *t});
      start = std::min(start, a);
      start_below += a < target;
      if (!positive(*t)) start = -1;
    }
    if (start < 0) start_below = 0;
    std::sort(order_.begin(), order_.end());
    tets_.clear();
    for (const auto& entry : order_) tets_.push_back(entry.second);
    double best = start;
    double bx = ox, by = oy;
    for (const auto& [mx, my] : moves_) {
      const double x = double(float(mx)), y = double(float(my));
      if (x == ox && y == oy) continue;
      pos[3 * size_t(v)] = x;
      pos[3 * size_t(v) + 1] = y;
      // A position wins only with every tet above best + 1e-3 and no more tets below target.
      const auto [q, below] =
          star(tets_.data(), tets_.data() + tets_.size(), target, best + 1e-3, start_below);
      if (q > best + 1e-3 && below <= start_below) {
        best = q;
        bx = x;
        by = y;
      }
    }
    pos[3 * size_t(v)] = bx;
    pos[3 * size_t(v) + 1] = by;
    return bx != ox || by != oy;
  }

 private:
  std::vector<std::pair<double, double>> moves_;
  std::vector<std::pair<double, uint32_t>> order_;
  std::vector<uint32_t> tets_;
};

}  // namespace

Status smoothLevelSlivers(TetMesh& level, const SliverSmoothingOptions& options,
                          SliverSmoothingStats* stats_out) {
  SliverSmoothingStats stats;
  stats.target_deg = options.target_deg;
  if (!(options.target_deg > 0 && options.target_deg < 70.6) || options.passes < 0 ||
      !(options.min_pass_gain >= 0 && options.min_pass_gain <= 1))
    return Status(StatusCode::kInvalidArgument,
                  "sliver smoothing: target_deg must be in (0, 70.6), passes >= 0 and "
                  "min_pass_gain in [0, 1]");
  Smoother s(level.tets);
  s.pos.assign(level.positions.begin(), level.positions.end());
  const size_t nv = level.vertexCount(), nt = level.tetCount();
  for (size_t t = 0; t < nt; ++t)
    if (!s.positive(uint32_t(t)))
      return Status(StatusCode::kInvalidArgument,
                    "sliver smoothing: tet " + std::to_string(t) + " of the level is not positive");
  {
    std::vector<std::pair<uint32_t, uint32_t>> pairs;
    pairs.reserve(4 * nt);
    for (size_t t = 0; t < nt; ++t)
      for (int k = 0; k < 4; ++k) pairs.push_back({level.tets[4 * t + k], uint32_t(t)});
    s.vertex_tets.build(nv, pairs);
  }
  // Vertices that shape the boundary stay: those with a boundary triangle off their plane.
  s.movable.assign(nv, 1);
  for (const BoundaryFace& f : extractBoundary(level)) {
    const double z0 = s.P(f.v[0])[2], z1 = s.P(f.v[1])[2], z2 = s.P(f.v[2])[2];
    if (!(z0 == z1 && z1 == z2))
      for (uint32_t v : f.v) s.movable[v] = 0;
  }
  auto slivers = [&] {
    std::vector<std::pair<double, uint32_t>> out;
    double worst = 180;
    for (size_t t = 0; t < nt; ++t) {
      const double q = s.quality(uint32_t(t));
      worst = std::min(worst, q);
      if (q < options.target_deg) out.push_back({q, uint32_t(t)});
    }
    std::sort(out.begin(), out.end());
    return std::make_pair(out, worst);
  };
  auto [list, worst] = slivers();
  stats.slivers_before = list.size();
  stats.min_before_deg = nt ? worst : 0;
  std::vector<uint8_t> moved(nv, 0);
  // A vertex whose try found no better position is settled until a move changes a tet around
  // it: trying it again on the same star would find the same (nothing).
  std::vector<uint8_t> settled(nv, 0);
  for (int pass = 0; pass < options.passes && !list.empty(); ++pass) {
    const size_t before = list.size();
    size_t taken = 0;
    for (const auto& [q, t] : list) {
      if (s.quality(t) >= options.target_deg) continue;  // opened by an earlier move
      for (int k = 0; k < 4; ++k) {
        const uint32_t v = s.corners(t)[k];
        if (!s.movable[v] || settled[v]) continue;
        ++stats.tries;
        if (!s.improve(v, options.target_deg)) {
          settled[v] = 1;
          continue;
        }
        ++taken;
        moved[v] = 1;
        for (const uint32_t* u = s.vertex_tets.begin(v); u != s.vertex_tets.end(v); ++u)
          for (int j = 0; j < 4; ++j) settled[s.corners(*u)[j]] = 0;
      }
    }
    stats.moves += taken;
    ++stats.passes;
    std::tie(list, worst) = slivers();
    if (taken == 0) break;
    // A pass that opened too few of the tets it worked on is the last (the cost of a pass is
    // about that of the first, the gains shrink).
    if (double(before) - double(list.size()) < options.min_pass_gain * double(before)) break;
  }
  stats.slivers_after = list.size();
  stats.min_after_deg = nt ? worst : 0;
  for (uint8_t m : moved) stats.vertices_moved += m;
  for (size_t i = 0; i < level.positions.size(); ++i) level.positions[i] = float(s.pos[i]);
  if (stats_out) *stats_out = stats;
  return Status::ok();
}

}  // namespace tetlod::lod
