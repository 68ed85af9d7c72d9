// The hexahedral core and hole filling of one simplified slab (hole_filling.h): Hong, Yan, Shi
// 2000, section 3.3 (C-hexahedra of the column grid, 6 tets each), section 3.4 (triangle-set
// units, equations 4-5, Fig. 7-8 tets, pentahedra between matched arrises), section 3.5
// (exceptions of Fig. 9-10, the degenerate core of one arris). The ring sweep itself is in
// ring_fill.cpp.
//
// Per connected component of the slab:
// 1. Its lateral bands (lateralBands) and its core: the grid's column boxes classified against
//    the slab itself as a one-layer model whose border tets are those with a lateral face (the
//    caps on the two planes are not a boundary the core must avoid; hex_core.cpp's argument that
//    a C-box lies inside only uses boundary faces strictly between the planes), cells whose box
//    grown by core_clearance * h meets a lateral triangle dropped, then pinching cells dropped
//    (hex_core's rule in one slab), then only the component's largest 4-connected piece kept.
// 2. Pairing: one outer band and the piece's outer wall loop form the outer ring; each hole band
//    must lie in exactly one hole wall loop of the piece, and each hole wall loop must hold
//    exactly one hole band. No core cell: the single arris, at the candidate that sees every
//    bottom and top contour edge (exact orient2d) with the widest margin.
// 3. Each ring: units (triangleSetUnits), each matched to its arris by eq. 4-5, then the sweep
//    (ring_fill.h) with the moves of unit k made at its matched arris; when no order of moves
//    keeps every tet positive there, the windows are widened step by step, then the front
//    starts at other units along the band. A cell ring that still fails, in a component with
//    several core pieces: the pieces joined into one wall by corridors (fillBridgedRing); then
//    the degenerate core.
// 4. Validation of the component's new tets: every tet positive (exact), every face shared by
//    two tets in opposite orientations or on one of the planes or one of the component's lateral
//    triangles (each used once, same orientation). By the degree argument (ring_fill.h) that
//    makes the new tets a triangulation of the same solid. Any failure: the component keeps its
//    tets and the reason is counted.
#include "tetlod/lod/hole_filling.h"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <functional>
#include <limits>
#include <numeric>
#include <string>
#include <utility>
#include <vector>

#include "cube_split.h"
#include "face_table.h"
#include "ring_fill.h"
#include "tetlod/lod/layered_model.h"
#include "tetlod/lod/mesh_check.h"
#include "tetlod/lod/predicates.h"

