// Tests of the MEDIT .mesh reader and writer (io/src/medit_io.cpp): round trips, files written by
// tetgen (-g) and meshio, skipped sections, and one test per way a file can be wrong.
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
using tetlod::io::TetMeshFormat;
using tetlod::lod::TetMesh;
using tetlod::test::replacedOnce;
using tetlod::test::volumeByLabel;

namespace {

TetMesh randomMeditMesh(uint32_t seed, size_t nv, size_t nt, bool labels) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> coord(-50.f, 50.f);
  TetMesh mesh;
  for (size_t i = 0; i < 3 * nv; ++i) mesh.positions.push_back(coord(rng));
  mesh.positions[0] = 1e-40f;
  mesh.positions[1] = 3.4e38f;
  mesh.positions[2] = -0.0f;
  std::uniform_int_distribution<uint32_t> vertex(0, uint32_t(nv - 1));
  std::uniform_int_distribution<int32_t> label(-3, 2000000000);
  for (size_t t = 0; t < nt; ++t) {
    for (int k = 0; k < 4; ++k) mesh.tets.push_back(vertex(rng));
    if (labels) mesh.tet_labels.push_back(label(rng) | 1);  // never all zero
  }
  return mesh;
}

tetlod::StatusOr<TetMesh> readMeditText(const std::string& text, const std::string& name = "bad.mesh") {
  return tetlod::io::detail::readMedit(name, std::vector<uint8_t>(text.begin(), text.end()));
}

const char kOneTet[] =
    "MeshVersionFormatted 2\n"
    "Dimension 3\n"
    "Vertices\n"
    "4\n"
    "0 0 0 0\n"
    "1 0 0 0\n"
    "0 1 0 0\n"
    "0 0 1 0\n"
    "Tetrahedra\n"
    "1\n"
    "1 2 3 4 5\n"
    "End\n";

}  // namespace

TEST_CASE("medit_io: round trip keeps positions bit-exactly and labels") {
  for (bool labels : {true, false}) {
    TetMesh mesh = randomMeditMesh(labels ? 1 : 2, 500, 700, labels);
    std::string path = tetlod::test::scratchPath("round.mesh");
    REQUIRE(tetlod::io::writeTetMesh(path, mesh).isOk());
    auto back = tetlod::io::readTetMesh(path);
    REQUIRE(back.isOk());
    REQUIRE(std::memcmp(back->positions.data(), mesh.positions.data(),
                        mesh.positions.size() * sizeof(float)) == 0);
    REQUIRE(back->tets == mesh.tets);
    REQUIRE(back->tet_labels == mesh.tet_labels);  // all-zero references read as no labels
  }
}

TEST_CASE("medit_io: a file written by tetgen -g reads with the right counts and volumes") {
  auto mesh = tetlod::io::readTetMesh(tetlod::test::dataPath("meshes/tetgen_box.1.mesh"));
  INFO((mesh.isOk() ? "" : mesh.status().toString()));
  REQUIRE(mesh.isOk());
  REQUIRE(mesh->vertexCount() == 112);
  REQUIRE(mesh->tetCount() == 262);  // Triangles, Corners and Edges are skipped
  auto volumes = volumeByLabel(*mesh);
  REQUIRE(volumes.size() == 2);
  CHECK(volumes[1] == Approx(1.0));
  CHECK(volumes[2] == Approx(1.0));
  CHECK(std::count(mesh->tet_labels.begin(), mesh->tet_labels.end(), 1) == 137);
  CHECK(mesh->position(2) == std::array<float, 3>{2, 0, 0});
}

TEST_CASE("medit_io: a file written by meshio reads with the right counts and volumes") {
  auto mesh = tetlod::io::readTetMesh(tetlod::test::dataPath("meshes/meshio_box_tri.mesh"));
  REQUIRE(mesh.isOk());
  REQUIRE(mesh->vertexCount() == 112);
  REQUIRE(mesh->tetCount() == 262);
  auto volumes = volumeByLabel(*mesh);
  REQUIRE(volumes.size() == 2);  // the triangles' reference 7 is not a tet label
  CHECK(volumes[1] == Approx(0.001).epsilon(1e-5));
  CHECK(volumes[2] == Approx(0.001).epsilon(1e-5));
  CHECK(mesh->positions[0] == float(0.3));
  CHECK(mesh->positions[1] == float(-0.7));
}

