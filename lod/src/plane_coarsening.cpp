// In-plane coarsening of a conforming level (plane_coarsening.h).
#include "tetlod/lod/plane_coarsening.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <map>
#include <queue>
#include <string>
#include <tuple>

#include "plane_geometry.h"
#include "slab_quality.h"
#include "tet_collapse.h"
#include "tetlod/lod/predicates.h"

namespace tetlod::lod {

namespace {

using detail::CollapseRefusal;
using detail::PlaneFaceRule;
using detail::TetCollapser;
using detail::Tri;

/// (plane, x bits, y bits): the same vertex in both slabs of a shared plane.
using PointKey = std::array<uint32_t, 3>;

constexpr double kNever = std::numeric_limits<double>::infinity();

/// One slab's part of a collapse: v -> u in slab `slab`.
struct Side {
  size_t slab;
  uint32_t v, u;
};

/// (cost, slab, v, u); the smallest cost first, ties by index (deterministic).
using Entry = std::tuple<double, size_t, uint32_t, uint32_t>;
using MinHeap = std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>>;


class LevelCoarsener {
 public:
  LevelCoarsener(std::vector<SlabMesh>& slabs, const PlaneCoarseningOptions& options,
                 PlaneCoarseningStats& stats)
      : slabs_(slabs), options_(options), stats_(stats), engines_(slabs.size()),
        vertex_of_(slabs.size()) {}

  Status build() {
    for (size_t i = 0; i < slabs_.size(); ++i) {
      TetCollapser& e = engines_[i];
      e.setQuadrics(false);  // in-plane collapses are judged by angles and contours only
      TETLOD_RETURN_IF_ERROR(e.build(slabs_[i]));
      TETLOD_RETURN_IF_ERROR(e.prepare(0));
      // The engine has the tets now; writeBack reads the slab's vertex arrays only.
      std::vector<uint32_t>().swap(slabs_[i].tets);
      auto& keyed = vertex_of_[i];
      for (uint32_t v = 0; v < uint32_t(e.vertexCount()); ++v)
        if (e.used(v)) keyed.emplace_back(keyOf(i, v), v);
      // By key; of vertices with the same key, the first.
      std::sort(keyed.begin(), keyed.end());
      keyed.erase(std::unique(keyed.begin(), keyed.end(),
                              [](const auto& x, const auto& y) { return x.first == y.first; }),
                  keyed.end());
      keyed.shrink_to_fit();
      stats_.tets_before += e.tetCount();
    }
    tets_ = stats_.tets_before;
    return Status::ok();
  }

  Status run() {
    bool progress = true;
    while (tets_ > options_.target_tets && progress) {
      auto inside = interiorPass();
      if (!inside) return inside.status();
      progress = *inside;
      if (tets_ > options_.target_tets && options_.contour_tolerance_mm > 0) {
        auto contour = contourPass();
        if (!contour) return contour.status();
        progress = *contour || progress;
      }
    }
    for (size_t i = 0; i < slabs_.size(); ++i) engines_[i].writeBack(slabs_[i]);
    stats_.tets_after = tets_;
    return Status::ok();
  }

 private:
  PointKey keyOf(size_t i, uint32_t v) const {
    const SlabMesh& slab = slabs_[i];
    return {slab.vertex_plane[v], coordinateBits(slab.positions[3 * size_t(v)]),
            coordinateBits(slab.positions[3 * size_t(v) + 1])};
  }

  /// The vertex of key `k` in slab j, or UINT32_MAX.
  uint32_t find(size_t j, const PointKey& k) {
    const auto& keyed = vertex_of_[j];
    auto it = std::lower_bound(keyed.begin(), keyed.end(), k,
                               [](const auto& x, const PointKey& key) { return x.first < key; });
    return it == keyed.end() || it->first != k || !engines_[j].used(it->second) ? UINT32_MAX
                                                                                : it->second;
  }

