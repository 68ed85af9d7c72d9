// The ring sweep of the hole filler (ring_fill.h): dynamic programming over the order of the
// front's moves, Hong, Yan, Shi 2000, sections 3.4-3.5 (Fig. 7-10), with pocket moves (ears).
#include "ring_fill.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "tetlod/lod/predicates.h"

namespace tetlod::lod::detail {

namespace {

constexpr int32_t kInf = std::numeric_limits<int32_t>::max() / 4;
constexpr int32_t kTetCost = 4;    // per tet: fewest tets first
constexpr int32_t kSplitCost = 1;  // per two-tet advance: then the paper's one-tet moves

enum Pred : uint32_t {
  kFromStart = 0,
  kFromContour = 1,
  kFromWall = 2,
  kFromFlip = 3,
  kFromPocket = 4,
  kNone = 7
};

// Front slots.
enum Slot : int { kP0 = 0, kQ0 = 1, kP1 = 2, kQ1 = 3 };

using Front = std::array<uint32_t, 4>;  // by slot

// The front's two triangles in diagonal d (0: D_a = q0-p1, 1: D_b = p0-q1) as slots, oriented
// toward the unswept side (see ring_fill.h).
constexpr int kTriangles[2][2][3] = {{{kP0, kQ0, kP1}, {kQ0, kQ1, kP1}},
                                     {{kP0, kQ0, kQ1}, {kP0, kQ1, kP1}}};

// A move of one front slot to vertex `to`.
struct SlotMove {
  int slot;
  uint32_t to;
};

// The vertex sequences a sweep walks: contour fronts p0[i], p1[i] (i = 0 .. n) and wall fronts
// q0[j], q1[j] (j = 0 .. m); move i changes p0 or p1, move j changes q0 or q1.
struct Chains {
  std::vector<uint32_t> p0, p1, q0, q1;
  size_t n() const { return p0.size() - 1; }
  size_t m() const { return q0.size() - 1; }
  Front front(size_t i, size_t j) const { return {p0[i], q0[j], p1[i], q1[j]}; }
  SlotMove contourMove(size_t i) const {
    return p0[i] != p0[i + 1] ? SlotMove{kP0, p0[i + 1]} : SlotMove{kP1, p1[i + 1]};
  }
  SlotMove wallMove(size_t j) const {
    return q0[j] != q0[j + 1] ? SlotMove{kQ0, q0[j + 1]} : SlotMove{kQ1, q1[j + 1]};
  }
};

// A pocket move (ring_fill.h) with its cost.
struct Pocket {
  size_t first = 0, count = 0;
  std::vector<SlotMove> virtual_moves;
  std::vector<uint32_t> tets;
  int32_t cost = 0;
};

class Geometry {
 public:
  explicit Geometry(const std::vector<double>& xyz) : x_(xyz.data()) {}

  // 1: a positive tet, 0: a tet with a repeated vertex (the zero chain), -1: otherwise.
  int tet(uint32_t a, uint32_t b, uint32_t c, uint32_t d) const {
    if (a == b || a == c || a == d || b == c || b == d || c == d) return 0;
    return orientation(at(a), at(b), at(c), at(d)) > 0 ? 1 : -1;
  }

