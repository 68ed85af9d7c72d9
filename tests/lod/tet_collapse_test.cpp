// Tests of the collapse engine (lod/src/tet_collapse.cpp): 2-3 and 3-2 flips remove an interior
// edge and change nothing else (vertices, boundary, volume, validity), boundary edges are
// refused untouched; the change stamps mark the vertices of every changed tet and no other.
#include "../../lod/src/tet_collapse.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <catch2/catch.hpp>
#include <vector>

#include "mesh_asserts.h"
#include "random_volumes.h"
#include "tetlod/lod/layered_model.h"
#include "tetlod/lod/mesh_check.h"
#include "tetlod/lod/slab_mesh.h"
#include "tetlod/lod/voxel_mesher.h"

using namespace tetlod;
using namespace tetlod::lod;

namespace {

// A 4 x 3 x 3 block of voxels as one slab of three layers.
SlabMesh blockSlab() {
  VoxelMask mask = test::emptyMask({6, 5, 5});
  for (int64_t k = 1; k < 4; ++k)
    for (int64_t j = 1; j < 4; ++j)
      for (int64_t i = 1; i < 5; ++i) mask.inside[mask.index(i, j, k)] = 1;
  auto voxels = meshVoxels(mask, {});
  REQUIRE(voxels.isOk());
  auto model = analyzeLayeredModel(voxels->mesh);
  REQUIRE(model.isOk());
  LayerSlab all;
  all.layer_count = model->layerCount();
  for (size_t t : model->tets_per_layer) all.input_tets += t;
  auto slab = extractSlab(voxels->mesh, *model, all);
  REQUIRE(slab.isOk());
  return std::move(*slab);
}

// A bipyramid: edge a-b (a = 0 below, b = 1 above) inside a ring of k vertices on z = 0, a
// slightly irregular convex polygon, and the k tets (a, b, ring i, ring i + 1).
SlabMesh bipyramid(int k) {
  SlabMesh slab;
  slab.bottom_plane = 0;
  slab.top_plane = 2;
  slab.z_bottom = -1;
  slab.z_top = 1;
  slab.addVertex({0.05f, -0.03f, -1.0f}, 0);
  slab.addVertex({-0.04f, 0.02f, 1.0f}, 2);
  for (int i = 0; i < k; ++i) {
    const double angle = 2 * 3.14159265358979 * (i + 0.1 * (i % 2)) / k;
    const double r = 1.0 + 0.15 * ((i * 7) % 3);
    slab.addVertex({float(r * std::cos(angle)), float(r * std::sin(angle)), 0.0f}, 1);
  }
  for (int i = 0; i < k; ++i) {
    const uint32_t p = uint32_t(2 + i), q = uint32_t(2 + (i + 1) % k);
    // Positive: the ring runs counter-clockwise seen from +z.
    for (uint32_t v : {0u, p, q, 1u}) slab.tets.push_back(v);
  }
  return slab;
}

using Face = std::array<std::array<float, 3>, 3>;

// The boundary faces by their corner positions, each rotated to start at its smallest corner.
std::vector<Face> boundaryOf(const TetMesh& mesh) {
  std::vector<Face> out;
  for (const BoundaryFace& f : extractBoundary(mesh)) {
    Face face{mesh.position(f.v[0]), mesh.position(f.v[1]), mesh.position(f.v[2])};
    std::rotate(face.begin(), std::min_element(face.begin(), face.end()), face.end());
    out.push_back(face);
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

TEST_CASE("tet_collapse: interior edges are removed by flips that change nothing else") {
  const SlabMesh slab = blockSlab();
  const TetMesh before = toTetMesh(slab);
  const MeshReport before_report = checkTetMesh(before);
  REQUIRE(before_report.valid());
  const std::vector<Face> before_boundary = boundaryOf(before);

  detail::TetCollapser probe;
  REQUIRE(probe.build(slab).isOk());
  REQUIRE(probe.prepare(0).isOk());
  std::vector<std::array<uint32_t, 2>> interior, boundary;
  std::vector<uint32_t> nb, ring_tets, ring;
  for (uint32_t a = 0; a < probe.vertexCount(); ++a) {
    probe.neighbours(a, nb);
    for (uint32_t b : nb) {
      if (b < a) continue;
      (probe.edgeRing(a, b, ring_tets, ring) ? interior : boundary).push_back({a, b});
    }
  }
  REQUIRE(!interior.empty());
  REQUIRE(!boundary.empty());

  // The voxel grid's interior edges cannot all go (their flips would leave flat tets); the
  // ones that do, and partial attempts, must leave the slab as it was but for its tets.
  for (const auto& [a, b] : interior) {
    detail::TetCollapser engine;
    REQUIRE(engine.build(slab).isOk());
    REQUIRE(engine.prepare(0).isOk());
    const bool done = engine.removeInteriorEdge(a, b, 8);
    CHECK(done == !engine.hasEdge(a, b));
    if (engine.flipCount() == 0) continue;
    SlabMesh after = slab;
    engine.writeBack(after);
    const TetMesh mesh = toTetMesh(after);
    INFO("edge " << a << " - " << b << ", " << engine.flipCount() << " flips");
    test::requireValidTetMesh(mesh);
    CHECK(mesh.vertexCount() == before.vertexCount());
    CHECK(boundaryOf(mesh) == before_boundary);
    CHECK(checkTetMesh(mesh).tet_volume == Approx(before_report.tet_volume).epsilon(1e-12));
  }

  // A boundary edge is refused and nothing changes.
  detail::TetCollapser engine;
  REQUIRE(engine.build(slab).isOk());
  REQUIRE(engine.prepare(0).isOk());
  for (const auto& [a, b] : boundary) {
    CHECK_FALSE(engine.removeInteriorEdge(a, b, 8));
    CHECK(engine.hasEdge(a, b));
  }
  CHECK(engine.flipCount() == 0);
  CHECK(engine.tetCount() == slab.tetCount());
}

TEST_CASE("tet_collapse: the edge inside a bipyramid goes with k - 3 2-3 flips and a 3-2 flip") {
  for (int k = 3; k <= 7; ++k) {
    INFO(k << " tets around the edge");
    const SlabMesh slab = bipyramid(k);
    const TetMesh before = toTetMesh(slab);
    const MeshReport before_report = checkTetMesh(before);
    REQUIRE(before_report.tet_volume > 0);
    detail::TetCollapser engine;
    REQUIRE(engine.build(slab).isOk());
    REQUIRE(engine.prepare(0).isOk());
    std::vector<uint32_t> ring_tets, ring;
    REQUIRE(engine.edgeRing(0, 1, ring_tets, ring));
    CHECK(ring.size() == size_t(k));
    if (k > 3) CHECK_FALSE(engine.removeInteriorEdge(0, 1, k - 4));  // too few flips allowed
    REQUIRE(engine.removeInteriorEdge(0, 1, 8));
    CHECK_FALSE(engine.hasEdge(0, 1));
    CHECK(engine.flipCount() == size_t(k - 2));  // k - 3 2-3 flips and the 3-2 flip
    CHECK(engine.tetCount() == size_t(2 * k - 4));  // +1 per 2-3 flip, -1 for the 3-2 flip
    SlabMesh after = slab;
    engine.writeBack(after);
    const TetMesh mesh = toTetMesh(after);
    for (size_t t = 0; t < mesh.tetCount(); ++t) {
      const auto p0 = mesh.position(mesh.tets[4 * t]), p1 = mesh.position(mesh.tets[4 * t + 1]);
      const auto p2 = mesh.position(mesh.tets[4 * t + 2]), p3 = mesh.position(mesh.tets[4 * t + 3]);
      const double d1[3] = {p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]};
      const double d2[3] = {p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2]};
      const double d3[3] = {p3[0] - p0[0], p3[1] - p0[1], p3[2] - p0[2]};
      const double det = d1[0] * (d2[1] * d3[2] - d2[2] * d3[1]) -
                         d1[1] * (d2[0] * d3[2] - d2[2] * d3[0]) +
                         d1[2] * (d2[0] * d3[1] - d2[1] * d3[0]);
      CHECK(det > 1e-6);
    }
    CHECK(boundaryOf(mesh) == boundaryOf(before));
    CHECK(checkTetMesh(mesh).tet_volume == Approx(before_report.tet_volume).epsilon(1e-12));
  }
}

TEST_CASE("tet_collapse: the change stamps mark the vertices of the changed tets, and only them") {
  const SlabMesh slab = blockSlab();
  auto fresh = [&](detail::TetCollapser& engine) {
    REQUIRE(engine.build(slab).isOk());
    REQUIRE(engine.prepare(0).isOk());
    CHECK(engine.stamp() == 0);
    for (uint32_t v = 0; v < engine.vertexCount(); ++v) CHECK(engine.changedAt(v) == 0);
  };
  auto starVertices = [](detail::TetCollapser& engine, uint32_t v) {
    std::vector<uint32_t> out;
    for (uint32_t t : engine.star(v))
      for (int k = 0; k < 4; ++k) out.push_back(engine.tet(t)[k]);
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
  };
  const auto rule = detail::PlaneFaceRule::kKeepKeptPlaneFaces;
  std::vector<uint32_t> nb;

  // A refused collapse that flips nothing changes no stamp; a collapse taken stamps exactly the
  // vertices of star(v) (u among them).
  detail::TetCollapser engine;
  fresh(engine);
  size_t refused = 0, taken = 0;
  for (uint32_t v = 0; v < engine.vertexCount(); ++v) {
    engine.neighbours(v, nb);
    for (uint32_t u : nb) {
      const bool ok = engine.tryCollapse(v, u, rule) == detail::CollapseRefusal::kNone;
      if (ok && taken > 0) continue;
      const std::vector<uint32_t> star_vertices = starVertices(engine, v);
      const uint64_t before = engine.stamp();
      const size_t flips = engine.flipCount();
      const auto r = engine.collapse(v, u, rule);
      if (engine.flipCount() != flips) continue;  // flips may touch tets beyond the star
      INFO("collapse " << v << " -> " << u);
      if (r != detail::CollapseRefusal::kNone) {
        CHECK(engine.stamp() == before);
        ++refused;
        continue;
      }
      CHECK(engine.stamp() > before);
      for (uint32_t x = 0; x < engine.vertexCount(); ++x) {
        const bool in_star = std::binary_search(star_vertices.begin(), star_vertices.end(), x);
        CHECK((engine.changedAt(x) > before) == in_star);
        CHECK(engine.changedAt(x) <= engine.stamp());
      }
      ++taken;
      break;
    }
  }
  CHECK(refused > 0);
  CHECK(taken == 1);

  // An interior edge removed by flips (the bipyramid's) stamps the vertices around it.
  const SlabMesh pyramid = bipyramid(5);
  detail::TetCollapser flipper;
  REQUIRE(flipper.build(pyramid).isOk());
  REQUIRE(flipper.prepare(0).isOk());
  std::vector<uint32_t> ring_tets, ring;
  REQUIRE(flipper.edgeRing(0, 1, ring_tets, ring));
  REQUIRE(flipper.removeInteriorEdge(0, 1, 8));
  CHECK(flipper.stamp() > 0);
  for (uint32_t x = 0; x < flipper.vertexCount(); ++x) CHECK(flipper.changedAt(x) > 0);
}
