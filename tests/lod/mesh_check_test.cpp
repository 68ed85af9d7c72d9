// Tests for lod/src/mesh_check.cpp and lod/src/mesh_quality.cpp: the tet mesh checker.
#include "tetlod/lod/mesh_check.h"

#include <algorithm>
#include <array>
#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include "liver_fixture.h"
#include "mesh_asserts.h"
#include "random_volumes.h"
#include "tetlod/lod/voxel_mesher.h"

using tetlod::lod::BoundaryFace;
using tetlod::lod::checkTetMesh;
using tetlod::lod::edgeKey;
using tetlod::lod::MeshReport;
using tetlod::lod::TetMesh;
using tetlod::test::cubeCellsMesh;
using tetlod::test::singleTet;
using tetlod::test::unitCubeMesh;

namespace {

bool hasProblem(const MeshReport& r, const std::string& text) {
  for (const std::string& p : r.problems())
    if (p.find(text) != std::string::npos) return true;
  return false;
}

uint32_t vertexAt(const TetMesh& mesh, float x, float y, float z) {
  for (size_t v = 0; v < mesh.vertexCount(); ++v)
    if (mesh.positions[3 * v] == x && mesh.positions[3 * v + 1] == y &&
        mesh.positions[3 * v + 2] == z)
      return uint32_t(v);
  FAIL("no vertex at the given position");
  return 0;
}

TetMesh regularTet() {
  TetMesh mesh;
  mesh.positions = {1, 1, 1, 1, -1, -1, -1, 1, -1, -1, -1, 1};
  mesh.tets = {0, 1, 2, 3};
  // Make it positive whatever the vertex order gives.
  if (checkTetMesh(mesh).inverted_tets.count == 1) std::swap(mesh.tets[1], mesh.tets[2]);
  return mesh;
}

}  // namespace

TEST_CASE("mesh_check: unit cube meshes are valid with exact counts") {
  for (int n = 1; n <= 4; ++n) {
    INFO("n = " << n);
    const TetMesh mesh = unitCubeMesh(n);
    tetlod::test::requireValidTetMesh(mesh);
    const MeshReport r = checkTetMesh(mesh);
    CHECK(r.valid());
    CHECK(r.problems().empty());
    CHECK(r.tets == size_t(6 * n * n * n));
    CHECK(r.vertices == size_t((n + 1) * (n + 1) * (n + 1)));
    CHECK(r.boundary_faces == size_t(n * n * 2 * 6));
    CHECK(r.boundary_vertices == size_t(6 * n * n + 2));  // V = E - F + 2 on a sphere
    CHECK(r.boundary_edges == size_t(3 * r.boundary_faces / 2));
    CHECK(r.closed);
    CHECK(r.edge_manifold);
    CHECK(r.vertex_manifold);
    CHECK(r.oriented);
    CHECK(r.components == 1);
    CHECK(r.boundary_components == 1);
    CHECK(r.genus == 0);
    REQUIRE(r.shell_genus.size() == 1);
    CHECK(r.shell_genus[0] == 0);
    CHECK(r.tet_volume == Approx(double(n) * n * n));
    CHECK(r.boundary_volume == Approx(double(n) * n * n));
    CHECK(r.bbox_min == std::array<double, 3>{0, 0, 0});
    CHECK(r.bbox_max == std::array<double, 3>{double(n), double(n), double(n)});
    // Layers: n + 1 planes z = 0..n, 6 n^2 tets per layer, two of each type per cube.
    CHECK(r.layers.layered);
    CHECK(r.layers.why_not.empty());
    REQUIRE(r.layers.planes.size() == size_t(n + 1));
    for (int i = 0; i <= n; ++i) CHECK(r.layers.planes[i] == Approx(i));
    REQUIRE(r.layers.tets_per_layer.size() == size_t(n));
    for (size_t count : r.layers.tets_per_layer) CHECK(count == size_t(6 * n * n));
    CHECK(r.layers.t0 == size_t(2 * n * n * n));
    CHECK(r.layers.t1 == size_t(2 * n * n * n));
    CHECK(r.layers.t2 == size_t(2 * n * n * n));
  }
}

TEST_CASE("mesh_check: extractBoundary returns outward faces in (tet, face) order") {
  const TetMesh mesh = unitCubeMesh(3);
  const std::vector<BoundaryFace> faces = tetlod::lod::extractBoundary(mesh);
  REQUIRE(faces.size() == 3 * 3 * 2 * 6);
  for (size_t i = 1; i < faces.size(); ++i) {
    const bool ordered = faces[i - 1].tet < faces[i].tet ||
                         (faces[i - 1].tet == faces[i].tet && faces[i - 1].face < faces[i].face);
    CHECK(ordered);
  }
  for (const BoundaryFace& f : faces) {
    double p[3][3];
    for (int k = 0; k < 3; ++k)
      for (int c = 0; c < 3; ++c) p[k][c] = mesh.positions[3 * f.v[k] + c];
    const double u[3] = {p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]};
    const double v[3] = {p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]};
    const double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2],
                         u[0] * v[1] - u[1] * v[0]};
    double centroid_out = 0;  // (centroid - cube centre) . normal
    for (int c = 0; c < 3; ++c) centroid_out += ((p[0][c] + p[1][c] + p[2][c]) / 3.0 - 1.5) * n[c];
    CHECK(centroid_out > 0);
    // The face is the tet's face opposite local vertex `face`.
    const uint32_t* tv = &mesh.tets[4 * f.tet];
    for (uint32_t v : f.v) CHECK(v != tv[f.face]);
  }
}

TEST_CASE("mesh_check: empty mesh is invalid with a clear problem") {
  const MeshReport r = checkTetMesh(TetMesh{});
  CHECK_FALSE(r.valid());
  CHECK(hasProblem(r, "mesh has no tets"));
  CHECK_FALSE(r.layers.layered);
  CHECK(r.boundary_faces == 0);
}

