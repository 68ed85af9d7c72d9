// Tests of the hexahedral core and hole filling (hole_filling.h): lateral bands, triangle-set
// units (Fig. 9), the eq. 4-5 distances on hand-computed numbers, and fillSlab on one-layer voxel
// slabs (disk, annulus, L, blob, two disks, comb), a hand-built slanted frustum and one layer of
// the liver CT: every output a valid two-plane mesh with the same components, volume and plane
// regions, the counters of the method, fallbacks and determinism.
#include "tetlod/lod/hole_filling.h"

#include <algorithm>
#include <array>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "liver_fixture.h"
#include "mesh_asserts.h"
#include "random_volumes.h"
#include "tetlod/lod/layered_model.h"
#include "tetlod/lod/mesh_check.h"
#include "tetlod/lod/predicates.h"
#include "tetlod/lod/voxel_mesher.h"

using namespace tetlod;
using namespace tetlod::lod;

namespace {

// One layer of voxels (x, y in [0, nx) x [0, ny), inside(i, j)), voxel size 1 x 1 x 1.5,
// vertices at integer x, y; the layer's slab.
SlabMesh voxelSlab(int64_t nx, int64_t ny, const std::function<bool(int64_t, int64_t)>& inside) {
  VoxelMask mask = test::emptyMask({nx, ny, 1}, {1.0, 1.0, 1.5}, {0.5, 0.5, 0.75});
  for (int64_t j = 0; j < ny; ++j) {
    for (int64_t i = 0; i < nx; ++i) mask.inside[mask.index(i, j, 0)] = inside(i, j) ? 1 : 0;
  }
  auto meshed = meshVoxels(mask, VoxelMesherOptions{});
  REQUIRE(meshed.isOk());
  auto model = analyzeLayeredModel(meshed->mesh);
  REQUIRE(model.isOk());
  REQUIRE(model->layerCount() == 1);
  LayerSlab layer;
  layer.first_layer = 0;
  layer.layer_count = 1;
  layer.input_tets = meshed->mesh.tetCount();
  auto slab = extractSlab(meshed->mesh, *model, layer);
  REQUIRE(slab.isOk());
  return std::move(slab).value();
}

SlabMesh diskSlab(double radius, double cx, double cy, int64_t n) {
  return voxelSlab(n, n, [=](int64_t i, int64_t j) {
    const double x = double(i) + 0.5 - cx, y = double(j) + 0.5 - cy;
    return x * x + y * y <= radius * radius;
  });
}

double tetVolume(const SlabMesh& s, size_t t) {
  double p[4][3];
  for (size_t v = 0; v < 4; ++v) {
    for (size_t k = 0; k < 3; ++k) p[v][k] = double(s.positions[3 * s.tets[4 * t + v] + k]);
  }
  double e[3][3];
  for (int a = 0; a < 3; ++a) {
    for (int k = 0; k < 3; ++k) e[a][k] = p[a + 1][k] - p[0][k];
  }
  return (e[0][0] * (e[1][1] * e[2][2] - e[1][2] * e[2][1]) -
          e[0][1] * (e[1][0] * e[2][2] - e[1][2] * e[2][0]) +
          e[0][2] * (e[1][0] * e[2][1] - e[1][1] * e[2][0])) /
         6.0;
}

double volume(const SlabMesh& s) {
  double sum = 0;
  for (size_t t = 0; t < s.tetCount(); ++t) sum += tetVolume(s, t);
  return sum;
}

// Area of the boundary faces on the bottom (top = false) or top plane.
double planeArea(const SlabMesh& s, bool top) {
  const float z = top ? s.z_top : s.z_bottom;
  double area = 0;
  for (const BoundaryFace& f : extractBoundary(toTetMesh(s))) {
    bool on = true;
    for (uint32_t v : f.v) on = on && s.positions[3 * size_t(v) + 2] == z;
    if (!on) continue;
    double q[3][2];
    for (size_t k = 0; k < 3; ++k) {
      q[k][0] = double(s.positions[3 * size_t(f.v[k])]);
      q[k][1] = double(s.positions[3 * size_t(f.v[k]) + 1]);
    }
    area += 0.5 * std::fabs((q[1][0] - q[0][0]) * (q[2][1] - q[0][1]) -
                            (q[2][0] - q[0][0]) * (q[1][1] - q[0][1]));
  }
  return area;
}

size_t fallbackCount(const HoleFillingStats& stats) {
  size_t n = 0;
  for (const auto& entry : stats.fallbacks) n += entry.second;
  return n;
}

std::string fallbackText(const HoleFillingStats& stats) {
  std::string text;
  for (const auto& entry : stats.fallbacks) {
    text += entry.first + " x" + std::to_string(entry.second) + "; ";
  }
  return text;
}

// Everything fillSlab promises about its output, against its input.
void requireFilledSlab(const SlabMesh& in, const SlabMesh& out, const CoreGrid& grid,
                       const HoleFillingStats& stats) {
  const TetMesh mesh = toTetMesh(out);
  test::requireValidTetMesh(mesh);
  const MeshReport before = checkTetMesh(toTetMesh(in)), after = checkTetMesh(mesh);
  REQUIRE(after.layers.layered);
  REQUIRE(after.layers.planes.size() == 2);
  CHECK(after.components == before.components);
  CHECK(after.boundary_components == before.boundary_components);
  CHECK(after.genus == before.genus);
  REQUIRE(out.input_vertex.size() == out.vertexCount());
  REQUIRE(out.vertex_plane.size() == out.vertexCount());
  REQUIRE(out.vertex_flags.size() == out.vertexCount());
  for (size_t v = 0; v < out.vertexCount(); ++v) {
    const float z = out.positions[3 * v + 2];
    REQUIRE((z == out.z_bottom || z == out.z_top));
    CHECK(out.vertex_plane[v] == (z == out.z_top ? in.top_plane : in.bottom_plane));
    if (out.vertex_flags[v] & kSlabVertexCore) CHECK(out.input_vertex[v] == kNoInputVertex);
  }
  // Same solid: the lateral surface stays, the interior is re-tetrahedralised.
  const double v_in = volume(in), v_out = volume(out);
  CHECK(std::fabs(v_out - v_in) <= 1e-9 * v_in);
  for (bool top : {false, true}) {
    const double a_in = planeArea(in, top), a_out = planeArea(out, top);
    CHECK(std::fabs(a_out - a_in) <= 1e-9 * a_in);
  }
  // Core vertices of a cell core sit on the grid, bit for bit.
  if (stats.core_cells > 0) {
    size_t on_grid = 0;
    for (size_t v = 0; v < out.vertexCount(); ++v) {
      if (!(out.vertex_flags[v] & kSlabVertexCore)) continue;
      const bool x = std::binary_search(grid.xs.begin(), grid.xs.end(), out.positions[3 * v]);
      const bool y = std::binary_search(grid.ys.begin(), grid.ys.end(), out.positions[3 * v + 1]);
      on_grid += (x && y) ? 1 : 0;
    }
    CHECK(on_grid >= 8);
  }
  CHECK(stats.core_tets == 6 * stats.core_cells + 3 * stats.wall_notches);
}

struct Filled {
  SlabMesh mesh;
  HoleFillingStats stats;
  CoreGrid grid;
};

Filled fill(const SlabMesh& slab, double h, const HoleFillingOptions& options = {}) {
  auto grid = makeCoreGrid(toTetMesh(slab), h);
  REQUIRE(grid.isOk());
  Filled f;
  f.grid = *grid;
  auto out = fillSlab(slab, f.grid, options, &f.stats);
  REQUIRE(out.isOk());
  f.mesh = std::move(out).value();
  INFO("fallbacks: " << fallbackText(f.stats));
  requireFilledSlab(slab, f.mesh, f.grid, f.stats);
  // Tets: filled components give core + ring tets, the others keep theirs.
  CHECK(f.mesh.tetCount() >= f.stats.core_tets + f.stats.ring_tets);
  if (f.stats.components_filled == f.stats.components) {
    CHECK(f.mesh.tetCount() == f.stats.core_tets + f.stats.ring_tets);
  }
  CHECK(f.stats.components_filled + fallbackCount(f.stats) == f.stats.components);
  return f;
}

void printStats(const char* name, double h, const Filled& f, size_t in_tets) {
  std::printf(
      "hole_filling %-14s h=%4.1f: %zu/%zu filled, core cells %zu, rings %zu, units %zu, "
      "pentahedra %zu, notches %zu, exc T1 %zu T0 %zu, degenerate %zu, flips %zu, split %zu, relaxed %zu, "
      "tets %zu -> %zu (core %zu ring %zu)%s%s\n",
      name, h, f.stats.components_filled, f.stats.components, f.stats.core_cells, f.stats.rings,
      f.stats.units, f.stats.pentahedra, f.stats.wall_notches, f.stats.exception_t1, f.stats.exception_t0,
      f.stats.degenerate_cores, f.stats.flips, f.stats.split_advances, f.stats.relaxed_rings,
      in_tets, f.mesh.tetCount(), f.stats.core_tets, f.stats.ring_tets,
      f.stats.fallbacks.empty() ? "" : ", fallbacks: ", fallbackText(f.stats).c_str());
}

bool sameMesh(const SlabMesh& a, const SlabMesh& b) {
  return a.positions == b.positions && a.tets == b.tets && a.input_vertex == b.input_vertex &&
         a.vertex_flags == b.vertex_flags && a.vertex_plane == b.vertex_plane;
}

// A slanted slab made by hand: bottom n-gon of radius `big`, top m-gon of radius `small` rotated
// by phi, the lateral band by merging the two loops by angle; the tets are those of a sweep
// around the vertical segment through the centre (vertices cb, ct): a T1-tet (3 bottom vertices)
// per T0-triangle, a T0-tet per T1-triangle, a T2-tet at every change of triangle type.
SlabMesh frustumSlab(int n, double big, int m, double small, double phi, float z_top) {
  SlabMesh s;
  s.bottom_plane = 0;
  s.top_plane = 1;
  s.z_bottom = 0;
  s.z_top = z_top;
  const double kPi = 3.14159265358979323846;
  const double b_start = 0.1;
  // The top loop starts at its last vertex at or before the bottom's first, by angle.
  double t_start = phi;
  while (t_start > b_start) t_start -= 2 * kPi / m;
  while (t_start + 2 * kPi / m <= b_start) t_start += 2 * kPi / m;
  std::vector<uint32_t> b, t;
  for (int k = 0; k < n; ++k) {
    const double a = b_start + 2 * kPi * k / n;
    b.push_back(s.addVertex({float(big * std::cos(a)), float(big * std::sin(a)), 0.0f}, 0));
  }
  for (int k = 0; k < m; ++k) {
    const double a = t_start + 2 * kPi * k / m;
    t.push_back(s.addVertex({float(small * std::cos(a)), float(small * std::sin(a)), z_top}, 1));
  }
  for (size_t v = 0; v < s.vertexCount(); ++v) s.input_vertex[v] = uint32_t(v);
  const uint32_t cb = s.addVertex({0.0f, 0.0f, 0.0f}, 0, uint32_t(n + m));
  const uint32_t ct = s.addVertex({0.0f, 0.0f, z_top}, 1, uint32_t(n + m + 1));
  auto flip = [&](uint32_t p0, uint32_t p1, int from) {
    if (from == 0) {
      s.tets.insert(s.tets.end(), {p0, cb, p1, ct});  // D_a -> D_b
    } else {
      s.tets.insert(s.tets.end(), {p0, cb, ct, p1});  // D_b -> D_a
    }
  };
  size_t i = 0, j = 0;
  int first = -1, last = -1;
  while (i < size_t(n) || j < size_t(m)) {
    const double next_b = b_start + 2 * kPi * double(i + 1) / n;
    const double next_t = t_start + 2 * kPi * double(j + 1) / m;
    const int type = (j == size_t(m) || (i < size_t(n) && next_b < next_t)) ? 0 : 1;
    const uint32_t p0 = b[i % size_t(n)], p1 = t[j % size_t(m)];
    if (first < 0) first = type;
    if (last >= 0 && last != type) flip(p0, p1, last);
    if (type == 0) {
      s.tets.insert(s.tets.end(), {p0, cb, p1, b[(i + 1) % size_t(n)]});
      ++i;
    } else {
      s.tets.insert(s.tets.end(), {p0, ct, p1, t[(j + 1) % size_t(m)]});
      ++j;
    }
    last = type;
  }
  if (last != first) flip(b[0], t[0], last);
  return s;
}

LateralBand typedBand(const std::vector<int>& types) {
  LateralBand band;
  for (int type : types) {
    LateralTriangle t;
    t.t0 = type == 0;
    band.triangles.push_back(t);
  }
  return band;
}

}  // namespace