namespace tetlod::lod {

namespace {

constexpr uint32_t kNone = std::numeric_limits<uint32_t>::max();
/// Most states one ring sweep may visit (about 12 bytes each).
constexpr size_t kMaxRingStates = size_t(1) << 21;

bool onTop(const SlabMesh& slab, uint32_t v) {
  return slab.positions[3 * size_t(v) + 2] == slab.z_top;
}

std::array<double, 3> point(const SlabMesh& slab, uint32_t v) {
  return {double(slab.positions[3 * size_t(v)]), double(slab.positions[3 * size_t(v) + 1]),
          double(slab.positions[3 * size_t(v) + 2])};
}

// ---- lateral bands -------------------------------------------------------------------------

// The lateral edges before and after a lateral triangle in band order, as (bottom, top).
std::pair<uint32_t, uint32_t> behindEdge(const LateralTriangle& t) {
  return t.t0 ? std::make_pair(t.v[0], t.v[2]) : std::make_pair(t.v[2], t.v[1]);
}
std::pair<uint32_t, uint32_t> aheadEdge(const LateralTriangle& t) {
  return t.t0 ? std::make_pair(t.v[1], t.v[2]) : std::make_pair(t.v[2], t.v[0]);
}
uint64_t lateralEdgeKey(const std::pair<uint32_t, uint32_t>& e) {
  return (uint64_t(e.first) << 32) | e.second;
}

struct BandInfo {
  LateralBand band;
  std::vector<uint32_t> tets;  // the tet of each triangle
  std::string problem;         // empty when the band is a closed band the filler can use
};

double loopArea(const SlabMesh& slab, const std::vector<uint32_t>& loop) {
  double twice = 0;
  for (size_t k = 0; k < loop.size(); ++k) {
    const std::array<double, 3> a = point(slab, loop[k]);
    const std::array<double, 3> b = point(slab, loop[(k + 1) % loop.size()]);
    twice += a[0] * b[1] - b[0] * a[1];
  }
  return 0.5 * twice;
}

// The lateral triangles of `boundary` (outward faces of the slab) chained into bands, in order of
// their first triangle; problems are attached to the band they were found in.
std::vector<BandInfo> buildBands(const SlabMesh& slab, const std::vector<BoundaryFace>& boundary) {
  std::vector<LateralTriangle> tris;
  std::vector<uint32_t> tri_tet;
  for (const BoundaryFace& f : boundary) {
    bool top[3];
    int tops = 0;
    for (int k = 0; k < 3; ++k) {
      top[k] = onTop(slab, f.v[size_t(k)]);
      tops += top[k] ? 1 : 0;
    }
    if (tops == 0 || tops == 3) continue;  // a cap on one of the planes
    LateralTriangle t;
    t.t0 = tops == 1;
    int odd = 0;
    for (int k = 0; k < 3; ++k) {
      if (top[k] == t.t0) odd = k;  // T0: the one top vertex; T1: the one bottom vertex
    }
    t.v = {f.v[size_t((odd + 1) % 3)], f.v[size_t((odd + 2) % 3)], f.v[size_t(odd)]};
    tris.push_back(t);
    tri_tet.push_back(f.tet);
  }
  std::vector<std::pair<uint64_t, uint32_t>> behind(tris.size());
  for (size_t t = 0; t < tris.size(); ++t) behind[t] = {lateralEdgeKey(behindEdge(tris[t])), uint32_t(t)};
  std::sort(behind.begin(), behind.end());

  std::vector<BandInfo> bands;
  std::vector<uint8_t> visited(tris.size(), 0);
  for (size_t first = 0; first < tris.size(); ++first) {
    if (visited[first]) continue;
    BandInfo info;
    size_t cur = first;
    while (true) {
      visited[cur] = 1;
      info.band.triangles.push_back(tris[cur]);
      info.tets.push_back(tri_tet[cur]);
      const uint64_t key = lateralEdgeKey(aheadEdge(tris[cur]));
      const auto range = std::equal_range(
          behind.begin(), behind.end(), std::make_pair(key, uint32_t(0)),
          [](const std::pair<uint64_t, uint32_t>& a, const std::pair<uint64_t, uint32_t>& b) {
            return a.first < b.first;
          });
      if (range.second - range.first != 1) {
        info.problem = "branching between the planes";
        break;
      }
      const size_t next = range.first->second;
      if (next == first) break;
      if (visited[next]) {
        info.problem = "branching between the planes";
        break;
      }
      cur = next;
    }
    if (info.problem.empty()) {
      LateralBand& band = info.band;
      const std::pair<uint32_t, uint32_t> start = behindEdge(band.triangles[0]);
      band.bottom_loop.push_back(start.first);
      band.top_loop.push_back(start.second);
      for (const LateralTriangle& t : band.triangles) {
        if (t.t0) {
          band.bottom_loop.push_back(t.v[1]);
        } else {
          band.top_loop.push_back(t.v[0]);
        }
      }
      // The last advance returns to the start vertex.
      band.bottom_loop.pop_back();
      band.top_loop.pop_back();
      for (const std::vector<uint32_t>* loop : {&band.bottom_loop, &band.top_loop}) {
        std::vector<uint32_t> sorted = *loop;
        std::sort(sorted.begin(), sorted.end());
        if (std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end()) {
          info.problem = "pinched contour loop";
        }
      }
      if (band.bottom_loop.size() < 3 || band.top_loop.size() < 3) {
        info.problem = "contour loop of fewer than 3 vertices on one plane";
      }
      if (info.problem.empty()) {
        const double bottom = loopArea(slab, band.bottom_loop);
        const double top = loopArea(slab, band.top_loop);
        if (bottom == 0 || top == 0 || (bottom < 0) != (top < 0)) {
          info.problem = "band loops of opposite orientation";
        }
        band.hole = bottom < 0;
      }
    }
    bands.push_back(std::move(info));
  }
  // Loops of two bands sharing a vertex: the plane region is pinched there.
  std::vector<std::pair<uint32_t, uint32_t>> owner;  // (vertex, band)
  for (size_t b = 0; b < bands.size(); ++b) {
    for (const LateralTriangle& t : bands[b].band.triangles) {
      for (uint32_t v : t.v) owner.push_back({v, uint32_t(b)});
    }
  }
  std::sort(owner.begin(), owner.end());
  owner.erase(std::unique(owner.begin(), owner.end()), owner.end());
  for (size_t k = 1; k < owner.size(); ++k) {
    if (owner[k].first != owner[k - 1].first) continue;
    for (uint32_t b : {owner[k - 1].second, owner[k].second}) {
      if (bands[b].problem.empty()) bands[b].problem = "contour loops touching at a vertex";
    }
  }
  return bands;
}

Status checkIndices(const SlabMesh& slab) {
  const size_t nv = slab.vertexCount();
  if (slab.positions.size() % 3 != 0 || slab.tets.size() % 4 != 0 ||
      slab.input_vertex.size() != nv || slab.vertex_plane.size() != nv ||
      slab.vertex_flags.size() != nv) {
    return Status(StatusCode::kInvalidArgument,
                  "slab arrays of inconsistent sizes (positions, tets, per-vertex data)");
  }
  for (size_t k = 0; k < slab.tets.size(); ++k) {
    if (slab.tets[k] >= nv) {
      return Status(StatusCode::kInvalidArgument,
                    "slab tet " + std::to_string(k / 4) + " has vertex index " +
                        std::to_string(slab.tets[k]) + " >= " + std::to_string(nv));
    }
  }
  if (!(slab.z_bottom < slab.z_top)) {
    return Status(StatusCode::kInvalidArgument, "slab planes z_bottom >= z_top");
  }
  for (size_t v = 0; v < nv; ++v) {
    const float z = slab.positions[3 * v + 2];
    if (z != slab.z_bottom && z != slab.z_top) {
      return Status(StatusCode::kInvalidArgument,
                    "slab vertex " + std::to_string(v) + " at z = " + std::to_string(z) +
                        " lies on neither of the slab's planes (simplify it first)");
    }
  }
  return Status::ok();
}

// ---- connected components ------------------------------------------------------------------

uint32_t findRoot(std::vector<uint32_t>& parent, uint32_t x) {
  while (parent[x] != x) {
    parent[x] = parent[parent[x]];
    x = parent[x];
  }
  return x;
}

// Component of each tet (tets connected through shared faces), numbered by lowest tet.
std::vector<uint32_t> tetComponents(const SlabMesh& slab, size_t* count) {
  const size_t tets = slab.tetCount();
  // Each face's first tet in a hash table; the second one met joins the two. Every root is
  // the smallest tet of its set, so the ids do not depend on the order of the joins.
  detail::FaceTable faces;
  faces.reserve(2 * tets + 16);
  std::vector<uint32_t> parent(tets);
  std::iota(parent.begin(), parent.end(), 0u);
  for (size_t t = 0; t < tets; ++t) {
    for (int f = 0; f < 4; ++f) {
      detail::FaceKey key;
      int k = 0;
      for (int v = 0; v < 4; ++v) {
        if (v != f) key[size_t(k++)] = slab.tets[4 * t + size_t(v)];
      }
      std::sort(key.begin(), key.end());
      const auto [value, inserted] = faces.tryEmplace(key, {uint32_t(t), detail::FaceTable::kNone});
      if (inserted) continue;
      const uint32_t a = findRoot(parent, (*value)[0]), b = findRoot(parent, uint32_t(t));
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
  }
  std::vector<uint32_t> component(tets), id_of_root(tets, kNone);
  size_t next = 0;
  for (size_t t = 0; t < tets; ++t) {
    const uint32_t root = findRoot(parent, uint32_t(t));
    if (id_of_root[root] == kNone) id_of_root[root] = uint32_t(next++);
    component[t] = id_of_root[root];
  }
  *count = next;
  return component;
}

// ---- geometry helpers ----------------------------------------------------------------------

// Cells [lo, hi] whose closed interval [c[i], c[i + 1]] meets [a, b]; false if none.
bool cellRange(const std::vector<float>& c, double a, double b, size_t& lo, size_t& hi) {
  const size_t n = c.size() - 1;
  const size_t first_ge = size_t(
      std::lower_bound(c.begin(), c.end(), a, [](float x, double v) { return double(x) < v; }) -
      c.begin());
  const size_t after_le = size_t(
      std::upper_bound(c.begin(), c.end(), b, [](double v, float x) { return v < double(x); }) -
      c.begin());
  if (after_le == 0 || first_ge > n) return false;
  lo = first_ge == 0 ? 0 : first_ge - 1;
  hi = std::min(after_le - 1, n - 1);
  return lo <= hi;
}

bool pointInTet(const double q[3], const double p[4][3]) {
  const int s = orient3d(p[0], p[1], p[2], p[3]);
  if (s == 0) return false;
  return orient3d(q, p[1], p[2], p[3]) * s >= 0 && orient3d(p[0], q, p[2], p[3]) * s >= 0 &&
         orient3d(p[0], p[1], q, p[3]) * s >= 0 && orient3d(p[0], p[1], p[2], q) * s >= 0;
}

// Closed box against closed triangle: the triangle's plane (exact), then boxMeetsTet on the
// triangle as a flat tet (its remaining separating axes; errs toward overlap).
bool boxMeetsTriangle(const double lo[3], const double hi[3], const double a[3], const double b[3],
                      const double c[3]) {
  int side = 0;
  bool separated = true;
  for (int k = 0; k < 8 && separated; ++k) {
    const double corner[3] = {(k & 1) ? hi[0] : lo[0], (k & 2) ? hi[1] : lo[1],
                              (k & 4) ? hi[2] : lo[2]};
    const int s = orient3d(a, b, c, corner);
    if (s == 0 || (side != 0 && s != side)) separated = false;
    side = s;
  }
  if (separated) return false;
  const double p[4][3] = {{a[0], a[1], a[2]}, {b[0], b[1], b[2]}, {c[0], c[1], c[2]},
                          {c[0], c[1], c[2]}};
  return boxMeetsTet(lo, hi, p);
}

// Exact winding number of the closed polygon `poly` (xy, 2 per point) around q (not on it).
int windingNumber(const std::vector<double>& poly, const double q[2]) {
  int wn = 0;
  const size_t n = poly.size() / 2;
  for (size_t k = 0; k < n; ++k) {
    const double* a = &poly[2 * k];
    const double* b = &poly[2 * ((k + 1) % n)];
    if (a[1] <= q[1]) {
      if (b[1] > q[1] && orient2d(a, b, q) > 0) ++wn;
    } else if (b[1] <= q[1] && orient2d(a, b, q) < 0) {
      --wn;
    }
  }
  return wn;
}

// ---- the core ------------------------------------------------------------------------------

struct WallLoop {
  std::vector<uint32_t> points;  // grid point indices, core on the left, lowest first
  bool hole = false;
  double area = 0;
};

// The wall loops of the kept cells `cells` (sorted cell indices, no pinch).
std::vector<WallLoop> wallLoops(const CoreGrid& grid, const std::vector<uint32_t>& cells) {
  auto kept = [&](int64_t i, int64_t j) {
    if (i < 0 || j < 0 || i >= int64_t(grid.nx) || j >= int64_t(grid.ny)) return false;
    return std::binary_search(cells.begin(), cells.end(),
                              uint32_t(grid.cellIndex(size_t(i), size_t(j))));
  };
  std::vector<std::pair<uint32_t, uint32_t>> edges;
  for (uint32_t c : cells) {
    const size_t i = c % grid.nx, j = c / grid.nx;
    const int64_t si = int64_t(i), sj = int64_t(j);
    const uint32_t p00 = uint32_t(grid.pointIndex(i, j)), p10 = uint32_t(grid.pointIndex(i + 1, j));
    const uint32_t p01 = uint32_t(grid.pointIndex(i, j + 1));
    const uint32_t p11 = uint32_t(grid.pointIndex(i + 1, j + 1));
    if (!kept(si, sj - 1)) edges.push_back({p00, p10});
    if (!kept(si + 1, sj)) edges.push_back({p10, p11});
    if (!kept(si, sj + 1)) edges.push_back({p11, p01});
    if (!kept(si - 1, sj)) edges.push_back({p01, p00});
  }
  std::sort(edges.begin(), edges.end());
  std::vector<uint8_t> used(edges.size(), 0);
  std::vector<WallLoop> loops;
  const size_t px = grid.nx + 1;
  for (size_t e = 0; e < edges.size(); ++e) {
    if (used[e]) continue;
    WallLoop loop;
    double twice = 0;
    size_t at = e;
    while (!used[at]) {
      used[at] = 1;
      const uint32_t from = edges[at].first, to = edges[at].second;
      loop.points.push_back(from);
      twice += double(grid.xs[from % px]) * double(grid.ys[to / px]) -
               double(grid.xs[to % px]) * double(grid.ys[from / px]);
      const auto next = std::lower_bound(edges.begin(), edges.end(), std::make_pair(to, uint32_t(0)));
      if (next == edges.end() || next->first != to) break;  // cannot happen without pinches
      at = size_t(next - edges.begin());
    }
    loop.area = 0.5 * twice;
    loop.hole = loop.area < 0;
    loops.push_back(std::move(loop));
  }
  return loops;
}

// The grid points at the corners of `cells`, sorted.
std::vector<uint32_t> cellCorners(const CoreGrid& grid, const std::vector<uint32_t>& cells) {
  std::vector<uint32_t> points;
  for (uint32_t cell : cells) {
    const size_t i = cell % grid.nx, j = cell / grid.nx;
    for (size_t dj = 0; dj < 2; ++dj) {
      for (size_t di = 0; di < 2; ++di) points.push_back(uint32_t(grid.pointIndex(i + di, j + dj)));
    }
  }
  std::sort(points.begin(), points.end());
  points.erase(std::unique(points.begin(), points.end()), points.end());
  return points;
}

// Drops kept cells at grid points where two kept cells meet only at the point (hex_core's rule
// in one slab: the kept cell with the fewest kept side neighbours, ties: the higher index),
// until none is left. Returns the cells dropped.
size_t dropPinchingCells(const CoreGrid& grid, std::vector<uint8_t>& kept,
                         std::vector<uint32_t>& cells) {
  const int64_t nx = int64_t(grid.nx), ny = int64_t(grid.ny);
  auto at = [&](int64_t i, int64_t j) {
    return i >= 0 && j >= 0 && i < nx && j < ny && kept[size_t(j * nx + i)] != 0;
  };
  auto neighbours = [&](int64_t i, int64_t j) {
    return int(at(i - 1, j)) + int(at(i + 1, j)) + int(at(i, j - 1)) + int(at(i, j + 1));
  };
  size_t dropped = 0;
  bool changed = true;
  while (changed) {
    changed = false;
    const std::vector<uint32_t> points = cellCorners(grid, cells);
    for (uint32_t g : points) {
      const int64_t i = int64_t(g % (grid.nx + 1)), j = int64_t(g / (grid.nx + 1));
      while (true) {
        int config = 0;
        for (int o = 0; o < 4; ++o) {
          if (at(i - 1 + (o & 1), j - 1 + (o >> 1))) config |= 1 << o;
        }
        if (config != 0x9 && config != 0x6) break;  // only a diagonal pair pinches
        int best = -1, best_n = 5;
        for (int o = 0; o < 4; ++o) {
          if (!(config >> o & 1)) continue;
          const int n = neighbours(i - 1 + (o & 1), j - 1 + (o >> 1));
          if (n <= best_n) {
            best_n = n;
            best = o;
          }
        }
        kept[size_t((j - 1 + (best >> 1)) * nx + (i - 1 + (best & 1)))] = 0;
        ++dropped;
        changed = true;
      }
    }
    cells.erase(std::remove_if(cells.begin(), cells.end(), [&](uint32_t c) { return !kept[c]; }),
                cells.end());
  }
  return dropped;
}

// ---- the slab being filled -----------------------------------------------------------------

// Vertices of the slab followed by the core vertices made here; coordinates as doubles for the
// predicates (exactly the floats stored).
struct Workspace {
  const SlabMesh& slab;
  std::vector<double> xyz;
  std::vector<float> core_positions;  // xyz of core vertex k at slab.vertexCount() + k
  std::vector<uint8_t> top;           // per vertex: on the top plane

  explicit Workspace(const SlabMesh& s) : slab(s) {
    const size_t nv = s.vertexCount();
    xyz.resize(3 * nv);
    top.resize(nv);
    for (size_t v = 0; v < nv; ++v) {
      for (size_t k = 0; k < 3; ++k) xyz[3 * v + k] = double(s.positions[3 * v + k]);
      top[v] = onTop(s, uint32_t(v)) ? 1 : 0;
    }
  }
  uint32_t addCoreVertex(float x, float y, bool on_top) {
    const uint32_t id = uint32_t(top.size());
    const float z = on_top ? slab.z_top : slab.z_bottom;
    core_positions.insert(core_positions.end(), {x, y, z});
    xyz.insert(xyz.end(), {double(x), double(y), double(z)});
    top.push_back(on_top ? 1 : 0);
    return id;
  }
  const double* at(uint32_t v) const { return &xyz[3 * size_t(v)]; }
};

// Fills the notches of a core wall before its ring is swept: where the wall turns right (a
// concave corner of the core, the ring poking into it) at point k + 1 and the triangle
// (k, k + 1, k + 2) holds no other wall point and its box between the planes meets no lateral
// triangle, the prism over that triangle becomes 3 tets and the wall takes the chord k -> k + 2.
// A staircase wall then runs along straight chords that few contour vertices can see (a coarse,
// thinned contour sees no staircase). The prism's split follows the two wall squares' fixed
// diagonals (a diagonal from the bottom of u to the top of w orders u before w; the tets of the
// order x < y < z are x0 y0 z0 z1, x0 y0 y1 z1, x0 x1 y1 z1), which also fixes the chord's.
size_t fillWallNotches(const Workspace& ws, const std::vector<std::array<double, 2>>& obstacles,
                       const std::vector<LateralTriangle>& lateral, std::vector<uint32_t>& bottom,
                       std::vector<uint32_t>& top, std::vector<uint8_t>& top_first,
                       std::vector<uint32_t>& tets) {
  size_t filled = 0;
  const double zlo = double(ws.slab.z_bottom), zhi = double(ws.slab.z_top);
  bool changed = true;
  while (changed && bottom.size() > 4) {
    changed = false;
    for (size_t k = 0; k < bottom.size() && bottom.size() > 4; ++k) {
      const size_t L = bottom.size();
      const size_t ia = k, ib = (k + 1) % L, ic = (k + 2) % L;
      const double* a = ws.at(bottom[ia]);
      const double* b = ws.at(bottom[ib]);
      const double* c = ws.at(bottom[ic]);
      if (orient2d(a, b, c) >= 0) continue;
      bool clear = true;
      for (const std::array<double, 2>& q : obstacles) {
        if ((q[0] == a[0] && q[1] == a[1]) || (q[0] == b[0] && q[1] == b[1]) ||
            (q[0] == c[0] && q[1] == c[1])) {
          continue;
        }
        // Closed triangle (a, b, c) is clockwise.
        if (orient2d(a, b, q.data()) <= 0 && orient2d(b, c, q.data()) <= 0 &&
            orient2d(c, a, q.data()) <= 0) {
          clear = false;
          break;
        }
      }
      if (!clear) continue;
      const double lo[3] = {std::min({a[0], b[0], c[0]}), std::min({a[1], b[1], c[1]}), zlo};
      const double hi[3] = {std::max({a[0], b[0], c[0]}), std::max({a[1], b[1], c[1]}), zhi};
      for (const LateralTriangle& t : lateral) {
        if (boxMeetsTriangle(lo, hi, ws.at(t.v[0]), ws.at(t.v[1]), ws.at(t.v[2]))) {
          clear = false;
          break;
        }
      }
      if (!clear) continue;
      // Order of the three points consistent with the two squares' diagonals.
      const size_t id[3] = {ia, ib, ic};
      const bool a_before_b = top_first[ia] != 0, b_before_c = top_first[ib] != 0;
      static constexpr int kPerm[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2},
                                          {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
      int rank[3] = {0, 0, 0};
      for (const auto& perm : kPerm) {
        for (int r = 0; r < 3; ++r) rank[perm[r]] = r;
        if ((rank[0] < rank[1]) == a_before_b && (rank[1] < rank[2]) == b_before_c) break;
      }
      size_t order[3];
      for (int v = 0; v < 3; ++v) order[rank[v]] = id[v];
      const uint32_t x0 = bottom[order[0]], y0 = bottom[order[1]], z0 = bottom[order[2]];
      const uint32_t x1 = top[order[0]], y1 = top[order[1]], z1 = top[order[2]];
      std::array<std::array<uint32_t, 4>, 3> prism = {{{x0, y0, z0, z1}, {x0, y0, y1, z1},
                                                       {x0, x1, y1, z1}}};
      for (auto& tet : prism) {
        const int sign = orient3d(ws.at(tet[0]), ws.at(tet[1]), ws.at(tet[2]), ws.at(tet[3]));
        if (sign == 0) clear = false;
        if (sign < 0) std::swap(tet[0], tet[1]);
      }
      if (!clear) continue;
      for (const auto& tet : prism) tets.insert(tets.end(), tet.begin(), tet.end());
      top_first[ia] = rank[0] < rank[2] ? 1 : 0;
      bottom.erase(bottom.begin() + std::ptrdiff_t(ib));
      top.erase(top.begin() + std::ptrdiff_t(ib));
      top_first.erase(top_first.begin() + std::ptrdiff_t(ib));
      ++filled;
      changed = true;
    }
  }
  return filled;
}

// The core of one piece of cells: a bottom and a top vertex at every corner of its cells (in
// grid point order), and the cells' 6 tets each appended to `tets`.
struct PieceCore {
  std::vector<uint32_t> points;     // grid point indices, sorted
  std::vector<uint32_t> vertex_of;  // per point: bottom, top

  PieceCore(Workspace& ws, const CoreGrid& grid, const std::vector<uint32_t>& cells,
            std::vector<uint32_t>& tets)
      : points(cellCorners(grid, cells)) {
    const size_t px = grid.nx + 1;
    vertex_of.resize(2 * points.size());
    for (size_t k = 0; k < points.size(); ++k) {
      const float x = grid.xs[points[k] % px], y = grid.ys[points[k] / px];
      vertex_of[2 * k] = ws.addCoreVertex(x, y, false);
      vertex_of[2 * k + 1] = ws.addCoreVertex(x, y, true);
    }
    for (uint32_t cell : cells) {
      const size_t i = cell % grid.nx, j = cell / grid.nx;
      uint32_t corner[8];
      for (int k = 0; k < 8; ++k) {
        corner[k] = vertex(uint32_t(grid.pointIndex(i + size_t(k & 1), j + size_t(k >> 1 & 1))),
                           (k & 4) != 0);
      }
      for (int t = 0; t < 6; ++t) {
        for (int v = 0; v < 4; ++v) tets.push_back(corner[detail::kCubeTets[t][v]]);
      }
    }
  }
  uint32_t vertex(uint32_t g, bool on_top) const {
    const size_t k = size_t(std::lower_bound(points.begin(), points.end(), g) - points.begin());
    return vertex_of[2 * k + (on_top ? 1 : 0)];
  }
  bool has(uint32_t g) const { return std::binary_search(points.begin(), points.end(), g); }
};

// One wall loop as the sweep takes it: per arris its bottom and top vertex, and per wall quad
// (arris r -> r + 1) whether its Kuhn diagonal joins the bottom of r to the top of r + 1.
struct WallArrises {
  std::vector<uint32_t> bottom, top;
  std::vector<uint8_t> top_first;
};

WallArrises wallArrises(const PieceCore& core, const WallLoop& loop) {
  WallArrises w;
  for (size_t r = 0; r < loop.points.size(); ++r) {
    w.bottom.push_back(core.vertex(loop.points[r], false));
    w.top.push_back(core.vertex(loop.points[r], true));
    // Kuhn split: a wall square's diagonal joins the bottom of its lower grid point to the top
    // of its higher one, so walking toward higher indices the top end goes first.
    w.top_first.push_back(loop.points[(r + 1) % loop.points.size()] > loop.points[r] ? 1 : 0);
  }
  return w;
}

// ---- one ring ------------------------------------------------------------------------------

struct RingOutcome {
  std::vector<uint32_t> tets;
  size_t units = 0;
  size_t quads = 0;
  size_t flips = 0;
  size_t splits = 0;
  size_t pockets = 0;
  size_t pocket_tets = 0;
  bool rest_t1 = false;
  bool rest_t0 = false;
  bool relaxed = false;
  bool moved_start = false;
};

// A ring's counts added to a component's.
void addRing(HoleFillingStats& part, const RingOutcome& ring) {
  ++part.rings;
  part.units += ring.units;
  part.pentahedra += ring.quads;
  part.exception_t1 += ring.rest_t1 ? 1 : 0;
  part.exception_t0 += ring.rest_t0 ? 1 : 0;
  part.relaxed_rings += ring.relaxed ? 1 : 0;
  part.moved_start_rings += ring.moved_start ? 1 : 0;
  part.ring_tets += ring.tets.size() / 4;
  part.flips += ring.flips;
  part.split_advances += ring.splits;
  part.pockets += ring.pockets;
  part.pocket_tets += ring.pocket_tets;
}

// Eq. 4 distance, then the xy distance from the arris to the unit's centroid (ties of eq. 4 are
// common: every arris of a wall parallel to the unit's planes is as near), in that order.
struct MatchKey {
  double eq4;
  double xy2;
};
bool nearer(const MatchKey& a, const MatchKey& b) {
  const double tol = 1e-12 * std::max(a.eq4, b.eq4);
  if (a.eq4 < b.eq4 - tol) return true;
  if (a.eq4 > b.eq4 + tol) return false;
  return a.xy2 < b.xy2;
}

// Section 3.4: unit 0 takes the nearest arris of the whole wall (a0); unit k searches on
// counter-clockwise from unit k - 1's arris over a window of arrises. The paper never reuses an
// arris; when the band has more units than the wall has arrises that cannot hold, and
// consecutive units may then share an arris (the search still never goes back). Anchors are
// offsets from a0.
void matchUnits(const Workspace& ws, const LateralBand& band,
                const std::vector<TriangleSetUnit>& units, const std::vector<uint32_t>& bottom,
                const std::vector<uint32_t>& top, size_t* a0, std::vector<size_t>* anchor) {
  const size_t units_count = units.size(), arrises = bottom.size();
  const size_t n = band.triangles.size();
  std::vector<std::array<double, 2>> centroid(units_count);
  for (size_t k = 0; k < units_count; ++k) {
    double sx = 0, sy = 0;
    for (size_t c = 0; c < units[k].count; ++c) {
      for (uint32_t v : band.triangles[(units[k].first + c) % n].v) {
        sx += ws.at(v)[0];
        sy += ws.at(v)[1];
      }
    }
    const double w = 3.0 * double(units[k].count);
    centroid[k] = {sx / w, sy / w};
  }
  auto key = [&](size_t k, size_t a) {
    const double* m0 = ws.at(bottom[a]);
    const double* m1 = ws.at(top[a]);
    const double dx = m0[0] - centroid[k][0], dy = m0[1] - centroid[k][1];
    return MatchKey{arrisUnitDistance(ws.slab, band, units[k], m0, m1), dx * dx + dy * dy};
  };
  size_t best = 0;
  MatchKey best_key = key(0, 0);
  for (size_t a = 1; a < arrises; ++a) {
    const MatchKey k = key(0, a);
    if (nearer(k, best_key)) {
      best_key = k;
      best = a;
    }
  }
  *a0 = best;
  anchor->assign(units_count, 0);
  const bool share = arrises < units_count;
  const size_t window = std::max<size_t>(3, 2 * ((arrises + units_count - 1) / units_count) + 1);
  for (size_t k = 1; k < units_count; ++k) {
    const size_t previous = (*anchor)[k - 1];
    size_t lo = share ? previous : previous + 1;
    size_t hi = std::min(previous + window, arrises - 1 - (share ? 0 : units_count - 1 - k));
    if (lo > hi) lo = hi = previous;
    size_t pick = lo;
    MatchKey pick_key = key(k, (*a0 + lo) % arrises);
    for (size_t c = lo + 1; c <= hi; ++c) {
      const MatchKey kk = key(k, (*a0 + c) % arrises);
      if (nearer(kk, pick_key)) {
        pick_key = kk;
        pick = c;
      }
    }
    (*anchor)[k] = pick;
  }
}

// Fills the ring between `band` and the wall whose arrises are (bottom[r], top[r]) in wall
// order (or the single arris when !wall_loop).
// The sweep of one ring with the front starting at the first unit of `units` (and `rest` the
// triangles after the last unit); `pockets` is the band's pocket cache (every start shares it).
bool fillRingFrom(const Workspace& ws, const LateralBand& band,
                  const std::vector<TriangleSetUnit>& units, const std::vector<size_t>& rest,
                  const std::vector<uint32_t>& bottom, const std::vector<uint32_t>& top,
                  const std::vector<uint8_t>& top_first, bool wall_loop, RingOutcome* out,
                  std::string* why, detail::RingPocketCache* pockets) {
  const size_t n = band.triangles.size(), units_count = units.size(), arrises = bottom.size();
  size_t a0 = 0;
  std::vector<size_t> anchor(units_count, 0);
  if (wall_loop) matchUnits(ws, band, units, bottom, top, &a0, &anchor);

  detail::RingProblem problem;
  problem.xyz = &ws.xyz;
  const size_t s = units[0].first;
  const std::pair<uint32_t, uint32_t> start = behindEdge(band.triangles[s]);
  problem.p0 = start.first;
  problem.p1 = start.second;
  problem.contour_offset = s;
  problem.contour.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const LateralTriangle& t = band.triangles[(s + i) % n];
    problem.contour[i] = {t.t0, t.t0 ? t.v[1] : t.v[0]};
  }
  problem.wall_loop = wall_loop;
  // Unit of each contour move (units_count for the rest, after the last unit).
  std::vector<size_t> move_unit(n, units_count);
  size_t pos = 0;
  for (size_t k = 0; k < units_count; ++k) {
    for (size_t c = 0; c < units[k].count; ++c) move_unit[pos++] = k;
  }
  const int64_t m = wall_loop ? int64_t(2 * arrises) : 0;
  // Windows: the paper's (each unit at its arris), then wider. The front starts at the start
  // edge and unit 0's arris, or a few arrises off it (the band's first and last triangles may
  // only be seen from arrises on the other side of the start).
  const int64_t kFull = std::numeric_limits<int64_t>::max() / 4;
  // The paper's windows first; then the whole wall (which holds every narrower window's
  // paths) from a few start arrises.
  const int64_t slacks[] = {0, kFull};
  const int64_t shifts[] = {0, 1, -1, 2, -2};
  detail::RingSweep sweep;
  bool done = false;
  std::string reason;
  for (size_t level = 0; level < sizeof(slacks) / sizeof(slacks[0]) && !done; ++level) {
    const int64_t slack = slacks[level];
    if (!wall_loop && level > 0) break;
    for (int64_t shift : shifts) {
      if (!wall_loop && shift != 0) break;
      if (level == 0 && shift != 0) break;
      if (wall_loop && std::abs(shift) >= int64_t(arrises)) continue;
      const size_t first = (a0 + size_t(shift + int64_t(arrises))) % arrises;
      problem.arris_bottom.clear();
      problem.arris_top.clear();
      problem.top_first.clear();
      for (size_t r = 0; r < arrises; ++r) {
        problem.arris_bottom.push_back(bottom[(first + r) % arrises]);
        problem.arris_top.push_back(top[(first + r) % arrises]);
        if (wall_loop) problem.top_first.push_back(top_first[(first + r) % arrises]);
      }
      problem.window_lo.assign(n, 0);
      problem.window_hi.assign(n, uint32_t(m));
      if (slack != kFull) {
        auto clamp = [&](int64_t x) { return uint32_t(std::min(m, std::max<int64_t>(0, x))); };
        for (size_t i = 0; i < n; ++i) {
          const size_t k = move_unit[i];
          const int64_t centre = 2 * (int64_t(anchor[std::min(k, units_count - 1)]) - shift);
          problem.window_lo[i] = clamp(centre - slack);
          problem.window_hi[i] = k < units_count ? clamp(centre + slack) : uint32_t(m);
        }
      }
      if (detail::sweepRing(problem, kMaxRingStates, &sweep, &reason, pockets)) {
        done = true;
        out->relaxed = level > 0 || shift != 0;
        break;
      }
      if (reason == "ring sweep too large") break;
    }
    if (reason == "ring sweep too large") break;
  }
  if (!done) {
    *why = reason;
    return false;
  }
  out->tets = std::move(sweep.tets);
  out->units = units_count;
  out->quads = sweep.wall_quads;
  out->flips = sweep.flips;
  out->splits = sweep.split_advances;
  out->pockets = sweep.pockets;
  out->pocket_tets = sweep.pocket_tets;
  if (!rest.empty()) {
    (band.triangles[rest[0]].t0 ? out->rest_t0 : out->rest_t1) = true;
  }
  return true;
}

/// Starts of the front tried after the first unit's, as fractions of the band: a start edge
/// inside a notch, or a contour part next to the start that only arrises on its other side
/// see, can block every sweep from that start.
constexpr double kRingStartFractions[] = {0.5, 0.25, 0.75};

// The ring's sweep from the band's first unit (the paper's start); when no order of moves
// works from there, from units at other places along the band (the first that fills it).
bool fillRing(const Workspace& ws, const LateralBand& band, const std::vector<uint32_t>& bottom,
              const std::vector<uint32_t>& top, const std::vector<uint8_t>& top_first,
              bool wall_loop, RingOutcome* out, std::string* why,
              detail::RingPocketCache* shared_cache = nullptr) {
  std::vector<size_t> rest;
  const std::vector<TriangleSetUnit> units = triangleSetUnits(band, &rest);
  if (units.empty()) {
    *why = "band without a triangle-set unit";
    return false;
  }
  // `why` is set on failure only (callers test it afterwards).
  const std::string entry_why = *why;
  // One cache for every start along the band: a pocket depends on its run's vertices only.
  detail::RingPocketCache own_cache;
  if (shared_cache == nullptr) shared_cache = &own_cache;
  if (fillRingFrom(ws, band, units, rest, bottom, top, top_first, wall_loop, out, why,
                   shared_cache))
    return true;
  if (*why == "ring sweep too large") return false;
  const std::string first_reason = *why;
  *why = entry_why;
  std::vector<size_t> tried{0};
  for (double fraction : kRingStartFractions) {
    const size_t k = std::min(units.size() - 1, size_t(fraction * double(units.size())));
    if (std::find(tried.begin(), tried.end(), k) != tried.end()) continue;
    tried.push_back(k);
    std::vector<size_t> rest_from;
    const std::vector<TriangleSetUnit> from =
        triangleSetUnitsFrom(band, units[k].first, &rest_from);
    if (from.empty()) continue;
    if (fillRingFrom(ws, band, from, rest_from, bottom, top, top_first, wall_loop, out, why,
                     shared_cache)) {
      *why = entry_why;
      out->relaxed = true;
      out->moved_start = true;
      return true;
    }
    if (*why == "ring sweep too large") return false;
  }
  *why = first_reason;
  return false;
}

// Closed segments (a, b) and (c, d) in the plane meet (exact orient2d).
bool segmentsMeet(const double* a, const double* b, const double* c, const double* d) {
  const int o1 = orient2d(a, b, c), o2 = orient2d(a, b, d);
  const int o3 = orient2d(c, d, a), o4 = orient2d(c, d, b);
  if (o1 * o2 < 0 && o3 * o4 < 0) return true;
  auto onSegment = [](const double* p, const double* q, const double* r) {  // r on [p, q]
    return std::min(p[0], q[0]) <= r[0] && r[0] <= std::max(p[0], q[0]) &&
           std::min(p[1], q[1]) <= r[1] && r[1] <= std::max(p[1], q[1]);
  };
  return (o1 == 0 && onSegment(a, b, c)) || (o2 == 0 && onSegment(a, b, d)) ||
         (o3 == 0 && onSegment(c, d, a)) || (o4 == 0 && onSegment(c, d, b));
}

// Section 3.5's degenerate core. First one vertical arris: candidates (the loops' vertex
// centroids, then a regular sample of their xy bounding box) ranked by the contour edges they
// see from the edges' left (exact orient2d; pocket moves of the sweep cut off what none sees),
// then by margin; a few tried. When no single arris fills the ring (a C-shaped or lobed
// contour), a path of arrises: greedily the candidate seeing most of the edges not yet seen,
// joined to an end of the path by a segment that meets no contour edge; the wall is the path
// walked there and back (2K - 2 arrises, each wall quad between two arrises swept from both
// sides, so its two triangles are faces shared by ring tets: a core of no volume, the paper's
// pentahedra between arrises on both sides).
bool fillSingleArris(Workspace& ws, const LateralBand& band, int samples, RingOutcome* out,
                     bool* path_used, std::string* why) {
  *path_used = false;
  double lo[2] = {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
  double hi[2] = {-lo[0], -lo[1]};
  std::array<double, 2> sum_b{0, 0}, sum_t{0, 0};
  for (uint32_t v : band.bottom_loop) {
    for (int k = 0; k < 2; ++k) {
      lo[k] = std::min(lo[k], ws.at(v)[k]);
      hi[k] = std::max(hi[k], ws.at(v)[k]);
      sum_b[size_t(k)] += ws.at(v)[k];
    }
  }
  for (uint32_t v : band.top_loop) {
    for (int k = 0; k < 2; ++k) {
      lo[k] = std::min(lo[k], ws.at(v)[k]);
      hi[k] = std::max(hi[k], ws.at(v)[k]);
      sum_t[size_t(k)] += ws.at(v)[k];
    }
  }
  const double nb = double(band.bottom_loop.size()), nt = double(band.top_loop.size());
  std::vector<std::array<float, 2>> candidates = {
      {float(sum_b[0] / nb), float(sum_b[1] / nb)},
      {float(sum_t[0] / nt), float(sum_t[1] / nt)},
      {float((sum_b[0] + sum_t[0]) / (nb + nt)), float((sum_b[1] + sum_t[1]) / (nb + nt))}};
  const size_t ns = size_t(std::min(256, std::max(1, samples)));
  for (size_t b = 0; b < ns; ++b) {
    for (size_t a = 0; a < ns; ++a) {
      candidates.push_back({float(lo[0] + (double(a) + 0.5) * (hi[0] - lo[0]) / double(ns)),
                            float(lo[1] + (double(b) + 0.5) * (hi[1] - lo[1]) / double(ns))});
    }
  }
  // Contour edges, bottom then top.
  std::vector<std::pair<uint32_t, uint32_t>> edges;
  std::vector<double> bottom_poly, top_poly;
  for (const std::vector<uint32_t>* loop : {&band.bottom_loop, &band.top_loop}) {
    std::vector<double>& poly = loop == &band.bottom_loop ? bottom_poly : top_poly;
    for (size_t k = 0; k < loop->size(); ++k) {
      edges.push_back({(*loop)[k], (*loop)[(k + 1) % loop->size()]});
      poly.insert(poly.end(), {ws.at((*loop)[k])[0], ws.at((*loop)[k])[1]});
    }
  }
  const size_t ne = edges.size();
  // Per candidate inside both regions: the edges it sees, their count and the margin.
  struct Seen {
    size_t candidate;
    size_t count;
    double margin;  // smallest distance to a seen edge's line (for the single arris)
    std::vector<uint8_t> sees;
  };
  std::vector<Seen> seen;
  for (size_t c = 0; c < candidates.size(); ++c) {
    const double q[2] = {double(candidates[c][0]), double(candidates[c][1])};
    if (windingNumber(bottom_poly, q) == 0 || windingNumber(top_poly, q) == 0) continue;
    Seen s{c, 0, std::numeric_limits<double>::infinity(), std::vector<uint8_t>(ne, 0)};
    for (size_t e = 0; e < ne; ++e) {
      const double* a = ws.at(edges[e].first);
      const double* b = ws.at(edges[e].second);
      if (orient2d(a, b, q) <= 0) continue;
      s.sees[e] = 1;
      ++s.count;
      const double ex = b[0] - a[0], ey = b[1] - a[1];
      const double cross = ex * (q[1] - a[1]) - ey * (q[0] - a[0]);
      s.margin = std::min(s.margin, cross / std::sqrt(ex * ex + ey * ey));
    }
    if (s.count > 0) seen.push_back(std::move(s));
  }
  if (seen.empty()) {
    *why = "no single arris sees the whole contour";
    return false;
  }
  detail::RingPocketCache cache;  // one band: its pockets serve every candidate wall
  std::stable_sort(seen.begin(), seen.end(), [](const Seen& a, const Seen& b) {
    if (a.count != b.count) return a.count > b.count;
    return a.margin > b.margin;
  });
  for (size_t tried = 0; tried < std::min<size_t>(4, seen.size()); ++tried) {
    const std::array<float, 2>& c = candidates[seen[tried].candidate];
    const std::vector<uint32_t> bottom{ws.addCoreVertex(c[0], c[1], false)};
    const std::vector<uint32_t> top{ws.addCoreVertex(c[0], c[1], true)};
    if (fillRing(ws, band, bottom, top, {}, false, out, why, &cache)) return true;
  }
  // A path of arrises.
  constexpr size_t kMaxPath = 6;
  std::vector<size_t> path{0};  // indices into `seen`
  std::vector<uint8_t> covered = seen[0].sees;
  auto point2 = [&](size_t s) {
    const std::array<float, 2>& c = candidates[seen[s].candidate];
    return std::array<double, 2>{double(c[0]), double(c[1])};
  };
  auto clearSegment = [&](size_t s, size_t t) {
    const std::array<double, 2> a = point2(s), b = point2(t);
    for (const auto& e : edges) {
      if (segmentsMeet(a.data(), b.data(), ws.at(e.first), ws.at(e.second))) return false;
    }
    return true;
  };
  while (path.size() < kMaxPath) {
    size_t best = seen.size(), best_gain = 0;
    bool at_back = true;
    double best_len = 0;
    for (size_t s = 1; s < seen.size(); ++s) {
      if (std::find(path.begin(), path.end(), s) != path.end()) continue;
      size_t gain = 0;
      for (size_t e = 0; e < ne; ++e) gain += (seen[s].sees[e] && !covered[e]) ? 1 : 0;
      if (gain == 0 || gain < best_gain) continue;
      for (int end = 0; end < 2; ++end) {
        const size_t at = end == 0 ? path.back() : path.front();
        const std::array<double, 2> a = point2(at), b = point2(s);
        const double len = (a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]);
        if (gain == best_gain && len >= best_len) continue;
        if (!clearSegment(at, s)) continue;
        best = s;
        best_gain = gain;
        best_len = len;
        at_back = end == 0;
      }
    }
    if (best == seen.size()) break;
    if (at_back) {
      path.push_back(best);
    } else {
      path.insert(path.begin(), best);
    }
    for (size_t e = 0; e < ne; ++e) covered[e] = covered[e] || seen[best].sees[e];
    if (std::find(covered.begin(), covered.end(), uint8_t(0)) == covered.end()) break;
  }
  if (path.size() < 2) return false;
  std::vector<uint32_t> pb, pt;
  for (size_t s : path) {
    const std::array<float, 2>& c = candidates[seen[s].candidate];
    pb.push_back(ws.addCoreVertex(c[0], c[1], false));
    pt.push_back(ws.addCoreVertex(c[0], c[1], true));
  }
  // There and back: arrises 0 .. K - 1, K - 2 .. 1; each path quad keeps one diagonal (bottom
  // of the earlier path point to the top of the later one).
  std::vector<uint32_t> bottom, top;
  std::vector<uint8_t> top_first;
  const size_t K = path.size();
  for (size_t k = 0; k < K; ++k) {
    bottom.push_back(pb[k]);
    top.push_back(pt[k]);
    top_first.push_back(k + 1 < K ? 1 : 0);
  }
  for (size_t k = K - 1; k-- > 1;) {
    bottom.push_back(pb[k]);
    top.push_back(pt[k]);
    top_first.push_back(0);
  }
  if (!fillRing(ws, band, bottom, top, top_first, true, out, why, &cache)) return false;
  *path_used = true;
  return true;
}

// A core of several pieces (a component whose cells fall apart in lobes joined by a neck the
// largest piece's ring cannot see through): the pieces are joined into one wall by corridors,
// each a straight row of arrises (at most the grid spacing apart) from a wall point of the
// wall so far to one of the next piece, walked there and back like section 3.5's path of
// arrises (each corridor quad keeps one diagonal, so its two triangles are faces shared by
// ring tets on its two sides). A corridor meets no contour edge of either plane and no wall
// edge but at its ends, and leaves both walls outward. The pieces are taken largest first and
// each joined by the shortest clear corridor; a piece that none reaches, or with a hole in
// its wall, or touching another piece at a grid point, is left to the ring. The result is
// validated with the component like any other.
bool fillBridgedRing(Workspace& ws, const CoreGrid& grid, const LateralBand& band,
                     const std::vector<const std::vector<uint32_t>*>& pieces, bool notches,
                     const std::vector<LateralTriangle>& lateral, std::vector<uint32_t>* tets,
                     HoleFillingStats* part, RingOutcome* ring, std::string* why) {
  const size_t px = grid.nx + 1;
  struct Kept {
    const std::vector<uint32_t>* cells;
    std::vector<uint32_t> points;  // the piece's cell corners, sorted
    WallLoop loop;
  };
  std::vector<Kept> kept;
  for (const std::vector<uint32_t>* cells : pieces) {
    std::vector<WallLoop> loops = wallLoops(grid, *cells);
    if (loops.size() != 1 || loops[0].hole) continue;
    Kept k{cells, cellCorners(grid, *cells), std::move(loops[0])};
    bool touches = false;
    for (const Kept& other : kept) {
      for (uint32_t g : k.points)
        touches = touches || std::binary_search(other.points.begin(), other.points.end(), g);
    }
    if (!touches) kept.push_back(std::move(k));
  }
  if (kept.size() < 2) return false;
  // Per piece: its core tets, its wall (notches filled) and the wall's xy points.
  std::vector<std::vector<uint32_t>> piece_tets(kept.size());
  std::vector<WallArrises> walls;
  std::vector<size_t> piece_notches(kept.size(), 0);
  std::vector<std::array<double, 2>> obstacles;
  for (const Kept& k : kept) {
    for (uint32_t g : k.loop.points)
      obstacles.push_back({double(grid.xs[g % px]), double(grid.ys[g / px])});
  }
  for (size_t p = 0; p < kept.size(); ++p) {
    const PieceCore core(ws, grid, *kept[p].cells, piece_tets[p]);
    walls.push_back(wallArrises(core, kept[p].loop));
    if (notches) {
      piece_notches[p] = fillWallNotches(ws, obstacles, lateral, walls[p].bottom, walls[p].top,
                                         walls[p].top_first, piece_tets[p]);
    }
  }
  auto cellHolds = [&](const Kept& k, const double* q) {
    const auto locate = [](const std::vector<float>& xs, double x) -> int64_t {
      const auto it = std::upper_bound(xs.begin(), xs.end(), x);
      return int64_t(it - xs.begin()) - 1;
    };
    const int64_t i = locate(grid.xs, q[0]), j = locate(grid.ys, q[1]);
    if (i < 0 || j < 0 || i >= int64_t(grid.nx) || j >= int64_t(grid.ny)) return false;
    return std::binary_search(k.cells->begin(), k.cells->end(),
                              uint32_t(grid.cellIndex(size_t(i), size_t(j))));
  };
  // Contour edges of both planes, and every wall edge, as xy segments of vertex ids.
  std::vector<std::pair<uint32_t, uint32_t>> contour;
  for (const std::vector<uint32_t>* loop : {&band.bottom_loop, &band.top_loop}) {
    for (size_t k = 0; k < loop->size(); ++k)
      contour.push_back({(*loop)[k], (*loop)[(k + 1) % loop->size()]});
  }
  // The wall so far (piece 0, then the joined pieces and corridors), with a flag per arris:
  // 1 for a corridor arris (not a corridor end), 0 for a piece's wall point.
  WallArrises joined = walls[0];
  std::vector<uint8_t> corridor(joined.bottom.size(), 0);
  std::vector<uint32_t> all_tets = piece_tets[0];
  size_t cells_used = kept[0].cells->size(), notches_used = piece_notches[0], joined_pieces = 1;
  std::vector<uint8_t> attached(kept.size(), 0);
  attached[0] = 1;
  const double h = grid.h;
  for (size_t p = 1; p < kept.size(); ++p) {
    const WallArrises& w = walls[p];
    // Candidate pairs, shortest first.
    std::vector<std::tuple<double, size_t, size_t>> pairs;
    for (size_t i = 0; i < joined.bottom.size(); ++i) {
      if (corridor[i]) continue;
      const double* a = ws.at(joined.bottom[i]);
      for (size_t j = 0; j < w.bottom.size(); ++j) {
        const double* b = ws.at(w.bottom[j]);
        pairs.emplace_back((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]), i, j);
      }
    }
    constexpr size_t kTried = 64;
    const size_t tried = std::min(kTried, pairs.size());
    std::partial_sort(pairs.begin(), pairs.begin() + std::ptrdiff_t(tried), pairs.end());
    size_t best_i = SIZE_MAX, best_j = SIZE_MAX;
    for (size_t t = 0; t < tried && best_i == SIZE_MAX; ++t) {
      const size_t i = std::get<1>(pairs[t]), j = std::get<2>(pairs[t]);
      const double* a = ws.at(joined.bottom[i]);
      const double* b = ws.at(w.bottom[j]);
      bool clear = true;
      for (const auto& e : contour) {
        if (segmentsMeet(a, b, ws.at(e.first), ws.at(e.second))) {
          clear = false;
          break;
        }
      }
      // Wall edges: of the joined wall, of this piece and of the pieces not joined yet.
      auto clearOf = [&](const WallArrises& wall, uint32_t end) {
        const size_t n = wall.bottom.size();
        for (size_t r = 0; r < n && clear; ++r) {
          const uint32_t u = wall.bottom[r], v = wall.bottom[(r + 1) % n];
          const double* pu = ws.at(u);
          const double* pv = ws.at(v);
          const bool at_u = pu[0] == ws.at(end)[0] && pu[1] == ws.at(end)[1];
          const bool at_v = pv[0] == ws.at(end)[0] && pv[1] == ws.at(end)[1];
          if (at_u || at_v) {
            // An edge at the corridor's end: only a collinear overlap is a meeting.
            const double* other = at_u ? pv : pu;
            if (orient2d(a, b, other) == 0 && segmentsMeet(a, b, other, other)) clear = false;
          } else if (segmentsMeet(a, b, pu, pv)) {
            clear = false;
          }
        }
      };
      if (clear) clearOf(joined, joined.bottom[i]);
      if (clear) clearOf(w, w.bottom[j]);
      for (size_t q = 1; q < kept.size() && clear; ++q) {
        if (q != p && !attached[q]) clearOf(walls[q], w.bottom[j]);
      }
      if (!clear) continue;
      // Both ends leave their walls outward: the corridor's first and last bit are in no cell.
      const double len = std::sqrt(std::get<0>(pairs[t]));
      if (!(len > 0)) continue;
      const double eps = std::min(0.25 * h, 0.5 * len) / len;
      const double qa[2] = {a[0] + eps * (b[0] - a[0]), a[1] + eps * (b[1] - a[1])};
      const double qb[2] = {b[0] + eps * (a[0] - b[0]), b[1] + eps * (a[1] - b[1])};
      bool inside = false;
      for (const Kept& k : kept) inside = inside || cellHolds(k, qa) || cellHolds(k, qb);
      if (inside) continue;
      best_i = i;
      best_j = j;
    }
    if (best_i == SIZE_MAX) continue;
    // The corridor's inner arrises, then the splice after arris best_i.
    const double* a = ws.at(joined.bottom[best_i]);
    const double* b = ws.at(w.bottom[best_j]);
    const double len = std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]));
    const size_t inner = size_t(std::max(0.0, std::ceil(len / h) - 1.0));
    std::vector<uint32_t> cb, ct;
    for (size_t m = 1; m <= inner; ++m) {
      const double t = double(m) / double(inner + 1);
      const float x = float(a[0] + t * (b[0] - a[0])), y = float(a[1] + t * (b[1] - a[1]));
      cb.push_back(ws.addCoreVertex(x, y, false));
      ct.push_back(ws.addCoreVertex(x, y, true));
    }
    WallArrises ins;
    std::vector<uint8_t> ins_corridor;
    auto push = [&](uint32_t bottom, uint32_t top, uint8_t first, uint8_t is_corridor) {
      ins.bottom.push_back(bottom);
      ins.top.push_back(top);
      ins.top_first.push_back(first);
      ins_corridor.push_back(is_corridor);
    };
    for (size_t m = 0; m < inner; ++m) push(cb[m], ct[m], 1, 1);
    const size_t n = w.bottom.size();
    for (size_t r = 0; r < n; ++r) {
      const size_t k = (best_j + r) % n;
      push(w.bottom[k], w.top[k], w.top_first[k], 0);
    }
    push(w.bottom[best_j], w.top[best_j], 0, 0);
    for (size_t m = inner; m-- > 0;) push(cb[m], ct[m], 0, 1);
    push(joined.bottom[best_i], joined.top[best_i], joined.top_first[best_i], 0);
    joined.top_first[best_i] = 1;
    const auto at = std::ptrdiff_t(best_i + 1);
    joined.bottom.insert(joined.bottom.begin() + at, ins.bottom.begin(), ins.bottom.end());
    joined.top.insert(joined.top.begin() + at, ins.top.begin(), ins.top.end());
    joined.top_first.insert(joined.top_first.begin() + at, ins.top_first.begin(),
                            ins.top_first.end());
    corridor.insert(corridor.begin() + at, ins_corridor.begin(), ins_corridor.end());
    all_tets.insert(all_tets.end(), piece_tets[p].begin(), piece_tets[p].end());
    cells_used += kept[p].cells->size();
    notches_used += piece_notches[p];
    attached[p] = 1;
    ++joined_pieces;
  }
  if (joined_pieces < 2) return false;
  if (!fillRing(ws, band, joined.bottom, joined.top, joined.top_first, true, ring, why))
    return false;
  tets->assign(all_tets.begin(), all_tets.end());
  part->core_cells = cells_used;
  part->core_tets = 6 * cells_used + 3 * notches_used;
  part->wall_notches = notches_used;
  part->bridged_pieces = joined_pieces - 1;
  return true;
}

