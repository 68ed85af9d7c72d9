// Tests of the hexahedral core (hex_core.h): the global grid, the A/B/C classification checked
// against brute force (an independent box-tet feasibility test and point-in-tet over all tets),
// the core tets (valid alone, conforming across slab planes), the wall loops, pinches, the
// degenerate single arris, determinism, and the liver CT.
#include "tetlod/lod/hex_core.h"

#include <algorithm>
#include <array>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "mesh_asserts.h"
#include "random_volumes.h"
#include "liver_fixture.h"
#include "test_support.h"
#include "tetlod/io/volume_io.h"
#include "tetlod/lod/layer_grouping.h"
#include "tetlod/lod/layered_model.h"
#include "tetlod/lod/mesh_check.h"
#include "tetlod/lod/predicates.h"
#include "tetlod/lod/voxel_mesher.h"

using namespace tetlod;
using namespace tetlod::lod;

namespace {

struct Model {
  TetMesh mesh;
  LayeredModel layered;
};

Model modelOf(const VoxelMask& mask) {
  VoxelMesherOptions options;
  auto meshed = meshVoxels(mask, options);
  REQUIRE(meshed.isOk());
  Model m;
  m.mesh = std::move(meshed->mesh);
  auto layered = analyzeLayeredModel(m.mesh);
  REQUIRE(layered.isOk());
  m.layered = std::move(layered).value();
  return m;
}

// Solid box of voxels, vertices at integer x, y (voxel size 1) and z = 1.5 k.
VoxelMask boxMask(int64_t nx, int64_t ny, int64_t nz) {
  VoxelMask mask = test::emptyMask({nx, ny, nz}, {1.0, 1.0, 1.5}, {0.5, 0.5, 0.75});
  std::fill(mask.inside.begin(), mask.inside.end(), 1);
  return mask;
}

void tetPoints(const TetMesh& mesh, size_t t, double p[4][3]) {
  for (int v = 0; v < 4; ++v) {
    const size_t idx = mesh.tets[4 * t + size_t(v)];
    for (int k = 0; k < 3; ++k) p[v][k] = double(mesh.positions[3 * idx + size_t(k)]);
  }
}

// Independent box-tet test: the polytope {box} ∩ {tet} (10 half-spaces) is non-empty iff one of
// the points where 3 of its planes meet satisfies all 10 (it is bounded). Tolerance 1e-9 mm
// toward "meets"; exact for the small half-integer coordinates used here.
bool bruteMeets(const double lo[3], const double hi[3], const double p[4][3]) {
  double n[10][3], c[10];  // n . x <= c
  for (int k = 0; k < 3; ++k) {
    for (int a = 0; a < 3; ++a) {
      n[k][a] = a == k ? -1 : 0;
      n[k + 3][a] = a == k ? 1 : 0;
    }
    c[k] = -lo[k];
    c[k + 3] = hi[k];
  }
  for (int f = 0; f < 4; ++f) {
    const double* a = p[(f + 1) % 4];
    const double* b = p[(f + 2) % 4];
    const double* d = p[(f + 3) % 4];
    double u[3], v[3], w[3];
    for (int k = 0; k < 3; ++k) {
      u[k] = b[k] - a[k];
      v[k] = d[k] - a[k];
    }
    w[0] = u[1] * v[2] - u[2] * v[1];
    w[1] = u[2] * v[0] - u[0] * v[2];
    w[2] = u[0] * v[1] - u[1] * v[0];
    double off = w[0] * a[0] + w[1] * a[1] + w[2] * a[2];
    const double opp = w[0] * p[f][0] + w[1] * p[f][1] + w[2] * p[f][2];
    if (opp > off) {  // the opposite vertex must be inside: w . x <= off
      for (double& x : w) x = -x;
      off = -off;
    }
    for (int k = 0; k < 3; ++k) n[6 + f][k] = w[k];
    c[6 + f] = off;
  }
  for (int a = 0; a < 10; ++a) {
    for (int b = a + 1; b < 10; ++b) {
      for (int e = b + 1; e < 10; ++e) {
        const double* r0 = n[a];
        const double* r1 = n[b];
        const double* r2 = n[e];
        const double det = r0[0] * (r1[1] * r2[2] - r1[2] * r2[1]) -
                           r0[1] * (r1[0] * r2[2] - r1[2] * r2[0]) +
                           r0[2] * (r1[0] * r2[1] - r1[1] * r2[0]);
        if (std::fabs(det) < 1e-12) continue;
        double x[3];
        for (int k = 0; k < 3; ++k) {
          double m[3][3] = {{r0[0], r0[1], r0[2]}, {r1[0], r1[1], r1[2]}, {r2[0], r2[1], r2[2]}};
          m[0][k] = c[a];
          m[1][k] = c[b];
          m[2][k] = c[e];
          x[k] = (m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
                  m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
                  m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])) /
                 det;
        }
        bool ok = true;
        for (int h = 0; h < 10 && ok; ++h) {
          const double scale = std::fabs(n[h][0]) + std::fabs(n[h][1]) + std::fabs(n[h][2]);
          ok = n[h][0] * x[0] + n[h][1] * x[1] + n[h][2] * x[2] <= c[h] + 1e-9 * scale;
        }
        if (ok) return true;
      }
    }
  }
  return false;
}

