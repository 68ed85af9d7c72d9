// MetaImage (.mhd + .raw/.zraw, .mha) label volume reader and writer.
// Format (Kitware MetaIO): "Key = Value" text lines, the last of which is ElementDataFile; for
// .mha (ElementDataFile = LOCAL) the voxels follow that line, otherwise they are in the named
// file, relative to the header's folder. Geometry: voxel (i, j, k) lies at
// Offset + M * (i*sx, j*sy, k*sz), where consecutive triples of TransformMatrix are the
// directions of the i, j and k axes (ITK's convention). CompressedData = True stores the voxels
// as one zlib stream (CompressedDataSize bytes when given).
#include <cctype>
#include <cmath>
#include <cstring>
#include <map>
#include <string_view>

#include "tetlod/io/volume_io.h"
#include "volume_formats.h"

namespace tetlod::io {

namespace {

struct Entry {
  std::string value;
  size_t offset = 0;  ///< byte offset of the line in the header
};

using detail::shortestText;
using detail::trimBlanks;

std::string at(const std::string& name, const Entry& e, const char* key) {
  return detail::headerField(name, e.offset, key);
}

std::vector<std::string_view> split(std::string_view s) {
  std::vector<std::string_view> out;
  size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
    size_t start = i;
    while (i < s.size() && s[i] != ' ' && s[i] != '\t') ++i;
    if (i > start) out.push_back(s.substr(start, i - start));
  }
  return out;
}

Status parseBool(const std::string& name, const Entry& e, const char* key, bool* out) {
  const std::string& v = e.value;
  if (v == "True" || v == "true" || v == "TRUE" || v == "1") {
    *out = true;
  } else if (v == "False" || v == "false" || v == "FALSE" || v == "0") {
    *out = false;
  } else {
    return Status(StatusCode::kParseError,
                  at(name, e, key) + ": '" + v.substr(0, 40) + "', expected True or False");
  }
  return Status::ok();
}

template <size_t N>
Status parseReals(const std::string& name, const Entry& e, const char* key,
                  std::array<double, N>* out) {
  auto tokens = split(e.value);
  if (tokens.size() != N) {
    return Status(StatusCode::kParseError, at(name, e, key) + ": " +
                                               std::to_string(tokens.size()) + " values, expected " +
                                               std::to_string(N));
  }
  for (size_t i = 0; i < N; ++i) {
    if (!detail::parseDouble(tokens[i], &(*out)[i])) {
      return Status(StatusCode::kParseError, at(name, e, key) + ": '" +
                                                 std::string(tokens[i].substr(0, 40)) +
                                                 "', expected a number");
    }
    if (!std::isfinite((*out)[i])) {
      return Status(StatusCode::kNonFinite, at(name, e, key) + ": value " + std::to_string(i) +
                                                " is not finite, expected a finite number");
    }
  }
  return Status::ok();
}

struct ElementTypeName {
  const char* name;
  lod::VoxelType type;
};
constexpr ElementTypeName kElementTypes[] = {
    {"MET_UCHAR", lod::VoxelType::kUInt8},   {"MET_CHAR", lod::VoxelType::kInt8},
    {"MET_USHORT", lod::VoxelType::kUInt16}, {"MET_SHORT", lod::VoxelType::kInt16},
    {"MET_UINT", lod::VoxelType::kUInt32},   {"MET_INT", lod::VoxelType::kInt32},
    {"MET_FLOAT", lod::VoxelType::kFloat32}, {"MET_DOUBLE", lod::VoxelType::kFloat64},
};

/// Everything the header says, checked.
struct MetaHeader {
  std::array<int64_t, 3> dims{0, 0, 0};
  std::array<double, 3> spacing{1.0, 1.0, 1.0};
  std::array<double, 3> offset{0.0, 0.0, 0.0};
  std::array<double, 9> matrix{1, 0, 0, 0, 1, 0, 0, 0, 1};  ///< triples = axis directions
  lod::VoxelType type = lod::VoxelType::kUInt8;
  bool big_endian = false;
  bool compressed = false;
  int64_t compressed_size = -1;  ///< -1 = the rest of the data file
  int64_t header_size = 0;       ///< bytes to skip in the data file; -1 = data at its end
  std::string data_file;         ///< "LOCAL" or a path relative to the header's folder
  size_t data_start = 0;         ///< for LOCAL: first byte after the header
  uint64_t data_bytes = 0;
};

Status parseHeader(const std::vector<uint8_t>& b, const std::string& name, MetaHeader* h) {
  if (b.empty()) {
    return Status(StatusCode::kTruncated, name + ": empty file, expected a MetaImage header");
  }
  std::map<std::string, Entry, std::less<>> keys;
  const std::string_view text(reinterpret_cast<const char*>(b.data()), b.size());
  size_t pos = 0;
  bool done = false;
  while (pos < text.size() && !done) {
    size_t eol = text.find('\n', pos);
    const size_t next = eol == std::string_view::npos ? text.size() : eol + 1;
    const std::string_view line =
        trimBlanks(text.substr(pos, (eol == std::string_view::npos ? text.size() : eol) - pos));
    const size_t line_off = pos;
    pos = next;
    if (line.empty()) continue;
    const size_t eq = line.find('=');
    if (eq == std::string_view::npos || eq == 0) {
      return Status(StatusCode::kParseError, name + ": byte " + std::to_string(line_off) +
                                                 ": expected 'Key = Value', found '" +
                                                 std::string(line.substr(0, 40)) + "'");
    }
    const std::string_view key = trimBlanks(line.substr(0, eq));
    for (char c : key) {
      if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) {
        return Status(StatusCode::kParseError, name + ": byte " + std::to_string(line_off) +
                                                   ": '" + std::string(key.substr(0, 40)) +
                                                   "' is not a MetaImage key, expected 'Key = Value'");
      }
    }
    keys[std::string(key)] = Entry{std::string(trimBlanks(line.substr(eq + 1))), line_off};
    if (key == "ElementDataFile") {
      if (eol == std::string_view::npos) {
        return Status(StatusCode::kTruncated,
                      name + ": byte " + std::to_string(text.size()) +
                          ": file ends inside the ElementDataFile line, expected a newline");
      }
      h->data_start = next;
      done = true;
    }
  }
  if (!done) {
    return Status(StatusCode::kTruncated,
                  name + ": byte " + std::to_string(b.size()) + ": file ends after " +
                      std::to_string(b.size()) +
                      " bytes without ElementDataFile, expected it as the last header line");
  }
  auto find = [&](const char* key) -> const Entry* {
    auto it = keys.find(key);
    return it == keys.end() ? nullptr : &it->second;
  };
  auto require = [&](const char* key, const Entry** out) -> Status {
    *out = find(key);
    if (!*out) {
      return Status(StatusCode::kParseError,
                    name + ": header (bytes 0.." + std::to_string(h->data_start) + ") has no " +
                        key + ", expected it before ElementDataFile");
    }
    return Status::ok();
  };
  if (const Entry* e = find("ObjectType"); e && e->value != "Image") {
    return Status(StatusCode::kUnsupported,
                  at(name, *e, "ObjectType") + ": '" + e->value.substr(0, 40) + "', expected Image");
  }
  const Entry* e = nullptr;
  TETLOD_RETURN_IF_ERROR(require("NDims", &e));
  int64_t ndims = 0;
  if (!detail::parseInt(e->value, &ndims)) {
    return Status(StatusCode::kParseError,
                  at(name, *e, "NDims") + ": '" + e->value.substr(0, 40) + "', expected an integer");
  }
  if (ndims != 3) {
    return Status(StatusCode::kUnsupported, at(name, *e, "NDims") + ": " + std::to_string(ndims) +
                                                ", expected 3 (only 3D images are supported)");
  }
  TETLOD_RETURN_IF_ERROR(require("DimSize", &e));
  {
    auto tokens = split(e->value);
    if (tokens.size() != 3) {
      return Status(StatusCode::kParseError, at(name, *e, "DimSize") + ": " +
                                                 std::to_string(tokens.size()) +
                                                 " values, expected 3");
    }
    for (size_t a = 0; a < 3; ++a) {
      if (!detail::parseInt(tokens[a], &h->dims[a]) || h->dims[a] < 1) {
        return Status(StatusCode::kParseError, at(name, *e, "DimSize") + ": '" +
                                                   std::string(tokens[a].substr(0, 40)) +
                                                   "', expected an integer >= 1");
      }
    }
  }
  TETLOD_RETURN_IF_ERROR(require("ElementType", &e));
  {
    bool found = false;
    for (const auto& t : kElementTypes) {
      if (e->value == t.name) {
        h->type = t.type;
        found = true;
      }
    }
    if (!found) {
      return Status(StatusCode::kUnsupported,
                    at(name, *e, "ElementType") + ": '" + e->value.substr(0, 40) +
                        "', expected one of MET_UCHAR, MET_CHAR, MET_USHORT, MET_SHORT, "
                        "MET_UINT, MET_INT, MET_FLOAT, MET_DOUBLE");
    }
  }
  if (const Entry* c = find("ElementNumberOfChannels")) {
    int64_t channels = 0;
    if (!detail::parseInt(c->value, &channels) || channels != 1) {
      return Status(StatusCode::kUnsupported, at(name, *c, "ElementNumberOfChannels") + ": '" +
                                                  c->value.substr(0, 40) +
                                                  "', expected 1 (vector images are unsupported)");
    }
  }
  if (const Entry* c = find("BinaryData")) {
    bool binary = true;
    TETLOD_RETURN_IF_ERROR(parseBool(name, *c, "BinaryData", &binary));
    if (!binary) {
      return Status(StatusCode::kUnsupported,
                    at(name, *c, "BinaryData") + ": ASCII voxel data is unsupported, expected True");
    }
  }
  const char* spacing_key = find("ElementSpacing") ? "ElementSpacing" : "ElementSize";
  if (const Entry* c = find(spacing_key)) {
    TETLOD_RETURN_IF_ERROR(parseReals(name, *c, spacing_key, &h->spacing));
    TETLOD_RETURN_IF_ERROR(detail::checkSpacing(h->spacing, at(name, *c, spacing_key)));
  }
  for (const char* key : {"Offset", "Origin", "Position"}) {
    if (const Entry* c = find(key)) {
      TETLOD_RETURN_IF_ERROR(parseReals(name, *c, key, &h->offset));
      break;
    }
  }
  for (const char* key : {"TransformMatrix", "Rotation", "Orientation"}) {
    if (const Entry* c = find(key)) {
      TETLOD_RETURN_IF_ERROR(parseReals(name, *c, key, &h->matrix));
      break;
    }
  }
  for (const char* key : {"BinaryDataByteOrderMSB", "ElementByteOrderMSB"}) {
    if (const Entry* c = find(key)) {
      TETLOD_RETURN_IF_ERROR(parseBool(name, *c, key, &h->big_endian));
      break;
    }
  }
  if (const Entry* c = find("CompressedData")) {
    TETLOD_RETURN_IF_ERROR(parseBool(name, *c, "CompressedData", &h->compressed));
  }
  if (const Entry* c = find("CompressedDataSize"); c && h->compressed) {
    if (!detail::parseInt(c->value, &h->compressed_size) || h->compressed_size < 0) {
      return Status(StatusCode::kParseError, at(name, *c, "CompressedDataSize") + ": '" +
                                                 c->value.substr(0, 40) +
                                                 "', expected an integer >= 0");
    }
  }
  if (const Entry* c = find("HeaderSize")) {
    if (!detail::parseInt(c->value, &h->header_size) || h->header_size < -1) {
      return Status(StatusCode::kParseError, at(name, *c, "HeaderSize") + ": '" +
                                                 c->value.substr(0, 40) +
                                                 "', expected an integer >= -1");
    }
  }
  const Entry& file = keys.find("ElementDataFile")->second;
  h->data_file = file.value;
  if (h->data_file.empty() || h->data_file == "LIST" || h->data_file.find('%') != std::string::npos ||
      split(h->data_file).size() != 1) {
    return Status(StatusCode::kUnsupported,
                  at(name, file, "ElementDataFile") + ": '" + h->data_file.substr(0, 80) +
                      "', expected LOCAL or one file name (lists and patterns are unsupported)");
  }
  auto bytes = detail::voxelDataBytes(h->dims, h->type, at(name, *find("DimSize"), "DimSize"));
  if (!bytes) return bytes.status();
  h->data_bytes = *bytes;
  return Status::ok();
}

