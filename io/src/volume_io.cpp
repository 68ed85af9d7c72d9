// Label volume I/O: dispatch by extension to the NIfTI-1, INRIA and MetaImage readers and
// writers, and the helpers they share (bounded gzip inflation, size checks, byte swapping,
// finite-value checks, and turning a voxel-to-world affine into origin + direction with every
// axis flipped to a positive step, as tetlod/io/volume_io.h describes).
#include "tetlod/io/volume_io.h"

#include <zlib.h>

#include <algorithm>
#include <cmath>

#include "volume_formats.h"

namespace tetlod::io {

namespace {
const char kSupported[] = ".nii, .nii.gz, .inr, .inr.gz, .mhd, .mha";

Status unsupportedExtension(const std::string& path, const std::string& ext) {
  std::string msg = path + ": unsupported label volume extension '" + ext +
                    "'; supported: " + kSupported;
  if (ext == ".hdr" || ext == ".img" || ext == ".hdr.gz" || ext == ".img.gz") {
    msg += " (Analyze / NIfTI .hdr/.img pairs are unsupported: convert to a single .nii)";
  }
  return Status(StatusCode::kUnsupported, msg);
}
}  // namespace

StatusOr<lod::LabelVolume> readLabelVolume(const std::string& path) {
  const std::string ext = detail::extensionOf(path);
  if (ext == ".nii" || ext == ".nii.gz") return readNifti(path);
  if (ext == ".inr" || ext == ".inr.gz") return readInr(path);
  if (ext == ".mhd" || ext == ".mha") return readMetaImage(path);
  return unsupportedExtension(path, ext);
}

Status writeLabelVolume(const std::string& path, const lod::LabelVolume& volume) {
  const std::string ext = detail::extensionOf(path);
  if (ext == ".nii" || ext == ".nii.gz") return writeNifti(path, volume);
  if (ext == ".inr" || ext == ".inr.gz") return writeInr(path, volume);
  if (ext == ".mhd" || ext == ".mha") return writeMetaImage(path, volume, false);
  return unsupportedExtension(path, ext);
}

}  // namespace tetlod::io

