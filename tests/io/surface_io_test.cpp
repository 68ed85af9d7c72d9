// Tests of the surface readers and writers (OBJ, STL, OFF, PLY): round trips through every
// writer, the variants each reader accepts, fixtures written by meshio (tests/data/surfaces,
// see make_surfaces.py), and one test per way a file can be wrong, including every truncated
// prefix of a small valid file.
#include "tetlod/io/surface_io.h"

#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "test_support.h"

using tetlod::StatusCode;
using tetlod::io::parseSurfaceMesh;
using tetlod::io::readSurfaceMesh;
using tetlod::io::SurfaceFormat;
using tetlod::io::writeSurfaceMesh;
using tetlod::lod::TriangleMesh;

namespace {

/// Unit cube [0,1]^3, 8 vertices, 12 outward triangles.
TriangleMesh unitCube() {
  TriangleMesh m;
  m.positions = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1};
  const uint32_t quads[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4},
                                {2, 3, 7, 6}, {1, 2, 6, 5}, {0, 4, 7, 3}};
  for (auto& q : quads) m.triangles.insert(m.triangles.end(), {q[0], q[1], q[2], q[0], q[2], q[3]});
  return m;
}

tetlod::StatusOr<TriangleMesh> parse(const std::string& text, SurfaceFormat format,
                                     const std::string& name = "mem.surf") {
  return parseSurfaceMesh(reinterpret_cast<const uint8_t*>(text.data()), text.size(), format, name);
}
tetlod::StatusOr<TriangleMesh> parseBytes(const std::vector<uint8_t>& bytes, SurfaceFormat format,
                                          const std::string& name = "mem.surf") {
  return parseSurfaceMesh(bytes.data(), bytes.size(), format, name);
}

/// Corner positions of triangle t, for comparisons that ignore vertex numbering.
std::vector<float> corners(const TriangleMesh& m) {
  std::vector<float> out;
  for (uint32_t v : m.triangles) out.insert(out.end(), &m.positions[3 * v], &m.positions[3 * v + 3]);
  return out;
}

void requireError(const tetlod::StatusOr<TriangleMesh>& r, StatusCode code,
                  const std::string& fragment) {
  INFO(r.status().toString());
  REQUIRE_FALSE(r.isOk());
  CHECK(r.status().code() == code);
  CHECK_THAT(r.status().message(), Catch::Contains(fragment));
}

template <typename T>
void put(std::vector<uint8_t>& out, T v) {
  uint8_t b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  out.insert(out.end(), b, b + sizeof(T));
}
void putText(std::vector<uint8_t>& out, const std::string& s) { out.insert(out.end(), s.begin(), s.end()); }

/// Binary STL of `m` with the given 80-byte header text.
std::vector<uint8_t> binaryStl(const TriangleMesh& m, const std::string& header) {
  std::vector<uint8_t> out(80, 0);
  std::memcpy(out.data(), header.data(), std::min<size_t>(80, header.size()));
  put(out, uint32_t(m.triangleCount()));
  for (size_t t = 0; t < m.triangleCount(); ++t) {
    for (int c = 0; c < 3; ++c) put(out, 0.0f);
    for (int k = 0; k < 3; ++k) {
      for (int c = 0; c < 3; ++c) put(out, m.positions[3 * m.triangles[3 * t + size_t(k)] + size_t(c)]);
    }
    put(out, uint16_t(0));
  }
  return out;
}

const char kObjCube[] =
    "# cube\nmtllib x.mtl\no cube\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\n"
    "v 1 1 1\nv 0 1 1\nvn 0 0 1\nvt 0 0\ns off\nusemtl m\n"
    "f 1 4 3 2\nf 5/1 6/1 7/1 8/1\nf 1/1/1 2/1/1 6/1/1 5/1/1\nf 3//1 4//1 8//1 7//1\n"
    "f -7 -6 -2 -3\nf 1 5 8 4\n";

const char kOffCube[] =
    "OFF\n# a cube\n8 6 12\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 0 1\n1 0 1\n1 1 1\n0 1 1\n"
    "4 0 3 2 1\n4 4 5 6 7\n4 0 1 5 4\n4 2 3 7 6\n4 1 2 6 5\n4 0 4 7 3\n";

