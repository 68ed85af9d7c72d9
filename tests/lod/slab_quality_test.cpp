// Tests of the slab quality pass (lod/src/slab_quality.cpp): flips and edge removals inside a slab
// raise its worst dihedral angles and change nothing else (vertices, boundary triangles, volume,
// validity), deterministically; and the dihedral angle function against known tets.
#include "../../lod/src/slab_quality.h"

#include <algorithm>
#include <array>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <set>

#include "liver_fixture.h"
#include "mesh_asserts.h"
#include "tetlod/lod/hex_core.h"
#include "tetlod/lod/hole_filling.h"
#include "tetlod/lod/layered_model.h"
#include "tetlod/lod/mesh_check.h"
#include "tetlod/lod/slab_mesh.h"
#include "tetlod/lod/surface_simplification.h"

using namespace tetlod;
using namespace tetlod::lod;

namespace {

size_t tetsBelow(const SlabMesh& slab, double deg);

// Three layers of the liver at 12 x 12 x 5 as one slab, its intermediate vertices removed by
// collapses and its interior rebuilt by the core and the ring fill (core spacing 30 mm): of
// the slabs removeIntermediateVertices layers, the one with the most tets below 10 degrees
// (the first on ties).
SlabMesh collapsedSlab() {
  const VoxelMeshResult* liver = test::liverVoxelMesh({12, 12, 5});
  if (!liver) return {};
  auto model = analyzeLayeredModel(liver->mesh);
  REQUIRE(model.isOk());
  auto grid = makeCoreGrid(liver->mesh, 30.0);
  REQUIRE(grid.isOk());
  SlabMesh worst;
  size_t worst_bad = 0;
  for (size_t first = 0; first + 3 <= model->tets_per_layer.size(); ++first) {
    LayerSlab slab;
    slab.first_layer = first;
    slab.layer_count = 3;
    for (size_t l = first; l < first + 3; ++l) slab.input_tets += model->tets_per_layer[l];
    if (slab.input_tets == 0) continue;
    auto extracted = extractSlab(liver->mesh, *model, slab, 0);
    REQUIRE(extracted.isOk());
    if (!removeIntermediateVertices(*extracted, {}, nullptr).isOk()) continue;
    auto filled = fillSlab(*extracted, *grid);
    if (!filled) continue;
    const size_t bad = tetsBelow(*filled, 10);
    if (bad > worst_bad) {
      worst_bad = bad;
      worst = std::move(*filled);
    }
  }
  REQUIRE(worst_bad > 0);
  return worst;
}

std::set<std::array<uint32_t, 3>> boundaryTriangles(const TetMesh& mesh) {
  std::set<std::array<uint32_t, 3>> out;
  for (const BoundaryFace& f : extractBoundary(mesh)) {
    // Rotated so the smallest index comes first (orientation kept).
    std::array<uint32_t, 3> v = f.v;
    std::rotate(v.begin(), std::min_element(v.begin(), v.end()), v.end());
    out.insert(v);
  }
  return out;
}

/// The smallest dihedral angle of every tet, increasing.
std::vector<double> sortedQualities(const SlabMesh& slab) {
  std::vector<double> q;
  for (size_t t = 0; t < slab.tetCount(); ++t) {
    double p[4][3];
    for (int k = 0; k < 4; ++k)
      for (int j = 0; j < 3; ++j) p[k][j] = slab.positions[3 * size_t(slab.tets[4 * t + k]) + j];
    q.push_back(detail::minDihedralDeg(p[0], p[1], p[2], p[3]));
  }
  std::sort(q.begin(), q.end());
  return q;
}

size_t tetsBelow(const SlabMesh& slab, double deg) {
  const std::vector<double> q = sortedQualities(slab);
  return size_t(std::lower_bound(q.begin(), q.end(), deg) - q.begin());
}

}  // namespace

TEST_CASE("slab_quality: dihedral angles of known tets") {
  const double o[3] = {0, 0, 0}, x[3] = {1, 0, 0}, y[3] = {0, 1, 0}, z[3] = {0, 0, 1};
  // The corner tet: three right angles at the axes, arccos(1/sqrt(3)) = 54.74 at the far edges.
  CHECK(detail::minDihedralDeg(o, x, y, z) == Approx(54.7356).margin(1e-3));
  // The regular tet: arccos(1/3) = 70.53 everywhere.
  const double a[3] = {1, 1, 1}, b[3] = {1, -1, -1}, c[3] = {-1, 1, -1}, d[3] = {-1, -1, 1};
  CHECK(detail::minDihedralDeg(a, b, c, d) == Approx(70.5288).margin(1e-3));
  // A flat one.
  const double e[3] = {0.5, 0.5, 0};
  CHECK(detail::minDihedralDeg(o, x, y, e) == Approx(0).margin(1e-9));
}

