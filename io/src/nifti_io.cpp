// NIfTI-1 single-file (.nii, .nii.gz) label volume reader and writer.
// Format: the NIfTI-1 header (nifti1.h, NIfTI DFWG 2004): 348-byte header whose sizeof_hdr
// field (348) also tells the byte order, magic "n+1\0", dim/datatype/bitpix/pixdim, vox_offset,
// then the voxels. Geometry follows the standard's three methods: sform (srow_x/y/z) when
// sform_code > 0, else qform (quaternion b, c, d with a = sqrt(1 - b^2 - c^2 - d^2), qfac =
// pixdim[0], offsets qoffset_x/y/z) when qform_code > 0, else pixdim scaling only.
#include <cmath>
#include <cstring>

#include "tetlod/io/volume_io.h"
#include "volume_formats.h"

namespace tetlod::io {

namespace {

using detail::ByteCursor;

constexpr size_t kHeaderSize = 348;
constexpr size_t kVoxOffset = 352;  // header + 4-byte extension flag

// Byte offsets of the header fields we use.
constexpr size_t kDimOff = 40, kDatatypeOff = 70, kBitpixOff = 72, kPixdimOff = 76,
                 kVoxOffsetOff = 108, kSclSlopeOff = 112, kSclInterOff = 116, kXyztUnitsOff = 123,
                 kQformCodeOff = 252, kSformCodeOff = 254, kQuaternOff = 256, kQoffsetOff = 268,
                 kSrowOff = 280, kMagicOff = 344;

struct NiftiHeader {
  bool big_endian = false;
  int16_t dim[8] = {};
  int16_t datatype = 0;
  int16_t bitpix = 0;
  float pixdim[8] = {};
  float vox_offset = 0;
  int16_t qform_code = 0;
  int16_t sform_code = 0;
  float quatern[3] = {};
  float qoffset[3] = {};
  float srow[3][4] = {};
  lod::VoxelType type = lod::VoxelType::kUInt8;
  std::array<int64_t, 3> dims{0, 0, 0};
  uint64_t data_offset = 0;
  uint64_t data_bytes = 0;
};

std::string at(const std::string& name, size_t offset, const char* field) {
  return detail::headerField(name, offset, field);
}

bool datatypeToVoxelType(int code, lod::VoxelType* type) {
  switch (code) {
    case 2: *type = lod::VoxelType::kUInt8; return true;
    case 4: *type = lod::VoxelType::kInt16; return true;
    case 8: *type = lod::VoxelType::kInt32; return true;
    case 16: *type = lod::VoxelType::kFloat32; return true;
    case 64: *type = lod::VoxelType::kFloat64; return true;
    case 256: *type = lod::VoxelType::kInt8; return true;
    case 512: *type = lod::VoxelType::kUInt16; return true;
    case 768: *type = lod::VoxelType::kUInt32; return true;
    default: return false;
  }
}

int16_t voxelTypeToDatatype(lod::VoxelType type) {
  switch (type) {
    case lod::VoxelType::kUInt8: return 2;
    case lod::VoxelType::kInt16: return 4;
    case lod::VoxelType::kInt32: return 8;
    case lod::VoxelType::kFloat32: return 16;
    case lod::VoxelType::kFloat64: return 64;
    case lod::VoxelType::kInt8: return 256;
    case lod::VoxelType::kUInt16: return 512;
    case lod::VoxelType::kUInt32: return 768;
  }
  return 0;
}

template <typename T>
T get(const std::vector<uint8_t>& b, size_t off, bool big_endian) {
  ByteCursor c(b.data(), b.size(), "");
  T v{};
  c.seek(off);
  c.readValue(&v, big_endian);
  return v;
}

/// Parses and checks the 348-byte header (everything but the presence of the voxel data).
Status parseHeader(const std::vector<uint8_t>& b, const std::string& name, NiftiHeader* h) {
  if (b.empty()) {
    return Status(StatusCode::kTruncated, name + ": empty file, expected a NIfTI-1 header");
  }
  if (b.size() < 4) {
    return Status(StatusCode::kTruncated, at(name, 0, "sizeof_hdr") + ": file ends after " +
                                              std::to_string(b.size()) +
                                              " bytes, expected the 348-byte NIfTI-1 header");
  }
  const int32_t le = get<int32_t>(b, 0, false), be = get<int32_t>(b, 0, true);
  if (le == 540 || be == 540) {
    return Status(StatusCode::kUnsupported,
                  at(name, 0, "sizeof_hdr") + ": NIfTI-2 header (540), only NIfTI-1 is supported");
  }
  if (le != int32_t(kHeaderSize) && be != int32_t(kHeaderSize)) {
    return Status(StatusCode::kParseError, at(name, 0, "sizeof_hdr") + ": value " +
                                               std::to_string(le) +
                                               ", expected 348 (not a NIfTI-1 file)");
  }
  h->big_endian = le != int32_t(kHeaderSize);
  if (b.size() < kHeaderSize) {
    return Status(StatusCode::kTruncated, name + ": byte " + std::to_string(b.size()) +
                                              ": file ends inside the header, expected 348 bytes");
  }
  const bool bigE = h->big_endian;
  const char* magic = reinterpret_cast<const char*>(b.data() + kMagicOff);
  if (std::memcmp(magic, "ni1\0", 4) == 0) {
    return Status(StatusCode::kUnsupported,
                  at(name, kMagicOff, "magic") +
                      ": \"ni1\" marks a .hdr/.img pair; .hdr/.img pairs are unsupported, "
                      "expected a single-file NIfTI-1 (\"n+1\")");
  }
  if (std::memcmp(magic, "n+1\0", 4) != 0) {
    std::string shown;
    for (int i = 0; i < 4; ++i) {
      unsigned char c = static_cast<unsigned char>(magic[i]);
      if (c >= 32 && c < 127) {
        shown += char(c);
      } else {
        char buf[8];
        std::snprintf(buf, sizeof buf, "\\x%02x", c);
        shown += buf;
      }
    }
    return Status(StatusCode::kParseError,
                  at(name, kMagicOff, "magic") + ": \"" + shown + "\", expected \"n+1\\0\"");
  }
  for (int i = 0; i < 8; ++i) h->dim[i] = get<int16_t>(b, kDimOff + 2 * size_t(i), bigE);
  for (int i = 0; i < 8; ++i) h->pixdim[i] = get<float>(b, kPixdimOff + 4 * size_t(i), bigE);
  h->datatype = get<int16_t>(b, kDatatypeOff, bigE);
  h->bitpix = get<int16_t>(b, kBitpixOff, bigE);
  h->vox_offset = get<float>(b, kVoxOffsetOff, bigE);
  h->qform_code = get<int16_t>(b, kQformCodeOff, bigE);
  h->sform_code = get<int16_t>(b, kSformCodeOff, bigE);
  for (int i = 0; i < 3; ++i) {
    h->quatern[i] = get<float>(b, kQuaternOff + 4 * size_t(i), bigE);
    h->qoffset[i] = get<float>(b, kQoffsetOff + 4 * size_t(i), bigE);
    for (int j = 0; j < 4; ++j) {
      h->srow[i][j] = get<float>(b, kSrowOff + 16 * size_t(i) + 4 * size_t(j), bigE);
    }
  }

  const int ndim = h->dim[0];
  if (ndim < 1 || ndim > 7) {
    return Status(StatusCode::kParseError, at(name, kDimOff, "dim[0]") + ": " +
                                               std::to_string(ndim) + ", expected 1..7");
  }
  if (!(ndim == 3 || (ndim == 4 && h->dim[4] == 1))) {
    return Status(StatusCode::kUnsupported,
                  at(name, kDimOff, "dim[0]") + ": a " + std::to_string(ndim) +
                      "-dimensional image" +
                      (ndim == 4 ? " with dim[4] = " + std::to_string(h->dim[4]) : std::string()) +
                      ", expected 3 (or 4 with dim[4] = 1)");
  }
  for (int a = 0; a < 3; ++a) {
    if (h->dim[a + 1] < 1) {
      return Status(StatusCode::kParseError,
                    at(name, kDimOff + 2 * size_t(a + 1), "dim") + ": dim[" +
                        std::to_string(a + 1) + "] = " + std::to_string(h->dim[a + 1]) +
                        ", expected >= 1");
    }
    h->dims[size_t(a)] = h->dim[a + 1];
  }
  if (!datatypeToVoxelType(h->datatype, &h->type)) {
    return Status(StatusCode::kUnsupported,
                  at(name, kDatatypeOff, "datatype") + ": NIfTI datatype " +
                      std::to_string(h->datatype) +
                      ", expected one of 2 (uint8), 256 (int8), 4 (int16), 512 (uint16), "
                      "8 (int32), 768 (uint32), 16 (float32), 64 (float64)");
  }
  if (h->bitpix != int(8 * lod::voxelTypeSize(h->type))) {
    return Status(StatusCode::kParseError,
                  at(name, kBitpixOff, "bitpix") + ": " + std::to_string(h->bitpix) +
                      ", expected " + std::to_string(8 * lod::voxelTypeSize(h->type)) +
                      " for datatype " + lod::voxelTypeName(h->type));
  }
  std::array<double, 3> spacing{std::fabs(double(h->pixdim[1])), std::fabs(double(h->pixdim[2])),
                                std::fabs(double(h->pixdim[3]))};
  TETLOD_RETURN_IF_ERROR(detail::checkSpacing(spacing, at(name, kPixdimOff + 4, "pixdim[1..3]")));
  const double vo = h->vox_offset;
  if (!(std::isfinite(vo) && vo >= double(kHeaderSize) && vo < 1e15 && vo == std::floor(vo))) {
    return Status(StatusCode::kParseError, at(name, kVoxOffsetOff, "vox_offset") + ": " +
                                               std::to_string(vo) +
                                               ", expected a whole number >= 348");
  }
  h->data_offset = uint64_t(vo);
  auto bytes = detail::voxelDataBytes(h->dims, h->type, at(name, kDimOff, "dim"));
  if (!bytes) return bytes.status();
  h->data_bytes = *bytes;
  return Status::ok();
}

/// Voxel-to-world affine of the header's chosen method (sform, qform, or scaling only).
void headerAffine(const NiftiHeader& h, const std::array<double, 3>& spacing, double m[3][4]) {
  if (h.sform_code > 0) {
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 4; ++c) m[r][c] = h.srow[r][c];
    }
    return;
  }
  if (h.qform_code > 0) {
    const double b = h.quatern[0], c = h.quatern[1], d = h.quatern[2];
    const double aa = 1.0 - (b * b + c * c + d * d);
    const double a = aa > 0 ? std::sqrt(aa) : 0.0;  // |(b,c,d)| = 1 within rounding: 180 deg
    const double R[3][3] = {{a * a + b * b - c * c - d * d, 2 * (b * c - a * d), 2 * (b * d + a * c)},
                            {2 * (b * c + a * d), a * a + c * c - b * b - d * d, 2 * (c * d - a * b)},
                            {2 * (b * d - a * c), 2 * (c * d + a * b), a * a + d * d - c * c - b * b}};
    const double qfac = h.pixdim[0] < 0 ? -1.0 : 1.0;
    for (int r = 0; r < 3; ++r) {
      for (int col = 0; col < 3; ++col) {
        m[r][col] = R[r][col] * spacing[size_t(col)] * (col == 2 ? qfac : 1.0);
      }
      m[r][3] = h.qoffset[r];
    }
    return;
  }
  for (int r = 0; r < 3; ++r) {
    for (int col = 0; col < 3; ++col) m[r][col] = r == col ? spacing[size_t(col)] : 0.0;
    m[r][3] = 0.0;
  }
}