const char kPlyAscii[] =
    "ply\nformat ascii 1.0\ncomment extra properties and elements are skipped\n"
    "element vertex 4\nproperty float32 x\nproperty uchar red\nproperty double y\n"
    "property int16 z\nproperty list uint8 float32 texture\n"
    "element face 2\nproperty list uchar int vertex_indices\nproperty int8 flags\n"
    "element edge 1\nproperty int vertex1\nproperty int vertex2\nend_header\n"
    "0 255 0 0 2 0.5 0.5\n1 0 0 0 0\n0 1 1 0 0\n0 2 0 1 1 7\n"
    "3 0 1 2 -1\n3 0 2 3 5\n0 1\n";

}  // namespace

TEST_CASE("surface_io: round trip through every writer") {
  TriangleMesh cube = unitCube();
  cube.positions[3] = 1.0000001f;  // a value that needs all float digits
  cube.positions[7] = -2.5e-8f;
  for (const char* ext : {".obj", ".stl", ".off", ".ply", ".OBJ"}) {
    INFO(ext);
    std::string path = tetlod::test::scratchPath(std::string("roundtrip") + ext);
    REQUIRE(writeSurfaceMesh(path, cube).isOk());
    auto back = readSurfaceMesh(path);
    REQUIRE(back.isOk());
    if (std::string(ext) == ".stl") {
      CHECK(back->vertexCount() == 8);  // corners merged again
      CHECK(corners(*back) == corners(cube));
    } else {
      CHECK(back->positions == cube.positions);
      CHECK(back->triangles == cube.triangles);
    }
  }
  for (const std::string& name : tetlod::test::listDir(tetlod::test::scratchDir())) {
    CHECK(name.find(".tmp") == std::string::npos);
  }
}

TEST_CASE("surface_io: writers reject bad meshes and extensions, leaving no file") {
  std::string path = tetlod::test::scratchPath("bad_write.obj");
  TriangleMesh m = unitCube();
  m.triangles[5] = 8;
  auto st = writeSurfaceMesh(path, m);
  CHECK(st.code() == StatusCode::kOutOfRange);
  m = unitCube();
  m.positions[2] = std::nanf("");
  CHECK(writeSurfaceMesh(path, m).code() == StatusCode::kNonFinite);
  CHECK(writeSurfaceMesh(path, TriangleMesh{}).code() == StatusCode::kInvalidArgument);
  CHECK_FALSE(tetlod::test::fileExists(path));
  CHECK(writeSurfaceMesh(tetlod::test::scratchPath("x.msh"), unitCube()).code() ==
        StatusCode::kInvalidArgument);
  CHECK(readSurfaceMesh(tetlod::test::scratchPath("x.abc")).status().code() ==
        StatusCode::kUnsupported);
  CHECK(readSurfaceMesh(tetlod::test::scratchPath("missing.obj")).status().code() ==
        StatusCode::kIoError);
}

TEST_CASE("surface_io: meshio fixtures read as the same cube") {
  const TriangleMesh cube = unitCube();
  for (const char* name : {"cube.obj", "cube.off", "cube_ascii.ply", "cube_binary.ply",
                           "cube_ascii.stl", "cube_binary.stl"}) {
    INFO(name);
    auto m = readSurfaceMesh(tetlod::test::dataPath(std::string("surfaces/") + name));
    REQUIRE(m.isOk());
    CHECK(m->vertexCount() == 8);
    CHECK(m->triangleCount() == 12);
    CHECK(corners(*m) == corners(cube));
  }
}

// ------------------------------------------------------------------------------------- OBJ

TEST_CASE("surface_io: OBJ reference forms, negative indices, polygon fans") {
  auto m = parse(kObjCube, SurfaceFormat::kObj);
  REQUIRE(m.isOk());
  CHECK(m->vertexCount() == 8);
  CHECK(corners(*m) == corners(unitCube()));
  // Forward references (faces before their vertices) and a pentagon fan.
  auto p = parse("f 1 2 3 4 5\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0.5 2 0\nv 0 1 0\n",
                 SurfaceFormat::kObj);
  REQUIRE(p.isOk());
  CHECK(p->triangles == std::vector<uint32_t>{0, 1, 2, 0, 2, 3, 0, 3, 4});
}