  // orient3d for points on two horizontal planes, with the exact zeros of axis-parallel
  // configurations (common on voxel data) answered first: three points on one plane collinear
  // along x or y, or two pairs (one per plane) that both share an x or a y. orient3d reduces the
  // rest to 2D itself (predicates.h).
  static int orientation(const double* a, const double* b, const double* c, const double* d) {
    const double* p[4] = {a, b, c, d};
    int same = 0;  // bit k: p[k] on p[0]'s plane
    for (int k = 0; k < 4; ++k) same |= (p[k][2] == a[2] ? 1 : 0) << k;
    // Bits set in a 4-bit mask (a table: without -mpopcnt the builtin is a library call, and
    // this is the ring sweep's innermost test).
    constexpr int kBits[16] = {0, 1, 1, 2, 1, 2, 2, 3, 1, 2, 2, 3, 2, 3, 3, 4};
    const int count = kBits[same];
    if (count == 4) return 0;
    if (count == 3 || count == 1) {
      // The three on one plane: all but the odd one.
      const double* tri[3];
      int n = 0;
      for (int k = 0; k < 4; ++k)
        if (((same >> k) & 1) == (count == 3 ? 1 : 0)) tri[n++] = p[k];
      if ((tri[0][0] == tri[1][0] && tri[0][0] == tri[2][0]) ||
          (tri[0][1] == tri[1][1] && tri[0][1] == tri[2][1]))
        return 0;
      return orient3d(a, b, c, d);
    }
    // Two and two: p[0] and p[i] on one plane.
    int i = 1;
    while (!((same >> i) & 1)) ++i;
    int j = -1, k = -1;
    for (int q = 1; q < 4; ++q) {
      if (q == i) continue;
      (j < 0 ? j : k) = q;
    }
    const double* a0 = p[0];
    const double* a1 = p[i];
    const double* b0 = p[j];
    const double* b1 = p[k];
    if ((a0[0] == a1[0] && b0[0] == b1[0]) || (a0[1] == a1[1] && b0[1] == b1[1])) return 0;
    return orient3d(a, b, c, d);
  }

 private:
  const double* x_;

 public:
  const double* at(uint32_t v) const { return x_ + 3 * size_t(v); }

  // Tets of advancing `move` in diagonal d: 0 .. 2, or -1 when one would not be positive.
  // Appends the real ones to `out` when given (and all valid).
  int advance(const Front& f, int d, const SlotMove& move, std::vector<uint32_t>* out) const {
    int count = 0;
    for (const auto& t : kTriangles[d]) {
      if (t[0] != move.slot && t[1] != move.slot && t[2] != move.slot) continue;
      const int r = tet(f[size_t(t[0])], f[size_t(t[1])], f[size_t(t[2])], move.to);
      if (r < 0) return -1;
      count += r;
    }
    if (out != nullptr) {
      for (const auto& t : kTriangles[d]) {
        if (t[0] != move.slot && t[1] != move.slot && t[2] != move.slot) continue;
        if (tet(f[size_t(t[0])], f[size_t(t[1])], f[size_t(t[2])], move.to) == 1) {
          out->insert(out->end(), {f[size_t(t[0])], f[size_t(t[1])], f[size_t(t[2])], move.to});
        }
      }
    }
    return count;
  }

