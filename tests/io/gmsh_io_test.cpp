// Tests of the Gmsh .msh reader and writer (io/src/gmsh_io.cpp): files made by gmsh 4.8 and by
// meshio (tests/data/meshes/make_gmsh_vtk.sh), bit-exact round trips through the four writers,
// sparse node tags and parametric nodes, and one test per way a file can be wrong, including
// every truncated prefix of small ASCII and binary files.
#include <catch2/catch.hpp>
#include <cfloat>
#include <cmath>
#include <cstring>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "../../io/src/tet_mesh_formats.h"
#include "mesh_fixtures.h"
#include "test_support.h"
#include "tetlod/io/tet_mesh_io.h"

using tetlod::StatusCode;
using tetlod::io::TetMeshFormat;
using tetlod::lod::TetMesh;
using tetlod::test::randomBitsMesh;
using tetlod::test::requireSameBits;
using tetlod::test::requireTwoBoxes;
using tetlod::test::signedTetVolume;
using tetlod::test::tinyMesh;

namespace {

const TetMeshFormat kGmshFormats[] = {TetMeshFormat::kGmsh22Ascii, TetMeshFormat::kGmsh22Binary,
                                      TetMeshFormat::kGmsh41Ascii, TetMeshFormat::kGmsh41Binary};

/// Labels in -3..40 (0, "no physical group", included); tet 0 labelled 7 so that labels are
/// never all zero.
TetMesh randomMesh(uint32_t seed, size_t nv, size_t nt, bool labels) {
  // -FLT_MAX: its shortest text reads back as a double above FLT_MAX.
  TetMesh m = randomBitsMesh(seed, nv, nt, labels, -3.4028235e38f, -3, 40);
  if (labels && nt > 0) m.tet_labels[0] = 7;
  return m;
}

std::string extFor(TetMeshFormat) {
  return ".msh";
}

std::string text(const std::vector<uint8_t>& b) {
  return std::string(b.begin(), b.end());
}
std::vector<uint8_t> bytesOf(const std::string& s) {
  return std::vector<uint8_t>(s.begin(), s.end());
}

tetlod::StatusOr<TetMesh> readText(const std::string& s, const std::string& name = "t.msh") {
  return tetlod::io::detail::readGmsh(name, bytesOf(s));
}

/// Expects an error whose message names the file and `where` (a line or byte position).
void requireError(const tetlod::StatusOr<TetMesh>& r, StatusCode code,
                  const std::string& where = "") {
  REQUIRE_FALSE(r.isOk());
  INFO(r.status().toString());
  CHECK(r.status().code() == code);
  CHECK(r.status().message().find("t.msh") != std::string::npos);
  if (!where.empty()) CHECK(r.status().message().find(where) != std::string::npos);
}

const char kTetAscii41[] =
    "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n"
    "$Nodes\n1 4 1 4\n3 1 0 4\n1\n2\n3\n4\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n$EndNodes\n"
    "$Elements\n1 1 1 1\n3 1 4 1\n1 1 2 3 4\n$EndElements\n";

const char kTetAscii22[] =
    "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n"
    "$Nodes\n4\n1 0 0 0\n2 1 0 0\n3 0 1 0\n4 0 0 1\n$EndNodes\n"
    "$Elements\n1\n1 4 2 6 1 1 2 3 4\n$EndElements\n";

}  // namespace

TEST_CASE("gmsh_io: reads files written by gmsh 4.8 (2.2 and 4.1, ASCII and binary)") {
  for (const char* name : {"two_boxes_gmsh22_ascii.msh", "two_boxes_gmsh22_binary.msh",
                           "two_boxes_gmsh41_ascii.msh", "two_boxes_gmsh41_binary.msh"}) {
    INFO(name);
    auto r = tetlod::io::readTetMesh(tetlod::test::dataPath(std::string("meshes/") + name));
    INFO(r.status().toString());
    REQUIRE(r.isOk());
    requireTwoBoxes(*r, 78, 200);
  }
}

TEST_CASE("gmsh_io: reads files written by meshio (gmsh22 and gmsh 4.1, ASCII and binary)") {
  for (const char* name :
       {"two_boxes_meshio_gmsh22_ascii.msh", "two_boxes_meshio_gmsh22_binary.msh",
        "two_boxes_meshio_gmsh41_ascii.msh", "two_boxes_meshio_gmsh41_binary.msh"}) {
    INFO(name);
    auto r = tetlod::io::readTetMesh(tetlod::test::dataPath(std::string("meshes/") + name));
    INFO(r.status().toString());
    REQUIRE(r.isOk());
    requireTwoBoxes(*r, 78, 200);
  }
}