TEST_CASE("hole_filling: triangle-set units and the rest of Fig. 9", "[hole_filling]") {
  // T0 T0 T1 | T1 T0 | T1 T1 T1: two units, three T1-triangles left (Fig. 9a).
  const LateralBand band = typedBand({0, 0, 1, 1, 0, 1, 1, 1});
  std::vector<size_t> rest;
  const std::vector<TriangleSetUnit> units = triangleSetUnits(band, &rest);
  REQUIRE(units.size() == 2);
  CHECK(units[0].first == 0);
  CHECK(units[0].count == 3);
  CHECK(units[0].t0_run);
  CHECK(units[1].first == 3);
  CHECK(units[1].count == 2);
  CHECK_FALSE(units[1].t0_run);
  CHECK(rest == std::vector<size_t>{5, 6, 7});

  // The start is the first T0 after a T1 (here index 3); the unit wraps around the band's end.
  const LateralBand shifted = typedBand({0, 1, 1, 0, 0, 0});
  const std::vector<TriangleSetUnit> wrapped = triangleSetUnits(shifted, &rest);
  REQUIRE(wrapped.size() == 1);
  CHECK(wrapped[0].first == 3);
  CHECK(wrapped[0].count == 5);  // T0 T0 T0 T0 T1: indices 3, 4, 5, 0, 1
  CHECK(wrapped[0].t0_run);
  CHECK(rest == std::vector<size_t>{2});  // one T1 left (Fig. 9a)

  // From an arbitrary start the rest can be T0-triangles (Fig. 9b).
  const LateralBand any = typedBand({0, 1, 0, 0});
  const std::vector<TriangleSetUnit> from1 = triangleSetUnitsFrom(any, 1, &rest);
  REQUIRE(from1.size() == 1);
  CHECK(from1[0].first == 1);
  CHECK(from1[0].count == 2);  // T1 closed by T0
  CHECK_FALSE(from1[0].t0_run);
  CHECK(rest == std::vector<size_t>{3, 0});
  // From the header's start (index 2) the same band is one unit and no rest.
  const std::vector<TriangleSetUnit> own = triangleSetUnits(any, &rest);
  REQUIRE(own.size() == 1);
  CHECK(own[0].first == 2);
  CHECK(own[0].count == 4);
  CHECK(rest.empty());

  // No T0 after a T1: no unit, everything is rest.
  const std::vector<TriangleSetUnit> none = triangleSetUnits(typedBand({0, 0, 0}), &rest);
  CHECK(none.empty());
  CHECK(rest == std::vector<size_t>{0, 1, 2});
}