TEST_CASE("mesh_check: inverted tet is detected and named") {
  TetMesh mesh = unitCubeMesh(2);
  std::swap(mesh.tets[4 * 5 + 1], mesh.tets[4 * 5 + 2]);
  const MeshReport r = checkTetMesh(mesh);
  CHECK_FALSE(r.valid());
  CHECK(r.inverted_tets.count == 1);
  REQUIRE(r.inverted_tets.first == std::vector<uint64_t>{5});
  CHECK(hasProblem(r, "1 inverted tet (first: 5)"));
  CHECK(r.degenerate_tets.count == 0);
}

TEST_CASE("mesh_check: problem lines list count and first elements") {
  TetMesh mesh = unitCubeMesh(2);
  for (size_t t : {12, 40, 3}) std::swap(mesh.tets[4 * t], mesh.tets[4 * t + 3]);
  tetlod::lod::CheckOptions options;
  options.max_listed = 2;
  const MeshReport r = checkTetMesh(mesh, options);
  CHECK(r.inverted_tets.count == 3);
  CHECK(r.inverted_tets.first == std::vector<uint64_t>{3, 12});
  CHECK(hasProblem(r, "3 inverted tets (first: 3, 12, ...)"));
}

TEST_CASE("mesh_check: flat tet is degenerate") {
  TetMesh mesh = singleTet();
  // Move the apex (0,0,1) onto the plane z = 0 of the other three vertices.
  mesh.positions[11] = 0.0f;
  mesh.positions[9] = 0.25f;
  mesh.positions[10] = 0.25f;
  const MeshReport r = checkTetMesh(mesh);
  CHECK(r.degenerate_tets.count == 1);
  CHECK(r.inverted_tets.count == 0);
  CHECK(hasProblem(r, "1 degenerate (zero-volume) tet (first: 0)"));
  CHECK_FALSE(r.valid());
  CHECK(r.tet_volume == 0.0);
  CHECK(r.radius_ratio_min == 0.0);
}

TEST_CASE("mesh_check: repeated index is reported without crashing") {
  TetMesh mesh = singleTet();
  mesh.tets = {0, 1, 1, 3};
  const MeshReport r = checkTetMesh(mesh);
  CHECK(r.repeated_index_tets.count == 1);
  CHECK(r.unreferenced_vertices.count == 1);
  CHECK(r.unreferenced_vertices.first == std::vector<uint64_t>{2});
  CHECK_FALSE(r.valid());
  CHECK(hasProblem(r, "1 tet with a repeated index (first: 0)"));
}

TEST_CASE("mesh_check: out-of-range indices and ragged arrays never read out of bounds") {
  TetMesh mesh = unitCubeMesh(1);
  mesh.tets[4 * 2 + 3] = 9;            // == vertex count
  mesh.tets[4 * 4 + 0] = 0xffffffffu;  // far out
  mesh.positions.push_back(1.0f);      // ragged: 28 floats
  mesh.tets.push_back(3);              // ragged: a partial tet
  mesh.tet_labels = {1, 2};            // wrong label count
  const MeshReport r = checkTetMesh(mesh);
  CHECK(r.size_mismatch);
  CHECK(r.out_of_range_tets.count == 2);
  CHECK(r.out_of_range_tets.first == std::vector<uint64_t>{2, 4});
  CHECK(hasProblem(r, "2 tets with out-of-range indices (first: 2, 4)"));
  CHECK(hasProblem(r, "array sizes inconsistent"));
  CHECK_FALSE(r.valid());
  CHECK_FALSE(r.layers.layered);
}

TEST_CASE("mesh_check: NaN and infinite coordinates") {
  TetMesh mesh = unitCubeMesh(1);
  mesh.positions[3 * 4 + 1] = std::nanf("");
  mesh.positions[3 * 6 + 2] = INFINITY;
  const MeshReport r = checkTetMesh(mesh);
  CHECK(r.non_finite_vertices.count == 2);
  CHECK(r.non_finite_vertices.first == std::vector<uint64_t>{4, 6});
  CHECK(hasProblem(r, "2 vertices with non-finite coordinates (first vertices: 4, 6)"));
  CHECK_FALSE(r.valid());
  // Topology is still checked combinatorially.
  CHECK(r.boundary_faces == 12);
  CHECK(r.closed);
  CHECK(std::isnan(r.boundary_volume));
  CHECK(std::isfinite(r.tet_volume));
  CHECK_FALSE(r.layers.layered);
}

TEST_CASE("mesh_check: unreferenced vertex") {
  TetMesh mesh = unitCubeMesh(1);
  mesh.positions.insert(mesh.positions.end(), {5, 5, 5});
  const MeshReport r = checkTetMesh(mesh);
  CHECK(r.unreferenced_vertices.count == 1);
  CHECK(r.unreferenced_vertices.first == std::vector<uint64_t>{8});
  CHECK(hasProblem(r, "1 unreferenced vertex (first: 8)"));
  CHECK_FALSE(r.valid());
  CHECK(r.bbox_max[0] == 5.0);  // the box covers every finite vertex
  CHECK(r.layers.layered);      // only used vertices define planes
  CHECK(r.layers.planes.size() == 2);
}

TEST_CASE("mesh_check: three tets sharing a face") {
  TetMesh mesh;
  mesh.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, -1, 0.2f, 0.2f, 2};
  mesh.tets = {0, 1, 2, 3, 0, 2, 1, 4, 0, 1, 2, 5};
  const MeshReport r = checkTetMesh(mesh);
  CHECK(r.inverted_tets.count == 0);
  CHECK(r.overshared_faces.count == 1);
  CHECK(r.overshared_faces.first == std::vector<uint64_t>{0, 1, 2});
  CHECK(hasProblem(r, "1 face shared by more than two tets (first tets: 0, 1, 2)"));
  CHECK_FALSE(r.valid());
}

