// Helpers shared by the label volume tests (volume_io, nifti_io, inr_io, metaimage_io):
// pattern volumes of every voxel type, a volume comparison, gzip, and the truncated-prefix check.
#pragma once

#include <zlib.h>

#include <array>
#include <catch2/catch.hpp>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include "tetlod/io/volume_io.h"
#include "tetlod/lod/label_volume.h"
#include "test_support.h"

namespace tetlod::test::volumes {

inline const std::vector<lod::VoxelType>& allVoxelTypes() {
  static const std::vector<lod::VoxelType> types = {
      lod::VoxelType::kUInt8,  lod::VoxelType::kInt8,  lod::VoxelType::kUInt16,
      lod::VoxelType::kInt16,  lod::VoxelType::kUInt32, lod::VoxelType::kInt32,
      lod::VoxelType::kFloat32, lod::VoxelType::kFloat64};
  return types;
}

inline bool isSigned(lod::VoxelType t) {
  return t == lod::VoxelType::kInt8 || t == lod::VoxelType::kInt16 ||
         t == lod::VoxelType::kInt32 || t == lod::VoxelType::kFloat32 ||
         t == lod::VoxelType::kFloat64;
}

/// Stores `value` (converted to the volume's type) at voxel `idx`.
inline void setVoxel(lod::LabelVolume* v, size_t idx, double value) {
  uint8_t* p = v->data.data() + idx * lod::voxelTypeSize(v->type);
  auto store = [p](auto x) { std::memcpy(p, &x, sizeof x); };
  switch (v->type) {
    case lod::VoxelType::kUInt8: store(uint8_t(value)); break;
    case lod::VoxelType::kInt8: store(int8_t(value)); break;
    case lod::VoxelType::kUInt16: store(uint16_t(value)); break;
    case lod::VoxelType::kInt16: store(int16_t(value)); break;
    case lod::VoxelType::kUInt32: store(uint32_t(value)); break;
    case lod::VoxelType::kInt32: store(int32_t(value)); break;
    case lod::VoxelType::kFloat32: store(float(value)); break;
    case lod::VoxelType::kFloat64: store(double(value)); break;
  }
}

/// Value of the pattern at (i, j, k): i + 7 j + 35 k, minus 50 for signed types (so negative
/// values occur), plus 0.25 for float types, times a type-wide factor so that the high bytes of
/// 16/32-bit types are exercised.
inline double patternValue(lod::VoxelType t, int64_t i, int64_t j, int64_t k) {
  double v = double(i + 7 * j + 35 * k);
  if (isSigned(t)) v -= 50;
  switch (t) {
    case lod::VoxelType::kUInt16:
    case lod::VoxelType::kInt16: v *= 257; break;
    case lod::VoxelType::kUInt32:
    case lod::VoxelType::kInt32: v *= 16777259; break;
    case lod::VoxelType::kFloat32:
    case lod::VoxelType::kFloat64: v += 0.25; break;
    default: break;
  }
  return v;
}

/// A dims volume of `type` holding patternValue, with float-exact, non-trivial geometry.
inline lod::LabelVolume patternVolume(lod::VoxelType type,
                                      std::array<int64_t, 3> dims = {7, 5, 3}) {
  lod::LabelVolume v;
  v.dims = dims;
  v.type = type;
  v.spacing = {0.5, 0.75, 1.25};
  v.origin = {-3.0, 2.0, 10.5};
  v.data.assign(v.voxelCount() * lod::voxelTypeSize(type), 0);
  for (int64_t k = 0; k < dims[2]; ++k) {
    for (int64_t j = 0; j < dims[1]; ++j) {
      for (int64_t i = 0; i < dims[0]; ++i) {
        // Pattern values exceed int8/uint8 on large dims: wrap them as the cast does.
        double value = patternValue(type, i, j, k);
        if (type == lod::VoxelType::kUInt8) value = double(int64_t(value) % 256);
        if (type == lod::VoxelType::kInt8) value = double(int64_t(value) % 128);
        setVoxel(&v, v.index(i, j, k), value);
      }
    }
  }
  return v;
}

/// Same dims, type, spacing, origin, direction and identical voxel bytes.
inline void requireSameVolume(const lod::LabelVolume& got, const lod::LabelVolume& want) {
  REQUIRE(got.dims == want.dims);
  REQUIRE(got.type == want.type);
  for (size_t a = 0; a < 3; ++a) {
    CHECK(got.spacing[a] == Approx(want.spacing[a]).epsilon(1e-12));
    CHECK(got.origin[a] == Approx(want.origin[a]).epsilon(1e-12).margin(1e-12));
  }
  for (size_t a = 0; a < 9; ++a) CHECK(got.direction[a] == Approx(want.direction[a]).margin(1e-6));
  REQUIRE(got.data.size() == want.data.size());
  REQUIRE(got.data == want.data);
}

inline std::vector<uint8_t> gzipBytes(const std::vector<uint8_t>& in) {
  z_stream zs;
  std::memset(&zs, 0, sizeof zs);
  deflateInit2(&zs, 6, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY);
  std::vector<uint8_t> out(deflateBound(&zs, uLong(in.size())) + 64);
  zs.next_in = const_cast<Bytef*>(in.data());
  zs.avail_in = uInt(in.size());
  zs.next_out = out.data();
  zs.avail_out = uInt(out.size());
  deflate(&zs, Z_FINISH);
  out.resize(zs.total_out);
  deflateEnd(&zs);
  return out;
}

inline std::vector<uint8_t> zlibBytes(const std::vector<uint8_t>& in) {
  uLongf size = compressBound(uLong(in.size()));
  std::vector<uint8_t> out(size);
  compress2(out.data(), &size, in.data(), uLong(in.size()), 6);
  out.resize(size);
  return out;
}

using Reader = std::function<StatusOr<lod::LabelVolume>(const std::string&)>;

/// Writes `bytes` to scratch file `name`, reads it, and requires a failure whose message names
/// the file. Returns the status for further checks.
inline Status readBytesExpectingError(const std::vector<uint8_t>& bytes, const std::string& name,
                                      const Reader& read) {
  const std::string path = scratchPath(name);
  writeBytes(path, bytes);
  auto got = read(path);
  REQUIRE_FALSE(got.isOk());
  INFO(got.status().toString());
  CHECK(got.status().message().find(path) != std::string::npos);
  return got.status();
}

inline Status readTextExpectingError(const std::string& text, const std::string& name,
                                     const Reader& read) {
  return readBytesExpectingError(std::vector<uint8_t>(text.begin(), text.end()), name, read);
}

/// Every strict prefix of a valid file must be rejected (never crash, never succeed).
inline void requireEveryPrefixFails(const std::vector<uint8_t>& bytes, const std::string& name,
                                    const Reader& read) {
  const std::string path = scratchPath(name);
  for (size_t n = 0; n < bytes.size(); ++n) {
    writeBytes(path, std::vector<uint8_t>(bytes.begin(), bytes.begin() + std::ptrdiff_t(n)));
    auto got = read(path);
    INFO("prefix of " << n << " of " << bytes.size() << " bytes");
    REQUIRE_FALSE(got.isOk());
    REQUIRE(got.status().message().find(path) != std::string::npos);
  }
}

/// True when `message` contains `part` (for CHECKs with a readable failure).
inline bool mentions(const Status& s, const std::string& part) {
  return s.message().find(part) != std::string::npos;
}

}  // namespace tetlod::test::volumes
