// Tests of readNifti / writeNifti (io/src/nifti_io.cpp): headers built byte by byte in either
// byte order, the three geometry methods, and one test per way a file can be wrong.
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

/// The fields of a NIfTI-1 header that the reader looks at.
struct NiftiSpec {
  int32_t sizeof_hdr = 348;
  int16_t dim[8] = {3, 4, 3, 2, 1, 1, 1, 1};
  int16_t datatype = 2;
  int16_t bitpix = 8;
  float pixdim[8] = {1, 1, 1, 1, 1, 1, 1, 1};
  float vox_offset = 352;
  int16_t qform_code = 0;
  int16_t sform_code = 0;
  float quatern[3] = {0, 0, 0};
  float qoffset[3] = {0, 0, 0};
  float srow[3][4] = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}};
  char magic[4] = {'n', '+', '1', '\0'};
  bool big_endian = false;
};

template <typename T>
void putField(std::vector<uint8_t>* b, size_t off, T v, bool big_endian) {
  uint8_t raw[sizeof(T)];
  std::memcpy(raw, &v, sizeof(T));
  if (big_endian) std::reverse(raw, raw + sizeof(T));
  std::memcpy(b->data() + off, raw, sizeof(T));
}

/// A .nii file: header, 4 zero extension bytes, then `voxels` (native little-endian elements of
/// `elem_size` bytes, swapped when the spec is big-endian).
std::vector<uint8_t> niftiFile(const NiftiSpec& s, std::vector<uint8_t> voxels, size_t elem_size) {
  std::vector<uint8_t> b(352, 0);
  const bool be = s.big_endian;
  putField(&b, 0, s.sizeof_hdr, be);
  for (int i = 0; i < 8; ++i) putField(&b, 40 + 2 * size_t(i), s.dim[i], be);
  putField(&b, 70, s.datatype, be);
  putField(&b, 72, s.bitpix, be);
  for (int i = 0; i < 8; ++i) putField(&b, 76 + 4 * size_t(i), s.pixdim[i], be);
  putField(&b, 108, s.vox_offset, be);
  putField(&b, 252, s.qform_code, be);
  putField(&b, 254, s.sform_code, be);
  for (int i = 0; i < 3; ++i) {
    putField(&b, 256 + 4 * size_t(i), s.quatern[i], be);
    putField(&b, 268 + 4 * size_t(i), s.qoffset[i], be);
    for (int j = 0; j < 4; ++j) putField(&b, 280 + 16 * size_t(i) + 4 * size_t(j), s.srow[i][j], be);
  }
  std::memcpy(b.data() + 344, s.magic, 4);
  if (be && elem_size > 1) {
    for (size_t off = 0; off + elem_size <= voxels.size(); off += elem_size) {
      std::reverse(voxels.begin() + std::ptrdiff_t(off), voxels.begin() + std::ptrdiff_t(off + elem_size));
    }
  }
  if (s.vox_offset > 352) b.resize(size_t(s.vox_offset), 0);
  b.insert(b.end(), voxels.begin(), voxels.end());
  return b;
}

/// 4 x 3 x 2 uint8 voxels 0..23.
std::vector<uint8_t> smallVoxels() {
  std::vector<uint8_t> v(24);
  for (size_t i = 0; i < v.size(); ++i) v[i] = uint8_t(i);
  return v;
}

StatusOr<lod::LabelVolume> readNii(const std::string& path) { return io::readNifti(path); }

Status niftiError(const NiftiSpec& s, const std::string& name) {
  return readBytesExpectingError(niftiFile(s, smallVoxels(), 1), name, readNii);
}

}  // namespace

