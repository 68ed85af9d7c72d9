// Tests of the VTK XML .vtu reader and writer (io/src/vtu_io.cpp): round trips through every
// writer variant, files written by meshio and VTK 9, and one test per way a file can be wrong.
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
using tetlod::test::requireSameBits;
using tetlod::test::signedTetVolume;
using tetlod::test::volumeByLabel;

namespace {

const TetMeshFormat kVtuFormats[] = {TetMeshFormat::kVtuAscii, TetMeshFormat::kVtuBase64,
                                     TetMeshFormat::kVtuBase64Zlib, TetMeshFormat::kVtuAppendedRaw,
                                     TetMeshFormat::kVtuAppendedZlib};

TetMesh randomVtuMesh(uint32_t seed, size_t nv, size_t nt, bool labels) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> coord(-1000.f, 1000.f);
  TetMesh mesh;
  for (size_t i = 0; i < 3 * nv; ++i) mesh.positions.push_back(coord(rng));
  // Values whose text form is tricky: subnormal, tiny, huge, negative zero.
  if (nv >= 2) {
    mesh.positions[0] = 1e-42f;
    mesh.positions[1] = -3.0e38f;
    mesh.positions[2] = -0.0f;
    mesh.positions[3] = 0.1f;
  }
  std::uniform_int_distribution<uint32_t> vertex(0, uint32_t(nv - 1));
  std::uniform_int_distribution<int32_t> label(-5, 100000);
  for (size_t t = 0; t < nt; ++t) {
    for (int k = 0; k < 4; ++k) mesh.tets.push_back(vertex(rng));
    if (labels) mesh.tet_labels.push_back(label(rng));
  }
  return mesh;
}

std::string bytesToString(const std::vector<uint8_t>& b) { return std::string(b.begin(), b.end()); }
std::vector<uint8_t> stringToBytes(const std::string& s) { return std::vector<uint8_t>(s.begin(), s.end()); }

tetlod::StatusOr<TetMesh> readText(const std::string& text, const std::string& name = "bad.vtu") {
  return tetlod::io::detail::readVtu(name, stringToBytes(text));
}

std::string writtenText(const TetMesh& mesh, TetMeshFormat format, const std::string& name) {
  std::string path = tetlod::test::scratchPath(name);
  REQUIRE(tetlod::io::writeTetMesh(path, mesh, format).isOk());
  return bytesToString(tetlod::test::readBytes(path));
}

/// Checks the box meshed by tetgen (make_vtu_medit_tetgen.sh) as meshio / VTK wrote it:
/// coordinates mapped to (0.1 x + 0.3, 0.2 y - 0.7, 0.05 z + 1.1), so each region has volume
/// 0.001; 137 tets in region 1, 125 in region 2; `copies` pieces of the whole mesh.
void checkScaledBox(const TetMesh& m, size_t copies) {
  REQUIRE(m.vertexCount() == 112 * copies);
  REQUIRE(m.tetCount() == 262 * copies);
  REQUIRE(m.tet_labels.size() == m.tetCount());
  REQUIRE(std::count(m.tet_labels.begin(), m.tet_labels.end(), 1) == long(137 * copies));
  REQUIRE(std::count(m.tet_labels.begin(), m.tet_labels.end(), 2) == long(125 * copies));
  auto volumes = volumeByLabel(m);
  REQUIRE(volumes.size() == 2);
  CHECK(volumes[1] == Approx(0.001 * double(copies)).epsilon(1e-5));
  CHECK(volumes[2] == Approx(0.001 * double(copies)).epsilon(1e-5));
  // tetgen's first node is the corner (0, 0, 0).
  CHECK(m.positions[0] == float(0.3));
  CHECK(m.positions[1] == float(-0.7));
  CHECK(m.positions[2] == float(1.1));
  for (size_t t = 0; t < m.tetCount(); ++t) REQUIRE(m.tets[4 * t] < m.vertexCount());
}

}  // namespace