TEST_CASE("gmsh_io: second-order tets (type 11) keep their corners") {
  for (const char* name :
       {"two_boxes_gmsh22_order2_ascii.msh", "two_boxes_gmsh41_order2_binary.msh"}) {
    INFO(name);
    auto r = tetlod::io::readTetMesh(tetlod::test::dataPath(std::string("meshes/") + name));
    INFO(r.status().toString());
    REQUIRE(r.isOk());
    requireTwoBoxes(*r, 113, 48);  // all nodes kept, mid-edge nodes included, in file order
  }
}

TEST_CASE("gmsh_io: round trip through every Gmsh writer is bit-exact and keeps labels") {
  for (bool labels : {true, false}) {
    TetMesh mesh = randomMesh(labels ? 11 : 12, 300, 500, labels);
    for (TetMeshFormat f : kGmshFormats) {
      INFO(tetlod::io::tetMeshFormatName(f) << " labels=" << labels);
      std::string path = tetlod::test::scratchPath(
          std::string("rt_") + tetlod::io::tetMeshFormatName(f) + (labels ? "_l" : "") + extFor(f));
      auto w = tetlod::io::writeTetMesh(path, mesh, f);
      INFO(w.toString());
      REQUIRE(w.isOk());
      auto r = tetlod::io::readTetMesh(path);
      INFO(r.status().toString());
      REQUIRE(r.isOk());
      requireSameBits(mesh, *r);
    }
  }
}

TEST_CASE("gmsh_io: empty meshes and single-label meshes round trip") {
  TetMesh empty;
  TetMesh points;
  points.positions = {1, 2, 3, 4, 5, 6};
  TetMesh one = tinyMesh();
  one.tet_labels = {42, 42};
  for (TetMeshFormat f : kGmshFormats) {
    for (const TetMesh* m : {&empty, &points, &one}) {
      std::string path = tetlod::test::scratchPath(std::string("small_") +
                                                   tetlod::io::tetMeshFormatName(f) + ".msh");
      REQUIRE(tetlod::io::writeTetMesh(path, *m, f).isOk());
      auto r = tetlod::io::readTetMesh(path);
      INFO(tetlod::io::tetMeshFormatName(f) << ": " << r.status().toString());
      REQUIRE(r.isOk());
      requireSameBits(*m, *r);
    }
  }
}

TEST_CASE("gmsh_io: default .msh output is MSH 4.1 binary") {
  std::string path = tetlod::test::scratchPath("default.msh");
  REQUIRE(tetlod::io::writeTetMesh(path, tinyMesh()).isOk());
  std::string s = text(tetlod::test::readBytes(path));
  CHECK(s.rfind("$MeshFormat\n4.1 1 8\n", 0) == 0);
}

TEST_CASE("gmsh_io: sparse and unordered node tags map to file order") {
  // Tags far apart (sorted table) and shuffled; nodes keep file order.
  const std::string sparse =
      "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n"
      "$Nodes\n2 4 7 9000000000\n"
      "3 1 0 2\n9000000000\n7\n0 0 1\n0 0 0\n"
      "3 1 0 2\n500\n12\n1 0 0\n0 1 0\n$EndNodes\n"
      "$Elements\n1 1 3 3\n3 1 4 1\n3 7 500 12 9000000000\n$EndElements\n";
  auto r = readText(sparse);
  INFO(r.status().toString());
  REQUIRE(r.isOk());
  REQUIRE(r->vertexCount() == 4);
  CHECK(r->tets == std::vector<uint32_t>{1, 2, 3, 0});
  CHECK(r->position(0) == std::array<float, 3>{0, 0, 1});
  CHECK(signedTetVolume(*r, 0) > 0);
  // No $Entities, so no physical tags, and a single entity: no labels.
  CHECK(r->tet_labels.empty());

  // Dense but shuffled tags in 2.2, with physical tags.
  const std::string dense =
      "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n"
      "$Nodes\n5\n4 0 0 1\n2 1 0 0\n1 0 0 0\n3 0 1 0\n5 1 1 1\n$EndNodes\n"
      "$Elements\n3\n10 15 2 0 1 5\n11 4 2 8 2 1 2 3 4\n12 2 2 0 3 1 2 3\n$EndElements\n";
  r = readText(dense);
  INFO(r.status().toString());
  REQUIRE(r.isOk());
  CHECK(r->tets == std::vector<uint32_t>{2, 1, 3, 0});
  CHECK(r->tet_labels == std::vector<int32_t>{8});
}