bool bboxesMeet(const double lo[3], const double hi[3], const double p[4][3]) {
  for (int k = 0; k < 3; ++k) {
    const double mn = std::min(std::min(p[0][k], p[1][k]), std::min(p[2][k], p[3][k]));
    const double mx = std::max(std::max(p[0][k], p[1][k]), std::max(p[2][k], p[3][k]));
    if (mx < lo[k] || mn > hi[k]) return false;
  }
  return true;
}

// Point in any tet of the mesh (closed, exact orient3d), brute force.
bool insideMesh(const TetMesh& mesh, const double q[3]) {
  double p[4][3];
  for (size_t t = 0; t < mesh.tetCount(); ++t) {
    tetPoints(mesh, t, p);
    const int s = orient3d(p[0], p[1], p[2], p[3]);
    if (s <= 0) continue;
    if (orient3d(q, p[1], p[2], p[3]) >= 0 && orient3d(p[0], q, p[2], p[3]) >= 0 &&
        orient3d(p[0], p[1], q, p[3]) >= 0 && orient3d(p[0], p[1], p[2], q) >= 0) {
      return true;
    }
  }
  return false;
}

void columnBox(const CoreGrid& grid, const HexCore& core, size_t i, size_t j, double lo[3],
               double hi[3]) {
  lo[0] = grid.xs[i];
  lo[1] = grid.ys[j];
  lo[2] = core.z_lo;
  hi[0] = grid.xs[i + 1];
  hi[1] = grid.ys[j + 1];
  hi[2] = core.z_hi;
}

// Brute-force class of every cell of `core`, compared with its classification; C-boxes also
// checked to lie inside the model (8 corners and centre).
void requireBruteForceClasses(const Model& m, const CoreGrid& grid, const HexCore& core) {
  std::vector<size_t> tets;
  for (size_t t = 0; t < m.mesh.tetCount(); ++t) {
    const size_t layer = m.layered.tetLayer(m.mesh, t);
    if (layer >= core.first_layer && layer < core.first_layer + core.layer_count) tets.push_back(t);
  }
  REQUIRE(tets.size() == core.slab_tets);
  size_t counts[3] = {0, 0, 0};
  double p[4][3];
  for (size_t j = 0; j < grid.ny; ++j) {
    for (size_t i = 0; i < grid.nx; ++i) {
      double lo[3], hi[3];
      columnBox(grid, core, i, j, lo, hi);
      bool any = false, border = false;
      for (size_t t : tets) {
        tetPoints(m.mesh, t, p);
        if (!bboxesMeet(lo, hi, p) || !bruteMeets(lo, hi, p)) continue;
        any = true;
        if (m.layered.isBorder(t)) {
          border = true;
          break;
        }
      }
      const CoreCell expected = border ? CoreCell::kB : any ? CoreCell::kC : CoreCell::kA;
      INFO("cell (" << i << ", " << j << ") of slab at layer " << core.first_layer);
      REQUIRE(core.cells[grid.cellIndex(i, j)] == expected);
      ++counts[int(expected)];
      if (expected == CoreCell::kC) {
        for (int c = 0; c < 9; ++c) {
          const double q[3] = {c == 8 ? 0.5 * (lo[0] + hi[0]) : (c & 1) ? hi[0] : lo[0],
                               c == 8 ? 0.5 * (lo[1] + hi[1]) : (c & 2) ? hi[1] : lo[1],
                               c == 8 ? 0.5 * (lo[2] + hi[2]) : (c & 4) ? hi[2] : lo[2]};
          REQUIRE(insideMesh(m.mesh, q));
        }
      }
      if (!core.kept.empty() && core.kept[grid.cellIndex(i, j)]) {
        REQUIRE(expected == CoreCell::kC);
      }
    }
  }
  CHECK(counts[0] == core.a_cells);
  CHECK(counts[1] == core.b_cells);
  CHECK(counts[2] == core.c_cells);
}

// Loops: grid-neighbour steps, kept cell on the left and none on the right of every edge, each
// wall edge exactly once, signed areas summing to kept cells * h^2, orientation = hole flag.
void requireLoops(const CoreGrid& grid, const HexCore& core) {
  const size_t px = grid.nx + 1;
  auto kept = [&](int64_t i, int64_t j) {
    return i >= 0 && j >= 0 && i < int64_t(grid.nx) && j < int64_t(grid.ny) &&
           core.kept[grid.cellIndex(size_t(i), size_t(j))] != 0;
  };
  double area = 0, cell_area = 0;
  size_t edges = 0;
  for (size_t j = 0; j < grid.ny; ++j) {
    for (size_t i = 0; i < grid.nx; ++i) {
      if (!core.kept[grid.cellIndex(i, j)]) continue;
      cell_area += (double(grid.xs[i + 1]) - grid.xs[i]) * (double(grid.ys[j + 1]) - grid.ys[j]);
      const int64_t si = int64_t(i), sj = int64_t(j);
      edges += !kept(si - 1, sj) + !kept(si + 1, sj) + !kept(si, sj - 1) + !kept(si, sj + 1);
    }
  }
  size_t loop_edges = 0;
  for (const CoreLoop& loop : core.loops) {
    REQUIRE(loop.points.size() >= 4);
    double twice = 0;
    uint32_t lowest = core.points[loop.points[0]];
    for (size_t a = 0; a < loop.points.size(); ++a) {
      const uint32_t g0 = core.points[loop.points[a]];
      const uint32_t g1 = core.points[loop.points[(a + 1) % loop.points.size()]];
      lowest = std::min(lowest, g0);
      const int64_t i0 = g0 % px, j0 = g0 / px, i1 = g1 % px, j1 = g1 / px;
      REQUIRE(std::abs(i1 - i0) + std::abs(j1 - j0) == 1);
      // Cell left / right of the directed edge.
      int64_t li, lj, ri, rj;
      if (i1 > i0) { li = i0; lj = j0; ri = i0; rj = j0 - 1; }
      else if (i1 < i0) { li = i1; lj = j0 - 1; ri = i1; rj = j0; }
      else if (j1 > j0) { li = i0 - 1; lj = j0; ri = i0; rj = j0; }
      else { li = i0; lj = j1; ri = i0 - 1; rj = j1; }
      REQUIRE(kept(li, lj));
      REQUIRE_FALSE(kept(ri, rj));
      twice += double(grid.xs[size_t(i0)]) * grid.ys[size_t(j1)] -
               double(grid.xs[size_t(i1)]) * grid.ys[size_t(j0)];
      ++loop_edges;
    }
    CHECK(lowest == core.points[loop.points[0]]);
    CHECK(loop.area == Approx(0.5 * twice));
    CHECK(loop.hole == (loop.area < 0));
    area += loop.area;
  }
  CHECK(loop_edges == edges);
  CHECK(area == Approx(cell_area).margin(1e-9));
  CHECK(area == Approx(double(core.keptCells()) * grid.h * grid.h).margin(1e-9));
}

