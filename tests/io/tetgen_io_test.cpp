// Tests of the TetGen .node/.ele reader and writer (io/src/tetgen_io.cpp): round trips, files
// written by tetgen 1.5 and meshio, and one test per way a file pair can be wrong.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <map>
#include <random>
#include <string>

#include "../../io/src/tet_mesh_formats.h"
#include "mesh_fixtures.h"
#include "test_support.h"
#include "tetlod/io/tet_mesh_io.h"

using tetlod::StatusCode;
using tetlod::lod::TetMesh;
using tetlod::test::replacedOnce;
using tetlod::test::volumeByLabel;

namespace {

/// Writes the pair to the scratch folder and reads it back with the TetGen reader.
tetlod::StatusOr<TetMesh> readPair(const std::string& node, const std::string& ele) {
  std::string node_path = tetlod::test::scratchPath("pair.node");
  std::string ele_path = tetlod::test::scratchPath("pair.ele");
  tetlod::test::writeText(node_path, node);
  tetlod::test::writeText(ele_path, ele);
  return tetlod::io::detail::readTetgen(node_path, ele_path);
}

const std::string kNode =
    "# a unit tet and one more point, with an attribute and markers\n"
    "5 3 1 1\n"
    "1 0 0 0 7.5 1\n"
    "2 1 0 0 7.5 1\n"
    "3 0 1 0 7.5 1\n"
    "4 0 0 1 7.5 0\n"
    "5 1 1 1 7.5 0\n";
const std::string kEle =
    "2 4 1\n"
    "1 1 2 3 4 3\n"
    "2 2 5 3 4 -2\n";

}  // namespace

TEST_CASE("tetgen_io: round trip keeps positions bit-exactly and labels, 1-based like tetgen") {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> coord(-10.f, 10.f);
  for (bool labels : {true, false}) {
    TetMesh mesh;
    for (int i = 0; i < 3 * 300; ++i) mesh.positions.push_back(coord(rng));
    mesh.positions[0] = 1e-39f;
    mesh.positions[1] = -3.3e38f;
    std::uniform_int_distribution<uint32_t> vertex(0, 299);
    for (int t = 0; t < 400; ++t) {
      for (int k = 0; k < 4; ++k) mesh.tets.push_back(vertex(rng));
      if (labels) mesh.tet_labels.push_back(int32_t(rng() % 2000) - 1000);
    }
    std::string node = tetlod::test::scratchPath("round.node");
    REQUIRE(tetlod::io::writeTetMesh(node, mesh).isOk());
    auto back = tetlod::io::readTetMesh(tetlod::test::scratchPath("round.ele"));
    INFO((back.isOk() ? "" : back.status().toString()));
    REQUIRE(back.isOk());
    REQUIRE(std::memcmp(back->positions.data(), mesh.positions.data(),
                        mesh.positions.size() * sizeof(float)) == 0);
    REQUIRE(back->tets == mesh.tets);
    REQUIRE(back->tet_labels == mesh.tet_labels);
    auto text = tetlod::test::readBytes(node);
    std::string s(text.begin(), text.end());
    CHECK(s.substr(0, s.find('\n')) == "300  3  0  0");
    CHECK(s.substr(s.find('\n') + 1, 3) == "1  ");
  }
}

TEST_CASE("tetgen_io: files written by tetgen 1.5 read with the right counts and volumes") {
  auto mesh = tetlod::io::readTetMesh(tetlod::test::dataPath("meshes/tetgen_box.1.node"));
  INFO((mesh.isOk() ? "" : mesh.status().toString()));
  REQUIRE(mesh.isOk());
  REQUIRE(mesh->vertexCount() == 112);
  REQUIRE(mesh->tetCount() == 262);
  auto volumes = volumeByLabel(*mesh);
  REQUIRE(volumes.size() == 2);
  CHECK(volumes[1] == Approx(1.0));
  CHECK(volumes[2] == Approx(1.0));
  CHECK(std::count(mesh->tet_labels.begin(), mesh->tet_labels.end(), 2) == 125);
  // Last node: "112  0.32691099177330896  0.3955714884216941  0.64426226386349794  0".
  CHECK(mesh->position(111) ==
        std::array<float, 3>{0.32691099177330896f, 0.3955714884216941f, 0.64426226386349794f});
}