TEST_CASE("nifti_io: a minimal header without transforms reads as scaling only") {
  NiftiSpec s;
  s.pixdim[1] = 0.5f;
  s.pixdim[2] = 2.0f;
  s.pixdim[3] = 3.0f;
  const std::string path = scratchPath("min.nii");
  writeBytes(path, niftiFile(s, smallVoxels(), 1));
  auto v = io::readNifti(path);
  INFO(v.status().toString());
  REQUIRE(v.isOk());
  CHECK(v->dims == std::array<int64_t, 3>{4, 3, 2});
  CHECK(v->spacing == std::array<double, 3>{0.5, 2.0, 3.0});
  CHECK(v->origin == std::array<double, 3>{0, 0, 0});
  CHECK(v->data == smallVoxels());
}

TEST_CASE("nifti_io: big-endian files of every datatype read like little-endian ones") {
  struct Case {
    int16_t code;
    lod::VoxelType type;
  };
  const Case cases[] = {{2, lod::VoxelType::kUInt8},    {256, lod::VoxelType::kInt8},
                        {4, lod::VoxelType::kInt16},    {512, lod::VoxelType::kUInt16},
                        {8, lod::VoxelType::kInt32},    {768, lod::VoxelType::kUInt32},
                        {16, lod::VoxelType::kFloat32}, {64, lod::VoxelType::kFloat64}};
  for (const Case& c : cases) {
    for (bool be : {false, true}) {
      INFO(lod::voxelTypeName(c.type) << (be ? " big-endian" : " little-endian"));
      const lod::LabelVolume want = patternVolume(c.type, {4, 3, 2});
      NiftiSpec s;
      s.big_endian = be;
      s.datatype = c.code;
      s.bitpix = int16_t(8 * lod::voxelTypeSize(c.type));
      s.sform_code = 1;
      s.pixdim[1] = 0.5f, s.pixdim[2] = 0.75f, s.pixdim[3] = 1.25f;
      s.srow[0][0] = 0.5f, s.srow[1][1] = 0.75f, s.srow[2][2] = 1.25f;
      s.srow[0][3] = -3.0f, s.srow[1][3] = 2.0f, s.srow[2][3] = 10.5f;
      const std::string path = scratchPath(be ? "be.nii" : "le.nii");
      writeBytes(path, niftiFile(s, want.data, lod::voxelTypeSize(c.type)));
      auto v = io::readNifti(path);
      INFO(v.status().toString());
      REQUIRE(v.isOk());
      requireSameVolume(*v, want);
    }
  }
}

TEST_CASE("nifti_io: the qform quaternion and qfac give origin, direction and flips") {
  // Rotation by 90 degrees about z: quaternion (a, b, c, d) = (cos 45, 0, 0, sin 45).
  // Step of i = +0.5 y, step of j = -2 x (backwards: flipped), step of k = +3 z * qfac.
  NiftiSpec s;
  s.qform_code = 1;
  s.quatern[2] = float(std::sqrt(0.5));
  s.qoffset[0] = 10, s.qoffset[1] = 20, s.qoffset[2] = 30;
  s.pixdim[1] = 0.5f, s.pixdim[2] = 2.0f, s.pixdim[3] = 3.0f;
  const std::string path = scratchPath("q.nii");
  writeBytes(path, niftiFile(s, smallVoxels(), 1));
  auto v = io::readNifti(path);
  INFO(v.status().toString());
  REQUIRE(v.isOk());
  CHECK(v->spacing == std::array<double, 3>{0.5, 2.0, 3.0});
  CHECK(v->origin[0] == Approx(10 - 2 * 2.0));
  CHECK(v->origin[1] == Approx(20));
  CHECK(v->origin[2] == Approx(30));
  const std::array<double, 9> want{0, 1, 0, 1, 0, 0, 0, 0, 1};
  for (size_t a = 0; a < 9; ++a) CHECK(v->direction[a] == Approx(want[a]).margin(1e-6));
  for (int64_t k = 0; k < 2; ++k) {
    for (int64_t j = 0; j < 3; ++j) {
      for (int64_t i = 0; i < 4; ++i) {
        CHECK(v->data[v->index(i, j, k)] == uint8_t(i + 4 * (2 - j) + 12 * k));
      }
    }
  }
  // qfac = -1 reverses k: origin moves to the last slice, slices are reversed.
  s.pixdim[0] = -1;
  writeBytes(path, niftiFile(s, smallVoxels(), 1));
  auto f = io::readNifti(path);
  REQUIRE(f.isOk());
  CHECK(f->origin[2] == Approx(30 - 3.0));
  CHECK(f->data[f->index(0, 0, 0)] == uint8_t(4 * 2 + 12));
  // sform_code > 0 takes precedence over the qform.
  s.sform_code = 2;
  s.srow[0][3] = 1, s.srow[1][3] = 2, s.srow[2][3] = 3;
  writeBytes(path, niftiFile(s, smallVoxels(), 1));
  auto g = io::readNifti(path);
  REQUIRE(g.isOk());
  CHECK(g->origin == std::array<double, 3>{1, 2, 3});
  CHECK(g->data == smallVoxels());
}