TEST_CASE("gmsh_io: 4.1 parametric nodes, $Entities physical tags and skipped sections") {
  const std::string ascii =
      "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n"
      "$PhysicalNames\n1\n3 77 \"tissue\"\n$EndPhysicalNames\n"
      "$Entities\n0 0 1 2\n"
      "1 0 0 0 1 1 1 0 0\n"
      "4 0 0 0 1 1 1 1 77 1 1\n"
      "6 0 0 0 1 1 1 0 1 1\n$EndEntities\n"
      "$Comments\nanything $Nodes here\n$EndComments\n"
      "$Nodes\n3 5 1 5\n"
      "2 1 1 2\n1\n2\n0 0 0 0.5 0.5\n1 0 0 0.25 0.75\n"  // surface: u v after x y z
      "3 4 0 2\n3\n4\n0 1 0\n0 0 1\n"
      "3 6 1 1\n5\n2 2 2 9 9 9\n$EndNodes\n"  // volume: u v w
      "$Elements\n3 3 1 3\n2 1 2 1\n1 1 2 3\n3 4 4 1\n2 1 2 3 4\n3 6 4 1\n3 2 3 4 5\n$EndElements\n"
      "$NodeData\n1\n\"t\"\n$EndNodeData\n";
  auto r = readText(ascii);
  INFO(r.status().toString());
  REQUIRE(r.isOk());
  REQUIRE(r->vertexCount() == 5);
  CHECK(r->position(1) == std::array<float, 3>{1, 0, 0});
  CHECK(r->position(4) == std::array<float, 3>{2, 2, 2});
  CHECK(r->tets == std::vector<uint32_t>{0, 1, 2, 3, 1, 2, 3, 4});
  // Entity 4 has physical 77, entity 6 none (0 = no physical group).
  CHECK(r->tet_labels == std::vector<int32_t>{77, 0});

  // The same nodes in binary: a parametric surface block must skip u v exactly.
  std::vector<uint8_t> b = bytesOf("$MeshFormat\n4.1 1 8\n");
  auto put = [&](const void* p, size_t n) {
    b.insert(b.end(), (const uint8_t*)p, (const uint8_t*)p + n);
  };
  auto i32 = [&](int32_t v) { put(&v, 4); };
  auto u64 = [&](uint64_t v) { put(&v, 8); };
  auto f64 = [&](double v) { put(&v, 8); };
  auto str = [&](const std::string& s) { put(s.data(), s.size()); };
  i32(1);
  str("\n$EndMeshFormat\n$Nodes\n");
  u64(2);
  u64(4);
  u64(1);
  u64(4);
  i32(2);
  i32(1);
  i32(1);
  u64(2);
  u64(1);
  u64(2);
  f64(0);
  f64(0);
  f64(0);
  f64(0.5);
  f64(0.5);
  f64(1);
  f64(0);
  f64(0);
  f64(0.1);
  f64(0.2);
  i32(3);
  i32(1);
  i32(0);
  u64(2);
  u64(3);
  u64(4);
  f64(0);
  f64(1);
  f64(0);
  f64(0);
  f64(0);
  f64(1);
  str("\n$EndNodes\n$Elements\n");
  u64(2);
  u64(2);
  u64(1);
  u64(2);
  i32(2);
  i32(1);
  i32(2);
  u64(1);  // a triangle, skipped
  u64(1);
  u64(1);
  u64(2);
  u64(3);
  i32(3);
  i32(1);
  i32(4);
  u64(1);
  u64(2);
  u64(1);
  u64(2);
  u64(3);
  u64(4);
  str("\n$EndElements\n");
  auto rb = tetlod::io::detail::readGmsh("t.msh", b);
  INFO(rb.status().toString());
  REQUIRE(rb.isOk());
  REQUIRE(rb->vertexCount() == 4);
  CHECK(rb->position(1) == std::array<float, 3>{1, 0, 0});
  CHECK(rb->position(3) == std::array<float, 3>{0, 0, 1});
  CHECK(rb->tets == std::vector<uint32_t>{0, 1, 2, 3});
}

