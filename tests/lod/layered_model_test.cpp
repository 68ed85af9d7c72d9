// Tests of the layered model analysis (lod/src/layered_model.cpp): planes, layers, T0/T1/T2
// types, T_i and N0, border tets, and the messages for meshes that are not layered; on hand-made
// cube blocks, voxel meshes of seeded random volumes and the liver CT.
#include "tetlod/lod/layered_model.h"

#include <algorithm>
#include <array>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "liver_fixture.h"
#include "mesh_asserts.h"
#include "random_volumes.h"
#include "test_support.h"
#include "tetlod/io/volume_io.h"
#include "tetlod/lod/hex_core.h"
#include "tetlod/lod/layer_grouping.h"
#include "tetlod/lod/mesh_check.h"
#include "tetlod/lod/voxel_mesher.h"

using namespace tetlod;
using namespace tetlod::lod;

namespace {

constexpr int kFace[4][3] = {{1, 2, 3}, {0, 2, 3}, {0, 1, 3}, {0, 1, 2}};

/// Vertex index of grid point (x, y, z) in test::unitCubeMesh(n).
uint32_t cubeVertex(int n, int x, int y, int z) {
  const int side = n + 1;
  return uint32_t((z * side + y) * side + x);
}

/// Border faces by brute force: a face is on the boundary when no other tet has the same three
/// vertices (independent of extractBoundary's sorted buckets).
std::vector<uint8_t> bruteForceBorderFaces(const TetMesh& mesh) {
  std::map<std::array<uint32_t, 3>, int> uses;
  auto key = [&](size_t t, int f) {
    std::array<uint32_t, 3> k{mesh.tets[4 * t + kFace[f][0]], mesh.tets[4 * t + kFace[f][1]],
                              mesh.tets[4 * t + kFace[f][2]]};
    std::sort(k.begin(), k.end());
    return k;
  };
  for (size_t t = 0; t < mesh.tetCount(); ++t)
    for (int f = 0; f < 4; ++f) ++uses[key(t, f)];
  std::vector<uint8_t> border(mesh.tetCount(), 0);
  for (size_t t = 0; t < mesh.tetCount(); ++t)
    for (int f = 0; f < 4; ++f)
      if (uses[key(t, f)] == 1) border[t] |= uint8_t(1u << f);
  return border;
}

/// Everything a layered model must satisfy, against the mesh and the checker's layer report.
void requireConsistentModel(const TetMesh& mesh, const LayeredModel& model) {
  const size_t lt = model.layerCount();
  REQUIRE(lt >= 1);
  REQUIRE(model.planes.size() == lt + 1);
  for (size_t p = 0; p + 1 < model.planes.size(); ++p)
    REQUIRE(model.planes[p] < model.planes[p + 1]);
  REQUIRE(model.vertex_plane.size() == mesh.vertexCount());
  for (size_t v = 0; v < mesh.vertexCount(); ++v) {
    REQUIRE(model.vertex_plane[v] < model.planes.size());
    REQUIRE(std::abs(mesh.positions[3 * v + 2] - model.planes[model.vertex_plane[v]]) <=
            model.plane_tolerance);
  }
  REQUIRE(model.input_tets == mesh.tetCount());
  std::vector<size_t> per_layer(lt, 0), border_per_layer(lt, 0);
  size_t types[3] = {0, 0, 0}, border = 0;
  for (size_t t = 0; t < mesh.tetCount(); ++t) {
    const uint32_t layer = model.tetLayer(mesh, t);
    REQUIRE(layer < lt);
    int upper = 0, lower = 0;
    for (int k = 0; k < 4; ++k) {
      const uint32_t p = model.vertex_plane[mesh.tets[4 * t + k]];
      upper += p == layer + 1;
      lower += p == layer;
    }
    REQUIRE(upper + lower == 4);
    REQUIRE(upper >= 1);
    REQUIRE(lower >= 1);
    const LayeredTetType expected = upper == 3   ? LayeredTetType::kT0
                                    : upper == 1 ? LayeredTetType::kT1
                                                 : LayeredTetType::kT2;
    REQUIRE(model.tetType(mesh, t) == expected);
    ++types[int(expected)];
    ++per_layer[layer];
    if (model.isBorder(t)) {
      ++border;
      ++border_per_layer[layer];
    }
  }
  REQUIRE(model.tets_per_layer == per_layer);
  REQUIRE(model.border_tets_per_layer == border_per_layer);
  REQUIRE(model.t0 == types[0]);
  REQUIRE(model.t1 == types[1]);
  REQUIRE(model.t2 == types[2]);
  REQUIRE(model.input_tets == mesh.tetCount());
  REQUIRE(model.border_tets == border);
  // Border faces against brute force, and the boundary list against the bits.
  REQUIRE(model.border_faces == bruteForceBorderFaces(mesh));
  size_t bits = 0;
  for (uint8_t b : model.border_faces)
    for (int f = 0; f < 4; ++f) bits += (b >> f) & 1u;
  REQUIRE(model.boundary.size() == bits);
  for (const BoundaryFace& f : model.boundary) REQUIRE((model.border_faces[f.tet] >> f.face) & 1u);
  // The checker sees the same layer structure.
  CheckOptions options;
  options.quality = false;
  const MeshReport report = checkTetMesh(mesh, options);
  REQUIRE(report.layers.layered);
  REQUIRE(report.layers.planes == model.planes);
  REQUIRE(report.layers.tets_per_layer == model.tets_per_layer);
  REQUIRE(report.layers.t0 == model.t0);
  REQUIRE(report.layers.t1 == model.t1);
  REQUIRE(report.layers.t2 == model.t2);
  REQUIRE(report.boundary_faces == model.boundary.size());
}

/// The status message of a mesh that must be rejected with `code`.
std::string rejection(const TetMesh& mesh, StatusCode code,
                      const LayeredModelOptions& options = {}) {
  auto model = analyzeLayeredModel(mesh, options);
  REQUIRE_FALSE(model.isOk());
  INFO(model.status().toString());
  REQUIRE(model.status().code() == code);
  return model.status().message();
}

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

}  // namespace

