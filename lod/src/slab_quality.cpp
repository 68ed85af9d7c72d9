// The quality pass of a simplified slab (slab_quality.h).
#include "slab_quality.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "face_table.h"
#include "tetlod/lod/predicates.h"

namespace tetlod::lod::detail {

namespace {
// Whether the angle atan2(s1, c1) is below atan2(s2, c2), for s1, s2 >= 0 (angles in [0, pi]),
// without the arc tangents: by the cotangents c / s where both sines are positive.
bool angleBelow(double s1, double c1, double s2, double c2) {
  if (s1 > 0 && s2 > 0) return c1 * s2 > c2 * s1;
  // A zero sine: angle 0, or pi when the cosine's sign bit is set (atan2(0, -0) is pi).
  const int a1 = s1 > 0 ? 1 : (std::signbit(c1) ? 2 : 0);  // 0: angle 0, 1: inside, 2: pi
  const int a2 = s2 > 0 ? 1 : (std::signbit(c2) ? 2 : 0);
  return a1 < a2;
}
}  // namespace

double minDihedralDeg(const double a[3], const double b[3], const double c[3], const double d[3]) {
  const double* p[4] = {a, b, c, d};
  // The six differences p[j] - p[i] (i < j), each once; p[k] - p[i] with k < i is the exact
  // negation of p[i] - p[k].
  double diff[4][4][3];
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j)
      for (int x = 0; x < 3; ++x) {
        diff[i][j][x] = p[j][x] - p[i][x];
        diff[j][i][x] = -diff[i][j][x];
      }
  // Each edge ij with the other two vertices k < l.
  static constexpr int kEdges[6][4] = {{0, 1, 2, 3}, {0, 2, 1, 3}, {0, 3, 1, 2},
                                       {1, 2, 0, 3}, {1, 3, 0, 2}, {2, 3, 0, 1}};
  // The smallest of the six angles is chosen by angleBelow and its arc tangent taken once.
  double best_sin = 0, best_cos = -1;  // 180 degrees
  for (const auto& edge : kEdges) {
    const int i = edge[0], j = edge[1], k = edge[2], l = edge[3];
    // The angle at edge ij between the half-planes through k and l: the angle between the
    // components of (pk - pi) and (pl - pi) orthogonal to the edge.
    const double* e = diff[i][j];
    double u[3] = {diff[i][k][0], diff[i][k][1], diff[i][k][2]};
    double w[3] = {diff[i][l][0], diff[i][l][1], diff[i][l][2]};
    const double ee = e[0] * e[0] + e[1] * e[1] + e[2] * e[2];
    if (!(ee > 0)) return 0;
    const double ue = (u[0] * e[0] + u[1] * e[1] + u[2] * e[2]) / ee;
    const double we = (w[0] * e[0] + w[1] * e[1] + w[2] * e[2]) / ee;
    for (int x = 0; x < 3; ++x) {
      u[x] -= ue * e[x];
      w[x] -= we * e[x];
    }
    const double cr[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2],
                          u[0] * w[1] - u[1] * w[0]};
    const double sin_part = std::sqrt(cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2]);
    const double cos_part = u[0] * w[0] + u[1] * w[1] + u[2] * w[2];
    if (angleBelow(sin_part, cos_part, best_sin, best_cos)) {
      best_sin = sin_part;
      best_cos = cos_part;
    }
  }
  return std::atan2(best_sin, best_cos) * 180.0 / M_PI;
}

namespace {

using Tet = std::array<uint32_t, 4>;
constexpr uint32_t kNone = FaceTable::kNone;
// Face f of a tet: the three vertices other than local vertex f.
constexpr int kFace[4][3] = {{1, 2, 3}, {0, 2, 3}, {0, 1, 3}, {0, 1, 2}};

FaceKey keyOf(uint32_t a, uint32_t b, uint32_t c) {
  FaceKey k{a, b, c};
  std::sort(k.begin(), k.end());
  return k;
}

/// Most tets around an edge that edge removal replaces.
constexpr size_t kMaxRing = 7;

class SlabFlipper {
 public:
  explicit SlabFlipper(const SlabMesh& slab) {
    const size_t n = slab.vertexCount();
    pos_.resize(3 * n);
    for (size_t i = 0; i < 3 * n; ++i) pos_[i] = slab.positions[i];
    faces_.reserve(2 * slab.tetCount() + 16);
    changed_.assign(n, 0);
  }