TEST_CASE("surface_io: OBJ bad input") {
  const auto obj = SurfaceFormat::kObj;
  requireError(parse("", obj, "e.obj"), StatusCode::kTruncated, "e.obj");
  requireError(parse("# nothing\nv 0 0 0\n", obj, "n.obj"), StatusCode::kParseError, "no faces");
  requireError(parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", obj, "z.obj"),
               StatusCode::kOutOfRange, "z.obj:4: vertex index 0");
  requireError(parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", obj, "r.obj"),
               StatusCode::kOutOfRange, "r.obj:4: vertex index 4");
  requireError(parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n", obj), StatusCode::kOutOfRange,
               "relative vertex index -4");
  requireError(parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999999\n", obj),
               StatusCode::kOutOfRange, "2^32");
  requireError(parse("v 0 nan 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", obj, "nan.obj"),
               StatusCode::kNonFinite, "nan.obj:1");
  requireError(parse("v 0 1e39 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", obj), StatusCode::kNonFinite,
               "non-finite");
  requireError(parse("v 0 inf 0\n", obj), StatusCode::kNonFinite, "non-finite");
  requireError(parse("v 0 0\n", obj, "c.obj"), StatusCode::kParseError, "c.obj:1: vertex has 2");
  requireError(parse("v 0 0 x\n", obj), StatusCode::kParseError, "expected a coordinate");
  requireError(parse("v 0 0 0\nv 1 0 0\nf 1 2\n", obj), StatusCode::kParseError, "at least 3");
  requireError(parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1/1/1 2 3\n", obj), StatusCode::kParseError,
               "more than 3");
  requireError(parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/ 2 3\n", obj), StatusCode::kParseError,
               "malformed");
  requireError(parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nf a 2 3\n", obj), StatusCode::kParseError,
               "vertex index");
}

TEST_CASE("surface_io: OBJ truncated prefixes never crash; incomplete faces fail") {
  const std::string full = kObjCube;
  const size_t first_face = full.find("\nf ") + 1;
  for (size_t n = 0; n < full.size(); ++n) {
    auto r = parse(full.substr(0, n), SurfaceFormat::kObj);
    if (n <= first_face + 6) {  // before the first face is complete ("f 1 4 3")
      CHECK_FALSE(r.isOk());
    } else if (r.isOk()) {
      CHECK(r->triangleCount() <= 12);
    }
  }
}

// ------------------------------------------------------------------------------------- STL

TEST_CASE("surface_io: STL ASCII and binary, corners merged, 'solid' binary headers") {
  const TriangleMesh cube = unitCube();
  std::string ascii = "solid cube\n";
  for (size_t t = 0; t < 12; ++t) {
    ascii += "  facet normal 0 0 0\n    outer loop\n";
    for (int k = 0; k < 3; ++k) {
      const float* p = &cube.positions[3 * cube.triangles[3 * t + size_t(k)]];
      ascii += "      vertex " + std::to_string(p[0]) + " " + std::to_string(p[1]) + " " +
               std::to_string(p[2]) + "\n";
    }
    ascii += "    endloop\n  endfacet\n";
  }
  ascii += "endsolid cube\n";
  auto a = parse(ascii, SurfaceFormat::kStl);
  REQUIRE(a.isOk());
  CHECK(a->vertexCount() == 8);
  CHECK(corners(*a) == corners(cube));
  // Two solids in one file; upper-case keywords.
  std::string upper = ascii;
  for (char& c : upper) c = char(std::toupper(static_cast<unsigned char>(c)));
  auto two = parse(ascii + upper, SurfaceFormat::kStl);
  REQUIRE(two.isOk());
  CHECK(two->triangleCount() == 24);
  CHECK(two->vertexCount() == 8);

  auto b = parseBytes(binaryStl(cube, "solid but binary"), SurfaceFormat::kStl);
  REQUIRE(b.isOk());
  CHECK(b->vertexCount() == 8);
  CHECK(corners(*b) == corners(cube));
  // -0 and +0 are the same corner.
  TriangleMesh neg = cube;
  neg.positions[0] = -0.0f;
  neg.positions.insert(neg.positions.end(), {-0.0f, 0.0f, -0.0f});
  neg.triangles[0] = 8;
  auto z = parseBytes(binaryStl(neg, "x"), SurfaceFormat::kStl);
  REQUIRE(z.isOk());
  CHECK(z->vertexCount() == 8);
}