TEST_CASE("mesh_check: two cubes touching at an edge give a non-manifold edge") {
  const TetMesh mesh = cubeCellsMesh({{0, 0, 0}, {1, 1, 0}});
  const MeshReport r = checkTetMesh(mesh);
  CHECK(r.inverted_tets.count == 0);
  CHECK(r.components == 2);
  CHECK(r.closed);  // the shared edge is used by 4 faces: even
  CHECK_FALSE(r.edge_manifold);
  CHECK(r.non_manifold_edges.count == 1);
  const uint64_t expected = edgeKey(vertexAt(mesh, 1, 1, 0), vertexAt(mesh, 1, 1, 1));
  REQUIRE(r.non_manifold_edges.first == std::vector<uint64_t>{expected});
  CHECK(hasProblem(r, "1 non-manifold boundary edge"));
  CHECK_FALSE(r.valid());
  const auto ends = tetlod::lod::edgeKeyVertices(expected);
  CHECK(hasProblem(r, std::to_string(ends[0]) + "-" + std::to_string(ends[1])));
}

TEST_CASE("mesh_check: two cubes touching at a vertex give a non-manifold vertex") {
  const TetMesh mesh = cubeCellsMesh({{0, 0, 0}, {1, 1, 1}});
  const MeshReport r = checkTetMesh(mesh);
  CHECK(r.components == 2);
  CHECK(r.closed);
  CHECK(r.edge_manifold);
  CHECK(r.oriented);
  CHECK_FALSE(r.vertex_manifold);
  CHECK(r.non_manifold_vertices.count == 1);
  CHECK(r.non_manifold_vertices.first == std::vector<uint64_t>{vertexAt(mesh, 1, 1, 1)});
  CHECK(r.boundary_components == 2);
  CHECK(r.shell_genus == std::vector<int64_t>{0, 0});
  CHECK(hasProblem(r, "1 non-manifold boundary vertex"));
  CHECK_FALSE(r.valid());
}

TEST_CASE("mesh_check: a flipped tet on the boundary misorients the surface") {
  TetMesh mesh = unitCubeMesh(1);
  std::swap(mesh.tets[1], mesh.tets[2]);
  const MeshReport r = checkTetMesh(mesh);
  CHECK(r.inverted_tets.count == 1);
  CHECK_FALSE(r.oriented);
  CHECK(r.misoriented_edges.count > 0);
  CHECK(hasProblem(r, "misoriented boundary edge"));
  CHECK_FALSE(r.valid());
}

TEST_CASE("mesh_check: a ring of cubes has genus 1") {
  std::vector<std::array<int, 3>> cells;
  for (int x = 0; x < 3; ++x)
    for (int y = 0; y < 3; ++y)
      if (x != 1 || y != 1) cells.push_back({x, y, 0});
  const TetMesh mesh = cubeCellsMesh(cells);
  tetlod::test::requireValidTetMesh(mesh);
  const MeshReport r = checkTetMesh(mesh);
  CHECK(r.genus == 1);
  CHECK(r.shell_genus == std::vector<int64_t>{1});
  CHECK(r.components == 1);
  CHECK(r.boundary_components == 1);
  CHECK(r.tet_volume == Approx(8.0));
  CHECK(r.boundary_volume == Approx(8.0));
  // Two separate rings: two shells of genus 1.
  std::vector<std::array<int, 3>> two = cells;
  for (const auto& c : cells) two.push_back({c[0] + 5, c[1], c[2]});
  const MeshReport r2 = checkTetMesh(cubeCellsMesh(two));
  CHECK(r2.valid());
  CHECK(r2.genus == 2);
  CHECK(r2.shell_genus == std::vector<int64_t>{1, 1});
  CHECK(r2.components == 2);
}

TEST_CASE("mesh_check: a tet spanning three planes is not layered and is named") {
  TetMesh mesh = unitCubeMesh(2);
  // Replace the cube mesh by a single tet with vertices at z = 0, 0, 1, 2 after the cube tets.
  const auto base = static_cast<uint32_t>(mesh.vertexCount());
  mesh.positions.insert(mesh.positions.end(), {5, 0, 0, 6, 0, 0, 5, 1, 1, 5, 0, 2});
  mesh.tets.insert(mesh.tets.end(), {base, base + 1, base + 2, base + 3});
  const MeshReport r = checkTetMesh(mesh);
  CHECK(r.inverted_tets.count == 0);
  CHECK_FALSE(r.layers.layered);
  CHECK(r.layers.not_spanning_adjacent.count == 1);
  CHECK(r.layers.not_spanning_adjacent.first == std::vector<uint64_t>{48});
  CHECK(r.layers.why_not.find("tet 48") != std::string::npos);
  CHECK(r.layers.why_not.find("planes 0, 0, 1, 2") != std::string::npos);
  CHECK(r.layers.planes.size() == 3);
  CHECK(r.valid());  // layering is not a validity condition
}

TEST_CASE("mesh_check: layers of a mesh with two components share planes") {
  const TetMesh mesh = cubeCellsMesh({{0, 0, 0}, {0, 0, 1}, {4, 0, 0}});
  const MeshReport r = checkTetMesh(mesh);
  CHECK(r.valid());
  CHECK(r.components == 2);
  CHECK(r.boundary_components == 2);
  CHECK(r.layers.layered);
  CHECK(r.layers.planes == std::vector<double>{0, 1, 2});
  CHECK(r.layers.tets_per_layer == std::vector<size_t>{12, 6});
  CHECK(r.layers.t0 + r.layers.t1 + r.layers.t2 == 18);
}