namespace tetlod::io::detail {

namespace {

/// Inflates at most `limit` bytes of a gzip stream (all members). A stream that ends early
/// yields what it holds (the caller's header parse reports the truncation); corrupt data is an
/// error.
StatusOr<std::vector<uint8_t>> inflatePrefix(const std::vector<uint8_t>& bytes,
                                             const std::string& path, size_t limit) {
  z_stream zs;
  std::memset(&zs, 0, sizeof zs);
  if (inflateInit2(&zs, 15 + 16) != Z_OK) {
    return Status(StatusCode::kInternal, path + ": zlib inflateInit2 failed");
  }
  std::vector<uint8_t> out(limit);
  size_t in_pos = 0, out_pos = 0;
  while (out_pos < limit && in_pos < bytes.size()) {
    size_t in_chunk = std::min<size_t>(bytes.size() - in_pos, 1u << 30);
    size_t out_chunk = std::min<size_t>(limit - out_pos, 1u << 30);
    zs.next_in = const_cast<Bytef*>(bytes.data() + in_pos);
    zs.avail_in = uInt(in_chunk);
    zs.next_out = out.data() + out_pos;
    zs.avail_out = uInt(out_chunk);
    int ret = inflate(&zs, Z_NO_FLUSH);
    in_pos += in_chunk - zs.avail_in;
    out_pos += out_chunk - zs.avail_out;
    if (ret == Z_STREAM_END) {
      if (nextGzipMember(bytes, &in_pos)) {
        inflateReset(&zs);
        continue;
      }
      break;
    }
    if (ret == Z_BUF_ERROR) break;  // input exhausted: a truncated stream
    if (ret != Z_OK) {
      Status corrupt = corruptGzip(path, in_pos, zs.msg);
      inflateEnd(&zs);
      return corrupt;
    }
  }
  inflateEnd(&zs);
  out.resize(out_pos);
  return out;
}

template <typename T>
Status firstNonFinite(const std::string& path, const lod::LabelVolume& v) {
  const size_t n = v.voxelCount();
  for (size_t idx = 0; idx < n; ++idx) {
    T value;
    std::memcpy(&value, v.data.data() + idx * sizeof(T), sizeof(T));
    if (!std::isfinite(value)) {
      const size_t nx = size_t(v.dims[0]), ny = size_t(v.dims[1]);
      return Status(StatusCode::kNonFinite,
                    path + ": voxel " + std::to_string(idx) + " (i=" + std::to_string(idx % nx) +
                        ", j=" + std::to_string(idx / nx % ny) + ", k=" +
                        std::to_string(idx / (nx * ny)) + ") is " +
                        (std::isnan(value) ? "NaN" : "infinite") + ", expected a finite " +
                        lod::voxelTypeName(v.type) + " label");
    }
  }
  return Status::ok();
}

std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

}  // namespace

StatusOr<std::vector<uint8_t>> readVolumeBytes(const std::string& path, size_t probe_size,
                                               const AnnouncedSizeFn& announced,
                                               std::string* name) {
  auto bytes = readFileBytes(path);
  if (!bytes) return bytes.status();
  *name = path;
  if (!isGzip(*bytes)) return bytes;
  *name = path + " (inflated)";
  auto prefix = inflatePrefix(*bytes, path, probe_size);
  if (!prefix) return prefix.status();
  auto total = announced(*prefix, *name);
  if (!total) return total.status();
  const uint64_t compressed = bytes->size();
  if (*total / kMaxDeflateRatio > compressed) {
    return Status(StatusCode::kTruncated,
                  path + ": the header announces " + std::to_string(*total) +
                      " bytes, more than a gzip stream of " + std::to_string(compressed) +
                      " bytes can hold (truncated file or corrupt dims)");
  }
  // Slack for trailing bytes some writers append after the data.
  const uint64_t cap = *total + (uint64_t(1) << 20);
  auto inflated = gunzip(*bytes, path, size_t(cap));
  if (!inflated) {
    if (inflated.status().code() == StatusCode::kInvalidArgument) {
      return Status(StatusCode::kParseError,
                    path + ": gzip data inflates to more than the " + std::to_string(*total) +
                        " bytes the header announces (plus 1 MiB of slack)");
    }
    return inflated.status();
  }
  return inflated;
}

std::string headerField(const std::string& name, size_t offset, std::string_view field) {
  return name + ": byte " + std::to_string(offset) + " (" + std::string(field) + ")";
}

Status voxelDataTruncated(const std::string& where, size_t file_size, uint64_t data_bytes,
                          const std::string& from, const std::array<int64_t, 3>& dims,
                          lod::VoxelType type) {
  return Status(StatusCode::kTruncated,
                where + ": file ends after " + std::to_string(file_size) + " bytes, expected " +
                    std::to_string(data_bytes) + " bytes of voxel data" + from + " (" +
                    std::to_string(dims[0]) + " x " + std::to_string(dims[1]) + " x " +
                    std::to_string(dims[2]) + " " + lod::voxelTypeName(type) + ")");
}

Status writeVolumeFile(const std::string& path, const std::vector<uint8_t>& bytes) {
  const std::string ext = extensionOf(path);
  if (ext.size() >= 3 && ext.compare(ext.size() - 3, 3, ".gz") == 0) {
    std::vector<uint8_t> gz = gzipCompress(bytes.data(), bytes.size());
    return writeFileAtomic(path, gz.data(), gz.size());
  }
  return writeFileAtomic(path, bytes.data(), bytes.size());
}

StatusOr<uint64_t> voxelDataBytes(const std::array<int64_t, 3>& dims, lod::VoxelType type,
                                  const std::string& where) {
  uint64_t total = lod::voxelTypeSize(type);
  for (int a = 0; a < 3; ++a) {
    if (dims[a] < 1) {
      return Status(StatusCode::kParseError, where + ": dimension " + std::to_string(a) + " is " +
                                                 std::to_string(dims[a]) + ", expected >= 1");
    }
    if (uint64_t(dims[a]) > (uint64_t(1) << 62) / total) {
      return Status(StatusCode::kOutOfRange,
                    where + ": dimensions " + std::to_string(dims[0]) + " x " +
                        std::to_string(dims[1]) + " x " + std::to_string(dims[2]) +
                        " overflow the voxel count");
    }
    total *= uint64_t(dims[a]);
  }
  if (total > uint64_t(SIZE_MAX) / 2) {
    return Status(StatusCode::kOutOfRange, where + ": volume of " + std::to_string(total) +
                                               " bytes is too large for this machine");
  }
  return total;
}

void byteSwapVoxels(std::vector<uint8_t>* data, size_t elem_size) {
  if (elem_size <= 1) return;
  for (size_t off = 0; off + elem_size <= data->size(); off += elem_size) {
    std::reverse(data->begin() + std::ptrdiff_t(off), data->begin() + std::ptrdiff_t(off + elem_size));
  }
}

Status checkSpacing(const std::array<double, 3>& spacing, const std::string& where) {
  for (int a = 0; a < 3; ++a) {
    if (!(std::isfinite(spacing[a]) && spacing[a] > 0)) {
      return Status(StatusCode::kParseError, where + ": spacing " + num(spacing[a]) +
                                                 " along axis " + std::to_string(a) +
                                                 ", expected a finite value > 0");
    }
  }
  return Status::ok();
}

Status checkFiniteVoxels(const std::string& path, const lod::LabelVolume& volume) {
  if (volume.type == lod::VoxelType::kFloat32) return firstNonFinite<float>(path, volume);
  if (volume.type == lod::VoxelType::kFloat64) return firstNonFinite<double>(path, volume);
  return Status::ok();
}

void flipAxis(lod::LabelVolume* v, int axis) {
  assert(axis >= 0 && axis < 3);
  const size_t es = lod::voxelTypeSize(v->type);
  const size_t nx = size_t(v->dims[0]), ny = size_t(v->dims[1]), nz = size_t(v->dims[2]);
  uint8_t* d = v->data.data();
  auto swapVoxels = [&](size_t a, size_t b) {
    std::swap_ranges(d + a * es, d + (a + 1) * es, d + b * es);
  };
  if (axis == 0) {
    for (size_t row = 0; row < ny * nz; ++row) {
      for (size_t i = 0; i < nx / 2; ++i) swapVoxels(row * nx + i, row * nx + nx - 1 - i);
    }
  } else if (axis == 1) {
    const size_t row_bytes = nx * es;
    for (size_t k = 0; k < nz; ++k) {
      for (size_t j = 0; j < ny / 2; ++j) {
        uint8_t* a = d + (k * ny + j) * row_bytes;
        uint8_t* b = d + (k * ny + ny - 1 - j) * row_bytes;
        std::swap_ranges(a, a + row_bytes, b);
      }
    }
  } else {
    const size_t slice_bytes = nx * ny * es;
    for (size_t k = 0; k < nz / 2; ++k) {
      uint8_t* a = d + k * slice_bytes;
      uint8_t* b = d + (nz - 1 - k) * slice_bytes;
      std::swap_ranges(a, a + slice_bytes, b);
    }
  }
}

Status applyVoxelToWorld(const double affine[3][4], const std::string& where,
                         lod::LabelVolume* volume) {
  double t[3] = {affine[0][3], affine[1][3], affine[2][3]};
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) {
      if (!std::isfinite(affine[r][c])) {
        return Status(StatusCode::kNonFinite, where + ": entry (" + std::to_string(r) + ", " +
                                                  std::to_string(c) +
                                                  ") of the voxel-to-world transform is " +
                                                  num(affine[r][c]) + ", expected a finite value");
      }
    }
  }
  for (int c = 0; c < 3; ++c) {
    double col[3] = {affine[0][c], affine[1][c], affine[2][c]};
    double norm = std::sqrt(col[0] * col[0] + col[1] * col[1] + col[2] * col[2]);
    if (!(norm > 0)) {
      return Status(StatusCode::kParseError,
                    where + ": the voxel-to-world transform has a zero column " +
                        std::to_string(c) + " (degenerate axis), expected a nonzero step");
    }
    int dominant = 0;
    for (int r = 1; r < 3; ++r) {
      if (std::fabs(col[r]) > std::fabs(col[dominant])) dominant = r;
    }
    if (col[dominant] < 0) {
      const double steps = double(volume->dims[size_t(c)] - 1);
      for (int r = 0; r < 3; ++r) {
        t[r] += steps * col[r];
        col[r] = -col[r];
      }
      flipAxis(volume, c);
    }
    for (int r = 0; r < 3; ++r) volume->direction[size_t(r * 3 + c)] = col[r] / norm;
  }
  for (int r = 0; r < 3; ++r) volume->origin[size_t(r)] = t[r];
  return Status::ok();
}