// ---- validation ----------------------------------------------------------------------------

// A triangle by its sorted vertices and whether its orientation is that of the sorted order.
struct OrientedFace {
  std::array<uint32_t, 3> key;  // sorted
  bool odd;                     // runs (smallest, largest, middle)
  bool operator<(const OrientedFace& o) const {
    return key != o.key ? key < o.key : odd < o.odd;
  }
};
OrientedFace orientedFace(uint32_t a, uint32_t b, uint32_t c) {
  // Rotate the smallest first (a rotation keeps the orientation); then the order of the other
  // two is the orientation.
  if (b < a && b < c) {
    const uint32_t t = a;
    a = b;
    b = c;
    c = t;
  } else if (c < a && c < b) {
    const uint32_t t = c;
    c = b;
    b = a;
    a = t;
  }
  OrientedFace f;
  f.odd = b > c;
  f.key = {a, std::min(b, c), std::max(b, c)};
  return f;
}

// Checks the new tets of one component (see the file comment); empty when valid.
std::string validateComponent(const Workspace& ws, const std::vector<uint32_t>& tets,
                              const std::vector<LateralTriangle>& lateral) {
  std::vector<OrientedFace> faces;
  faces.reserve(tets.size());
  for (size_t t = 0; 4 * t < tets.size(); ++t) {
    const uint32_t a = tets[4 * t], b = tets[4 * t + 1], c = tets[4 * t + 2], d = tets[4 * t + 3];
    if (orient3d(ws.at(a), ws.at(b), ws.at(c), ws.at(d)) <= 0) return "inverted tet in ring fill";
    faces.push_back(orientedFace(b, c, d));
    faces.push_back(orientedFace(a, d, c));
    faces.push_back(orientedFace(a, b, d));
    faces.push_back(orientedFace(a, c, b));
  }
  std::sort(faces.begin(), faces.end());
  std::vector<OrientedFace> sides;
  sides.reserve(lateral.size());
  for (const LateralTriangle& t : lateral) sides.push_back(orientedFace(t.v[0], t.v[1], t.v[2]));
  std::sort(sides.begin(), sides.end());
  std::vector<uint8_t> side_used(sides.size(), 0);
  for (size_t k = 0; k < faces.size();) {
    size_t e = k + 1;
    while (e < faces.size() && faces[e].key == faces[k].key) ++e;
    if (e - k > 2) return "face shared by three tets in ring fill";
    if (e - k == 2) {
      if (faces[k].odd == faces[k + 1].odd) return "overlapping tets in ring fill";
    } else {
      const std::array<uint32_t, 3>& v = faces[k].key;
      if (ws.top[v[0]] == ws.top[v[1]] && ws.top[v[0]] == ws.top[v[2]]) {
        k = e;
        continue;  // on one of the planes
      }
      const auto it = std::lower_bound(sides.begin(), sides.end(), faces[k]);
      if (it == sides.end() || it->key != faces[k].key || it->odd != faces[k].odd) {
        return "ring fill leaves a gap";
      }
      side_used[size_t(it - sides.begin())] += 1;
    }
    k = e;
  }
  for (uint8_t used : side_used) {
    if (used != 1) return "ring fill leaves a gap";
  }
  return std::string();
}

