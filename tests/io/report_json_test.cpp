// Tests for io/src/report_json.cpp: the checker report as JSON.
#include "tetlod/io/report_json.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <nlohmann/json.hpp>

#include "mesh_asserts.h"
#include "tetlod/lod/mesh_check.h"

using nlohmann::json;
using tetlod::lod::checkTetMesh;

TEST_CASE("report_json: valid cube report has every section and field") {
  const auto report = checkTetMesh(tetlod::test::unitCubeMesh(2));
  const json doc = json::parse(tetlod::io::meshReportToJson(report));
  CHECK(doc["valid"] == true);
  CHECK(doc["problems"].is_array());
  CHECK(doc["problems"].empty());
  CHECK(doc["vertices"] == 27);
  CHECK(doc["tets"] == 48);
  for (const char* key :
       {"non_finite_vertices", "out_of_range_tets", "repeated_index_tets", "inverted_tets",
        "degenerate_tets", "unreferenced_vertices", "overshared_faces"}) {
    INFO(key);
    CHECK(doc["validity"][key]["count"] == 0);
    CHECK(doc["validity"][key]["first"].is_array());
  }
  CHECK(doc["validity"]["size_mismatch"] == false);
  CHECK(doc["boundary"]["faces"] == 48);
  CHECK(doc["boundary"]["closed"] == true);
  CHECK(doc["boundary"]["edge_manifold"] == true);
  CHECK(doc["boundary"]["vertex_manifold"] == true);
  CHECK(doc["boundary"]["oriented"] == true);
  CHECK(doc["boundary"]["non_manifold_edges"]["count"] == 0);
  CHECK(doc["topology"]["components"] == 1);
  CHECK(doc["topology"]["genus"] == 0);
  CHECK(doc["topology"]["shell_genus"] == json::array({0}));
  CHECK(doc["layers"]["layered"] == true);
  CHECK(doc["layers"]["planes"] == json::array({0.0, 1.0, 2.0}));
  CHECK(doc["layers"]["tets_per_layer"] == json::array({24, 24}));
  CHECK(doc["layers"]["t0"] == 16);
  CHECK(doc["metrics"]["tet_volume"].get<double>() == Approx(8.0));
  CHECK(doc["metrics"]["boundary_volume"].get<double>() == Approx(8.0));
  CHECK(doc["metrics"]["bbox_max"] == json::array({2.0, 2.0, 2.0}));
  CHECK(doc["metrics"]["dihedral_min_deg"].get<double>() == Approx(45.0));
  CHECK(doc["metrics"]["dihedral_max_deg"].get<double>() == Approx(90.0));
}

TEST_CASE("report_json: problems appear as counts, first elements and lines") {
  auto mesh = tetlod::test::unitCubeMesh(1);
  std::swap(mesh.tets[1], mesh.tets[2]);
  mesh.positions[3 * 7] = std::nanf("");
  const auto report = checkTetMesh(mesh);
  const json doc = json::parse(tetlod::io::meshReportToJson(report, -1));
  CHECK(doc["valid"] == false);
  REQUIRE(doc["problems"].size() == report.problems().size());
  CHECK(doc["problems"][0] == report.problems()[0]);
  CHECK(doc["validity"]["non_finite_vertices"]["count"] == 1);
  CHECK(doc["validity"]["non_finite_vertices"]["first"] == json::array({7}));
  CHECK(doc["metrics"]["boundary_volume"].is_null());  // NaN is written as null
  CHECK(doc["layers"]["why_not"].get<std::string>() == report.layers.why_not);
}

TEST_CASE("report_json: edge problem lists give vertex pairs") {
  const auto mesh = tetlod::test::cubeCellsMesh({{0, 0, 0}, {1, 1, 0}});
  const auto report = checkTetMesh(mesh);
  const json doc = json::parse(tetlod::io::meshReportToJson(report));
  const json& edges = doc["boundary"]["non_manifold_edges"];
  CHECK(edges["count"] == 1);
  REQUIRE(edges["first"].size() == 1);
  const auto ends = tetlod::lod::edgeKeyVertices(report.non_manifold_edges.first[0]);
  CHECK(edges["first"][0] == json::array({ends[0], ends[1]}));
  CHECK(doc["valid"] == false);
}

TEST_CASE("report_json: compact and indented forms parse to the same document") {
  const auto report = checkTetMesh(tetlod::test::singleTet());
  const std::string compact = tetlod::io::meshReportToJson(report, -1);
  const std::string pretty = tetlod::io::meshReportToJson(report, 4);
  CHECK(compact.find('\n') == std::string::npos);
  CHECK(pretty.find("\n    \"") != std::string::npos);
  CHECK(json::parse(compact) == json::parse(pretty));
}