void requireValidCore(const HexCore& core) {
  CHECK(core.mesh.tetCount() == 6 * core.keptCells());
  CHECK(core.mesh.vertexCount() == 2 * core.points.size());
  if (core.keptCells() > 0) {
    test::requireValidTetMesh(core.mesh);
    CHECK_FALSE(core.degenerate);
  }
}

// The union of the cores of all slabs, vertices identified by (grid point, plane).
TetMesh unionOfCores(const std::vector<HexCore>& cores) {
  TetMesh all;
  std::map<std::pair<uint32_t, size_t>, uint32_t> ids;
  for (const HexCore& core : cores) {
    std::vector<uint32_t> local(core.mesh.vertexCount());
    for (size_t v = 0; v < local.size(); ++v) {
      const std::pair<uint32_t, size_t> key{core.points[v / 2],
                                            v % 2 ? core.top_plane : core.bottom_plane};
      auto it = ids.find(key);
      if (it == ids.end()) {
        it = ids.emplace(key, uint32_t(all.vertexCount())).first;
        for (int k = 0; k < 3; ++k) all.positions.push_back(core.mesh.positions[3 * v + size_t(k)]);
      } else {
        for (int k = 0; k < 3; ++k) {
          REQUIRE(all.positions[3 * it->second + size_t(k)] == core.mesh.positions[3 * v + size_t(k)]);
        }
      }
      local[v] = it->second;
    }
    for (uint32_t idx : core.mesh.tets) all.tets.push_back(local[idx]);
  }
  return all;
}

// Arris segment inside the model: points along it (ends included) lie in tets.
void requireArrisInside(const TetMesh& mesh, const HexCore& core) {
  REQUIRE(core.degenerate);
  CHECK(core.arris_clearance > 0);
  for (int s = 0; s <= 8; ++s) {
    const double z = double(core.z_bottom) + (double(core.z_top) - core.z_bottom) * s / 8.0;
    const double q[3] = {double(core.arris_point[0]), double(core.arris_point[1]), z};
    INFO("arris (" << q[0] << ", " << q[1] << ") at z = " << z);
    CHECK(insideMesh(mesh, q));
  }
}

}  // namespace

TEST_CASE("hex_core: the grid is anchored at the bounding box minimum and covers it") {
  auto grid = makeCoreGrid({-1.25, 3.0}, {4.0, 3.5}, 2.0);
  REQUIRE(grid.isOk());
  CHECK(grid->x0 == -1.25);
  CHECK(grid->y0 == 3.0);
  CHECK(grid->nx == 3);  // ceil(5.25 / 2)
  CHECK(grid->ny == 1);  // ceil(0.5 / 2)
  REQUIRE(grid->xs.size() == 4);
  CHECK(grid->xs[0] == -1.25f);
  CHECK(grid->xs[3] == 4.75f);
  CHECK(grid->ys[1] == 5.0f);
  CHECK(grid->pointIndex(2, 1) == 6);
  CHECK(grid->cellIndex(2, 0) == 2);

  auto exact = makeCoreGrid({0, 0}, {6, 4}, 2.0);  // exact multiple: no overhang
  REQUIRE(exact.isOk());
  CHECK(exact->nx == 3);
  CHECK(exact->ny == 2);
  auto point = makeCoreGrid({1, 1}, {1, 1}, 0.5);  // a single point still gets one cell
  REQUIRE(point.isOk());
  CHECK(point->nx == 1);
  CHECK(point->ny == 1);

  CHECK(makeCoreGrid({0, 0}, {1, 1}, 0.0).status().code() == StatusCode::kInvalidArgument);
  CHECK(makeCoreGrid({0, 0}, {1, 1}, -1.0).status().code() == StatusCode::kInvalidArgument);
  CHECK(makeCoreGrid({0, 0}, {1, 1}, std::nan("")).status().code() ==
        StatusCode::kInvalidArgument);
  CHECK(makeCoreGrid({0, 0}, {1, 1}, 1e-6).status().code() == StatusCode::kInvalidArgument);
  CHECK(makeCoreGrid({1e6, 0}, {1e6 + 1, 1}, 1e-3).status().code() ==
        StatusCode::kInvalidArgument);  // float spacing near 1e6 is 0.0625
  CHECK(makeCoreGrid({0, 0}, {-1, 1}, 1.0).status().code() == StatusCode::kInvalidArgument);
  CHECK(makeCoreGrid(TetMesh(), 1.0).status().code() == StatusCode::kInvalidArgument);

  auto from_mesh = makeCoreGrid(test::unitCubeMesh(3), 1.0);
  REQUIRE(from_mesh.isOk());
  CHECK(from_mesh->nx == 3);
  CHECK(from_mesh->ny == 3);
  CHECK(from_mesh->x0 == 0);
}