TEST_CASE("surface_io: STL bad input") {
  const auto stl = SurfaceFormat::kStl;
  const TriangleMesh cube = unitCube();
  requireError(parse("", stl, "e.stl"), StatusCode::kTruncated, "e.stl");
  requireError(parse("hello", stl, "h.stl"), StatusCode::kTruncated, "84-byte");
  requireError(parse(std::string(100, 'x'), stl, "w.stl"), StatusCode::kTruncated, "facets");
  // A count larger than the bytes present: no allocation, a truncation error.
  std::vector<uint8_t> huge = binaryStl(cube, "x");
  huge[80] = huge[81] = huge[82] = huge[83] = 0xff;
  requireError(parseBytes(huge, stl, "big.stl"), StatusCode::kTruncated, "4294967295 facets");
  std::vector<uint8_t> trailing = binaryStl(cube, "x");
  trailing.push_back(0);
  requireError(parseBytes(trailing, stl), StatusCode::kParseError, "1 more bytes");
  std::vector<uint8_t> nan = binaryStl(cube, "x");
  float q = std::nanf("");
  std::memcpy(&nan[84 + 50 * 3 + 12 + 4], &q, 4);
  requireError(parseBytes(nan, stl, "nan.stl"), StatusCode::kNonFinite,
               "nan.stl: byte " + std::to_string(84 + 50 * 3 + 12 + 4) + ": facet 3");
  std::vector<uint8_t> empty = binaryStl(TriangleMesh{}, "x");
  requireError(parseBytes(empty, stl), StatusCode::kParseError, "no triangles");
  requireError(parse("solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
                     "endloop\nendfacet\nendsolid x\n",
                     stl, "two.stl"),
               StatusCode::kParseError, "two.stl:6: facet loop has 2 vertices");
  requireError(parse("solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 inf 0\n",
                     stl),
               StatusCode::kNonFinite, "non-finite");
  requireError(parse("solid x\nfacet normal 0 0 1\nouter lop\n", stl), StatusCode::kParseError,
               "expected 'loop'");
  requireError(parse("solid x\nendsolid x\n", stl), StatusCode::kParseError, "no triangles");
}

TEST_CASE("surface_io: STL every truncated prefix fails") {
  const TriangleMesh cube = unitCube();
  std::vector<uint8_t> bin = binaryStl(cube, "solid looks like text");
  for (size_t n = 0; n < bin.size(); ++n) {
    std::vector<uint8_t> prefix(bin.begin(), bin.begin() + long(n));
    CHECK_FALSE(parseBytes(prefix, SurfaceFormat::kStl).isOk());
  }
  std::string ascii = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
                      "vertex 0 1 0\nendloop\nendfacet\nendsolid t\n";
  const size_t complete = ascii.find("endsolid") + 8;
  for (size_t n = 0; n < complete; ++n) {
    CHECK_FALSE(parse(ascii.substr(0, n), SurfaceFormat::kStl).isOk());
  }
}

// ------------------------------------------------------------------------------------- OFF

TEST_CASE("surface_io: OFF variants: comments, counts on the keyword line, no keyword, COFF") {
  auto m = parse(kOffCube, SurfaceFormat::kOff);
  REQUIRE(m.isOk());
  CHECK(m->vertexCount() == 8);
  CHECK(corners(*m) == corners(unitCube()));
  auto same_line = parse("OFF 3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", SurfaceFormat::kOff);
  REQUIRE(same_line.isOk());
  CHECK(same_line->triangleCount() == 1);
  auto bare = parse("# no keyword\n3 1\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", SurfaceFormat::kOff);
  REQUIRE(bare.isOk());
  auto coff = parse("COFF\n3 1 3\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n0 1 0 0 0 255 255\n"
                    "3 0 1 2 1 0 0\n",
                    SurfaceFormat::kOff);
  REQUIRE(coff.isOk());
  CHECK(coff->positions == std::vector<float>{0, 0, 0, 1, 0, 0, 0, 1, 0});
}

