// Tests for lod/src/boundary_fitting.cpp: in-plane moves of a level's boundary vertices towards
// the input's boundary.
#include "tetlod/lod/boundary_fitting.h"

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

/// The 3 x 3 x 1 block of unit cubes.
lod::TetMesh block() {
  std::vector<std::array<int, 3>> cells;
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i) cells.push_back({i, j, 0});
  return test::cubeCellsMesh(cells);
}

/// Index of the vertex at (x, y, z).
size_t vertexAt(const lod::TetMesh& m, float x, float y, float z) {
  for (size_t v = 0; v < m.vertexCount(); ++v)
    if (m.positions[3 * v] == x && m.positions[3 * v + 1] == y && m.positions[3 * v + 2] == z)
      return v;
  FAIL("no vertex at " << x << ", " << y << ", " << z);
  return 0;
}

/// What fitting must keep: the tets, every vertex's plane, validity; and it must not move away.
void requireFitted(const lod::TetMesh& input, const lod::TetMesh& before, const lod::TetMesh& after,
                   const lod::BoundaryFittingStats& stats) {
  test::requireValidTetMesh(after);
  CHECK(after.tets == before.tets);
  CHECK(after.tet_labels == before.tet_labels);
  REQUIRE(after.positions.size() == before.positions.size());
  size_t moved = 0;
  for (size_t v = 0; v < before.vertexCount(); ++v) {
    CHECK(after.positions[3 * v + 2] == before.positions[3 * v + 2]);  // z: the same plane
    moved += after.positions[3 * v] != before.positions[3 * v] ||
             after.positions[3 * v + 1] != before.positions[3 * v + 1];
  }
  CHECK(moved <= stats.vertices_moved);  // a vertex may come back where it was
  CHECK((stats.moves == 0) == (stats.vertices_moved == 0));
  CHECK(stats.moves >= stats.vertices_moved);
  CHECK(stats.vertices_moved <= stats.movable_vertices);
  CHECK(stats.after_mm <= stats.before_mm);
  const lod::MeshReport in = lod::checkTetMesh(input);
  const lod::MeshReport out = lod::checkTetMesh(after);
  CHECK(out.components == in.components);
  CHECK(out.boundary_components == in.boundary_components);
  CHECK(out.layers.layered);
  // Moves never make a tet around the moved vertex worse than the floor or than it was.
  CHECK(out.dihedral_min >= std::min(lod::checkTetMesh(before).dihedral_min, 10.0) - 1e-9);
}

}  // namespace

TEST_CASE("boundary_fitting: a corner pulled in is moved back out") {
  const lod::TetMesh input = block();
  lod::TetMesh level = input;
  // The block's corner column (0, 0) pulled into the block on both planes.
  for (float z : {0.0f, 1.0f}) {
    const size_t v = vertexAt(level, 0, 0, z);
    level.positions[3 * v] = 0.4f;
    level.positions[3 * v + 1] = 0.2f;
  }
  test::requireValidTetMesh(level);
  const lod::TetMesh before = level;
  const double d0 = lod::boundaryDistance(input, level).hausdorff;
  REQUIRE(d0 > 0.3);  // the corner is |(0.4, 0.2)| x sin of the cut, about 0.36 away
  lod::BoundaryFittingOptions fit;
  fit.sample_spacing = 0.05;
  lod::BoundaryFittingStats stats;
  REQUIRE(lod::fitLevelBoundary(input, level, fit, &stats).ok());
  requireFitted(input, before, level, stats);
  const double d1 = lod::boundaryDistance(input, level).hausdorff;
  INFO("Hausdorff " << d0 << " -> " << d1 << ", " << stats.moves << " moves");
  CHECK(d1 < 0.25 * d0);
  // Only the two pulled vertices had anything to gain; the block's other corners stay exact.
  CHECK(stats.vertices_moved >= 2);
  for (float z : {0.0f, 1.0f}) {
    const size_t v = vertexAt(level, 3, 3, z);
    CHECK(level.positions[3 * v] == 3.0f);
    CHECK(level.positions[3 * v + 1] == 3.0f);
  }
}

TEST_CASE("boundary_fitting: an exact level is left as it is") {
  const lod::TetMesh input = block();
  lod::TetMesh level = input;
  lod::BoundaryFittingStats stats;
  REQUIRE(lod::fitLevelBoundary(input, level, {}, &stats).ok());
  CHECK(stats.moves == 0);
  CHECK(stats.before_mm < 1e-9);
  CHECK(level.positions == input.positions);
}

TEST_CASE("boundary_fitting: a simplified liver level comes closer, valid, the same twice") {
#if defined(__SANITIZE_ADDRESS__)
  return;  // minutes under the sanitizers; the small cases above run there
#endif
  const lod::VoxelMeshResult* liver = test::liverVoxelMesh({12, 12, 5});
  const lod::LayeredLevel* level = test::liverLevelAsBuilt();  // one build, not fitted
  if (!liver || !level) return;
  const double d0 = lod::boundaryDistance(liver->mesh, level->mesh).hausdorff;
  const lod::BoundaryFittingOptions fit;
  lod::TetMesh fitted = level->mesh;
  lod::BoundaryFittingStats stats;
  REQUIRE(lod::fitLevelBoundary(liver->mesh, fitted, fit, &stats).ok());
  requireFitted(liver->mesh, level->mesh, fitted, stats);
  const double d1 = lod::boundaryDistance(liver->mesh, fitted).hausdorff;
  INFO("Hausdorff " << d0 << " -> " << d1 << " mm; " << stats.vertices_moved << " of "
                    << stats.movable_vertices << " vertices moved");
  CHECK(stats.vertices_moved > 0);
  CHECK(d1 < 0.95 * d0);
  // Deterministic.
  lod::TetMesh again = level->mesh;
  REQUIRE(lod::fitLevelBoundary(liver->mesh, again, fit, nullptr).ok());
  CHECK(again.positions == fitted.positions);
}

TEST_CASE("boundary_fitting: bad levels get one clear error") {
  const lod::TetMesh input = block();
  lod::TetMesh level = input;
  std::swap(level.tets[0], level.tets[1]);  // tet 0 inverted
  auto status = lod::fitLevelBoundary(input, level, {}, nullptr);
  CHECK(status.code() == StatusCode::kInvalidArgument);
  CHECK(status.message().find("tet 0") != std::string::npos);
  CHECK(level.positions == input.positions);  // untouched
  const lod::TetMesh empty;
  status = lod::fitLevelBoundary(empty, level, {}, nullptr);
  CHECK(status.code() == StatusCode::kInvalidArgument);
  CHECK(status.message().find("input") != std::string::npos);
}