  /// The third vertex of the boundary face of slab i on the plane of a and b that contains the
  /// edge a-b (UINT32_MAX when there is none).
  uint32_t planeFaceThird(size_t i, uint32_t a, uint32_t b) {
    TetCollapser& e = engines_[i];
    e.boundaryFaces(a, faces_);
    const uint32_t p = e.plane(a);
    for (const Tri& f : faces_) {
      if (e.plane(f[0]) != p || e.plane(f[1]) != p || e.plane(f[2]) != p) continue;
      if (f[0] != b && f[1] != b && f[2] != b) continue;
      for (uint32_t x : f)
        if (x != a && x != b) return x;
    }
    return UINT32_MAX;
  }

  /// The slab on the other side of v's plane, if it shares that plane (else SIZE_MAX).
  size_t otherSlab(size_t i, uint32_t v) const {
    const uint32_t plane = engines_[i].plane(v);
    const bool top = plane == slabs_[i].top_plane;
    if ((top && i + 1 >= slabs_.size()) || (!top && i == 0)) return SIZE_MAX;
    const size_t other = top ? i + 1 : i - 1;
    if (top ? slabs_[other].bottom_plane != plane : slabs_[other].top_plane != plane)
      return SIZE_MAX;
    return other;
  }

  /// The slab on the other side of v's plane that holds v too, if any.
  bool partner(size_t i, uint32_t v, size_t* j, uint32_t* pv) {
    const size_t other = otherSlab(i, v);
    if (other == SIZE_MAX) return false;
    const uint32_t x = find(other, keyOf(i, v));
    if (x == UINT32_MAX) return false;
    *j = other;
    *pv = x;
    return true;
  }

  /// The collapse v -> u of slab i on every slab holding v; false when u is missing on one.
  bool sidesOf(size_t i, uint32_t v, uint32_t u, std::vector<Side>& sides) {
    sides.assign(1, Side{i, v, u});
    size_t j;
    uint32_t pv;
    if (!partner(i, v, &j, &pv)) return true;
    const uint32_t pu = find(j, keyOf(i, u));
    if (pu == UINT32_MAX) return false;
    sides.push_back(Side{j, pv, pu});
    return true;
  }

  /// Trial on every side, then the commit (the sides of a shared plane stay identical).
  StatusOr<bool> commit(const std::vector<Side>& sides) {
    for (const Side& s : sides) {
      const CollapseRefusal r = engines_[s.slab].tryCollapse(s.v, s.u, PlaneFaceRule::kInPlane);
      if (r == CollapseRefusal::kNotEdge) return false;
      if (r != CollapseRefusal::kNone) {
        ++stats_.refused;
        return false;
      }
    }
    size_t before = 0, after = 0;
    for (const Side& s : sides) {
      TetCollapser& e = engines_[s.slab];
      before += e.tetCount();
      if (e.collapseWithoutFlips(s.v, s.u, PlaneFaceRule::kInPlane) != CollapseRefusal::kNone)
        return Status(StatusCode::kInternal,
                      "coarsenLevelPlanes: a collapse accepted on trial was refused");
      after += e.tetCount();
    }
    tets_ -= before - after;
    ++(sides.size() > 1 ? stats_.removed_shared : stats_.removed_single);
    return true;
  }

  bool movable(const Side& s) const { return slabs_[s.slab].vertex_flags[s.v] == 0; }

  double length2(size_t i, uint32_t a, uint32_t b) const {
    const double *p = engines_[i].pos(a), *q = engines_[i].pos(b);
    return (p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]);
  }

  /// Vertices inside the plane regions (every side), shortest in-plane edge first.
  StatusOr<bool> interiorPass() {
    bool any = false, changed = true;
    while (tets_ > options_.target_tets && changed) {
      changed = false;
      MinHeap heap;
      for (size_t i = 0; i < slabs_.size(); ++i) {
        TetCollapser& e = engines_[i];
        for (uint32_t v = 0; v < uint32_t(e.vertexCount()); ++v) {
          if (!e.used(v) || slabs_[i].vertex_flags[v] != 0 || !e.insidePlaneRegion(v)) continue;
          size_t j;
          uint32_t pv;
          if (partner(i, v, &j, &pv) && j < i) continue;  // queued from the lower slab
          pushPlaneEdges(heap, i, v, false);
        }
      }
      while (!heap.empty() && tets_ > options_.target_tets) {
        const auto [len, i, v, u] = heap.top();
        heap.pop();
        (void)len;
        TetCollapser& e = engines_[i];
        if (!e.used(v) || !e.used(u) || !sidesOf(i, v, u, sides_)) continue;
        bool ok = true;
        for (const Side& s : sides_)
          ok = ok && movable(s) && engines_[s.slab].insidePlaneRegion(s.v);
        if (!ok) continue;
        auto done = commit(sides_);
        if (!done) return done.status();
        if (!*done) continue;
        changed = any = true;
        pushPlaneEdges(heap, i, u, true);
      }
    }
    return any;
  }

