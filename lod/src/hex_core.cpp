// The hexahedral core (see hex_core.h): Hong, Yan, Shi 2000, section 3.3 (A/B/C hexahedra, each
// C-hexahedron split into 6 tets) and section 3.5 (no C-hexahedron: one arris).
//
// Why a C-box lies inside the model. Let U be the union of the slab's tets, V the whole model,
// B the closed column box [cell] x [z_lo, z_hi] and B' its part strictly between z_lo and z_hi,
// where no tet of another slab has interior points, so U and V agree there. The mesh is
// conforming, so the boundary of V is the union of its boundary faces, and a boundary face with
// a point strictly inside the slab's z range is a face of a slab tet, a border tet.
// Suppose B meets a slab tet T, meets no border tet, yet B is not inside U.
// (1) B' meets U: otherwise take x in B and T; points of B' near x are outside V, interior
//     points of T near x are in V, both strictly inside the slab's z range, so the segment
//     between them crosses the boundary of V arbitrarily close to x, on boundary faces of slab
//     border tets; there are finitely many, they are closed, so one of them contains x: a
//     border tet meets B.
// (2) B' is connected, meets U and (B not inside the closed U, so B' not inside U either) its
//     complement, so it holds a point of the boundary of V strictly inside the slab's z range,
//     i.e. a point of a border tet's boundary face: a border tet meets B.
// Both contradict, so B lies inside U. The exact test below decides "meets" for closed sets,
// so C is exact; the bounding-box test replaces "meets a border tet" by a superset and "meets a
// tet" by "the centre of B is in a tet", which is sufficient by the same argument.
//
// Manifold core. A union of grid cells (of one slab, or of all slabs stacked on the kept planes)
// has a 2-manifold boundary iff at every lattice vertex the occupied cells among the 8 around it
// and the empty ones are each connected through shared faces (or one of the two sets is empty):
// on the small sphere around the vertex the occupied octants then form a disk. Pinching cells
// are dropped until every vertex passes.
#include "tetlod/lod/hex_core.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>

#include "tetlod/lod/predicates.h"
#include "cube_split.h"