TEST_CASE("layered_model: clusterPlanes (shared with the checker) chains close z values") {
  const PlaneClusters c = clusterPlanes({3.0, 1.05, 0.2, 0.0, 1.0, 0.1}, 0.15);
  REQUIRE(c.planes.size() == 3);
  CHECK(c.lows == std::vector<double>{0.0, 1.0, 3.0});
  CHECK(c.highs == std::vector<double>{0.2, 1.05, 3.0});
  CHECK(c.planes[0] == Approx(0.1));
  CHECK(c.planes[1] == Approx(1.025));
  CHECK(c.planes[2] == 3.0);
  CHECK(c.clusterOf(0.0) == 0);
  CHECK(c.clusterOf(0.2) == 0);
  CHECK(c.clusterOf(1.05) == 1);
  CHECK(c.clusterOf(3.0) == 2);
  CHECK(c.clusterOf(-5.0) == 0);
  CHECK(clusterPlanes({}, 1.0).planes.empty());
  // Tolerance 0: only equal values share a plane.
  CHECK(clusterPlanes({1.0, 1.0, std::nextafter(1.0, 2.0)}, 0.0).planes.size() == 2);
}

TEST_CASE("layered_model: a 3 x 3 x 3 cube block has 3 layers of 18 T0, 18 T1, 18 T2") {
  const TetMesh mesh = test::unitCubeMesh(3);
  auto model = analyzeLayeredModel(mesh);
  REQUIRE(model.isOk());
  CHECK(model->planes == std::vector<double>{0, 1, 2, 3});
  CHECK(model->layerCount() == 3);
  CHECK(model->tets_per_layer == std::vector<size_t>{54, 54, 54});
  CHECK(model->input_tets == 162);
  CHECK(model->plane_tolerance == Approx(1e-6 * std::sqrt(27.0)));
  // Per layer and type, counted from the coordinates: the Freudenthal split of a cube has two
  // tets of each type (z first, second or third along the path from (0,0,0) to (1,1,1)).
  size_t counts[3][3] = {};
  for (size_t t = 0; t < mesh.tetCount(); ++t) {
    float zmin = 1e9f;
    for (int k = 0; k < 4; ++k) zmin = std::min(zmin, mesh.positions[3 * mesh.tets[4 * t + k] + 2]);
    int upper = 0;
    for (int k = 0; k < 4; ++k) upper += mesh.positions[3 * mesh.tets[4 * t + k] + 2] > zmin;
    const int type = upper == 3 ? 0 : upper == 1 ? 1 : 2;
    ++counts[int(zmin)][type];
    CHECK(model->tetLayer(mesh, t) == uint32_t(zmin));
    CHECK(int(model->tetType(mesh, t)) == type);
  }
  for (int layer = 0; layer < 3; ++layer)
    for (int type = 0; type < 3; ++type) CHECK(counts[layer][type] == 18);
  CHECK(model->t0 == 54);
  CHECK(model->t1 == 54);
  CHECK(model->t2 == 54);
  for (size_t v = 0; v < mesh.vertexCount(); ++v)
    CHECK(model->vertex_plane[v] == uint32_t(mesh.positions[3 * v + 2]));
  requireConsistentModel(mesh, *model);
}