TEST_CASE("mesh_check: plane tolerance merges nearly equal z values") {
  TetMesh mesh = unitCubeMesh(2);
  // Shift the top plane vertices by tiny, different amounts.
  for (size_t v = 0; v < mesh.vertexCount(); ++v)
    if (mesh.positions[3 * v + 2] == 2.0f) mesh.positions[3 * v + 2] += (v % 3) * 1e-4f;
  tetlod::lod::CheckOptions strict;
  strict.plane_tolerance = 0;
  CHECK_FALSE(checkTetMesh(mesh, strict).layers.layered);
  tetlod::lod::CheckOptions loose;
  loose.plane_tolerance = 1e-3;
  const MeshReport r = checkTetMesh(mesh, loose);
  CHECK(r.layers.layered);
  CHECK(r.layers.planes.size() == 3);
  CHECK(r.layers.planes[2] == Approx(2.0).margin(2e-4));
}

TEST_CASE("mesh_check: dihedral angles and radius ratio of the cube split and a regular tet") {
  const MeshReport cube = checkTetMesh(unitCubeMesh(3));
  CHECK(cube.dihedral_min == Approx(45.0));
  CHECK(cube.dihedral_p5 == Approx(45.0));
  CHECK(cube.dihedral_median == Approx(60.0));
  CHECK(cube.dihedral_max == Approx(90.0));
  CHECK(cube.radius_ratio_min > 0.5);
  CHECK(cube.radius_ratio_min < 1.0);
  CHECK(cube.radius_ratio_median == Approx(cube.radius_ratio_min).epsilon(1e-6));

  const MeshReport reg = checkTetMesh(regularTet());
  CHECK(reg.valid());
  const double expected = std::acos(1.0 / 3.0) * 180.0 / 3.14159265358979323846;
  CHECK(reg.dihedral_min == Approx(expected));
  CHECK(reg.dihedral_max == Approx(expected));
  CHECK(reg.dihedral_median == Approx(expected).epsilon(1e-5));
  CHECK(reg.radius_ratio_min == Approx(1.0));
  CHECK(reg.radius_ratio_median == Approx(1.0).epsilon(1e-6));

  tetlod::lod::CheckOptions fast;
  fast.quality = false;
  const MeshReport no_quality = checkTetMesh(unitCubeMesh(2), fast);
  CHECK(no_quality.dihedral_min == 0.0);
  CHECK(no_quality.tet_volume == Approx(8.0));
}