  /// Queues v's in-plane edges; `around`: also the edges into v from its plane neighbours.
  void pushPlaneEdges(MinHeap& heap, size_t i, uint32_t v, bool around) {
    TetCollapser& e = engines_[i];
    e.neighbours(v, nb_);
    for (uint32_t w : nb_) {
      if (e.plane(w) != e.plane(v)) continue;
      heap.push({length2(i, v, w), i, v, w});
      if (around) heap.push({length2(i, w, v), i, w, v});
    }
  }

  /// The contour error of collapsing v -> u of slab i (kNever when it is not a contour move
  /// allowed on every side): on each side where v is a contour vertex, u must be one of its two
  /// contour neighbours and the error is v's distance to the segment from u to the other one;
  /// plus the error the vertex already carries. `others` gets those other neighbours' keys.
  double contourCost(size_t i, uint32_t v, uint32_t u, std::vector<PointKey>* others) {
    if (!sidesOf(i, v, u, sides_)) return kNever;
    if (others) others->clear();
    double cost = -1;
    for (const Side& s : sides_) {
      if (!movable(s)) return kNever;
      TetCollapser& e = engines_[s.slab];
      e.contourNeighbours(s.v, nb_);
      if (nb_.size() == 2 && (nb_[0] == s.u || nb_[1] == s.u)) {
        const uint32_t w = nb_[0] == s.u ? nb_[1] : nb_[0];
        if (e.leavesRidge(s.u, w)) return kNever;
        cost = std::max(cost, detail::segmentDistance2d(e.pos(s.u), e.pos(w), e.pos(s.v)));
        if (others) others->push_back(keyOf(s.slab, w));
      } else if (!nb_.empty() || !e.insidePlaneRegion(s.v)) {
        return kNever;  // a pinch, a meeting of contours, or u off v's contour
      }
    }
    if (cost < 0) return kNever;  // inside every region: the interior pass's move
    // The two regions of a shared plane must not come to meet along an edge from opposite sides
    // (the level's boundary would pinch there): where the new contour edge u-w of a side is a
    // contour edge of the slab across the plane too, both regions must lie on the same side.
    for (const Side& s : sides_) {
      if (!options_.keep_regions_apart) break;
      const size_t j = otherSlab(s.slab, s.v);
      if (j == SIZE_MAX) continue;
      TetCollapser& e = engines_[s.slab];
      e.contourNeighbours(s.v, nb_);
      if (nb_.size() != 2) continue;
      const uint32_t w = nb_[0] == s.u ? nb_[1] : nb_[0];
      const uint32_t uj = find(j, keyOf(s.slab, s.u)), wj = find(j, keyOf(s.slab, w));
      if (uj == UINT32_MAX || wj == UINT32_MAX) continue;
      engines_[j].contourNeighbours(uj, around_);
      if (std::find(around_.begin(), around_.end(), wj) == around_.end()) continue;
      // The region of side s next to u-w after the collapse: the plane face on (v, w), renamed.
      const uint32_t x = planeFaceThird(s.slab, s.v, w);
      const uint32_t y = planeFaceThird(j, uj, wj);
      if (x == UINT32_MAX || y == UINT32_MAX) return kNever;
      const double* pu = e.pos(s.u);
      const double* pw = e.pos(w);
      const int sx = orient2d(pu, pw, e.pos(x));
      const int sy = orient2d(pu, pw, engines_[j].pos(y));
      if (sx == 0 || sy == 0 || sx != sy) return kNever;
    }
    auto it = carried_.find(keyOf(i, v));
    if (it != carried_.end()) cost += it->second;
    return cost <= options_.contour_tolerance_mm ? cost : kNever;
  }