TEST_CASE("surface_io: OFF bad input") {
  const auto off = SurfaceFormat::kOff;
  requireError(parse("", off, "e.off"), StatusCode::kTruncated, "e.off");
  requireError(parse("# only a comment\n", off, "c.off"), StatusCode::kTruncated, "c.off:1");
  requireError(parse("PLY\n3 1 0\n", off, "w.off"), StatusCode::kParseError,
               "w.off:1: expected the 'OFF' keyword");
  requireError(parse("4OFF\n3 1 0\n", off), StatusCode::kUnsupported, "dimension");
  requireError(parse("OFF BINARY\n", off), StatusCode::kUnsupported, "binary");
  requireError(parse("OFF\n3\n", off, "k.off"), StatusCode::kParseError, "k.off:2: expected the counts");
  requireError(parse("OFF\n3 -1 0\n", off), StatusCode::kParseError, "count >= 0");
  requireError(parse("OFF\n1000000000000 1 0\n0 0 0\n", off, "big.off"), StatusCode::kTruncated,
               "big.off:2: announces 1000000000000 vertices");
  requireError(parse("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", off, "i.off"),
               StatusCode::kOutOfRange, "i.off:6: face 0 uses vertex 3");
  requireError(parse("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n", off), StatusCode::kOutOfRange,
               "uses vertex -1");
  requireError(parse("OFF\n3 1 0\n0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n", off, "n.off"),
               StatusCode::kNonFinite, "n.off:4: vertex 1");
  requireError(parse("OFF\n3 1 0\n0 0 0\n1 0\n0 1 0\n3 0 1 2\n", off), StatusCode::kParseError,
               "expected 'x y z'");
  requireError(parse("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n", off), StatusCode::kParseError,
               "at least 3");
  requireError(parse("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4 0 1 2\n", off), StatusCode::kParseError,
               "announces 4 vertices");
  requireError(parse("OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n", off), StatusCode::kParseError,
               "no triangles");
}

TEST_CASE("surface_io: OFF every truncated prefix fails") {
  const std::string full = kOffCube;
  const size_t complete = full.size() - 2;  // the last index of the last face
  for (size_t n = 0; n < complete; ++n) {
    CHECK_FALSE(parse(full.substr(0, n), SurfaceFormat::kOff).isOk());
  }
  CHECK(parse(full.substr(0, complete + 1), SurfaceFormat::kOff).isOk());
}

// ------------------------------------------------------------------------------------- PLY

namespace {

/// Binary little-endian PLY of a tetrahedron with assorted types and skipped properties.
std::vector<uint8_t> binaryPly(const std::string& format = "binary_little_endian") {
  std::vector<uint8_t> out;
  putText(out, "ply\nformat " + format + " 1.0\ncomment mixed types\n"
               "element vertex 4\nproperty double x\nproperty uint16 tag\nproperty float y\n"
               "property int8 z\nproperty list ushort uint32 extra\n"
               "element face 4\nproperty list uint int16 vertex_index\nproperty float quality\n"
               "end_header\n");
  const double xs[4] = {0, 1, 0, 0};
  const float ys[4] = {0, 0, 1, 0};
  const int8_t zs[4] = {0, 0, 0, 1};
  for (int v = 0; v < 4; ++v) {
    put(out, xs[v]);
    put(out, uint16_t(7));
    put(out, ys[v]);
    put(out, zs[v]);
    put(out, uint16_t(v == 1 ? 2 : 0));
    for (int k = 0; k < (v == 1 ? 2 : 0); ++k) put(out, uint32_t(99));
  }
  const int16_t faces[4][3] = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  for (auto& f : faces) {
    put(out, uint32_t(3));
    for (int16_t i : f) put(out, i);
    put(out, 0.5f);
  }
  return out;
}

}  // namespace

