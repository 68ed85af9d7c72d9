// Tests of the tet mesh dispatcher (io/src/tet_mesh_io.cpp): format names and defaults, reading
// by extension and by content, bit-exact round trips through every writer and reader, the checks
// of validateReadMesh, and that a failed write leaves no partial output (no file, no temporary,
// an existing file untouched).
#include "tetlod/io/tet_mesh_io.h"

#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <csignal>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "../../io/src/tet_mesh_formats.h"
#include "mesh_fixtures.h"
#include "test_support.h"

using tetlod::StatusCode;
using tetlod::io::TetMeshFormat;
using tetlod::lod::TetMesh;
using tetlod::test::randomBitsMesh;
using tetlod::test::requireSameBits;
using tetlod::test::tinyMesh;

namespace {

const TetMeshFormat kAllFormats[] = {
    TetMeshFormat::kGmsh22Ascii,    TetMeshFormat::kGmsh22Binary,    TetMeshFormat::kGmsh41Ascii,
    TetMeshFormat::kGmsh41Binary,   TetMeshFormat::kVtkAscii,        TetMeshFormat::kVtkBinary,
    TetMeshFormat::kVtuAscii,       TetMeshFormat::kVtuBase64,       TetMeshFormat::kVtuBase64Zlib,
    TetMeshFormat::kVtuAppendedRaw, TetMeshFormat::kVtuAppendedZlib, TetMeshFormat::kMedit,
    TetMeshFormat::kTetgen};

std::string extensionFor(TetMeshFormat f) {
  switch (f) {
    case TetMeshFormat::kGmsh22Ascii:
    case TetMeshFormat::kGmsh22Binary:
    case TetMeshFormat::kGmsh41Ascii:
    case TetMeshFormat::kGmsh41Binary:
      return ".msh";
    case TetMeshFormat::kVtkAscii:
    case TetMeshFormat::kVtkBinary:
      return ".vtk";
    case TetMeshFormat::kMedit:
      return ".mesh";
    case TetMeshFormat::kTetgen:
      return ".node";
    default:
      return ".vtu";
  }
}

/// Labels in 1..60, the fourth coordinate FLT_MAX.
TetMesh randomMesh(uint32_t seed, size_t nv, size_t nt, bool labels) {
  return randomBitsMesh(seed, nv, nt, labels, 3.4028235e38f, 1, 60);
}

/// A fresh directory under the scratch directory.
std::string freshDir(const std::string& name) {
  std::string dir = tetlod::test::scratchPath(name);
  REQUIRE(::mkdir(dir.c_str(), 0755) == 0);
  return dir;
}

std::string readText(const std::string& path) {
  auto b = tetlod::test::readBytes(path);
  return std::string(b.begin(), b.end());
}

/// Lowers the file size limit for the lifetime of the object, so that writes past `bytes`
/// fail with EFBIG (SIGXFSZ ignored) the way a full disk would.
class FileSizeLimit {
 public:
  explicit FileSizeLimit(rlim_t bytes) {
    getrlimit(RLIMIT_FSIZE, &saved_);
    old_handler_ = std::signal(SIGXFSZ, SIG_IGN);
    rlimit lower = saved_;
    lower.rlim_cur = bytes;
    ok_ = setrlimit(RLIMIT_FSIZE, &lower) == 0;
  }
  ~FileSizeLimit() {
    setrlimit(RLIMIT_FSIZE, &saved_);
    std::signal(SIGXFSZ, old_handler_);
  }
  bool ok() const { return ok_; }

 private:
  rlimit saved_{};
  void (*old_handler_)(int) = nullptr;
  bool ok_ = false;
};

}  // namespace

TEST_CASE("tet_mesh_io: every format name parses back; unknown names are rejected") {
  for (TetMeshFormat f : kAllFormats) {
    std::string name = tetlod::io::tetMeshFormatName(f);
    INFO(name);
    auto back = tetlod::io::tetMeshFormatFromName(name);
    REQUIRE(back.has_value());
    CHECK(*back == f);
  }
  CHECK(std::string(tetlod::io::tetMeshFormatName(TetMeshFormat::kGmsh41Binary)) == "msh41-binary");
  CHECK(std::string(tetlod::io::tetMeshFormatName(TetMeshFormat::kVtuAppendedZlib)) ==
        "vtu-appended-zlib");
  CHECK_FALSE(tetlod::io::tetMeshFormatFromName("").has_value());
  CHECK_FALSE(tetlod::io::tetMeshFormatFromName("msh").has_value());
  CHECK_FALSE(tetlod::io::tetMeshFormatFromName("MSH41-BINARY").has_value());
}