std::string folderOf(const std::string& path) {
  size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? std::string(".") : path.substr(0, slash);
}

}  // namespace

StatusOr<lod::LabelVolume> readMetaImage(const std::string& path) {
  auto header_bytes = detail::readFileBytes(path);
  if (!header_bytes) return header_bytes.status();
  MetaHeader h;
  TETLOD_RETURN_IF_ERROR(parseHeader(*header_bytes, path, &h));

  // Locate the voxel bytes: after the header (LOCAL) or in the data file.
  std::vector<uint8_t> external;
  const std::vector<uint8_t>* data_source = &*header_bytes;
  std::string data_name = path;
  size_t start = h.data_start;
  if (h.data_file != "LOCAL") {
    data_name = h.data_file.front() == '/' ? h.data_file : folderOf(path) + "/" + h.data_file;
    auto ext = detail::readFileBytes(data_name);
    if (!ext) {
      return ext.status().withContext(path + ": ElementDataFile '" + h.data_file + "'");
    }
    external = std::move(*ext);
    data_source = &external;
    start = 0;
  }
  const std::vector<uint8_t>& src = *data_source;
  if (h.header_size == -1) {
    if (h.compressed) {
      return Status(StatusCode::kUnsupported,
                    path + ": HeaderSize = -1 with CompressedData = True, expected a size >= 0");
    }
    if (src.size() - start < h.data_bytes) {
      return Status(StatusCode::kTruncated,
                    data_name + ": byte " + std::to_string(src.size()) + ": file ends after " +
                        std::to_string(src.size()) + " bytes, expected " +
                        std::to_string(h.data_bytes) + " bytes of voxel data");
    }
    start = src.size() - size_t(h.data_bytes);
  } else {
    if (uint64_t(h.header_size) > src.size() - start) {
      return Status(StatusCode::kTruncated,
                    data_name + ": byte " + std::to_string(src.size()) + ": file ends after " +
                        std::to_string(src.size()) + " bytes, expected HeaderSize = " +
                        std::to_string(h.header_size) + " bytes to skip before the voxel data");
    }
    start += size_t(h.header_size);
  }
  const size_t available = src.size() - start;
  const std::string where = data_name + ": byte " + std::to_string(start);

  lod::LabelVolume v;
  v.dims = h.dims;
  v.type = h.type;
  v.spacing = h.spacing;
  if (h.compressed) {
    size_t stored = available;
    if (h.compressed_size >= 0) {
      if (uint64_t(h.compressed_size) > available) {
        return Status(StatusCode::kTruncated,
                      where + ": file ends after " + std::to_string(src.size()) +
                          " bytes, expected CompressedDataSize = " +
                          std::to_string(h.compressed_size) + " bytes of zlib data");
      }
      stored = size_t(h.compressed_size);
    }
    if (h.data_bytes / detail::kMaxDeflateRatio > stored) {
      return Status(StatusCode::kTruncated,
                    where + ": " + std::to_string(stored) +
                        " bytes of zlib data cannot hold the " + std::to_string(h.data_bytes) +
                        " bytes DimSize and ElementType announce (truncated file or bad DimSize)");
    }
    v.data.resize(size_t(h.data_bytes));
    TETLOD_RETURN_IF_ERROR(detail::zlibUncompress(src.data() + start, stored, v.data.data(),
                                                  v.data.size(), where + " (compressed voxels)"));
  } else {
    if (h.data_bytes > available) {
      return detail::voxelDataTruncated(where, src.size(), h.data_bytes, "", h.dims, h.type);
    }
    v.data.assign(src.begin() + std::ptrdiff_t(start),
                  src.begin() + std::ptrdiff_t(start + h.data_bytes));
  }
  if (h.big_endian) detail::byteSwapVoxels(&v.data, lod::voxelTypeSize(v.type));
  TETLOD_RETURN_IF_ERROR(detail::checkFiniteVoxels(data_name, v));
  double m[3][4];
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) m[r][c] = h.matrix[size_t(c * 3 + r)] * h.spacing[size_t(c)];
    m[r][3] = h.offset[size_t(r)];
  }
  TETLOD_RETURN_IF_ERROR(
      detail::applyVoxelToWorld(m, path + ": header (TransformMatrix, ElementSpacing)", &v));
  return v;
}