TEST_CASE("gmsh_io: empty file, wrong magic and unsupported versions are errors") {
  requireError(readText(""), StatusCode::kTruncated);
  requireError(readText("  \n\n"), StatusCode::kTruncated);
  requireError(readText("solid cube\n"), StatusCode::kParseError, "t.msh:1:");
  requireError(readText("$NOD\n4\n1 0 0 0\n$ENDNOD\n"), StatusCode::kUnsupported, "1.0");
  requireError(readText("$MeshFormat\n3.0 0 8\n$EndMeshFormat\n"), StatusCode::kUnsupported, "3.0");
  requireError(readText("$MeshFormat\n4.0 0 8\n$EndMeshFormat\n"), StatusCode::kUnsupported, "4.0");
  requireError(readText("$MeshFormat\n1.0 0 8\n$EndMeshFormat\n"), StatusCode::kUnsupported);
  requireError(readText("$MeshFormat\nfour 0 8\n$EndMeshFormat\n"), StatusCode::kParseError, ":2:");
  requireError(readText("$MeshFormat\n4.1 2 8\n$EndMeshFormat\n"), StatusCode::kParseError, ":2:");
  requireError(readText("$MeshFormat\n4.1 0 4\n$EndMeshFormat\n"), StatusCode::kUnsupported,
               "data size");
  // Binary endianness check int: byte-swapped (big-endian writer) and garbage.
  std::string be =
      std::string("$MeshFormat\n4.1 1 8\n") + std::string("\0\0\0\1", 4) + "\n$EndMeshFormat\n";
  requireError(readText(be), StatusCode::kUnsupported, "byte 20");
  std::string bad =
      std::string("$MeshFormat\n2.2 1 8\n") + std::string("\7\0\0\0", 4) + "\n$EndMeshFormat\n";
  requireError(readText(bad), StatusCode::kParseError, "byte 20");
  // Sections missing or out of place.
  requireError(readText("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n"), StatusCode::kTruncated,
               "$Nodes");
  requireError(readText("$MeshFormat\n4.1 0 8\n$EndMeshFormat\nNodes\n"), StatusCode::kParseError,
               ":4:");
  requireError(readText("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Foo\n1 2 3\n"),
               StatusCode::kTruncated, "$EndFoo");
  requireError(readText(std::string(kTetAscii41) + "$Nodes\n0 0 0 0\n$EndNodes\n"),
               StatusCode::kParseError, "second");
}

TEST_CASE("gmsh_io: every truncated prefix of a small file is an error, never a crash") {
  for (TetMeshFormat f : kGmshFormats) {
    std::string path = tetlod::test::scratchPath(std::string("trunc_") +
                                                 tetlod::io::tetMeshFormatName(f) + ".msh");
    REQUIRE(tetlod::io::writeTetMesh(path, tinyMesh(), f).isOk());
    std::vector<uint8_t> full = tetlod::test::readBytes(path);
    std::string s = text(full);
    const size_t complete = s.rfind("$EndElements") + std::strlen("$EndElements");
    INFO(tetlod::io::tetMeshFormatName(f));
    for (size_t n = 0; n < full.size(); ++n) {
      std::vector<uint8_t> prefix(full.begin(), full.begin() + std::ptrdiff_t(n));
      auto r = tetlod::io::detail::readGmsh("t.msh", prefix);
      INFO("prefix of " << n << " bytes: " << r.status().toString());
      if (n < complete) {
        REQUIRE_FALSE(r.isOk());
        CHECK(r.status().message().find("t.msh") != std::string::npos);
      } else {
        REQUIRE(r.isOk());
        requireSameBits(tinyMesh(), *r);
      }
    }
  }
  // Prefixes of the gmsh-made binary file, sampled.
  std::vector<uint8_t> full =
      tetlod::test::readBytes(tetlod::test::dataPath("meshes/two_boxes_gmsh41_binary.msh"));
  REQUIRE(full.size() > 1000);
  for (size_t n = 0; n + 16 < full.size(); n += 37) {
    std::vector<uint8_t> prefix(full.begin(), full.begin() + std::ptrdiff_t(n));
    REQUIRE_FALSE(tetlod::io::detail::readGmsh("t.msh", prefix).isOk());
  }
}

