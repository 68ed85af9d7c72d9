// Tests for lod/src/sliver_smoothing.cpp: in-plane moves of sliver vertices that do not shape
// the boundary.
#include "tetlod/lod/sliver_smoothing.h"

#include <catch2/catch.hpp>
#include <cmath>

#include "liver_fixture.h"
#include "mesh_asserts.h"
#include "tetlod/lod/mesh_check.h"
#include "tetlod/lod/simplify_layered.h"
#include "tetlod/lod/surface_distance.h"

namespace lod = tetlod::lod;
namespace test = tetlod::test;
using tetlod::StatusCode;

namespace {

/// Vertices with a boundary triangle off their plane (those that shape the boundary).
std::vector<uint8_t> pinnedVertices(const lod::TetMesh& m) {
  std::vector<uint8_t> pinned(m.vertexCount(), 0);
  for (const lod::BoundaryFace& f : lod::extractBoundary(m)) {
    const float z0 = m.positions[3 * f.v[0] + 2], z1 = m.positions[3 * f.v[1] + 2],
                z2 = m.positions[3 * f.v[2] + 2];
    if (!(z0 == z1 && z1 == z2))
      for (uint32_t v : f.v) pinned[v] = 1;
  }
  return pinned;
}

/// What smoothing must keep: tets, planes, the boundary's vertices and shape, validity; and
/// the smallest angle must not drop.
void requireSmoothed(const lod::TetMesh& before, const lod::TetMesh& after,
                     const lod::SliverSmoothingStats& stats) {
  test::requireValidTetMesh(after);
  CHECK(after.tets == before.tets);
  REQUIRE(after.positions.size() == before.positions.size());
  const std::vector<uint8_t> pinned = pinnedVertices(before);
  for (size_t v = 0; v < before.vertexCount(); ++v) {
    CHECK(after.positions[3 * v + 2] == before.positions[3 * v + 2]);
    if (pinned[v]) {
      CHECK(after.positions[3 * v] == before.positions[3 * v]);
      CHECK(after.positions[3 * v + 1] == before.positions[3 * v + 1]);
    }
  }
  // The same boundary surface (caps keep their polygon).
  CHECK(lod::boundaryDistance(before, after).hausdorff < 1e-4);
  const lod::MeshReport b = lod::checkTetMesh(before), a = lod::checkTetMesh(after);
  CHECK(a.tet_volume == Approx(b.tet_volume).epsilon(1e-6));
  CHECK(a.dihedral_min >= b.dihedral_min - 1e-6);
  CHECK(stats.slivers_after <= stats.slivers_before);
  CHECK(stats.min_after_deg >= stats.min_before_deg);
  CHECK((stats.moves == 0) == (stats.vertices_moved == 0));
}

}  // namespace

TEST_CASE("sliver_smoothing: an interior vertex pushed next to a face is moved back") {
  // 2 x 2 x 2 cubes; the centre vertex (1, 1, 1) pushed towards x = 2 makes flat tets there.
  std::vector<std::array<int, 3>> cells;
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 2; ++i) cells.push_back({i, j, k});
  lod::TetMesh mesh = test::cubeCellsMesh(cells);
  size_t centre = mesh.vertexCount();
  for (size_t v = 0; v < mesh.vertexCount(); ++v)
    if (mesh.positions[3 * v] == 1 && mesh.positions[3 * v + 1] == 1 &&
        mesh.positions[3 * v + 2] == 1)
      centre = v;
  REQUIRE(centre < mesh.vertexCount());
  mesh.positions[3 * centre] = 1.9f;
  mesh.positions[3 * centre + 1] = 1.05f;
  test::requireValidTetMesh(mesh);
  const lod::TetMesh before = mesh;
  const double min_before = lod::checkTetMesh(before).dihedral_min;
  REQUIRE(min_before < 10);
  lod::SliverSmoothingStats stats;
  REQUIRE(lod::smoothLevelSlivers(mesh, {}, &stats).ok());
  requireSmoothed(before, mesh, stats);
  INFO("min dihedral " << min_before << " -> " << stats.min_after_deg);
  CHECK(stats.min_before_deg == Approx(min_before).margin(1e-6));
  CHECK(stats.slivers_before > 0);
  CHECK(stats.min_after_deg > min_before + 5);
  CHECK(mesh.positions[3 * centre] < 1.9f);  // back towards the middle
}