TEST_CASE("layered_model: border tets of a cube block are those with a face on its outside") {
  for (int n = 1; n <= 4; ++n) {
    INFO("n = " << n);
    const TetMesh mesh = test::unitCubeMesh(n);
    auto model = analyzeLayeredModel(mesh);
    REQUIRE(model.isOk());
    // A face is on the block's boundary when its three vertices share a coordinate 0 or n.
    size_t border = 0, faces = 0, two_faced = 0;
    for (size_t t = 0; t < mesh.tetCount(); ++t) {
      uint8_t expected = 0;
      for (int f = 0; f < 4; ++f) {
        for (int axis = 0; axis < 3; ++axis) {
          for (float side : {0.0f, float(n)}) {
            bool all = true;
            for (int k = 0; k < 3; ++k)
              all = all && mesh.positions[3 * mesh.tets[4 * t + kFace[f][k]] + axis] == side;
            if (all) expected |= uint8_t(1u << f);
          }
        }
      }
      REQUIRE(model->border_faces[t] == expected);
      border += expected != 0;
      const int count = __builtin_popcount(expected);
      faces += size_t(count);
      two_faced += count == 2;
    }
    // By hand: each Freudenthal tet (path along axes a, b, c) has one face on its cube's side
    // x_c = 0 and one on x_a = 1, so it is a border tet unless its cube is off the block's low
    // side in c and its high side in a: n^3 - n (n-1)^2 cubes per permutation, 6 permutations.
    const size_t nn = size_t(n);
    CHECK(border == 6 * (nn * nn * nn - nn * (nn - 1) * (nn - 1)));
    CHECK(model->border_tets == border);
    CHECK(faces == 6 * nn * nn * 2);  // 6 sides, n^2 squares, 2 triangles each
    CHECK(model->boundary.size() == faces);
    CHECK(two_faced == 6 * nn);  // cube on both sides: n cubes per permutation
    requireConsistentModel(mesh, *model);
  }
  // n = 3 by the numbers: 90 border tets, 72 internal, 108 boundary triangles.
  auto model = analyzeLayeredModel(test::unitCubeMesh(3));
  REQUIRE(model.isOk());
  CHECK(model->border_tets == 90);
  CHECK(model->input_tets - model->border_tets == 72);
  CHECK(model->boundary.size() == 108);
  // Per layer, over the 6 paths (a, b, c): with z = c (2 paths) a bottom-layer tet is always
  // a border tet (9 cubes), a higher one when its cube is at x_a = 2 (3); with z = a (2 paths)
  // a top-layer tet always (9), a lower one when x_c = 0 (3); with z = b (2 paths) when
  // x_c = 0 or x_a = 2 (5 of 9). Bottom 2*9 + 2*3 + 2*5 = 34, middle 2*3 + 2*3 + 2*5 = 22.
  CHECK(model->border_tets_per_layer == std::vector<size_t>{34, 22, 34});
}