namespace tetlod::lod {

namespace {

using detail::formatNumber;
using detail::kCubeTets;

void tetPoints(const TetMesh& mesh, size_t t, double p[4][3]) {
  for (int v = 0; v < 4; ++v) {
    const size_t idx = mesh.tets[4 * t + size_t(v)];
    for (int k = 0; k < 3; ++k) p[v][k] = double(mesh.positions[3 * idx + size_t(k)]);
  }
}

// Closed point-in-tet with exact predicates; a flat tet contains nothing.
bool pointInTet(const double q[3], const double p[4][3]) {
  const int s = orient3d(p[0], p[1], p[2], p[3]);
  if (s == 0) return false;
  const int a = orient3d(q, p[1], p[2], p[3]);
  const int b = orient3d(p[0], q, p[2], p[3]);
  const int c = orient3d(p[0], p[1], q, p[3]);
  const int d = orient3d(p[0], p[1], p[2], q);
  return a * s >= 0 && b * s >= 0 && c * s >= 0 && d * s >= 0;
}

// The tets of each layer range [first, first + count), listed once by scanning the model.
std::vector<uint32_t> slabTets(const TetMesh& mesh, const LayeredModel& model, size_t first,
                               size_t count) {
  std::vector<uint32_t> tets;
  for (size_t t = 0; t < mesh.tetCount(); ++t) {
    const size_t layer = model.tetLayer(mesh, t);
    if (layer >= first && layer < first + count) tets.push_back(uint32_t(t));
  }
  return tets;
}

Status checkInputs(const TetMesh& mesh, const LayeredModel& model, const CoreGrid& grid) {
  const size_t tets = mesh.tetCount();
  if (model.input_tets == tets && tets > 0 && model.border_faces.empty())
    return Status(StatusCode::kInvalidArgument,
                  "the layered model has no border classification (analysed with "
                  "LayeredModelOptions::border off): the core cells need it");
  if (model.input_tets != tets || model.border_faces.size() != tets ||
      model.vertex_plane.size() != mesh.vertexCount() ||
      model.planes.size() != model.layerCount() + 1) {
    return Status(StatusCode::kInvalidArgument,
                  "the layered model does not match the mesh (" + std::to_string(tets) +
                      " tets, model of " + std::to_string(model.input_tets) +
                      "): analyse this mesh with analyzeLayeredModel");
  }
  if (grid.nx == 0 || grid.ny == 0 || grid.xs.size() != grid.nx + 1 ||
      grid.ys.size() != grid.ny + 1) {
    return Status(StatusCode::kInvalidArgument, "the core grid is empty: make it with makeCoreGrid");
  }
  return Status::ok();
}

Status checkSlab(const LayeredModel& model, const LayerSlab& slab) {
  if (slab.layer_count == 0 || slab.first_layer >= model.layerCount() ||
      slab.layer_count > model.layerCount() - slab.first_layer) {
    return Status(StatusCode::kInvalidArgument,
                  "slab of layers [" + std::to_string(slab.first_layer) + ", " +
                      std::to_string(slab.first_layer + slab.layer_count) +
                      ") is empty or outside the model's " + std::to_string(model.layerCount()) +
                      " layers");
  }
  return Status::ok();
}

// Cells [lo, hi] (inclusive) whose closed interval [c[i], c[i+1]] meets [a, b]; false if none.
bool cellRange(const std::vector<float>& c, double a, double b, size_t& lo, size_t& hi) {
  const size_t n = c.size() - 1;
  // First i with c[i + 1] >= a.
  const size_t first_ge = size_t(std::lower_bound(c.begin(), c.end(), a,
                                                  [](float x, double v) { return double(x) < v; }) -
                                 c.begin());
  // Last i with c[i] <= b.
  const size_t after_le = size_t(std::upper_bound(c.begin(), c.end(), b,
                                                  [](double v, float x) { return v < double(x); }) -
                                 c.begin());
  if (after_le == 0 || first_ge > n) return false;
  lo = first_ge == 0 ? 0 : first_ge - 1;
  hi = std::min(after_le - 1, n - 1);
  return lo <= hi;
}

// ---- classification ----------------------------------------------------------------------

void classifyInto(const TetMesh& mesh, const LayeredModel& model, const CoreGrid& grid,
                  const std::vector<uint32_t>& tets, const HexCoreOptions& options,
                  HexCore& core) {
  const size_t cells = grid.cellCount();
  core.slab_tets = tets.size();
  core.cells.assign(cells, CoreCell::kA);
  core.kept.assign(cells, 0);
  core.a_cells = core.b_cells = core.c_cells = core.dropped_cells = 0;
  double zlo = std::numeric_limits<double>::infinity(), zhi = -zlo;
  for (uint32_t t : tets) {
    for (int v = 0; v < 4; ++v) {
      const double z = double(mesh.positions[3 * size_t(mesh.tets[4 * size_t(t) + size_t(v)]) + 2]);
      zlo = std::min(zlo, z);
      zhi = std::max(zhi, z);
    }
  }
  if (tets.empty()) {
    zlo = double(core.z_bottom);
    zhi = double(core.z_top);
  }
  core.z_lo = zlo;
  core.z_hi = zhi;

  // touched: bit 0 = meets a tet (exact) or centre inside a tet (bounding box), bit 1 = border.
  std::vector<uint8_t> touched(cells, 0);
  double p[4][3];
  for (uint32_t t : tets) {
    tetPoints(mesh, t, p);
    double lo[2] = {p[0][0], p[0][1]}, hi[2] = {p[0][0], p[0][1]};
    for (int v = 1; v < 4; ++v) {
      for (int k = 0; k < 2; ++k) {
        lo[k] = std::min(lo[k], p[v][k]);
        hi[k] = std::max(hi[k], p[v][k]);
      }
    }
    size_t i0, i1, j0, j1;
    if (!cellRange(grid.xs, lo[0], hi[0], i0, i1) || !cellRange(grid.ys, lo[1], hi[1], j0, j1)) {
      continue;
    }
    const bool border = model.isBorder(t);
    for (size_t j = j0; j <= j1; ++j) {
      for (size_t i = i0; i <= i1; ++i) {
        uint8_t& state = touched[grid.cellIndex(i, j)];
        if (state & 2) continue;  // already B: nothing can change it
        const double blo[3] = {double(grid.xs[i]), double(grid.ys[j]), zlo};
        const double bhi[3] = {double(grid.xs[i + 1]), double(grid.ys[j + 1]), zhi};
        if (options.overlap == CoreOverlapTest::kExact) {
          if (!border && (state & 1)) continue;
          if (boxMeetsTet(blo, bhi, p)) state = uint8_t(state | 1 | (border ? 2 : 0));
        } else {
          if (border) {
            state |= 2;  // the closed bounding boxes meet (the cell range says so)
          } else if (!(state & 1)) {
            const double centre[3] = {0.5 * (blo[0] + bhi[0]), 0.5 * (blo[1] + bhi[1]),
                                      0.5 * (zlo + zhi)};
            if (pointInTet(centre, p)) state |= 1;
          }
        }
      }
    }
  }
  for (size_t c = 0; c < cells; ++c) {
    if (touched[c] & 2) {
      core.cells[c] = CoreCell::kB;
      ++core.b_cells;
    } else if (touched[c] & 1) {
      core.cells[c] = CoreCell::kC;
      core.kept[c] = 1;
      ++core.c_cells;
    } else {
      ++core.a_cells;
    }
  }
}

// ---- manifold resolution -----------------------------------------------------------------

// manifoldVertex[c]: the octant set c (bit dx + 2dy + 4dz) around a lattice vertex leaves the
// boundary a 2-manifold there: empty, full, or occupied and empty octants each face-connected.
struct ManifoldTable {
  bool ok[256];
  ManifoldTable() {
    for (int c = 0; c < 256; ++c) ok[c] = c == 0 || c == 255 || (connected(c) && connected(255 ^ c));
  }
  static bool connected(int set) {
    int first = 0;
    while (!(set >> first & 1)) ++first;
    int reached = 1 << first, frontier = reached;
    while (frontier) {
      int next = 0;
      for (int o = 0; o < 8; ++o) {
        if (!(frontier >> o & 1)) continue;
        for (int axis = 0; axis < 3; ++axis) {
          const int n = o ^ (1 << axis);
          if ((set >> n & 1) && !(reached >> n & 1)) next |= 1 << n;
        }
      }
      reached |= next;
      frontier = next;
    }
    return reached == set;
  }
};

const ManifoldTable& manifoldTable() {
  static const ManifoldTable table;
  return table;
}

// Drops kept cells of the stacked slabs `kept[s]` (s = 0 .. S-1 bottom-up) until every lattice
// vertex is manifold; returns the cells dropped per slab.
std::vector<size_t> dropPinchingCells(const CoreGrid& grid, std::vector<std::vector<uint8_t>*>& kept) {
  const ManifoldTable& table = manifoldTable();
  const int64_t nx = int64_t(grid.nx), ny = int64_t(grid.ny), ns = int64_t(kept.size());
  std::vector<size_t> dropped(kept.size(), 0);
  auto at = [&](int64_t i, int64_t j, int64_t s) -> bool {
    if (i < 0 || j < 0 || s < 0 || i >= nx || j >= ny || s >= ns) return false;
    return (*kept[size_t(s)])[size_t(j * nx + i)] != 0;
  };
  auto config = [&](int64_t i, int64_t j, int64_t s) {
    int c = 0;
    for (int o = 0; o < 8; ++o) {
      if (at(i - 1 + (o & 1), j - 1 + (o >> 1 & 1), s - 1 + (o >> 2 & 1))) c |= 1 << o;
    }
    return c;
  };
  auto neighbours = [&](int64_t i, int64_t j, int64_t s) {
    return int(at(i - 1, j, s)) + int(at(i + 1, j, s)) + int(at(i, j - 1, s)) +
           int(at(i, j + 1, s)) + int(at(i, j, s - 1)) + int(at(i, j, s + 1));
  };
  bool changed = true;
  while (changed) {
    changed = false;
    for (int64_t s = 0; s <= ns; ++s) {
      for (int64_t j = 0; j <= ny; ++j) {
        for (int64_t i = 0; i <= nx; ++i) {
          int c = config(i, j, s);
          while (!table.ok[c]) {
            // Drop the occupied octant with the fewest kept face neighbours; ties: the higher
            // (slab, cell) index, i.e. the higher octant number.
            int best = -1, best_n = 7;
            for (int o = 0; o < 8; ++o) {
              if (!(c >> o & 1)) continue;
              const int n = neighbours(i - 1 + (o & 1), j - 1 + (o >> 1 & 1), s - 1 + (o >> 2 & 1));
              if (n <= best_n) {
                best_n = n;
                best = o;
              }
            }
            const int64_t ci = i - 1 + (best & 1), cj = j - 1 + (best >> 1 & 1),
                          cs = s - 1 + (best >> 2 & 1);
            (*kept[size_t(cs)])[size_t(cj * nx + ci)] = 0;
            ++dropped[size_t(cs)];
            changed = true;
            c = config(i, j, s);
          }
        }
      }
    }
  }
  return dropped;
}

// ---- core assembly -----------------------------------------------------------------------

void assembleCore(const CoreGrid& grid, HexCore& core) {
  const size_t nx = grid.nx, ny = grid.ny, px = nx + 1;
  core.points.clear();
  core.mesh = TetMesh();
  core.loops.clear();
  std::vector<uint8_t> used(grid.pointCount(), 0);
  size_t kept_cells = 0;
  for (size_t j = 0; j < ny; ++j) {
    for (size_t i = 0; i < nx; ++i) {
      if (!core.kept[grid.cellIndex(i, j)]) continue;
      ++kept_cells;
      used[grid.pointIndex(i, j)] = used[grid.pointIndex(i + 1, j)] = 1;
      used[grid.pointIndex(i, j + 1)] = used[grid.pointIndex(i + 1, j + 1)] = 1;
    }
  }
  if (kept_cells == 0) return;
  std::vector<uint32_t> core_point(grid.pointCount(), std::numeric_limits<uint32_t>::max());
  for (size_t g = 0; g < used.size(); ++g) {
    if (!used[g]) continue;
    core_point[g] = uint32_t(core.points.size());
    core.points.push_back(uint32_t(g));
  }
  core.mesh.positions.reserve(6 * core.points.size());
  for (uint32_t g : core.points) {
    const float x = grid.xs[g % px], y = grid.ys[g / px];
    const float bottom[3] = {x, y, core.z_bottom}, top[3] = {x, y, core.z_top};
    core.mesh.positions.insert(core.mesh.positions.end(), bottom, bottom + 3);
    core.mesh.positions.insert(core.mesh.positions.end(), top, top + 3);
  }
  core.mesh.tets.reserve(24 * kept_cells);
  for (size_t j = 0; j < ny; ++j) {
    for (size_t i = 0; i < nx; ++i) {
      if (!core.kept[grid.cellIndex(i, j)]) continue;
      const uint32_t k[4] = {core_point[grid.pointIndex(i, j)], core_point[grid.pointIndex(i + 1, j)],
                             core_point[grid.pointIndex(i, j + 1)],
                             core_point[grid.pointIndex(i + 1, j + 1)]};
      uint32_t corner[8];
      for (int c = 0; c < 8; ++c) corner[c] = 2 * k[c & 3] + uint32_t(c >> 2);
      for (int t = 0; t < 6; ++t) {
        for (int v = 0; v < 4; ++v) core.mesh.tets.push_back(corner[kCubeTets[t][v]]);
      }
    }
  }

  // Wall edges, directed with the core on the left; with no pinch every wall point has exactly
  // one outgoing edge.
  auto keptAt = [&](int64_t i, int64_t j) {
    return i >= 0 && j >= 0 && i < int64_t(nx) && j < int64_t(ny) &&
           core.kept[grid.cellIndex(size_t(i), size_t(j))] != 0;
  };
  const uint32_t kNone = std::numeric_limits<uint32_t>::max();
  std::vector<uint32_t> next(grid.pointCount(), kNone);
  auto addEdge = [&](size_t from, size_t to) {
    assert(next[from] == kNone && "pinch left in the core");
    next[from] = uint32_t(to);
  };
  for (size_t j = 0; j < ny; ++j) {
    for (size_t i = 0; i < nx; ++i) {
      if (!core.kept[grid.cellIndex(i, j)]) continue;
      const int64_t si = int64_t(i), sj = int64_t(j);
      if (!keptAt(si, sj - 1)) addEdge(grid.pointIndex(i, j), grid.pointIndex(i + 1, j));
      if (!keptAt(si + 1, sj)) addEdge(grid.pointIndex(i + 1, j), grid.pointIndex(i + 1, j + 1));
      if (!keptAt(si, sj + 1)) addEdge(grid.pointIndex(i + 1, j + 1), grid.pointIndex(i, j + 1));
      if (!keptAt(si - 1, sj)) addEdge(grid.pointIndex(i, j + 1), grid.pointIndex(i, j));
    }
  }
  for (size_t g = 0; g < next.size(); ++g) {
    if (next[g] == kNone) continue;
    CoreLoop loop;
    double twice_area = 0;
    size_t at = g;
    while (next[at] != kNone) {
      const size_t to = next[at];
      next[at] = kNone;
      loop.points.push_back(core_point[at]);
      twice_area += double(grid.xs[at % px]) * double(grid.ys[to / px]) -
                    double(grid.xs[to % px]) * double(grid.ys[at / px]);
      at = to;
    }
    assert(at == g && "open core wall");
    loop.area = 0.5 * twice_area;
    loop.hole = loop.area < 0;
    core.loops.push_back(std::move(loop));
  }
}

// 2D distance from q to the triangle a, b, c (0 inside; a flat triangle is its edges).
double distanceToTriangle(const double q[2], const double a[2], const double b[2],
                          const double c[2]) {
  const double* v[3] = {a, b, c};
  const double o1 = orient2d(a, b, q), o2 = orient2d(b, c, q), o3 = orient2d(c, a, q);
  const int s = orient2d(a, b, c);
  if (s != 0 && o1 * s >= 0 && o2 * s >= 0 && o3 * s >= 0) return 0;
  double best = std::numeric_limits<double>::infinity();
  for (int e = 0; e < 3; ++e) {
    const double* p = v[e];
    const double* r = v[(e + 1) % 3];
    const double dx = r[0] - p[0], dy = r[1] - p[1];
    const double len2 = dx * dx + dy * dy;
    double t = len2 > 0 ? ((q[0] - p[0]) * dx + (q[1] - p[1]) * dy) / len2 : 0;
    t = std::min(1.0, std::max(0.0, t));
    const double ex = p[0] + t * dx - q[0], ey = p[1] + t * dy - q[1];
    best = std::min(best, std::sqrt(ex * ex + ey * ey));
  }
  return best;
}

void chooseArris(const TetMesh& mesh, const LayeredModel& model, const std::vector<uint32_t>& tets,
                 const HexCoreOptions& options, HexCore& core) {
  core.degenerate = true;
  core.arris_clearance = 0;
  const size_t n = size_t(std::min(256, std::max(1, options.arris_samples)));
  double lo[2] = {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
  double hi[2] = {-lo[0], -lo[1]};
  double p[4][3];
  for (uint32_t t : tets) {
    tetPoints(mesh, t, p);
    for (int v = 0; v < 4; ++v) {
      for (int k = 0; k < 2; ++k) {
        lo[k] = std::min(lo[k], p[v][k]);
        hi[k] = std::max(hi[k], p[v][k]);
      }
    }
  }
  const double step[2] = {(hi[0] - lo[0]) / double(n), (hi[1] - lo[1]) / double(n)};
  std::vector<std::array<float, 2>> candidate(n * n);
  for (size_t b = 0; b < n; ++b) {
    for (size_t a = 0; a < n; ++a) {
      candidate[b * n + a] = {float(lo[0] + (double(a) + 0.5) * step[0]),
                              float(lo[1] + (double(b) + 0.5) * step[1])};
    }
  }
  // Midpoint of each candidate's segment inside a slab tet: only the tets whose xy bounding box
  // holds the candidate are tested.
  const double zmid = 0.5 * (double(core.z_bottom) + double(core.z_top));
  std::vector<uint8_t> inside(n * n, 0);
  auto sampleRange = [&](double a, double b, int axis, size_t& first, size_t& last) {
    if (!(step[axis] > 0)) {
      first = 0;
      last = n - 1;
      return true;
    }
    const double f = std::ceil((a - lo[axis]) / step[axis] - 0.5);
    const double l = std::floor((b - lo[axis]) / step[axis] - 0.5);
    if (l < 0 || f > double(n - 1) || f > l) return false;
    first = size_t(std::max(0.0, f));
    last = size_t(std::min(double(n - 1), l));
    return true;
  };
  for (uint32_t t : tets) {
    tetPoints(mesh, t, p);
    double tlo[2] = {p[0][0], p[0][1]}, thi[2] = {p[0][0], p[0][1]};
    for (int v = 1; v < 4; ++v) {
      for (int k = 0; k < 2; ++k) {
        tlo[k] = std::min(tlo[k], p[v][k]);
        thi[k] = std::max(thi[k], p[v][k]);
      }
    }
    size_t a0, a1, b0, b1;
    // Widen by one sample: the float candidate may round just outside the bounding box.
    if (!sampleRange(tlo[0], thi[0], 0, a0, a1) || !sampleRange(tlo[1], thi[1], 1, b0, b1)) {
      continue;
    }
    a0 = a0 > 0 ? a0 - 1 : 0;
    b0 = b0 > 0 ? b0 - 1 : 0;
    a1 = std::min(n - 1, a1 + 1);
    b1 = std::min(n - 1, b1 + 1);
    for (size_t b = b0; b <= b1; ++b) {
      for (size_t a = a0; a <= a1; ++a) {
        uint8_t& in = inside[b * n + a];
        if (in) continue;
        const double q[3] = {double(candidate[b * n + a][0]), double(candidate[b * n + a][1]),
                             zmid};
        if (pointInTet(q, p)) in = 1;
      }
    }
  }
  // Boundary faces of the slab that are not caps on its bottom or top plane.
  std::vector<std::array<double, 6>> faces;
  for (const BoundaryFace& f : model.boundary) {
    const size_t layer = model.tetLayer(mesh, f.tet);
    if (layer < core.first_layer || layer >= core.first_layer + core.layer_count) continue;
    const uint32_t pl0 = model.vertex_plane[f.v[0]];
    if (pl0 == model.vertex_plane[f.v[1]] && pl0 == model.vertex_plane[f.v[2]] &&
        (pl0 == core.bottom_plane || pl0 == core.top_plane)) {
      continue;
    }
    std::array<double, 6> xy;
    for (int v = 0; v < 3; ++v) {
      xy[size_t(2 * v)] = double(mesh.positions[3 * size_t(f.v[size_t(v)])]);
      xy[size_t(2 * v + 1)] = double(mesh.positions[3 * size_t(f.v[size_t(v)]) + 1]);
    }
    faces.push_back(xy);
  }
  double best = 0;
  size_t best_at = candidate.size();
  for (size_t c = 0; c < candidate.size(); ++c) {
    if (!inside[c]) continue;
    const double q[2] = {double(candidate[c][0]), double(candidate[c][1])};
    double clearance = std::numeric_limits<double>::infinity();
    for (const std::array<double, 6>& f : faces) {
      clearance = std::min(clearance, distanceToTriangle(q, &f[0], &f[2], &f[4]));
      if (clearance <= best) break;  // cannot win any more
    }
    if (clearance > best) {
      best = clearance;
      best_at = c;
    }
  }
  if (best_at < candidate.size()) {  // infinite clearance: a slab without lateral boundary
    core.arris_point = candidate[best_at];
    core.arris_clearance = best;
    return;
  }
  // Fallback: the xy centroid of the largest slab tet.
  double best_volume = -1;
  for (uint32_t t : tets) {
    tetPoints(mesh, t, p);
    double e[3][3];
    for (int v = 0; v < 3; ++v) {
      for (int k = 0; k < 3; ++k) e[v][k] = p[v + 1][k] - p[0][k];
    }
    const double volume = std::fabs(e[0][0] * (e[1][1] * e[2][2] - e[1][2] * e[2][1]) -
                                    e[0][1] * (e[1][0] * e[2][2] - e[1][2] * e[2][0]) +
                                    e[0][2] * (e[1][0] * e[2][1] - e[1][1] * e[2][0]));
    if (volume > best_volume) {
      best_volume = volume;
      core.arris_point = {float(0.25 * (p[0][0] + p[1][0] + p[2][0] + p[3][0])),
                          float(0.25 * (p[0][1] + p[1][1] + p[2][1] + p[3][1]))};
    }
  }
}

HexCore startCore(const LayeredModel& model, const LayerSlab& slab) {
  HexCore core;
  core.first_layer = slab.first_layer;
  core.layer_count = slab.layer_count;
  core.bottom_plane = slab.first_layer;
  core.top_plane = slab.first_layer + slab.layer_count;
  core.z_bottom = float(model.planes[core.bottom_plane]);
  core.z_top = float(model.planes[core.top_plane]);
  return core;
}

// Loops, tets and the degenerate arris once `kept` is final.
void finishCore(const TetMesh& mesh, const LayeredModel& model, const CoreGrid& grid,
                const std::vector<uint32_t>& tets, const HexCoreOptions& options, HexCore& core) {
  assembleCore(grid, core);
  core.degenerate = false;
  if (core.keptCells() == 0 && !tets.empty()) chooseArris(mesh, model, tets, options, core);
}

}  // namespace

StatusOr<CoreGrid> makeCoreGrid(const std::array<double, 2>& bbox_min,
                                const std::array<double, 2>& bbox_max, double h) {
  if (!(h > 0) || !std::isfinite(h)) {
    return Status(StatusCode::kInvalidArgument,
                  "core grid spacing h = " + formatNumber(h) + ", expected positive and finite");
  }
  for (int k = 0; k < 2; ++k) {
    if (!std::isfinite(bbox_min[size_t(k)]) || !std::isfinite(bbox_max[size_t(k)]) ||
        bbox_max[size_t(k)] < bbox_min[size_t(k)]) {
      return Status(StatusCode::kInvalidArgument,
                    std::string("core grid box ") + "xy"[k] + " range [" +
                        formatNumber(bbox_min[size_t(k)]) + ", " +
                        formatNumber(bbox_max[size_t(k)]) + "] is not a finite interval");
    }
  }
  CoreGrid grid;
  grid.x0 = bbox_min[0];
  grid.y0 = bbox_min[1];
  grid.h = h;
  size_t counts[2];
  for (int k = 0; k < 2; ++k) {
    const double cells = std::ceil((bbox_max[size_t(k)] - bbox_min[size_t(k)]) / h);
    if (!(cells <= double(kMaxCoreGridCells))) {
      return Status(StatusCode::kInvalidArgument,
                    "core grid spacing h = " + formatNumber(h) + " gives more than " +
                        std::to_string(kMaxCoreGridCells) + " cells");
    }
    counts[k] = std::max<size_t>(1, size_t(cells));
  }
  for (int k = 0; k < 2; ++k) {
    std::vector<float>& c = k == 0 ? grid.xs : grid.ys;
    const double origin = bbox_min[size_t(k)];
    // One more cell when rounding to float left the last grid line short of the box.
    while (true) {
      if (counts[0] > kMaxCoreGridCells / counts[1]) {
        return Status(StatusCode::kInvalidArgument,
                      "core grid spacing h = " + formatNumber(h) + " gives " +
                          std::to_string(counts[0]) + " x " + std::to_string(counts[1]) +
                          " cells, more than " + std::to_string(kMaxCoreGridCells));
      }
      c.resize(counts[k] + 1);
      for (size_t i = 0; i <= counts[k]; ++i) c[i] = float(origin + double(i) * h);
      if (double(c.back()) >= bbox_max[size_t(k)]) break;
      ++counts[k];
    }
    for (size_t i = 0; i < counts[k]; ++i) {
      if (!(c[i] < c[i + 1])) {
        return Status(StatusCode::kInvalidArgument,
                      "core grid spacing h = " + formatNumber(h) + " is too small for float " +
                          "coordinates near " + formatNumber(double(c[i])));
      }
    }
  }
  grid.nx = counts[0];
  grid.ny = counts[1];
  return grid;
}

StatusOr<CoreGrid> makeCoreGrid(const TetMesh& mesh, double h) {
  if (mesh.vertexCount() == 0) {
    return Status(StatusCode::kInvalidArgument, "core grid of a mesh without vertices");
  }
  std::array<double, 2> lo{std::numeric_limits<double>::infinity(),
                           std::numeric_limits<double>::infinity()};
  std::array<double, 2> hi{-lo[0], -lo[1]};
  for (size_t v = 0; v < mesh.vertexCount(); ++v) {
    for (size_t k = 0; k < 2; ++k) {
      const double x = double(mesh.positions[3 * v + k]);
      if (!std::isfinite(x)) {
        return Status(StatusCode::kInvalidArgument,
                      "core grid: vertex " + std::to_string(v) + " has a non-finite coordinate");
      }
      lo[k] = std::min(lo[k], x);
      hi[k] = std::max(hi[k], x);
    }
  }
  return makeCoreGrid(lo, hi, h);
}

bool boxMeetsTet(const double lo[3], const double hi[3], const double p[4][3]) {
  // Box face normals: the coordinate ranges.
  for (int k = 0; k < 3; ++k) {
    const double mn = std::min(std::min(p[0][k], p[1][k]), std::min(p[2][k], p[3][k]));
    const double mx = std::max(std::max(p[0][k], p[1][k]), std::max(p[2][k], p[3][k]));
    if (mx < lo[k] || mn > hi[k]) return false;
  }
  double corner[8][3];
  for (int c = 0; c < 8; ++c) {
    corner[c][0] = (c & 1) ? hi[0] : lo[0];
    corner[c][1] = (c & 2) ? hi[1] : lo[1];
    corner[c][2] = (c & 4) ? hi[2] : lo[2];
  }
  // Tet face planes: the box strictly on the side away from the opposite vertex.
  static constexpr int kFace[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
  for (int f = 0; f < 4; ++f) {
    const double* a = p[kFace[f][0]];
    const double* b = p[kFace[f][1]];
    const double* c = p[kFace[f][2]];
    const int inner = orient3d(a, b, c, p[f]);
    if (inner == 0) continue;
    bool separated = true;
    for (int k = 0; k < 8 && separated; ++k) separated = orient3d(a, b, c, corner[k]) == -inner;
    if (separated) return false;
  }
  // Planes through a tet edge parallel to a box edge: in the projection along that box axis,
  // the line through the projected edge with the tet (weakly) on one side, the box strictly on
  // the other.
  static constexpr int kEdge[6][4] = {{0, 1, 2, 3}, {0, 2, 1, 3}, {0, 3, 1, 2},
                                      {1, 2, 0, 3}, {1, 3, 0, 2}, {2, 3, 0, 1}};
  for (int axis = 0; axis < 3; ++axis) {
    const int u = (axis + 1) % 3, v = (axis + 2) % 3;
    double q[4][2];
    for (int i = 0; i < 4; ++i) {
      q[i][0] = p[i][u];
      q[i][1] = p[i][v];
    }
    const double rect[4][2] = {{lo[u], lo[v]}, {hi[u], lo[v]}, {lo[u], hi[v]}, {hi[u], hi[v]}};
    for (const auto& e : kEdge) {
      const double* a = q[e[0]];
      const double* b = q[e[1]];
      if (a[0] == b[0] && a[1] == b[1]) continue;  // edge parallel to the axis: no plane
      const int side = orient2d(a, b, rect[0]);
      if (side == 0) continue;
      bool separated = true;
      for (int k = 1; k < 4 && separated; ++k) separated = orient2d(a, b, rect[k]) == side;
      if (!separated) continue;
      if (orient2d(a, b, q[e[2]]) != side && orient2d(a, b, q[e[3]]) != side) return false;
    }
  }
  return true;
}

StatusOr<HexCore> classifyCoreCells(const TetMesh& mesh, const LayeredModel& model,
                                    const CoreGrid& grid, const LayerSlab& slab,
                                    const HexCoreOptions& options) {
  TETLOD_RETURN_IF_ERROR(checkInputs(mesh, model, grid));
  TETLOD_RETURN_IF_ERROR(checkSlab(model, slab));
  HexCore core = startCore(model, slab);
  classifyInto(mesh, model, grid, slabTets(mesh, model, slab.first_layer, slab.layer_count),
               options, core);
  return core;
}

StatusOr<HexCore> buildHexCore(const TetMesh& mesh, const LayeredModel& model,
                               const CoreGrid& grid, const LayerSlab& slab,
                               const HexCoreOptions& options) {
  TETLOD_RETURN_IF_ERROR(checkInputs(mesh, model, grid));
  TETLOD_RETURN_IF_ERROR(checkSlab(model, slab));
  HexCore core = startCore(model, slab);
  const std::vector<uint32_t> tets = slabTets(mesh, model, slab.first_layer, slab.layer_count);
  classifyInto(mesh, model, grid, tets, options, core);
  std::vector<std::vector<uint8_t>*> kept{&core.kept};
  core.dropped_cells = dropPinchingCells(grid, kept)[0];
  finishCore(mesh, model, grid, tets, options, core);
  return core;
}

StatusOr<std::vector<HexCore>> buildHexCores(const TetMesh& mesh, const LayeredModel& model,
                                             const CoreGrid& grid, const LayerGrouping& grouping,
                                             const HexCoreOptions& options) {
  TETLOD_RETURN_IF_ERROR(checkInputs(mesh, model, grid));
  if (grouping.input_layers != model.layerCount()) {
    return Status(StatusCode::kInvalidArgument,
                  "the grouping covers " + std::to_string(grouping.input_layers) +
                      " layers, the model has " + std::to_string(model.layerCount()));
  }
  const size_t slabs = grouping.slab_list.size();
  std::vector<size_t> slab_of_layer(model.layerCount(), slabs);
  for (size_t s = 0; s < slabs; ++s) {
    const LayerSlab& slab = grouping.slab_list[s];
    TETLOD_RETURN_IF_ERROR(checkSlab(model, slab));
    for (size_t l = slab.first_layer; l < slab.first_layer + slab.layer_count; ++l) {
      slab_of_layer[l] = s;
    }
  }
  std::vector<std::vector<uint32_t>> tets(slabs);
  for (size_t t = 0; t < mesh.tetCount(); ++t) {
    const size_t s = slab_of_layer[model.tetLayer(mesh, t)];
    if (s < slabs) tets[s].push_back(uint32_t(t));
  }
  std::vector<HexCore> cores;
  cores.reserve(slabs);
  for (size_t s = 0; s < slabs; ++s) {
    cores.push_back(startCore(model, grouping.slab_list[s]));
    classifyInto(mesh, model, grid, tets[s], options, cores.back());
  }
  if (options.manifold_union) {
    // Slabs stacked on consecutive kept planes only: a gap in the grouping would make
    // non-neighbouring slabs look adjacent.
    size_t start = 0;
    while (start < slabs) {
      size_t end = start + 1;
      while (end < slabs && cores[end].bottom_plane == cores[end - 1].top_plane) ++end;
      std::vector<std::vector<uint8_t>*> kept;
      for (size_t s = start; s < end; ++s) kept.push_back(&cores[s].kept);
      const std::vector<size_t> dropped = dropPinchingCells(grid, kept);
      for (size_t s = start; s < end; ++s) cores[s].dropped_cells = dropped[s - start];
      start = end;
    }
  } else {
    for (HexCore& core : cores) {
      std::vector<std::vector<uint8_t>*> kept{&core.kept};
      core.dropped_cells = dropPinchingCells(grid, kept)[0];
    }
  }
  for (size_t s = 0; s < slabs; ++s) finishCore(mesh, model, grid, tets[s], options, cores[s]);
  return cores;
}

}  // namespace tetlod::lod