TEST_CASE("surface_io: PLY ASCII and binary with mixed types and skipped data") {
  auto a = parse(kPlyAscii, SurfaceFormat::kPly);
  REQUIRE(a.isOk());
  CHECK(a->positions == std::vector<float>{0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1});
  CHECK(a->triangles == std::vector<uint32_t>{0, 1, 2, 0, 2, 3});
  auto b = parseBytes(binaryPly(), SurfaceFormat::kPly);
  REQUIRE(b.isOk());
  CHECK(b->positions == std::vector<float>{0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1});
  CHECK(b->triangles == std::vector<uint32_t>{0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3});
  // CRLF header lines.
  std::vector<uint8_t> crlf;
  std::vector<uint8_t> plain = binaryPly();
  for (size_t i = 0; i < plain.size(); ++i) {
    std::string head(plain.begin(), plain.begin() + long(i));
    if (plain[i] == '\n' && head.find("end_header") == std::string::npos) crlf.push_back('\r');
    else if (plain[i] == '\n' && i == head.find("end_header") + 10) crlf.push_back('\r');
    crlf.push_back(plain[i]);
  }
  auto c = parseBytes(crlf, SurfaceFormat::kPly);
  REQUIRE(c.isOk());
  CHECK(c->triangles == b->triangles);
}

TEST_CASE("surface_io: PLY bad input") {
  const auto ply = SurfaceFormat::kPly;
  const std::string head = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                           "property float y\nproperty float z\nelement face 1\n"
                           "property list uchar int vertex_indices\nend_header\n";
  requireError(parse("", ply, "e.ply"), StatusCode::kTruncated, "e.ply");
  requireError(parse("plx\n", ply, "m.ply"), StatusCode::kParseError, "m.ply:1: expected the magic");
  requireError(parseBytes(binaryPly("binary_big_endian"), ply, "be.ply"), StatusCode::kUnsupported,
               "be.ply:2: binary_big_endian");
  requireError(parse("ply\nformat ascii 2.0\n", ply), StatusCode::kUnsupported, "version");
  requireError(parse("ply\nformat utf8 1.0\n", ply), StatusCode::kParseError, "unknown PLY format");
  requireError(parse("ply\nformat ascii 1.0\nelement vertex 3\n", ply, "h.ply"),
               StatusCode::kTruncated, "expected 'end_header'");
  requireError(parse("ply\nformat ascii 1.0\nproperty float x\nend_header\n", ply),
               StatusCode::kParseError, "before any element");
  requireError(parse("ply\nformat ascii 1.0\nelement vertex 3\nproperty float128 x\nend_header\n", ply,
                     "t.ply"),
               StatusCode::kParseError, "t.ply:4: unknown property type");
  requireError(parse("ply\nformat ascii 1.0\nelement vertex 3\nproperty list float int x\n"
                     "end_header\n",
                     ply),
               StatusCode::kParseError, "count type");
  requireError(parse("ply\nformat ascii 1.0\nelement vertex -3\n", ply), StatusCode::kParseError,
               "element <name> <count>");
  requireError(parse("ply\nelement vertex 0\nend_header\n", ply), StatusCode::kParseError,
               "no 'format'");
  requireError(parse("ply\nformat ascii 1.0\nbogus line\n", ply), StatusCode::kParseError,
               "unexpected header line");
  requireError(parse("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                     "end_header\n0 0\n",
                     ply),
               StatusCode::kParseError, "no property 'z'");
  requireError(parse("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                     "property float z\nend_header\n0 0 0\n",
                     ply),
               StatusCode::kParseError, "no 'element face'");
  requireError(parse(head.substr(0, head.find("property list")) +
                         "property list uchar float vertex_indices\nend_header\n",
                     ply),
               StatusCode::kParseError, "floating-point");
  requireError(parse(head + "0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", ply, "i.ply"), StatusCode::kOutOfRange,
               "i.ply:13: face 0 uses vertex 3");
  requireError(parse(head + "0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n", ply), StatusCode::kOutOfRange,
               "uses vertex -1");
  requireError(parse(head + "0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n", ply, "n.ply"), StatusCode::kNonFinite,
               "n.ply:11: vertex 1");
  requireError(parse(head + "0 0 0\n1 0 0\n0 1 0\n2 0 1\n", ply), StatusCode::kParseError,
               "at least 3");
  requireError(parse(head + "0 0 0\n1 0 0\n0 1 0\n3 0 1 x\n", ply), StatusCode::kParseError,
               "found 'x'");
  // Counts larger than the data: rejected before any allocation.
  std::string big = head;
  big.replace(big.find("vertex 3"), 8, "vertex 4000000000");
  requireError(parse(big + "0 0 0\n", ply, "big.ply"), StatusCode::kTruncated,
               "big.ply:3: element 'vertex' announces 4000000000");
  std::vector<uint8_t> list = binaryPly();
  size_t data = std::string(list.begin(), list.end()).find("end_header\n") + 11;
  size_t first_face = data + 4 * (8 + 2 + 4 + 1 + 2) + 2 * 4;
  list[first_face] = list[first_face + 1] = list[first_face + 2] = 0xff;
  requireError(parseBytes(list, ply, "list.ply"), StatusCode::kTruncated,
               "list.ply: byte " + std::to_string(first_face + 4));
}