  // The T2-tet switching diagonal d to the other one: 0 / 1 tets, -1 when not positive.
  int flip(const Front& f, int d, std::vector<uint32_t>* out) const {
    const std::array<uint32_t, 4> t = d == 0 ? std::array<uint32_t, 4>{f[kP0], f[kQ0], f[kP1], f[kQ1]}
                                             : std::array<uint32_t, 4>{f[kP0], f[kQ0], f[kQ1], f[kP1]};
    const int r = tet(t[0], t[1], t[2], t[3]);
    if (r == 1 && out != nullptr) out->insert(out->end(), t.begin(), t.end());
    return r;
  }
};

int32_t advanceCost(int tets) { return tets * kTetCost + (tets == 2 ? kSplitCost : 0); }

// Cost of making `moves` from front f in diagonal d without a flip (kInf when a tet would not be
// positive); appends the tets to `out` when given. Counts the two-tet advances in `splits`.
int32_t virtualCost(const Geometry& geo, Front f, int d, const std::vector<SlotMove>& moves,
                    std::vector<uint32_t>* out, size_t* splits) {
  int32_t cost = 0;
  for (const SlotMove& move : moves) {
    const int tets = geo.advance(f, d, move, out);
    if (tets < 0) return kInf;
    if (tets == 2 && splits != nullptr) ++*splits;
    cost += advanceCost(tets);
    f[size_t(move.slot)] = move.to;
  }
  return cost;
}

struct SweepSpec {
  const Chains* chains = nullptr;
  std::vector<uint32_t> window_lo, window_hi;  // per contour move
  bool closed = true;  // end in the start diagonal (a ring); else any (a pocket)
  // Pockets by their last move's index + 1 (the column they reach).
  const std::vector<std::vector<uint32_t>>* pockets_ending = nullptr;
  const std::vector<Pocket>* pockets = nullptr;
};

// The dynamic program's arrays, kept from one sweep to the next (the pocket search runs
// millions of small sweeps, most of them failing at once: their allocations were most of
// their time).
struct SweepBuffers {
  std::vector<size_t> lo, hi, offset;
  std::vector<uint16_t> table;
  std::vector<int32_t> cost;
  std::vector<uint32_t> pred;
};

// The dynamic program shared by rings and pockets. False with `why` set when no path exists.
bool runSweep(const Geometry& geo, const SweepSpec& spec, size_t max_states, RingSweep* out,
              std::string* why, SweepBuffers* buffers = nullptr) {
  const Chains& ch = *spec.chains;
  const size_t n = ch.n(), m = ch.m();
  SweepBuffers own;
  SweepBuffers& buf = buffers != nullptr ? *buffers : own;
  // Column i (contour moves done) holds wall positions [lo[i], hi[i]]: after move i - 1 was made
  // inside its window and before move i leaves its own.
  std::vector<size_t>& lo = buf.lo;
  std::vector<size_t>& hi = buf.hi;
  std::vector<size_t>& offset = buf.offset;
  lo.resize(n + 1);
  hi.resize(n + 1);
  offset.assign(n + 2, 0);
  for (size_t i = 0; i <= n; ++i) {
    lo[i] = i == 0 ? 0 : spec.window_lo[i - 1];
    hi[i] = i == n ? m : spec.window_hi[i];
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
  auto inWindow = [&](size_t move, size_t j) {
    return j >= spec.window_lo[move] && j <= spec.window_hi[move];
  };

  // Cached per state: tets + 1 of the contour advance in diagonal d (2 bits at 2d), of the wall
  // advance (2 bits at 4 + 2d), flip out of d valid and its tets + 1 (2 bits at 8 + 2d),
  // computed (bit 15). 0 in a field: invalid.
  constexpr uint16_t kComputed = 1u << 15;
  std::vector<uint16_t>& table = buf.table;
  table.assign(states, 0);
  auto moves = [&](size_t i, size_t j) -> uint16_t {
    uint16_t& t = table[offset[i] + (j - lo[i])];
    if (!(t & kComputed)) {
      t = kComputed;
      const Front f = ch.front(i, j);
      for (int d = 0; d < 2; ++d) {
        if (i < n && inWindow(i, j)) {
          t = uint16_t(t | ((geo.advance(f, d, ch.contourMove(i), nullptr) + 1) << (2 * d)));
        }
        if (j < hi[i]) {
          t = uint16_t(t | ((geo.advance(f, d, ch.wallMove(j), nullptr) + 1) << (4 + 2 * d)));
        }
        t = uint16_t(t | ((geo.flip(f, d, nullptr) + 1) << (8 + 2 * d)));
      }
    }
    return t;
  };

  // Layers per state: start diagonal s and current diagonal d, layer 2 s + d; both starts are
  // searched at once so that the move table is computed once.
  std::vector<int32_t>& cost = buf.cost;
  std::vector<uint32_t>& pred = buf.pred;
  cost.assign(4 * states, kInf);
  pred.assign(4 * states, kNone);
  auto at = [&](size_t i, size_t j) { return 4 * (offset[i] + (j - lo[i])); };
  struct PocketCandidate {
    uint32_t pocket;
    size_t from;
    int32_t cost[2];
  };
  std::vector<PocketCandidate> candidates;
  for (size_t i = 0; i <= n; ++i) {
    bool column_reached = false;
    for (size_t j = lo[i]; j <= hi[i]; ++j) {
      const size_t here_at = at(i, j);
      // Pockets reaching (i, j): their cost per diagonal (the same for both start layers).
      candidates.clear();
      if (spec.pockets_ending != nullptr) {
        for (uint32_t pk : (*spec.pockets_ending)[i]) {
          const Pocket& pocket = (*spec.pockets)[pk];
          const size_t i0 = pocket.first;
          if (!inWindow(i0, j) || !inWindow(i - 1, j)) continue;
          PocketCandidate cand;
          cand.pocket = pk;
          cand.from = at(i0, j);
          bool any = false;
          for (int d = 0; d < 2; ++d) {
            cand.cost[d] = kInf;
            if (cost[cand.from + size_t(d)] >= kInf && cost[cand.from + 2 + size_t(d)] >= kInf) {
              continue;
            }
            const int32_t c =
                virtualCost(geo, ch.front(i0, j), d, pocket.virtual_moves, nullptr, nullptr);
            if (c < kInf) {
              cand.cost[d] = pocket.cost + c;
              any = true;
            }
          }
          if (any) candidates.push_back(cand);
        }
      }
      for (int layer = 0; layer < 4; ++layer) {
        const int d = layer & 1;
        int32_t best = kInf;
        uint32_t from = kNone;
        if (i == 0 && j == 0 && d == (layer >> 1)) {
          best = 0;
          from = kFromStart;
        }
        // (A state's moves are computed only when a path reaches it: most of a wide window is
        // never reached.)
        if (i > 0 && inWindow(i - 1, j)) {
          const int32_t before = cost[at(i - 1, j) + size_t(layer)];
          const int field = before < kInf ? (moves(i - 1, j) >> (2 * d)) & 3 : 0;
          if (field > 0 && before + advanceCost(field - 1) < best) {
            best = before + advanceCost(field - 1);
            from = kFromContour;
          }
        }
        if (j > lo[i]) {
          const int32_t before = cost[here_at - 4 + size_t(layer)];
          const int field = before < kInf ? (moves(i, j - 1) >> (4 + 2 * d)) & 3 : 0;
          if (field > 0 && before + advanceCost(field - 1) < best) {
            best = before + advanceCost(field - 1);
            from = kFromWall;
          }
        }
        for (size_t q = 0; q < candidates.size(); ++q) {
          const PocketCandidate& cand = candidates[q];
          if (cand.cost[d] >= kInf) continue;
          const int32_t before = cost[cand.from + size_t(layer)];
          if (before < kInf && before + cand.cost[d] < best) {
            best = before + cand.cost[d];
            from = kFromPocket | (cand.pocket << 3);
          }
        }
        cost[here_at + size_t(layer)] = best;
        pred[here_at + size_t(layer)] = from;
      }
      bool reached = false;
      for (int layer = 0; layer < 4; ++layer)
        reached = reached || cost[here_at + size_t(layer)] < kInf;
      if (!reached) continue;
      column_reached = true;
      const uint16_t here = moves(i, j);
      for (int s = 0; s < 2; ++s) {
        const size_t a = here_at + size_t(2 * s), b = a + 1;
        const int fa = (here >> 8) & 3, fb = (here >> 10) & 3;
        if (cost[b] < kInf && fb > 0 && cost[b] + (fb - 1) * kTetCost < cost[a]) {
          cost[a] = cost[b] + (fb - 1) * kTetCost;
          pred[a] = kFromFlip;
        }
        if (cost[a] < kInf && fa > 0 && cost[a] + (fa - 1) * kTetCost < cost[b]) {
          cost[b] = cost[a] + (fa - 1) * kTetCost;
          pred[b] = kFromFlip;
        }
      }
    }
    // Without pocket moves every path passes through every column: a column no path reaches
    // ends the sweep.
    if (!column_reached && spec.pockets == nullptr) {
      if (why != nullptr) *why = "no order of moves keeps every ring tet positive";
      return false;
    }
  }
  const size_t last = at(n, m);
  int end_layer = -1;
  int32_t end_cost = kInf;
  for (int layer = 0; layer < 4; ++layer) {
    if (spec.closed && (layer >> 1) != (layer & 1)) continue;
    if (cost[last + size_t(layer)] < end_cost) {
      end_cost = cost[last + size_t(layer)];
      end_layer = layer;
    }
  }
  if (end_layer < 0) {
    if (why != nullptr) *why = "no order of moves keeps every ring tet positive";
    return false;
  }
  const int start = end_layer >> 1;

  // Backtrack from (n, m, end layer) to (0, 0, start), then replay forward.
  struct Step {
    uint32_t kind;  // with the pocket index above 3 bits
    size_t i, j;
    int d;  // diagonal before the step
  };
  std::vector<Step> steps;
  size_t i = n, j = m;
  int d = end_layer & 1;
  while (true) {
    const uint32_t from = pred[at(i, j) + size_t(2 * start + d)];
    const uint32_t kind = from & 7;
    if (kind == kFromStart) break;
    if (kind == kFromContour) {
      --i;
      steps.push_back({kind, i, j, d});
    } else if (kind == kFromWall) {
      --j;
      steps.push_back({kind, i, j, d});
    } else if (kind == kFromFlip) {
      d = 1 - d;
      steps.push_back({kind, i, j, d});
    } else if (kind == kFromPocket) {
      i = (*spec.pockets)[from >> 3].first;
      steps.push_back({from, i, j, d});
    } else {
      if (why != nullptr) *why = "internal: broken ring sweep path";
      return false;
    }
  }
  RingSweep result;
  for (auto it = steps.rbegin(); it != steps.rend(); ++it) {
    const uint32_t kind = it->kind & 7;
    int tets = 0;
    const Front f = ch.front(it->i, it->j);
    if (kind == kFromContour) {
      tets = geo.advance(f, it->d, ch.contourMove(it->i), &result.tets);
    } else if (kind == kFromWall) {
      tets = geo.advance(f, it->d, ch.wallMove(it->j), &result.tets);
    } else if (kind == kFromFlip) {
      tets = geo.flip(f, it->d, &result.tets);
      if (tets > 0) ++result.flips;
    } else {
      const Pocket& pocket = (*spec.pockets)[it->kind >> 3];
      result.tets.insert(result.tets.end(), pocket.tets.begin(), pocket.tets.end());
      tets = virtualCost(geo, f, it->d, pocket.virtual_moves, &result.tets,
                         &result.split_advances) < kInf
                 ? 0
                 : -1;
      ++result.pockets;
      result.pocket_tets += pocket.tets.size() / 4;
    }
    if (tets < 0) {
      if (why != nullptr) *why = "internal: ring sweep replay differs";
      return false;
    }
    if (tets == 2) ++result.split_advances;
  }
  if (out != nullptr) *out = std::move(result);
  return true;
}

// True when the tets of every path of the sweep over `ch` (diagonal 0 throughout, as any path)
// have a signed volume sum that is certainly not positive. The sum is the same for every path
// from the start front to the end front: the tets' boundary is the chains' triangles and the two
// fronts, whatever the order of the moves and flips. A pocket's fronts are degenerate, so the
// sum is the volume the run's lateral triangles and its virtual triangles enclose, and a sweep
// whose tets are all positive (and not none) has a positive sum. The sum is evaluated in doubles
// and called non-positive only below -1e-10 of the magnitude of its terms, far beyond rounding.
bool sweepVolumeNotPositive(const Geometry& geo, const Chains& ch) {
  double sum = 0, magnitude = 0;
  auto add = [&](const Front& f, const SlotMove& move) {
    for (const auto& t : kTriangles[0]) {
      if (t[0] != move.slot && t[1] != move.slot && t[2] != move.slot) continue;
      const double* a = geo.at(f[size_t(t[0])]);
      const double* b = geo.at(f[size_t(t[1])]);
      const double* c = geo.at(f[size_t(t[2])]);
      const double* d = geo.at(move.to);
      const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
      const double v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
      const double w[3] = {d[0] - a[0], d[1] - a[1], d[2] - a[2]};
      sum += u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) +
             u[2] * (v[0] * w[1] - v[1] * w[0]);
      magnitude += std::abs(u[0]) * (std::abs(v[1] * w[2]) + std::abs(v[2] * w[1])) +
                   std::abs(u[1]) * (std::abs(v[0] * w[2]) + std::abs(v[2] * w[0])) +
                   std::abs(u[2]) * (std::abs(v[0] * w[1]) + std::abs(v[1] * w[0]));
    }
  };
  for (size_t i = 0; i < ch.n(); ++i) add(ch.front(i, 0), ch.contourMove(i));
  for (size_t j = 0; j < ch.m(); ++j) add(ch.front(ch.n(), j), ch.wallMove(j));
  return sum < -1e-10 * magnitude;
}

// The pocket search's buffers, kept from one pocket to the next.
struct PocketScratch {
  Chains ch;
  SweepSpec spec;
  SweepBuffers buffers;
};

// Fills the pocket between contour moves first .. first + count - 1 and `virtual_moves` by a
// sweep from the degenerate front at the run's start to the one at its end.

bool fillPocket(const Geometry& geo, const Chains& ring, Pocket* pocket, PocketScratch* scratch) {
  Chains& ch = scratch->ch;
  ch.p0.clear();
  ch.p1.clear();
  ch.q0.clear();
  ch.q1.clear();
  for (size_t i = pocket->first; i <= pocket->first + pocket->count; ++i) {
    ch.p0.push_back(ring.p0[i]);
    ch.p1.push_back(ring.p1[i]);
  }
  Front f = {ring.p0[pocket->first], ring.p0[pocket->first], ring.p1[pocket->first],
             ring.p1[pocket->first]};
  ch.q0.push_back(f[kP0]);
  ch.q1.push_back(f[kP1]);
  for (const SlotMove& move : pocket->virtual_moves) {
    f[size_t(move.slot)] = move.to;
    ch.q0.push_back(f[kP0]);
    ch.q1.push_back(f[kP1]);
  }
  SweepSpec& spec = scratch->spec;
  spec.chains = &ch;
  spec.closed = false;
  spec.window_lo.assign(pocket->count, 0);
  spec.window_hi.assign(pocket->count, uint32_t(ch.m()));
  // A pocket enclosing no positive volume (a bulge, not a notch) has no sweep.
  if (sweepVolumeNotPositive(geo, ch)) return false;
  RingSweep sweep;
  if (!runSweep(geo, spec, 4096, &sweep, nullptr, &scratch->buffers)) return false;
  if (sweep.tets.empty()) return false;  // nothing to cut: not a pocket
  pocket->tets = std::move(sweep.tets);
  pocket->cost = kTetCost * int32_t(pocket->tets.size() / 4);
  return true;
}

// The pocket moves of the run of contour moves first .. first + count - 1 (see ring_fill.h),
// appended to `out`: the run starts and ends with a move of a chain that is cut, each cut
// chain of >= 2 moves, the chord placed at each position among the other chain's moves (or,
// both chains cut, in either order). Kept when its own sweep finds positive tets.
void pocketsOfRun(const Geometry& geo, const Chains& ch, size_t first, size_t count,
                  PocketScratch* scratch, std::vector<Pocket>* out) {
  std::vector<SlotMove> bottom, top;
  for (size_t i = first; i < first + count; ++i) {
    const SlotMove move = ch.contourMove(i);
    (move.slot == kP0 ? bottom : top).push_back(move);
  }
  const int first_slot = ch.contourMove(first).slot;
  const int last_slot = ch.contourMove(first + count - 1).slot;
  for (int cut = 0; cut < 3; ++cut) {  // 0: bottom chord, 1: top chord, 2: both
    const bool cut_bottom = cut != 1, cut_top = cut != 0;
    if ((cut_bottom && bottom.size() < 2) || (cut_top && top.size() < 2)) continue;
    const bool first_cut = first_slot == kP0 ? cut_bottom : cut_top;
    const bool last_cut = last_slot == kP0 ? cut_bottom : cut_top;
    if (!first_cut || !last_cut) continue;
    std::vector<std::vector<SlotMove>> variants;
    if (cut == 2) {
      variants.push_back({bottom.back(), top.back()});
      variants.push_back({top.back(), bottom.back()});
    } else {
      const std::vector<SlotMove>& kept = cut_bottom ? top : bottom;
      const SlotMove chord = cut_bottom ? bottom.back() : top.back();
      for (size_t s = 0; s <= kept.size(); ++s) {
        std::vector<SlotMove> v(kept.begin(), kept.begin() + std::ptrdiff_t(s));
        v.push_back(chord);
        v.insert(v.end(), kept.begin() + std::ptrdiff_t(s), kept.end());
        variants.push_back(std::move(v));
      }
    }
    for (std::vector<SlotMove>& v : variants) {
      Pocket pocket;
      pocket.first = first;
      pocket.count = count;
      pocket.virtual_moves = std::move(v);
      if (fillPocket(geo, ch, &pocket, scratch)) out->push_back(std::move(pocket));
    }
  }
}

// Every pocket move of the ring's contour of at most `max_moves` moves, in the order of their
// runs (first move, then count): each run's from `cache` when a sweep of the same band searched
// it before (from this start or another; `offset` is where this contour starts along the band).
std::vector<Pocket> findPockets(const Geometry& geo, const Chains& ch, size_t max_moves,
                                size_t offset, RingPocketCache* cache) {
  std::vector<Pocket> pockets;
  const size_t n = ch.n();
  if (cache->band_size != n || cache->max_moves != max_moves) {
    cache->band_size = n;
    cache->max_moves = uint32_t(max_moves);
    cache->runs.assign(n * (max_moves + 1), RingPocketCache::Run{});
    cache->found.clear();
  }
  PocketScratch scratch;
  std::vector<Pocket> run;
  for (size_t first = 0; first < n; ++first) {
    for (size_t count = 2; count <= max_moves && first + count <= n; ++count) {
      RingPocketCache::Run& entry = cache->runs[((offset + first) % n) * (max_moves + 1) + count];
      if (entry.count == RingPocketCache::kNotSearched) {
        run.clear();
        pocketsOfRun(geo, ch, first, count, &scratch, &run);
        entry.begin = uint32_t(cache->found.size());
        entry.count = uint32_t(run.size());
        for (const Pocket& pocket : run) {
          RingPocket rp;
          rp.count = count;
          for (const SlotMove& move : pocket.virtual_moves)
            rp.virtual_moves.push_back({move.slot, move.to});
          rp.tets = pocket.tets;
          cache->found.push_back(std::move(rp));
        }
      }
      for (uint32_t k = 0; k < entry.count; ++k) {
        const RingPocket& rp = cache->found[entry.begin + k];
        Pocket pocket;
        pocket.first = first;
        pocket.count = count;
        for (const auto& move : rp.virtual_moves)
          pocket.virtual_moves.push_back({move.first, move.second});
        pocket.tets = rp.tets;
        pocket.cost = kTetCost * int32_t(pocket.tets.size() / 4);
        pockets.push_back(std::move(pocket));
      }
    }
  }
  return pockets;
}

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
  // Contour and wall vertices must differ (a shared vertex would make a front degenerate).
  std::vector<uint32_t> contour{p.p0, p.p1}, wall(p.arris_bottom);
  for (const RingContourMove& move : p.contour) contour.push_back(move.to);
  wall.insert(wall.end(), p.arris_top.begin(), p.arris_top.end());
  std::sort(contour.begin(), contour.end());
  std::sort(wall.begin(), wall.end());
  for (size_t a = 0, b = 0; a < contour.size() && b < wall.size();) {
    if (contour[a] == wall[b]) return fail("with a vertex on both the contour and the wall");
    if (contour[a] < wall[b]) {
      ++a;
    } else {
      ++b;
    }
  }
  return true;
}

}  // namespace