  void pushContourMoves(MinHeap& heap, size_t i, uint32_t x) {
    TetCollapser& e = engines_[i];
    e.contourNeighbours(x, around_);
    const std::vector<uint32_t> nb = around_;
    for (uint32_t y : nb) {
      for (auto [v, u] : {std::pair{x, y}, std::pair{y, x}}) {
        const double c = contourCost(i, v, u, nullptr);
        if (c != kNever) heap.push({c, i, v, u});
      }
    }
  }

  /// Contour vertices along their contours, smallest error first, within the tolerance.
  StatusOr<bool> contourPass() {
    bool any = false;
    MinHeap heap;
    for (size_t i = 0; i < slabs_.size(); ++i) {
      TetCollapser& e = engines_[i];
      for (uint32_t v = 0; v < uint32_t(e.vertexCount()); ++v) {
        if (!e.used(v) || slabs_[i].vertex_flags[v] != 0) continue;
        e.contourNeighbours(v, around_);
        const std::vector<uint32_t> nb = around_;
        for (uint32_t u : nb) {
          const double c = contourCost(i, v, u, nullptr);
          if (c != kNever) heap.push({c, i, v, u});
        }
      }
    }
    std::vector<PointKey> others;
    while (!heap.empty() && tets_ > options_.target_tets) {
      const auto [queued, i, v, u] = heap.top();
      heap.pop();
      TetCollapser& e = engines_[i];
      if (!e.used(v) || !e.used(u)) continue;
      const double c = contourCost(i, v, u, &others);
      if (c == kNever) continue;
      if (c > queued) {  // stale: a neighbour moved since
        heap.push({c, i, v, u});
        continue;
      }
      const PointKey ku = keyOf(i, u);
      auto done = commit(sides_);
      if (!done) return done.status();
      if (!*done) continue;
      any = true;
      ++stats_.removed_contour;
      others.push_back(ku);
      for (const PointKey& k : others) {
        double& carried = carried_[k];
        carried = std::max(carried, c);
      }
      for (const PointKey& k : others)
        for (size_t j = 0; j < slabs_.size(); ++j) {
          const uint32_t x = find(j, k);
          if (x != UINT32_MAX) pushContourMoves(heap, j, x);
        }
    }
    return any;
  }

