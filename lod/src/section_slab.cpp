// A simplified slab built from its two kept-plane sections: see section_slab.h for the method
// and its guarantees.
#include "tetlod/lod/section_slab.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <numeric>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "tetlod/lod/mesh_check.h"
#include "tetlod/lod/plane_triangulation.h"
#include "tetlod/lod/predicates.h"
#include "union_find.h"

namespace tetlod::lod {
namespace {

constexpr uint32_t kNone = UINT32_MAX;

double now() {
  using Clock = std::chrono::steady_clock;
  return std::chrono::duration<double>(Clock::now().time_since_epoch()).count();
}

uint64_t pairKey(uint32_t a, uint32_t b) {
  return (uint64_t(a) << 32) | b;
}
uint64_t undirectedKey(uint32_t a, uint32_t b) {
  return a < b ? pairKey(a, b) : pairKey(b, a);
}

std::string slabLabel(const SlabMesh& slab) {
  return "the slab of planes " + std::to_string(slab.bottom_plane) + " .. " +
         std::to_string(slab.top_plane);
}

Status unreachable(const SlabMesh& slab, const std::string& why) {
  return Status(StatusCode::kUnreachable,
                slabLabel(slab) + " cannot be built from its sections: " + why);
}

using Components = detail::LeastRootSets;

/// Vertex-connected parts of a tet list (the same as face-connected parts for a valid mesh,
/// whose vertex stars are face-connected).
Components tetParts(const std::vector<uint32_t>& tets, size_t vertex_count) {
  Components parts(vertex_count);
  for (size_t t = 0; t + 3 < tets.size(); t += 4)
    for (int k = 1; k < 4; ++k) parts.join(tets[t], tets[t + k]);
  return parts;
}

/// One point of the plane triangulation: its (x, y) and the slab vertex it is on each plane.
struct Point {
  double xy[2];
  uint32_t bottom = kNone;  ///< the input slab's vertex on the bottom plane here, if any
  uint32_t top = kNone;     ///< and on the top plane
};

/// Which side of an undirected constraint edge (lo -> hi, lo < hi) a section lies on: +1 left,
/// -1 right, 0 not one of its contour edges.
struct EdgeSides {
  int8_t bottom = 0, top = 0;
};

double triangleArea(const std::vector<Point>& pts, const std::array<uint32_t, 3>& t) {
  const double* a = pts[t[0]].xy;
  const double* b = pts[t[1]].xy;
  const double* c = pts[t[2]].xy;
  return 0.5 * std::abs((b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]));
}

}  // namespace

void addSectionSlabStats(SectionSlabStats& sum, const SectionSlabStats& add) {
  sum.slabs += add.slabs;
  sum.triangles += add.triangles;
  sum.flips += add.flips;
  sum.lost_triangles += add.lost_triangles;
  sum.gained_triangles += add.gained_triangles;
  sum.lost_area += add.lost_area;
  sum.gained_area += add.gained_area;
  sum.dropped_parts += add.dropped_parts;
  sum.ears += add.ears;
  sum.seconds += add.seconds;
}