TEST_CASE("tetgen_io: 0-based files written by meshio read with the right counts") {
  auto mesh = tetlod::io::readTetMesh(tetlod::test::dataPath("meshes/meshio_box.ele"));
  INFO((mesh.isOk() ? "" : mesh.status().toString()));
  REQUIRE(mesh.isOk());
  REQUIRE(mesh->vertexCount() == 112);
  REQUIRE(mesh->tetCount() == 262);
  auto volumes = volumeByLabel(*mesh);
  CHECK(volumes[1] == Approx(0.001).epsilon(1e-5));
  CHECK(volumes[2] == Approx(0.001).epsilon(1e-5));
  CHECK(mesh->positions[0] == float(0.3));
}

TEST_CASE("tetgen_io: attributes, markers, comments and 10-node tets") {
  auto mesh = readPair(kNode, kEle);
  INFO((mesh.isOk() ? "" : mesh.status().toString()));
  REQUIRE(mesh.isOk());
  REQUIRE(mesh->vertexCount() == 5);
  REQUIRE(mesh->tets == std::vector<uint32_t>{0, 1, 2, 3, 1, 4, 2, 3});
  REQUIRE(mesh->tet_labels == std::vector<int32_t>{3, -2});

  // 0-based, header without the optional fields, 10-node tets with two attributes.
  mesh = readPair("4 3\n0 0 0 0\n1 1 0 0 # end of line comment\n2 0 1 0\n3 0 0 1\n",
                  "# ten nodes\n1 10 2\n0  0 1 2 3  0 1 2 3 0 1  4.0 0.25\n");
  INFO((mesh.isOk() ? "" : mesh.status().toString()));
  REQUIRE(mesh.isOk());
  REQUIRE(mesh->tets == std::vector<uint32_t>{0, 1, 2, 3});
  REQUIRE(mesh->tet_labels == std::vector<int32_t>{4});

  // No attributes: no labels.
  mesh = readPair(kNode, "1 4 0\n1 1 2 3 4\n");
  REQUIRE(mesh.isOk());
  REQUIRE(mesh->tet_labels.empty());
}

TEST_CASE("tetgen_io: empty files are errors naming the file") {
  auto r = readPair("", kEle);
  REQUIRE_FALSE(r.isOk());
  CHECK(r.status().message().find("pair.node") != std::string::npos);
  r = readPair(kNode, "# nothing here\n");
  REQUIRE_FALSE(r.isOk());
  CHECK(r.status().message().find("pair.ele") != std::string::npos);
  r = tetlod::io::detail::readTetgen(tetlod::test::scratchPath("missing.node"),
                                     tetlod::test::scratchPath("missing.ele"));
  REQUIRE_FALSE(r.isOk());
  CHECK(r.status().code() == StatusCode::kIoError);
  CHECK(r.status().message().find("missing.node") != std::string::npos);
}

TEST_CASE("tetgen_io: wrong headers are errors") {
  REQUIRE_FALSE(readPair("five 3 1 1\n", kEle).isOk());
  REQUIRE_FALSE(readPair(replacedOnce(kNode, "5 3 1 1", "5 3 1 2"), kEle).isOk());
  REQUIRE_FALSE(readPair(replacedOnce(kNode, "5 3 1 1", "-5 3 1 1"), kEle).isOk());
  REQUIRE_FALSE(readPair(kNode, "2 4 x\n").isOk());
  REQUIRE_FALSE(readPair(std::string("\x01\x02\0\0", 4), kEle).isOk());
}

TEST_CASE("tetgen_io: unsupported dimension and nodes per tet are named") {
  auto r = readPair(replacedOnce(kNode, "5 3 1 1", "5 2 1 1"), kEle);
  REQUIRE_FALSE(r.isOk());
  CHECK(r.status().code() == StatusCode::kUnsupported);
  CHECK(r.status().message().find("dimension 2") != std::string::npos);
  r = readPair(kNode, replacedOnce(kEle, "2 4 1", "2 8 1"));
  REQUIRE_FALSE(r.isOk());
  CHECK(r.status().code() == StatusCode::kUnsupported);
  CHECK(r.status().message().find("pair.ele:1") != std::string::npos);
}

TEST_CASE("tetgen_io: every truncated prefix of either file is an error") {
  REQUIRE(readPair(kNode, kEle).isOk());
  // A prefix that ends inside the comment line is still a whole file: start after it.
  size_t node_start = kNode.find('\n') + 1;
  for (size_t n = node_start; n + 1 < kNode.size(); ++n) {
    INFO("node prefix of " << n << " bytes");
    REQUIRE_FALSE(readPair(kNode.substr(0, n), kEle).isOk());
  }
  REQUIRE_FALSE(readPair(kNode.substr(0, node_start), kEle).isOk());
  for (size_t n = 0; n + 1 < kEle.size(); ++n) {
    INFO("ele prefix of " << n << " bytes");
    REQUIRE_FALSE(readPair(kNode, kEle.substr(0, n)).isOk());
  }
}