bool sweepRing(const RingProblem& problem, size_t max_states, RingSweep* out, std::string* why,
               RingPocketCache* cache) {
  if (!checkProblem(problem, why)) return false;
  const Geometry geo(*problem.xyz);
  Chains ch;
  const size_t n = problem.contour.size();
  ch.p0.resize(n + 1);
  ch.p1.resize(n + 1);
  ch.p0[0] = problem.p0;
  ch.p1[0] = problem.p1;
  for (size_t i = 0; i < n; ++i) {
    ch.p0[i + 1] = problem.contour[i].t0 ? problem.contour[i].to : ch.p0[i];
    ch.p1[i + 1] = problem.contour[i].t0 ? ch.p1[i] : problem.contour[i].to;
    if (ch.p0[i + 1] == ch.p0[i] && ch.p1[i + 1] == ch.p1[i]) {
      if (why != nullptr) *why = "internal: ring problem with a contour move in place";
      return false;
    }
  }
  const size_t arrises = problem.arris_bottom.size();
  const size_t m = problem.wall_loop ? 2 * arrises : 0;
  ch.q0.resize(m + 1);
  ch.q1.resize(m + 1);
  ch.q0[0] = problem.arris_bottom[0];
  ch.q1[0] = problem.arris_top[0];
  if (problem.wall_loop) {
    for (size_t r = 0; r < arrises; ++r) {
      const size_t r1 = (r + 1) % arrises;
      ch.q0[2 * r] = problem.arris_bottom[r];
      ch.q1[2 * r] = problem.arris_top[r];
      if (problem.top_first[r]) {
        ch.q0[2 * r + 1] = problem.arris_bottom[r];
        ch.q1[2 * r + 1] = problem.arris_top[r1];
      } else {
        ch.q0[2 * r + 1] = problem.arris_bottom[r1];
        ch.q1[2 * r + 1] = problem.arris_top[r];
      }
    }
    ch.q0[m] = problem.arris_bottom[0];
    ch.q1[m] = problem.arris_top[0];
    for (size_t j = 0; j < m; ++j) {
      if (ch.q0[j] == ch.q0[j + 1] && ch.q1[j] == ch.q1[j + 1]) {
        if (why != nullptr) *why = "internal: ring problem with a repeated arris";
        return false;
      }
    }
  }
  SweepSpec spec;
  spec.chains = &ch;
  spec.window_lo = problem.window_lo;
  spec.window_hi = problem.window_hi;
  spec.closed = true;
  std::vector<Pocket> pockets;
  std::vector<std::vector<uint32_t>> ending;
  if (problem.max_pocket_moves >= 2) {
    RingPocketCache own;
    pockets = findPockets(geo, ch, problem.max_pocket_moves, problem.contour_offset,
                          cache != nullptr ? cache : &own);
    ending.resize(n + 1);
    for (size_t k = 0; k < pockets.size(); ++k) {
      ending[pockets[k].first + pockets[k].count].push_back(uint32_t(k));
    }
    spec.pockets = &pockets;
    spec.pockets_ending = &ending;
  }
  RingSweep result;
  if (!runSweep(geo, spec, max_states, &result, why)) return false;
  result.wall_quads = m / 2;
  if (out != nullptr) *out = std::move(result);
  return true;
}

}  // namespace tetlod::lod::detail