template <typename T>
void put(std::vector<uint8_t>* b, size_t off, T v) {
  std::memcpy(b->data() + off, &v, sizeof(T));
}

/// Unit quaternion (b, c, d with a >= 0) of a proper rotation matrix.
void rotationToQuaternion(const double R[3][3], double* qb, double* qc, double* qd) {
  double a, b, c, d;
  const double trace = R[0][0] + R[1][1] + R[2][2] + 1.0;
  if (trace > 0.5) {
    a = 0.5 * std::sqrt(trace);
    b = 0.25 * (R[2][1] - R[1][2]) / a;
    c = 0.25 * (R[0][2] - R[2][0]) / a;
    d = 0.25 * (R[1][0] - R[0][1]) / a;
  } else {
    const double xd = 1.0 + R[0][0] - (R[1][1] + R[2][2]);
    const double yd = 1.0 + R[1][1] - (R[0][0] + R[2][2]);
    const double zd = 1.0 + R[2][2] - (R[0][0] + R[1][1]);
    if (xd > 1.0) {
      b = 0.5 * std::sqrt(xd);
      c = 0.25 * (R[0][1] + R[1][0]) / b;
      d = 0.25 * (R[0][2] + R[2][0]) / b;
      a = 0.25 * (R[2][1] - R[1][2]) / b;
    } else if (yd > 1.0) {
      c = 0.5 * std::sqrt(yd);
      b = 0.25 * (R[0][1] + R[1][0]) / c;
      d = 0.25 * (R[1][2] + R[2][1]) / c;
      a = 0.25 * (R[0][2] - R[2][0]) / c;
    } else {
      d = 0.5 * std::sqrt(std::max(zd, 1e-30));
      b = 0.25 * (R[0][2] + R[2][0]) / d;
      c = 0.25 * (R[1][2] + R[2][1]) / d;
      a = 0.25 * (R[1][0] - R[0][1]) / d;
    }
    if (a < 0) {
      b = -b;
      c = -c;
      d = -d;
    }
  }
  *qb = b;
  *qc = c;
  *qd = d;
}

}  // namespace

