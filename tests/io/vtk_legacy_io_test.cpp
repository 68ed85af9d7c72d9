// Tests of the VTK legacy .vtk reader and writer (io/src/vtk_legacy_io.cpp): files written by
// meshio (version 5.1, OFFSETS/CONNECTIVITY) and by VTK 9's own writer (version 4.2), bit-exact
// round trips, attribute sections that must be skipped, and one test per way a file can be
// wrong, including every truncated prefix of small ASCII and binary files.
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
using tetlod::test::tinyMesh;

namespace {

/// Labels over the whole int32 range.
TetMesh randomMesh(uint32_t seed, size_t nv, size_t nt, bool labels) {
  // -FLT_MAX: its shortest text reads back as a double above FLT_MAX.
  return randomBitsMesh(seed, nv, nt, labels, -3.4028235e38f, INT32_MIN, INT32_MAX);
}

std::vector<uint8_t> bytesOf(const std::string& s) {
  return std::vector<uint8_t>(s.begin(), s.end());
}
std::string text(const std::vector<uint8_t>& b) {
  return std::string(b.begin(), b.end());
}

tetlod::StatusOr<TetMesh> readText(const std::string& s) {
  return tetlod::io::detail::readVtkLegacy("t.vtk", bytesOf(s));
}

void requireError(const tetlod::StatusOr<TetMesh>& r, StatusCode code,
                  const std::string& where = "") {
  REQUIRE_FALSE(r.isOk());
  INFO(r.status().toString());
  CHECK(r.status().code() == code);
  CHECK(r.status().message().find("t.vtk") != std::string::npos);
  if (!where.empty()) CHECK(r.status().message().find(where) != std::string::npos);
}

const std::string kHead = "# vtk DataFile Version 4.2\ntitle\nASCII\nDATASET UNSTRUCTURED_GRID\n";
const std::string kPoints = "POINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\n";
const std::string kTet = kHead + kPoints + "CELLS 1 5\n4 0 1 2 3\nCELL_TYPES 1\n10\n";

/// A big-endian binary file with the given sections after the header.
std::vector<uint8_t> binaryFile(
    const std::vector<std::pair<std::string, std::vector<uint8_t>>>& parts) {
  std::vector<uint8_t> b =
      bytesOf("# vtk DataFile Version 4.2\nt\nBINARY\nDATASET UNSTRUCTURED_GRID\n");
  for (const auto& [line, data] : parts) {
    b.insert(b.end(), line.begin(), line.end());
    b.insert(b.end(), data.begin(), data.end());
    b.push_back('\n');
  }
  return b;
}
template <typename T>
std::vector<uint8_t> be(std::initializer_list<T> values) {
  std::vector<uint8_t> out;
  for (T v : values) {
    uint8_t buf[sizeof(T)];
    std::memcpy(buf, &v, sizeof(T));
    for (size_t i = sizeof(T); i-- > 0;) out.push_back(buf[i]);
  }
  return out;
}

}  // namespace

TEST_CASE("vtk_legacy_io: reads meshio's VTK 5.1 files (OFFSETS/CONNECTIVITY), ASCII and binary") {
  for (const char* name : {"two_boxes_meshio_ascii.vtk", "two_boxes_meshio_binary.vtk"}) {
    INFO(name);
    auto r = tetlod::io::readTetMesh(tetlod::test::dataPath(std::string("meshes/") + name));
    INFO(r.status().toString());
    REQUIRE(r.isOk());
    requireTwoBoxes(*r, 78, 200);  // 154 triangles skipped; labels from gmsh:physical field data
  }
}

TEST_CASE("vtk_legacy_io: reads VTK 9's own 4.2 and 5.1 files with cell scalars 'label'") {
  for (const char* name :
       {"two_boxes_vtk42_ascii.vtk", "two_boxes_vtk42_binary.vtk", "two_boxes_vtk51_binary.vtk"}) {
    INFO(name);
    auto r = tetlod::io::readTetMesh(tetlod::test::dataPath(std::string("meshes/") + name));
    INFO(r.status().toString());
    REQUIRE(r.isOk());
    requireTwoBoxes(*r, 78, 200);
  }
}