TEST_CASE("hex_core: boxMeetsTet agrees with a brute-force feasibility test") {
  test::Rng rng(2024);
  size_t meets = 0, touching = 0, apart = 0;
  for (int trial = 0; trial < 4000; ++trial) {
    double p[4][3];
    for (auto& v : p) {
      for (double& x : v) x = double(rng.range(0, 6));
    }
    if (orient3d(p[0], p[1], p[2], p[3]) == 0) continue;
    double lo[3], hi[3];
    for (int k = 0; k < 3; ++k) {
      lo[k] = double(rng.range(0, 5));
      hi[k] = lo[k] + double(rng.range(0, 2));
    }
    const bool expected = bruteMeets(lo, hi, p);
    INFO("trial " << trial);
    REQUIRE(boxMeetsTet(lo, hi, p) == expected);
    if (expected) {
      ++meets;
      // Shrunk slightly, does it still meet? If not, the original only touched.
      double slo[3], shi[3];
      for (int k = 0; k < 3; ++k) {
        slo[k] = lo[k] + 1e-3;
        shi[k] = std::max(slo[k], hi[k] - 1e-3);
      }
      touching += !bruteMeets(slo, shi, p);
    } else {
      ++apart;
    }
  }
  CHECK(meets > 300);
  CHECK(apart > 300);
  CHECK(touching > 20);  // touching contacts are exercised and count as meeting
}

TEST_CASE("hex_core: a solid box with a two-cell margin has the hand-computed A/B/C counts") {
  // 12 x 10 x 6 voxels of 1 x 1 x 1.5 mm, x, y in [0, 12] x [0, 10]; grid h = 2 anchored two
  // cells outside the box: 10 x 9 cells. Rate 0.75 -> M = 2 -> slabs of layers [0,2), [2,4),
  // [4,6). The outer ring of cells is A (at distance >= 2 mm), the next ring touches the box
  // walls (B), and inside the box a cell is B when it holds a voxel with a boundary face in the
  // slab: all of them in the bottom and top slabs; in the middle slab the 4 x 3 cells that keep
  // 2 mm away from the x, y walls are C.
  const Model m = modelOf(boxMask(12, 10, 6));
  auto grid = makeCoreGrid({-4.0, -4.0}, {16.0, 14.0}, 2.0);
  REQUIRE(grid.isOk());
  REQUIRE(grid->nx == 10);
  REQUIRE(grid->ny == 9);
  auto grouping = groupLayers(0.75, m.layered.tets_per_layer);
  REQUIRE(grouping.isOk());
  REQUIRE(grouping->slabs == 3);

  for (CoreOverlapTest overlap : {CoreOverlapTest::kExact, CoreOverlapTest::kBoundingBox}) {
    HexCoreOptions options;
    options.overlap = overlap;
    auto cores = buildHexCores(m.mesh, m.layered, *grid, *grouping, options);
    REQUIRE(cores.isOk());
    REQUIRE(cores->size() == 3);
    for (size_t s = 0; s < 3; ++s) {
      const HexCore& core = (*cores)[s];
      INFO("slab " << s << (overlap == CoreOverlapTest::kExact ? " exact" : " bbox"));
      CHECK(core.a_cells == 34);
      CHECK(core.b_cells == (s == 1 ? 44u : 56u));
      CHECK(core.c_cells == (s == 1 ? 12u : 0u));
      CHECK(core.dropped_cells == 0);
      CHECK(core.z_bottom == float(1.5 * double(2 * s)));
      CHECK(core.z_top == float(1.5 * double(2 * s + 2)));
      requireBruteForceClasses(m, *grid, core);
      requireValidCore(core);
      if (s == 1) {
        for (size_t j = 0; j < grid->ny; ++j) {
          for (size_t i = 0; i < grid->nx; ++i) {
            const bool c = i >= 3 && i <= 6 && j >= 3 && j <= 5;
            CHECK((core.cells[grid->cellIndex(i, j)] == CoreCell::kC) == c);
          }
        }
        CHECK(core.mesh.tetCount() == 72);
        CHECK(core.points.size() == 5 * 4);
        REQUIRE(core.loops.size() == 1);
        CHECK_FALSE(core.loops[0].hole);
        CHECK(core.loops[0].points.size() == 14);
        CHECK(core.loops[0].area == Approx(48.0));
        CHECK(core.points[core.loops[0].points[0]] == grid->pointIndex(3, 3));
        requireLoops(*grid, core);
      } else {
        CHECK(core.mesh.tetCount() == 0);
        CHECK(core.degenerate);
      }
    }
  }
  // No border tet meets a C box (all border tets of the middle slab, brute force).
  auto core = buildHexCore(m.mesh, m.layered, *grid, grouping->slab_list[1]);
  REQUIRE(core.isOk());
  double p[4][3];
  size_t border_tets = 0;
  for (size_t t = 0; t < m.mesh.tetCount(); ++t) {
    if (!m.layered.isBorder(t) || m.layered.tetLayer(m.mesh, t) < 2 ||
        m.layered.tetLayer(m.mesh, t) >= 4) {
      continue;
    }
    ++border_tets;
    tetPoints(m.mesh, t, p);
    for (size_t c = 0; c < grid->cellCount(); ++c) {
      if (core->cells[c] != CoreCell::kC) continue;
      double lo[3], hi[3];
      columnBox(*grid, *core, c % grid->nx, c / grid->nx, lo, hi);
      REQUIRE_FALSE(bruteMeets(lo, hi, p));
    }
  }
  CHECK(border_tets > 0);
}