void countFallback(HoleFillingStats& stats, const std::string& reason) {
  for (auto& entry : stats.fallbacks) {
    if (entry.first == reason) {
      ++entry.second;
      return;
    }
  }
  stats.fallbacks.push_back({reason, 1});
}

}  // namespace

StatusOr<std::vector<LateralBand>> lateralBands(const SlabMesh& slab) {
  TETLOD_RETURN_IF_ERROR(checkIndices(slab));
  const std::vector<BoundaryFace> boundary = extractBoundary(toTetMesh(slab));
  std::vector<BandInfo> infos = buildBands(slab, boundary);
  std::vector<LateralBand> bands;
  for (size_t b = 0; b < infos.size(); ++b) {
    if (!infos[b].problem.empty()) {
      return Status(StatusCode::kUnreachable,
                    "lateral band " + std::to_string(b) + " (at tet " +
                        std::to_string(infos[b].tets[0]) + "): " + infos[b].problem);
    }
    bands.push_back(std::move(infos[b].band));
  }
  return bands;
}

std::vector<TriangleSetUnit> triangleSetUnitsFrom(const LateralBand& band, size_t start,
                                                  std::vector<size_t>* rest) {
  const size_t n = band.triangles.size();
  std::vector<TriangleSetUnit> units;
  if (rest != nullptr) rest->clear();
  if (n == 0) return units;
  assert(start < n);
  size_t pos = 0;
  while (pos < n) {
    const bool t0 = band.triangles[(start + pos) % n].t0;
    size_t c = pos;
    while (c < n && band.triangles[(start + c) % n].t0 == t0) ++c;
    if (c >= n) break;  // no closing triangle before the start: the rest
    units.push_back({(start + pos) % n, c - pos + 1, t0});
    pos = c + 1;
  }
  if (rest != nullptr) {
    for (size_t k = pos; k < n; ++k) rest->push_back((start + k) % n);
  }
  return units;
}