TEST_CASE("vtu_io: every writer variant round-trips positions bit-exactly and labels") {
  for (bool labels : {true, false}) {
    // 6000 vertices: 72 KB of positions, so zlib output spans several 32 KiB blocks.
    TetMesh mesh = randomVtuMesh(labels ? 7 : 8, 6000, 9000, labels);
    for (TetMeshFormat format : kVtuFormats) {
      INFO(tetlod::io::tetMeshFormatName(format) << (labels ? " with labels" : " without labels"));
      std::string path = tetlod::test::scratchPath(std::string("round_") +
                                                   tetlod::io::tetMeshFormatName(format) + ".vtu");
      REQUIRE(tetlod::io::writeTetMesh(path, mesh, format).isOk());
      auto back = tetlod::io::readTetMesh(path);
      REQUIRE(back.isOk());
      requireSameBits(mesh, *back);
    }
  }
}

TEST_CASE("vtu_io: an empty mesh and a one-tet mesh round-trip in every variant") {
  TetMesh one;
  one.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
  one.tets = {0, 1, 2, 3};
  one.tet_labels = {42};
  for (TetMeshFormat format : kVtuFormats) {
    INFO(tetlod::io::tetMeshFormatName(format));
    for (const TetMesh& mesh : {TetMesh(), one}) {
      std::string path = tetlod::test::scratchPath("small.vtu");
      REQUIRE(tetlod::io::writeTetMesh(path, mesh, format).isOk());
      auto back = tetlod::io::readTetMesh(path);
      REQUIRE(back.isOk());
      requireSameBits(mesh, *back);
    }
  }
}

TEST_CASE("vtu_io: files written by VTK 9 in every mode read with the right counts and volumes") {
  const char* files[] = {
      "vtk_box_tri_ascii.vtu",                "vtk_box_tri_binary_u32.vtu",
      "vtk_box_tri_binary_u64.vtu",           "vtk_box_tri_binary_u32_zlib.vtu",
      "vtk_box_tri_binary_u64_zlib.vtu",      "vtk_box_tri_appended_u32.vtu",
      "vtk_box_tri_appended_u64.vtu",         "vtk_box_tri_appended_u32_zlib.vtu",
      "vtk_box_tri_appended_u64_zlib.vtu",    "vtk_box_tri_appended_base64.vtu",
      "vtk_box_tri_appended_base64_zlib.vtu", "vtk_box_tri_bigendian_appended.vtu",
      "vtk_box_tri_bigendian_binary_zlib.vtu"};
  for (const char* name : files) {
    INFO(name);
    auto mesh = tetlod::io::readTetMesh(tetlod::test::dataPath(std::string("meshes/") + name));
    INFO((mesh.isOk() ? "" : mesh.status().toString()));
    REQUIRE(mesh.isOk());
    checkScaledBox(*mesh, 1);  // the 20 boundary triangles (label 7) are skipped
  }
}

TEST_CASE("vtu_io: a VTK file with two pieces concatenates them with index offsets") {
  auto mesh = tetlod::io::readTetMesh(tetlod::test::dataPath("meshes/vtk_box_tri_pieces2_appended_zlib.vtu"));
  REQUIRE(mesh.isOk());
  checkScaledBox(*mesh, 2);
  // The second piece repeats the first: its tets use the second copy of the points.
  for (size_t t = 0; t < 262; ++t) {
    for (int k = 0; k < 4; ++k) {
      REQUIRE(mesh->tets[4 * (t + 262) + size_t(k)] == mesh->tets[4 * t + size_t(k)] + 112);
    }
  }
}

TEST_CASE("vtu_io: files written by meshio (ascii, binary, zlib) read with the right counts") {
  for (const char* name : {"meshio_box_ascii.vtu", "meshio_box_binary.vtu", "meshio_box_zlib_tri.vtu"}) {
    INFO(name);
    auto mesh = tetlod::io::readTetMesh(tetlod::test::dataPath(std::string("meshes/") + name));
    INFO((mesh.isOk() ? "" : mesh.status().toString()));
    REQUIRE(mesh.isOk());
    checkScaledBox(*mesh, 1);
  }
}

