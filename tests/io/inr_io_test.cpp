// Tests of readInr / writeInr (io/src/inr_io.cpp): hand-written headers, both byte orders, and
// one test per way a file can be wrong.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

#include "tetlod/io/volume_io.h"
#include "test_support.h"
#include "volume_test_helpers.h"

using namespace tetlod;
using namespace tetlod::test;
using namespace tetlod::test::volumes;

namespace {

/// "#INRIMAGE-4#{\n" + lines + padding + "##}\n", padded to `blocks` * 256 bytes.
std::string inrHeader(const std::string& lines, size_t blocks = 1) {
  std::string h = "#INRIMAGE-4#{\n" + lines;
  const size_t total = 256 * blocks;
  if (h.size() + 4 < total) h.append(total - 4 - h.size(), '\n');
  return h + "##}\n";
}

const char kKeys[] =
    "XDIM=4\nYDIM=3\nZDIM=2\nVDIM=1\nTYPE=unsigned fixed\nPIXSIZE=8 bits\nSCALE=2**0\n"
    "CPU=decm\nVX=0.5\nVY=2\nVZ=3\n";

std::vector<uint8_t> inrFile(const std::string& header, const std::vector<uint8_t>& voxels) {
  std::vector<uint8_t> b(header.begin(), header.end());
  b.insert(b.end(), voxels.begin(), voxels.end());
  return b;
}

std::vector<uint8_t> smallVoxels() {
  std::vector<uint8_t> v(24);
  for (size_t i = 0; i < v.size(); ++i) v[i] = uint8_t(i * 3);
  return v;
}

StatusOr<lod::LabelVolume> readI(const std::string& path) { return io::readInr(path); }

Status inrError(const std::string& lines, const std::string& name) {
  return readBytesExpectingError(inrFile(inrHeader(lines), smallVoxels()), name, readI);
}

}  // namespace

TEST_CASE("inr_io: a hand-written header reads dims, spacing, origin and voxels") {
  const std::string path = scratchPath("hand.inr");
  writeBytes(path, inrFile(inrHeader(std::string(kKeys) + "# a comment\nTX=1.5\nTY=-2\nTZ=7\n"),
                           smallVoxels()));
  auto v = io::readInr(path);
  INFO(v.status().toString());
  REQUIRE(v.isOk());
  CHECK(v->dims == std::array<int64_t, 3>{4, 3, 2});
  CHECK(v->type == lod::VoxelType::kUInt8);
  CHECK(v->spacing == std::array<double, 3>{0.5, 2, 3});
  CHECK(v->origin == std::array<double, 3>{1.5, -2, 7});
  CHECK(v->data == smallVoxels());
}

TEST_CASE("inr_io: a header of two 256-byte blocks is accepted") {
  std::string keys = kKeys;
  for (int i = 0; i < 10; ++i) keys += "#comment line " + std::to_string(i) + "\n";
  const std::string header = inrHeader(keys, 2);
  REQUIRE(header.size() == 512);
  const std::string path = scratchPath("two.inr");
  writeBytes(path, inrFile(header, smallVoxels()));
  auto v = io::readInr(path);
  REQUIRE(v.isOk());
  CHECK(v->data == smallVoxels());
}

TEST_CASE("inr_io: big-endian CPUs (sun, sgi, hp) and every type read correctly") {
  struct Case {
    const char* type;
    int bits;
    lod::VoxelType voxel;
  };
  const Case cases[] = {{"unsigned fixed", 8, lod::VoxelType::kUInt8},
                        {"signed fixed", 8, lod::VoxelType::kInt8},
                        {"unsigned fixed", 16, lod::VoxelType::kUInt16},
                        {"signed fixed", 16, lod::VoxelType::kInt16},
                        {"unsigned fixed", 32, lod::VoxelType::kUInt32},
                        {"signed fixed", 32, lod::VoxelType::kInt32},
                        {"float", 32, lod::VoxelType::kFloat32},
                        {"float", 64, lod::VoxelType::kFloat64}};
  for (const Case& c : cases) {
    for (const char* cpu : {"decm", "alpha", "pc", "sun", "sgi", "hp"}) {
      INFO(c.type << " " << c.bits << " " << cpu);
      const bool be = std::string(cpu) == "sun" || std::string(cpu) == "sgi" ||
                      std::string(cpu) == "hp";
      const lod::LabelVolume want = patternVolume(c.voxel, {4, 3, 2});
      std::vector<uint8_t> data = want.data;
      const size_t es = lod::voxelTypeSize(c.voxel);
      if (be) {
        for (size_t off = 0; off < data.size(); off += es) {
          std::reverse(data.begin() + std::ptrdiff_t(off), data.begin() + std::ptrdiff_t(off + es));
        }
      }
      const std::string keys = "XDIM=4\nYDIM=3\nZDIM=2\nVDIM=1\nTYPE=" + std::string(c.type) +
                               "\nPIXSIZE=" + std::to_string(c.bits) + " bits\nCPU=" + cpu +
                               "\nVX=0.5\nVY=0.75\nVZ=1.25\nTX=-3\nTY=2\nTZ=10.5\n";
      const std::string path = scratchPath("types.inr");
      writeBytes(path, inrFile(inrHeader(keys), data));
      auto v = io::readInr(path);
      INFO(v.status().toString());
      REQUIRE(v.isOk());
      requireSameVolume(*v, want);
    }
  }
}

