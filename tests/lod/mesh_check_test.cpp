// Tests for lod/src/mesh_check.cpp and lod/src/mesh_quality.cpp: the tet mesh checker.
#include "tetlod/lod/mesh_check.h"

#include <algorithm>
#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include "mesh_asserts.h"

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