TEST_CASE("layered_model: voxel meshes of random volumes are layered models") {
  size_t meshes = 0, with_internal = 0, multi_plane_gap = 0;
  for (uint64_t seed = 0; seed < 60; ++seed) {
    std::string kind;
    VoxelMask mask = test::randomVolume(seed, {0, 0, 0}, &kind);
    INFO("seed " << seed << " (" << kind << ")");
    if (test::countInside(mask) == 0) continue;
    VoxelMesherOptions options;
    options.fill_cavities = seed % 2 == 0;
    auto voxels = meshVoxels(mask, options);
    REQUIRE(voxels.isOk());
    const TetMesh& mesh = voxels->mesh;
    auto model = analyzeLayeredModel(mesh);
    INFO((model.isOk() ? std::string("ok") : model.status().toString()));
    REQUIRE(model.isOk());
    requireConsistentModel(mesh, *model);
    // Planes are the voxel slice boundaries: z = origin + (k - 0.5) * spacing.
    const double dz = mask.spacing[2];
    for (double z : model->planes) {
      const double k = (z - mask.origin[2]) / dz + 0.5;
      REQUIRE(std::abs(k - std::round(k)) < 1e-4);
    }
    size_t nonzero_layers = 0;
    for (size_t ti : model->tets_per_layer) nonzero_layers += ti > 0;
    REQUIRE(nonzero_layers == voxels->stats.layers);
    multi_plane_gap += nonzero_layers < model->layerCount();
    with_internal += model->border_tets < model->input_tets;
    ++meshes;
  }
  CHECK(meshes > 40);
  CHECK(with_internal > 10);
  INFO("meshes with a layer no tet spans: " << multi_plane_gap);
}

TEST_CASE(
    "layered_model: without its border, the model has the same planes and layers, and no core") {
  size_t meshes = 0;
  for (uint64_t seed = 0; seed < 20; ++seed) {
    VoxelMask mask = test::randomVolume(seed, {0, 0, 0});
    if (test::countInside(mask) == 0) continue;
    auto voxels = meshVoxels(mask, VoxelMesherOptions{});
    REQUIRE(voxels.isOk());
    const TetMesh& mesh = voxels->mesh;
    INFO("seed " << seed);
    auto full = analyzeLayeredModel(mesh);
    LayeredModelOptions planes_only;
    planes_only.border = false;
    auto bare = analyzeLayeredModel(mesh, planes_only);
    REQUIRE(full.isOk());
    REQUIRE(bare.isOk());
    CHECK(bare->planes == full->planes);
    CHECK(bare->plane_tolerance == full->plane_tolerance);
    CHECK(bare->vertex_plane == full->vertex_plane);
    CHECK(bare->tets_per_layer == full->tets_per_layer);
    CHECK(bare->input_tets == full->input_tets);
    CHECK(bare->t0 == full->t0);
    CHECK(bare->t1 == full->t1);
    CHECK(bare->t2 == full->t2);
    CHECK(bare->boundary.empty());
    CHECK(bare->border_faces.empty());
    CHECK(bare->border_tets == 0);
    CHECK(!full->boundary.empty());
    CHECK(full->border_tets > 0);
    // The core cells read the border: a model without it is refused, with the reason.
    auto grid = makeCoreGrid(mesh, 2.0 * mask.spacing[0]);
    REQUIRE(grid.isOk());
    const LayerSlab slab{0, bare->layerCount(), 0};
    auto refused = classifyCoreCells(mesh, *bare, *grid, slab);
    REQUIRE(!refused.isOk());
    CHECK(refused.status().code() == StatusCode::kInvalidArgument);
    CHECK(refused.status().message().find("no border classification") != std::string::npos);
    CHECK(classifyCoreCells(mesh, *full, *grid, slab).isOk());
    ++meshes;
  }
  CHECK(meshes > 10);
}

TEST_CASE("layered_model: a tet spanning three planes is named") {
  TetMesh mesh = test::unitCubeMesh(3);
  const int n = 3;
  const std::vector<uint32_t> bad{cubeVertex(n, 0, 0, 0), cubeVertex(n, 1, 0, 0),
                                  cubeVertex(n, 0, 1, 1), cubeVertex(n, 0, 0, 2)};
  mesh.tets.insert(mesh.tets.end(), bad.begin(), bad.end());
  std::string message = rejection(mesh, StatusCode::kNotLayered);
  INFO(message);
  CHECK(contains(message, "tet 162 "));
  CHECK(contains(message, "z = 0, 0, 1, 2"));
  CHECK(contains(message, "spans planes 0 to 2"));
  CHECK(contains(message, "planes 0, 0, 1, 2"));
  // The first offender is named: put a second bad tet before it.
  TetMesh first = test::unitCubeMesh(3);
  const std::vector<uint32_t> flat{cubeVertex(n, 0, 0, 3), cubeVertex(n, 1, 0, 3),
                                   cubeVertex(n, 0, 1, 3), cubeVertex(n, 1, 1, 3)};
  first.tets.insert(first.tets.begin(), flat.begin(), flat.end());
  first.tets.insert(first.tets.end(), bad.begin(), bad.end());
  message = rejection(first, StatusCode::kNotLayered);
  CHECK(contains(message, "tet 0 "));
  // The checker agrees that it is not layered.
  CHECK_FALSE(checkTetMesh(mesh).layers.layered);
}