namespace {

// buildSlabFromSections of a whole slab (`parts` null) or of extractSlabSections's (its parts).
StatusOr<SlabMesh> buildFromSections(const SlabMesh& slab, const std::vector<uint32_t>* parts,
                                     const SectionSlabOptions& options, SectionSlabStats* stats) {
  const double start = now();
  if (!(options.max_area_change >= 0) || !std::isfinite(options.max_area_change))
    return Status(StatusCode::kInvalidArgument, "max_area_change must be finite and >= 0, got " +
                                                    std::to_string(options.max_area_change));
  if (slab.top_plane <= slab.bottom_plane)
    return Status(StatusCode::kInvalidArgument, slabLabel(slab) + ": top plane not above bottom");
  const size_t n = slab.vertexCount();
  const uint32_t plane_of[2] = {uint32_t(slab.bottom_plane), uint32_t(slab.top_plane)};
  auto xyOf = [&](uint32_t v, double out[2]) {
    out[0] = slab.positions[3 * size_t(v)];
    out[1] = slab.positions[3 * size_t(v) + 1];
  };

  // 1. The faces of the two sections, counter-clockwise seen from +z, and their contours: the
  //    directed edges whose reverse is not an edge of the same section (the section on their
  //    left).
  static constexpr int kFace[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
  std::vector<std::array<uint32_t, 3>> faces[2];
  for (size_t t = 0; t < slab.tetCount(); ++t) {
    const uint32_t* q = &slab.tets[4 * t];
    for (const auto& f : kFace) {
      std::array<uint32_t, 3> tri{q[f[0]], q[f[1]], q[f[2]]};
      for (int s = 0; s < 2; ++s) {
        if (slab.vertex_plane[tri[0]] != plane_of[s] || slab.vertex_plane[tri[1]] != plane_of[s] ||
            slab.vertex_plane[tri[2]] != plane_of[s])
          continue;
        double a[2], b[2], c[2];
        xyOf(tri[0], a);
        xyOf(tri[1], b);
        xyOf(tri[2], c);
        const int o = orient2d(a, b, c);
        if (o == 0) return unreachable(slab, "a face on a kept plane has no area");
        if (o < 0) std::swap(tri[1], tri[2]);
        faces[s].push_back(tri);
      }
    }
  }
  if (faces[0].empty() || faces[1].empty())
    return unreachable(slab, "no section on one of its kept planes");
  std::vector<std::pair<uint32_t, uint32_t>> contour[2];
  std::vector<uint8_t> on_contour[2] = {std::vector<uint8_t>(n, 0), std::vector<uint8_t>(n, 0)};
  std::vector<uint8_t> in_section[2] = {std::vector<uint8_t>(n, 0), std::vector<uint8_t>(n, 0)};
  for (int s = 0; s < 2; ++s) {
    std::unordered_map<uint64_t, uint32_t> directed;
    directed.reserve(faces[s].size() * 3);
    for (const auto& f : faces[s])
      for (int k = 0; k < 3; ++k) {
        in_section[s][f[k]] = 1;
        if (!directed.emplace(pairKey(f[k], f[(k + 1) % 3]), 1).second)
          return unreachable(slab, "two faces of one section share a directed edge");
      }
    for (const auto& f : faces[s])
      for (int k = 0; k < 3; ++k) {
        const uint32_t a = f[k], b = f[(k + 1) % 3];
        if (directed.count(pairKey(b, a))) continue;
        contour[s].push_back({a, b});
        on_contour[s][a] = on_contour[s][b] = 1;
      }
    std::sort(contour[s].begin(), contour[s].end());
  }

  // 2. The points: contour vertices of either section, and the vertices both sections have at
  //    one (x, y). A section's vertex off its contour and not in the other section is left out,
  //    so that the ring between the contours has no inner point and every ring triangle can
  //    join the two contours.
  std::unordered_map<uint64_t, uint32_t> at[2];  // (x, y) bits -> vertex, per section
  auto xyKey = [&](uint32_t v) {
    return pairKey(coordinateBits(slab.positions[3 * size_t(v)]),
                   coordinateBits(slab.positions[3 * size_t(v) + 1]));
  };
  for (int s = 0; s < 2; ++s)
    for (uint32_t v = 0; v < n; ++v)
      if (in_section[s][v] && !at[s].emplace(xyKey(v), v).second)
        return unreachable(slab, "two vertices of one section at one point");
  std::vector<Point> pts;
  std::vector<uint32_t> point_of(n, kNone);
  for (int s = 0; s < 2; ++s)
    for (uint32_t v = 0; v < n; ++v) {
      if (!in_section[s][v] || point_of[v] != kNone) continue;
      auto other = at[1 - s].find(xyKey(v));
      const uint32_t w = other == at[1 - s].end() ? kNone : other->second;
      if (!on_contour[s][v] && w == kNone) continue;
      Point p;
      xyOf(v, p.xy);
      (s == 0 ? p.bottom : p.top) = v;
      (s == 0 ? p.top : p.bottom) = w;
      point_of[v] = uint32_t(pts.size());
      if (w != kNone) point_of[w] = uint32_t(pts.size());
      pts.push_back(p);
    }
  if (pts.size() < 3) return unreachable(slab, "fewer than three points");

  // 3. The constraints: both contours, split where a point lies inside one of their edges (a
  //    uniform grid finds the candidates), each piece knowing which side its sections lie on.
  double lo[2] = {pts[0].xy[0], pts[0].xy[1]}, hi[2] = {lo[0], lo[1]};
  for (const Point& p : pts)
    for (int k = 0; k < 2; ++k) {
      lo[k] = std::min(lo[k], p.xy[k]);
      hi[k] = std::max(hi[k], p.xy[k]);
    }
  const size_t cells_per_axis = std::max<size_t>(1, size_t(std::sqrt(double(pts.size()))));
  const double cell[2] = {std::max((hi[0] - lo[0]) / double(cells_per_axis), 1e-30),
                          std::max((hi[1] - lo[1]) / double(cells_per_axis), 1e-30)};
  auto cellOf = [&](double x, int k) {
    const double c = std::floor((x - lo[k]) / cell[k]);
    return size_t(std::clamp(c, 0.0, double(cells_per_axis - 1)));
  };
  std::vector<uint32_t> cell_start(cells_per_axis * cells_per_axis + 1, 0), cell_points;
  {
    std::vector<size_t> cell_index(pts.size());
    for (size_t i = 0; i < pts.size(); ++i) {
      cell_index[i] = cellOf(pts[i].xy[1], 1) * cells_per_axis + cellOf(pts[i].xy[0], 0);
      ++cell_start[cell_index[i] + 1];
    }
    std::partial_sum(cell_start.begin(), cell_start.end(), cell_start.begin());
    cell_points.resize(pts.size());
    std::vector<uint32_t> fill(cell_start.begin(), cell_start.end() - 1);
    for (size_t i = 0; i < pts.size(); ++i) cell_points[fill[cell_index[i]]++] = uint32_t(i);
  }
  std::unordered_map<uint64_t, EdgeSides> sides;
  std::vector<std::pair<double, uint32_t>> inside;
  for (int s = 0; s < 2; ++s)
    for (const auto& [va, vb] : contour[s]) {
      const uint32_t a = point_of[va], b = point_of[vb];
      if (a == kNone || b == kNone) return Status(StatusCode::kInternal, "contour point missing");
      const double* pa = pts[a].xy;
      const double* pb = pts[b].xy;
      inside.clear();
      const double bx0 = std::min(pa[0], pb[0]), bx1 = std::max(pa[0], pb[0]);
      const double by0 = std::min(pa[1], pb[1]), by1 = std::max(pa[1], pb[1]);
      for (size_t cy = cellOf(by0, 1); cy <= cellOf(by1, 1); ++cy)
        for (size_t cx = cellOf(bx0, 0); cx <= cellOf(bx1, 0); ++cx) {
          const size_t c = cy * cells_per_axis + cx;
          for (uint32_t k = cell_start[c]; k < cell_start[c + 1]; ++k) {
            const uint32_t p = cell_points[k];
            if (p == a || p == b) continue;
            const double* pp = pts[p].xy;
            if (pp[0] < bx0 || pp[0] > bx1 || pp[1] < by0 || pp[1] > by1) continue;
            if (orient2d(pa, pb, pp) != 0) continue;
            const double t = (pb[0] - pa[0]) * (pp[0] - pa[0]) + (pb[1] - pa[1]) * (pp[1] - pa[1]);
            inside.push_back({t, p});
          }
        }
      std::sort(inside.begin(), inside.end());
      uint32_t prev = a;
      for (size_t k = 0; k <= inside.size(); ++k) {
        const uint32_t next = k < inside.size() ? inside[k].second : b;
        EdgeSides& e = sides[undirectedKey(prev, next)];
        int8_t& side = s == 0 ? e.bottom : e.top;
        const int8_t want = prev < next ? 1 : -1;  // the section is left of prev -> next
        if (side != 0 && side != want)
          return unreachable(slab, "a section lies on both sides of a contour edge");
        side = want;
        prev = next;
      }
    }

  // 4. The constrained Delaunay triangulation of the points and contours (the convex hull).
  PlaneTriangulationInput cdt_input;
  cdt_input.points.reserve(pts.size());
  for (const Point& p : pts) cdt_input.points.push_back({p.xy[0], p.xy[1]});
  std::vector<uint64_t> keys;
  keys.reserve(sides.size());
  for (const auto& kv : sides) keys.push_back(kv.first);
  std::sort(keys.begin(), keys.end());  // deterministic constraint order
  for (uint64_t key : keys) cdt_input.segments.push_back({uint32_t(key >> 32), uint32_t(key)});
  auto cdt = triangulatePlane(cdt_input);
  if (!cdt) return unreachable(slab, "its contours cross: " + cdt.status().message());
  std::vector<std::array<uint32_t, 3>> tris = std::move(cdt->triangles);

  // Triangle adjacency through undirected edges.
  std::unordered_map<uint64_t, std::array<uint32_t, 2>> edge_tris;
  edge_tris.reserve(tris.size() * 2);
  auto attach = [&](uint32_t t) {
    for (int k = 0; k < 3; ++k) {
      auto& e = edge_tris
                    .try_emplace(undirectedKey(tris[t][k], tris[t][(k + 1) % 3]),
                                 std::array<uint32_t, 2>{kNone, kNone})
                    .first->second;
      (e[0] == kNone ? e[0] : e[1]) = t;
    }
  };
  for (uint32_t t = 0; t < tris.size(); ++t) attach(t);
  auto across = [&](uint32_t t, uint32_t a, uint32_t b) {
    const auto& e = edge_tris.at(undirectedKey(a, b));
    return e[0] == t ? e[1] : e[0];
  };
  auto sidesOf = [&](uint32_t a, uint32_t b) {
    auto it = sides.find(undirectedKey(a, b));
    return it == sides.end() ? EdgeSides{} : it->second;
  };

  // 5. Which triangles lie in each section: set next to the section's contour edges, spread
  //    across every other edge; the rest (reached from neither) lies outside.
  std::vector<int8_t> in[2] = {std::vector<int8_t>(tris.size(), -1),
                               std::vector<int8_t>(tris.size(), -1)};
  for (int s = 0; s < 2; ++s) {
    std::vector<uint32_t> queue;
    for (uint32_t t = 0; t < tris.size(); ++t)
      for (int k = 0; k < 3; ++k) {
        const uint32_t a = tris[t][k], b = tris[t][(k + 1) % 3];
        const EdgeSides e = sidesOf(a, b);
        const int8_t side = s == 0 ? e.bottom : e.top;
        if (side == 0) continue;
        // t lies left of a -> b; the section lies left of lo -> hi when side is +1.
        const int8_t value = ((a < b) == (side > 0)) ? 1 : 0;
        if (in[s][t] >= 0 && in[s][t] != value)
          return unreachable(slab, "a triangle lies on both sides of a section's contour");
        if (in[s][t] < 0) queue.push_back(t);
        in[s][t] = value;
      }
    while (!queue.empty()) {
      const uint32_t t = queue.back();
      queue.pop_back();
      for (int k = 0; k < 3; ++k) {
        const uint32_t a = tris[t][k], b = tris[t][(k + 1) % 3];
        const EdgeSides e = sidesOf(a, b);
        if ((s == 0 ? e.bottom : e.top) != 0) continue;
        const uint32_t u = across(t, a, b);
        if (u == kNone) continue;
        if (in[s][u] >= 0) {
          if (in[s][u] != in[s][t])
            return unreachable(slab, "a section's inside and outside meet off its contour");
          continue;
        }
        in[s][u] = in[s][t];
        queue.push_back(u);
      }
    }
    for (auto& value : in[s])
      if (value < 0) value = 0;
  }
  // A point is on a plane of the result when a triangle of that plane's section touches it.
  std::vector<uint8_t> reach[2] = {std::vector<uint8_t>(pts.size(), 0),
                                   std::vector<uint8_t>(pts.size(), 0)};
  for (uint32_t t = 0; t < tris.size(); ++t)
    for (int s = 0; s < 2; ++s)
      if (in[s][t])
        for (uint32_t p : tris[t]) reach[s][p] = 1;
  for (uint32_t p = 0; p < pts.size(); ++p)
    if ((pts[p].bottom != kNone && !reach[0][p]) || (pts[p].top != kNone && !reach[1][p]))
      return Status(StatusCode::kInternal,
                    slabLabel(slab) + ": a section vertex outside its own section");

  // 6. Ring triangles (in one section only) whose three points are all off the other plane
  //    have no column (lost), all on it a full one (gained). Flip their inner edges where that
  //    helps: both triangles of an edge are in the same sections, and the flip keeps them
  //    counter-clockwise.
  // (A flip keeps both triangles in the sections they were in.)
  auto badTriangle = [&](const std::array<uint32_t, 3>& tri, uint32_t t) {
    const bool a = in[0][t], b = in[1][t];
    if (a == b) return 0;
    const int other = a ? 1 : 0;
    int count = 0;
    for (uint32_t p : tri) count += reach[other][p];
    return (count == 0 || count == 3) ? 1 : 0;
  };
  auto badness = [&](uint32_t t) { return badTriangle(tris[t], t); };
  SectionSlabStats local;
  // The edge k of triangle t flipped when `accept(new t, new u)` says so (and the quad is
  // strictly convex, the edge no constraint): t = (p, q, r), u = (q, p, s) become (p, s, r),
  // (s, q, r).
  auto flip = [&](uint32_t t, int k, const auto& accept) {
    const uint32_t p = tris[t][k], q = tris[t][(k + 1) % 3], r = tris[t][(k + 2) % 3];
    if (sides.count(undirectedKey(p, q))) return false;
    const uint32_t u = across(t, p, q);
    if (u == kNone) return false;
    uint32_t s = kNone;
    for (uint32_t x : tris[u])
      if (x != p && x != q) s = x;
    if (orient2d(pts[p].xy, pts[s].xy, pts[r].xy) <= 0 ||
        orient2d(pts[s].xy, pts[q].xy, pts[r].xy) <= 0)
      return false;
    const std::array<uint32_t, 3> old_t = tris[t], old_u = tris[u];
    tris[t] = {p, s, r};
    tris[u] = {s, q, r};
    if (!accept(t, u, old_t, old_u)) {
      tris[t] = old_t;
      tris[u] = old_u;
      return false;
    }
    edge_tris.erase(undirectedKey(p, q));
    auto relink = [&](uint32_t a, uint32_t b, uint32_t from, uint32_t to) {
      auto& e = edge_tris.at(undirectedKey(a, b));
      (e[0] == from ? e[0] : e[1]) = to;
    };
    relink(p, s, u, t);
    relink(q, r, t, u);
    edge_tris[undirectedKey(r, s)] = {t, u};
    ++local.flips;
    return true;
  };
  // First every ring edge joining two points of one kind (both on the other plane, or both off
  // it) whose flip joins two points of different kinds: each such flip makes both triangles
  // reach both planes, and there is one such edge less, so this ends. A ring without such
  // edges is a strip: each triangle joins the two contours.
  auto kind = [&](uint32_t t, uint32_t p) { return reach[in[0][t] ? 1 : 0][p]; };
  auto joinsKinds = [&](uint32_t t, uint32_t, const std::array<uint32_t, 3>&,
                        const std::array<uint32_t, 3>&) {
    return kind(t, tris[t][1]) != kind(t, tris[t][2]);  // the new edge (s, r)
  };
  for (bool changed = true; changed;) {
    changed = false;
    for (uint32_t t = 0; t < tris.size(); ++t) {
      if (in[0][t] == in[1][t]) continue;
      for (int k = 0; k < 3; ++k) {
        if (kind(t, tris[t][k]) != kind(t, tris[t][(k + 1) % 3])) continue;
        if (flip(t, k, joinsKinds)) {
          changed = true;
          k = -1;  // the new triangle's edges
        }
      }
    }
  }
  // Then flips that lower the number of bad triangles directly.
  constexpr int kFlipPasses = 8;
  auto fewerBad = [&](uint32_t t, uint32_t u, const std::array<uint32_t, 3>& old_t,
                      const std::array<uint32_t, 3>& old_u) {
    return badness(t) + badness(u) < badTriangle(old_t, t) + badTriangle(old_u, u);
  };
  for (int pass = 0; pass < kFlipPasses; ++pass) {
    bool changed = false;
    for (uint32_t t = 0; t < tris.size(); ++t)
      for (int k = 0; k < 3 && badness(t); ++k)
        if (flip(t, k, fewerBad)) {
          changed = true;
          k = -1;
        }
    if (!changed) break;
  }
  // Gains are counted here; losses after the parts are known (the faces of a dropped lobe end
  // are not a loss of the ring).
  double region_area = 0;
  std::vector<uint32_t> lost;
  std::vector<std::array<uint32_t, 4>> ears;  // (point, plane) ids 2 p + s of each ear's tet
  for (uint32_t t = 0; t < tris.size(); ++t) {
    const double area = triangleArea(pts, tris[t]);
    region_area += (in[0][t] + in[1][t]) * area;
    if (!badness(t)) continue;
    const int other = in[0][t] ? 1 : 0;
    if (reach[other][tris[t][0]]) {
      ++local.gained_triangles;
      local.gained_area += area;
      continue;
    }
    // An ear of the contour (two contour edges and a chord) whose neighbour across the chord
    // has its third point w on the other plane: one tet, the ear's triangle and w, fills the
    // ear's empty column and the space under (or over) the neighbour's slanted face, when the
    // two triangles form a convex quad; so nothing is lost.
    bool closed = false;
    for (int k = 0; k < 3 && !closed; ++k) {
      const uint32_t p = tris[t][k], q = tris[t][(k + 1) % 3], r = tris[t][(k + 2) % 3];
      if (sides.count(undirectedKey(p, q)) || !sides.count(undirectedKey(q, r)) ||
          !sides.count(undirectedKey(r, p)))
        continue;
      const uint32_t u = across(t, p, q);
      if (u == kNone) continue;
      uint32_t w = kNone;
      for (uint32_t x : tris[u])
        if (x != p && x != q) w = x;
      if (!reach[other][w]) continue;
      if (orient2d(pts[r].xy, pts[p].xy, pts[w].xy) < 0 ||
          orient2d(pts[w].xy, pts[q].xy, pts[r].xy) < 0)
        continue;
      const uint32_t side = uint32_t(1 - other);
      ears.push_back({2 * p + side, 2 * q + side, 2 * r + side, 2 * w + uint32_t(other)});
      closed = true;
    }
    if (!closed) lost.push_back(t);
  }

  // 7. The columns, split by the order of their points: with points i < j < k and floor / ceiling
  //    vertices L / H, the tets (Li Lj Lk Hi), (Lj Lk Hi Hj), (Lk Hi Hj Hk), each wall between
  //    two columns split the same way from both sides; a tet with a repeated vertex (an edge of
  //    zero height) is left out.
  SlabMesh out = emptyLike(slab);
  std::vector<uint32_t> made[2] = {std::vector<uint32_t>(pts.size(), kNone),
                                   std::vector<uint32_t>(pts.size(), kNone)};
  std::vector<uint32_t> source;  // per output vertex: the input slab vertex, or kNone
  auto vertexAt = [&](uint32_t p, int s) {
    uint32_t& v = made[s][p];
    if (v != kNone) return v;
    const uint32_t from = s == 0 ? pts[p].bottom : pts[p].top;
    const std::array<float, 3> pos{float(pts[p].xy[0]), float(pts[p].xy[1]),
                                   s == 0 ? slab.z_bottom : slab.z_top};
    if (from != kNone) {
      v = out.addVertex(pos, plane_of[s], slab.input_vertex[from], slab.vertex_flags[from]);
    } else {
      v = out.addVertex(pos, plane_of[s]);
    }
    source.push_back(from);
    return v;
  };
  auto point3 = [&](uint32_t v, double o[3]) {
    for (int k = 0; k < 3; ++k) o[k] = out.positions[3 * size_t(v) + k];
  };
  // Appends the tet of (point, plane) ids q, its vertices made, positively ordered; false when
  // it is flat.
  auto emit = [&](std::array<uint32_t, 4> q) {
    for (uint32_t& id : q) id = vertexAt(id / 2, int(id % 2));
    double a[3], b[3], c[3], d[3];
    point3(q[0], a);
    point3(q[1], b);
    point3(q[2], c);
    point3(q[3], d);
    const int o = orient3d(a, b, c, d);
    if (o == 0) return false;
    if (o < 0) std::swap(q[2], q[3]);
    out.tets.insert(out.tets.end(), q.begin(), q.end());
    return true;
  };
  for (uint32_t t = 0; t < tris.size(); ++t) {
    if (!in[0][t] && !in[1][t]) continue;
    std::array<uint32_t, 3> ord = tris[t];
    std::sort(ord.begin(), ord.end());
    // Floor and ceiling as (point, plane) ids 2 p + s; vertices are made for the tets kept only.
    uint32_t L[3], H[3];
    for (int k = 0; k < 3; ++k) {
      const uint32_t p = ord[k];
      L[k] = 2 * p + (reach[0][p] ? 0 : 1);
      H[k] = 2 * p + (reach[1][p] ? 1 : 0);
    }
    const std::array<std::array<uint32_t, 4>, 3> split{
        {{L[0], L[1], L[2], H[0]}, {L[1], L[2], H[0], H[1]}, {L[2], H[0], H[1], H[2]}}};
    bool any = false;
    for (auto q : split) {
      if (q[0] == q[1] || q[0] == q[2] || q[0] == q[3] || q[1] == q[2] || q[1] == q[3] ||
          q[2] == q[3])
        continue;
      if (!emit(q)) return Status(StatusCode::kInternal, slabLabel(slab) + ": a flat column tet");
      any = true;
    }
    local.triangles += any ? 1 : 0;
  }
  for (const auto& q : ears) {
    if (!emit(q)) return Status(StatusCode::kInternal, slabLabel(slab) + ": a flat ear tet");
    ++local.ears;
  }
  if (out.tets.empty()) return unreachable(slab, "no column has height");

  // 8. The parts: two plane vertices in one part of the result iff in one part of the input; a
  //    part of the input touching neither plane is lost (refused), one touching a single plane
  //    may vanish (a lobe end).
  {
    Components in_parts = parts != nullptr ? Components(0) : tetParts(slab.tets, n);
    if (parts != nullptr) in_parts.parent = *parts;  // roots the least vertices, as tetParts'
    Components out_parts = tetParts(out.tets, out.vertexCount());
    std::unordered_map<uint32_t, uint32_t> out_to_in, in_to_out;
    for (uint32_t v = 0; v < out.vertexCount(); ++v) {
      if (source[v] == kNone) continue;
      const uint32_t pi = in_parts.find(source[v]), po = out_parts.find(v);
      auto [a, fresh_a] = out_to_in.emplace(po, pi);
      auto [b, fresh_b] = in_to_out.emplace(pi, po);
      if (a->second != pi) return unreachable(slab, "it would join two parts of the slab");
      if (b->second != po) return unreachable(slab, "it would split a part of the slab");
    }
    std::vector<uint8_t> touches(n, 0),
        dropped(n, 0);  // per input part root: bit 1 bottom, bit 2 top
    for (uint32_t v = 0; v < n; ++v) {
      const uint32_t r = in_parts.find(v);
      if (slab.vertex_plane[v] == plane_of[0]) touches[r] |= 1;
      if (slab.vertex_plane[v] == plane_of[1]) touches[r] |= 2;
    }
    for (uint32_t v = 0; v < n; ++v) {
      if (in_parts.find(v) != v) continue;
      if (touches[v] == 0) return unreachable(slab, "a part of it touches neither kept plane");
      if (!in_to_out.count(v)) {
        if (touches[v] == 3) return unreachable(slab, "a part touching both planes would vanish");
        ++local.dropped_parts;
        dropped[v] = 1;
      }
    }
    for (uint32_t t : lost) {
      bool lobe = false;
      for (uint32_t p : tris[t])
        for (uint32_t from : {pts[p].bottom, pts[p].top})
          if (from != kNone && dropped[in_parts.find(from)]) lobe = true;
      if (lobe) continue;
      ++local.lost_triangles;
      local.lost_area += triangleArea(pts, tris[t]);
    }
    for (uint32_t v = 0; v < out.vertexCount(); ++v)
      if (out_to_in.count(out_parts.find(v)) == 0)
        return Status(StatusCode::kInternal, slabLabel(slab) + ": a part without a slab vertex");
  }

  if (local.lost_area + local.gained_area > options.max_area_change * region_area)
    return unreachable(slab, "its plane regions would change by " +
                                 std::to_string(local.lost_area + local.gained_area) + " mm^2 of " +
                                 std::to_string(region_area));

  // 9. The whole check: closed, manifold, oriented, no boundary faces meeting (the angles are
  // not needed for the verdict).
  CheckOptions check;
  check.quality = false;
  const MeshReport report = checkTetMesh(toTetMesh(out), check);
  if (!report.valid()) {
    const std::vector<std::string> problems = report.problems();
    return unreachable(slab, "the result is not valid: " +
                                 (problems.empty() ? std::string("?") : problems.front()));
  }
  local.slabs = 1;
  local.seconds = now() - start;
  if (stats) addSectionSlabStats(*stats, local);
  return out;
}

}  // namespace

StatusOr<SlabMesh> buildSlabFromSections(const SlabMesh& slab, const SectionSlabOptions& options,
                                         SectionSlabStats* stats) {
  return buildFromSections(slab, nullptr, options, stats);
}

StatusOr<SlabMesh> buildSlabFromSections(const SlabSections& sections,
                                         const SectionSlabOptions& options,
                                         SectionSlabStats* stats) {
  if (sections.parts.size() != sections.slab.vertexCount())
    return Status(StatusCode::kInvalidArgument,
                  slabLabel(sections.slab) + ": " + std::to_string(sections.parts.size()) +
                      " vertex parts for " + std::to_string(sections.slab.vertexCount()) +
                      " vertices");
  for (uint32_t v = 0; v < uint32_t(sections.parts.size()); ++v) {
    const uint32_t root = sections.parts[v];
    if (root > v || sections.parts[root] != root)
      return Status(StatusCode::kInvalidArgument,
                    slabLabel(sections.slab) + ": vertex " + std::to_string(v) + " has part " +
                        std::to_string(root) + ", not the least vertex of a part");
  }
  return buildFromSections(sections.slab, &sections.parts, options, stats);
}

}  // namespace tetlod::lod