TEST_CASE("nifti_io: writer sets sform and qform consistently, also for an improper direction") {
  lod::LabelVolume v = patternVolume(lod::VoxelType::kUInt8);
  v.direction = {1, 0, 0, 0, 1, 0, 0, 0, -1};  // k backwards: det -1, stored with qfac -1
  v.origin = {1, 2, 30};
  const std::string path = scratchPath("improper.nii");
  REQUIRE(io::writeNifti(path, v).isOk());
  auto from_sform = io::readNifti(path);
  REQUIRE(from_sform.isOk());
  std::vector<uint8_t> bytes = readBytes(path);
  bytes[254] = 0, bytes[255] = 0;  // sform_code = 0: the qform alone must say the same
  writeBytes(path, bytes);
  auto from_qform = io::readNifti(path);
  REQUIRE(from_qform.isOk());
  requireSameVolume(*from_qform, *from_sform);
  CHECK(from_sform->origin[2] == Approx(30 - 2 * 1.25));
  CHECK(from_sform->direction[8] == Approx(1.0));
}

TEST_CASE("nifti_io: dim[0] = 4 with dim[4] = 1 is a 3D volume") {
  NiftiSpec s;
  s.dim[0] = 4;
  const std::string path = scratchPath("d4.nii");
  writeBytes(path, niftiFile(s, smallVoxels(), 1));
  auto v = io::readNifti(path);
  REQUIRE(v.isOk());
  CHECK(v->dims == std::array<int64_t, 3>{4, 3, 2});
}

TEST_CASE("nifti_io: extensions between the header and vox_offset are skipped") {
  NiftiSpec s;
  s.vox_offset = 400;
  const std::string path = scratchPath("ext.nii");
  writeBytes(path, niftiFile(s, smallVoxels(), 1));
  auto v = io::readNifti(path);
  REQUIRE(v.isOk());
  CHECK(v->data == smallVoxels());
}

TEST_CASE("nifti_io: empty file") {
  Status s = readBytesExpectingError({}, "empty.nii", readNii);
  CHECK(s.code() == StatusCode::kTruncated);
  CHECK(mentions(s, "empty"));
}

TEST_CASE("nifti_io: wrong sizeof_hdr is not a NIfTI-1 file") {
  NiftiSpec s;
  s.sizeof_hdr = 123;
  Status st = niftiError(s, "sizeof.nii");
  CHECK(st.code() == StatusCode::kParseError);
  CHECK(mentions(st, "sizeof_hdr"));
  CHECK(mentions(st, "348"));
}

TEST_CASE("nifti_io: NIfTI-2 is unsupported") {
  NiftiSpec s;
  s.sizeof_hdr = 540;
  Status st = niftiError(s, "n2.nii");
  CHECK(st.code() == StatusCode::kUnsupported);
  CHECK(mentions(st, "NIfTI-2"));
}

TEST_CASE("nifti_io: wrong magic") {
  NiftiSpec s;
  std::memcpy(s.magic, "abc", 4);
  Status st = niftiError(s, "magic.nii");
  CHECK(st.code() == StatusCode::kParseError);
  CHECK(mentions(st, "byte 344"));
  CHECK(mentions(st, "n+1"));
}