TEST_CASE("vtu_io: quadratic tets (type 24) keep their four corners") {
  auto mesh = tetlod::io::readTetMesh(tetlod::test::dataPath("meshes/meshio_cube_tetra10.vtu"));
  REQUIRE(mesh.isOk());
  REQUIRE(mesh->vertexCount() == 27);  // 8 corners + 19 edge midpoints
  REQUIRE(mesh->tetCount() == 6);
  REQUIRE(mesh->tet_labels == std::vector<int32_t>{1, 2, 3, 4, 5, 6});
  double volume = 0;
  for (size_t t = 0; t < 6; ++t) {
    volume += std::fabs(signedTetVolume(*mesh, t));
    for (int k = 0; k < 4; ++k) REQUIRE(mesh->tets[4 * t + size_t(k)] < 8);  // corners only
  }
  CHECK(volume == Approx(1.0));
}

TEST_CASE("vtu_io: an unknown compressor (meshio's lzma) is unsupported and named") {
  std::string path = tetlod::test::dataPath("meshes/meshio_box_lzma.vtu");
  auto mesh = tetlod::io::readTetMesh(path);
  REQUIRE_FALSE(mesh.isOk());
  CHECK(mesh.status().code() == StatusCode::kUnsupported);
  CHECK(mesh.status().message().find("vtkLZMADataCompressor") != std::string::npos);
  CHECK(mesh.status().message().find(path) != std::string::npos);
}

TEST_CASE("vtu_io: empty file is an error naming the file") {
  auto mesh = readText("", "empty.vtu");
  REQUIRE_FALSE(mesh.isOk());
  CHECK(mesh.status().message().find("empty.vtu") != std::string::npos);
  REQUIRE_FALSE(readText("   \n\t ").isOk());
}

TEST_CASE("vtu_io: wrong magic or root element is an error") {
  REQUIRE_FALSE(readText("hello world").isOk());
  REQUIRE_FALSE(readText("<?xml version=\"1.0\"?>\n<html><body/></html>").isOk());
  REQUIRE_FALSE(readText("<VTKFile version=\"1.0\"><UnstructuredGrid/></VTKFile>").isOk());
  REQUIRE_FALSE(readText("<VTKFile type=\"UnstructuredGrid\"></VTKFile>").isOk());
  REQUIRE_FALSE(readText("<VTKFile type=\"UnstructuredGrid\"><UnstructuredGrid></UnstructuredGrid></VTKFile>").isOk());
}

TEST_CASE("vtu_io: a PolyData file is unsupported") {
  auto mesh = readText("<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\">\n"
                       "<PolyData><Piece NumberOfPoints=\"0\"/></PolyData></VTKFile>\n");
  REQUIRE_FALSE(mesh.isOk());
  CHECK(mesh.status().code() == StatusCode::kUnsupported);
  CHECK(mesh.status().message().find("PolyData") != std::string::npos);
  CHECK(mesh.status().message().find("bad.vtu:2") != std::string::npos);
}

TEST_CASE("vtu_io: unsupported variants are named (compressor, header_type, byte order, format, version)") {
  TetMesh mesh = randomVtuMesh(3, 10, 5, true);
  std::string zlib = writtenText(mesh, TetMeshFormat::kVtuAppendedZlib, "variant.vtu");
  struct Case { std::string from, to, expect; };
  const Case cases[] = {
      {"vtkZLibDataCompressor", "vtkLZ4DataCompressor", "vtkLZ4DataCompressor"},
      {"header_type=\"UInt64\"", "header_type=\"Int8\"", "Int8"},
      {"byte_order=\"LittleEndian\"", "byte_order=\"MiddleEndian\"", "MiddleEndian"},
      {"UnstructuredGrid\" version=\"1.0\"", "UnstructuredGrid\" version=\"7.3\"", "7.3"},
      {"format=\"appended\"", "format=\"hex\"", "hex"},
      {"encoding=\"raw\"", "encoding=\"uuencode\"", "uuencode"},
      {"type=\"Float32\"", "type=\"Float16\"", "Float16"},
  };
  for (const Case& c : cases) {
    INFO(c.to);
    auto r = readText(replacedOnce(zlib, c.from, c.to));
    REQUIRE_FALSE(r.isOk());
    CHECK(r.status().code() == StatusCode::kUnsupported);
    CHECK(r.status().message().find(c.expect) != std::string::npos);
  }
}

