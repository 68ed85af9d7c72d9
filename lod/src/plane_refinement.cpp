// In-plane edge bisection of a conforming level (plane_refinement.h).
#include "tetlod/lod/plane_refinement.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <tuple>

#include "slab_quality.h"
#include "tetlod/lod/predicates.h"

namespace tetlod::lod {

namespace {

// A plane edge of the level: its plane and its two ends' coordinate keys, the smaller end first.
using EdgeKey = std::array<uint32_t, 5>;

// One slab's copy of a plane edge: its ends (in key order) and its tets [begin, end) in `star`.
struct EdgeRef {
  EdgeKey key;
  uint32_t slab;
  uint32_t a, b;
  size_t begin, end;
};

struct Candidate {
  double length;
  size_t first, last;  // its EdgeRefs [first, last)
  float mid[3];
};

void corners(const SlabMesh& slab, const uint32_t* q, double p[4][3]) {
  for (int k = 0; k < 4; ++k)
    for (int x = 0; x < 3; ++x) p[k][x] = slab.positions[3 * size_t(q[k]) + x];
}

}  // namespace

Status refinePlaneEdges(std::vector<SlabMesh>& slabs, const PlaneRefinementOptions& options,
                        PlaneRefinementStats* stats_out) {
  if (!(options.min_dihedral_deg >= 0 && options.min_dihedral_deg < 90))
    return Status(StatusCode::kInvalidArgument,
                  "refinePlaneEdges: the angle must be in [0, 90) degrees, got " +
                      std::to_string(options.min_dihedral_deg));
  size_t total = 0;
  for (size_t i = 0; i < slabs.size(); ++i) {
    const SlabMesh& s = slabs[i];
    const size_t nv = s.vertexCount();
    if (s.positions.size() != 3 * nv || s.vertex_plane.size() != nv ||
        s.vertex_flags.size() != nv || s.input_vertex.size() != nv || s.tets.size() % 4 != 0)
      return Status(StatusCode::kInvalidArgument,
                    "refinePlaneEdges: slab " + std::to_string(i) + " is malformed");
    for (uint32_t v : s.tets)
      if (v >= nv)
        return Status(StatusCode::kInvalidArgument,
                      "refinePlaneEdges: slab " + std::to_string(i) + " has a tet index out of range");
    total += s.tetCount();
  }
  PlaneRefinementStats stats;
  stats.tets_before = total;

  std::vector<std::vector<uint32_t>> star(slabs.size());  // per slab: tets of its edges in order
  std::vector<std::vector<uint8_t>> used(slabs.size());
  for (int round = 0; round < options.max_rounds && total < options.target_tets; ++round) {
    // Every slab's plane edges with their tets.
    std::vector<EdgeRef> refs;
    for (size_t i = 0; i < slabs.size(); ++i) {
      const SlabMesh& s = slabs[i];
      std::vector<std::tuple<uint32_t, uint32_t, uint32_t>> entries;  // (lo, hi, tet)
      for (size_t t = 0; t < s.tetCount(); ++t) {
        const uint32_t* q = &s.tets[4 * t];
        for (int x = 0; x < 4; ++x)
          for (int y = x + 1; y < 4; ++y)
            if (s.vertex_plane[q[x]] == s.vertex_plane[q[y]])
              entries.emplace_back(std::min(q[x], q[y]), std::max(q[x], q[y]), uint32_t(t));
      }
      std::sort(entries.begin(), entries.end());
      star[i].clear();
      for (size_t e = 0; e < entries.size();) {
        const auto [lo, hi, t0] = entries[e];
        (void)t0;
        EdgeRef r;
        r.slab = uint32_t(i);
        r.begin = star[i].size();
        for (; e < entries.size() && std::get<0>(entries[e]) == lo && std::get<1>(entries[e]) == hi;
             ++e)
          star[i].push_back(std::get<2>(entries[e]));
        r.end = star[i].size();
        const std::array<uint32_t, 2> kl = {coordinateBits(s.positions[3 * size_t(lo)]),
                                            coordinateBits(s.positions[3 * size_t(lo) + 1])};
        const std::array<uint32_t, 2> kh = {coordinateBits(s.positions[3 * size_t(hi)]),
                                            coordinateBits(s.positions[3 * size_t(hi) + 1])};
        const bool swap = kh < kl;
        r.a = swap ? hi : lo;
        r.b = swap ? lo : hi;
        const auto& ka = swap ? kh : kl;
        const auto& kb = swap ? kl : kh;
        r.key = {s.vertex_plane[lo], ka[0], ka[1], kb[0], kb[1]};
        refs.push_back(r);
      }
      used[i].assign(s.tetCount(), 0);
    }
    std::sort(refs.begin(), refs.end(), [](const EdgeRef& x, const EdgeRef& y) {
      return std::tie(x.key, x.slab) < std::tie(y.key, y.slab);
    });

    // The edges that may be split, longest first.
    std::vector<Candidate> candidates;
    for (size_t g = 0; g < refs.size();) {
      size_t h = g;
      while (h < refs.size() && refs[h].key == refs[g].key) ++h;
      const EdgeRef& r0 = refs[g];
      const SlabMesh& s0 = slabs[r0.slab];
      bool core = false;
      for (size_t k = g; k < h; ++k) {
        const SlabMesh& s = slabs[refs[k].slab];
        core = core || ((s.vertex_flags[refs[k].a] & kSlabVertexCore) &&
                        (s.vertex_flags[refs[k].b] & kSlabVertexCore));
      }
      const double pa[3] = {s0.positions[3 * size_t(r0.a)], s0.positions[3 * size_t(r0.a) + 1],
                            s0.positions[3 * size_t(r0.a) + 2]};
      const double pb[3] = {s0.positions[3 * size_t(r0.b)], s0.positions[3 * size_t(r0.b) + 1],
                            s0.positions[3 * size_t(r0.b) + 2]};
      Candidate c;
      c.first = g;
      c.last = h;
      g = h;
      if (core) continue;
      for (int x = 0; x < 2; ++x) c.mid[x] = float(0.5 * (pa[x] + pb[x]));
      c.mid[2] = float(pa[2]);
      const double pm[3] = {c.mid[0], c.mid[1], c.mid[2]};
      // Exactly on the edge, strictly between its ends.
      const bool between = (pm[0] - pa[0]) * (pb[0] - pa[0]) + (pm[1] - pa[1]) * (pb[1] - pa[1]) > 0 &&
                           (pm[0] - pb[0]) * (pa[0] - pb[0]) + (pm[1] - pb[1]) * (pa[1] - pb[1]) > 0;
      if (!between || orient2d(pa, pb, pm) != 0) {
        ++stats.refused_midpoint;
        continue;
      }
      bool ok = true;
      for (size_t k = c.first; k < c.last && ok; ++k) {
        const EdgeRef& r = refs[k];
        const SlabMesh& s = slabs[r.slab];
        for (size_t j = r.begin; j < r.end && ok; ++j) {
          const uint32_t* q = &s.tets[4 * size_t(star[r.slab][j])];
          for (uint32_t replaced : {r.a, r.b}) {
            double p[4][3];
            corners(s, q, p);
            for (int x = 0; x < 4; ++x)
              if (q[x] == replaced) std::copy(pm, pm + 3, p[x]);
            if (orient3d(p[0], p[1], p[2], p[3]) <= 0 ||
                detail::minDihedralDeg(p[0], p[1], p[2], p[3]) < options.min_dihedral_deg) {
              ok = false;
              break;
            }
          }
        }
      }
      if (!ok) {
        ++stats.refused_quality;
        continue;
      }
      c.length = std::hypot(pb[0] - pa[0], pb[1] - pa[1]);
      candidates.push_back(c);
    }
    std::sort(candidates.begin(), candidates.end(), [&](const Candidate& x, const Candidate& y) {
      if (x.length != y.length) return x.length > y.length;
      return refs[x.first].key < refs[y.first].key;
    });

    size_t split = 0;
    for (const Candidate& c : candidates) {
      if (total >= options.target_tets) break;
      bool free = true;
      for (size_t k = c.first; k < c.last && free; ++k)
        for (size_t j = refs[k].begin; j < refs[k].end && free; ++j)
          free = !used[refs[k].slab][star[refs[k].slab][j]];
      if (!free) continue;
      for (size_t k = c.first; k < c.last; ++k) {
        const EdgeRef& r = refs[k];
        SlabMesh& s = slabs[r.slab];
        const uint32_t m = s.addVertex({c.mid[0], c.mid[1], c.mid[2]}, s.vertex_plane[r.a]);
        for (size_t j = r.begin; j < r.end; ++j) {
          const uint32_t t = star[r.slab][j];
          used[r.slab][t] = 1;
          std::array<uint32_t, 4> child;
          std::copy(&s.tets[4 * size_t(t)], &s.tets[4 * size_t(t)] + 4, child.begin());
          for (int x = 0; x < 4; ++x) {
            if (s.tets[4 * size_t(t) + x] == r.b) s.tets[4 * size_t(t) + x] = m;
            if (child[x] == r.a) child[x] = m;
          }
          s.tets.insert(s.tets.end(), child.begin(), child.end());
          ++total;
        }
      }
      ++split;
    }
    stats.edges_split += split;
    stats.rounds = round + 1;
    if (split == 0) break;
  }
  stats.tets_after = total;
  if (stats_out) *stats_out = stats;
  return Status::ok();
}

}  // namespace tetlod::lod