TEST_CASE("nifti_io: ni1 magic (.hdr/.img pair) is unsupported") {
  NiftiSpec s;
  std::memcpy(s.magic, "ni1", 4);
  Status st = niftiError(s, "pair.nii");
  CHECK(st.code() == StatusCode::kUnsupported);
  CHECK(mentions(st, ".hdr/.img pairs are unsupported"));
}

TEST_CASE("nifti_io: truncated header") {
  std::vector<uint8_t> b = niftiFile(NiftiSpec(), smallVoxels(), 1);
  b.resize(200);
  Status st = readBytesExpectingError(b, "short.nii", readNii);
  CHECK(st.code() == StatusCode::kTruncated);
  CHECK(mentions(st, "header"));
}

TEST_CASE("nifti_io: truncated data") {
  std::vector<uint8_t> b = niftiFile(NiftiSpec(), smallVoxels(), 1);
  b.pop_back();
  Status st = readBytesExpectingError(b, "trunc.nii", readNii);
  CHECK(st.code() == StatusCode::kTruncated);
  CHECK(mentions(st, "vox_offset 352"));
}

TEST_CASE("nifti_io: every truncated prefix of a valid .nii and .nii.gz is an error") {
  lod::LabelVolume v = patternVolume(lod::VoxelType::kInt16, {3, 2, 2});
  REQUIRE(io::writeNifti(scratchPath("full.nii"), v).isOk());
  REQUIRE(io::writeNifti(scratchPath("full.nii.gz"), v).isOk());
  requireEveryPrefixFails(readBytes(scratchPath("full.nii")), "prefix.nii", readNii);
  requireEveryPrefixFails(readBytes(scratchPath("full.nii.gz")), "prefix.nii.gz", readNii);
}

TEST_CASE("nifti_io: dims far beyond the bytes present fail before allocating") {
  NiftiSpec s;
  s.dim[1] = s.dim[2] = s.dim[3] = 32767;
  s.datatype = 64;
  s.bitpix = 64;  // 32767^3 doubles = 281 TB
  Status st = niftiError(s, "huge.nii");
  CHECK(st.code() == StatusCode::kTruncated);
  // The same header gzipped: rejected from the compressed size, without inflating.
  Status gz = readBytesExpectingError(gzipBytes(niftiFile(s, smallVoxels(), 1)), "huge.nii.gz",
                                      readNii);
  CHECK(gz.code() == StatusCode::kTruncated);
  CHECK(mentions(gz, "announces"));
}

TEST_CASE("nifti_io: gzip data longer than the header announces is rejected") {
  std::vector<uint8_t> b = niftiFile(NiftiSpec(), smallVoxels(), 1);
  b.resize(b.size() + (3 << 20), 0);  // 3 MiB of zeros after 24 voxels
  Status st = readBytesExpectingError(gzipBytes(b), "long.nii.gz", readNii);
  CHECK(st.code() == StatusCode::kParseError);
  CHECK(mentions(st, "announces"));
}

TEST_CASE("nifti_io: zero and negative dims") {
  NiftiSpec s;
  s.dim[2] = 0;
  Status st = niftiError(s, "dim0.nii");
  CHECK(st.code() == StatusCode::kParseError);
  CHECK(mentions(st, "dim[2]"));
  s.dim[2] = -3;
  CHECK(niftiError(s, "dimneg.nii").code() == StatusCode::kParseError);
}

TEST_CASE("nifti_io: unsupported datatype names the code") {
  NiftiSpec s;
  s.datatype = 128;  // RGB24
  s.bitpix = 24;
  Status st = niftiError(s, "rgb.nii");
  CHECK(st.code() == StatusCode::kUnsupported);
  CHECK(mentions(st, "datatype 128"));
}

