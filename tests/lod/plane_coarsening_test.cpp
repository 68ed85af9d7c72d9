// Tests of the in-plane coarsening of a conforming level (plane_coarsening.h).
#include "tetlod/lod/plane_coarsening.h"

#include <catch2/catch.hpp>
#include <cmath>

#include "liver_fixture.h"
#include "mesh_asserts.h"
#include "tetlod/lod/layered_model.h"
#include "tetlod/lod/mesh_check.h"
#include "tetlod/lod/plane_conformity.h"
#include "tetlod/lod/slab_mesh.h"
#include "tetlod/lod/surface_distance.h"

using namespace tetlod;
using namespace tetlod::lod;

namespace {

// Three one-layer slabs of the liver at 12 x 12 x 5 (layers 9, 10, 11): they conform on their
// two shared planes, as the input does.
std::vector<SlabMesh> liverSlabs() {
  const VoxelMeshResult* liver = test::liverVoxelMesh({12, 12, 5});
  if (!liver) return {};
  auto model = analyzeLayeredModel(liver->mesh);
  REQUIRE(model.isOk());
  std::vector<SlabMesh> slabs;
  for (size_t layer = 9; layer < 12; ++layer) {
    LayerSlab one;
    one.first_layer = layer;
    one.layer_count = 1;
    one.input_tets = model->tets_per_layer[layer];
    auto slab = extractSlab(liver->mesh, *model, one, slabs.size());
    REQUIRE(slab.isOk());
    slabs.push_back(std::move(*slab));
  }
  return slabs;
}

double volume(const TetMesh& mesh) { return checkTetMesh(mesh).tet_volume; }

}  // namespace

TEST_CASE("plane_coarsening: collapsing plane vertices keeps a conforming, valid level and its "
          "volume") {
  std::vector<SlabMesh> slabs = liverSlabs();
  if (slabs.empty()) return;
  const TetMesh before = assembleLevel(slabs, 1);
  test::requireValidTetMesh(before);
  PlaneCoarseningStats stats;
  REQUIRE(coarsenLevelPlanes(slabs, {}, &stats).isOk());
  const TetMesh after = assembleLevel(slabs, 1);
  // Conforming on both shared planes, closed and manifold: the checker sees one valid mesh.
  test::requireValidTetMesh(after);
  CHECK(stats.tets_before == before.tetCount());
  CHECK(stats.tets_after == after.tetCount());
  CHECK(after.tetCount() < before.tetCount());
  CHECK(stats.removed_shared > 0);
  CHECK(after.vertexCount() + stats.removed_shared + stats.removed_single == before.vertexCount());
  // Only vertices inside the plane regions move: the solid is the same.
  CHECK(volume(after) == Approx(volume(before)).epsilon(1e-9));
  const MeshReport a = checkTetMesh(before), b = checkTetMesh(after);
  CHECK(b.components == a.components);
  CHECK(b.boundary_components == a.boundary_components);
  CHECK(b.layers.planes == a.layers.planes);
  std::printf("plane coarsening liver layers 9-11: tets %zu -> %zu, %zu shared and %zu one-side "
              "vertices collapsed, %zu refused\n",
              stats.tets_before, stats.tets_after, stats.removed_shared, stats.removed_single,
              stats.refused);
}

TEST_CASE("plane_coarsening: stops at the target and is deterministic") {
  std::vector<SlabMesh> slabs = liverSlabs();
  if (slabs.empty()) return;
  size_t total = 0;
  for (const SlabMesh& s : slabs) total += s.tetCount();
  const size_t target = total - 40;
  std::vector<SlabMesh> once = slabs, twice = slabs;
  PlaneCoarseningStats stats;
  REQUIRE(coarsenLevelPlanes(once, {target, 0.0}, &stats).isOk());
  REQUIRE(coarsenLevelPlanes(twice, {target, 0.0}).isOk());
  CHECK(stats.tets_after <= target);
  CHECK(stats.tets_after + 12 >= target);  // one collapse removes a few tets, not dozens
  for (size_t i = 0; i < slabs.size(); ++i) {
    CHECK(once[i].tets == twice[i].tets);
    CHECK(once[i].positions == twice[i].positions);
  }
  test::requireValidTetMesh(assembleLevel(once, 1));
  // Nothing to do when the level is already small enough.
  std::vector<SlabMesh> same = slabs;
  REQUIRE(coarsenLevelPlanes(same, {total, 0.0}).isOk());
  for (size_t i = 0; i < slabs.size(); ++i) CHECK(same[i].tets == slabs[i].tets);
}

TEST_CASE("plane_coarsening: contour vertices move along their contours within the tolerance") {
  std::vector<SlabMesh> slabs = liverSlabs();
  if (slabs.empty()) return;
  const TetMesh before = assembleLevel(slabs, 1);
  std::vector<SlabMesh> inside_only = slabs;
  PlaneCoarseningStats inside_stats, stats;
  REQUIRE(coarsenLevelPlanes(inside_only, {}, &inside_stats).isOk());
  const double tolerance = 6.0;  // mm; half a downsampled voxel is 4.3 mm in x and y
  REQUIRE(coarsenLevelPlanes(slabs, {0, tolerance}, &stats).isOk());
  const TetMesh after = assembleLevel(slabs, 1);
  test::requireValidTetMesh(after);
  CHECK(stats.removed_contour > 0);
  CHECK(stats.tets_after < inside_stats.tets_after);
  CHECK(inside_stats.removed_contour == 0);
  const MeshReport a = checkTetMesh(before), b = checkTetMesh(after);
  CHECK(b.components == a.components);
  CHECK(b.boundary_components == a.boundary_components);
  CHECK(b.layers.planes == a.layers.planes);
  // The boundary moved by at most the tolerance: every contour point stays within it in its
  // plane, and the lateral triangles between two planes follow their contours.
  const SurfaceDistance d = boundaryDistance(before, after, {});
  CHECK(d.hausdorff <= tolerance * (1 + 1e-6));
  CHECK(d.hausdorff > 0);
  std::printf("plane coarsening with contours (%.1f mm): tets %zu -> %zu (inside only %zu), %zu "
              "contour vertices moved, Hausdorff %.3f mm\n",
              tolerance, stats.tets_before, stats.tets_after, inside_stats.tets_after,
              stats.removed_contour, d.hausdorff);
  // Bad tolerances are refused.
  std::vector<SlabMesh> copy = liverSlabs();
  CHECK(coarsenLevelPlanes(copy, {0, -1.0}).code() == StatusCode::kInvalidArgument);
  CHECK(coarsenLevelPlanes(copy, {0, std::nan("")}).code() == StatusCode::kInvalidArgument);
}