 public:
  /// The sliver collapses (collapsePlaneSlivers): passes over the vertices inside the plane
  /// regions whose star has a tet below `target_deg`, worst star first; each is collapsed into
  /// the plane neighbour that gives the best smallest angle of the renamed tets, when that beats
  /// the star's (on every side of a shared plane together).
  Status sliverPasses(double target_deg, size_t min_tets, int max_passes) {
    // A vertex whose try found nothing to do from its star alone (its star's worst angle not
    // below the target, or inside its regions no neighbour to collapse into that beats it) is
    // passed over until a tet of its star changes on one of its sides (TetCollapser::changedAt):
    // that try reads only the star and the fixed positions. The engine stamps, per side, when
    // it was made; kUnset: none yet.
    constexpr uint64_t kUnset = UINT64_MAX;
    std::vector<std::vector<std::array<uint64_t, 2>>> quiet(slabs_.size());
    for (size_t i = 0; i < slabs_.size(); ++i)
      quiet[i].assign(engines_[i].vertexCount(), {kUnset, kUnset});
    for (int pass = 0; pass < max_passes && tets_ > min_tets; ++pass) {
      std::vector<std::tuple<double, size_t, uint32_t>> candidates;  // (worst, slab, v)
      // Each tet's smallest angle is taken once in the scan (a tet is in the stars of its four
      // vertices, on both sides of a shared plane); nothing changes before the scan ends.
      std::vector<std::vector<double>> angle(slabs_.size());
      for (size_t i = 0; i < slabs_.size(); ++i)
        angle[i].assign(engines_[i].tetSlots(), std::numeric_limits<double>::quiet_NaN());
      for (size_t i = 0; i < slabs_.size(); ++i) {
        TetCollapser& e = engines_[i];
        for (uint32_t v = 0; v < uint32_t(e.vertexCount()); ++v) {
          if (!e.used(v) || slabs_[i].vertex_flags[v] != 0) continue;
          if (!e.insidePlaneRegion(v) && !(options_.contour_tolerance_mm > 0)) continue;
          size_t j;
          uint32_t pv;
          if (partner(i, v, &j, &pv) && j < i) continue;  // taken from the lower slab
          if (!sidesOf(i, v, v, sides_)) continue;
          double worst = 180;
          for (const Side& s : sides_) {
            TetCollapser& se = engines_[s.slab];
            for (uint32_t t : se.star(s.v)) {
              double& a = angle[s.slab][t];
              if (std::isnan(a)) {
                const uint32_t* q = se.tet(t);
                a = detail::minDihedralDeg(se.pos(q[0]), se.pos(q[1]), se.pos(q[2]), se.pos(q[3]));
              }
              worst = std::min(worst, a);
            }
          }
          if (worst < target_deg) candidates.emplace_back(worst, i, v);
        }
      }
      std::sort(candidates.begin(), candidates.end());
      bool changed = false;
      for (const auto& [queued, i, v] : candidates) {
        (void)queued;
        if (tets_ <= min_tets) break;
        TetCollapser& e = engines_[i];
        if (!e.used(v) || !sidesOf(i, v, v, sides_)) continue;
        std::array<uint64_t, 2>& calm = quiet[i][v];
        if (calm[0] != kUnset && sides_.size() <= 2) {
          bool same = true;
          for (size_t k = 0; k < sides_.size() && same; ++k)
            same = engines_[sides_[k].slab].changedAt(sides_[k].v) <= calm[k];
          if (same) continue;
        }
        // Marks this try as one that read the star only (see `quiet`).
        const std::vector<Side> own = sides_;
        auto markQuiet = [&] {
          if (own.size() > 2) return;
          for (size_t k = 0; k < own.size(); ++k) calm[k] = engines_[own[k].slab].stamp();
        };
        bool ok = true, inside = true;
        for (const Side& s : sides_) {
          ok = ok && movable(s);
          inside = inside && engines_[s.slab].insidePlaneRegion(s.v);
        }
        if (!ok || (!inside && !(options_.contour_tolerance_mm > 0))) continue;
        const double before = worstAround(sides_, false);
        if (before >= target_deg) {
          markQuiet();
          continue;
        }
        // Inside every region: any plane neighbour. On a contour: along it, within the contour
        // tolerance (contourCost: the pinch rules, and the error the vertex already carries).
        auto sidesFor = [&](uint32_t u) {
          if (inside) return sidesOf(i, v, u, sides_);
          return contourCost(i, v, u, nullptr) != kNever;
        };
        e.neighbours(v, nb_);
        const std::vector<uint32_t> around = nb_;
        std::vector<std::pair<double, uint32_t>> options;  // (-angle after, u)
        for (uint32_t u : around) {
          if (e.plane(u) != e.plane(v) || !sidesFor(u)) continue;
          const double after = worstAround(sides_, true, before);
          if (after > before) options.emplace_back(-after, u);
        }
        std::sort(options.begin(), options.end());
        if (options.empty() && inside) markQuiet();
        std::vector<PointKey> others;
        for (const auto& [negative_after, u] : options) {
          (void)negative_after;
          const double cost = inside ? 0 : contourCost(i, v, u, &others);
          if (!inside && cost == kNever) continue;
          if (inside && !sidesOf(i, v, u, sides_)) continue;
          // The tets on the edge go: never below min_tets.
          size_t on_edge = 0;
          for (const Side& s : sides_) {
            TetCollapser& se = engines_[s.slab];
            for (uint32_t t : se.star(s.v)) {
              const uint32_t* q = se.tet(t);
              on_edge += q[0] == s.u || q[1] == s.u || q[2] == s.u || q[3] == s.u;
            }
          }
          if (tets_ < min_tets + on_edge) continue;
          const PointKey ku = keyOf(i, u);
          auto done = commit(sides_);
          if (!done) return done.status();
          if (*done) {
            changed = true;
            if (!inside) {
              ++stats_.removed_contour;
              others.push_back(ku);
              for (const PointKey& k : others) {
                double& carried = carried_[k];
                carried = std::max(carried, cost);
              }
            }
            break;
          }
        }
      }
      if (!changed) break;
    }
    for (size_t i = 0; i < slabs_.size(); ++i) engines_[i].writeBack(slabs_[i]);
    stats_.tets_after = tets_;
    return Status::ok();
  }