TEST_CASE("medit_io: other sections are skipped by their counts; keywords and layout vary") {
  const std::string text =
      "# comment before the header\n"
      "MeshVersionFormatted\n1\n\n"
      "Dimension\n3\n"
      "vertices # lower case keyword, comment after it\n"
      "5\n"
      "0 0 0 1\n1 0 0 1\n0 1 0 1\n0 0 1 1\n1.5D+00 1 1 1\n"
      "Edges 2\n1 2 0\n2 3 0\n"
      "Corners 1 5\n"
      "Ridges 2 1 2\n"
      "RequiredVertices 3 1 2 3\n"
      "Triangles 1\n1 2 3 4\n"
      "Normals 1\n0 0 1\n"
      "NormalAtVertices 1\n1 1\n"
      "Tetrahedra 1\n1 2 3 4 9\n"
      "TetrahedraP2 1\n2 5 3 4 1 1 1 1 1 1 -4\n"
      "End\n";
  auto mesh = readMeditText(text);
  INFO((mesh.isOk() ? "" : mesh.status().toString()));
  REQUIRE(mesh.isOk());
  REQUIRE(mesh->vertexCount() == 5);
  REQUIRE(mesh->tets == std::vector<uint32_t>{0, 1, 2, 3, 1, 4, 2, 3});
  REQUIRE(mesh->tet_labels == std::vector<int32_t>{9, -4});
  CHECK(mesh->positions[12] == 1.5f);
}

TEST_CASE("medit_io: empty file is an error naming the file") {
  for (const char* text : {"", "  \n# only a comment\n"}) {
    auto r = readMeditText(text, "empty.mesh");
    REQUIRE_FALSE(r.isOk());
    CHECK(r.status().message().find("empty.mesh") != std::string::npos);
  }
}

TEST_CASE("medit_io: a file without MeshVersionFormatted is an error") {
  auto r = readMeditText("Dimension 3\nVertices 0\nEnd\n");
  REQUIRE_FALSE(r.isOk());
  CHECK(r.status().code() == StatusCode::kParseError);
  CHECK(r.status().message().find("MeshVersionFormatted") != std::string::npos);
  CHECK(r.status().message().find("bad.mesh:1") != std::string::npos);
}

TEST_CASE("medit_io: unsupported version and dimension are named") {
  auto r = readMeditText(replacedOnce(kOneTet, "MeshVersionFormatted 2", "MeshVersionFormatted 9"));
  REQUIRE_FALSE(r.isOk());
  CHECK(r.status().code() == StatusCode::kUnsupported);
  CHECK(r.status().message().find("9") != std::string::npos);
  r = readMeditText(replacedOnce(kOneTet, "Dimension 3", "Dimension 2"));
  REQUIRE_FALSE(r.isOk());
  CHECK(r.status().code() == StatusCode::kUnsupported);
  CHECK(r.status().message().find("Dimension 2") != std::string::npos);
}

TEST_CASE("medit_io: binary .meshb content is rejected with a clear message") {
  std::vector<uint8_t> meshb = {1, 0, 0, 0, 2, 0, 0, 0, 3, 0, 0, 0, 20, 0, 0, 0};
  auto r = tetlod::io::detail::readMedit("cube.meshb", meshb);
  REQUIRE_FALSE(r.isOk());
  CHECK(r.status().code() == StatusCode::kUnsupported);
  CHECK(r.status().message().find(".meshb") != std::string::npos);
  std::vector<uint8_t> big_endian = {0, 0, 0, 1, 0, 0, 0, 2};
  REQUIRE_FALSE(tetlod::io::detail::readMedit("cube.meshb", big_endian).isOk());

  // Through the public reader, a .meshb path reaches the same message.
  std::string path = tetlod::test::scratchPath("cube.meshb");
  tetlod::test::writeBytes(path, meshb);
  auto via_path = tetlod::io::readTetMesh(path);
  REQUIRE_FALSE(via_path.isOk());
  CHECK(via_path.status().code() == StatusCode::kUnsupported);
  CHECK(via_path.status().message().find("cube.meshb") != std::string::npos);
}