std::vector<TriangleSetUnit> triangleSetUnits(const LateralBand& band, std::vector<size_t>* rest) {
  const size_t n = band.triangles.size();
  for (size_t i = 0; i < n; ++i) {
    if (band.triangles[i].t0 && !band.triangles[(i + n - 1) % n].t0) {
      return triangleSetUnitsFrom(band, i, rest);
    }
  }
  if (rest != nullptr) {
    rest->resize(n);
    std::iota(rest->begin(), rest->end(), size_t(0));
  }
  return {};
}

double pointUnitDistance(const SlabMesh& slab, const LateralBand& band,
                         const TriangleSetUnit& unit, const double m[3]) {
  const size_t n = band.triangles.size();
  double best = 0;
  for (size_t c = 0; c < unit.count && n > 0; ++c) {
    const LateralTriangle& t = band.triangles[(unit.first + c) % n];
    const std::array<double, 3> a = point(slab, t.v[0]), b = point(slab, t.v[1]),
                                c3 = point(slab, t.v[2]);
    const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const double w[3] = {c3[0] - a[0], c3[1] - a[1], c3[2] - a[2]};
    double nrm[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2],
                     u[0] * w[1] - u[1] * w[0]};
    const double len = std::sqrt(nrm[0] * nrm[0] + nrm[1] * nrm[1] + nrm[2] * nrm[2]);
    if (!(len > 0)) continue;
    for (double& x : nrm) x /= len;  // a^2 + b^2 + c^2 = 1
    const double d = -(nrm[0] * a[0] + nrm[1] * a[1] + nrm[2] * a[2]);
    const double dist = nrm[0] * m[0] + nrm[1] * m[1] + nrm[2] * m[2] + d;  // p^T v
    best = std::max(best, dist * dist);
  }
  return best;
}