TEST_CASE("tet_mesh_io: default format for each extension") {
  using tetlod::io::tetMeshFormatForPath;
  CHECK(tetMeshFormatForPath("a/b.msh") == TetMeshFormat::kGmsh41Binary);
  CHECK(tetMeshFormatForPath("B.MSH") == TetMeshFormat::kGmsh41Binary);
  CHECK(tetMeshFormatForPath("x.vtk") == TetMeshFormat::kVtkBinary);
  CHECK(tetMeshFormatForPath("x.vtu") == TetMeshFormat::kVtuAppendedZlib);
  CHECK(tetMeshFormatForPath("x.mesh") == TetMeshFormat::kMedit);
  CHECK(tetMeshFormatForPath("x.1.node") == TetMeshFormat::kTetgen);
  CHECK(tetMeshFormatForPath("x.ele") == TetMeshFormat::kTetgen);
  CHECK_FALSE(tetMeshFormatForPath("x.stl").has_value());
  CHECK_FALSE(tetMeshFormatForPath("dir.msh/file").has_value());
  CHECK_FALSE(tetMeshFormatForPath("noext").has_value());
}

TEST_CASE("tet_mesh_io: round trip through every writer and reader is bit-exact and keeps labels") {
  for (bool labels : {true, false}) {
    TetMesh mesh = randomMesh(labels ? 31 : 32, 200, 300, labels);
    for (TetMeshFormat f : kAllFormats) {
      INFO(tetlod::io::tetMeshFormatName(f) << " labels=" << labels);
      std::string path =
          tetlod::test::scratchPath(std::string("every_") + tetlod::io::tetMeshFormatName(f) +
                                    (labels ? "_l" : "") + extensionFor(f));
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

TEST_CASE(
    "tet_mesh_io: default formats round trip and TetGen is named by either file or the base") {
  TetMesh mesh = tinyMesh();
  for (const char* ext : {".msh", ".vtk", ".vtu", ".mesh"}) {
    std::string path = tetlod::test::scratchPath(std::string("default") + ext);
    REQUIRE(tetlod::io::writeTetMesh(path, mesh).isOk());
    auto r = tetlod::io::readTetMesh(path);
    INFO(ext << ": " << r.status().toString());
    REQUIRE(r.isOk());
    requireSameBits(mesh, *r);
  }
  std::string base = tetlod::test::scratchPath("tg");
  REQUIRE(tetlod::io::writeTetMesh(base + ".ele", mesh).isOk());
  CHECK(tetlod::test::fileExists(base + ".node"));
  CHECK(tetlod::test::fileExists(base + ".ele"));
  for (const std::string& p : {base + ".node", base + ".ele"}) {
    auto r = tetlod::io::readTetMesh(p);
    INFO(p << ": " << r.status().toString());
    REQUIRE(r.isOk());
    requireSameBits(mesh, *r);
  }
  // An explicit TetGen format with another name uses it as the base.
  std::string other = tetlod::test::scratchPath("tg_other");
  REQUIRE(tetlod::io::writeTetMesh(other, mesh, TetMeshFormat::kTetgen).isOk());
  CHECK(tetlod::test::fileExists(other + ".node"));
  CHECK(tetlod::test::fileExists(other + ".ele"));
}

TEST_CASE("tet_mesh_io: unknown extensions are read by content; gzip content is inflated") {
  TetMesh mesh = tinyMesh();
  for (TetMeshFormat f :
       {TetMeshFormat::kGmsh22Ascii, TetMeshFormat::kGmsh41Binary, TetMeshFormat::kVtkBinary,
        TetMeshFormat::kVtuAppendedRaw, TetMeshFormat::kMedit}) {
    INFO(tetlod::io::tetMeshFormatName(f));
    std::string path = tetlod::test::scratchPath(std::string("content_") +
                                                 tetlod::io::tetMeshFormatName(f) + ".dat");
    REQUIRE(tetlod::io::writeTetMesh(path, mesh, f).isOk());
    auto r = tetlod::io::readTetMesh(path);
    INFO(r.status().toString());
    REQUIRE(r.isOk());
    requireSameBits(mesh, *r);
    // The same bytes gzip-compressed, named .<ext>.gz, and with a plain extension.
    auto bytes = tetlod::test::readBytes(path);
    auto gz = tetlod::io::detail::gzipCompress(bytes.data(), bytes.size());
    for (std::string name :
         {std::string("gz_") + tetlod::io::tetMeshFormatName(f) + extensionFor(f) + ".gz",
          std::string("gz_") + tetlod::io::tetMeshFormatName(f) + extensionFor(f)}) {
      std::string gz_path = tetlod::test::scratchPath(name);
      tetlod::test::writeBytes(gz_path, gz);
      auto rz = tetlod::io::readTetMesh(gz_path);
      INFO(name << ": " << rz.status().toString());
      REQUIRE(rz.isOk());
      requireSameBits(mesh, *rz);
    }
  }
}

TEST_CASE("tet_mesh_io: missing files, unknown formats and bad content are clear errors") {
  auto r = tetlod::io::readTetMesh(tetlod::test::scratchPath("does_not_exist.msh"));
  REQUIRE_FALSE(r.isOk());
  CHECK(r.status().code() == StatusCode::kIoError);
  CHECK(r.status().message().find("does_not_exist.msh") != std::string::npos);

  std::string unknown = tetlod::test::scratchPath("unknown.xyz");
  tetlod::test::writeText(unknown, "solid x\nendsolid x\n");
  r = tetlod::io::readTetMesh(unknown);
  REQUIRE_FALSE(r.isOk());
  CHECK(r.status().code() == StatusCode::kUnsupported);
  CHECK(r.status().message().find("unknown.xyz") != std::string::npos);

  // The extension decides: a VTK file named .msh is reported by the Gmsh reader.
  std::string wrong = tetlod::test::scratchPath("wrong.msh");
  tetlod::test::writeText(wrong,
                          "# vtk DataFile Version 4.2\nt\nASCII\nDATASET UNSTRUCTURED_GRID\n");
  r = tetlod::io::readTetMesh(wrong);
  REQUIRE_FALSE(r.isOk());
  CHECK(r.status().code() == StatusCode::kParseError);
  CHECK(r.status().message().find("wrong.msh:1:") != std::string::npos);
  CHECK(r.status().message().find("$MeshFormat") != std::string::npos);

  std::string empty = tetlod::test::scratchPath("empty.vtk");
  tetlod::test::writeText(empty, "");
  r = tetlod::io::readTetMesh(empty);
  REQUIRE_FALSE(r.isOk());
  CHECK(r.status().code() == StatusCode::kTruncated);

  auto w = tetlod::io::writeTetMesh(tetlod::test::scratchPath("out.stl"), tinyMesh());
  CHECK(w.code() == StatusCode::kInvalidArgument);
  CHECK(w.message().find(".stl") != std::string::npos);
  CHECK_FALSE(tetlod::test::fileExists(tetlod::test::scratchPath("out.stl")));
}

TEST_CASE("tet_mesh_io: validateReadMesh names the first bad vertex or tet") {
  using tetlod::io::detail::validateReadMesh;
  CHECK(validateReadMesh("m", tinyMesh()).isOk());
  CHECK(validateReadMesh("m", TetMesh{}).isOk());
  TetMesh m = tinyMesh();
  m.positions[7] = std::nanf("");
  auto s = validateReadMesh("m.vtk", m);
  CHECK(s.code() == StatusCode::kNonFinite);
  CHECK(s.message().find("m.vtk") != std::string::npos);
  CHECK(s.message().find("vertex 2") != std::string::npos);
  m = tinyMesh();
  m.positions[14] = -INFINITY;
  CHECK(validateReadMesh("m", m).message().find("vertex 4") != std::string::npos);
  m = tinyMesh();
  m.tets[6] = 5;
  s = validateReadMesh("m", m);
  CHECK(s.code() == StatusCode::kOutOfRange);
  CHECK(s.message().find("tet 1 references vertex 5") != std::string::npos);
  m = tinyMesh();
  m.tet_labels.push_back(1);
  CHECK(validateReadMesh("m", m).code() == StatusCode::kInvalidMesh);
  m = tinyMesh();
  m.positions.push_back(1);
  CHECK(validateReadMesh("m", m).code() == StatusCode::kInvalidMesh);
  m = tinyMesh();
  m.tets.push_back(1);
  CHECK(validateReadMesh("m", m).code() == StatusCode::kInvalidMesh);
}

TEST_CASE("tet_mesh_io: invalid meshes are refused and an existing file is kept") {
  std::string dir = freshDir("refuse");
  std::string path = dir + "/keep.msh";
  tetlod::test::writeText(path, "old content");
  TetMesh bad = tinyMesh();
  bad.tets[3] = 99;
  for (TetMeshFormat f : kAllFormats) {
    INFO(tetlod::io::tetMeshFormatName(f));
    auto w = tetlod::io::writeTetMesh(path, bad, f);
    CHECK(w.code() == StatusCode::kOutOfRange);
    CHECK(w.message().find("keep.msh") != std::string::npos);
    CHECK(readText(path) == "old content");
    CHECK(tetlod::test::listDir(dir) == std::vector<std::string>{"keep.msh"});
  }
}

TEST_CASE("tet_mesh_io: writing into a missing directory leaves no file behind") {
  std::string dir = freshDir("missing_parent");
  for (TetMeshFormat f : kAllFormats) {
    INFO(tetlod::io::tetMeshFormatName(f));
    std::string path = dir + "/no/such/dir/out" + extensionFor(f);
    auto w = tetlod::io::writeTetMesh(path, tinyMesh(), f);
    REQUIRE_FALSE(w.isOk());
    CHECK(w.code() == StatusCode::kIoError);
    CHECK(w.message().find("/no/such/dir/") != std::string::npos);
    CHECK(tetlod::test::listDir(dir).empty());
  }
}

TEST_CASE("tet_mesh_io: a write that fails midway keeps the old file and removes the temporary") {
  std::string dir = freshDir("midway");
  TetMesh big = randomMesh(5, 20000, 30000, true);  // several hundred kB in every format
  for (TetMeshFormat f : kAllFormats) {
    if (f == TetMeshFormat::kTetgen) continue;  // two files: writeTetgen's own atomicity
    INFO(tetlod::io::tetMeshFormatName(f));
    std::string path = dir + "/mesh" + extensionFor(f);
    tetlod::test::writeText(path, "old content");
    tetlod::Status w;
    {
      FileSizeLimit limit(64 * 1024);
      REQUIRE(limit.ok());
      w = tetlod::io::writeTetMesh(path, big, f);
    }
    INFO(w.toString());
    REQUIRE_FALSE(w.isOk());
    CHECK(w.code() == StatusCode::kIoError);
    CHECK(w.message().find(path) != std::string::npos);
    CHECK(readText(path) == "old content");
    CHECK(tetlod::test::listDir(dir) == std::vector<std::string>{"mesh" + extensionFor(f)});
    ::unlink(path.c_str());
  }
  // Without the limit the same write succeeds and replaces the old file.
  std::string path = dir + "/mesh.msh";
  tetlod::test::writeText(path, "old content");
  REQUIRE(tetlod::io::writeTetMesh(path, big).isOk());
  auto r = tetlod::io::readTetMesh(path);
  REQUIRE(r.isOk());
  requireSameBits(big, *r);
  CHECK(tetlod::test::listDir(dir) == std::vector<std::string>{"mesh.msh"});
}

TEST_CASE("tet_mesh_io: a read-only directory or a directory as target fails cleanly") {
  std::string dir = freshDir("target_is_dir");
  std::string sub = dir + "/sub.msh";
  REQUIRE(::mkdir(sub.c_str(), 0755) == 0);
  auto w = tetlod::io::writeTetMesh(sub, tinyMesh());
  REQUIRE_FALSE(w.isOk());
  CHECK(w.code() == StatusCode::kIoError);
  CHECK(tetlod::test::listDir(dir) == std::vector<std::string>{"sub.msh"});
  CHECK(tetlod::test::listDir(sub).empty());

  std::string ro = freshDir("read_only");
  std::string path = ro + "/old.vtk";
  tetlod::test::writeText(path, "old content");
  REQUIRE(::chmod(ro.c_str(), 0555) == 0);
  if (::geteuid() == 0) {
    WARN("running as root: permissions do not stop writes, the read-only case is not checked");
  } else {
    w = tetlod::io::writeTetMesh(path, tinyMesh());
    CHECK(w.code() == StatusCode::kIoError);
    CHECK(readText(path) == "old content");
    CHECK(tetlod::test::listDir(ro) == std::vector<std::string>{"old.vtk"});
  }
  ::chmod(ro.c_str(), 0755);
}