TEST_CASE("hole_filling: eq. 4-5 distances on hand-computed numbers", "[hole_filling]") {
  SlabMesh s;
  s.z_bottom = 0;
  s.z_top = 2;
  // Triangle A in the plane y = 0; triangle B in the plane x + y = 4.
  const uint32_t a0 = s.addVertex({0, 0, 0}, 0), a1 = s.addVertex({2, 0, 0}, 0),
                 a2 = s.addVertex({0, 0, 2}, 1);
  const uint32_t b0 = s.addVertex({4, 0, 0}, 0), b1 = s.addVertex({0, 4, 0}, 0),
                 b2 = s.addVertex({0, 4, 2}, 1);
  LateralBand band;
  LateralTriangle ta, tb;
  ta.v = {a0, a1, a2};
  tb.v = {b0, b1, b2};
  band.triangles = {ta, tb};
  TriangleSetUnit unit;
  unit.first = 0;
  unit.count = 2;
  const double m0[3] = {1, 3, 1};  // A: 3^2 = 9; B: (1 + 3 - 4)^2 / 2 = 0
  const double m1[3] = {0, 0, 5};  // A: 0; B: (0 + 0 - 4)^2 / 2 = 8
  CHECK(pointUnitDistance(s, band, unit, m0) == Approx(9.0).epsilon(1e-12));
  CHECK(pointUnitDistance(s, band, unit, m1) == Approx(8.0).epsilon(1e-12));
  CHECK(arrisUnitDistance(s, band, unit, m0, m1) == Approx(9.0).epsilon(1e-12));
  // The unit of B alone (wrapping from index 1): m0 lies on its plane.
  unit.first = 1;
  unit.count = 1;
  CHECK(pointUnitDistance(s, band, unit, m0) == Approx(0.0).margin(1e-12));
  CHECK(arrisUnitDistance(s, band, unit, m0, m1) == Approx(8.0).epsilon(1e-12));
  const double far[3] = {10, 10, 0};  // (10 + 10 - 4)^2 / 2 = 128
  CHECK(arrisUnitDistance(s, band, unit, far, m0) == Approx(128.0).epsilon(1e-12));
}