TEST_CASE("hex_core: random volumes classify as brute force says, cores conform across slabs") {
  size_t total_c = 0, total_dropped = 0, total_loops = 0, holes = 0, degenerate = 0;
  for (uint64_t seed = 1; seed <= 30; ++seed) {
    std::string kind;
    const VoxelMask mask = test::randomVolume(seed, {12, 11, 8}, &kind);
    if (test::countInside(mask) == 0) continue;
    const Model m = modelOf(mask);
    const double h = seed % 3 == 0 ? 1.0 : seed % 3 == 1 ? 1.5 : 2.0;
    auto grid = makeCoreGrid(m.mesh, h);
    REQUIRE(grid.isOk());
    auto grouping = groupLayers(seed % 2 ? 0.75 : 0.9, m.layered.tets_per_layer);
    REQUIRE(grouping.isOk());
    INFO("seed " << seed << " (" << kind << "), h = " << h << ", M = "
                 << grouping->layers_per_slab);
    HexCoreOptions options;
    auto cores = buildHexCores(m.mesh, m.layered, *grid, *grouping, options);
    REQUIRE(cores.isOk());
    HexCoreOptions bbox_options;
    bbox_options.overlap = CoreOverlapTest::kBoundingBox;
    auto bbox = buildHexCores(m.mesh, m.layered, *grid, *grouping, bbox_options);
    REQUIRE(bbox.isOk());
    HexCoreOptions alone_options;
    alone_options.manifold_union = false;
    auto alone = buildHexCores(m.mesh, m.layered, *grid, *grouping, alone_options);
    REQUIRE(alone.isOk());
    for (size_t s = 0; s < cores->size(); ++s) {
      const HexCore& core = (*cores)[s];
      INFO("slab " << s);
      requireBruteForceClasses(m, *grid, core);
      requireValidCore(core);
      requireValidCore((*alone)[s]);
      requireLoops(*grid, core);
      requireLoops(*grid, (*alone)[s]);
      CHECK(core.a_cells + core.b_cells + core.c_cells == grid->cellCount());
      // Bounding boxes: conservative toward B, never C where the exact test is not.
      for (size_t c = 0; c < grid->cellCount(); ++c) {
        const CoreCell e = core.cells[c], b = (*bbox)[s].cells[c];
        if (b == CoreCell::kC) CHECK(e == CoreCell::kC);
        if (b == CoreCell::kA) CHECK(e == CoreCell::kA);
        CHECK((*alone)[s].cells[c] == e);
      }
      // The single-slab build equals the manifold_union = false one.
      auto single = buildHexCore(m.mesh, m.layered, *grid, grouping->slab_list[s]);
      REQUIRE(single.isOk());
      CHECK(single->kept == (*alone)[s].kept);
      CHECK(single->mesh.tets == (*alone)[s].mesh.tets);
      total_c += core.c_cells;
      total_dropped += core.dropped_cells;
      total_loops += core.loops.size();
      for (const CoreLoop& loop : core.loops) holes += loop.hole;
      if (core.degenerate) {
        ++degenerate;
        CHECK(core.slab_tets > 0);
      }
    }
    const TetMesh all = unionOfCores(*cores);
    if (all.tetCount() > 0) test::requireValidTetMesh(all);
    // Without the 3D rule the union still conforms: faces matched, nothing inverted.
    const TetMesh loose = unionOfCores(*alone);
    if (loose.tetCount() > 0) {
      const MeshReport report = checkTetMesh(loose);
      CHECK(report.overshared_faces.count == 0);
      CHECK(report.inverted_tets.count == 0);
      CHECK(report.degenerate_tets.count == 0);
      CHECK(report.closed);
      CHECK(report.oriented);
    }
  }
  std::printf("hex_core random volumes: %zu C-cells, %zu dropped, %zu loops (%zu holes), %zu "
              "degenerate slabs\n",
              total_c, total_dropped, total_loops, holes, degenerate);
  CHECK(total_c > 10);
  CHECK(total_loops > 3);
  CHECK(degenerate > 3);
}