namespace {

// The smallest dihedral angle of a tet (degrees), from its outward face normals.
double referenceMinDihedral(const TetMesh& mesh, size_t t) {
  double p[4][3];
  for (int k = 0; k < 4; ++k)
    for (int x = 0; x < 3; ++x) p[k][x] = mesh.positions[3 * size_t(mesh.tets[4 * t + k]) + x];
  double n[4][3];
  for (int f = 0; f < 4; ++f) {
    int q[3], m = 0;
    for (int k = 0; k < 4; ++k)
      if (k != f) q[m++] = k;
    double u[3], w[3];
    for (int x = 0; x < 3; ++x) {
      u[x] = p[q[1]][x] - p[q[0]][x];
      w[x] = p[q[2]][x] - p[q[0]][x];
    }
    double c[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
    double to_f = 0, len = 0;
    for (int x = 0; x < 3; ++x) {
      to_f += c[x] * (p[f][x] - p[q[0]][x]);
      len += c[x] * c[x];
    }
    len = std::sqrt(len) * (to_f > 0 ? -1 : 1);  // outward: away from the opposite vertex
    for (int x = 0; x < 3; ++x) n[f][x] = c[x] / len;
  }
  double best = 180;
  for (int f = 0; f < 4; ++f)
    for (int g = f + 1; g < 4; ++g) {
      const double cs = -(n[f][0] * n[g][0] + n[f][1] * n[g][1] + n[f][2] * n[g][2]);
      best = std::min(best, std::acos(std::clamp(cs, -1.0, 1.0)) * 180.0 / 3.14159265358979323846);
    }
  return best;
}

}  // namespace

TEST_CASE("mesh_check: tets below 1, 5 and 10 degrees agree with a direct count") {
  CHECK(checkTetMesh(unitCubeMesh(3)).tets_below == std::array<size_t, 3>{0, 0, 0});
  // Separate random tets, many of them flat (apex near the base plane): below the histogram
  // path's size and above it.
  std::mt19937 rng(20261214);
  std::uniform_real_distribution<float> coord(-10.0f, 10.0f), lift(0.001f, 3.0f);
  for (size_t count : {size_t(3000), size_t(70000)}) {
    TetMesh mesh;
    while (mesh.tetCount() < count) {
      const uint32_t base = uint32_t(mesh.vertexCount());
      for (int k = 0; k < 3; ++k)
        mesh.positions.insert(mesh.positions.end(), {coord(rng), coord(rng), 0.0f});
      mesh.positions.insert(mesh.positions.end(), {coord(rng), coord(rng), lift(rng)});
      mesh.tets.insert(mesh.tets.end(), {base, base + 1, base + 2, base + 3});
      TetMesh one;
      one.positions.assign(mesh.positions.end() - 12, mesh.positions.end());
      one.tets = {0, 1, 2, 3};
      const MeshReport r = checkTetMesh(one);
      if (r.inverted_tets.count == 1) {
        std::swap(mesh.tets[mesh.tets.size() - 3], mesh.tets[mesh.tets.size() - 2]);
      } else if (!r.valid()) {  // flat in float: drop it
        mesh.tets.resize(mesh.tets.size() - 4);
        mesh.positions.resize(mesh.positions.size() - 12);
      }
    }
    std::array<size_t, 3> expected{0, 0, 0};
    for (size_t t = 0; t < mesh.tetCount(); ++t) {
      const double a = referenceMinDihedral(mesh, t);
      for (size_t k = 0; k < 3; ++k) expected[k] += a < tetlod::lod::kSliverDegrees[k];
    }
    tetlod::lod::CheckOptions no_overlap_test;  // the random tets overlap each other
    no_overlap_test.self_intersections = false;
    const MeshReport r = checkTetMesh(mesh, no_overlap_test);
    REQUIRE(r.valid());
    CHECK(r.tets_below == expected);
    CHECK(expected[0] > 0);
    CHECK(expected[0] < expected[1]);
    CHECK(expected[1] < expected[2]);
    CHECK(expected[2] < count);
  }
}

TEST_CASE("mesh_check: tet and boundary volumes agree on a perturbed mesh") {
  TetMesh mesh = unitCubeMesh(5);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> jitter(-0.2f, 0.2f);
  for (float& x : mesh.positions) x = x * 1.5f + 100.0f + jitter(rng);
  const MeshReport r = checkTetMesh(mesh);
  REQUIRE(r.inverted_tets.count == 0);
  CHECK(r.valid());
  CHECK(r.tet_volume > 0);
  CHECK(r.boundary_volume == Approx(r.tet_volume).epsilon(1e-9));
  CHECK_FALSE(r.layers.layered);
}

TEST_CASE("mesh_check: random garbage meshes never crash") {
  std::mt19937 rng(31337);
  for (int iter = 0; iter < 300; ++iter) {
    TetMesh mesh;
    const int vertices = int(rng() % 12);
    for (int i = 0; i < 3 * vertices + int(rng() % 3); ++i)
      mesh.positions.push_back(rng() % 17 == 0 ? std::nanf("") : float(int(rng() % 5) - 2));
    const int indices = int(rng() % 40);
    for (int i = 0; i < indices; ++i) mesh.tets.push_back(rng() % (vertices + 2));
    const MeshReport r = checkTetMesh(mesh);
    CHECK(r.tets == mesh.tets.size() / 4);
    (void)tetlod::lod::formatMeshReport(r);
  }
}

TEST_CASE("mesh_check: formatted report names sections and problems") {
  TetMesh mesh = unitCubeMesh(2);
  std::swap(mesh.tets[1], mesh.tets[2]);
  const std::string text = tetlod::lod::formatMeshReport(checkTetMesh(mesh));
  for (const char* s : {"Mesh", "Validity", "INVALID", "1 inverted tet (first: 0)", "Boundary",
                        "Topology", "Layers", "T0 / T1 / T2", "Metrics", "dihedral"})
    CHECK(text.find(s) != std::string::npos);
  const std::string ok = tetlod::lod::formatMeshReport(checkTetMesh(unitCubeMesh(2)));
  CHECK(ok.find("VALID") != std::string::npos);
  CHECK(ok.find("INVALID") == std::string::npos);
  const size_t at = ok.find("tets per layer:");
  REQUIRE(at != std::string::npos);
  CHECK(ok.find("24 24", at) != std::string::npos);
}

namespace {

/// `b` appended to `a` with its own vertices (no index shared), shifted by `offset`.
TetMesh withSeparateCopy(const TetMesh& a, const TetMesh& b, std::array<float, 3> offset) {
  TetMesh out = a;
  const auto base = uint32_t(a.vertexCount());
  for (size_t v = 0; v < b.vertexCount(); ++v)
    for (int k = 0; k < 3; ++k) out.positions.push_back(b.positions[3 * v + k] + offset[k]);
  for (uint32_t v : b.tets) out.tets.push_back(base + v);
  return out;
}

/// Every problem count but the self-intersections is zero and the surface is closed, manifold
/// and oriented (what the checker said of such meshes before it tested intersections).
void requireValidButForIntersections(const MeshReport& r) {
  CHECK(r.inverted_tets.count == 0);
  CHECK(r.degenerate_tets.count == 0);
  CHECK(r.overshared_faces.count == 0);
  CHECK(r.non_manifold_edges.count == 0);
  CHECK(r.non_manifold_vertices.count == 0);
  CHECK(r.misoriented_edges.count == 0);
  CHECK(r.closed);
  CHECK(r.oriented);
}

/// A fan of positive tets around the edge (0,0,0)-(0,0,1), apexes on the circle of radius 1 at
/// z = 0.5 at the given angles (degrees), consecutive tets sharing a face.
TetMesh fanAroundEdge(const std::vector<double>& degrees) {
  TetMesh mesh;
  mesh.positions = {0, 0, 0, 0, 0, 1};
  for (double d : degrees) {
    const double a = d * M_PI / 180;
    mesh.positions.insert(mesh.positions.end(),
                          {float(std::cos(a)), float(std::sin(a)), 0.5f});
  }
  for (uint32_t i = 0; i + 1 < degrees.size(); ++i) {
    mesh.tets.insert(mesh.tets.end(), {0, 1, 2 + i, 3 + i});
    if (checkTetMesh(mesh, {}).inverted_tets.count > 0) std::swap(mesh.tets[mesh.tets.size() - 1],
                                                                  mesh.tets[mesh.tets.size() - 2]);
  }
  return mesh;
}

}  // namespace

TEST_CASE("mesh_check: valid meshes have no boundary self-intersection") {
  for (int n = 1; n <= 3; ++n) {
    const MeshReport r = checkTetMesh(unitCubeMesh(n));
    CHECK(r.self_intersections_checked);
    CHECK(r.intersecting_faces.count == 0);
  }
  // Edge- and vertex-touching cubes share those vertices: other problems, but no intersection.
  CHECK(checkTetMesh(cubeCellsMesh({{0, 0, 0}, {1, 1, 0}})).intersecting_faces.count == 0);
  CHECK(checkTetMesh(cubeCellsMesh({{0, 0, 0}, {1, 1, 1}})).intersecting_faces.count == 0);
  // A ring (genus 1), separate cubes, and a cube with a corner pulled out.
  CHECK(checkTetMesh(cubeCellsMesh({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {2, 1, 0}, {2, 2, 0},
                                    {1, 2, 0}, {0, 2, 0}, {0, 1, 0}}))
            .valid());
  CHECK(checkTetMesh(cubeCellsMesh({{0, 0, 0}, {2, 0, 0}})).valid());
  // Seeded random voxel volumes (holes, tunnels, thin parts, cavities) meshed by the mesher.
  for (uint64_t seed = 1; seed <= 12; ++seed) {
    std::string kind;
    const auto mask = tetlod::test::randomVolume(seed, {0, 0, 0}, &kind);
    INFO("seed " << seed << " (" << kind << ")");
    tetlod::lod::VoxelMesherOptions options;
    options.fill_cavities = seed % 2 == 0;
    auto meshed = tetlod::lod::meshVoxels(mask, options);
    if (!meshed.isOk()) continue;  // an empty volume
    tetlod::lod::CheckOptions fast;
    fast.quality = false;
    const MeshReport r = checkTetMesh(meshed->mesh, fast);
    CHECK(r.intersecting_faces.count == 0);
    CHECK(r.valid());
  }
  if (const auto* liver = tetlod::test::liverVoxelMesh({12, 12, 5})) {
    const MeshReport r = checkTetMesh(liver->mesh);
    CHECK(r.intersecting_faces.count == 0);
    CHECK(r.valid());
  }
}

TEST_CASE("mesh_check: two overlapping cubes without shared vertices intersect") {
  const TetMesh cube = unitCubeMesh(1);
  const TetMesh mesh = withSeparateCopy(cube, cube, {0.5f, 0.25f, 0.125f});
  const MeshReport r = checkTetMesh(mesh);
  requireValidButForIntersections(r);
  CHECK(r.components == 2);
  CHECK(r.intersecting_faces.count > 0);
  CHECK_FALSE(r.valid());
  CHECK(hasProblem(r, "pairs of boundary faces intersect (first: "));
  // Every listed pair is one face of each cube (boundary faces 0..11 belong to the first).
  for (uint64_t key : r.intersecting_faces.first) {
    const auto pair = tetlod::lod::edgeKeyVertices(key);
    CHECK(pair[0] < 12);
    CHECK(pair[1] >= 12);
  }
  // One cube inside the other, not touching: no face meets another (volumes overlap, the
  // surface does not intersect; nested shells are a cavity-like configuration).
  TetMesh small = cube;
  for (float& x : small.positions) x = 0.25f + 0.5f * x;
  const MeshReport nested = checkTetMesh(withSeparateCopy(cube, small, {0, 0, 0}));
  CHECK(nested.intersecting_faces.count == 0);
  // Disjoint by one float step: nothing; exactly touching: reported.
  const float gap = std::nextafter(1.0f, 2.0f);
  CHECK(checkTetMesh(withSeparateCopy(cube, cube, {gap, 0, 0})).intersecting_faces.count == 0);
}

TEST_CASE("mesh_check: shells touching with separate vertices intersect") {
  const TetMesh cube = unitCubeMesh(1);
  SECTION("at a whole face") {
    const MeshReport r = checkTetMesh(withSeparateCopy(cube, cube, {1, 0, 0}));
    requireValidButForIntersections(r);
    CHECK(r.boundary_components == 2);
    CHECK(r.intersecting_faces.count >= 2);  // the two coplanar squares overlap
    CHECK_FALSE(r.valid());
  }
  SECTION("at part of a face") {
    const MeshReport r = checkTetMesh(withSeparateCopy(cube, cube, {1, 0.5f, 0.5f}));
    CHECK(r.intersecting_faces.count > 0);
  }
  SECTION("along an edge") {
    const MeshReport r = checkTetMesh(withSeparateCopy(cube, cube, {1, 1, 0}));
    CHECK(r.intersecting_faces.count > 0);
  }
  SECTION("at one point") {
    const MeshReport r = checkTetMesh(withSeparateCopy(cube, cube, {1, 1, 1}));
    CHECK(r.intersecting_faces.count > 0);
  }
  SECTION("a vertex of one on a face of the other") {
    TetMesh tip = singleTet();  // vertex 0 at the origin
    const MeshReport r = checkTetMesh(withSeparateCopy(cube, tip, {0.5f, 0.5f, 1}));
    CHECK(r.intersecting_faces.count > 0);
  }
}

TEST_CASE("mesh_check: folded but positively oriented meshes intersect themselves") {
  SECTION("a fan of tets winding more than once around its edge") {
    // Five apexes at 0, 100, 200, 300 and 400 degrees: the last tet overlaps the first.
    const TetMesh mesh = fanAroundEdge({0, 100, 200, 300, 400});
    const MeshReport r = checkTetMesh(mesh);
    requireValidButForIntersections(r);
    CHECK(r.components == 1);
    CHECK(r.boundary_components == 1);
    CHECK(r.intersecting_faces.count > 0);
    CHECK_FALSE(r.valid());
    // The same fan stopping at 300 degrees is valid.
    CHECK(checkTetMesh(fanAroundEdge({0, 100, 200, 300})).valid());
  }
  SECTION("a fan closing on itself through a duplicated apex (a crack)") {
    // Apexes at 0, 120, 240 and 360 degrees: the first and last coincide in space, so the two
    // end faces lie on each other (same edge, coplanar, same side: a fold).
    TetMesh mesh = fanAroundEdge({0, 120, 240, 360});
    for (int k = 0; k < 3; ++k) mesh.positions[3 * 5 + k] = mesh.positions[3 * 2 + k];  // exact
    tetlod::lod::CheckOptions all;
    all.max_listed = 1000;
    const MeshReport r = checkTetMesh(mesh, all);
    requireValidButForIntersections(r);
    CHECK(r.intersecting_faces.count > 0);
    // The end faces are the boundary faces through the edge 0-1.
    const auto faces = tetlod::lod::extractBoundary(mesh);
    std::vector<uint32_t> end_faces;
    for (uint32_t f = 0; f < faces.size(); ++f) {
      const auto& v = faces[f].v;
      if (std::count(v.begin(), v.end(), 0u) + std::count(v.begin(), v.end(), 1u) == 2)
        end_faces.push_back(f);
    }
    REQUIRE(end_faces.size() == 2);
    const auto& listed = r.intersecting_faces.first;
    CHECK(std::find(listed.begin(), listed.end(), edgeKey(end_faces[0], end_faces[1])) !=
          listed.end());
  }
  SECTION("a tet piercing its neighbour through a shared vertex") {
    TetMesh mesh = singleTet();
    // A long thin tet from vertex 0 through the opposite face of the first.
    mesh.positions.insert(mesh.positions.end(), {1, 1, 0.9f, 1, 0.9f, 1, 0.9f, 1, 1});
    mesh.tets.insert(mesh.tets.end(), {0, 4, 5, 6});
    if (checkTetMesh(mesh, {}).inverted_tets.count > 0) std::swap(mesh.tets[5], mesh.tets[6]);
    const MeshReport r = checkTetMesh(mesh);
    CHECK(r.inverted_tets.count == 0);
    CHECK(r.intersecting_faces.count > 0);
  }
}

TEST_CASE("mesh_check: self-intersection test can be turned off and is formatted") {
  const TetMesh cube = unitCubeMesh(1);
  const TetMesh touching = withSeparateCopy(cube, cube, {1, 0, 0});
  tetlod::lod::CheckOptions off;
  off.self_intersections = false;
  const MeshReport r = checkTetMesh(touching, off);
  CHECK_FALSE(r.self_intersections_checked);
  CHECK(r.intersecting_faces.count == 0);
  CHECK(r.valid());
  CHECK(tetlod::lod::formatMeshReport(r).find("self-intersections:     not checked") !=
        std::string::npos);
  const MeshReport on = checkTetMesh(touching);
  const std::string text = tetlod::lod::formatMeshReport(on);
  CHECK(text.find("pairs of boundary faces intersect (first: ") != std::string::npos);
  CHECK(text.find("face pairs (first: ") != std::string::npos);
  CHECK(tetlod::lod::formatMeshReport(checkTetMesh(cube)).find("self-intersections:     none") !=
        std::string::npos);
  // Listing is bounded by max_listed and in increasing pair order.
  tetlod::lod::CheckOptions one;
  one.max_listed = 1;
  const MeshReport listed = checkTetMesh(touching, one);
  CHECK(listed.intersecting_faces.first.size() == 1);
  CHECK(listed.intersecting_faces.count == on.intersecting_faces.count);
  CHECK(std::is_sorted(on.intersecting_faces.first.begin(), on.intersecting_faces.first.end()));
}

TEST_CASE("mesh_check: random rigid copies agree with a separating-axis oracle") {
  // Two unit cubes, the second rotated about z and shifted: their boundaries meet exactly when
  // the convex solids overlap or touch and neither is strictly inside the other (never here:
  // same size). Separating-axis test of two boxes in the plane (z ranges overlap fully).
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> angle(0, M_PI / 2), shift(-1.6, 1.6);
  const TetMesh cube = unitCubeMesh(1);
  int hits = 0, misses = 0;
  for (int iter = 0; iter < 200; ++iter) {
    const double a = angle(rng), dx = shift(rng), dy = shift(rng);
    TetMesh other = cube;
    for (size_t v = 0; v < other.vertexCount(); ++v) {
      const double x = other.positions[3 * v] - 0.5, y = other.positions[3 * v + 1] - 0.5;
      other.positions[3 * v] = float(0.5 + dx + std::cos(a) * x - std::sin(a) * y);
      other.positions[3 * v + 1] = float(0.5 + dy + std::sin(a) * x + std::cos(a) * y);
    }
    // Oracle on the float corners: squares overlap unless a separating axis (an edge normal of
    // either) keeps them apart with a margin; skip near-touching cases.
    std::vector<std::array<double, 2>> p, q;
    for (size_t v = 0; v < cube.vertexCount(); ++v)
      if (cube.positions[3 * v + 2] == 0) {
        p.push_back({cube.positions[3 * v], cube.positions[3 * v + 1]});
        q.push_back({other.positions[3 * v], other.positions[3 * v + 1]});
      }
    double separation = -1e9;
    for (const double axis_angle : {0.0, M_PI / 2, a, a + M_PI / 2}) {
      const double ux = std::cos(axis_angle), uy = std::sin(axis_angle);
      double pmin = 1e9, pmax = -1e9, qmin = 1e9, qmax = -1e9;
      for (const auto& c : p) {
        pmin = std::min(pmin, c[0] * ux + c[1] * uy);
        pmax = std::max(pmax, c[0] * ux + c[1] * uy);
      }
      for (const auto& c : q) {
        qmin = std::min(qmin, c[0] * ux + c[1] * uy);
        qmax = std::max(qmax, c[0] * ux + c[1] * uy);
      }
      separation = std::max(separation, std::max(qmin - pmax, pmin - qmax));
    }
    if (std::abs(separation) < 1e-4) continue;
    const bool expected = separation < 0;
    tetlod::lod::CheckOptions fast;
    fast.quality = false;  // the quality histograms cost a fixed ~10 ms per call under ASan
    const MeshReport r = checkTetMesh(withSeparateCopy(cube, other, {0, 0, 0}), fast);
    INFO("iteration " << iter << " angle " << a << " shift " << dx << ", " << dy);
    CHECK((r.intersecting_faces.count > 0) == expected);
    (expected ? hits : misses)++;
  }
  CHECK(hits > 20);
  CHECK(misses > 20);
}

TEST_CASE("mesh_check: self-intersection timings on the liver", "[.][perf]") {
  for (const std::array<int, 3> factors : {std::array<int, 3>{12, 12, 5},
                                            std::array<int, 3>{2, 2, 2},
                                            std::array<int, 3>{1, 1, 1}}) {
    const auto* liver = tetlod::test::liverVoxelMesh(factors);
    if (liver == nullptr) return;
    tetlod::lod::CheckOptions off;
    off.self_intersections = false;
    double seconds[2];
    MeshReport reports[2];
    for (int with = 0; with < 2; ++with) {
      const auto start = std::chrono::steady_clock::now();
      reports[with] = checkTetMesh(liver->mesh, with ? tetlod::lod::CheckOptions{} : off);
      seconds[with] =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    }
    std::printf("liver %dx%dx%d: %zu tets, %zu boundary faces: check %.3f s without, %.3f s with "
                "self-intersections (%zu pairs)\n",
                factors[0], factors[1], factors[2], reports[1].tets, reports[1].boundary_faces,
                seconds[0], seconds[1], reports[1].intersecting_faces.count);
    CHECK(reports[1].intersecting_faces.count == 0);
  }
}

TEST_CASE("mesh_check: full-resolution scale benchmark", "[.][perf]") {
  const int n = 148;  // 19.4 M tets, 3.3 M vertices, like the liver mesh
  const TetMesh mesh = unitCubeMesh(n);
  const auto start = std::chrono::steady_clock::now();
  const MeshReport r = checkTetMesh(mesh);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("checkTetMesh on %zu tets: %.2f s\n", r.tets, seconds);
  CHECK(r.valid());
  CHECK(r.boundary_faces == size_t(n) * n * 12);
}

TEST_CASE("mesh_check: a mesh of several face-matching chunks gives the same exact counts") {
  // 40^3 cubes: 384 000 tets, 1.5 M faces, more than one chunk of the face matching
  // (2^20 faces each).
  const int n = 40;
  TetMesh mesh = unitCubeMesh(n);
  // Vertex ids shuffled, so that a face's smallest vertex falls in any chunk.
  std::vector<uint32_t> perm(mesh.vertexCount());
  for (size_t v = 0; v < perm.size(); ++v) perm[v] = uint32_t(v);
  std::mt19937 rng(7);
  std::shuffle(perm.begin(), perm.end(), rng);
  TetMesh shuffled;
  shuffled.positions.resize(mesh.positions.size());
  for (size_t v = 0; v < perm.size(); ++v)
    for (int k = 0; k < 3; ++k) shuffled.positions[3 * perm[v] + k] = mesh.positions[3 * v + k];
  shuffled.tets = mesh.tets;
  for (uint32_t& v : shuffled.tets) v = perm[v];
  for (const TetMesh* m : {&mesh, &shuffled}) {
    const MeshReport r = checkTetMesh(*m);
    CHECK(r.valid());
    CHECK(r.tets == size_t(6 * n * n * n));
    CHECK(r.boundary_faces == size_t(n * n * 2 * 6));
    CHECK(r.boundary_vertices == size_t(6 * n * n + 2));
    CHECK(r.closed);
    CHECK(r.edge_manifold);
    CHECK(r.vertex_manifold);
    CHECK(r.components == 1);
    CHECK(r.boundary_components == 1);
    // The boundary faces are the same (tet, face) pairs, with the same vertices up to the
    // renumbering.
  }
  const std::vector<BoundaryFace> a = tetlod::lod::extractBoundary(mesh);
  const std::vector<BoundaryFace> b = tetlod::lod::extractBoundary(shuffled);
  REQUIRE(a.size() == b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    CHECK(a[i].tet == b[i].tet);
    CHECK(a[i].face == b[i].face);
    for (int k = 0; k < 3; ++k) CHECK(perm[a[i].v[k]] == b[i].v[k]);
  }
  // One thread or two (a mesh this large uses several by default): the same report.
  tetlod::lod::CheckOptions one, two;
  one.threads = 1;
  two.threads = 2;
  const MeshReport r1 = checkTetMesh(shuffled, one), r2 = checkTetMesh(shuffled, two);
  CHECK(r1.valid());
  CHECK(r1.tet_volume == r2.tet_volume);
  CHECK(r1.dihedral_min == r2.dihedral_min);
  CHECK(r1.dihedral_median == r2.dihedral_median);
  CHECK(r1.boundary_faces == r2.boundary_faces);
  CHECK(r1.intersecting_faces.count == r2.intersecting_faces.count);
  CHECK(r1.self_intersections_checked);
  CHECK(tetlod::lod::formatMeshReport(r1) == tetlod::lod::formatMeshReport(r2));
  // Every tet twice (3 M faces, three chunks): each interior face is now in four tets, each
  // boundary face in two, so every face of every chunk is counted.
  TetMesh doubled = shuffled;
  doubled.tets.insert(doubled.tets.end(), shuffled.tets.begin(), shuffled.tets.end());
  const MeshReport r = checkTetMesh(doubled);
  CHECK_FALSE(r.valid());
  CHECK(r.overshared_faces.count == (4 * size_t(6 * n * n * n) - a.size()) / 2);
  CHECK(r.boundary_faces == 0);
}