TEST_CASE("hole_filling: lateral bands of a disk and an annulus", "[hole_filling]") {
  const SlabMesh disk = diskSlab(12, 15, 15, 30);
  auto bands = lateralBands(disk);
  REQUIRE(bands.isOk());
  REQUIRE(bands->size() == 1);
  const LateralBand& band = (*bands)[0];
  CHECK_FALSE(band.hole);
  size_t t0 = 0;
  for (const LateralTriangle& t : band.triangles) t0 += t.t0 ? 1 : 0;
  CHECK(band.bottom_loop.size() == t0);
  CHECK(band.top_loop.size() == band.triangles.size() - t0);
  // Consecutive triangles share a lateral edge; T0 bases on the bottom, T1 bases on the top.
  for (size_t k = 0; k < band.triangles.size(); ++k) {
    const LateralTriangle& t = band.triangles[k];
    const float zb = t.t0 ? disk.z_bottom : disk.z_top;
    CHECK(disk.positions[3 * t.v[0] + 2] == zb);
    CHECK(disk.positions[3 * t.v[1] + 2] == zb);
    CHECK(disk.positions[3 * t.v[2] + 2] != zb);
    const LateralTriangle& u = band.triangles[(k + 1) % band.triangles.size()];
    const std::array<uint32_t, 2> ahead = t.t0 ? std::array<uint32_t, 2>{t.v[1], t.v[2]}
                                               : std::array<uint32_t, 2>{t.v[2], t.v[0]};
    const std::array<uint32_t, 2> behind = u.t0 ? std::array<uint32_t, 2>{u.v[0], u.v[2]}
                                                : std::array<uint32_t, 2>{u.v[2], u.v[1]};
    CHECK(ahead == behind);
  }
  // Counter-clockwise seen from +z.
  double twice = 0;
  for (size_t k = 0; k < band.bottom_loop.size(); ++k) {
    const uint32_t a = band.bottom_loop[k], b = band.bottom_loop[(k + 1) % band.bottom_loop.size()];
    twice += double(disk.positions[3 * a]) * double(disk.positions[3 * b + 1]) -
             double(disk.positions[3 * b]) * double(disk.positions[3 * a + 1]);
  }
  CHECK(twice > 0);

  const SlabMesh ring = voxelSlab(30, 30, [](int64_t i, int64_t j) {
    const double x = double(i) + 0.5 - 15, y = double(j) + 0.5 - 15;
    return x * x + y * y <= 144 && x * x + y * y > 25;
  });
  auto ring_bands = lateralBands(ring);
  REQUIRE(ring_bands.isOk());
  REQUIRE(ring_bands->size() == 2);
  CHECK((*ring_bands)[0].hole != (*ring_bands)[1].hole);
}