TEST_CASE("vtk_legacy_io: quadratic tets (type 24) keep their corners") {
  auto r =
      tetlod::io::readTetMesh(tetlod::test::dataPath("meshes/two_boxes_meshio_order2_ascii.vtk"));
  INFO(r.status().toString());
  REQUIRE(r.isOk());
  requireTwoBoxes(*r, 113, 48);
}

TEST_CASE("vtk_legacy_io: round trip through both writers is bit-exact and keeps labels") {
  for (bool labels : {true, false}) {
    TetMesh mesh = randomMesh(labels ? 21 : 22, 250, 400, labels);
    for (TetMeshFormat f : {TetMeshFormat::kVtkAscii, TetMeshFormat::kVtkBinary}) {
      INFO(tetlod::io::tetMeshFormatName(f) << " labels=" << labels);
      std::string path =
          tetlod::test::scratchPath(std::string("rt_") + tetlod::io::tetMeshFormatName(f) + ".vtk");
      auto w = tetlod::io::writeTetMesh(path, mesh, f);
      INFO(w.toString());
      REQUIRE(w.isOk());
      auto r = tetlod::io::readTetMesh(path);
      INFO(r.status().toString());
      REQUIRE(r.isOk());
      requireSameBits(mesh, *r);
    }
  }
  TetMesh empty;
  for (TetMeshFormat f : {TetMeshFormat::kVtkAscii, TetMeshFormat::kVtkBinary}) {
    std::string path = tetlod::test::scratchPath("empty.vtk");
    REQUIRE(tetlod::io::writeTetMesh(path, empty, f).isOk());
    auto r = tetlod::io::readTetMesh(path);
    REQUIRE(r.isOk());
    requireSameBits(empty, *r);
  }
}

TEST_CASE("vtk_legacy_io: default .vtk output is version 4.2 binary") {
  std::string path = tetlod::test::scratchPath("default.vtk");
  REQUIRE(tetlod::io::writeTetMesh(path, tinyMesh()).isOk());
  std::string s = text(tetlod::test::readBytes(path));
  CHECK(s.rfind("# vtk DataFile Version 4.2\n", 0) == 0);
  CHECK(s.find("\nBINARY\n") != std::string::npos);
  CHECK(s.find("SCALARS label int 1\nLOOKUP_TABLE default\n") != std::string::npos);
}

TEST_CASE(
    "vtk_legacy_io: mixed cells and every attribute section are skipped; labels chosen by name") {
  std::string tensors;  // 5 points x 9 components
  for (int i = 0; i < 45; ++i) tensors += "0 ";
  const std::string file =
      "# vtk DataFile Version 3.0\nmixed cells\nASCII\n\nDATASET UNSTRUCTURED_GRID\n"
      "FIELD FieldData 1\nTIME 1 1 double\n0.5\n"
      "POINTS 5 double\n0 0 0 1 0 0 0 1 0\n0 0 1 1 1 1\n"
      "CELLS 3 14\n3 0 1 2\n4 0 1 2 3\n4 1 2 3 4\n"
      "CELL_TYPES 3\n5\n10\n10\n"
      "CELL_DATA 3\n"
      "SCALARS quality float 1\nLOOKUP_TABLE default\n0.5 0.25 1\n"
      "SCALARS MaterialIds int\nLOOKUP_TABLE default\n1 2 3\n"
      "VECTORS v float\n0 0 0 1 1 1 2 2 2\n"
      "COLOR_SCALARS c 3\n0 0 0 1 1 1 0.5 0.5 0.5\n"
      "POINT_DATA 5\n"
      "SCALARS label int 1\nLOOKUP_TABLE default\n9 9 9 9 9\n"
      "NORMALS n double\n0 0 1 0 0 1 0 0 1 0 0 1 0 0 1\n"
      "TEXTURE_COORDINATES uv 2 float\n0 0 1 0 0 1 1 1 0.5 0.5\n"
      "TENSORS t float\n" +
      tensors +
      "\n"
      "FIELD FieldData 2\ntemp 1 5 float\n1 2 3 4 5\nMETADATA\nINFORMATION 0\n\n"
      "names 2 5 int\n1 2 3 4 5 6 7 8 9 10\n"
      "LOOKUP_TABLE my 2\n0 0 0 1 1 1 1 1\n";
  auto r = readText(file);
  INFO(r.status().toString());
  REQUIRE(r.isOk());
  REQUIRE(r->vertexCount() == 5);
  CHECK(r->tets == std::vector<uint32_t>{0, 1, 2, 3, 1, 2, 3, 4});
  // Cell array MaterialIds is a region id; the point array "label" is not a cell array.
  CHECK(r->tet_labels == std::vector<int32_t>{2, 3});

  // "label" beats "gmsh:physical"; a non-integral label array gives no labels.
  std::string both = kTet +
                     "CELL_DATA 1\nFIELD f 1\ngmsh:physical 1 1 int\n7\nSCALARS label "
                     "int\nLOOKUP_TABLE default\n4\n";
  r = readText(both);
  REQUIRE(r.isOk());
  CHECK(r->tet_labels == std::vector<int32_t>{4});
  r = readText(kTet + "CELL_DATA 1\nSCALARS label float\nLOOKUP_TABLE default\n1.5\n");
  REQUIRE(r.isOk());
  CHECK(r->tet_labels.empty());
}