TEST_CASE("slab_quality: the smallest dihedral angle agrees with all six arc tangents") {
  // The function picks the smallest angle by comparing cotangents and takes one arc tangent; the
  // reference takes all six. Random tets, needles, flat ones and repeated points, seeded.
  auto reference = [](const double* p[4]) {
    double best = 180;
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j) {
        int k = 0;
        while (k == i || k == j) ++k;
        const int l = 6 - i - j - k;
        double e[3], u[3], w[3];
        for (int x = 0; x < 3; ++x) {
          e[x] = p[j][x] - p[i][x];
          u[x] = p[k][x] - p[i][x];
          w[x] = p[l][x] - p[i][x];
        }
        const double ee = e[0] * e[0] + e[1] * e[1] + e[2] * e[2];
        if (!(ee > 0)) return 0.0;
        const double ue = (u[0] * e[0] + u[1] * e[1] + u[2] * e[2]) / ee;
        const double we = (w[0] * e[0] + w[1] * e[1] + w[2] * e[2]) / ee;
        for (int x = 0; x < 3; ++x) {
          u[x] -= ue * e[x];
          w[x] -= we * e[x];
        }
        const double cr[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2],
                              u[0] * w[1] - u[1] * w[0]};
        const double s = std::sqrt(cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2]);
        const double c = u[0] * w[0] + u[1] * w[1] + u[2] * w[2];
        best = std::min(best, std::atan2(s, c) * 180.0 / M_PI);
      }
    return best;
  };
  uint64_t state = 12345;
  auto uniform = [&] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return double(state >> 11) / double(1ull << 53);
  };
  size_t tiny = 0;
  for (int n = 0; n < 100000; ++n) {
    double q[4][3];
    for (auto& v : q)
      for (double& x : v) x = uniform() * 2 - 1;
    const int kind = n % 5;
    if (kind == 1)  // flat: d in the plane of a, b, c, slightly off
      for (int x = 0; x < 3; ++x)
        q[3][x] = 0.3 * q[0][x] + 0.3 * q[1][x] + 0.4 * q[2][x] + 1e-9 * (uniform() - 0.5);
    if (kind == 2)  // a needle: b next to a
      for (int x = 0; x < 3; ++x) q[1][x] = q[0][x] + 1e-7 * (uniform() - 0.5);
    if (kind == 3)  // on a grid: right angles and ties
      for (auto& v : q)
        for (double& x : v) x = std::floor(x * 2);
    if (kind == 4 && n % 50 == 4)  // a repeated point
      for (int x = 0; x < 3; ++x) q[2][x] = q[1][x];
    const double* p[4] = {q[0], q[1], q[2], q[3]};
    const double want = reference(p);
    tiny += want < 1e-3;
    INFO("tet " << n << " (kind " << kind << ")");
    REQUIRE(detail::minDihedralDeg(p[0], p[1], p[2], p[3]) == Approx(want).margin(1e-12));
  }
  CHECK(tiny > 1000);  // the near-degenerate kinds were exercised
}

TEST_CASE(
    "slab_quality: flips raise the worst angles and keep the boundary, volume and "
    "validity") {
  SlabMesh slab = collapsedSlab();
  if (slab.tetCount() == 0) return;
  const TetMesh before = toTetMesh(slab);
  test::requireValidTetMesh(before);
  const size_t bad_before = tetsBelow(slab, 10);
  REQUIRE(bad_before > 0);
  const std::vector<double> quality_before = sortedQualities(slab);
  detail::SlabQualityStats stats;
  REQUIRE(detail::improveSlabQuality(slab, 20, 8, &stats).isOk());
  const TetMesh after = toTetMesh(slab);
  test::requireValidTetMesh(after);
  CHECK(stats.flips23 + stats.flips32 > 0);
  CHECK(stats.edge_removals > 0);
  // A 2-3 flip adds a tet, a 3-2 flip removes one.
  CHECK(after.tetCount() + stats.flips32 + stats.removal_old_tets ==
        before.tetCount() + stats.flips23 + stats.removal_new_tets);
  // An edge removal of k tets makes 2 (k - 2).
  CHECK(stats.removal_new_tets + 4 * stats.edge_removals == 2 * stats.removal_old_tets);
  CHECK(after.positions == before.positions);
  CHECK(boundaryTriangles(after) == boundaryTriangles(before));
  const MeshReport a = checkTetMesh(before), b = checkTetMesh(after);
  CHECK(b.tet_volume == Approx(a.tet_volume).epsilon(1e-9));
  CHECK(b.layers.planes == a.layers.planes);
  CHECK(stats.min_dihedral_after >= stats.min_dihedral_before);
  CHECK(b.dihedral_min == Approx(stats.min_dihedral_after).margin(1e-6));
  // Each flip replaces tets by ones whose smallest angle beats the old smallest, so the sorted
  // list of per-tet smallest angles grows lexicographically.
  const std::vector<double> quality_after = sortedQualities(slab);
  CHECK(std::lexicographical_compare(quality_before.begin(), quality_before.end(),
                                     quality_after.begin(), quality_after.end()));
  const size_t bad_after = tetsBelow(slab, 10);
  CHECK(bad_after <= bad_before);
  std::printf(
      "slab quality liver, 3 layers, planes %zu-%zu: %zu -> %zu tets below 10 deg, min %.3f -> "
      "%.3f, "
      "%zu 2-3 and %zu 3-2 flips, %zu edge removals\n",
      slab.bottom_plane, slab.top_plane, bad_before, bad_after, stats.min_dihedral_before,
      stats.min_dihedral_after, stats.flips23, stats.flips32, stats.edge_removals);
  // Deterministic.
  SlabMesh again = collapsedSlab();
  REQUIRE(detail::improveSlabQuality(again, 20, 8, nullptr).isOk());
  CHECK(again.tets == slab.tets);
}

TEST_CASE("slab_quality: a malformed slab is refused") {
  SlabMesh slab;
  slab.bottom_plane = 0;
  slab.top_plane = 1;
  slab.z_top = 1;
  slab.addVertex({0, 0, 0}, 0);
  slab.addVertex({1, 0, 0}, 0);
  slab.addVertex({0, 1, 0}, 0);
  slab.addVertex({0, 0, 1}, 1);
  slab.tets = {0, 2, 1, 3};  // inverted
  const auto st = detail::improveSlabQuality(slab, 20, 8, nullptr);
  CHECK(st.code() == StatusCode::kInvalidArgument);
  CHECK(st.message().find("tet 0") != std::string::npos);
}