TEST_CASE("hole_filling: a cone is not a band (its top contour is one vertex)", "[hole_filling]") {
  SlabMesh s;
  s.z_bottom = 0;
  s.z_top = 1;
  const uint32_t a = s.addVertex({0, 0, 0}, 0), b = s.addVertex({2, 0, 0}, 0),
                 c = s.addVertex({2, 2, 0}, 0), d = s.addVertex({0, 2, 0}, 0),
                 apex = s.addVertex({1, 1, 1}, 1);
  s.tets = {a, b, c, apex, a, c, d, apex};
  test::requireValidTetMesh(toTetMesh(s));
  auto bands = lateralBands(s);
  REQUIRE_FALSE(bands.isOk());
  CHECK(bands.status().code() == StatusCode::kUnreachable);
  auto grid = makeCoreGrid(toTetMesh(s), 0.5);
  REQUIRE(grid.isOk());
  HoleFillingStats stats;
  auto out = fillSlab(s, *grid, {}, &stats);
  REQUIRE(out.isOk());
  CHECK(out->tets == s.tets);
  CHECK(stats.components == 1);
  CHECK(stats.components_filled == 0);
  REQUIRE(stats.fallbacks.size() == 1);
  CHECK(stats.fallbacks[0].second == 1);
}

TEST_CASE("hole_filling: a slab off its planes is a caller error", "[hole_filling]") {
  SlabMesh s = diskSlab(4, 5, 5, 10);
  auto grid = makeCoreGrid(toTetMesh(s), 2);
  REQUIRE(grid.isOk());
  s.positions[2] = 0.25f * (s.z_bottom + 3 * s.z_top);
  auto out = fillSlab(s, *grid);
  REQUIRE_FALSE(out.isOk());
  CHECK(out.status().code() == StatusCode::kInvalidArgument);
  SlabMesh bad_index = diskSlab(4, 5, 5, 10);
  bad_index.tets[5] = uint32_t(bad_index.vertexCount());
  CHECK(fillSlab(bad_index, *grid).status().code() == StatusCode::kInvalidArgument);
}

TEST_CASE("hole_filling: a voxel disk gets a core and one ring", "[hole_filling]") {
  const SlabMesh disk = diskSlab(12, 15, 15, 30);
  for (double h : {2.0, 3.0, 5.0}) {
    INFO("h = " << h);
    const Filled f = fill(disk, h);
    printStats("disk r=12", h, f, disk.tetCount());
    CHECK(f.stats.components == 1);
    CHECK(f.stats.components_filled == 1);
    CHECK(f.stats.core_cells > 0);
    CHECK(f.stats.rings == 1);
    CHECK(f.stats.units > 0);
    CHECK(f.stats.pentahedra > 0);
    CHECK(f.stats.degenerate_cores == 0);
    CHECK(f.mesh.tetCount() < disk.tetCount());
  }
}

TEST_CASE("hole_filling: an annulus gets an outer ring and a hole ring", "[hole_filling]") {
  const SlabMesh ring = voxelSlab(30, 30, [](int64_t i, int64_t j) {
    const double x = double(i) + 0.5 - 15, y = double(j) + 0.5 - 15;
    return x * x + y * y <= 144 && x * x + y * y > 16;
  });
  const Filled f = fill(ring, 2.0);
  printStats("annulus 4..12", 2.0, f, ring.tetCount());
  CHECK(f.stats.components_filled == 1);
  CHECK(f.stats.rings == 2);
  CHECK(f.stats.units > 0);
  CHECK(f.stats.pentahedra > 0);
  // At h = 3 the core does not surround the hole: the ring would hold it, the slab is kept.
  const Filled coarse = fill(ring, 3.0);
  printStats("annulus 4..12", 3.0, coarse, ring.tetCount());
  CHECK(coarse.stats.components_filled == 0);
  REQUIRE(coarse.stats.fallbacks.size() == 1);
  CHECK(coarse.stats.fallbacks[0].first == "a hole of the slab between the core and the surface");
  CHECK(sameMesh(coarse.mesh, ring));
}