TEST_CASE("layered_model: a tet on two planes that are not adjacent is named") {
  TetMesh mesh = test::unitCubeMesh(3);
  const int n = 3;
  mesh.tets.insert(mesh.tets.end(), {cubeVertex(n, 0, 0, 0), cubeVertex(n, 1, 0, 0),
                                     cubeVertex(n, 0, 1, 2), cubeVertex(n, 1, 1, 2)});
  const std::string message = rejection(mesh, StatusCode::kNotLayered);
  INFO(message);
  CHECK(contains(message, "tet 162 "));
  CHECK(contains(message, "planes 0 and 2"));
  CHECK(contains(message, "not adjacent"));
}

TEST_CASE("layered_model: a flat tet on one plane is named") {
  TetMesh mesh = test::unitCubeMesh(3);
  const int n = 3;
  const size_t index = 40;
  const std::vector<uint32_t> flat{cubeVertex(n, 0, 0, 1), cubeVertex(n, 1, 0, 1),
                                   cubeVertex(n, 0, 1, 1), cubeVertex(n, 1, 1, 1)};
  mesh.tets.insert(mesh.tets.begin() + 4 * index, flat.begin(), flat.end());
  const std::string message = rejection(mesh, StatusCode::kNotLayered);
  INFO(message);
  CHECK(contains(message, "tet 40 "));
  CHECK(contains(message, "all four vertices on plane 1 (z = 1)"));
}

TEST_CASE("layered_model: a vertex off its plane is named as on no plane") {
  const int n = 3;
  for (std::array<int, 3> p :
       {std::array<int, 3>{1, 1, 1}, std::array<int, 3>{0, 2, 2}, std::array<int, 3>{2, 1, 1}}) {
    TetMesh mesh = test::unitCubeMesh(n);
    const uint32_t v = cubeVertex(n, p[0], p[1], p[2]);
    INFO("vertex " << v);
    mesh.positions[3 * v + 2] = float(p[2]) + 0.37f;
    size_t first_user = mesh.tetCount();
    for (size_t t = 0; t < mesh.tetCount() && first_user == mesh.tetCount(); ++t)
      for (int k = 0; k < 4; ++k)
        if (mesh.tets[4 * t + k] == v) first_user = t;
    const std::string message = rejection(mesh, StatusCode::kNotLayered);
    INFO(message);
    CHECK(contains(message, "tet " + std::to_string(first_user) + " "));
    CHECK(contains(message, "vertex " + std::to_string(v) + " at z = " + std::to_string(p[2]) +
                                ".37 is on no plane"));
    CHECK(contains(message, "between plane " + std::to_string(p[2]) +
                                " at z = " + std::to_string(p[2]) + " and plane " +
                                std::to_string(p[2] + 1) + " at z = " + std::to_string(p[2] + 1)));
    CHECK_FALSE(checkTetMesh(mesh).layers.layered);
  }
}

TEST_CASE("layered_model: z values chained wider than the tolerance are on no plane") {
  TetMesh mesh = test::unitCubeMesh(3);
  const int n = 3;
  // On plane 1: z = 1, 1.2 and 1.4 chain within 0.25 but span 0.4.
  const uint32_t a = cubeVertex(n, 1, 1, 1), b = cubeVertex(n, 2, 2, 1);
  mesh.positions[3 * a + 2] = 1.2f;
  mesh.positions[3 * b + 2] = 1.4f;
  LayeredModelOptions options;
  options.plane_tolerance = 0.25;
  const std::string message = rejection(mesh, StatusCode::kNotLayered, options);
  INFO(message);
  CHECK(contains(message, "is on no plane"));
  CHECK(contains(message, "chain within the tolerance 0.25"));
  // With a tolerance of 0.5 the chain is one plane.
  options.plane_tolerance = 0.5;
  auto model = analyzeLayeredModel(mesh, options);
  REQUIRE(model.isOk());
  CHECK(model->planes.size() == 4);
  CHECK(model->plane_tolerance == 0.5);
  CHECK(model->vertex_plane[b] == 1);
}