TEST_CASE("tetgen_io: counts larger than the bytes present are errors without huge allocations") {
  auto r = readPair(replacedOnce(kNode, "5 3 1 1", "1000000000000 3 1 1"), kEle);
  REQUIRE_FALSE(r.isOk());
  CHECK(r.status().message().find("1000000000000") != std::string::npos);
  r = readPair(kNode, replacedOnce(kEle, "2 4 1", "1000000000000 4 1"));
  REQUIRE_FALSE(r.isOk());
  CHECK(r.status().code() == StatusCode::kTruncated);
  REQUIRE_FALSE(readPair(replacedOnce(kNode, "5 3 1 1", "5 3 1000000000000 1"), kEle).isOk());
  REQUIRE_FALSE(readPair(kNode, replacedOnce(kEle, "2 4 1", "2 4 1000000000000")).isOk());
  // Fewer entries than announced, and more.
  REQUIRE_FALSE(readPair(replacedOnce(kNode, "5 3 1 1", "6 3 1 1"), kEle).isOk());
  REQUIRE_FALSE(readPair(replacedOnce(kNode, "5 3 1 1", "4 3 1 1"), kEle).isOk());
}

TEST_CASE("tetgen_io: node numbers out of range or out of order are errors naming the line") {
  for (const char* bad : {"1 1 2 3 6", "1 0 2 3 4", "1 1 2 3 -7"}) {
    INFO(bad);
    auto r = readPair(kNode, replacedOnce(kEle, "1 1 2 3 4", bad));
    REQUIRE_FALSE(r.isOk());
    CHECK(r.status().code() == StatusCode::kOutOfRange);
    CHECK(r.status().message().find("pair.ele:2") != std::string::npos);
  }
  auto r = readPair(replacedOnce(kNode, "3 0 1 0", "7 0 1 0"), kEle);
  REQUIRE_FALSE(r.isOk());
  CHECK(r.status().message().find("pair.node:5") != std::string::npos);
  REQUIRE_FALSE(readPair(replacedOnce(kNode, "1 0 0 0", "5 0 0 0"), kEle).isOk());
  REQUIRE_FALSE(readPair(kNode, replacedOnce(kEle, "2 2 5", "3 2 5")).isOk());
}

TEST_CASE("tetgen_io: NaN and infinite coordinates are errors") {
  for (const char* bad : {"2 nan 0 0", "2 1 -inf 0", "2 1 0 1e40"}) {
    INFO(bad);
    auto r = readPair(replacedOnce(kNode, "2 1 0 0", bad), kEle);
    REQUIRE_FALSE(r.isOk());
    CHECK(r.status().code() == StatusCode::kNonFinite);
  }
}

TEST_CASE("tetgen_io: garbage tokens and non-integer region attributes are errors") {
  auto r = readPair(replacedOnce(kNode, "2 1 0 0", "2 1 O 0"), kEle);
  REQUIRE_FALSE(r.isOk());
  CHECK(r.status().message().find("'O'") != std::string::npos);
  CHECK(r.status().message().find("pair.node:4") != std::string::npos);
  r = readPair(kNode, replacedOnce(kEle, "1 1 2 3 4 3", "1 1 2 3 4 3.5"));
  REQUIRE_FALSE(r.isOk());
  CHECK(r.status().message().find("3.5") != std::string::npos);
  REQUIRE_FALSE(readPair(kNode, replacedOnce(kEle, "1 1 2 3 4 3", "1 1 2 3 4 1e20")).isOk());
  REQUIRE_FALSE(readPair(kNode, replacedOnce(kEle, "1 1 2 3 4 3", "1 1 2 3 4 x")).isOk());
}

TEST_CASE("tetgen_io: random byte mutations never crash and never give an invalid mesh") {
  std::mt19937 rng(6);
  for (int trial = 0; trial < 200; ++trial) {
    std::string node = kNode, ele = kEle;
    std::string& target = (trial % 2) ? node : ele;
    for (int k = 0; k < 2; ++k) {
      const char pool[] = " \n#-0123456789e.";
      target[rng() % target.size()] = (rng() % 4 == 0) ? char(rng()) : pool[rng() % (sizeof pool - 1)];
    }
    auto r = readPair(node, ele);
    if (r.isOk()) REQUIRE(tetlod::io::detail::validateReadMesh("mutated.ele", *r).isOk());
  }
}