TEST_CASE("surface_io: PLY every truncated prefix fails") {
  std::vector<uint8_t> bin = binaryPly();
  for (size_t n = 0; n < bin.size(); ++n) {
    std::vector<uint8_t> prefix(bin.begin(), bin.begin() + long(n));
    CHECK_FALSE(parseBytes(prefix, SurfaceFormat::kPly).isOk());
  }
  const std::string ascii = kPlyAscii;
  const size_t complete = ascii.size() - 2;  // the edge element's last value
  for (size_t n = 0; n < complete; ++n) {
    CHECK_FALSE(parse(ascii.substr(0, n), SurfaceFormat::kPly).isOk());
  }
}

TEST_CASE("surface_io: seeded random corruption never crashes and keeps results valid") {
  std::string stl_ascii = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
                          "vertex 0 1 0\nendloop\nendfacet\nendsolid t\n";
  const std::vector<std::pair<std::vector<uint8_t>, SurfaceFormat>> inputs = {
      {std::vector<uint8_t>(std::begin(kObjCube), std::end(kObjCube) - 1), SurfaceFormat::kObj},
      {std::vector<uint8_t>(std::begin(kOffCube), std::end(kOffCube) - 1), SurfaceFormat::kOff},
      {std::vector<uint8_t>(std::begin(kPlyAscii), std::end(kPlyAscii) - 1), SurfaceFormat::kPly},
      {binaryPly(), SurfaceFormat::kPly},
      {binaryStl(unitCube(), "solid"), SurfaceFormat::kStl},
      {std::vector<uint8_t>(stl_ascii.begin(), stl_ascii.end()), SurfaceFormat::kStl}};
  uint64_t state = 0x2545F4914F6CDD1Dull;
  auto next = [&]() {
    state ^= state << 13;
    state ^= state >> 7;
    state ^= state << 17;
    return state;
  };
  const uint8_t interesting[] = {0, 0xff, '\n', ' ', '-', '9', '/', '#', 0x80, 0x7f};
  for (const auto& [bytes, format] : inputs) {
    for (int trial = 0; trial < 1500; ++trial) {
      std::vector<uint8_t> b = bytes;
      int edits = 1 + int(next() % 4);
      for (int e = 0; e < edits; ++e) {
        size_t at = size_t(next() % b.size());
        b[at] = next() % 2 ? interesting[next() % sizeof interesting] : uint8_t(next());
      }
      auto r = parseBytes(b, format);
      if (r.isOk()) {
        REQUIRE(r->triangleCount() > 0);
        for (uint32_t v : r->triangles) REQUIRE(v < r->vertexCount());
        for (float x : r->positions) REQUIRE(std::isfinite(x));
      } else {
        CHECK_THAT(r.status().message(), Catch::StartsWith("mem.surf"));
      }
    }
  }
}