TEST_CASE("nifti_io: bitpix that disagrees with the datatype") {
  NiftiSpec s;
  s.bitpix = 16;
  Status st = niftiError(s, "bitpix.nii");
  CHECK(st.code() == StatusCode::kParseError);
  CHECK(mentions(st, "bitpix"));
}

TEST_CASE("nifti_io: 2D, 4D and 5D images are unsupported") {
  NiftiSpec s;
  s.dim[0] = 2;
  CHECK(niftiError(s, "d2.nii").code() == StatusCode::kUnsupported);
  s.dim[0] = 4;
  s.dim[4] = 2;
  Status st = niftiError(s, "d4.nii");
  CHECK(st.code() == StatusCode::kUnsupported);
  CHECK(mentions(st, "dim[4] = 2"));
  s.dim[0] = 9;
  CHECK(niftiError(s, "d9.nii").code() == StatusCode::kParseError);
}

TEST_CASE("nifti_io: bad spacing (0, NaN, infinite) is rejected naming pixdim") {
  for (float bad : {0.0f, std::numeric_limits<float>::quiet_NaN(),
                    std::numeric_limits<float>::infinity()}) {
    NiftiSpec s;
    s.pixdim[2] = bad;
    Status st = niftiError(s, "spacing.nii");
    CHECK(st.code() == StatusCode::kParseError);
    CHECK(mentions(st, "pixdim"));
  }
  // Negative pixdim is taken as its absolute value (the transform carries the sign).
  NiftiSpec s;
  s.pixdim[1] = -2.0f;
  const std::string path = scratchPath("negpix.nii");
  writeBytes(path, niftiFile(s, smallVoxels(), 1));
  auto v = io::readNifti(path);
  REQUIRE(v.isOk());
  CHECK(v->spacing[0] == 2.0);
}

TEST_CASE("nifti_io: bad vox_offset") {
  for (float bad : {100.0f, 352.5f, std::numeric_limits<float>::quiet_NaN()}) {
    NiftiSpec s;
    s.vox_offset = bad;
    std::vector<uint8_t> b = niftiFile(NiftiSpec(), smallVoxels(), 1);
    putField(&b, 108, bad, false);
    Status st = readBytesExpectingError(b, "voxoff.nii", readNii);
    CHECK(st.code() == StatusCode::kParseError);
    CHECK(mentions(st, "vox_offset"));
  }
}

TEST_CASE("nifti_io: non-finite sform entries are rejected") {
  NiftiSpec s;
  s.sform_code = 1;
  s.srow[1][3] = std::numeric_limits<float>::infinity();
  Status st = niftiError(s, "sform.nii");
  CHECK(st.code() == StatusCode::kNonFinite);
  CHECK(mentions(st, "srow"));
  NiftiSpec z;
  z.sform_code = 1;
  z.srow[2][2] = 0;
  CHECK(niftiError(z, "sform0.nii").code() == StatusCode::kParseError);
}

TEST_CASE("nifti_io: a float32 volume containing NaN names the first bad voxel") {
  lod::LabelVolume v = patternVolume(lod::VoxelType::kFloat32, {4, 3, 2});
  setVoxel(&v, v.index(1, 2, 1), std::nan(""));
  setVoxel(&v, v.index(3, 2, 1), std::numeric_limits<double>::infinity());
  NiftiSpec s;
  s.datatype = 16;
  s.bitpix = 32;
  Status st = readBytesExpectingError(niftiFile(s, v.data, 4), "nan.nii", readNii);
  CHECK(st.code() == StatusCode::kNonFinite);
  CHECK(mentions(st, "voxel 21 (i=1, j=2, k=1)"));
  CHECK(mentions(st, "NaN"));
}

TEST_CASE("nifti_io: writer rejects dims beyond int16") {
  lod::LabelVolume v;
  v.dims = {40000, 1, 1};
  v.data.assign(40000, 0);
  Status s = io::writeNifti(scratchPath("wide.nii"), v);
  CHECK(s.code() == StatusCode::kInvalidArgument);
  CHECK_FALSE(fileExists(scratchPath("wide.nii")));
}