TEST_CASE("vtk_legacy_io: hand-made binary files with 5.1 cells and int64 labels") {
  std::vector<uint8_t> b =
      bytesOf("# vtk DataFile Version 5.1\nt\nBINARY\nDATASET UNSTRUCTURED_GRID\n");
  auto add = [&](const std::string& line, const std::vector<uint8_t>& data) {
    b.insert(b.end(), line.begin(), line.end());
    b.insert(b.end(), data.begin(), data.end());
    b.push_back('\n');
  };
  add("POINTS 5 float\n", be<float>({0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1}));
  add("METADATA\nINFORMATION 0\n\n", {});
  add("CELLS 4 11\nOFFSETS vtktypeint64\n", be<int64_t>({0, 4, 7, 11}));
  add("CONNECTIVITY vtktypeint64\n", be<int64_t>({0, 1, 2, 3, 1, 2, 3, 1, 2, 3, 4}));
  add("CELL_TYPES 3\n", be<int32_t>({10, 5, 10}));
  add("CELL_DATA 3\nFIELD FieldData 2\nother 1 3 double\n", be<double>({1, 2, 3}));
  add("medit:ref 1 3 vtktypeint64\n", be<int64_t>({-7, 0, 123456789}));
  auto r = tetlod::io::detail::readVtkLegacy("t.vtk", b);
  INFO(r.status().toString());
  REQUIRE(r.isOk());
  CHECK(r->vertexCount() == 5);
  CHECK(r->tets == std::vector<uint32_t>{0, 1, 2, 3, 1, 2, 3, 4});
  CHECK(r->tet_labels == std::vector<int32_t>{-7, 123456789});
}

TEST_CASE("vtk_legacy_io: empty file, wrong magic, unsupported versions and datasets are errors") {
  requireError(readText(""), StatusCode::kTruncated, "empty");
  requireError(readText("$MeshFormat\n"), StatusCode::kParseError, "t.vtk:1:");
  requireError(readText("# vtk DataFile Version\n"), StatusCode::kParseError, "t.vtk:1:");
  requireError(readText("# vtk DataFile Version 1.0\nt\nASCII\nDATASET UNSTRUCTURED_GRID\n"),
               StatusCode::kUnsupported, "1.0");
  requireError(readText("# vtk DataFile Version 6.0\nt\nASCII\nDATASET UNSTRUCTURED_GRID\n"),
               StatusCode::kUnsupported, "6.0");
  requireError(
      readText(
          "# vtk DataFile Version 3.0\nt\nASCII\nDATASET STRUCTURED_POINTS\nDIMENSIONS 2 2 2\n"),
      StatusCode::kUnsupported, "STRUCTURED_POINTS");
  requireError(readText("# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\n"),
               StatusCode::kUnsupported, "POLYDATA");
  requireError(readText("# vtk DataFile Version 3.0\nt\nTEXT\nDATASET UNSTRUCTURED_GRID\n"),
               StatusCode::kParseError, "t.vtk:3:");
  requireError(readText("# vtk DataFile Version 3.0\nt\nASCII\nDATA UNSTRUCTURED_GRID\n"),
               StatusCode::kParseError, "t.vtk:4:");
  requireError(readText("# vtk DataFile Version 3.0\nt\n"), StatusCode::kTruncated);
  requireError(readText(kHead), StatusCode::kTruncated, "POINTS");
  requireError(readText(kTet + "BOGUS 1\n"), StatusCode::kParseError, "t.vtk:11:");
  requireError(readText(kTet + "POINTS 1 float\n0 0 0\n"), StatusCode::kParseError,
               "second POINTS");
  requireError(readText(kHead + "POINTS 4 float3\n"), StatusCode::kParseError, "data type");
  requireError(readText(kHead + "POINTS 4 string\n"), StatusCode::kUnsupported);
  requireError(readText(kTet + "CELL_DATA 1\nSCALARS label int\n1\n"), StatusCode::kParseError,
               "LOOKUP_TABLE");
}