TEST_CASE("hex_core: larger random volumes give valid cores whose union is manifold") {
  size_t kept = 0, dropped = 0, holes = 0, pinched_unions = 0, runs = 0;
  for (uint64_t seed = 100; seed < 120; ++seed) {
    std::string kind;
    const VoxelMask mask = test::randomVolume(seed, {26, 24, 14}, &kind);
    if (test::countInside(mask) == 0) continue;
    const Model m = modelOf(mask);
    for (double h : {1.0, 1.5}) {
      auto grid = makeCoreGrid(m.mesh, h);
      REQUIRE(grid.isOk());
      auto grouping = groupLayers(seed % 2 ? 0.5 : 0.75, m.layered.tets_per_layer);
      REQUIRE(grouping.isOk());
      INFO("seed " << seed << " (" << kind << "), h = " << h);
      auto cores = buildHexCores(m.mesh, m.layered, *grid, *grouping);
      REQUIRE(cores.isOk());
      for (const HexCore& core : *cores) {
        requireValidCore(core);
        requireLoops(*grid, core);
        kept += core.keptCells();
        dropped += core.dropped_cells;
        for (const CoreLoop& loop : core.loops) holes += loop.hole;
      }
      const TetMesh all = unionOfCores(*cores);
      if (all.tetCount() > 0) test::requireValidTetMesh(all);
      HexCoreOptions alone_options;
      alone_options.manifold_union = false;
      auto alone = buildHexCores(m.mesh, m.layered, *grid, *grouping, alone_options);
      REQUIRE(alone.isOk());
      const TetMesh loose = unionOfCores(*alone);
      if (loose.tetCount() > 0) {
        const MeshReport report = checkTetMesh(loose);
        CHECK(report.overshared_faces.count == 0);
        CHECK(report.inverted_tets.count == 0);
        pinched_unions += !(report.edge_manifold && report.vertex_manifold);
      }
      ++runs;
    }
  }
  std::printf("hex_core larger random volumes: %zu runs, %zu kept cells, %zu dropped, %zu hole "
              "loops, %zu slab-alone unions pinched\n",
              runs, kept, dropped, holes, pinched_unions);
  CHECK(kept > 1000);
  CHECK(dropped > 0);
}

TEST_CASE("hex_core: a multi-slab solid conforms across the kept planes") {
  // 14 x 12 x 12 voxels, rate 0.9 -> M = 3 -> 4 slabs; h = 1: in every slab but the bottom and
  // top ones the columns two voxels away from the walls are C (a column next to a wall voxel
  // touches that voxel's border tets: every Kuhn tet holds the voxel's corners 0 and 7), and
  // they stack into one solid.
  const Model m = modelOf(boxMask(14, 12, 12));
  auto grid = makeCoreGrid(m.mesh, 1.0);
  REQUIRE(grid.isOk());
  auto grouping = groupLayers(0.9, m.layered.tets_per_layer);
  REQUIRE(grouping.isOk());
  REQUIRE(grouping->slabs == 4);
  auto cores = buildHexCores(m.mesh, m.layered, *grid, *grouping);
  REQUIRE(cores.isOk());
  for (size_t s = 0; s < 4; ++s) {
    const HexCore& core = (*cores)[s];
    CHECK(core.c_cells == (s == 0 || s == 3 ? 0u : 10u * 8u));
    requireValidCore(core);
  }
  const TetMesh all = unionOfCores(*cores);
  test::requireValidTetMesh(all);
  const MeshReport report = checkTetMesh(all);
  CHECK(report.components == 1);
  CHECK(report.tet_volume == Approx(10.0 * 8.0 * 2 * 3 * 1.5));
  CHECK(report.layers.planes.size() == 3);
}

TEST_CASE("hex_core: two C-cells meeting at a corner: one is dropped, the core stays manifold") {
  // 25 x 25 x 6 voxels, h = 5: 5 x 5 cells; middle slab of layers [2, 4). The ring of cells is
  // B; one-voxel tunnels through the centres of cells (2, 1) and (1, 2) make them B, so C-cells
  // (1, 1) and (2, 2) meet only along the vertical edge at grid point (2, 2). (1, 1) has no
  // other kept neighbour and is dropped.
  VoxelMask mask = boxMask(25, 25, 6);
  for (int64_t k = 0; k < 6; ++k) {
    mask.inside[mask.index(12, 7, k)] = 0;
    mask.inside[mask.index(7, 12, k)] = 0;
  }
  const Model m = modelOf(mask);
  auto grid = makeCoreGrid(m.mesh, 5.0);
  REQUIRE(grid.isOk());
  REQUIRE(grid->nx == 5);
  const LayerSlab slab{2, 2, 0};
  auto classified = classifyCoreCells(m.mesh, m.layered, *grid, slab);
  REQUIRE(classified.isOk());
  CHECK(classified->c_cells == 7);
  CHECK(classified->cells[grid->cellIndex(1, 1)] == CoreCell::kC);
  CHECK(classified->cells[grid->cellIndex(2, 1)] == CoreCell::kB);
  CHECK(classified->cells[grid->cellIndex(1, 2)] == CoreCell::kB);
  CHECK(classified->cells[grid->cellIndex(2, 2)] == CoreCell::kC);
  CHECK(classified->mesh.tetCount() == 0);  // classification only

  auto core = buildHexCore(m.mesh, m.layered, *grid, slab);
  REQUIRE(core.isOk());
  CHECK(core->c_cells == 7);
  CHECK(core->dropped_cells == 1);
  CHECK(core->keptCells() == 6);
  CHECK(core->kept[grid->cellIndex(1, 1)] == 0);
  CHECK(core->kept[grid->cellIndex(2, 2)] == 1);
  CHECK(core->mesh.tetCount() == 36);
  requireValidCore(*core);
  REQUIRE(core->loops.size() == 1);
  CHECK(core->loops[0].area == Approx(6 * 25.0));
  requireLoops(*grid, *core);
}

