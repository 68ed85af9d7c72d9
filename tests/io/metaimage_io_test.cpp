// Tests of readMetaImage / writeMetaImage (io/src/metaimage_io.cpp): hand-written headers
// (.mha with LOCAL data, .mhd with a separate file), byte order, compression, and one test per
// way a file can be wrong.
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

const char kKeys[] =
    "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\n"
    "CompressedData = False\nTransformMatrix = 1 0 0 0 1 0 0 0 1\nOffset = -3 2 10.5\n"
    "ElementSpacing = 0.5 0.75 1.25\nDimSize = 4 3 2\nElementType = MET_UCHAR\n";

std::vector<uint8_t> smallVoxels() {
  std::vector<uint8_t> v(24);
  for (size_t i = 0; i < v.size(); ++i) v[i] = uint8_t(200 - i);
  return v;
}

std::vector<uint8_t> mhaFile(const std::string& keys, const std::vector<uint8_t>& voxels) {
  std::string h = keys + "ElementDataFile = LOCAL\n";
  std::vector<uint8_t> b(h.begin(), h.end());
  b.insert(b.end(), voxels.begin(), voxels.end());
  return b;
}

StatusOr<lod::LabelVolume> readM(const std::string& path) { return io::readMetaImage(path); }

Status mhaError(const std::string& keys, const std::string& name) {
  return readBytesExpectingError(mhaFile(keys, smallVoxels()), name, readM);
}

}  // namespace

TEST_CASE("metaimage_io: a hand-written .mha reads dims, spacing, offset and voxels") {
  const std::string path = scratchPath("hand.mha");
  writeBytes(path, mhaFile(kKeys, smallVoxels()));
  auto v = io::readMetaImage(path);
  INFO(v.status().toString());
  REQUIRE(v.isOk());
  CHECK(v->dims == std::array<int64_t, 3>{4, 3, 2});
  CHECK(v->spacing == std::array<double, 3>{0.5, 0.75, 1.25});
  CHECK(v->origin == std::array<double, 3>{-3, 2, 10.5});
  CHECK(v->data == smallVoxels());
}

TEST_CASE("metaimage_io: .mhd with a relative data file, ElementSize, Origin and HeaderSize") {
  std::string keys = replacedOnce(kKeys, "ElementSpacing", "ElementSize");
  keys = replacedOnce(keys, "Offset", "Origin");
  keys += "HeaderSize = 5\nElementDataFile = data_hs.raw\n";
  writeText(scratchPath("hs.mhd"), keys);
  std::vector<uint8_t> raw = {9, 9, 9, 9, 9};
  const std::vector<uint8_t> voxels = smallVoxels();
  raw.insert(raw.end(), voxels.begin(), voxels.end());
  writeBytes(scratchPath("data_hs.raw"), raw);
  auto v = io::readMetaImage(scratchPath("hs.mhd"));
  INFO(v.status().toString());
  REQUIRE(v.isOk());
  CHECK(v->data == voxels);
  CHECK(v->origin == std::array<double, 3>{-3, 2, 10.5});
  // HeaderSize = -1: the voxels are the last bytes of the data file.
  writeText(scratchPath("hs.mhd"), replacedOnce(keys, "HeaderSize = 5", "HeaderSize = -1"));
  auto w = io::readMetaImage(scratchPath("hs.mhd"));
  REQUIRE(w.isOk());
  CHECK(w->data == voxels);
}

TEST_CASE("metaimage_io: MSB byte order and every ElementType") {
  struct Case {
    const char* name;
    lod::VoxelType type;
  };
  const Case cases[] = {{"MET_UCHAR", lod::VoxelType::kUInt8},  {"MET_CHAR", lod::VoxelType::kInt8},
                        {"MET_USHORT", lod::VoxelType::kUInt16}, {"MET_SHORT", lod::VoxelType::kInt16},
                        {"MET_UINT", lod::VoxelType::kUInt32},   {"MET_INT", lod::VoxelType::kInt32},
                        {"MET_FLOAT", lod::VoxelType::kFloat32}, {"MET_DOUBLE", lod::VoxelType::kFloat64}};
  for (const Case& c : cases) {
    for (const char* order_key : {"BinaryDataByteOrderMSB", "ElementByteOrderMSB"}) {
      INFO(c.name << " " << order_key);
      const lod::LabelVolume want = patternVolume(c.type, {4, 3, 2});
      std::vector<uint8_t> data = want.data;
      const size_t es = lod::voxelTypeSize(c.type);
      for (size_t off = 0; off < data.size(); off += es) {
        std::reverse(data.begin() + std::ptrdiff_t(off), data.begin() + std::ptrdiff_t(off + es));
      }
      std::string keys = replacedOnce(kKeys, "MET_UCHAR", c.name);
      keys = replacedOnce(keys, "BinaryDataByteOrderMSB = False\n", "");
      keys += std::string(order_key) + " = True\n";
      const std::string path = scratchPath("msb.mha");
      writeBytes(path, mhaFile(keys, data));
      auto v = io::readMetaImage(path);
      INFO(v.status().toString());
      REQUIRE(v.isOk());
      requireSameVolume(*v, want);
    }
  }
}