TEST_CASE("inr_io: written headers are 256-byte multiples that end with ##}") {
  const std::string path = scratchPath("w.inr");
  REQUIRE(io::writeInr(path, patternVolume(lod::VoxelType::kUInt16)).isOk());
  std::vector<uint8_t> b = readBytes(path);
  REQUIRE(b.size() == 256 + 7 * 5 * 3 * 2);
  CHECK(std::string(b.begin(), b.begin() + 14) == "#INRIMAGE-4#{\n");
  CHECK(std::string(b.begin() + 252, b.begin() + 256) == "##}\n");
}

TEST_CASE("inr_io: empty file") {
  Status s = readBytesExpectingError({}, "empty.inr", readI);
  CHECK(s.code() == StatusCode::kTruncated);
}

TEST_CASE("inr_io: wrong magic") {
  std::string h = inrHeader(kKeys);
  h.replace(0, 13, "#INRIMAGE-5#{");
  Status s = readBytesExpectingError(inrFile(h, smallVoxels()), "magic.inr", readI);
  CHECK(s.code() == StatusCode::kParseError);
  CHECK(mentions(s, "#INRIMAGE-4#{"));
}

TEST_CASE("inr_io: header length not a multiple of 256") {
  std::string h = inrHeader(kKeys);
  h.erase(100, 1);  // one padding newline fewer: 255 bytes
  Status s = readBytesExpectingError(inrFile(h, smallVoxels()), "len.inr", readI);
  CHECK(s.code() == StatusCode::kParseError);
  CHECK(mentions(s, "multiple of 256"));
}

TEST_CASE("inr_io: truncated header (no ##})") {
  std::string h = inrHeader(kKeys).substr(0, 200);
  Status s = readBytesExpectingError(std::vector<uint8_t>(h.begin(), h.end()), "th.inr", readI);
  CHECK(s.code() == StatusCode::kTruncated);
  CHECK(mentions(s, "##}"));
}

TEST_CASE("inr_io: truncated data") {
  std::vector<uint8_t> b = inrFile(inrHeader(kKeys), smallVoxels());
  b.pop_back();
  Status s = readBytesExpectingError(b, "td.inr", readI);
  CHECK(s.code() == StatusCode::kTruncated);
  CHECK(mentions(s, "from byte 256"));
}

TEST_CASE("inr_io: every truncated prefix of a valid .inr and .inr.gz is an error") {
  const lod::LabelVolume v = patternVolume(lod::VoxelType::kFloat32, {3, 2, 2});
  REQUIRE(io::writeInr(scratchPath("full.inr"), v).isOk());
  REQUIRE(io::writeInr(scratchPath("full.inr.gz"), v).isOk());
  requireEveryPrefixFails(readBytes(scratchPath("full.inr")), "prefix.inr", readI);
  requireEveryPrefixFails(readBytes(scratchPath("full.inr.gz")), "prefix.inr.gz", readI);
}

TEST_CASE("inr_io: dims whose voxel count overflows or exceeds the file") {
  Status s = inrError(replacedOnce(kKeys, "XDIM=4", "XDIM=4611686018427387904"), "ovf.inr");
  CHECK(s.code() == StatusCode::kOutOfRange);
  Status big = inrError(replacedOnce(kKeys, "XDIM=4", "XDIM=100000"), "big.inr");
  CHECK(big.code() == StatusCode::kTruncated);
  // Gzipped: rejected from the compressed size before inflating.
  const std::string huge = replacedOnce(kKeys, "XDIM=4", "XDIM=2000000000");
  Status gz = readBytesExpectingError(gzipBytes(inrFile(inrHeader(huge), smallVoxels())),
                                      "big.inr.gz", readI);
  CHECK(gz.code() == StatusCode::kTruncated);
  CHECK(mentions(gz, "announces"));
}