TEST_CASE("vtk_legacy_io: every truncated prefix of a small file is an error or the same mesh") {
  for (TetMeshFormat f : {TetMeshFormat::kVtkAscii, TetMeshFormat::kVtkBinary}) {
    INFO(tetlod::io::tetMeshFormatName(f));
    std::string path = tetlod::test::scratchPath("trunc.vtk");
    REQUIRE(tetlod::io::writeTetMesh(path, tinyMesh(), f).isOk());
    std::vector<uint8_t> full = tetlod::test::readBytes(path);
    std::string s = text(full);
    // Before the last cell type is read the file cannot be complete; in ASCII the last value has
    // no terminator, so a prefix may end inside it.
    size_t types = s.find("CELL_TYPES 2\n") + 13;
    size_t must_fail = f == TetMeshFormat::kVtkAscii ? s.find("10\n", types + 3) : types + 8;
    for (size_t n = 0; n < full.size(); ++n) {
      std::vector<uint8_t> prefix(full.begin(), full.begin() + std::ptrdiff_t(n));
      auto r = tetlod::io::detail::readVtkLegacy("t.vtk", prefix);
      INFO("prefix of " << n << " bytes: " << r.status().toString());
      if (n < must_fail) {
        REQUIRE_FALSE(r.isOk());
        CHECK(r.status().message().find("t.vtk") != std::string::npos);
      } else if (r.isOk() && n > must_fail + 2) {
        CHECK(r->positions == tinyMesh().positions);
        CHECK(r->tets == tinyMesh().tets);
        INFO("labels " << r->tet_labels.size() << " full size " << full.size());
        CHECK((r->tet_labels.empty() || r->tet_labels == tinyMesh().tet_labels));
      }
    }
    auto r = tetlod::io::detail::readVtkLegacy("t.vtk", full);
    REQUIRE(r.isOk());
    requireSameBits(tinyMesh(), *r);
  }
  for (const char* name : {"two_boxes_meshio_binary.vtk", "two_boxes_meshio_ascii.vtk"}) {
    std::vector<uint8_t> full =
        tetlod::test::readBytes(tetlod::test::dataPath(std::string("meshes/") + name));
    size_t cell_data = text(full).find("CELL_DATA");
    REQUIRE(cell_data != std::string::npos);
    for (size_t n = 0; n + 8 < cell_data; n += 29) {
      std::vector<uint8_t> prefix(full.begin(), full.begin() + std::ptrdiff_t(n));
      REQUIRE_FALSE(tetlod::io::detail::readVtkLegacy("t.vtk", prefix).isOk());
    }
  }
}

