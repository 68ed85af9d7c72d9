// In-plane coarsening of a conforming level (plane_coarsening.h).
#include "tetlod/lod/plane_coarsening.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <map>
#include <queue>
#include <tuple>

#include "tet_collapse.h"

namespace tetlod::lod {

namespace {

using detail::CollapseRefusal;
using detail::PlaneFaceRule;
using detail::TetCollapser;
using detail::Tri;

/// (plane, x bits, y bits): the same vertex in both slabs of a shared plane.
using PointKey = std::array<uint32_t, 3>;

struct SlabWork {
  TetCollapser engine;
  std::map<PointKey, uint32_t> vertex_of;  // plane vertices by key
  std::vector<uint8_t> eligible;           // a plane vertex off the contours, unflagged
};

PointKey keyOf(const SlabMesh& slab, uint32_t v) {
  return {slab.vertex_plane[v], coordinateBits(slab.positions[3 * size_t(v)]),
          coordinateBits(slab.positions[3 * size_t(v) + 1])};
}

}  // namespace

Status coarsenLevelPlanes(std::vector<SlabMesh>& slabs, size_t target_tets,
                          PlaneCoarseningStats* stats) {
  const auto start = std::chrono::steady_clock::now();
  PlaneCoarseningStats local;
  std::vector<SlabWork> work(slabs.size());
  std::vector<Tri> faces;
  for (size_t i = 0; i < slabs.size(); ++i) {
    SlabWork& w = work[i];
    TETLOD_RETURN_IF_ERROR(w.engine.build(slabs[i]));
    TETLOD_RETURN_IF_ERROR(w.engine.prepare(0));
    const uint32_t n = uint32_t(w.engine.vertexCount());
    w.eligible.assign(n, 0);
    for (uint32_t v = 0; v < n; ++v) {
      if (!w.engine.used(v)) continue;
      w.vertex_of.emplace(keyOf(slabs[i], v), v);
      if (slabs[i].vertex_flags[v] != 0) continue;
      w.engine.boundaryFaces(v, faces);
      if (faces.empty()) continue;
      bool in_plane = true;
      for (const Tri& f : faces)
        for (uint32_t x : f) in_plane = in_plane && w.engine.plane(x) == w.engine.plane(v);
      w.eligible[v] = in_plane ? 1 : 0;
    }
    local.tets_before += w.engine.tetCount();
  }
  size_t tets = local.tets_before;
  // The slab on the other side of v's plane, if any, and v's vertex there.
  auto partner = [&](size_t i, uint32_t v, size_t* j, uint32_t* pv) {
    const uint32_t plane = work[i].engine.plane(v);
    const size_t other = plane == slabs[i].top_plane ? i + 1 : (i == 0 ? SIZE_MAX : i - 1);
    if (other == SIZE_MAX || other >= slabs.size()) return false;
    if (plane == slabs[i].top_plane && slabs[other].bottom_plane != plane) return false;
    if (plane == slabs[i].bottom_plane && slabs[other].top_plane != plane) return false;
    auto it = work[other].vertex_of.find(keyOf(slabs[i], v));
    if (it == work[other].vertex_of.end() || !work[other].engine.used(it->second)) return false;
    *j = other;
    *pv = it->second;
    return true;
  };
  auto length2 = [&](size_t i, uint32_t a, uint32_t b) {
    const double *p = work[i].engine.pos(a), *q = work[i].engine.pos(b);
    return (p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]);
  };
  using Entry = std::tuple<double, size_t, uint32_t, uint32_t>;  // length^2, slab, v -> u
  std::vector<uint32_t> nb;
  bool changed = true;
  while (tets > target_tets && changed) {
    changed = false;
    std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> heap;
    for (size_t i = 0; i < slabs.size(); ++i)
      for (uint32_t v = 0; v < work[i].eligible.size(); ++v) {
        if (!work[i].eligible[v] || !work[i].engine.used(v)) continue;
        // A shared vertex is queued once, from the lower slab.
        size_t j;
        uint32_t pv;
        const bool shared = partner(i, v, &j, &pv);
        if (shared && j < i) continue;
        work[i].engine.neighbours(v, nb);
        for (uint32_t u : nb)
          if (work[i].engine.plane(u) == work[i].engine.plane(v))
            heap.push({length2(i, v, u), i, v, u});
      }
    while (!heap.empty() && tets > target_tets) {
      const auto [len, i, v, u] = heap.top();
      heap.pop();
      (void)len;
      TetCollapser& a = work[i].engine;
      if (!a.used(v) || !a.used(u)) continue;
      size_t j;
      uint32_t pv;
      if (partner(i, v, &j, &pv)) {
        if (!work[j].eligible[pv]) continue;  // on a contour of the other slab
        auto it = work[j].vertex_of.find(keyOf(slabs[i], u));
        if (it == work[j].vertex_of.end()) continue;
        const uint32_t pu = it->second;
        TetCollapser& b = work[j].engine;
        if (!b.used(pu)) continue;
        const CollapseRefusal ra = a.tryCollapse(v, u, PlaneFaceRule::kInPlane);
        if (ra == CollapseRefusal::kNotEdge) continue;
        const CollapseRefusal rb =
            ra == CollapseRefusal::kNone ? b.tryCollapse(pv, pu, PlaneFaceRule::kInPlane) : ra;
        if (ra != CollapseRefusal::kNone || rb != CollapseRefusal::kNone) {
          ++local.refused;
          continue;
        }
        const size_t before = a.tetCount() + b.tetCount();
        if (a.collapseWithoutFlips(v, u, PlaneFaceRule::kInPlane) != CollapseRefusal::kNone ||
            b.collapseWithoutFlips(pv, pu, PlaneFaceRule::kInPlane) != CollapseRefusal::kNone)
          return Status(StatusCode::kInternal,
                        "coarsenLevelPlanes: a collapse accepted on trial was refused");
        tets -= before - (a.tetCount() + b.tetCount());
        ++local.removed_shared;
      } else {
        const size_t before = a.tetCount();
        const CollapseRefusal r = a.collapseWithoutFlips(v, u, PlaneFaceRule::kInPlane);
        if (r == CollapseRefusal::kNotEdge) continue;
        if (r != CollapseRefusal::kNone) {
          ++local.refused;
          continue;
        }
        tets -= before - a.tetCount();
        ++local.removed_single;
      }
      changed = true;
      // The neighbours of u on its plane are new candidates.
      a.neighbours(u, nb);
      for (uint32_t w : nb) {
        if (a.plane(w) != a.plane(u)) continue;
        if (work[i].eligible[u]) heap.push({length2(i, u, w), i, u, w});
        if (work[i].eligible[w]) heap.push({length2(i, w, u), i, w, u});
      }
    }
  }
  for (size_t i = 0; i < slabs.size(); ++i) work[i].engine.writeBack(slabs[i]);
  local.tets_after = tets;
  local.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (stats) *stats = local;
  return Status::ok();
}

}  // namespace tetlod::lod