TEST_CASE("metaimage_io: compressed data with and without CompressedDataSize") {
  const std::vector<uint8_t> z = zlibBytes(smallVoxels());
  std::string keys = replacedOnce(kKeys, "CompressedData = False", "CompressedData = True");
  const std::string path = scratchPath("z.mha");
  writeBytes(path, mhaFile(keys, z));
  auto a = io::readMetaImage(path);
  INFO(a.status().toString());
  REQUIRE(a.isOk());
  CHECK(a->data == smallVoxels());
  writeBytes(path, mhaFile(keys + "CompressedDataSize = " + std::to_string(z.size()) + "\n", z));
  auto b = io::readMetaImage(path);
  REQUIRE(b.isOk());
  CHECK(b->data == smallVoxels());
}

TEST_CASE("metaimage_io: TransformMatrix triples are axis directions; backwards axes flip") {
  // i -> -x (flipped on read), j -> +y, k -> +z.
  std::string keys = replacedOnce(kKeys, "TransformMatrix = 1 0 0", "TransformMatrix = -1 0 0");
  const std::string path = scratchPath("tm.mha");
  writeBytes(path, mhaFile(keys, smallVoxels()));
  auto v = io::readMetaImage(path);
  REQUIRE(v.isOk());
  CHECK(v->origin[0] == Approx(-3 - 3 * 0.5));
  CHECK(v->direction[0] == Approx(1));
  CHECK(v->data[v->index(0, 0, 0)] == smallVoxels()[3]);
  // i -> +y, j -> +x (a permutation; no flip).
  keys = replacedOnce(kKeys, "TransformMatrix = 1 0 0 0 1 0", "TransformMatrix = 0 1 0 1 0 0");
  writeBytes(path, mhaFile(keys, smallVoxels()));
  auto p = io::readMetaImage(path);
  REQUIRE(p.isOk());
  CHECK(p->data == smallVoxels());
  CHECK(p->direction[3] == Approx(1));  // row y, column i
  CHECK(p->direction[1] == Approx(1));  // row x, column j
}

TEST_CASE("metaimage_io: empty file") {
  Status s = readBytesExpectingError({}, "empty.mha", readM);
  CHECK(s.code() == StatusCode::kTruncated);
}

TEST_CASE("metaimage_io: a binary file is not a MetaImage header") {
  std::vector<uint8_t> junk(300);
  for (size_t i = 0; i < junk.size(); ++i) junk[i] = uint8_t(i * 37 + 1);
  Status s = readBytesExpectingError(junk, "junk.mha", readM);
  CHECK(s.code() == StatusCode::kParseError);
  CHECK(mentions(s, "Key = Value"));
}

TEST_CASE("metaimage_io: header without ElementDataFile is truncated") {
  Status s = readTextExpectingError(kKeys, "noedf.mha", readM);
  CHECK(s.code() == StatusCode::kTruncated);
  CHECK(mentions(s, "ElementDataFile"));
}

TEST_CASE("metaimage_io: truncated LOCAL data, and a short .raw") {
  std::vector<uint8_t> b = mhaFile(kKeys, smallVoxels());
  b.pop_back();
  Status s = readBytesExpectingError(b, "short.mha", readM);
  CHECK(s.code() == StatusCode::kTruncated);
  CHECK(mentions(s, "voxel data"));
  writeText(scratchPath("short.mhd"), std::string(kKeys) + "ElementDataFile = short.raw\n");
  std::vector<uint8_t> raw = smallVoxels();
  raw.resize(10);
  writeBytes(scratchPath("short.raw"), raw);
  auto got = io::readMetaImage(scratchPath("short.mhd"));
  REQUIRE_FALSE(got.isOk());
  CHECK(got.status().code() == StatusCode::kTruncated);
  CHECK(mentions(got.status(), "short.raw"));
}