Status checkWritableVolume(const std::string& path, const lod::LabelVolume& v) {
  for (int a = 0; a < 3; ++a) {
    if (v.dims[a] < 1 || v.dims[a] > INT32_MAX) {
      return Status(StatusCode::kInvalidArgument,
                    path + ": cannot write a volume with dimension " + std::to_string(a) + " = " +
                        std::to_string(v.dims[a]) + ", expected 1..2147483647");
    }
  }
  auto bytes = voxelDataBytes(v.dims, v.type, path);
  if (!bytes) return Status(StatusCode::kInvalidArgument, bytes.status().message());
  if (v.data.size() != *bytes) {
    return Status(StatusCode::kInvalidArgument,
                  path + ": volume data holds " + std::to_string(v.data.size()) +
                      " bytes, expected " + std::to_string(*bytes) + " for " +
                      std::to_string(v.dims[0]) + " x " + std::to_string(v.dims[1]) + " x " +
                      std::to_string(v.dims[2]) + " " + lod::voxelTypeName(v.type) + " voxels");
  }
  Status spacing = checkSpacing(v.spacing, path);
  if (!spacing) return Status(StatusCode::kInvalidArgument, spacing.message());
  for (size_t i = 0; i < 3; ++i) {
    if (!std::isfinite(v.origin[i])) {
      return Status(StatusCode::kInvalidArgument, path + ": origin is not finite");
    }
  }
  for (size_t i = 0; i < 9; ++i) {
    if (!std::isfinite(v.direction[i])) {
      return Status(StatusCode::kInvalidArgument, path + ": direction is not finite");
    }
  }
  return Status::ok();
}

}  // namespace tetlod::io::detail