TEST_CASE("inr_io: zero, missing and malformed dims") {
  Status zero = inrError(replacedOnce(kKeys, "YDIM=3", "YDIM=0"), "zero.inr");
  CHECK(zero.code() == StatusCode::kParseError);
  CHECK(mentions(zero, "YDIM"));
  Status missing = inrError(replacedOnce(kKeys, "ZDIM=2\n", ""), "missing.inr");
  CHECK(missing.code() == StatusCode::kParseError);
  CHECK(mentions(missing, "ZDIM"));
  Status text = inrError(replacedOnce(kKeys, "XDIM=4", "XDIM=four"), "text.inr");
  CHECK(text.code() == StatusCode::kParseError);
  CHECK(mentions(text, "XDIM"));
  Status noeq = inrError(std::string(kKeys) + "JUNK\n", "noeq.inr");
  CHECK(noeq.code() == StatusCode::kParseError);
  CHECK(mentions(noeq, "KEY=VALUE"));
}

TEST_CASE("inr_io: VDIM other than 1 is unsupported") {
  Status s = inrError(replacedOnce(kKeys, "VDIM=1", "VDIM=3"), "vdim.inr");
  CHECK(s.code() == StatusCode::kUnsupported);
  CHECK(mentions(s, "VDIM"));
}

TEST_CASE("inr_io: unsupported TYPE / PIXSIZE / CPU") {
  Status type = inrError(replacedOnce(kKeys, "TYPE=unsigned fixed", "TYPE=packed"), "type.inr");
  CHECK(type.code() == StatusCode::kUnsupported);
  CHECK(mentions(type, "TYPE"));
  std::string f8 = replacedOnce(kKeys, "TYPE=unsigned fixed", "TYPE=float");
  Status fbits = inrError(f8, "f8.inr");
  CHECK(fbits.code() == StatusCode::kUnsupported);
  CHECK(mentions(fbits, "PIXSIZE"));
  Status u64 = inrError(replacedOnce(kKeys, "PIXSIZE=8 bits", "PIXSIZE=64 bits"), "u64.inr");
  CHECK(u64.code() == StatusCode::kUnsupported);
  Status pix = inrError(replacedOnce(kKeys, "PIXSIZE=8 bits", "PIXSIZE=8 bytes"), "pix.inr");
  CHECK(pix.code() == StatusCode::kParseError);
  Status cpu = inrError(replacedOnce(kKeys, "CPU=decm", "CPU=vax"), "cpu.inr");
  CHECK(cpu.code() == StatusCode::kUnsupported);
  CHECK(mentions(cpu, "CPU"));
  Status notype = inrError(replacedOnce(kKeys, "TYPE=unsigned fixed\n", ""), "notype.inr");
  CHECK(notype.code() == StatusCode::kParseError);
  CHECK(mentions(notype, "TYPE"));
}

TEST_CASE("inr_io: bad spacing (0, negative, NaN) names the key") {
  for (const char* bad : {"VY=0", "VY=-1", "VY=nan", "VY=inf", "VY=abc"}) {
    INFO(bad);
    Status s = inrError(replacedOnce(kKeys, "VY=2", bad), "vy.inr");
    CHECK(s.code() == StatusCode::kParseError);
    CHECK(mentions(s, "VY"));
  }
  Status t = inrError(std::string(kKeys) + "TX=nan\n", "tx.inr");
  CHECK(t.code() == StatusCode::kParseError);
  CHECK(mentions(t, "TX"));
}

TEST_CASE("inr_io: a float volume containing NaN names the first bad voxel") {
  lod::LabelVolume v = patternVolume(lod::VoxelType::kFloat64, {4, 3, 2});
  setVoxel(&v, 5, std::nan(""));
  const std::string path = scratchPath("nan.inr");
  REQUIRE(io::writeInr(path, v).isOk());
  auto got = io::readInr(path);
  REQUIRE_FALSE(got.isOk());
  CHECK(got.status().code() == StatusCode::kNonFinite);
  CHECK(mentions(got.status(), "voxel 5 (i=1, j=1, k=0)"));
  CHECK(mentions(got.status(), path));
}