TEST_CASE("hex_core: a ring-shaped core has a clockwise hole loop") {
  // 16 x 16 x 6 voxels with a 4 x 4 shaft through the middle, h = 2: 8 x 8 cells; the middle
  // slab's C-cells form a ring around the shaft's B-cells.
  VoxelMask mask = boxMask(16, 16, 6);
  for (int64_t k = 0; k < 6; ++k) {
    for (int64_t j = 6; j < 10; ++j) {
      for (int64_t i = 6; i < 10; ++i) mask.inside[mask.index(i, j, k)] = 0;
    }
  }
  const Model m = modelOf(mask);
  auto grid = makeCoreGrid(m.mesh, 2.0);
  REQUIRE(grid.isOk());
  auto core = buildHexCore(m.mesh, m.layered, *grid, LayerSlab{2, 2, 0});
  REQUIRE(core.isOk());
  // Cells 1..6 in x and y minus the 4 x 4 around the shaft (cells 2..5): 36 - 16 = 20.
  CHECK(core->c_cells == 20);
  CHECK(core->dropped_cells == 0);
  REQUIRE(core->loops.size() == 2);
  CHECK_FALSE(core->loops[0].hole);
  CHECK(core->loops[0].area == Approx(36 * 4.0));
  CHECK(core->loops[1].hole);
  CHECK(core->loops[1].area == Approx(-16 * 4.0));
  requireLoops(*grid, *core);
  requireValidCore(*core);
  const MeshReport report = checkTetMesh(core->mesh);
  CHECK(report.genus == 1);
}

TEST_CASE("hex_core: with h larger than the model the core is one arris inside the region") {
  const Model box = modelOf(boxMask(12, 10, 6));
  auto grid = makeCoreGrid(box.mesh, 50.0);
  REQUIRE(grid.isOk());
  REQUIRE(grid->cellCount() == 1);
  auto grouping = groupLayers(0.75, box.layered.tets_per_layer);
  REQUIRE(grouping.isOk());
  auto cores = buildHexCores(box.mesh, box.layered, *grid, *grouping);
  REQUIRE(cores.isOk());
  for (const HexCore& core : *cores) {
    CHECK(core.b_cells == 1);
    CHECK(core.c_cells == 0);
    CHECK(core.mesh.tetCount() == 0);
    CHECK(core.loops.empty());
    requireArrisInside(box.mesh, core);
    // The points farthest (5 mm) from the walls of the 12 x 10 mm box form the segment
    // y = 5, 5 <= x <= 7; the 16 x 16 samples lie 12/32 and 10/32 mm apart, the first best one
    // wins.
    CHECK(core.arris_point[0] >= 5.0 - 0.4);
    CHECK(core.arris_point[0] <= 7.0 + 0.4);
    CHECK(std::fabs(core.arris_point[1] - 5.0) <= 0.4);
    CHECK(core.arris_clearance == Approx(5.0).margin(0.4));
  }
  // Random shapes: every degenerate slab's arris lies inside (or the fallback is flagged by a
  // zero clearance, which these volumes do not need).
  size_t checked = 0;
  for (uint64_t seed : {0u, 5u, 10u, 2u, 7u}) {  // blobs and noise
    const Model m = modelOf(test::randomVolume(seed, {10, 10, 6}));
    auto big = makeCoreGrid(m.mesh, 40.0);
    REQUIRE(big.isOk());
    auto g = groupLayers(0.9, m.layered.tets_per_layer);
    REQUIRE(g.isOk());
    auto c = buildHexCores(m.mesh, m.layered, *big, *g);
    REQUIRE(c.isOk());
    for (const HexCore& core : *c) {
      if (core.slab_tets == 0) {
        CHECK_FALSE(core.degenerate);
        continue;
      }
      INFO("seed " << seed << ", slab at layer " << core.first_layer);
      requireArrisInside(m.mesh, core);
      ++checked;
    }
  }
  CHECK(checked > 5);
}

TEST_CASE("hex_core: the same input gives the same output") {
  const Model m = modelOf(test::randomVolume(25, {20, 18, 12}));
  auto grid = makeCoreGrid(m.mesh, 1.0);
  REQUIRE(grid.isOk());
  auto grouping = groupLayers(0.75, m.layered.tets_per_layer);
  REQUIRE(grouping.isOk());
  auto a = buildHexCores(m.mesh, m.layered, *grid, *grouping);
  auto b = buildHexCores(m.mesh, m.layered, *grid, *grouping);
  REQUIRE(a.isOk());
  REQUIRE(b.isOk());
  REQUIRE(a->size() == b->size());
  size_t kept = 0;
  for (size_t s = 0; s < a->size(); ++s) {
    const HexCore& x = (*a)[s];
    const HexCore& y = (*b)[s];
    CHECK(x.cells == y.cells);
    CHECK(x.kept == y.kept);
    CHECK(x.points == y.points);
    CHECK(x.mesh.positions == y.mesh.positions);
    CHECK(x.mesh.tets == y.mesh.tets);
    REQUIRE(x.loops.size() == y.loops.size());
    for (size_t l = 0; l < x.loops.size(); ++l) {
      CHECK(x.loops[l].points == y.loops[l].points);
      CHECK(x.loops[l].area == y.loops[l].area);
    }
    CHECK(x.degenerate == y.degenerate);
    CHECK(x.arris_point == y.arris_point);
    CHECK(x.arris_clearance == y.arris_clearance);
    kept += x.keptCells();
  }
  CHECK(kept > 0);
}