  /// Advanced by every flip; changed_[v] is its value at the last flip of a tet holding v.
  uint32_t clock() const { return clock_; }
  /// Whether a flip has changed a tet holding a vertex of t after time `since`. improve(t)
  /// reads only tets that hold a vertex of t (the tets across its faces, the rings around its
  /// edges) and the fixed positions, so when nothing changed it would fail again.
  bool changedSince(uint32_t t, uint32_t since) const {
    for (uint32_t v : tets_[t])
      if (changed_[v] > since) return true;
    return false;
  }

  Status build(const SlabMesh& slab) {
    for (size_t t = 0; t < slab.tetCount(); ++t) {
      const Tet q{slab.tets[4 * t], slab.tets[4 * t + 1], slab.tets[4 * t + 2],
                  slab.tets[4 * t + 3]};
      if (orient(q) <= 0)
        return Status(StatusCode::kInvalidArgument,
                      "improveSlabQuality: tet " + std::to_string(t) + " is not positive");
      if (add(q) == kNone)
        return Status(
            StatusCode::kInvalidArgument,
            "improveSlabQuality: a face of tet " + std::to_string(t) + " is in more than two tets");
    }
    return Status::ok();
  }

  double quality(uint32_t t) const { return quality_[t]; }
  size_t size() const { return tets_.size(); }
  bool alive(uint32_t t) const { return alive_[t] != 0; }

  double minQuality() const {
    double m = 180;
    for (uint32_t t = 0; t < tets_.size(); ++t)
      if (alive_[t]) m = std::min(m, quality_[t]);
    return m;
  }