TEST_CASE("vtu_io: every truncated prefix of a small valid file is an error, never a crash") {
  TetMesh mesh = randomVtuMesh(11, 7, 4, true);
  for (TetMeshFormat format : kVtuFormats) {
    INFO(tetlod::io::tetMeshFormatName(format));
    std::string text = writtenText(mesh, format, "prefix.vtu");
    size_t end = text.find_last_not_of(" \n") + 1;
    REQUIRE(readText(text).isOk());
    for (size_t n = 0; n < end; ++n) {
      INFO("prefix of " << n << " bytes");
      REQUIRE_FALSE(readText(text.substr(0, n)).isOk());
    }
  }
  std::string meshio = bytesToString(tetlod::test::readBytes(tetlod::test::dataPath("meshes/meshio_cube_tetra10.vtu")));
  size_t end = meshio.find_last_not_of(" \n") + 1;
  for (size_t n = 0; n < end; ++n) {
    INFO("meshio prefix of " << n << " bytes");
    REQUIRE_FALSE(readText(meshio.substr(0, n)).isOk());
  }
}

TEST_CASE("vtu_io: counts larger than the bytes present are errors without huge allocations") {
  TetMesh mesh = randomVtuMesh(5, 10, 5, true);
  for (TetMeshFormat format : kVtuFormats) {
    INFO(tetlod::io::tetMeshFormatName(format));
    std::string text = writtenText(mesh, format, "counts.vtu");
    for (const std::string& attr : {std::string("NumberOfPoints=\"10\""), std::string("NumberOfCells=\"5\"")}) {
      std::string big = attr.substr(0, attr.find('"') + 1) + "1000000000000\"";
      auto r = readText(replacedOnce(text, attr, big));
      REQUIRE_FALSE(r.isOk());
    }
  }
}

TEST_CASE("vtu_io: binary headers announcing more bytes than present are errors") {
  TetMesh mesh = randomVtuMesh(5, 10, 5, false);
  // Appended raw: the first header word (the Points byte count, 120) set to 2^40.
  std::string raw = writtenText(mesh, TetMeshFormat::kVtuAppendedRaw, "header.vtu");
  size_t underscore = raw.find('_', raw.find("<AppendedData"));
  uint64_t huge = uint64_t(1) << 40;
  std::string patched = raw;
  std::memcpy(&patched[underscore + 1], &huge, 8);
  auto r = readText(patched);
  REQUIRE_FALSE(r.isOk());
  CHECK(r.status().code() == StatusCode::kTruncated);
  // Appended zlib: the block count set to 2^40.
  std::string zlib = writtenText(mesh, TetMeshFormat::kVtuAppendedZlib, "header.vtu");
  underscore = zlib.find('_', zlib.find("<AppendedData"));
  patched = zlib;
  std::memcpy(&patched[underscore + 1], &huge, 8);
  REQUIRE_FALSE(readText(patched).isOk());
  // Appended zlib: the block size and last block size claiming a zlib bomb.
  patched = zlib;
  std::memcpy(&patched[underscore + 9], &huge, 8);
  std::memcpy(&patched[underscore + 17], &huge, 8);
  r = readText(patched);
  REQUIRE_FALSE(r.isOk());
  // An offset past the appended data.
  r = readText(replacedOnce(raw, "offset=\"0\"", "offset=\"99999999\""));
  REQUIRE_FALSE(r.isOk());
  CHECK(r.status().message().find("offset") != std::string::npos);
}

