// Tests of the in-plane edge bisection of a conforming level (plane_refinement.h).
#include "tetlod/lod/plane_refinement.h"

#include <catch2/catch.hpp>
#include <cmath>

#include "../../lod/src/slab_quality.h"
#include "liver_fixture.h"
#include "mesh_asserts.h"
#include "tetlod/lod/layered_model.h"
#include "tetlod/lod/mesh_check.h"
#include "tetlod/lod/plane_coarsening.h"
#include "tetlod/lod/plane_conformity.h"
#include "tetlod/lod/slab_mesh.h"
#include "tetlod/lod/surface_distance.h"

using namespace tetlod;
using namespace tetlod::lod;

namespace {

// Three one-layer slabs of the liver at 12 x 12 x 5 (layers 9, 10, 11), coarsened inside their
// plane regions: a conforming level with long plane edges.
std::vector<SlabMesh> coarsenedLiverSlabs() {
  std::vector<SlabMesh> slabs = test::liverOneLayerSlabs();
  if (slabs.empty()) return {};
  REQUIRE(coarsenLevelPlanes(slabs, {}).isOk());
  return slabs;
}

size_t tetCount(const std::vector<SlabMesh>& slabs) {
  size_t n = 0;
  for (const SlabMesh& s : slabs) n += s.tetCount();
  return n;
}

// Tets with a dihedral angle below `deg`, and the smallest angle.
size_t countBelow(const TetMesh& mesh, double deg, double* smallest = nullptr) {
  size_t n = 0;
  double low = 180;
  for (size_t t = 0; t < mesh.tetCount(); ++t) {
    double p[4][3];
    for (int k = 0; k < 4; ++k)
      for (int x = 0; x < 3; ++x) p[k][x] = mesh.positions[3 * size_t(mesh.tets[4 * t + k]) + x];
    const double a = detail::minDihedralDeg(p[0], p[1], p[2], p[3]);
    low = std::min(low, a);
    n += a < deg;
  }
  if (smallest) *smallest = low;
  return n;
}

}  // namespace

TEST_CASE("plane_refinement: splits reach the target and keep a conforming level, its volume "
          "and its boundary") {
  std::vector<SlabMesh> slabs = coarsenedLiverSlabs();
  if (slabs.empty()) return;
  const TetMesh before = assembleLevel(slabs, 1);
  test::requireValidTetMesh(before);
  const size_t start = tetCount(slabs);
  PlaneRefinementOptions options;
  options.target_tets = start + start / 4;
  options.min_dihedral_deg = 15.0;
  PlaneRefinementStats stats;
  std::vector<SlabMesh> again = slabs;
  REQUIRE(refinePlaneEdges(slabs, options, &stats).isOk());
  REQUIRE(refinePlaneEdges(again, options).isOk());
  const TetMesh after = assembleLevel(slabs, 1);
  // Conforming on both shared planes, closed and manifold: a split made on one slab of a shared
  // plane only would leave the other's triangle whole and the level open.
  test::requireValidTetMesh(after);
  CHECK(stats.tets_before == start);
  CHECK(stats.tets_after == after.tetCount());
  CHECK(after.tetCount() >= options.target_tets);
  CHECK(after.tetCount() <= options.target_tets + 16);  // one split adds the tets of one edge
  CHECK(stats.edges_split > 0);
  CHECK(after.vertexCount() == before.vertexCount() + stats.edges_split);
  // The children tile their parents: the same solid, the same boundary surface, the same planes.
  const MeshReport a = checkTetMesh(before), b = checkTetMesh(after);
  CHECK(b.tet_volume == Approx(a.tet_volume).epsilon(1e-12));
  CHECK(b.components == a.components);
  CHECK(b.boundary_components == a.boundary_components);
  CHECK(b.layers.planes == a.layers.planes);
  CHECK(boundaryDistance(before, after, {}).hausdorff <= 1e-4);
  // No new tet below the angle: the count below it cannot grow.
  double low_before = 0, low_after = 0;
  CHECK(countBelow(after, options.min_dihedral_deg, &low_after) <=
        countBelow(before, options.min_dihedral_deg, &low_before));
  CHECK(low_after >= std::min(low_before, options.min_dihedral_deg));
  // Deterministic.
  for (size_t i = 0; i < slabs.size(); ++i) {
    CHECK(slabs[i].tets == again[i].tets);
    CHECK(slabs[i].positions == again[i].positions);
  }
  std::printf("plane refinement liver layers 9-11: tets %zu -> %zu, %zu edges split in %d rounds, "
              "%zu refused for quality, %zu for the midpoint\n",
              stats.tets_before, stats.tets_after, stats.edges_split, stats.rounds,
              stats.refused_quality, stats.refused_midpoint);
}

TEST_CASE("plane_refinement: nothing to do at the target; a strict angle refuses more; bad "
          "arguments are refused") {
  std::vector<SlabMesh> slabs = coarsenedLiverSlabs();
  if (slabs.empty()) return;
  const size_t start = tetCount(slabs);
  std::vector<SlabMesh> same = slabs;
  PlaneRefinementStats stats;
  REQUIRE(refinePlaneEdges(same, {start, 15.0}, &stats).isOk());
  CHECK(stats.edges_split == 0);
  for (size_t i = 0; i < slabs.size(); ++i) CHECK(same[i].tets == slabs[i].tets);
  // No half of a tet of this level keeps every dihedral angle at 60 degrees or more: no split.
  std::vector<SlabMesh> strict = slabs;
  REQUIRE(refinePlaneEdges(strict, {2 * start, 60.0}, &stats).isOk());
  CHECK(stats.edges_split == 0);
  CHECK(stats.refused_quality > 0);
  CHECK(tetCount(strict) == start);
  for (double bad : {-1.0, 90.0, std::nan("")})
    CHECK(refinePlaneEdges(strict, {2 * start, bad}).code() == StatusCode::kInvalidArgument);
  std::vector<SlabMesh> broken = slabs;
  broken[1].tets.push_back(uint32_t(broken[1].vertexCount()));
  broken[1].tets.push_back(0);
  broken[1].tets.push_back(1);
  broken[1].tets.push_back(2);
  const std::vector<uint32_t> kept = broken[0].tets;
  CHECK(refinePlaneEdges(broken, {2 * start, 15.0}).code() == StatusCode::kInvalidArgument);
  CHECK(broken[0].tets == kept);
}