  /// The best flip touching t that raises the smallest angle of the tets it replaces; done.
  bool improve(uint32_t t, SlabQualityStats& stats) {
    const Tet q = tets_[t];
    double best_gain = 0;
    std::vector<uint32_t> best_old;
    std::vector<Tet> best_new;
    std::vector<uint32_t> old;
    std::vector<Tet> made;
    auto worstOf = [&](const std::vector<uint32_t>& tets) {
      double w = 180;
      for (uint32_t o : tets) w = std::min(w, quality_[o]);
      return w;
    };
    auto consider = [&]() {
      const double before = worstOf(old);
      double after = 180;
      for (const Tet& m : made) {
        if (orient(m) <= 0) return;
        after = std::min(after, qualityOf(m));
        // The flip cannot beat the best so far: the rest need not be measured.
        if (!(after - before > best_gain + 1e-9)) return;
      }
      const double gain = after - before;
      if (gain > best_gain + 1e-9) {
        best_gain = gain;
        best_old = old;
        best_new = made;
      }
    };
    // 2-3 across each interior face.
    for (int f = 0; f < 4; ++f) {
      const uint32_t n = across(t, f);
      if (n == kNone) continue;
      const uint32_t e = apexOf(n, q[kFace[f][0]], q[kFace[f][1]], q[kFace[f][2]]);
      old = {t, n};
      made.clear();
      for (int k = 0; k < 4; ++k) {
        if (k == f) continue;
        Tet m = q;
        m[k] = e;
        made.push_back(m);
      }
      consider();
    }
    // 3-2 of each edge with three tets around it.
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j) {
        int k = 0;
        while (k == i || k == j) ++k;
        const int l = 6 - i - j - k;
        // The tets across the two faces of t containing edge ij.
        const uint32_t n1 = across(t, l), n2 = across(t, k);
        if (n1 == kNone || n2 == kNone) continue;
        const uint32_t e1 = apexOf(n1, q[i], q[j], q[k]);
        const uint32_t e2 = apexOf(n2, q[i], q[j], q[l]);
        if (e1 != e2 || find(keyOf(q[i], q[j], e1), n1) != n2) continue;
        old = {t, n1, n2};
        Tet a = q, b = q;
        a[j] = e1;  // q[i], q[k], q[l], e
        b[i] = e1;  // q[j], q[k], q[l], e
        made = {a, b};
        consider();
      }
    // Edge removal of each edge with 4 .. kMaxRing tets around it: the ring's polygon is
    // triangulated for the best smallest angle (dynamic program over its sub-polygons) and
    // each triangle joined to both ends of the edge.
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j) {
        std::vector<uint32_t> ring;
        if (!ringOf(t, q[i], q[j], old, ring) || ring.size() < 4) continue;
        if (edgeRemoval(q[i], q[j], ring, worstOf(old), best_gain + 1e-9, made)) consider();
      }
    if (best_new.empty()) return false;
    ++clock_;
    for (uint32_t o : best_old)
      for (uint32_t v : tets_[o]) changed_[v] = clock_;
    for (uint32_t o : best_old) remove(o);
    for (const Tet& m : best_new) add(m);  // cannot fail: the old tets' faces were freed
    if (best_old.size() == 2)
      ++stats.flips23;
    else if (best_old.size() == 3 && best_new.size() == 2)
      ++stats.flips32;
    else {
      ++stats.edge_removals;
      stats.removal_old_tets += best_old.size();
      stats.removal_new_tets += best_new.size();
    }
    return true;
  }

  /// The tets around edge ab of tet t, and their other vertices in ring order; false when the
  /// edge is on the boundary (the ring is open) or has more than kMaxRing tets.
  bool ringOf(uint32_t t, uint32_t a, uint32_t b, std::vector<uint32_t>& tets,
              std::vector<uint32_t>& ring) const {
    tets.clear();
    ring.clear();
    uint32_t c = kNone, d = kNone;
    for (uint32_t x : tets_[t])
      if (x != a && x != b) (c == kNone ? c : d) = x;
    tets.push_back(t);
    ring.push_back(c);
    ring.push_back(d);
    uint32_t cur = t;
    for (;;) {
      const uint32_t next = find(keyOf(a, b, ring.back()), cur);
      if (next == kNone) return false;
      const uint32_t e = apexOf(next, a, b, ring.back());
      if (e == ring.front()) {
        tets.push_back(next);
        return true;
      }
      if (ring.size() >= kMaxRing) return false;
      tets.push_back(next);
      ring.push_back(e);
      cur = next;
    }
  }

  /// The best triangulation of the ring polygon of edge ab (see improve) as new tets, each
  /// positive; false when none has all its tets positive and its faces new, or none raises the
  /// smallest angle from `before` by more than `gain` (improve's test; a triangle with a tet
  /// that does not is left out, which keeps the best triangulation when it passes).
  bool edgeRemoval(uint32_t a, uint32_t b, const std::vector<uint32_t>& ring, double before,
                   double gain, std::vector<Tet>& made) const {
    const size_t k = ring.size();
    // best[s][e]: the best smallest angle of the sub-polygon ring[s .. e]; -1: none.
    double best[kMaxRing][kMaxRing];
    int split[kMaxRing][kMaxRing];
    for (size_t s = 0; s + 1 < k; ++s) best[s][s + 1] = 180;
    auto positive = [&](uint32_t x, uint32_t y, uint32_t z, uint32_t apex) {
      Tet m{apex, x, y, z};
      if (orient(m) < 0) std::swap(m[2], m[3]);
      return m;
    };
    for (size_t len = 2; len < k; ++len)
      for (size_t s = 0; s + len < k; ++s) {
        const size_t e = s + len;
        best[s][e] = -1;
        for (size_t m = s + 1; m < e; ++m) {
          if (best[s][m] < 0 || best[m][e] < 0) continue;
          const uint32_t x = ring[s], y = ring[m], z = ring[e];
          const int oa = orient3d(p(x), p(y), p(z), p(a)), ob = orient3d(p(x), p(y), p(z), p(b));
          if (oa == 0 || ob == 0 || (oa > 0) == (ob > 0)) continue;
          if (faces_.contains(keyOf(x, y, z))) continue;
          const double qa = qualityOf(positive(x, y, z, a));
          if (!(qa - before > gain)) continue;
          const double qb = qualityOf(positive(x, y, z, b));
          if (!(qb - before > gain)) continue;
          const double v = std::min({best[s][m], best[m][e], qa, qb});
          if (v > best[s][e]) best[s][e] = v, split[s][e] = int(m);
        }
      }
    if (best[0][k - 1] <= 0) return false;
    made.clear();
    std::vector<std::pair<size_t, size_t>> todo{{0, k - 1}};
    while (!todo.empty()) {
      const auto [s, e] = todo.back();
      todo.pop_back();
      if (e - s < 2) continue;
      const size_t m = size_t(split[s][e]);
      // The diagonals' faces with a and b must be new too.
      for (const auto& [u, w] : {std::pair<size_t, size_t>{s, m}, {m, e}})
        if (w - u >= 2 &&
            (faces_.contains(keyOf(a, ring[u], ring[w])) ||
             faces_.contains(keyOf(b, ring[u], ring[w]))))
          return false;
      made.push_back(positive(ring[s], ring[m], ring[e], a));
      made.push_back(positive(ring[s], ring[m], ring[e], b));
      todo.push_back({s, m});
      todo.push_back({m, e});
    }
    return true;
  }

  void writeBack(SlabMesh& slab) const {
    slab.tets.clear();
    for (uint32_t t = 0; t < tets_.size(); ++t)
      if (alive_[t]) slab.tets.insert(slab.tets.end(), tets_[t].begin(), tets_[t].end());
  }

 private:
  uint32_t clock_ = 0;
  std::vector<uint32_t> changed_;
  const double* p(uint32_t v) const { return &pos_[3 * size_t(v)]; }
  int orient(const Tet& q) const { return orient3d(p(q[0]), p(q[1]), p(q[2]), p(q[3])); }
  double qualityOf(const Tet& q) const {
    return minDihedralDeg(p(q[0]), p(q[1]), p(q[2]), p(q[3]));
  }

  /// Registers a tet; kNone (and nothing changed) when one of its faces is already in two.
  uint32_t add(const Tet& q) {
    const uint32_t t = uint32_t(tets_.size());
    for (int f = 0; f < 4; ++f) {
      const FaceTable::Value* on =
          faces_.find(keyOf(q[kFace[f][0]], q[kFace[f][1]], q[kFace[f][2]]));
      if (on != nullptr && (*on)[0] != kNone && (*on)[1] != kNone) return kNone;
    }
    tets_.push_back(q);
    alive_.push_back(1);
    quality_.push_back(qualityOf(q));
    for (int f = 0; f < 4; ++f) {
      auto [it, inserted] = faces_.tryEmplace(
          keyOf(q[kFace[f][0]], q[kFace[f][1]], q[kFace[f][2]]), std::array<uint32_t, 2>{t, kNone});
      if (!inserted) (*it)[(*it)[0] == kNone ? 0 : 1] = t;
    }
    return t;
  }

  void remove(uint32_t t) {
    alive_[t] = 0;
    const Tet& q = tets_[t];
    for (int f = 0; f < 4; ++f) {
      const FaceKey key = keyOf(q[kFace[f][0]], q[kFace[f][1]], q[kFace[f][2]]);
      FaceTable::Value& pair = *faces_.find(key);
      if (pair[0] == t) pair[0] = kNone;
      if (pair[1] == t) pair[1] = kNone;
      if (pair[0] == kNone && pair[1] == kNone) faces_.erase(key);
    }
  }

  /// The other tet on face `key` than t, or kNone.
  uint32_t find(const FaceKey& key, uint32_t t) const {
    const FaceTable::Value* it = faces_.find(key);
    if (it == nullptr) return kNone;
    const auto& pair = *it;
    return pair[0] == t ? pair[1] : (pair[1] == t ? pair[0] : kNone);
  }
  uint32_t across(uint32_t t, int f) const {
    const Tet& q = tets_[t];
    return find(keyOf(q[kFace[f][0]], q[kFace[f][1]], q[kFace[f][2]]), t);
  }
  uint32_t apexOf(uint32_t n, uint32_t a, uint32_t b, uint32_t c) const {
    for (uint32_t x : tets_[n])
      if (x != a && x != b && x != c) return x;
    return kNone;
  }

  std::vector<double> pos_;
  std::vector<Tet> tets_;
  std::vector<uint8_t> alive_;
  std::vector<double> quality_;
  FaceTable faces_;
};

}  // namespace