TEST_CASE("vtu_io: connectivity indices out of range are errors naming the cell") {
  TetMesh mesh;
  mesh.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
  mesh.tets = {0, 1, 2, 3};
  std::string text = writtenText(mesh, TetMeshFormat::kVtuAscii, "index.vtu");
  for (const char* bad : {"0 1 2 4", "0 1 2 -1", "0 1 2 99999999999"}) {
    INFO(bad);
    auto r = readText(replacedOnce(text, "0 1 2 3", bad));
    REQUIRE_FALSE(r.isOk());
    CHECK(r.status().code() == StatusCode::kOutOfRange);
    CHECK(r.status().message().find("cell 0") != std::string::npos);
  }
  // Offsets that decrease, or a tet with 3 nodes.
  REQUIRE_FALSE(
      readText(
          replacedOnce(text,
                       "<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n          4",
                       "<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n          3"))
          .isOk());
}

TEST_CASE("vtu_io: NaN and infinite coordinates are errors") {
  TetMesh mesh;
  mesh.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
  mesh.tets = {0, 1, 2, 3};
  std::string text = writtenText(mesh, TetMeshFormat::kVtuAscii, "nan.vtu");
  std::string points = "          0 0 0 1 0 0\n";
  for (const char* bad : {"          nan 0 0 1 0 0\n", "          0 0 inf 1 0 0\n",
                          "          0 0 0 -1e39 0 0\n"}) {
    INFO(bad);
    auto r = readText(replacedOnce(text, points, bad));
    REQUIRE_FALSE(r.isOk());
    CHECK(r.status().code() == StatusCode::kNonFinite);
  }
  // Float64 values beyond the float range.
  std::string f64 =
      replacedOnce(replacedOnce(text, "Float32", "Float64"), points, "          0 0 0 1e300 0 0\n");
  auto r = readText(f64);
  REQUIRE_FALSE(r.isOk());
  CHECK(r.status().code() == StatusCode::kNonFinite);
}

TEST_CASE("vtu_io: base64 garbage is a parse error naming the array") {
  TetMesh mesh = randomVtuMesh(9, 10, 5, true);
  for (TetMeshFormat format : {TetMeshFormat::kVtuBase64, TetMeshFormat::kVtuBase64Zlib}) {
    std::string text = writtenText(mesh, format, "b64.vtu");
    size_t at = text.find("\n", text.find("Name=\"Points\"")) + 15;
    std::string bad = text;
    bad[at] = '!';
    auto r = readText(bad);
    REQUIRE_FALSE(r.isOk());
    CHECK(r.status().code() == StatusCode::kParseError);
    CHECK(r.status().message().find("Points") != std::string::npos);
  }
}

TEST_CASE("vtu_io: zlib garbage is an error, never a crash") {
  TetMesh mesh = randomVtuMesh(10, 50, 40, true);
  std::string text = writtenText(mesh, TetMeshFormat::kVtuAppendedZlib, "zlib.vtu");
  size_t data = text.find('_', text.find("<AppendedData")) + 1 + 4 * 8;  // first block of Points
  std::mt19937 rng(1);
  for (int trial = 0; trial < 50; ++trial) {
    std::string bad = text;
    for (int k = 0; k < 8; ++k) bad[data + rng() % 40] = char(rng());
    auto r = readText(bad);
    // Corrupting compressed bytes must fail (zlib checks an Adler-32), whatever the byte.
    REQUIRE_FALSE(r.isOk());
  }
}

TEST_CASE("vtu_io: labels come from gmsh:physical or any integer cell array when 'label' is missing") {
  TetMesh mesh;
  mesh.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
  mesh.tets = {0, 1, 2, 3};
  mesh.tet_labels = {17};
  std::string text = writtenText(mesh, TetMeshFormat::kVtuAscii, "names.vtu");
  for (const char* name : {"gmsh:physical", "medit:ref", "region"}) {
    auto r = readText(replacedOnce(text, "Name=\"label\"", std::string("Name=\"") + name + "\""));
    REQUIRE(r.isOk());
    REQUIRE(r->tet_labels == std::vector<int32_t>{17});
  }
  // A floating-point cell array is not a label.
  auto r = readText(
      replacedOnce(text, "type=\"Int32\" Name=\"label\"", "type=\"Float32\" Name=\"label\""));
  REQUIRE(r.isOk());
  REQUIRE(r->tet_labels.empty());
}