 private:
  /// The smallest dihedral angle of the tets of v on every side (`collapsed`: of the tets
  /// v -> u leaves, renamed; the tets on the edge vanish). Once it is at or below `floor` the
  /// rest is not measured: the value returned is then some angle at or below the floor.
  double worstAround(const std::vector<Side>& sides, bool collapsed,
                     double floor = -std::numeric_limits<double>::infinity()) {
    double worst = 180;
    for (const Side& s : sides) {
      TetCollapser& e = engines_[s.slab];
      for (uint32_t t : e.star(s.v)) {
        const uint32_t* q = e.tet(t);
        const double* p[4];
        bool on_edge = false;
        for (int k = 0; k < 4; ++k) {
          on_edge = on_edge || (collapsed && q[k] == s.u);
          p[k] = e.pos(collapsed && q[k] == s.v ? s.u : q[k]);
        }
        if (!on_edge) worst = std::min(worst, detail::minDihedralDeg(p[0], p[1], p[2], p[3]));
        if (worst <= floor) return worst;
      }
    }
    return worst;
  }

  std::vector<SlabMesh>& slabs_;
  const PlaneCoarseningOptions& options_;
  PlaneCoarseningStats& stats_;
  std::vector<TetCollapser> engines_;
  // Per slab: its vertices by key, sorted (one per key).
  std::vector<std::vector<std::pair<PointKey, uint32_t>>> vertex_of_;
  std::map<PointKey, double> carried_;  // contour error a vertex already stands for (mm)
  size_t tets_ = 0;
  std::vector<Side> sides_;
  std::vector<uint32_t> nb_, around_;
  std::vector<Tri> faces_;
};

}  // namespace

Status coarsenLevelPlanes(std::vector<SlabMesh>& slabs, const PlaneCoarseningOptions& options,
                          PlaneCoarseningStats* stats) {
  if (!(options.contour_tolerance_mm >= 0) || !std::isfinite(options.contour_tolerance_mm))
    return Status(StatusCode::kInvalidArgument,
                  "coarsenLevelPlanes: the contour tolerance must be finite and >= 0, got " +
                      std::to_string(options.contour_tolerance_mm));
  const auto start = std::chrono::steady_clock::now();
  PlaneCoarseningStats local;
  LevelCoarsener coarsener(slabs, options, local);
  TETLOD_RETURN_IF_ERROR(coarsener.build());
  TETLOD_RETURN_IF_ERROR(coarsener.run());
  local.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (stats) *stats = local;
  return Status::ok();
}

Status collapsePlaneSlivers(std::vector<SlabMesh>& slabs, double target_deg, size_t min_tets,
                            PlaneCoarseningStats* stats, double contour_tolerance_mm) {
  if (!(target_deg >= 0) || !(target_deg <= 180))
    return Status(StatusCode::kInvalidArgument,
                  "collapsePlaneSlivers: the angle must be in [0, 180] degrees, got " +
                      std::to_string(target_deg));
  const auto start = std::chrono::steady_clock::now();
  if (!(contour_tolerance_mm >= 0) || !std::isfinite(contour_tolerance_mm))
    return Status(StatusCode::kInvalidArgument,
                  "collapsePlaneSlivers: the contour tolerance must be finite and >= 0, got " +
                      std::to_string(contour_tolerance_mm));
  PlaneCoarseningOptions options;
  options.contour_tolerance_mm = contour_tolerance_mm;
  PlaneCoarseningStats local;
  LevelCoarsener coarsener(slabs, options, local);
  TETLOD_RETURN_IF_ERROR(coarsener.build());
  TETLOD_RETURN_IF_ERROR(coarsener.sliverPasses(target_deg, min_tets, 4));
  local.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (stats) *stats = local;
  return Status::ok();
}

}  // namespace tetlod::lod