TEST_CASE("metaimage_io: missing data file names both files") {
  writeText(scratchPath("lost.mhd"), std::string(kKeys) + "ElementDataFile = lost.raw\n");
  auto got = io::readMetaImage(scratchPath("lost.mhd"));
  REQUIRE_FALSE(got.isOk());
  CHECK(got.status().code() == StatusCode::kIoError);
  CHECK(mentions(got.status(), scratchPath("lost.mhd")));
  CHECK(mentions(got.status(), "lost.raw"));
}

TEST_CASE("metaimage_io: every truncated prefix of a valid .mha (raw and compressed) is an error") {
  const lod::LabelVolume v = patternVolume(lod::VoxelType::kInt16, {3, 2, 2});
  REQUIRE(io::writeMetaImage(scratchPath("full.mha"), v, false).isOk());
  REQUIRE(io::writeMetaImage(scratchPath("fullz.mha"), v, true).isOk());
  requireEveryPrefixFails(readBytes(scratchPath("full.mha")), "prefix.mha", readM);
  requireEveryPrefixFails(readBytes(scratchPath("fullz.mha")), "prefixz.mha", readM);
  // And every prefix of an .mhd's .raw / .zraw.
  for (bool compressed : {false, true}) {
    REQUIRE(io::writeMetaImage(scratchPath("pre.mhd"), v, compressed).isOk());
    const std::string data = scratchPath(compressed ? "pre.zraw" : "pre.raw");
    const std::vector<uint8_t> full = readBytes(data);
    for (size_t n = 0; n < full.size(); ++n) {
      writeBytes(data, std::vector<uint8_t>(full.begin(), full.begin() + std::ptrdiff_t(n)));
      INFO("prefix " << n);
      REQUIRE_FALSE(io::readMetaImage(scratchPath("pre.mhd")).isOk());
    }
  }
}

TEST_CASE("metaimage_io: dims that overflow or exceed the data fail before allocating") {
  Status ovf = mhaError(replacedOnce(kKeys, "DimSize = 4 3 2", "DimSize = 4294967296 4294967296 4"),
                        "ovf.mha");
  CHECK(ovf.code() == StatusCode::kOutOfRange);
  Status big =
      mhaError(replacedOnce(kKeys, "DimSize = 4 3 2", "DimSize = 100000 100000 100"), "big.mha");
  CHECK(big.code() == StatusCode::kTruncated);
  std::string z = replacedOnce(kKeys, "DimSize = 4 3 2", "DimSize = 100000 100000 100");
  z = replacedOnce(z, "CompressedData = False", "CompressedData = True");
  Status zbig = readBytesExpectingError(mhaFile(z, zlibBytes(smallVoxels())), "zbig.mha", readM);
  CHECK(zbig.code() == StatusCode::kTruncated);
  CHECK(mentions(zbig, "DimSize"));
}

TEST_CASE("metaimage_io: corrupt compressed data and a CompressedDataSize past the end") {
  std::string z = replacedOnce(kKeys, "CompressedData = False", "CompressedData = True");
  std::vector<uint8_t> bad = zlibBytes(smallVoxels());
  bad[bad.size() / 2] ^= 0x5a;
  bad[2] ^= 0xff;
  CHECK_FALSE(readBytesExpectingError(mhaFile(z, bad), "corrupt.mha", readM).isOk());
  Status past = readBytesExpectingError(
      mhaFile(z + "CompressedDataSize = 100000\n", zlibBytes(smallVoxels())), "past.mha", readM);
  CHECK(past.code() == StatusCode::kTruncated);
  CHECK(mentions(past, "CompressedDataSize"));
  // Data that inflates to fewer bytes than DimSize announces.
  std::vector<uint8_t> fewer = smallVoxels();
  fewer.resize(20);
  Status few = readBytesExpectingError(mhaFile(z, zlibBytes(fewer)), "few.mha", readM);
  CHECK_FALSE(few.isOk());
}