TEST_CASE("layered_model: unused vertices must lie on a plane too") {
  TetMesh mesh = test::unitCubeMesh(2);
  const size_t extra = mesh.vertexCount();
  mesh.positions.insert(mesh.positions.end(), {5.0f, 5.0f, 1.0f});
  auto on_plane = analyzeLayeredModel(mesh);
  REQUIRE(on_plane.isOk());
  CHECK(on_plane->vertex_plane[extra] == 1);
  mesh.positions.back() = 0.5f;
  const std::string message = rejection(mesh, StatusCode::kNotLayered);
  CHECK(contains(message, "vertex " + std::to_string(extra) + " (used by no tet) at z = 0.5"));
  mesh.positions.back() = -3.0f;
  CHECK(contains(rejection(mesh, StatusCode::kNotLayered), "is on no plane"));
}

TEST_CASE("layered_model: bad input is rejected first, naming the element") {
  const TetMesh good = test::unitCubeMesh(2);
  SECTION("ragged arrays") {
    TetMesh mesh = good;
    mesh.positions.pop_back();
    CHECK(contains(rejection(mesh, StatusCode::kInvalidMesh), "not a multiple of 3"));
    mesh = good;
    mesh.tets.push_back(0);
    CHECK(contains(rejection(mesh, StatusCode::kInvalidMesh), "not a multiple of 4"));
  }
  SECTION("index out of range") {
    TetMesh mesh = good;
    mesh.tets[4 * 7 + 2] = 1000;
    const std::string message = rejection(mesh, StatusCode::kOutOfRange);
    CHECK(contains(message, "tet 7 uses vertex 1000"));
  }
  SECTION("repeated index") {
    TetMesh mesh = good;
    mesh.tets[4 * 5 + 3] = mesh.tets[4 * 5 + 1];
    CHECK(contains(rejection(mesh, StatusCode::kInvalidMesh), "tet 5 uses vertex"));
  }
  SECTION("non-finite coordinates, even before a non-layered tet") {
    TetMesh mesh = good;
    mesh.positions[3 * 4 + 1] = std::numeric_limits<float>::quiet_NaN();
    mesh.positions[3 * 6 + 2] = 0.5f;
    CHECK(contains(rejection(mesh, StatusCode::kNonFinite), "vertex 4"));
    mesh.positions[3 * 4 + 1] = std::numeric_limits<float>::infinity();
    CHECK(contains(rejection(mesh, StatusCode::kNonFinite), "vertex 4"));
  }
  SECTION("NaN tolerance") {
    LayeredModelOptions options;
    options.plane_tolerance = std::numeric_limits<double>::quiet_NaN();
    CHECK(contains(rejection(good, StatusCode::kInvalidArgument, options), "NaN"));
  }
  SECTION("no tets") {
    TetMesh mesh;
    CHECK(contains(rejection(mesh, StatusCode::kNotLayered), "no tets"));
    mesh.positions = {0, 0, 0};
    rejection(mesh, StatusCode::kNotLayered);
  }
  SECTION("all vertices at one point") {
    TetMesh mesh = test::singleTet();
    for (float& c : mesh.positions) c = 1.0f;
    CHECK(contains(rejection(mesh, StatusCode::kNotLayered), "all four vertices on plane 0"));
  }
}