TEST_CASE("hex_core: bad slabs and mismatched models are rejected") {
  const Model m = modelOf(boxMask(4, 4, 3));
  auto grid = makeCoreGrid(m.mesh, 1.0);
  REQUIRE(grid.isOk());
  CHECK(buildHexCore(m.mesh, m.layered, *grid, LayerSlab{0, 0, 0}).status().code() ==
        StatusCode::kInvalidArgument);
  CHECK(buildHexCore(m.mesh, m.layered, *grid, LayerSlab{2, 2, 0}).status().code() ==
        StatusCode::kInvalidArgument);
  CHECK(buildHexCore(m.mesh, m.layered, *grid, LayerSlab{3, 1, 0}).status().code() ==
        StatusCode::kInvalidArgument);
  CHECK(buildHexCore(test::unitCubeMesh(2), m.layered, *grid, LayerSlab{0, 1, 0})
            .status()
            .code() == StatusCode::kInvalidArgument);
  CHECK(buildHexCore(m.mesh, m.layered, CoreGrid(), LayerSlab{0, 1, 0}).status().code() ==
        StatusCode::kInvalidArgument);
  auto grouping = groupLayers(0.75, {1, 2});
  REQUIRE(grouping.isOk());
  CHECK(buildHexCores(m.mesh, m.layered, *grid, *grouping).status().code() ==
        StatusCode::kInvalidArgument);
  auto ok = buildHexCore(m.mesh, m.layered, *grid, LayerSlab{1, 2, 0});
  REQUIRE(ok.isOk());
  CHECK(ok->c_cells == 0);  // a 4 x 4 box touching its walls everywhere at h = 1: all B
}

TEST_CASE("hex_core: the liver CT at 12 x 12 x 5 gets conforming cores at every rate", "[data]") {
  const lod::VoxelMeshResult* voxels = test::liverVoxelMesh({12, 12, 5});
  if (!voxels) return;
  Model m;
  m.mesh = voxels->mesh;
  auto layered = analyzeLayeredModel(m.mesh);
  REQUIRE(layered.isOk());
  m.layered = std::move(layered).value();
  const double voxel = voxels->stats.voxel_size[0];
  std::printf("liver 12x12x5 cores (voxel %.3g mm):\n  rate  h/voxel  slabs  C-cells  dropped  "
              "core tets  degenerate\n",
              voxel);
  size_t pinched_unions = 0;
  for (double rate : {0.5, 0.75, 0.9, 0.95, 0.99}) {
    for (double factor : {1.0, 2.0, 3.0}) {
      auto grid = makeCoreGrid(m.mesh, factor * voxel);
      REQUIRE(grid.isOk());
      auto grouping = groupLayers(rate, m.layered.tets_per_layer);
      REQUIRE(grouping.isOk());
      auto cores = buildHexCores(m.mesh, m.layered, *grid, *grouping);
      REQUIRE(cores.isOk());
      size_t c = 0, dropped = 0, tets = 0, degenerate = 0;
      for (const HexCore& core : *cores) {
        INFO("rate " << rate << ", h = " << factor << " voxels, slab at " << core.first_layer);
        requireValidCore(core);
        requireLoops(*grid, core);
        if (core.degenerate) {
          ++degenerate;
          CHECK(core.arris_clearance > 0);
        }
        c += core.c_cells;
        dropped += core.dropped_cells;
        tets += core.mesh.tetCount();
      }
      const TetMesh all = unionOfCores(*cores);
      if (all.tetCount() > 0) test::requireValidTetMesh(all);
      // Each slab made manifold alone: the union conforms, but may pinch across a plane.
      HexCoreOptions alone_options;
      alone_options.manifold_union = false;
      auto alone = buildHexCores(m.mesh, m.layered, *grid, *grouping, alone_options);
      REQUIRE(alone.isOk());
      const TetMesh loose = unionOfCores(*alone);
      bool loose_manifold = true;
      if (loose.tetCount() > 0) {
        const MeshReport report = checkTetMesh(loose);
        CHECK(report.overshared_faces.count == 0);
        CHECK(report.inverted_tets.count == 0);
        loose_manifold = report.edge_manifold && report.vertex_manifold;
      }
      pinched_unions += !loose_manifold;
      std::printf("  %3.0f%%  %7.0f  %5zu  %7zu  %7zu  %9zu  %10zu  %s\n", 100 * rate, factor,
                  cores->size(), c, dropped, tets, degenerate,
                  loose_manifold ? "" : "(slab-alone union not manifold)");
    }
  }
  std::printf("  slab-alone unions pinched across a plane: %zu of 15\n", pinched_unions);
  CHECK(pinched_unions > 0);  // the 3D dropping rule is needed on real data
  // One brute-force pass on a middle slab at the finest grid.
  auto grid = makeCoreGrid(m.mesh, voxel);
  REQUIRE(grid.isOk());
  auto core = classifyCoreCells(m.mesh, m.layered, *grid, LayerSlab{10, 2, 0});
  REQUIRE(core.isOk());
  CHECK(core->c_cells > 0);
  requireBruteForceClasses(m, *grid, *core);
}