StatusOr<lod::LabelVolume> readNifti(const std::string& path) {
  std::string name;
  auto bytes = detail::readVolumeBytes(
      path, kHeaderSize,
      [](const std::vector<uint8_t>& prefix, const std::string& n) -> StatusOr<uint64_t> {
        NiftiHeader h;
        TETLOD_RETURN_IF_ERROR(parseHeader(prefix, n, &h));
        return h.data_offset + h.data_bytes;
      },
      &name);
  if (!bytes) return bytes.status();
  const std::vector<uint8_t>& b = *bytes;
  NiftiHeader h;
  TETLOD_RETURN_IF_ERROR(parseHeader(b, name, &h));
  if (h.data_offset > b.size() || h.data_bytes > b.size() - h.data_offset) {
    return detail::voxelDataTruncated(
        name + ": byte " + std::to_string(b.size()), b.size(), h.data_bytes,
        " from vox_offset " + std::to_string(h.data_offset), h.dims, h.type);
  }
  lod::LabelVolume v;
  v.dims = h.dims;
  v.type = h.type;
  v.spacing = {std::fabs(double(h.pixdim[1])), std::fabs(double(h.pixdim[2])),
               std::fabs(double(h.pixdim[3]))};
  v.data.assign(b.begin() + std::ptrdiff_t(h.data_offset),
                b.begin() + std::ptrdiff_t(h.data_offset + h.data_bytes));
  if (h.big_endian) detail::byteSwapVoxels(&v.data, lod::voxelTypeSize(v.type));
  TETLOD_RETURN_IF_ERROR(detail::checkFiniteVoxels(name, v));
  double m[3][4];
  headerAffine(h, v.spacing, m);
  const char* field = h.sform_code > 0 ? "srow_x/y/z" : h.qform_code > 0 ? "quatern/qoffset"
                                                                          : "pixdim";
  const size_t field_off = h.sform_code > 0 ? kSrowOff : h.qform_code > 0 ? kQuaternOff
                                                                          : kPixdimOff;
  TETLOD_RETURN_IF_ERROR(detail::applyVoxelToWorld(m, at(name, field_off, field), &v));
  return v;
}