double arrisUnitDistance(const SlabMesh& slab, const LateralBand& band,
                         const TriangleSetUnit& unit, const double m0[3], const double m1[3]) {
  return std::max(pointUnitDistance(slab, band, unit, m0), pointUnitDistance(slab, band, unit, m1));
}

StatusOr<SlabMesh> fillSlab(const SlabMesh& slab, const CoreGrid& grid,
                            const HoleFillingOptions& options, HoleFillingStats* stats) {
  TETLOD_RETURN_IF_ERROR(checkIndices(slab));
  if (slab.tetCount() == 0) return Status(StatusCode::kInvalidArgument, "slab without tets");
  if (!(options.core_clearance >= 0) || !std::isfinite(options.core_clearance)) {
    return Status(StatusCode::kInvalidArgument, "core_clearance must be finite and >= 0");
  }
  for (size_t t = 0; t < slab.tetCount(); ++t) {
    int tops = 0;
    for (size_t v = 0; v < 4; ++v) tops += onTop(slab, slab.tets[4 * t + v]) ? 1 : 0;
    if (tops == 0 || tops == 4) {
      return Status(StatusCode::kInvalidArgument,
                    "slab tet " + std::to_string(t) + " lies on one plane");
    }
  }
  const TetMesh mesh = toTetMesh(slab);
  {
    // The checker wants every vertex used; check a compacted copy when some are not.
    std::vector<uint32_t> remap(slab.vertexCount(), kNone);
    for (uint32_t v : slab.tets) remap[v] = 0;
    TetMesh compact;
    uint32_t next = 0;
    for (size_t v = 0; v < remap.size(); ++v) {
      if (remap[v] == kNone) continue;
      remap[v] = next++;
      compact.positions.insert(compact.positions.end(), &slab.positions[3 * v],
                               &slab.positions[3 * v] + 3);
    }
    for (uint32_t v : slab.tets) compact.tets.push_back(remap[v]);
    // The combinatorial and orientation checks: the filling reads the slab's faces, contours
    // and tet signs, not whether its boundary meets itself elsewhere (the whole level's check
    // tests that).
    CheckOptions check;
    check.quality = false;
    check.self_intersections = false;
    const MeshReport report = checkTetMesh(compact, check);
    if (!report.valid()) {
      return Status(StatusCode::kInvalidArgument,
                    "slab is not a valid tet mesh: " + report.problems().front());
    }
  }
  auto analysed = analyzeLayeredModel(mesh);
  if (!analysed.isOk()) return analysed.status().withContext("slab");
  LayeredModel model = std::move(analysed).value();
  if (model.layerCount() != 1) {
    return Status(StatusCode::kInvalidArgument,
                  "slab spans " + std::to_string(model.layerCount()) + " layers, expected 1");
  }
  // Border tets: those with a lateral face (caps are no boundary the core must avoid).
  model.border_tets = 0;
  for (size_t t = 0; t < slab.tetCount(); ++t) {
    for (int f = 0; f < 4; ++f) {
      if (!(model.border_faces[t] >> f & 1)) continue;
      int tops = 0;
      for (int v = 0; v < 4; ++v) {
        if (v != f) tops += onTop(slab, slab.tets[4 * t + size_t(v)]) ? 1 : 0;
      }
      if (tops == 0 || tops == 3) model.border_faces[t] = uint8_t(model.border_faces[t] & ~(1u << f));
    }
    if (model.border_faces[t] != 0) ++model.border_tets;
  }
  model.border_tets_per_layer.assign(1, model.border_tets);
  LayerSlab layer_slab;
  layer_slab.first_layer = 0;
  layer_slab.layer_count = 1;
  layer_slab.input_tets = slab.tetCount();
  auto classified = classifyCoreCells(mesh, model, grid, layer_slab, options.core);
  if (!classified.isOk()) return classified.status().withContext("slab core");
  std::vector<uint8_t> kept = std::move(classified->kept);

  HoleFillingStats local;
  Workspace ws(slab);
  size_t component_count = 0;
  const std::vector<uint32_t> component = tetComponents(slab, &component_count);
  std::vector<BandInfo> bands = buildBands(slab, model.boundary);
  std::vector<std::vector<size_t>> bands_of(component_count);
  std::vector<std::string> problem_of(component_count);
  for (size_t b = 0; b < bands.size(); ++b) {
    const uint32_t c = component[bands[b].tets[0]];
    bands_of[c].push_back(b);
    for (uint32_t t : bands[b].tets) {
      if (component[t] != c && bands[b].problem.empty()) bands[b].problem = "band across components";
    }
    if (!bands[b].problem.empty() && problem_of[c].empty()) problem_of[c] = bands[b].problem;
  }

  const double zlo = double(slab.z_bottom), zhi = double(slab.z_top);
  // Calls found(cell, tet) for the cells passing wanted(cell) whose centre (at mid height) lies
  // in a tet (exact), once per cell: the first tet in index order.
  auto forCentresInTets = [&](const std::function<bool(uint32_t)>& wanted,
                              const std::function<void(uint32_t, size_t)>& found) {
    double p[4][3];
    for (size_t t = 0; t < slab.tetCount(); ++t) {
      double lo[2] = {std::numeric_limits<double>::infinity(),
                      std::numeric_limits<double>::infinity()};
      double hi[2] = {-lo[0], -lo[1]};
      for (int v = 0; v < 4; ++v) {
        const double* x = ws.at(slab.tets[4 * t + size_t(v)]);
        for (int k = 0; k < 3; ++k) p[v][k] = x[k];
        for (int k = 0; k < 2; ++k) {
          lo[k] = std::min(lo[k], x[k]);
          hi[k] = std::max(hi[k], x[k]);
        }
      }
      size_t i0, i1, j0, j1;
      if (!cellRange(grid.xs, lo[0], hi[0], i0, i1) || !cellRange(grid.ys, lo[1], hi[1], j0, j1)) {
        continue;
      }
      for (size_t j = j0; j <= j1; ++j) {
        for (size_t i = i0; i <= i1; ++i) {
          const uint32_t cell = uint32_t(grid.cellIndex(i, j));
          if (!wanted(cell)) continue;
          const double q[3] = {0.5 * (double(grid.xs[i]) + double(grid.xs[i + 1])),
                               0.5 * (double(grid.ys[j]) + double(grid.ys[j + 1])),
                               0.5 * (zlo + zhi)};
          if (pointInTet(q, p)) found(cell, t);
        }
      }
    }
  };
  if (options.cell_rule == CoreCellRule::kClearOfLateralSurface) {
    // Inside (centre in a tet) and, below, not meeting the lateral surface.
    std::fill(kept.begin(), kept.end(), 0);
    forCentresInTets([&](uint32_t cell) { return kept[cell] == 0; },
                     [&](uint32_t cell, size_t) { kept[cell] = 1; });
  }

  // Core cells: C, clear of the lateral surface, each assigned to the component holding it.
  std::vector<uint32_t> cells;
  for (size_t c = 0; c < kept.size(); ++c) {
    if (kept[c]) cells.push_back(uint32_t(c));
  }
  const double clearance = options.core_clearance * grid.h;
  if ((clearance > 0 || options.cell_rule == CoreCellRule::kClearOfLateralSurface) &&
      !cells.empty()) {
    for (const BandInfo& info : bands) {
      for (const LateralTriangle& t : info.band.triangles) {
        const double* p[3] = {ws.at(t.v[0]), ws.at(t.v[1]), ws.at(t.v[2])};
        double lo[2] = {p[0][0], p[0][1]}, hi[2] = {p[0][0], p[0][1]};
        for (int v = 1; v < 3; ++v) {
          for (int k = 0; k < 2; ++k) {
            lo[k] = std::min(lo[k], p[v][k]);
            hi[k] = std::max(hi[k], p[v][k]);
          }
        }
        size_t i0, i1, j0, j1;
        if (!cellRange(grid.xs, lo[0] - clearance, hi[0] + clearance, i0, i1) ||
            !cellRange(grid.ys, lo[1] - clearance, hi[1] + clearance, j0, j1)) {
          continue;
        }
        for (size_t j = j0; j <= j1; ++j) {
          for (size_t i = i0; i <= i1; ++i) {
            const size_t cell = grid.cellIndex(i, j);
            if (!kept[cell]) continue;
            const double blo[3] = {double(grid.xs[i]) - clearance, double(grid.ys[j]) - clearance,
                                   zlo};
            const double bhi[3] = {double(grid.xs[i + 1]) + clearance,
                                   double(grid.ys[j + 1]) + clearance, zhi};
            if (boxMeetsTriangle(blo, bhi, p[0], p[1], p[2])) {
              kept[cell] = 0;
              ++local.core_cells_cleared;
            }
          }
        }
      }
    }
    cells.erase(std::remove_if(cells.begin(), cells.end(), [&](uint32_t c) { return !kept[c]; }),
                cells.end());
  }
  local.core_cells_pinched += dropPinchingCells(grid, kept, cells);
  // Component of each kept cell: the tet holding its centre.
  std::vector<uint32_t> cell_component(cells.size(), kNone);
  forCentresInTets([&](uint32_t cell) {
    const auto it = std::lower_bound(cells.begin(), cells.end(), cell);
    return it != cells.end() && *it == cell && cell_component[size_t(it - cells.begin())] == kNone;
  }, [&](uint32_t cell, size_t t) {
    cell_component[size_t(std::lower_bound(cells.begin(), cells.end(), cell) - cells.begin())] =
        component[t];
  });
  // 4-connected pieces; per component only the largest (ties: the lowest first cell).
  std::vector<uint32_t> piece(cells.size(), kNone);
  std::vector<std::vector<uint32_t>> piece_cells;
  for (size_t start = 0; start < cells.size(); ++start) {
    if (piece[start] != kNone) continue;
    const uint32_t id = uint32_t(piece_cells.size());
    piece_cells.emplace_back();
    std::vector<size_t> stack{start};
    piece[start] = id;
    while (!stack.empty()) {
      const size_t at = stack.back();
      stack.pop_back();
      piece_cells[id].push_back(cells[at]);
      const size_t i = cells[at] % grid.nx, j = cells[at] / grid.nx;
      const int64_t di[4] = {-1, 1, 0, 0}, dj[4] = {0, 0, -1, 1};
      for (int k = 0; k < 4; ++k) {
        const int64_t ni = int64_t(i) + di[k], nj = int64_t(j) + dj[k];
        if (ni < 0 || nj < 0 || ni >= int64_t(grid.nx) || nj >= int64_t(grid.ny)) continue;
        const uint32_t cell = uint32_t(grid.cellIndex(size_t(ni), size_t(nj)));
        const auto it = std::lower_bound(cells.begin(), cells.end(), cell);
        if (it == cells.end() || *it != cell) continue;
        const size_t idx = size_t(it - cells.begin());
        if (piece[idx] != kNone) continue;
        piece[idx] = id;
        stack.push_back(idx);
      }
    }
    std::sort(piece_cells[id].begin(), piece_cells[id].end());
  }
  std::vector<uint32_t> core_piece(component_count, kNone);
  std::vector<size_t> pieces_in(component_count, 0);
  std::vector<std::vector<uint32_t>> pieces_of(component_count);
  for (size_t pc = 0; pc < piece_cells.size(); ++pc) {
    // Every cell of a piece lies in one component (neighbouring cells share a face inside it).
    uint32_t owner = kNone;
    bool mixed = false;
    for (uint32_t cell : piece_cells[pc]) {
      const uint32_t o = cell_component[size_t(
          std::lower_bound(cells.begin(), cells.end(), cell) - cells.begin())];
      if (owner == kNone) owner = o;
      if (o != owner || o == kNone) mixed = true;
    }
    if (mixed || owner == kNone) continue;  // cannot happen: C-boxes lie inside one component
    ++pieces_in[owner];
    pieces_of[owner].push_back(uint32_t(pc));
    const uint32_t best = core_piece[owner];
    if (best == kNone || piece_cells[pc].size() > piece_cells[best].size()) core_piece[owner] = uint32_t(pc);
  }

  // Fill each component.
  std::vector<std::vector<uint32_t>> new_tets(component_count);
  std::vector<uint8_t> filled(component_count, 0);
  const size_t px = grid.nx + 1;
  for (size_t c = 0; c < component_count; ++c) {
    ++local.components;
    std::string reason = problem_of[c];
    std::vector<size_t> outer, holes;
    for (size_t b : bands_of[c]) (bands[b].band.hole ? holes : outer).push_back(b);
    // The component's lateral triangles (clearance of wall notches and corridors, validation).
    std::vector<LateralTriangle> lateral;
    for (size_t b : bands_of[c]) {
      lateral.insert(lateral.end(), bands[b].band.triangles.begin(), bands[b].band.triangles.end());
    }
    if (reason.empty() && outer.size() != 1) {
      reason = outer.empty() ? "no outer lateral band" : "several outer bands in one component";
    }
    std::vector<uint32_t> tets;
    HoleFillingStats part;
    // Section 3.5: the core is one arris (or a path of arrises).
    auto fillDegenerate = [&]() {
      RingOutcome ring;
      bool path_used = false;
      if (!fillSingleArris(ws, bands[outer[0]].band, options.core.arris_samples, &ring,
                           &path_used, &reason)) {
        return;
      }
      part = HoleFillingStats();
      part.arris_paths = path_used ? 1 : 0;
      part.pentahedra = ring.quads;
      tets = std::move(ring.tets);
      part.degenerate_cores = 1;
      part.rings = 1;
      part.units = ring.units;
      part.exception_t1 = ring.rest_t1 ? 1 : 0;
      part.exception_t0 = ring.rest_t0 ? 1 : 0;
      part.ring_tets = tets.size() / 4;
      part.flips = ring.flips;
      part.split_advances = ring.splits;
      part.pockets = ring.pockets;
      part.pocket_tets = ring.pocket_tets;
      reason.clear();
    };
    bool ring_failed = false;  // a cell core whose ring the sweep could not fill
    if (reason.empty() && core_piece[c] == kNone) {
      if (!holes.empty()) {
        reason = "holes around a single arris";
      } else {
        fillDegenerate();
      }
    } else if (reason.empty()) {
      const std::vector<uint32_t>& piece_list = piece_cells[core_piece[c]];
      part.core_pieces_dropped = pieces_in[c] - 1;
      std::vector<WallLoop> loops = wallLoops(grid, piece_list);
      const PieceCore core(ws, grid, piece_list, tets);
      part.core_cells = piece_list.size();
      part.core_tets = 6 * piece_list.size();
      // Pairing of bands and wall loops.
      std::vector<size_t> outer_walls, hole_walls;
      for (size_t l = 0; l < loops.size(); ++l) (loops[l].hole ? hole_walls : outer_walls).push_back(l);
      std::vector<std::pair<size_t, size_t>> rings;  // (band, loop)
      if (outer_walls.size() != 1) reason = "several core walls in one ring";
      if (reason.empty()) rings.push_back({outer[0], outer_walls[0]});
      std::vector<size_t> bands_in_wall(loops.size(), 0);
      for (size_t b : holes) {
        if (!reason.empty()) break;
        const double* v = ws.at(bands[b].band.bottom_loop[0]);
        size_t found = 0, wall = 0;
        for (size_t l : hole_walls) {
          std::vector<double> poly;
          for (uint32_t g : loops[l].points) poly.insert(poly.end(), {double(grid.xs[g % px]), double(grid.ys[g / px])});
          if (windingNumber(poly, v) != 0) {
            ++found;
            wall = l;
          }
        }
        if (found == 0) {
          reason = "a hole of the slab between the core and the surface";
        } else {
          ++bands_in_wall[wall];
          rings.push_back({b, wall});
        }
      }
      for (size_t l : hole_walls) {
        if (!reason.empty()) break;
        if (bands_in_wall[l] == 0) reason = "a hole in the core where the slab is solid";
        if (bands_in_wall[l] > 1) reason = "several holes of the slab in one core hole";
      }
      for (const auto& ring_pair : rings) {
        if (!reason.empty()) break;
        WallArrises wall = wallArrises(core, loops[ring_pair.second]);
        std::vector<uint32_t>& bottom = wall.bottom;
        std::vector<uint32_t>& top = wall.top;
        std::vector<uint8_t>& top_first = wall.top_first;
        if (options.fill_wall_notches) {
          std::vector<std::array<double, 2>> obstacles;
          for (const WallLoop& other : loops) {
            for (uint32_t g : other.points) {
              obstacles.push_back({double(grid.xs[g % px]), double(grid.ys[g / px])});
            }
          }
          const size_t before = tets.size();
          part.wall_notches += fillWallNotches(ws, obstacles, lateral, bottom, top, top_first, tets);
          part.core_tets += (tets.size() - before) / 4;
        }
        RingOutcome ring;
        if (!fillRing(ws, bands[ring_pair.first].band, bottom, top, top_first, true, &ring, &reason)) {
          ring_failed = true;
          break;
        }
        tets.insert(tets.end(), ring.tets.begin(), ring.tets.end());
        addRing(part, ring);
      }
    }
    if (ring_failed && holes.empty() && pieces_in[c] > 1) {
      // A lobe of the component whose cells the largest piece's ring cannot reach: the pieces
      // joined by corridors into one wall.
      std::vector<uint32_t> order = pieces_of[c];
      std::stable_sort(order.begin(), order.end(), [&](uint32_t x, uint32_t y) {
        return piece_cells[x].size() > piece_cells[y].size();
      });
      std::vector<const std::vector<uint32_t>*> list;
      for (uint32_t pc : order) list.push_back(&piece_cells[pc]);
      std::vector<uint32_t> bridged;
      HoleFillingStats bridged_part;
      RingOutcome ring;
      std::string bridge_reason;
      if (fillBridgedRing(ws, grid, bands[outer[0]].band, list, options.fill_wall_notches, lateral,
                          &bridged, &bridged_part, &ring, &bridge_reason)) {
        bridged.insert(bridged.end(), ring.tets.begin(), ring.tets.end());
        addRing(bridged_part, ring);
        bridged_part.core_pieces_dropped = pieces_in[c] - 1 - bridged_part.bridged_pieces;
        bridged_part.bridged_cores = 1;
        tets = std::move(bridged);
        part = bridged_part;
        reason.clear();
        ring_failed = false;
      }
    }
    if (ring_failed && holes.empty()) {
      // The cells' ring cannot be swept (a lobe the core does not reach, a notch too deep for a
      // pocket): a degenerate core of arrises may still see the whole contour.
      const std::string cell_reason = reason;
      tets.clear();
      fillDegenerate();
      if (!reason.empty()) reason = cell_reason;
    }
    if (reason.empty()) {
      reason = validateComponent(ws, tets, lateral);
    }
    if (!reason.empty()) {
      countFallback(local, reason);
      // Vertices made for this component stay unused and are dropped below.
      continue;
    }
    filled[c] = 1;
    new_tets[c] = std::move(tets);
    ++local.components_filled;
    local.core_cells += part.core_cells;
    local.core_tets += part.core_tets;
    local.wall_notches += part.wall_notches;
    local.core_pieces_dropped += part.core_pieces_dropped;
    local.bridged_cores += part.bridged_cores;
    local.bridged_pieces += part.bridged_pieces;
    local.degenerate_cores += part.degenerate_cores;
    local.arris_paths += part.arris_paths;
    local.rings += part.rings;
    local.units += part.units;
    local.pentahedra += part.pentahedra;
    local.exception_t1 += part.exception_t1;
    local.exception_t0 += part.exception_t0;
    local.relaxed_rings += part.relaxed_rings;
    local.moved_start_rings += part.moved_start_rings;
    local.ring_tets += part.ring_tets;
    local.flips += part.flips;
    local.split_advances += part.split_advances;
    local.pockets += part.pockets;
    local.pocket_tets += part.pocket_tets;
  }

  // Assemble: components in order, S1's tets for the fallbacks; unused vertices dropped.
  std::vector<uint32_t> all;
  for (size_t c = 0; c < component_count; ++c) {
    if (filled[c]) {
      all.insert(all.end(), new_tets[c].begin(), new_tets[c].end());
    } else {
      for (size_t t = 0; t < slab.tetCount(); ++t) {
        if (component[t] == c) all.insert(all.end(), &slab.tets[4 * t], &slab.tets[4 * t] + 4);
      }
    }
  }
  SlabMesh out = emptyLike(slab);
  std::vector<uint32_t> remap(ws.top.size(), kNone);
  for (uint32_t v : all) remap[v] = 0;
  const size_t nv = slab.vertexCount();
  for (size_t v = 0; v < remap.size(); ++v) {
    if (remap[v] == kNone) continue;
    if (v < nv) {
      remap[v] = out.addVertex(slab.position(v), slab.vertex_plane[v], slab.input_vertex[v],
                               slab.vertex_flags[v]);
    } else {
      const float* p = &ws.core_positions[3 * (v - nv)];
      remap[v] = out.addVertex({p[0], p[1], p[2]},
                               uint32_t(ws.top[v] ? slab.top_plane : slab.bottom_plane),
                               kNoInputVertex, kSlabVertexCore);
    }
  }
  out.tets.reserve(all.size());
  for (uint32_t v : all) out.tets.push_back(remap[v]);

  if (stats != nullptr) {
    stats->components += local.components;
    stats->components_filled += local.components_filled;
    stats->core_cells += local.core_cells;
    stats->degenerate_cores += local.degenerate_cores;
    stats->arris_paths += local.arris_paths;
    stats->rings += local.rings;
    stats->units += local.units;
    stats->pentahedra += local.pentahedra;
    stats->exception_t1 += local.exception_t1;
    stats->exception_t0 += local.exception_t0;
    stats->core_tets += local.core_tets;
    stats->wall_notches += local.wall_notches;
    stats->ring_tets += local.ring_tets;
    stats->core_cells_cleared += local.core_cells_cleared;
    stats->core_cells_pinched += local.core_cells_pinched;
    stats->core_pieces_dropped += local.core_pieces_dropped;
    stats->bridged_cores += local.bridged_cores;
    stats->bridged_pieces += local.bridged_pieces;
    stats->relaxed_rings += local.relaxed_rings;
    stats->moved_start_rings += local.moved_start_rings;
    stats->flips += local.flips;
    stats->split_advances += local.split_advances;
    stats->pockets += local.pockets;
    stats->pocket_tets += local.pocket_tets;
    for (const auto& entry : local.fallbacks) {
      for (size_t k = 0; k < entry.second; ++k) countFallback(*stats, entry.first);
    }
  }
  return out;
}

}  // namespace tetlod::lod