TEST_CASE("hole_filling: L shape, two disks, comb and a small blob", "[hole_filling]") {
  const SlabMesh ell = voxelSlab(26, 26, [](int64_t i, int64_t j) {
    return i >= 1 && j >= 1 && i < 25 && j < 25 && (i < 12 || j < 12);
  });
  for (double h : {2.0, 3.0, 5.0}) {
    const Filled f = fill(ell, h);
    printStats("L 24x24", h, f, ell.tetCount());
    CHECK(f.stats.components_filled == 1);
  }
  const SlabMesh two = voxelSlab(34, 16, [](int64_t i, int64_t j) {
    const double y = double(j) + 0.5 - 8;
    const double x1 = double(i) + 0.5 - 8, x2 = double(i) + 0.5 - 26;
    return x1 * x1 + y * y <= 49 || x2 * x2 + y * y <= 36;
  });
  for (double h : {2.0, 3.0}) {
    const Filled f = fill(two, h);
    printStats("two disks", h, f, two.tetCount());
    CHECK(f.stats.components == 2);
    CHECK(f.stats.components_filled == 2);
    CHECK(f.stats.rings == 2);
  }
  // Comb: a spine with five teeth two voxels wide; reported, whatever it gives, and valid.
  const SlabMesh comb = voxelSlab(24, 20, [](int64_t i, int64_t j) {
    if (i < 1 || i >= 23 || j < 1 || j >= 19) return false;
    return j < 7 || (i - 1) % 4 < 2;
  });
  for (double h : {2.0, 3.0}) {
    const Filled f = fill(comb, h);
    printStats("comb", h, f, comb.tetCount());
    CHECK(f.stats.components == 1);
  }
  // A 3 x 3 blob: no cell fits, the core is one arris.
  const SlabMesh blob = voxelSlab(5, 5, [](int64_t i, int64_t j) {
    return i >= 1 && j >= 1 && i < 4 && j < 4;
  });
  const Filled f = fill(blob, 3.0);
  printStats("blob 3x3", 3.0, f, blob.tetCount());
  CHECK(f.stats.core_cells == 0);
  CHECK(f.stats.components_filled == 1);
  CHECK(f.stats.degenerate_cores == 1);
  CHECK(f.stats.pentahedra == 0);
  size_t core_vertices = 0;
  for (uint8_t flags : f.mesh.vertex_flags) core_vertices += (flags & kSlabVertexCore) ? 1 : 0;
  CHECK(core_vertices == 2);
}

TEST_CASE("hole_filling: a slanted frustum, with a cell core and with a single arris",
          "[hole_filling]") {
  const SlabMesh frustum = frustumSlab(9, 10.0, 7, 6.0, 0.35, 3.0f);
  test::requireValidTetMesh(toTetMesh(frustum));
  auto bands = lateralBands(frustum);
  REQUIRE(bands.isOk());
  REQUIRE(bands->size() == 1);
  CHECK(bands->front().bottom_loop.size() == 9);
  CHECK(bands->front().top_loop.size() == 7);
  // Coned from its contours, every tet of this slab is a border tet: no paper C-cell.
  const Filled paper = fill(frustum, 1.0);
  CHECK(paper.stats.core_cells == 0);
  CHECK(paper.stats.degenerate_cores == 1);
  HoleFillingOptions clear;
  clear.cell_rule = CoreCellRule::kClearOfLateralSurface;
  const Filled f = fill(frustum, 2.5, clear);
  printStats("frustum 9/7", 2.5, f, frustum.tetCount());
  CHECK(f.stats.components_filled == 1);
  CHECK(f.stats.core_cells > 0);
  CHECK(f.stats.units > 0);
  CHECK(f.stats.pentahedra > 0);
  // Finer cores: the staircase wall is too fine for the 9 / 7 contour vertices to see it all
  // (notch prisms are refused near the slanted surface): valid output either way, reported.
  for (double h : {1.0, 1.5}) {
    const Filled fine = fill(frustum, h, clear);
    printStats("frustum 9/7", h, fine, frustum.tetCount());
  }
  const Filled single = fill(frustum, 30.0);
  printStats("frustum 9/7", 30.0, single, frustum.tetCount());
  CHECK(single.stats.degenerate_cores == 1);
  CHECK(single.stats.components_filled == 1);
  CHECK(single.stats.units > 0);
  // Around one arris every T0 / T1 triangle is one tet, plus one T2 per change of type at most.
  CHECK(single.stats.ring_tets <= 2 * frustum.tetCount());
}

TEST_CASE("hole_filling: the output is deterministic and stats add up over calls",
          "[hole_filling]") {
  const SlabMesh ring = voxelSlab(30, 30, [](int64_t i, int64_t j) {
    const double x = double(i) + 0.5 - 15, y = double(j) + 0.5 - 15;
    return x * x + y * y <= 144 && x * x + y * y > 16;
  });
  auto grid = makeCoreGrid(toTetMesh(ring), 2.0);
  REQUIRE(grid.isOk());
  HoleFillingStats stats;
  auto a = fillSlab(ring, *grid, {}, &stats);
  auto b = fillSlab(ring, *grid, {}, &stats);
  REQUIRE(a.isOk());
  REQUIRE(b.isOk());
  CHECK(sameMesh(*a, *b));
  CHECK(stats.components == 2);
  CHECK(stats.rings == 4);
  // No clearance keeps at least as many cells.
  HoleFillingOptions tight;
  tight.core_clearance = 0;
  HoleFillingStats tight_stats;
  auto c = fillSlab(ring, *grid, tight, &tight_stats);
  REQUIRE(c.isOk());
  CHECK(tight_stats.core_cells >= stats.core_cells / 2);
  CHECK(tight_stats.core_cells_cleared == 0);
}

