// INRIA image (.inr, .inr.gz) label volume reader and writer.
// Format (INRIA / CGAL ImageIO): a text header "#INRIMAGE-4#{\n", KEY=VALUE lines (XDIM, YDIM,
// ZDIM, VDIM, TYPE, PIXSIZE, SCALE, CPU, VX, VY, VZ, TX, TY, TZ), '#' comment lines and newline
// padding, closed by "##}\n" so that the header is a multiple of 256 bytes; then the voxels,
// x fastest, in the byte order CPU names (decm/alpha/pc little endian, sun/sgi/hp big endian).
#include <cmath>
#include <cstring>
#include <string_view>

#include "tetlod/io/volume_io.h"
#include "volume_formats.h"

namespace tetlod::io {

namespace {

constexpr std::string_view kMagic = "#INRIMAGE-4#{\n";
constexpr std::string_view kEnd = "##}\n";
constexpr size_t kBlock = 256;
constexpr size_t kMaxHeader = 64 * 1024;  // real headers are 256 bytes; this bounds the search

struct InrHeader {
  std::array<int64_t, 3> dims{0, 0, 0};
  std::array<double, 3> spacing{1.0, 1.0, 1.0};
  std::array<double, 3> origin{0.0, 0.0, 0.0};
  lod::VoxelType type = lod::VoxelType::kUInt8;
  bool big_endian = false;
  size_t header_bytes = 0;
  uint64_t data_bytes = 0;
};

using detail::headerField;
using detail::shortestText;
using detail::trimBlanks;

Status parseHeader(const std::vector<uint8_t>& b, const std::string& name, InrHeader* h) {
  if (b.empty()) {
    return Status(StatusCode::kTruncated, name + ": empty file, expected an INRIMAGE-4 header");
  }
  const std::string_view text(reinterpret_cast<const char*>(b.data()),
                              std::min(b.size(), kMaxHeader));
  if (text.substr(0, kMagic.size()) != kMagic.substr(0, std::min(text.size(), kMagic.size()))) {
    return Status(StatusCode::kParseError,
                  name + ": byte 0: expected the INRIMAGE magic \"#INRIMAGE-4#{\", not an INRIA image");
  }
  if (text.size() < kMagic.size()) {
    return Status(StatusCode::kTruncated, name + ": byte " + std::to_string(text.size()) +
                                              ": file ends inside the INRIMAGE magic");
  }
  size_t end = text.find(kEnd, kMagic.size());
  // "##}\n" must start a line.
  while (end != std::string_view::npos && text[end - 1] != '\n') end = text.find(kEnd, end + 1);
  if (end == std::string_view::npos) {
    if (b.size() < kMaxHeader) {
      return Status(StatusCode::kTruncated,
                    name + ": byte " + std::to_string(b.size()) + ": file ends after " +
                        std::to_string(b.size()) + " bytes, expected the header end \"##}\"");
    }
    return Status(StatusCode::kParseError, name + ": no header end \"##}\" within the first " +
                                               std::to_string(kMaxHeader) + " bytes");
  }
  h->header_bytes = end + kEnd.size();
  if (h->header_bytes % kBlock != 0) {
    return Status(StatusCode::kParseError, headerField(name, end, "##}") + ": header is " +
                                               std::to_string(h->header_bytes) +
                                               " bytes, expected a multiple of 256");
  }
  bool have[3] = {false, false, false};
  bool have_type = false, have_pixsize = false;
  std::string type_text;
  int64_t bits = 0;
  size_t pos = kMagic.size();
  while (pos < end) {
    size_t eol = text.find('\n', pos);
    const std::string_view raw = text.substr(pos, eol - pos);
    const size_t line_off = pos;
    pos = eol + 1;
    const std::string_view line = trimBlanks(raw);
    if (line.empty() || line.front() == '#') continue;
    const size_t eq = line.find('=');
    if (eq == std::string_view::npos) {
      return Status(StatusCode::kParseError,
                    name + ": byte " + std::to_string(line_off) + ": header line '" +
                        std::string(line.substr(0, 40)) + "', expected KEY=VALUE");
    }
    const std::string_view key = trimBlanks(line.substr(0, eq));
    const std::string_view value = trimBlanks(line.substr(eq + 1));
    auto intValue = [&](int64_t* out) -> Status {
      if (!detail::parseInt(value, out)) {
        return Status(StatusCode::kParseError, headerField(name, line_off, key) + ": '" +
                                                   std::string(value.substr(0, 40)) +
                                                   "', expected an integer");
      }
      return Status::ok();
    };
    auto realValue = [&](double* out) -> Status {
      if (!detail::parseDouble(value, out) || !std::isfinite(*out)) {
        return Status(StatusCode::kParseError, headerField(name, line_off, key) + ": '" +
                                                   std::string(value.substr(0, 40)) +
                                                   "', expected a finite number");
      }
      return Status::ok();
    };
    static const char* const kDimKeys[3] = {"XDIM", "YDIM", "ZDIM"};
    static const char* const kSpacingKeys[3] = {"VX", "VY", "VZ"};
    static const char* const kOriginKeys[3] = {"TX", "TY", "TZ"};
    bool known = false;
    for (size_t a = 0; a < 3; ++a) {
      if (key == kDimKeys[a]) {
        TETLOD_RETURN_IF_ERROR(intValue(&h->dims[a]));
        if (h->dims[a] < 1) {
          return Status(StatusCode::kParseError, headerField(name, line_off, key) + ": " +
                                                     std::to_string(h->dims[a]) +
                                                     ", expected >= 1");
        }
        have[a] = true;
        known = true;
      } else if (key == kSpacingKeys[a]) {
        TETLOD_RETURN_IF_ERROR(realValue(&h->spacing[a]));
        if (!(h->spacing[a] > 0)) {
          return Status(StatusCode::kParseError, headerField(name, line_off, key) + ": spacing '" +
                                                     std::string(value) + "', expected > 0");
        }
        known = true;
      } else if (key == kOriginKeys[a]) {
        TETLOD_RETURN_IF_ERROR(realValue(&h->origin[a]));
        known = true;
      }
    }
    if (known) continue;
    if (key == "VDIM") {
      int64_t vdim = 0;
      TETLOD_RETURN_IF_ERROR(intValue(&vdim));
      if (vdim != 1) {
        return Status(StatusCode::kUnsupported,
                      headerField(name, line_off, key) + ": " + std::to_string(vdim) +
                          " values per voxel, expected VDIM=1 (vector images are unsupported)");
      }
    } else if (key == "TYPE") {
      if (value != "unsigned fixed" && value != "signed fixed" && value != "float") {
        return Status(StatusCode::kUnsupported,
                      headerField(name, line_off, key) + ": '" + std::string(value.substr(0, 40)) +
                          "', expected 'unsigned fixed', 'signed fixed' or 'float'");
      }
      type_text = std::string(value);
      have_type = true;
    } else if (key == "PIXSIZE") {
      const std::string_view digits = value.substr(0, value.find(' '));
      if (!detail::parseInt(digits, &bits) || trimBlanks(value.substr(digits.size())) != "bits") {
        return Status(StatusCode::kParseError, headerField(name, line_off, key) + ": '" +
                                                   std::string(value.substr(0, 40)) +
                                                   "', expected '<8|16|32|64> bits'");
      }
      have_pixsize = true;
    } else if (key == "CPU") {
      if (value == "decm" || value == "alpha" || value == "pc") {
        h->big_endian = false;
      } else if (value == "sun" || value == "sgi" || value == "hp") {
        h->big_endian = true;
      } else {
        return Status(
            StatusCode::kUnsupported,
            headerField(name, line_off, key) + ": '" + std::string(value.substr(0, 40)) +
                "', expected decm, alpha, pc (little endian) or sun, sgi, hp (big endian)");
      }
    }
    // Other keys (SCALE, XO, ...) carry nothing tetlod uses.
  }
  for (size_t a = 0; a < 3; ++a) {
    if (!have[a]) {
      static const char* const kDimKeys[3] = {"XDIM", "YDIM", "ZDIM"};
      return Status(StatusCode::kParseError, name + ": header (bytes 0.." +
                                                 std::to_string(h->header_bytes) + ") has no " +
                                                 kDimKeys[a] + ", expected XDIM, YDIM and ZDIM");
    }
  }
  if (!have_type || !have_pixsize) {
    return Status(StatusCode::kParseError, name + ": header has no " +
                                               (have_type ? "PIXSIZE" : "TYPE") +
                                               ", expected both TYPE and PIXSIZE");
  }
  using lod::VoxelType;
  bool ok = true;
  if (type_text == "float") {
    if (bits == 32) h->type = VoxelType::kFloat32;
    else if (bits == 64) h->type = VoxelType::kFloat64;
    else ok = false;
  } else {
    const bool is_signed = type_text == "signed fixed";
    if (bits == 8) h->type = is_signed ? VoxelType::kInt8 : VoxelType::kUInt8;
    else if (bits == 16) h->type = is_signed ? VoxelType::kInt16 : VoxelType::kUInt16;
    else if (bits == 32) h->type = is_signed ? VoxelType::kInt32 : VoxelType::kUInt32;
    else ok = false;
  }
  if (!ok) {
    return Status(StatusCode::kUnsupported,
                  name + ": header (PIXSIZE): TYPE=" + type_text + " with " + std::to_string(bits) +
                      " bits, expected 8/16/32 bits for fixed types or 32/64 bits for float");
  }
  auto bytes = detail::voxelDataBytes(h->dims, h->type, name + ": header (XDIM/YDIM/ZDIM)");
  if (!bytes) return bytes.status();
  h->data_bytes = *bytes;
  return Status::ok();
}

}  // namespace

StatusOr<lod::LabelVolume> readInr(const std::string& path) {
  std::string name;
  auto bytes = detail::readVolumeBytes(
      path, kMaxHeader,
      [](const std::vector<uint8_t>& prefix, const std::string& n) -> StatusOr<uint64_t> {
        InrHeader h;
        TETLOD_RETURN_IF_ERROR(parseHeader(prefix, n, &h));
        return h.header_bytes + h.data_bytes;
      },
      &name);
  if (!bytes) return bytes.status();
  const std::vector<uint8_t>& b = *bytes;
  InrHeader h;
  TETLOD_RETURN_IF_ERROR(parseHeader(b, name, &h));
  if (h.data_bytes > b.size() - h.header_bytes) {
    return detail::voxelDataTruncated(name + ": byte " + std::to_string(b.size()), b.size(),
                                      h.data_bytes, " from byte " + std::to_string(h.header_bytes),
                                      h.dims, h.type);
  }
  lod::LabelVolume v;
  v.dims = h.dims;
  v.type = h.type;
  v.spacing = h.spacing;
  v.origin = h.origin;
  v.data.assign(b.begin() + std::ptrdiff_t(h.header_bytes),
                b.begin() + std::ptrdiff_t(h.header_bytes + h.data_bytes));
  if (h.big_endian) detail::byteSwapVoxels(&v.data, lod::voxelTypeSize(v.type));
  TETLOD_RETURN_IF_ERROR(detail::checkFiniteVoxels(name, v));
  return v;
}

Status writeInr(const std::string& path, const lod::LabelVolume& volume) {
  TETLOD_RETURN_IF_ERROR(detail::checkWritableVolume(path, volume));
  using lod::VoxelType;
  const VoxelType t = volume.type;
  const char* type = (t == VoxelType::kFloat32 || t == VoxelType::kFloat64) ? "float"
                     : (t == VoxelType::kInt8 || t == VoxelType::kInt16 || t == VoxelType::kInt32)
                         ? "signed fixed"
                         : "unsigned fixed";
  std::string header(kMagic);
  header += "XDIM=" + std::to_string(volume.dims[0]) + "\n";
  header += "YDIM=" + std::to_string(volume.dims[1]) + "\n";
  header += "ZDIM=" + std::to_string(volume.dims[2]) + "\n";
  header += "VDIM=1\n";
  header += std::string("TYPE=") + type + "\n";
  header += "PIXSIZE=" + std::to_string(8 * lod::voxelTypeSize(t)) + " bits\n";
  header += "SCALE=2**0\n";
  header += "CPU=decm\n";
  header += "VX=" + shortestText(volume.spacing[0]) + "\n";
  header += "VY=" + shortestText(volume.spacing[1]) + "\n";
  header += "VZ=" + shortestText(volume.spacing[2]) + "\n";
  header += "TX=" + shortestText(volume.origin[0]) + "\n";
  header += "TY=" + shortestText(volume.origin[1]) + "\n";
  header += "TZ=" + shortestText(volume.origin[2]) + "\n";
  const size_t padded = (header.size() + kEnd.size() + kBlock - 1) / kBlock * kBlock;
  header.append(padded - kEnd.size() - header.size(), '\n');
  header += kEnd;
  std::vector<uint8_t> b(header.begin(), header.end());
  b.insert(b.end(), volume.data.begin(), volume.data.end());
  return detail::writeVolumeFile(path, b);
}

}  // namespace tetlod::io