TEST_CASE("vtk_legacy_io: counts larger than the bytes present are errors without allocating") {
  requireError(readText(kHead + "POINTS 4294967296 float\n"), StatusCode::kUnsupported, "2^32");
  requireError(readText(kHead + "POINTS 1000000000 float\n0 0 0\n"), StatusCode::kTruncated,
               "t.vtk:5:");
  requireError(readText(kHead + kPoints + "CELLS 2 1099511627776\n4 0 1 2 3\n"),
               StatusCode::kTruncated);
  requireError(readText(kHead + kPoints + "CELLS 1099511627776 10\n4 0 1 2 3\n"),
               StatusCode::kParseError);
  requireError(readText(kTet.substr(0, kTet.find("CELL_TYPES")) + "CELL_TYPES 1099511627776\n10\n"),
               StatusCode::kTruncated);
  requireError(readText(kTet + "CELL_DATA 1125899906842624\n"), StatusCode::kParseError,
               "too large");
  requireError(readText(kTet + "CELL_DATA 1\nFIELD f 1\nx 1000 1099511627775 double\n"),
               StatusCode::kTruncated, "t.vtk:13:");
  requireError(readText(kTet + "CELL_DATA 1\nFIELD f 1\nx 1 1099511627775 double\n1\n"),
               StatusCode::kTruncated);
  requireError(readText(kTet + "LOOKUP_TABLE t 1099511627775\n"), StatusCode::kTruncated);
  requireError(readText("# vtk DataFile Version 5.1\nt\nASCII\nDATASET UNSTRUCTURED_GRID\n" +
                        kPoints + "CELLS 1099511627776 4\nOFFSETS vtktypeint64\n0 4\n"),
               StatusCode::kTruncated);
  // Binary: 2^30 points of 8 bytes in a file of a few bytes.
  auto b = binaryFile({{"POINTS 1073741824 double\n", be<double>({0, 0, 0})}});
  const size_t header =
      std::strlen("# vtk DataFile Version 4.2\nt\nBINARY\nDATASET UNSTRUCTURED_GRID\n");
  requireError(tetlod::io::detail::readVtkLegacy("t.vtk", b), StatusCode::kTruncated,
               "byte " + std::to_string(header + std::strlen("POINTS 1073741824 double\n")));
  b = binaryFile({{"POINTS 4 float\n", be<float>({0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1})},
                  {"CELLS 1 2147483647\n", be<int32_t>({4, 0, 1, 2, 3})}});
  requireError(tetlod::io::detail::readVtkLegacy("t.vtk", b), StatusCode::kTruncated, "byte ");
}

TEST_CASE("vtk_legacy_io: bad cells, indices out of range and mismatched counts are errors") {
  const std::string cells = kHead + kPoints;
  requireError(readText(cells + "CELLS 1 5\n4 0 1 2 4\nCELL_TYPES 1\n10\n"),
               StatusCode::kOutOfRange, "point 4");
  requireError(readText(cells + "CELLS 1 5\n4 0 1 2 -1\nCELL_TYPES 1\n10\n"),
               StatusCode::kOutOfRange, "point -1");
  requireError(readText(cells + "CELLS 1 4\n3 0 1 2\nCELL_TYPES 1\n10\n"), StatusCode::kParseError,
               "expected 4");
  requireError(readText(cells + "CELLS 1 5\n9 0 1 2 3\nCELL_TYPES 1\n10\n"),
               StatusCode::kParseError, "announces 9");
  requireError(readText(cells + "CELLS 1 6\n4 0 1 2 3 3\nCELL_TYPES 1\n10\n"),
               StatusCode::kParseError, "announces 6");
  requireError(readText(cells + "CELLS 1 5\n4 0 1 2 3\nCELL_TYPES 2\n10 10\n"),
               StatusCode::kParseError, "2 types for 1");
  requireError(readText(cells + "CELLS 1 5\n4 0 1 2 3\n"), StatusCode::kTruncated, "CELL_TYPES");
  requireError(readText(cells + "CELLS 1 5\n4 0 1.5 2 3\nCELL_TYPES 1\n10\n"),
               StatusCode::kParseError, "t.vtk:8:");
  requireError(readText(kTet + "CELL_DATA 2\nSCALARS label int\nLOOKUP_TABLE default\n1 2\n"),
               StatusCode::kParseError, "2 values for 1");
  const std::string v51 =
      "# vtk DataFile Version 5.1\nt\nASCII\nDATASET UNSTRUCTURED_GRID\n" + kPoints;
  requireError(readText(v51 + "CELLS 2 4\nOFFSETS vtktypeint64\n1 4\nCONNECTIVITY vtktypeint64\n0 "
                              "1 2 3\nCELL_TYPES 1\n10\n"),
               StatusCode::kParseError, "first offset");
  requireError(readText(v51 + "CELLS 3 4\nOFFSETS vtktypeint64\n0 4 2\nCONNECTIVITY "
                              "vtktypeint64\n0 1 2 3\nCELL_TYPES 2\n10 10\n"),
               StatusCode::kParseError, "smaller");
  requireError(readText(v51 + "CELLS 2 4\nOFFSETS vtktypeint64\n0 5\nCONNECTIVITY vtktypeint64\n0 "
                              "1 2 3\nCELL_TYPES 1\n10\n"),
               StatusCode::kParseError, "last offset");
  requireError(
      readText(v51 + "CELLS 2 4\nOFFSETS vtktypeint64\n0 4\nCONNECT vtktypeint64\n0 1 2 3\n"),
      StatusCode::kParseError, "CONNECTIVITY");
  requireError(readText(v51 + "CELLS 2 4\nOFFSETS float\n0 4\n"), StatusCode::kParseError,
               "integer");
  auto r = readText(v51 +
                    "CELLS 2 4\nOFFSETS vtktypeint64\n0 4\nCONNECTIVITY vtktypeint64\n0 1 2 "
                    "3\nCELL_TYPES 1\n10\n");
  INFO(r.status().toString());
  REQUIRE(r.isOk());
  CHECK(r->tetCount() == 1);
}