TEST_CASE("metaimage_io: unsupported NDims, ObjectType, ElementType, channels, ASCII, lists") {
  Status nd = mhaError(replacedOnce(kKeys, "NDims = 3", "NDims = 2"), "nd.mha");
  CHECK(nd.code() == StatusCode::kUnsupported);
  CHECK(mentions(nd, "NDims"));
  Status ot = mhaError(replacedOnce(kKeys, "ObjectType = Image", "ObjectType = Mesh"), "ot.mha");
  CHECK(ot.code() == StatusCode::kUnsupported);
  CHECK(mentions(ot, "ObjectType"));
  Status et = mhaError(replacedOnce(kKeys, "MET_UCHAR", "MET_LONG_LONG"), "et.mha");
  CHECK(et.code() == StatusCode::kUnsupported);
  CHECK(mentions(et, "MET_LONG_LONG"));
  CHECK(mentions(et, "MET_DOUBLE"));
  Status ch = mhaError(std::string(kKeys) + "ElementNumberOfChannels = 3\n", "ch.mha");
  CHECK(ch.code() == StatusCode::kUnsupported);
  Status ascii = mhaError(replacedOnce(kKeys, "BinaryData = True", "BinaryData = False"), "a.mha");
  CHECK(ascii.code() == StatusCode::kUnsupported);
  writeText(scratchPath("list.mhd"), std::string(kKeys) + "ElementDataFile = slice%03d.raw 1 2 1\n");
  auto list = io::readMetaImage(scratchPath("list.mhd"));
  REQUIRE_FALSE(list.isOk());
  CHECK(list.status().code() == StatusCode::kUnsupported);
}

TEST_CASE("metaimage_io: missing and malformed required keys") {
  Status nodim = mhaError(replacedOnce(kKeys, "DimSize = 4 3 2\n", ""), "nodim.mha");
  CHECK(nodim.code() == StatusCode::kParseError);
  CHECK(mentions(nodim, "DimSize"));
  Status two = mhaError(replacedOnce(kKeys, "DimSize = 4 3 2", "DimSize = 4 3"), "two.mha");
  CHECK(two.code() == StatusCode::kParseError);
  CHECK(mentions(two, "DimSize"));
  Status zero = mhaError(replacedOnce(kKeys, "DimSize = 4 3 2", "DimSize = 4 0 2"), "zero.mha");
  CHECK(zero.code() == StatusCode::kParseError);
  Status notype = mhaError(replacedOnce(kKeys, "ElementType = MET_UCHAR\n", ""), "notype.mha");
  CHECK(notype.code() == StatusCode::kParseError);
  CHECK(mentions(notype, "ElementType"));
  Status boolean =
      mhaError(replacedOnce(kKeys, "CompressedData = False", "CompressedData = maybe"), "bool.mha");
  CHECK(boolean.code() == StatusCode::kParseError);
  CHECK(mentions(boolean, "CompressedData"));
  Status offset = mhaError(replacedOnce(kKeys, "Offset = -3 2 10.5", "Offset = -3 2 nan"), "o.mha");
  CHECK(offset.code() == StatusCode::kNonFinite);
  CHECK(mentions(offset, "Offset"));
}

TEST_CASE("metaimage_io: bad spacing (0, negative, NaN) names ElementSpacing") {
  for (const char* bad : {"0.5 0 1.25", "0.5 -0.75 1.25", "0.5 nan 1.25", "0.5 x 1.25"}) {
    INFO(bad);
    Status s = mhaError(replacedOnce(kKeys, "0.5 0.75 1.25", bad), "sp.mha");
    CHECK_FALSE(s.isOk());
    CHECK(mentions(s, "ElementSpacing"));
  }
}

TEST_CASE("metaimage_io: a float volume containing NaN names the first bad voxel") {
  lod::LabelVolume v = patternVolume(lod::VoxelType::kFloat32, {4, 3, 2});
  setVoxel(&v, v.index(2, 0, 1), -std::numeric_limits<double>::infinity());
  const std::string path = scratchPath("nan.mhd");
  REQUIRE(io::writeMetaImage(path, v).isOk());
  auto got = io::readMetaImage(path);
  REQUIRE_FALSE(got.isOk());
  CHECK(got.status().code() == StatusCode::kNonFinite);
  CHECK(mentions(got.status(), "voxel 14 (i=2, j=0, k=1) is infinite"));
}