Status writeMetaImage(const std::string& path, const lod::LabelVolume& volume, bool compressed) {
  TETLOD_RETURN_IF_ERROR(detail::checkWritableVolume(path, volume));
  const std::string ext = detail::extensionOf(path);
  if (ext != ".mhd" && ext != ".mha") {
    return Status(StatusCode::kInvalidArgument,
                  path + ": a MetaImage file name must end in .mhd or .mha");
  }
  const char* type_name = "MET_UCHAR";
  for (const auto& t : kElementTypes) {
    if (t.type == volume.type) type_name = t.name;
  }
  std::vector<uint8_t> packed;
  if (compressed) packed = detail::zlibCompress(volume.data.data(), volume.data.size());
  const std::vector<uint8_t>& payload = compressed ? packed : volume.data;

  std::string header = "ObjectType = Image\nNDims = 3\nBinaryData = True\n";
  header += "BinaryDataByteOrderMSB = False\n";
  header += std::string("CompressedData = ") + (compressed ? "True" : "False") + "\n";
  if (compressed) header += "CompressedDataSize = " + std::to_string(payload.size()) + "\n";
  header += "TransformMatrix =";
  for (int c = 0; c < 3; ++c) {
    for (int r = 0; r < 3; ++r) header += " " + shortestText(volume.direction[size_t(r * 3 + c)]);
  }
  header += "\nOffset = " + shortestText(volume.origin[0]) + " " + shortestText(volume.origin[1]) +
            " " + shortestText(volume.origin[2]) + "\n";
  header += "CenterOfRotation = 0 0 0\n";
  header += "ElementSpacing = " + shortestText(volume.spacing[0]) + " " +
            shortestText(volume.spacing[1]) + " " + shortestText(volume.spacing[2]) + "\n";
  header += "DimSize = " + std::to_string(volume.dims[0]) + " " + std::to_string(volume.dims[1]) +
            " " + std::to_string(volume.dims[2]) + "\n";
  header += std::string("ElementType = ") + type_name + "\n";

  if (ext == ".mha") {
    header += "ElementDataFile = LOCAL\n";
    detail::AtomicFile file;
    TETLOD_RETURN_IF_ERROR(file.open(path));
    file.write(header);
    file.write(payload.data(), payload.size());
    return file.commit();
  }
  const size_t slash = path.find_last_of('/');
  const std::string stem = path.substr(0, path.size() - 4);
  const std::string data_path = stem + (compressed ? ".zraw" : ".raw");
  const std::string data_file_name =
      slash == std::string::npos ? data_path : data_path.substr(slash + 1);
  TETLOD_RETURN_IF_ERROR(detail::writeFileAtomic(data_path, payload.data(), payload.size()));
  header += "ElementDataFile = " + data_file_name + "\n";
  return detail::writeFileAtomic(path, header.data(), header.size());
}

}  // namespace tetlod::io