Status writeNifti(const std::string& path, const lod::LabelVolume& volume) {
  TETLOD_RETURN_IF_ERROR(detail::checkWritableVolume(path, volume));
  for (int a = 0; a < 3; ++a) {
    if (volume.dims[size_t(a)] > INT16_MAX) {
      return Status(StatusCode::kInvalidArgument,
                    path + ": NIfTI-1 stores dims as int16; dimension " + std::to_string(a) +
                        " = " + std::to_string(volume.dims[size_t(a)]) + " exceeds 32767");
    }
  }
  std::vector<uint8_t> b(kVoxOffset, 0);
  put<int32_t>(&b, 0, int32_t(kHeaderSize));
  b[38] = 'r';  // regular: legacy Analyze field, set as the standard recommends
  const int16_t dim[8] = {3, int16_t(volume.dims[0]), int16_t(volume.dims[1]),
                          int16_t(volume.dims[2]), 1, 1, 1, 1};
  for (int i = 0; i < 8; ++i) put<int16_t>(&b, kDimOff + 2 * size_t(i), dim[i]);
  put<int16_t>(&b, kDatatypeOff, voxelTypeToDatatype(volume.type));
  put<int16_t>(&b, kBitpixOff, int16_t(8 * lod::voxelTypeSize(volume.type)));

  // Direction as a proper rotation times diag(1, 1, qfac).
  const auto& D = volume.direction;
  double R[3][3];
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) R[r][c] = D[size_t(r * 3 + c)];
  }
  const double det = R[0][0] * (R[1][1] * R[2][2] - R[1][2] * R[2][1]) -
                     R[0][1] * (R[1][0] * R[2][2] - R[1][2] * R[2][0]) +
                     R[0][2] * (R[1][0] * R[2][1] - R[1][1] * R[2][0]);
  const float qfac = det < 0 ? -1.0f : 1.0f;
  if (det < 0) {
    for (int r = 0; r < 3; ++r) R[r][2] = -R[r][2];
  }
  const float pixdim[8] = {qfac, float(volume.spacing[0]), float(volume.spacing[1]),
                           float(volume.spacing[2]), 1, 1, 1, 1};
  for (int i = 0; i < 8; ++i) put<float>(&b, kPixdimOff + 4 * size_t(i), pixdim[i]);
  put<float>(&b, kVoxOffsetOff, float(kVoxOffset));
  put<float>(&b, kSclSlopeOff, 1.0f);
  put<float>(&b, kSclInterOff, 0.0f);
  b[kXyztUnitsOff] = 2 | 8;  // millimetres, seconds
  put<int16_t>(&b, kQformCodeOff, 1);
  put<int16_t>(&b, kSformCodeOff, 1);
  double qb, qc, qd;
  rotationToQuaternion(R, &qb, &qc, &qd);
  put<float>(&b, kQuaternOff, float(qb));
  put<float>(&b, kQuaternOff + 4, float(qc));
  put<float>(&b, kQuaternOff + 8, float(qd));
  for (int r = 0; r < 3; ++r) {
    put<float>(&b, kQoffsetOff + 4 * size_t(r), float(volume.origin[size_t(r)]));
    for (int c = 0; c < 3; ++c) {
      put<float>(&b, kSrowOff + 16 * size_t(r) + 4 * size_t(c),
                 float(D[size_t(r * 3 + c)] * volume.spacing[size_t(c)]));
    }
    put<float>(&b, kSrowOff + 16 * size_t(r) + 12, float(volume.origin[size_t(r)]));
  }
  std::memcpy(b.data() + kMagicOff, "n+1\0", 4);
  b.insert(b.end(), volume.data.begin(), volume.data.end());
  return detail::writeVolumeFile(path, b);
}

}  // namespace tetlod::io