TEST_CASE("medit_io: every truncated prefix of a valid file is an error") {
  const std::string text = kOneTet;
  REQUIRE(readMeditText(text).isOk());
  size_t end = text.find_last_not_of("\n") + 1;
  for (size_t n = 0; n < end; ++n) {
    INFO("prefix of " << n << " bytes");
    REQUIRE_FALSE(readMeditText(text.substr(0, n)).isOk());
  }
}

TEST_CASE("medit_io: counts larger than the bytes present are errors without huge allocations") {
  for (const char* section : {"Vertices\n4", "Tetrahedra\n1"}) {
    std::string name(section, std::strchr(section, '\n'));
    auto r = readMeditText(replacedOnce(kOneTet, section, name + "\n1000000000000"));
    REQUIRE_FALSE(r.isOk());
    CHECK(r.status().code() == StatusCode::kTruncated);
    CHECK(r.status().message().find("1000000000000") != std::string::npos);
  }
  REQUIRE_FALSE(readMeditText(replacedOnce(kOneTet, "End", "Triangles 1000000000000\nEnd")).isOk());
  REQUIRE_FALSE(readMeditText(replacedOnce(kOneTet, "Vertices\n4", "Vertices\n-4")).isOk());
}

TEST_CASE("medit_io: vertex numbers out of range are errors naming the line") {
  for (const char* bad : {"1 2 3 5 5", "0 2 3 4 5", "1 2 3 -1 5", "1 2 3 99999999999 5"}) {
    INFO(bad);
    auto r = readMeditText(replacedOnce(kOneTet, "1 2 3 4 5", bad));
    REQUIRE_FALSE(r.isOk());
    CHECK(r.status().code() == StatusCode::kOutOfRange);
    CHECK(r.status().message().find("bad.mesh:11") != std::string::npos);
  }
  auto r = readMeditText(replacedOnce(kOneTet, "1 2 3 4 5", "1 2 3 4 99999999999"));
  REQUIRE_FALSE(r.isOk());
  CHECK(r.status().code() == StatusCode::kOutOfRange);
}

TEST_CASE("medit_io: NaN and infinite coordinates are errors") {
  for (const char* bad : {"nan 0 0 0", "1 inf 0 0", "1 0 -1e39 0"}) {
    INFO(bad);
    auto r = readMeditText(replacedOnce(kOneTet, "1 0 0 0", bad));
    REQUIRE_FALSE(r.isOk());
    CHECK(r.status().code() == StatusCode::kNonFinite);
  }
}

TEST_CASE("medit_io: garbage tokens, unknown keywords and a missing End are errors") {
  auto r = readMeditText(replacedOnce(kOneTet, "1 0 0 0", "1 zero 0 0"));
  REQUIRE_FALSE(r.isOk());
  CHECK(r.status().message().find("'zero'") != std::string::npos);
  CHECK(r.status().message().find("bad.mesh:6") != std::string::npos);
  r = readMeditText(replacedOnce(kOneTet, "End", "Polyhedra 1\nEnd"));
  REQUIRE_FALSE(r.isOk());
  CHECK(r.status().message().find("Polyhedra") != std::string::npos);
  r = readMeditText(replacedOnce(kOneTet, "End\n", ""));
  REQUIRE_FALSE(r.isOk());
  CHECK(r.status().code() == StatusCode::kTruncated);
  CHECK(r.status().message().find("End") != std::string::npos);
  REQUIRE_FALSE(readMeditText(replacedOnce(kOneTet, "Vertices\n4", "Vertices\n4\n0 0 0 0")).isOk());
}

TEST_CASE("medit_io: random byte mutations never crash and never give an invalid mesh") {
  auto bytes = tetlod::test::readBytes(tetlod::test::dataPath("meshes/tetgen_box.1.mesh"));
  std::string original(bytes.begin(), bytes.end());
  std::mt19937 rng(5);
  for (int trial = 0; trial < 300; ++trial) {
    std::string bad = original;
    for (int k = 0; k < 3; ++k) {
      const char pool[] = " \n#-0123456789eE.";
      bad[rng() % bad.size()] = (rng() % 4 == 0) ? char(rng()) : pool[rng() % (sizeof pool - 1)];
    }
    auto r = readMeditText(bad);
    if (r.isOk()) REQUIRE(tetlod::io::detail::validateReadMesh("mutated.mesh", *r).isOk());
  }
}