TEST_CASE("vtu_io: random byte mutations never crash and never give an invalid mesh") {
  TetMesh mesh = randomVtuMesh(12, 20, 15, true);
  std::vector<std::string> files;
  for (TetMeshFormat format : kVtuFormats) files.push_back(writtenText(mesh, format, "mutate.vtu"));
  files.push_back(bytesToString(tetlod::test::readBytes(
      tetlod::test::dataPath("meshes/vtk_box_tri_binary_u32_zlib.vtu"))));
  std::mt19937 rng(99);
  for (const std::string& original : files) {
    for (int trial = 0; trial < 300; ++trial) {
      std::string bad = original;
      int changes = 1 + int(rng() % 4);
      for (int k = 0; k < changes; ++k) {
        size_t at = rng() % bad.size();
        const char pool[] = "<>/=\"_ 0123456789AZaz+-.e\n\xff";
        bad[at] = (rng() % 2) ? char(rng()) : pool[rng() % (sizeof pool - 1)];
      }
      auto r = readText(bad);
      if (r.isOk()) {
        REQUIRE(tetlod::io::detail::validateReadMesh("mutated.vtu", *r).isOk());
        REQUIRE((r->tet_labels.empty() || r->tet_labels.size() == r->tetCount()));
      }
    }
  }
}

namespace {
/// Inline binary payload of `data` with UInt32 header words, compressed or not, encoded as one
/// base64 run (header and data together) or two runs (header, then data).
std::string inlinePayload(const std::vector<uint8_t>& data, bool zlib, bool one_run) {
  std::vector<uint8_t> header, body;
  auto put = [&](uint32_t v) {
    uint8_t b[4];
    std::memcpy(b, &v, 4);
    header.insert(header.end(), b, b + 4);
  };
  if (zlib) {
    // Two blocks of at most 16 bytes, so the last one is partial.
    const size_t block = 16;
    size_t nblocks = (data.size() + block - 1) / block;
    put(uint32_t(nblocks));
    put(uint32_t(block));
    put(uint32_t(data.size() % block));
    for (size_t i = 0; i < nblocks; ++i) {
      size_t n = std::min(block, data.size() - i * block);
      auto c = tetlod::io::detail::zlibCompress(data.data() + i * block, n);
      put(uint32_t(c.size()));
      body.insert(body.end(), c.begin(), c.end());
    }
  } else {
    put(uint32_t(data.size()));
    body = data;
  }
  if (one_run) {
    header.insert(header.end(), body.begin(), body.end());
    return tetlod::io::detail::base64Encode(header.data(), header.size());
  }
  return tetlod::io::detail::base64Encode(header.data(), header.size()) + "\n" +
         tetlod::io::detail::base64Encode(body.data(), body.size());
}

template <typename T>
std::vector<uint8_t> rawBytes(const std::vector<T>& v) {
  std::vector<uint8_t> out(v.size() * sizeof(T));
  std::memcpy(out.data(), v.data(), out.size());
  return out;
}
}  // namespace