TEST_CASE("vtk_legacy_io: NaN, infinite and out-of-float-range coordinates are errors") {
  for (const char* bad : {"nan", "inf", "-inf", "1e39", "-1e400"}) {
    std::string s = kHead + "POINTS 4 float\n0 0 0\n1 0 0\n0 " + bad + " 0\n0 0 1\n" +
                    "CELLS 1 5\n4 0 1 2 3\nCELL_TYPES 1\n10\n";
    requireError(readText(s), StatusCode::kNonFinite, "t.vtk:8: point 2");
  }
  auto r = readText(
      kHead + "POINTS 4 double\n0 0 0\n1 0 0\n0 3.40282356e38 0\n0 0 1\nCELLS 0 0\nCELL_TYPES 0\n");
  REQUIRE(r.isOk());
  CHECK(r->positions[7] == FLT_MAX);
  requireError(readText(kHead + "POINTS 4 double\n0 0 0\n1 0 0\n0 -3.4028236e38 0\n0 0 1\n"),
               StatusCode::kNonFinite, "t.vtk:8: point 2");
  std::vector<uint8_t> b =
      binaryFile({{"POINTS 4 float\n", be<float>({0, 0, 0, 1, 0, 0, 0, NAN, 0, 0, 0, 1})},
                  {"CELLS 1 5\n", be<int32_t>({4, 0, 1, 2, 3})},
                  {"CELL_TYPES 1\n", be<int32_t>({10})}});
  // Header + "POINTS 4 float\n" + 7 floats before the NaN.
  const size_t header =
      std::strlen("# vtk DataFile Version 4.2\nt\nBINARY\nDATASET UNSTRUCTURED_GRID\n");
  requireError(tetlod::io::detail::readVtkLegacy("t.vtk", b), StatusCode::kNonFinite,
               "byte " + std::to_string(header + 15 + 28) + ": point 2");
  b = binaryFile({{"POINTS 4 double\n", be<double>({0, 0, 0, 1, 0, 0, 0, 1e300, 0, 0, 0, 1})},
                  {"CELLS 1 5\n", be<int32_t>({4, 0, 1, 2, 3})},
                  {"CELL_TYPES 1\n", be<int32_t>({10})}});
  requireError(tetlod::io::detail::readVtkLegacy("t.vtk", b), StatusCode::kNonFinite, "point 2");
}

TEST_CASE("vtk_legacy_io: seeded random corruption never crashes") {
  std::mt19937 rng(4321);
  for (const char* name : {"two_boxes_meshio_ascii.vtk", "two_boxes_meshio_binary.vtk",
                           "two_boxes_vtk42_ascii.vtk", "two_boxes_vtk42_binary.vtk"}) {
    const std::vector<uint8_t> full =
        tetlod::test::readBytes(tetlod::test::dataPath(std::string("meshes/") + name));
    REQUIRE(!full.empty());
    const std::vector<uint8_t> interesting = {'0', '9', '-', ' ', '\n', 0x00, 0xff, 0x7f, 0x80};
    for (int trial = 0; trial < 300; ++trial) {
      std::vector<uint8_t> b = tetlod::test::corruptedCopy(full, trial, rng, interesting);
      auto r = tetlod::io::detail::readVtkLegacy("t.vtk", b);
      if (r.isOk()) {
        CHECK(tetlod::io::detail::validateReadMesh("t.vtk", *r).isOk());
      } else {
        CHECK(r.status().message().find("t.vtk") != std::string::npos);
      }
    }
  }
}