TEST_CASE("gmsh_io: counts larger than the bytes present are errors without allocating") {
  const std::string head41 = "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n";
  const std::string head22 = "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n";
  // 2^40 nodes announced in a file of a few bytes.
  requireError(
      readText(head41 + "$Nodes\n1 1099511627776 1 1099511627776\n3 1 0 1099511627776\n1\n"),
      StatusCode::kTruncated, "1099511627776");
  requireError(readText(head22 + "$Nodes\n1099511627776\n1 0 0 0\n$EndNodes\n"),
               StatusCode::kTruncated, ":5:");
  requireError(readText(head22 + "$Nodes\n0\n$EndNodes\n$Elements\n1099511627776\n"),
               StatusCode::kTruncated);
  requireError(readText(head41 + "$Entities\n0 0 0 1099511627776\n$EndEntities\n"),
               StatusCode::kTruncated);
  // A node block claiming more nodes than its section header.
  requireError(readText(head41 + "$Nodes\n1 1 1 1\n3 1 0 5\n1\n2\n3\n4\n5\n0 0 0\n0 0 0\n0 0 0\n0 "
                                 "0 0\n0 0 0\n$EndNodes\n"),
               StatusCode::kParseError, "announced");

  // Binary: 2^40 nodes, 2^61 elements (8-byte overflow bait), 2^31-1 elements per 2.2 block.
  auto bin = [](const std::string& version) {
    std::vector<uint8_t> b = bytesOf("$MeshFormat\n" + version + " 1 8\n");
    int32_t one = 1;
    b.insert(b.end(), (uint8_t*)&one, (uint8_t*)&one + 4);
    std::string rest = "\n$EndMeshFormat\n";
    b.insert(b.end(), rest.begin(), rest.end());
    return b;
  };
  auto add = [](std::vector<uint8_t>* b, const void* p, size_t n) {
    b->insert(b->end(), (const uint8_t*)p, (const uint8_t*)p + n);
  };
  {
    std::vector<uint8_t> b = bin("4.1");
    std::string s = "$Nodes\n";
    add(&b, s.data(), s.size());
    uint64_t hdr[4] = {1, uint64_t(1) << 40, 1, uint64_t(1) << 40};
    add(&b, hdr, sizeof hdr);
    auto r = tetlod::io::detail::readGmsh("t.msh", b);
    requireError(r, StatusCode::kTruncated, "byte ");
  }
  {
    std::vector<uint8_t> b = bin("4.1");
    std::string s = "$Elements\n";
    add(&b, s.data(), s.size());
    uint64_t hdr[4] = {1, uint64_t(1) << 61, 1, uint64_t(1) << 61};
    add(&b, hdr, sizeof hdr);
    requireError(tetlod::io::detail::readGmsh("t.msh", b), StatusCode::kTruncated, "byte ");
  }
  {
    std::vector<uint8_t> b = bin("2.2");
    std::string s = "$Nodes\n0\n$EndNodes\n$Elements\n5\n";
    add(&b, s.data(), s.size());
    int32_t hdr[3] = {4, 5, 2147483647};  // 2^31-1 tags per element
    add(&b, hdr, sizeof hdr);
    requireError(tetlod::io::detail::readGmsh("t.msh", b), StatusCode::kTruncated, "byte ");
  }
}

TEST_CASE("gmsh_io: unknown node tags, duplicate tags and unknown binary types are errors") {
  std::string s = kTetAscii41;
  s.replace(s.find("1 1 2 3 4"), 9, "1 1 2 3 9");
  requireError(readText(s), StatusCode::kOutOfRange, "t.msh:19: element 1 references node tag 9");
  s = kTetAscii22;
  s.replace(s.find("1 2 3 4\n$End"), 7, "1 2 3 0");
  requireError(readText(s), StatusCode::kOutOfRange, "node tag 0");
  s = kTetAscii22;
  s.replace(s.find("2 1 0 0"), 7, "1 1 0 0");
  requireError(readText(s), StatusCode::kParseError, "appears twice");
  s = kTetAscii22;
  s.replace(s.find("1 0 0 0"), 7, "0 0 0 0");
  requireError(readText(s), StatusCode::kOutOfRange, "node tag 0");

  // Unknown element types: skipped by line in ASCII, refused in binary.
  s = kTetAscii41;
  s.replace(s.find("$Elements\n1 1 1 1\n"), 18, "$Elements\n2 2 1 2\n2 1 77 1\n5 1 2 3 4 5 6 7\n");
  auto r = readText(s);
  INFO(r.status().toString());
  REQUIRE(r.isOk());
  CHECK(r->tetCount() == 1);
  std::string path = tetlod::test::scratchPath("unknown_type.msh");
  REQUIRE(tetlod::io::writeTetMesh(path, tinyMesh(), TetMeshFormat::kGmsh41Binary).isOk());
  std::vector<uint8_t> b = tetlod::test::readBytes(path);
  std::string bs = text(b);
  size_t at = bs.find("$Elements\n") + 10 + 32 + 8;  // header (4 size_t), dim + entity, then type
  int32_t type = 77;
  std::memcpy(&b[at], &type, 4);
  requireError(tetlod::io::detail::readGmsh("t.msh", b), StatusCode::kUnsupported,
               "unknown element type 77");
}