TEST_CASE("hole_filling: one layer of the liver CT", "[hole_filling][data]") {
  const VoxelMeshResult* voxels = test::liverVoxelMesh({12, 12, 5});
  if (!voxels) return;
  auto model = analyzeLayeredModel(voxels->mesh);
  REQUIRE(model.isOk());
  const double voxel = voxels->stats.voxel_size[0];
  for (size_t layer : {size_t(5), model->layerCount() / 2}) {
    LayerSlab one;
    one.first_layer = layer;
    one.layer_count = 1;
    auto slab = extractSlab(voxels->mesh, *model, one);
    REQUIRE(slab.isOk());
    for (double factor : {2.0, 3.0, 5.0}) {
      INFO("layer " << layer << ", h = " << factor << " voxels");
      auto grid = makeCoreGrid(voxels->mesh, factor * voxel);
      REQUIRE(grid.isOk());
      HoleFillingStats stats;
      auto out = fillSlab(*slab, *grid, {}, &stats);
      REQUIRE(out.isOk());
      INFO("fallbacks: " << fallbackText(stats));
      requireFilledSlab(*slab, *out, *grid, stats);
      Filled f;
      f.mesh = *out;
      f.stats = stats;
      char name[32];
      std::snprintf(name, sizeof(name), "liver layer %zu", layer);
      printStats(name, factor, f, slab->tetCount());
    }
  }
}

TEST_CASE("hole_filling: pocket moves cut off notches no wall point sees", "[hole_filling]") {
  // A plus sign of arms three voxels wide: at h = 2 the core sits in the centre and the arms'
  // far corners face away from it; the sweep cuts them off with pocket tets.
  const SlabMesh plus = voxelSlab(23, 23, [](int64_t i, int64_t j) {
    const bool arm_x = j >= 10 && j < 13 && i >= 1 && i < 22;
    const bool arm_y = i >= 10 && i < 13 && j >= 1 && j < 22;
    const bool centre = i >= 7 && i < 16 && j >= 7 && j < 16;
    return arm_x || arm_y || centre;
  });
  const Filled f = fill(plus, 2.0);
  printStats("plus", 2.0, f, plus.tetCount());
  std::printf("  pockets %zu (%zu tets), arris paths %zu\n", f.stats.pockets, f.stats.pocket_tets,
              f.stats.arris_paths);
  CHECK(f.stats.components_filled == 1);
  CHECK(f.stats.pockets > 0);
  CHECK(f.stats.pocket_tets >= f.stats.pockets);
  CHECK(f.stats.pocket_tets <= f.stats.ring_tets);
  CHECK(f.mesh.tetCount() < plus.tetCount());
}

TEST_CASE("hole_filling: a C-shaped slab without cells gets a path of arrises",
          "[hole_filling]") {
  // A C of bars two voxels thick: no single point sees both tips' inner sides.
  const SlabMesh c_shape = voxelSlab(14, 14, [](int64_t i, int64_t j) {
    if (i < 1 || j < 1 || i >= 13 || j >= 13) return false;
    return i < 3 || j < 3 || j >= 11;
  });
  const Filled f = fill(c_shape, 40.0);
  printStats("C shape", 40.0, f, c_shape.tetCount());
  std::printf("  pockets %zu (%zu tets), arris paths %zu\n", f.stats.pockets, f.stats.pocket_tets,
              f.stats.arris_paths);
  CHECK(f.stats.core_cells == 0);
  CHECK(f.stats.components_filled == 1);
  CHECK(f.stats.degenerate_cores == 1);
  CHECK(f.stats.arris_paths == 1);
  CHECK(f.stats.pentahedra >= 2);  // K - 1 path quads walked there and back: 2 (K - 1) quads
}

TEST_CASE("hole_filling: most components of the liver's one-layer slabs are filled",
          "[hole_filling][data]") {
  const VoxelMeshResult* voxels = test::liverVoxelMesh({12, 12, 5});
  if (!voxels) return;
  auto model = analyzeLayeredModel(voxels->mesh);
  REQUIRE(model.isOk());
  for (double h : {30.0}) {
    auto grid = makeCoreGrid(voxels->mesh, h);
    REQUIRE(grid.isOk());
    size_t components = 0, filled = 0;
    for (size_t layer = 0; layer < model->layerCount(); layer += 3) {
      LayerSlab one;
      one.first_layer = layer;
      one.layer_count = 1;
      auto slab = extractSlab(voxels->mesh, *model, one);
      REQUIRE(slab.isOk());
      HoleFillingStats stats;
      auto out = fillSlab(*slab, *grid, {}, &stats);
      REQUIRE(out.isOk());
      INFO("layer " << layer << ", h = " << h << " mm, fallbacks: " << fallbackText(stats));
      requireFilledSlab(*slab, *out, *grid, stats);
      components += stats.components;
      filled += stats.components_filled;
    }
    std::printf("hole_filling liver layers (every 3rd) h=%4.1f mm: %zu/%zu filled\n", h, filled,
                components);
    CHECK(double(filled) >= 0.85 * double(components));
  }
}