TEST_CASE("sliver_smoothing: a simplified liver level keeps its boundary and gains angle") {
#if defined(__SANITIZE_ADDRESS__)
  return;  // minutes under the sanitizers; the small cases run there
#endif
  const lod::LayeredLevel* level = test::liverLevelAsBuilt();  // one build, not smoothed
  if (!level) return;
  CHECK_FALSE(level->report.slivers_smoothed);
  lod::TetMesh smoothed = level->mesh;
  lod::SliverSmoothingStats stats;
  REQUIRE(lod::smoothLevelSlivers(smoothed, {}, &stats).ok());
  requireSmoothed(level->mesh, smoothed, stats);
  INFO(stats.slivers_before << " -> " << stats.slivers_after << " slivers, min "
                            << stats.min_before_deg << " -> " << stats.min_after_deg);
  CHECK(stats.moves > 0);
  CHECK(stats.slivers_after < stats.slivers_before);
  // The smallest angle never drops; since the sliver collapses the worst tet of this level is
  // one that no in-plane move raises, so it may stay.
  CHECK(stats.min_after_deg >= stats.min_before_deg);
  CHECK(stats.passes >= 1);
  CHECK(stats.passes <= 4);
  CHECK(stats.tries >= stats.moves);
  // Every pass run (no gain bound): at least as many moves, never more slivers than before.
  lod::TetMesh all_passes = level->mesh;
  lod::SliverSmoothingOptions every;
  every.min_pass_gain = 0;
  lod::SliverSmoothingStats every_stats;
  REQUIRE(lod::smoothLevelSlivers(all_passes, every, &every_stats).ok());
  requireSmoothed(level->mesh, all_passes, every_stats);
  CHECK(every_stats.passes >= stats.passes);
  CHECK(every_stats.moves >= stats.moves);
  CHECK(every_stats.slivers_after <= stats.slivers_before);
  lod::TetMesh again = level->mesh;
  REQUIRE(lod::smoothLevelSlivers(again, {}, nullptr).ok());
  CHECK(again.positions == smoothed.positions);  // deterministic
}

TEST_CASE("sliver_smoothing: options out of range get one clear error") {
  lod::TetMesh mesh = test::unitCubeMesh(2);
  const lod::TetMesh before = mesh;
  for (int bad = 0; bad < 4; ++bad) {
    lod::SliverSmoothingOptions options;
    if (bad == 0) options.target_deg = 0;
    if (bad == 1) options.target_deg = std::nan("");
    if (bad == 2) options.passes = -1;
    if (bad == 3) options.min_pass_gain = 1.5;
    INFO("case " << bad);
    const auto status = lod::smoothLevelSlivers(mesh, options, nullptr);
    CHECK(status.code() == StatusCode::kInvalidArgument);
    CHECK(status.message().find("sliver smoothing") != std::string::npos);
    CHECK(mesh.positions == before.positions);
  }
}

TEST_CASE("sliver_smoothing: a level with an inverted tet gets one clear error") {
  lod::TetMesh mesh = test::unitCubeMesh(2);
  const lod::TetMesh before = mesh;
  std::swap(mesh.tets[4 * 3], mesh.tets[4 * 3 + 1]);  // tet 3 inverted
  lod::TetMesh copy = mesh;
  auto status = lod::smoothLevelSlivers(mesh, {}, nullptr);
  CHECK(status.code() == StatusCode::kInvalidArgument);
  CHECK(status.message().find("tet 3") != std::string::npos);
  CHECK(mesh.positions == copy.positions);
}