TEST_CASE("gmsh_io: NaN, infinite and out-of-float-range coordinates are errors") {
  for (const char* bad : {"nan", "inf", "-inf", "1e39", "1e400"}) {
    std::string s = kTetAscii22;
    s.replace(s.find("3 0 1 0"), 7, std::string("3 0 ") + bad + " 0");
    requireError(readText(s), StatusCode::kNonFinite, "t.msh:8:");
    s = kTetAscii41;
    s.replace(s.find("0 1 0\n"), 5, std::string("0 ") + bad + " 0");
    requireError(readText(s), StatusCode::kNonFinite, "t.msh:");
  }
  // Just above FLT_MAX but rounding to it is a float; past the rounding midpoint it is not.
  std::string s = kTetAscii22;
  s.replace(s.find("3 0 1 0"), 7, "3 0 -3.40282356e38 0");
  auto r = readText(s);
  REQUIRE(r.isOk());
  CHECK(r->positions[7] == -FLT_MAX);
  s = kTetAscii22;
  s.replace(s.find("3 0 1 0"), 7, "3 0 3.4028236e38 0");
  requireError(readText(s), StatusCode::kNonFinite, "t.msh:8:");
  for (TetMeshFormat f : {TetMeshFormat::kGmsh22Binary, TetMeshFormat::kGmsh41Binary}) {
    std::string path = tetlod::test::scratchPath("nan.msh");
    REQUIRE(tetlod::io::writeTetMesh(path, tinyMesh(), f).isOk());
    std::vector<uint8_t> b = tetlod::test::readBytes(path);
    // Vertex 4's y coordinate is 1.25: find its double and overwrite it with NaN.
    double y = 1.25, nan = std::nan("");
    std::string bs = text(b);
    size_t at = bs.rfind(std::string(reinterpret_cast<const char*>(&y), 8));
    REQUIRE(at != std::string::npos);
    std::memcpy(&b[at], &nan, 8);
    requireError(tetlod::io::detail::readGmsh("t.msh", b), StatusCode::kNonFinite,
                 "byte " + std::to_string(at));
  }
}

TEST_CASE("gmsh_io: malformed numbers and counts name the line") {
  std::string s = kTetAscii22;
  s.replace(s.find("2 1 0 0"), 7, "2 1 x 0");
  requireError(readText(s), StatusCode::kParseError, "t.msh:7:");
  s = kTetAscii41;
  s.replace(s.find("3 1 4 1\n"), 8, "3 1 4 -1\n");
  requireError(readText(s), StatusCode::kParseError, ">= 0");
  s = kTetAscii41;
  s.replace(s.find("$Elements\n1 1 1 1"), 17, "$Elements\n1 2 1 2");
  requireError(readText(s), StatusCode::kParseError, "announces 2 elements");
}

TEST_CASE("gmsh_io: seeded random corruption never crashes") {
  std::mt19937 rng(1234);
  for (const char* name : {"two_boxes_gmsh22_ascii.msh", "two_boxes_gmsh22_binary.msh",
                           "two_boxes_gmsh41_ascii.msh", "two_boxes_gmsh41_binary.msh"}) {
    const std::vector<uint8_t> full =
        tetlod::test::readBytes(tetlod::test::dataPath(std::string("meshes/") + name));
    REQUIRE(!full.empty());
    const std::vector<uint8_t> interesting = {'0', '9',  '-',  ' ',  '\n',
                                              '$', 0x00, 0xff, 0x7f, 0x80};
    for (int trial = 0; trial < 300; ++trial) {
      std::vector<uint8_t> b = tetlod::test::corruptedCopy(full, trial, rng, interesting);
      auto r = tetlod::io::detail::readGmsh("t.msh", b);
      if (r.isOk()) {
        CHECK(tetlod::io::detail::validateReadMesh("t.msh", *r).isOk());
      } else {
        CHECK(r.status().message().find("t.msh") != std::string::npos);
      }
    }
  }
}