TEST_CASE("layered_model: agrees with the checker on randomly perturbed meshes") {
  // Move a few vertices of voxel meshes up or down (within or beyond the tolerance, or onto
  // another plane): the analysis accepts exactly the meshes the checker calls layered.
  size_t rejected = 0, accepted = 0;
  for (uint64_t seed = 0; seed < 80; ++seed) {
    VoxelMask mask = test::randomVolume(seed % 20);
    if (test::countInside(mask) == 0) continue;
    auto voxels = meshVoxels(mask, {});
    REQUIRE(voxels.isOk());
    TetMesh mesh = voxels->mesh;
    test::Rng rng(seed * 7919 + 1);
    const int moves = int(rng.range(1, 3));
    for (int i = 0; i < moves; ++i) {
      const size_t v = size_t(rng.range(0, int64_t(mesh.vertexCount()) - 1));
      const double offsets[] = {1e-9, -1e-9, 0.3, -0.45, double(mask.spacing[2]), 7.0};
      mesh.positions[3 * v + 2] += float(offsets[rng.range(0, 5)]);
    }
    INFO("seed " << seed);
    CheckOptions check;
    check.quality = false;
    const bool layered = checkTetMesh(mesh, check).layers.layered;
    auto model = analyzeLayeredModel(mesh);
    INFO((model.isOk() ? std::string("ok") : model.status().toString()));
    REQUIRE(model.isOk() == layered);
    if (model.isOk()) {
      requireConsistentModel(mesh, *model);
      ++accepted;
    } else {
      REQUIRE(model.status().code() == StatusCode::kNotLayered);
      REQUIRE(contains(model.status().message(), "not a layered model: tet "));
      ++rejected;
    }
  }
  CHECK(accepted > 5);
  CHECK(rejected > 20);
}

TEST_CASE("layered_model: the liver CT at 12 x 12 x 5 is a 22-layer model", "[data]") {
  const lod::VoxelMeshResult* voxels = test::liverVoxelMesh({12, 12, 5});
  if (!voxels) return;
  const TetMesh& mesh = voxels->mesh;
  auto model = analyzeLayeredModel(mesh);
  REQUIRE(model.isOk());
  CHECK(model->layerCount() == 22);
  CHECK(model->input_tets == 26082);
  requireConsistentModel(mesh, *model);

  // Table 1 style grouping: M = 1, 2, 3, 4, 10 and L_S = ceil(22 / M) = 22, 11, 8, 6, 3.
  struct Row {
    double rate;
    size_t m;
    size_t layers;
  };
  const Row rows[] = {{0.50, 1, 22}, {0.75, 2, 11}, {0.90, 3, 8}, {0.95, 4, 6}, {0.99, 10, 3}};
  std::cout << "liver 12x12x5: N0 = " << model->input_tets << ", L_T = " << model->layerCount()
            << ", border tets " << model->border_tets << "\n"
            << "  rate   M  L_S  target tets  T_S\n";
  for (const Row& row : rows) {
    auto g = groupLayers(row.rate, model->tets_per_layer);
    REQUIRE(g.isOk());
    INFO("rate " << row.rate << ": M = " << g->layers_per_slab << ", L_S = " << g->slabs
                 << ", target " << g->target_tets << " tets, T_S = " << g->tets_per_slab);
    std::printf("  %4.0f%% %3zu %4zu %12.1f %8.1f\n", 100 * row.rate, g->layers_per_slab, g->slabs,
                g->target_tets, g->tets_per_slab);
    CHECK(g->layers_per_slab == row.m);
    CHECK(g->slabs == row.layers);
    CHECK(g->target_tets == Approx((1.0 - row.rate) * 26082.0));
    CHECK(g->tets_per_slab == Approx((1.0 - row.rate) * 26082.0 / double(row.layers)));
    CHECK(g->kept_planes.back() == 22);
  }
}

TEST_CASE("layered_model: a column of more than kMaxLayers layers is out of range, up to it fine") {
  for (const size_t layers : {lod::kMaxLayers, lod::kMaxLayers + 1}) {
    std::vector<std::array<int, 3>> cells;
    for (size_t k = 0; k < layers; ++k) cells.push_back({0, 0, int(k)});
    const lod::TetMesh mesh = test::cubeCellsMesh(cells);
    auto model = lod::analyzeLayeredModel(mesh);
    INFO(layers << " layers: " << model.status().toString());
    if (layers <= lod::kMaxLayers) {
      REQUIRE(model.isOk());
      CHECK(model->layerCount() == layers);
      CHECK(model->tetLayer(mesh, mesh.tetCount() - 1) == layers - 1);
    } else {
      REQUIRE_FALSE(model.isOk());
      CHECK(model.status().code() == StatusCode::kOutOfRange);
      CHECK(model.status().message().find("65536 layers") != std::string::npos);
    }
  }
}