TEST_CASE("vtu_io: inline base64 reads as one run or as separate header and data runs") {
  const std::vector<float> points = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0.1f, 0.2f, 0.3f};
  const std::vector<int32_t> conn = {0, 1, 2, 3, 1, 2, 3, 4};
  const std::vector<int32_t> offsets = {4, 8};
  const std::vector<uint8_t> types = {10, 10};
  const std::vector<int32_t> labels = {-1, 5};
  for (bool zlib : {false, true}) {
    for (bool one_run : {false, true}) {
      INFO("zlib " << zlib << " one run " << one_run);
      auto array = [&](const char* type, const char* name, const std::vector<uint8_t>& data, int comps) {
        return std::string("<DataArray type=\"") + type + "\" Name=\"" + name +
               "\" NumberOfComponents=\"" + std::to_string(comps) + "\" format=\"binary\">\n" +
               inlinePayload(data, zlib, one_run) + "\n</DataArray>\n";
      };
      std::string text =
          std::string("<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" "
                      "byte_order=\"LittleEndian\"") +
          (zlib ? " compressor=\"vtkZLibDataCompressor\"" : "") +
          ">\n<UnstructuredGrid>\n<Piece NumberOfPoints=\"5\" NumberOfCells=\"2\">\n<Points>\n" +
          array("Float32", "Points", rawBytes(points), 3) + "</Points>\n<Cells>\n" +
          array("Int32", "connectivity", rawBytes(conn), 1) +
          array("Int32", "offsets", rawBytes(offsets), 1) + array("UInt8", "types", types, 1) +
          "</Cells>\n<CellData>\n" + array("Int32", "label", rawBytes(labels), 1) +
          "</CellData>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n";
      auto mesh = readText(text);
      INFO((mesh.isOk() ? "" : mesh.status().toString()));
      REQUIRE(mesh.isOk());
      REQUIRE(mesh->positions == points);
      REQUIRE(mesh->tets == std::vector<uint32_t>{0, 1, 2, 3, 1, 2, 3, 4});
      REQUIRE(mesh->tet_labels == labels);
    }
  }
}

TEST_CASE("vtu_io: binary UInt64 connectivity above the int64 range is an error naming the value") {
  TetMesh mesh = randomVtuMesh(7, 10, 5, false);
  std::string raw = writtenText(mesh, TetMeshFormat::kVtuAppendedRaw, "u64.vtu");
  const std::string tag = "type=\"Int64\" Name=\"connectivity\"";
  const size_t at = raw.find(tag);
  REQUIRE(at != std::string::npos);
  const size_t off_at = raw.find("offset=\"", at) + 8;
  const size_t offset = std::stoull(raw.substr(off_at, raw.find('"', off_at) - off_at));
  std::string patched = raw;
  patched.replace(at, tag.size(), "type=\"UInt64\" Name=\"connectivity\"");
  // The appended data starts after '_'; each array is a UInt64 byte count, then its values.
  const size_t underscore = patched.find('_', patched.find("<AppendedData"));
  const uint64_t huge = uint64_t(1) << 63;
  std::memcpy(&patched[underscore + 1 + offset + 8 + 8 * 2], &huge, 8);
  auto r = readText(patched);
  REQUIRE_FALSE(r.isOk());
  CHECK(r.status().code() == StatusCode::kOutOfRange);
  CHECK(r.status().message().find("connectivity") != std::string::npos);
  CHECK(r.status().message().find("value 2 ") != std::string::npos);
  // Unpatched values typed UInt64 read back the same mesh.
  std::string same = raw;
  same.replace(at, tag.size(), "type=\"UInt64\" Name=\"connectivity\"");
  auto back = readText(same);
  REQUIRE(back.isOk());
  CHECK(back->tets == mesh.tets);
}