Status improveSlabQuality(SlabMesh& slab, double target_deg, int max_passes,
                          SlabQualityStats* stats) {
  SlabQualityStats local;
  SlabFlipper flipper(slab);
  TETLOD_RETURN_IF_ERROR(flipper.build(slab));
  local.min_dihedral_before = flipper.minQuality();
  std::vector<std::pair<double, uint32_t>> bad;
  // When improve(t) last found nothing (never: kNever); tried again only after a flip near t.
  constexpr uint32_t kNever = UINT32_MAX;
  std::vector<uint32_t> failed_at;
  for (int pass = 0; pass < max_passes; ++pass) {
    bad.clear();
    for (uint32_t t = 0; t < flipper.size(); ++t)
      if (flipper.alive(t) && flipper.quality(t) < target_deg)
        bad.push_back({flipper.quality(t), t});
    std::sort(bad.begin(), bad.end());
    failed_at.resize(flipper.size(), kNever);
    bool changed = false;
    for (const auto& [q, t] : bad) {
      if (!flipper.alive(t)) continue;
      if (failed_at[t] != kNever && !flipper.changedSince(t, failed_at[t])) continue;
      if (flipper.improve(t, local))
        changed = true;
      else
        failed_at[t] = flipper.clock();
    }
    if (!changed) break;
  }
  local.min_dihedral_after = flipper.minQuality();
  flipper.writeBack(slab);
  if (stats) stats->add(local);
  return Status::ok();
}

}  // namespace tetlod::lod::detail