// Measurement (hidden): every one-layer slab of the liver at several core spacings (mm), the
// fraction of components filled and the fallback reasons.
TEST_CASE("measure: hole filling of every liver layer", "[.][hole_filling_measure]") {
  const VoxelMeshResult* voxels = test::liverVoxelMesh({12, 12, 5});
  if (!voxels) return;
  auto model = analyzeLayeredModel(voxels->mesh);
  REQUIRE(model.isOk());
  std::printf("voxel %g x %g x %g, %zu layers\n", voxels->stats.voxel_size[0],
              voxels->stats.voxel_size[1], voxels->stats.voxel_size[2], model->layerCount());
  size_t all_components = 0, all_filled = 0;
  for (double h : {2.0, 3.0, 5.0, 10.0, 20.0, 30.0}) {
    auto grid = makeCoreGrid(voxels->mesh, h);
    REQUIRE(grid.isOk());
    HoleFillingStats total;
    for (size_t layer = 0; layer < model->layerCount(); ++layer) {
      LayerSlab one;
      one.first_layer = layer;
      one.layer_count = 1;
      auto slab = extractSlab(voxels->mesh, *model, one);
      REQUIRE(slab.isOk());
      HoleFillingStats stats;
      auto out = fillSlab(*slab, *grid, {}, &stats);
      REQUIRE(out.isOk());
      INFO("layer " << layer << " h " << h << " fallbacks: " << fallbackText(stats));
      requireFilledSlab(*slab, *out, *grid, stats);
      std::printf("  h=%4.1f layer %2zu: %zu/%zu %s\n", h, layer, stats.components_filled,
                  stats.components, fallbackText(stats).c_str());
      total.components += stats.components;
      total.components_filled += stats.components_filled;
      for (const auto& e : stats.fallbacks) {
        for (size_t k = 0; k < e.second; ++k) {
          bool found = false;
          for (auto& t : total.fallbacks) {
            if (t.first == e.first) {
              ++t.second;
              found = true;
            }
          }
          if (!found) total.fallbacks.push_back({e.first, 1});
        }
      }
    }
    std::printf("h=%4.1f: %zu/%zu filled; %s\n", h, total.components_filled, total.components,
                fallbackText(total).c_str());
    all_components += total.components;
    all_filled += total.components_filled;
  }
  std::printf("all: %zu/%zu filled\n", all_filled, all_components);
}
// One layer of the liver (downsampled by `d` x `d` x 5) as a one-layer slab, filled with cells
// of `h` mm: the slab, the grid, the result and its stats.
struct LiverLayerFill {
  SlabMesh slab;
  CoreGrid grid;
  SlabMesh out;
  HoleFillingStats stats;
};
std::optional<LiverLayerFill> fillLiverLayer(int d, size_t layer, double h) {
  const VoxelMeshResult* voxels = test::liverVoxelMesh({d, d, 5});
  if (!voxels) return std::nullopt;
  auto model = analyzeLayeredModel(voxels->mesh);
  REQUIRE(model.isOk());
  auto grid = makeCoreGrid(voxels->mesh, h);
  REQUIRE(grid.isOk());
  LayerSlab one;
  one.first_layer = layer;
  one.layer_count = 1;
  auto slab = extractSlab(voxels->mesh, *model, one);
  REQUIRE(slab.isOk());
  LiverLayerFill f{*slab, *grid, {}, {}};
  auto out = fillSlab(f.slab, f.grid, {}, &f.stats);
  REQUIRE(out.isOk());
  f.out = std::move(out).value();
  return f;
}

TEST_CASE(
    "hole_filling: a liver ring no sweep from its first unit fills is swept from another "
    "start",
    "[hole_filling][data]") {
  // The liver at 4 x 4 x 5, its third layer as a one-layer slab: from the band's first unit no
  // order of moves keeps every tet positive (every window, every start arris), so before the
  // other starts were tried the whole component fell back.
  const auto f = fillLiverLayer(4, 2, 3.0);
  if (!f) return;
  INFO("fallbacks: " << fallbackText(f->stats));
  CHECK(f->stats.components == 1);
  CHECK(f->stats.components_filled == 1);
  CHECK(f->stats.moved_start_rings == 1);
  CHECK(f->stats.relaxed_rings >= 1);
  CHECK(fallbackCount(f->stats) == 0);
  requireFilledSlab(f->slab, f->out, f->grid, f->stats);
}
TEST_CASE(
    "hole_filling: a liver layer whose core falls apart in two pieces gets one wall "
    "through a corridor",
    "[hole_filling][data]") {
  // The liver at 12 x 12 x 5, its seventh layer as a one-layer slab, cells of 5 mm: the core
  // has two 4-connected pieces and the ring around the larger one cannot be swept (the other
  // lobe is out of its sight). Before the corridors the component got a degenerate core.
  const auto f = fillLiverLayer(12, 6, 5.0);
  if (!f) return;
  INFO("fallbacks: " << fallbackText(f->stats));
  CHECK(f->stats.components == 1);
  CHECK(f->stats.components_filled == 1);
  CHECK(f->stats.bridged_cores == 1);
  CHECK(f->stats.bridged_pieces >= 1);
  CHECK(f->stats.degenerate_cores == 0);
  CHECK(f->stats.rings == 1);
  CHECK(f->stats.core_tets >= 6 * f->stats.core_cells);
  CHECK(fallbackCount(f->stats) == 0);
  requireFilledSlab(f->slab, f->out, f->grid, f->stats);
}
