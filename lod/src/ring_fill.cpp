// The ring sweep of the hole filler (ring_fill.h): dynamic programming over the order of the
// front's moves, Hong, Yan, Shi 2000, sections 3.4-3.5 (Fig. 7-10).
#include "ring_fill.h"

#include <algorithm>
#include <array>
#include <limits>

#include "tetlod/lod/predicates.h"

namespace tetlod::lod::detail {

namespace {

constexpr int64_t kInf = std::numeric_limits<int64_t>::max() / 4;
constexpr int64_t kTetCost = 4;    // per tet: fewest tets first
constexpr int64_t kSplitCost = 1;  // per two-tet advance: then the paper's one-tet moves

enum Pred : uint8_t { kFromStart = 0, kFromContour = 1, kFromWall = 2, kFromFlip = 3, kNone = 4 };

// Bits of a state's cached move table: tets of the contour advance in diagonal d (2 bits at 2d),
// of the wall advance (2 bits at 4 + 2d), flip out of diagonal d valid (bit 8 + d), computed
// (bit 15).
constexpr uint16_t kComputed = 1u << 15;

using Tri = std::array<uint32_t, 3>;

struct Front {
  uint32_t p0, q0, p1, q1;
};

// The front's two triangles in diagonal d (0: D_a = q0-p1, 1: D_b = p0-q1), oriented toward
// the unswept side (see ring_fill.h).
void frontTriangles(const Front& f, int d, Tri tri[2]) {
  if (d == 0) {
    tri[0] = {f.p0, f.q0, f.p1};
    tri[1] = {f.q0, f.q1, f.p1};
  } else {
    tri[0] = {f.p0, f.q0, f.q1};
    tri[1] = {f.p0, f.q1, f.p1};
  }
}

class Sweeper {
 public:
  explicit Sweeper(const RingProblem& problem) : p_(problem) {
    const size_t n = p_.contour.size();
    p0_.resize(n + 1);
    p1_.resize(n + 1);
    p0_[0] = p_.p0;
    p1_[0] = p_.p1;
    for (size_t i = 0; i < n; ++i) {
      p0_[i + 1] = p_.contour[i].t0 ? p_.contour[i].to : p0_[i];
      p1_[i + 1] = p_.contour[i].t0 ? p1_[i] : p_.contour[i].to;
    }
    const size_t arrises = p_.arris_bottom.size();
    m_ = p_.wall_loop ? 2 * arrises : 0;
    q0_.resize(m_ + 1);
    q1_.resize(m_ + 1);
    q0_[0] = p_.arris_bottom[0];
    q1_[0] = p_.arris_top[0];
    if (p_.wall_loop) {
      for (size_t r = 0; r < arrises; ++r) {
        const size_t r1 = (r + 1) % arrises;
        q0_[2 * r] = p_.arris_bottom[r];
        q1_[2 * r] = p_.arris_top[r];
        if (p_.top_first[r]) {
          q0_[2 * r + 1] = p_.arris_bottom[r];
          q1_[2 * r + 1] = p_.arris_top[r1];
        } else {
          q0_[2 * r + 1] = p_.arris_bottom[r1];
          q1_[2 * r + 1] = p_.arris_top[r];
        }
      }
      q0_[m_] = p_.arris_bottom[0];
      q1_[m_] = p_.arris_top[0];
    }
  }

  size_t contourMoves() const { return p_.contour.size(); }
  size_t wallMoves() const { return m_; }
  Front front(size_t i, size_t j) const { return {p0_[i], q0_[j], p1_[i], q1_[j]}; }

  // Tets of advancing vertex v to `to` in diagonal d: 1 or 2, 0 when one would not be positive.
  // Appends them to `out` when given (and all positive).
  int advance(const Front& f, int d, uint32_t v, uint32_t to, std::vector<uint32_t>* out) const {
    Tri tri[2];
    frontTriangles(f, d, tri);
    int count = 0;
    for (const Tri& t : tri) {
      if (t[0] != v && t[1] != v && t[2] != v) continue;
      if (!positive(t[0], t[1], t[2], to)) return 0;
      ++count;
    }
    if (out != nullptr) {
      for (const Tri& t : tri) {
        if (t[0] != v && t[1] != v && t[2] != v) continue;
        out->insert(out->end(), {t[0], t[1], t[2], to});
      }
    }
    return count;
  }
  int contourAdvance(size_t i, size_t j, int d, std::vector<uint32_t>* out) const {
    const RingContourMove& move = p_.contour[i];
    return advance(front(i, j), d, move.t0 ? p0_[i] : p1_[i], move.to, out);
  }
  int wallAdvance(size_t i, size_t j, int d, std::vector<uint32_t>* out) const {
    const bool bottom = q0_[j] != q0_[j + 1];
    return advance(front(i, j), d, bottom ? q0_[j] : q1_[j], bottom ? q0_[j + 1] : q1_[j + 1],
                   out);
  }
  // The T2-tet switching diagonal d to the other one.
  bool flip(size_t i, size_t j, int d, std::vector<uint32_t>* out) const {
    const Front f = front(i, j);
    const std::array<uint32_t, 4> tet = d == 0 ? std::array<uint32_t, 4>{f.p0, f.q0, f.p1, f.q1}
                                               : std::array<uint32_t, 4>{f.p0, f.q0, f.q1, f.p1};
    if (!positive(tet[0], tet[1], tet[2], tet[3])) return false;
    if (out != nullptr) out->insert(out->end(), tet.begin(), tet.end());
    return true;
  }