namespace {

/// A zlib stream of stored (uncompressed) deflate blocks holding `data`.
std::vector<uint8_t> storedZlib(const std::vector<uint8_t>& data) {
  std::vector<uint8_t> out = {0x78, 0x01};
  size_t at = 0;
  do {
    const size_t n = std::min<size_t>(data.size() - at, 65535);
    const bool last = at + n == data.size();
    out.push_back(last ? 1 : 0);
    out.push_back(uint8_t(n & 0xff));
    out.push_back(uint8_t(n >> 8));
    out.push_back(uint8_t(~n & 0xff));
    out.push_back(uint8_t((~n >> 8) & 0xff));
    out.insert(out.end(), data.begin() + std::ptrdiff_t(at), data.begin() + std::ptrdiff_t(at + n));
    at += n;
  } while (at < data.size());
  uint32_t a = 1, b = 0;
  for (uint8_t byte : data) {
    a = (a + byte) % 65521;
    b = (b + a) % 65521;
  }
  const uint32_t adler = b << 16 | a;
  for (int shift = 24; shift >= 0; shift -= 8) out.push_back(uint8_t(adler >> shift));
  return out;
}

/// An appended zlib payload of `data` cut into blocks of `block` bytes (UInt64 header).
std::string zlibPayload(const std::vector<uint8_t>& data, size_t block) {
  std::vector<std::vector<uint8_t>> blocks;
  for (size_t at = 0; at < data.size(); at += block)
    blocks.push_back(storedZlib(
        std::vector<uint8_t>(data.begin() + std::ptrdiff_t(at),
                             data.begin() + std::ptrdiff_t(std::min(data.size(), at + block)))));
  std::vector<uint64_t> header = {blocks.size(), block,
                                  data.size() % block ? data.size() % block : block};
  for (const auto& b : blocks) header.push_back(b.size());
  std::string out(reinterpret_cast<const char*>(header.data()), 8 * header.size());
  for (const auto& b : blocks) out.append(b.begin(), b.end());
  return out;
}

template <typename T>
std::vector<uint8_t> bytesOf(const std::vector<T>& values) {
  std::vector<uint8_t> out(sizeof(T) * values.size());
  std::memcpy(out.data(), values.data(), out.size());
  return out;
}

}  // namespace

TEST_CASE("vtu_io: connectivity in zlib blocks that cut its values in two reads as written") {
  // Blocks of 13 bytes: every 8-byte connectivity value but a few straddles two blocks, and a
  // triangle's nodes (skipped) sit between the two tets' nodes.
  const std::vector<float> points = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1};
  const std::vector<int64_t> conn = {0, 1, 2, 3, 0, 1, 2, 1, 2, 3, 4};
  const std::vector<int64_t> offsets = {4, 7, 11};
  const std::vector<uint8_t> types = {10, 5, 10};
  for (size_t block : {size_t(13), size_t(8), size_t(5), size_t(1000)}) {
    INFO("block " << block);
    const std::string p = zlibPayload(bytesOf(points), block);
    const std::string c = zlibPayload(bytesOf(conn), block);
    const std::string o = zlibPayload(bytesOf(offsets), block);
    const std::string t = zlibPayload(types, block);
    std::string text =
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" "
        "byte_order=\"LittleEndian\" header_type=\"UInt64\" compressor=\"vtkZLibDataCompressor\">\n"
        "<UnstructuredGrid><Piece NumberOfPoints=\"5\" NumberOfCells=\"3\">\n"
        "<Points><DataArray type=\"Float32\" NumberOfComponents=\"3\" format=\"appended\" "
        "offset=\"0\"/></Points>\n<Cells>\n"
        "<DataArray type=\"Int64\" Name=\"connectivity\" format=\"appended\" offset=\"" +
        std::to_string(p.size()) +
        "\"/>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"appended\" offset=\"" +
        std::to_string(p.size() + c.size()) +
        "\"/>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"appended\" offset=\"" +
        std::to_string(p.size() + c.size() + o.size()) +
        "\"/>\n</Cells></Piece></UnstructuredGrid>\n<AppendedData encoding=\"raw\">_" + p + c + o +
        t + "\n</AppendedData></VTKFile>\n";
    auto mesh = readText(text, "blocks.vtu");
    REQUIRE(mesh.isOk());
    CHECK(mesh->positions == points);
    CHECK(mesh->tets == std::vector<uint32_t>{0, 1, 2, 3, 1, 2, 3, 4});
    // One node index out of range, in a value that straddles two blocks of 13 bytes.
    std::vector<int64_t> bad = conn;
    bad[9] = 5;
    const std::string cb = zlibPayload(bytesOf(bad), block);
    REQUIRE(cb.size() == c.size());
    std::string damaged = text;
    damaged.replace(damaged.find(c), c.size(), cb);
    auto refused = readText(damaged, "blocks.vtu");
    REQUIRE_FALSE(refused.isOk());
    CHECK(refused.status().code() == StatusCode::kOutOfRange);
    CHECK(refused.status().message().find("node 2 of cell 2 is 5") != std::string::npos);
  }
}