 private:
  bool positive(uint32_t a, uint32_t b, uint32_t c, uint32_t d) const {
    const double* x = p_.xyz->data();
    return orient3d(x + 3 * size_t(a), x + 3 * size_t(b), x + 3 * size_t(c), x + 3 * size_t(d)) >
           0;
  }

  const RingProblem& p_;
  size_t m_ = 0;
  std::vector<uint32_t> p0_, p1_, q0_, q1_;
};

int64_t advanceCost(int tets) { return tets * kTetCost + (tets == 2 ? kSplitCost : 0); }

bool checkProblem(const RingProblem& p, std::string* why) {
  auto fail = [&](const char* what) {
    if (why != nullptr) *why = std::string("internal: ring problem ") + what;
    return false;
  };
  const size_t n = p.contour.size();
  if (p.xyz == nullptr) return fail("without coordinates");
  if (n == 0) return fail("without lateral triangles");
  if (p.arris_bottom.empty() || p.arris_bottom.size() != p.arris_top.size()) {
    return fail("with mismatched arrises");
  }
  if (!p.wall_loop && p.arris_bottom.size() != 1) return fail("with a single arris expected");
  if (p.wall_loop && p.top_first.size() != p.arris_bottom.size()) {
    return fail("with mismatched wall quads");
  }
  if (p.window_lo.size() != n || p.window_hi.size() != n) return fail("with mismatched windows");
  const size_t m = p.wall_loop ? 2 * p.arris_bottom.size() : 0;
  for (size_t i = 0; i < n; ++i) {
    if (p.window_lo[i] > p.window_hi[i] || p.window_hi[i] > m) return fail("with a bad window");
    if (i > 0 && (p.window_lo[i] < p.window_lo[i - 1] || p.window_hi[i] < p.window_hi[i - 1])) {
      return fail("with decreasing windows");
    }
  }
  const size_t vertices = p.xyz->size() / 3;
  auto inRange = [&](uint32_t v) { return size_t(v) < vertices; };
  if (!inRange(p.p0) || !inRange(p.p1)) return fail("with a vertex out of range");
  for (const RingContourMove& move : p.contour) {
    if (!inRange(move.to)) return fail("with a vertex out of range");
  }
  for (size_t r = 0; r < p.arris_bottom.size(); ++r) {
    if (!inRange(p.arris_bottom[r]) || !inRange(p.arris_top[r])) {
      return fail("with a vertex out of range");
    }
  }
  return true;
}

}  // namespace

bool sweepRing(const RingProblem& problem, size_t max_states, RingSweep* out, std::string* why) {
  if (!checkProblem(problem, why)) return false;
  const Sweeper sweeper(problem);
  const size_t n = sweeper.contourMoves();
  const size_t m = sweeper.wallMoves();

  // Column i (contour moves done) holds wall positions [lo[i], hi[i]]: after move i - 1 was made
  // inside its window and before move i leaves its own.
  std::vector<size_t> lo(n + 1), hi(n + 1), offset(n + 2, 0);
  for (size_t i = 0; i <= n; ++i) {
    lo[i] = i == 0 ? 0 : problem.window_lo[i - 1];
    hi[i] = i == n ? m : problem.window_hi[i];
    if (lo[i] > hi[i]) {
      if (why != nullptr) *why = "no wall position fits two consecutive windows";
      return false;
    }
    offset[i + 1] = offset[i] + (hi[i] - lo[i] + 1);
    if (offset[i + 1] > max_states) {
      if (why != nullptr) *why = "ring sweep too large";
      return false;
    }
  }
  const size_t states = offset[n + 1];

  // Layers per state: start diagonal s and current diagonal d, layer 2 s + d; both starts are
  // searched at once so that the move table is computed once.
  std::vector<uint16_t> table(states, 0);
  std::vector<uint8_t> pred(4 * states, kNone);
  std::vector<int64_t> prev, cur;
  auto moves = [&](size_t i, size_t j) -> uint16_t& {
    uint16_t& t = table[offset[i] + (j - lo[i])];
    if (!(t & kComputed)) {
      t = kComputed;
      for (int d = 0; d < 2; ++d) {
        if (i < n && j >= problem.window_lo[i] && j <= problem.window_hi[i]) {
          t = uint16_t(t | (sweeper.contourAdvance(i, j, d, nullptr) << (2 * d)));
        }
        if (j < hi[i]) t = uint16_t(t | (sweeper.wallAdvance(i, j, d, nullptr) << (4 + 2 * d)));
        if (sweeper.flip(i, j, d, nullptr)) t = uint16_t(t | (1u << (8 + d)));
      }
    }
    return t;
  };

  for (size_t i = 0; i <= n; ++i) {
    const size_t width = hi[i] - lo[i] + 1;
    cur.assign(4 * width, kInf);
    for (size_t j = lo[i]; j <= hi[i]; ++j) {
      const size_t idx = j - lo[i];
      const uint16_t here = moves(i, j);
      for (int layer = 0; layer < 4; ++layer) {
        const int d = layer & 1;
        int64_t best = kInf;
        uint8_t from = kNone;
        if (i == 0 && j == 0 && d == (layer >> 1)) {
          best = 0;
          from = kFromStart;
        }
        if (i > 0 && j >= problem.window_lo[i - 1] && j <= problem.window_hi[i - 1]) {
          const int64_t before = prev[4 * (j - lo[i - 1]) + size_t(layer)];
          const int tets = (moves(i - 1, j) >> (2 * d)) & 3;
          if (before < kInf && tets > 0 && before + advanceCost(tets) < best) {
            best = before + advanceCost(tets);
            from = kFromContour;
          }
        }
        if (j > lo[i]) {
          const int64_t before = cur[4 * (idx - 1) + size_t(layer)];
          const int tets = (moves(i, j - 1) >> (4 + 2 * d)) & 3;
          if (before < kInf && tets > 0 && before + advanceCost(tets) < best) {
            best = before + advanceCost(tets);
            from = kFromWall;
          }
        }
        cur[4 * idx + size_t(layer)] = best;
        pred[4 * (offset[i] + idx) + size_t(layer)] = from;
      }
      for (int s = 0; s < 2; ++s) {
        const int64_t a = cur[4 * idx + size_t(2 * s)], b = cur[4 * idx + size_t(2 * s + 1)];
        if (b < kInf && (here >> 9 & 1) && b + kTetCost < a) {
          cur[4 * idx + size_t(2 * s)] = b + kTetCost;
          pred[4 * (offset[i] + idx) + size_t(2 * s)] = kFromFlip;
        }
        if (a < kInf && (here >> 8 & 1) && a + kTetCost < b) {
          cur[4 * idx + size_t(2 * s + 1)] = a + kTetCost;
          pred[4 * (offset[i] + idx) + size_t(2 * s + 1)] = kFromFlip;
        }
      }
    }
    prev.swap(cur);
  }
  const size_t last = m - lo[n];
  const int64_t cost_a = prev[4 * last + 0], cost_b = prev[4 * last + 3];
  if (cost_a >= kInf && cost_b >= kInf) {
    if (why != nullptr) *why = "no order of moves keeps every ring tet positive";
    return false;
  }
  const int start = cost_b < cost_a ? 1 : 0;

  // Backtrack from (n, m, start) to (0, 0, start), then replay forward.
  struct Step {
    uint8_t kind;
    size_t i, j;
    int d;  // diagonal before the step
  };
  std::vector<Step> steps;
  size_t i = n, j = m;
  int d = start;
  while (true) {
    const uint8_t from = pred[4 * (offset[i] + (j - lo[i])) + size_t(2 * start + d)];
    if (from == kFromStart) break;
    if (from == kFromContour) {
      --i;
      steps.push_back({kFromContour, i, j, d});
    } else if (from == kFromWall) {
      --j;
      steps.push_back({kFromWall, i, j, d});
    } else if (from == kFromFlip) {
      d = 1 - d;
      steps.push_back({kFromFlip, i, j, d});
    } else {
      if (why != nullptr) *why = "internal: broken ring sweep path";
      return false;
    }
  }
  RingSweep result;
  result.wall_quads = m / 2;
  for (auto it = steps.rbegin(); it != steps.rend(); ++it) {
    int tets = 0;
    if (it->kind == kFromContour) {
      tets = sweeper.contourAdvance(it->i, it->j, it->d, &result.tets);
    } else if (it->kind == kFromWall) {
      tets = sweeper.wallAdvance(it->i, it->j, it->d, &result.tets);
    } else {
      tets = sweeper.flip(it->i, it->j, it->d, &result.tets) ? 1 : 0;
      ++result.flips;
    }
    if (tets == 0) {
      if (why != nullptr) *why = "internal: ring sweep replay differs";
      return false;
    }
    if (tets == 2) ++result.split_advances;
  }
  if (out != nullptr) *out = std::move(result);
  return true;
}

}  // namespace tetlod::lod::detail
