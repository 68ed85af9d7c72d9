// VTK legacy .vtk reader and writer for UNSTRUCTURED_GRID datasets, file versions 2.0 to 5.1,
// ASCII and BINARY (big-endian), following "VTK File Formats" (VTK User's Guide, legacy
// section) and VTK 9's vtkDataReader: POINTS, CELLS in the count + indices form (versions < 5)
// and in the OFFSETS / CONNECTIVITY form of version 5.1 (VTK 9, meshio), CELL_TYPES, and the
// attribute sections of CELL_DATA / POINT_DATA (SCALARS, FIELD, VECTORS, ... , METADATA blocks).
//
// Reading keeps every point in file order, tetra cells (type 10) and the corners of quadratic
// tetra (type 24); other cells are skipped. A one-component integer-valued cell array named like
// a region id ("label", "gmsh:physical", "medit:ref", "MaterialIds", ...) becomes tet_labels.
// Writing produces version 4.2 (the count + indices form every VTK and ParaView reads), points as
// float, and the cell scalars "label" when the mesh has labels.
#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstring>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "io_util.h"
#include "tet_mesh_formats.h"

namespace tetlod::io::detail {

namespace {

constexpr int kVtkTetra = 10;
constexpr int kVtkQuadraticTetra = 24;
/// Larger counts cannot describe data in a file that fits in memory (they would overflow size
/// computations); they are rejected outright.
constexpr uint64_t kMaxCount = uint64_t(1) << 40;

enum class ValueType { kBit, kU8, kI8, kU16, kI16, kU32, kI32, kU64, kI64, kF32, kF64, kString };

bool parseValueType(std::string_view name, ValueType* type) {
  std::string n(name);
  std::transform(n.begin(), n.end(), n.begin(),
                 [](unsigned char c) { return char(std::tolower(c)); });
  struct Entry {
    const char* name;
    ValueType type;
  };
  static const Entry kTypes[] = {
      {"bit", ValueType::kBit},
      {"unsigned_char", ValueType::kU8},
      {"char", ValueType::kI8},
      {"signed_char", ValueType::kI8},
      {"unsigned_short", ValueType::kU16},
      {"short", ValueType::kI16},
      {"unsigned_int", ValueType::kU32},
      {"int", ValueType::kI32},
      {"unsigned_long", ValueType::kU64},
      {"long", ValueType::kI64},
      {"vtktypeuint64", ValueType::kU64},
      {"vtktypeint64", ValueType::kI64},
      {"vtkidtype", ValueType::kI64},
      {"float", ValueType::kF32},
      {"double", ValueType::kF64},
      {"string", ValueType::kString},
      {"vtktypeint8", ValueType::kI8},
      {"vtktypeuint8", ValueType::kU8},
      {"vtktypeint16", ValueType::kI16},
      {"vtktypeuint16", ValueType::kU16},
      {"vtktypeint32", ValueType::kI32},
      {"vtktypeuint32", ValueType::kU32},
      {"vtktypefloat32", ValueType::kF32},
      {"vtktypefloat64", ValueType::kF64},
      {"utf8_string", ValueType::kString},
      {"variant", ValueType::kString},
  };
  for (const Entry& e : kTypes) {
    if (n == e.name) {
      *type = e.type;
      return true;
    }
  }
  return false;
}

size_t valueSize(ValueType type) {
  switch (type) {
    case ValueType::kU8:
    case ValueType::kI8:
      return 1;
    case ValueType::kU16:
    case ValueType::kI16:
      return 2;
    case ValueType::kU32:
    case ValueType::kI32:
    case ValueType::kF32:
      return 4;
    case ValueType::kU64:
    case ValueType::kI64:
    case ValueType::kF64:
      return 8;
    case ValueType::kBit:
    case ValueType::kString:
      return 0;
  }
  return 0;
}

bool isIntegerType(ValueType type) {
  return type != ValueType::kF32 && type != ValueType::kF64 && type != ValueType::kString &&
         type != ValueType::kBit;
}

template <typename T>
T loadBigEndian(const uint8_t* p) {
  uint8_t buf[sizeof(T)];
  for (size_t i = 0; i < sizeof(T); ++i) buf[i] = p[sizeof(T) - 1 - i];
  T v;
  std::memcpy(&v, buf, sizeof(T));
  return v;
}

/// Calls f with the big-endian value at p loaded as its own C++ type (uint8_t ... double);
/// false, without calling f, for bit and string values.
template <typename F>
bool visitBigEndian(const uint8_t* p, ValueType type, F&& f) {
  // clang-format off
  switch (type) {
    case ValueType::kU8: f(p[0]); return true;
    case ValueType::kI8: f(int8_t(p[0])); return true;
    case ValueType::kU16: f(loadBigEndian<uint16_t>(p)); return true;
    case ValueType::kI16: f(loadBigEndian<int16_t>(p)); return true;
    case ValueType::kU32: f(loadBigEndian<uint32_t>(p)); return true;
    case ValueType::kI32: f(loadBigEndian<int32_t>(p)); return true;
    case ValueType::kU64: f(loadBigEndian<uint64_t>(p)); return true;
    case ValueType::kI64: f(loadBigEndian<int64_t>(p)); return true;
    case ValueType::kF32: f(loadBigEndian<float>(p)); return true;
    case ValueType::kF64: f(loadBigEndian<double>(p)); return true;
    default: return false;
  }
  // clang-format on
}

/// Decodes one big-endian value as a double (exact for every integer below 2^53).
double decodeReal(const uint8_t* p, ValueType type) {
  double out = 0.0;
  visitBigEndian(p, type, [&](auto v) { out = double(v); });
  return out;
}

/// Decodes one big-endian integer value; false when it is a float or does not fit int64.
bool decodeInt(const uint8_t* p, ValueType type, int64_t* out) {
  bool ok = false;
  visitBigEndian(p, type, [&](auto v) {
    using T = decltype(v);
    if constexpr (std::is_same_v<T, uint64_t>) {
      ok = v <= uint64_t(INT64_MAX);
      if (ok) *out = int64_t(v);
    } else if constexpr (std::is_integral_v<T>) {
      *out = int64_t(v);
      ok = true;
    }
  });
  return ok;
}

/// Names of cell arrays that hold region ids, best first (compared case-insensitively).
int labelRank(std::string_view name) {
  static const char* kNames[] = {"label",     "labels",      "tet_labels", "gmsh:physical",
                                 "medit:ref", "materialids", "material",   "cellentityids",
                                 "region",    "tetgen:ref"};
  std::string n(name);
  std::transform(n.begin(), n.end(), n.begin(),
                 [](unsigned char c) { return char(std::tolower(c)); });
  for (size_t i = 0; i < sizeof kNames / sizeof kNames[0]; ++i) {
    if (n == kNames[i]) return int(i);
  }
  return -1;
}

std::vector<std::string_view> splitTokens(std::string_view line) {
  std::vector<std::string_view> out;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    size_t start = i;
    while (i < line.size() && !std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    if (i > start) out.push_back(line.substr(start, i - start));
  }
  return out;
}

std::string num(uint64_t v) {
  return std::to_string(v);
}

class VtkReader {
 public:
  VtkReader(const std::string& path, const std::vector<uint8_t>& bytes)
      : path_(path),
        text_(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()), path),
        bin_(bytes.data(), bytes.size(), path) {}

  StatusOr<lod::TetMesh> run();

 private:
  enum class Section { kNone, kCell, kPoint };

  Status readHeader();
  Status readPoints(const std::vector<std::string_view>& args);
  Status readCells(const std::vector<std::string_view>& args);
  Status readCellTypes(const std::vector<std::string_view>& args);
  Status readScalars(const std::vector<std::string_view>& args);
  Status readField(const std::vector<std::string_view>& args);
  Status skipMetadata();
  Status finish(lod::TetMesh* mesh);

  /// Rest of the current line, split into tokens (header lines are always text).
  std::vector<std::string_view> lineArgs() {
    std::string_view rest;
    if (!text_.nextLine(&rest)) return {};
    return splitTokens(rest);
  }
  Status parseCount(std::string_view tok, const char* what, uint64_t* out) {
    int64_t v;
    if (!parseInt(tok, &v) || v < 0) {
      return text_.error(std::string("expected ") + what + " (a count >= 0), found '" +
                         std::string(tok.substr(0, 40)) + "'");
    }
    *out = uint64_t(v);
    return Status::ok();
  }
  Status parseType(std::string_view tok, ValueType* type) {
    if (!parseValueType(tok, type)) {
      return text_.error("expected a data type (float, double, int, vtktypeint64, ...), found '" +
                         std::string(tok.substr(0, 40)) + "'");
    }
    return Status::ok();
  }
  Status missing(const char* keyword, const char* what) {
    return text_.error(std::string(keyword) + ": expected " + what);
  }
  /// Makes sure `count` values fit in what is left of the file, before anything is allocated.
  Status checkRoom(uint64_t count, ValueType type, const char* what) {
    uint64_t remaining;
    uint64_t need_each;
    if (binary_) {
      remaining = text_.text().size() - text_.offset();
      need_each = valueSize(type);
      if (type == ValueType::kBit) {
        if ((count + 7) / 8 <= remaining) return Status::ok();
        need_each = 1;
        count = (count + 7) / 8;
      }
    } else {
      remaining = text_.text().size() - text_.offset() + 1;
      need_each = 2;  // a digit and a separator
    }
    if (need_each != 0 && count > remaining / need_each) {
      return Status(
          StatusCode::kTruncated,
          binary_ ? path_ + ": byte " + num(text_.offset()) + ": " + what + " announces " +
                        num(count) + " values but only " + num(remaining) + " bytes remain"
                  : path_ + ":" + num(keyword_line_) + ": " + what + " announces " + num(count) +
                        " values but only " + num(remaining - 1) + " bytes remain");
    }
    return Status::ok();
  }
  /// Binary data starts on the line after its header; the text cursor already is there.
  void beginBinary() { bin_.seek(text_.offset()); }
  void endBinary() { text_.setOffset(bin_.offset()); }

  /// Reads `count` values of `type` as doubles (any numeric type).
  Status readReals(ValueType type, uint64_t count, const char* what, std::vector<double>* out);
  /// Reads `count` values of an integer `type`.
  Status readInts(ValueType type, uint64_t count, const char* what, std::vector<int64_t>* out);
  /// Skips `count` values of `type`.
  Status skipValues(ValueType type, uint64_t count, const char* what);

  const std::string& path_;
  TextCursor text_;
  ByteCursor bin_;
  bool binary_ = false;
  int version_major_ = 0;
  Section section_ = Section::kNone;
  uint64_t section_count_ = 0;
  /// Line of the keyword (or FIELD array header) whose data is being read, for messages.
  size_t keyword_line_ = 0;

  bool have_points_ = false, have_cells_ = false, have_types_ = false;
  std::vector<float> positions_;
  std::vector<int64_t> offsets_;  // cell c uses connectivity_[offsets_[c], offsets_[c+1])
  std::vector<int64_t> connectivity_;
  std::vector<int64_t> types_;
  std::vector<double> labels_;
  int labels_rank_ = -1;
};

Status VtkReader::readReals(ValueType type, uint64_t count, const char* what,
                            std::vector<double>* out) {
  if (type == ValueType::kString || type == ValueType::kBit) {
    return Status(StatusCode::kUnsupported, path_ + ":" + num(text_.line()) + ": " + what +
                                                ": bit and string arrays are not supported here");
  }
  TETLOD_RETURN_IF_ERROR(checkRoom(count, type, what));
  out->clear();
  out->reserve(size_t(count));
  if (binary_) {
    beginBinary();
    const size_t size = valueSize(type);
    for (uint64_t i = 0; i < count; ++i) {
      uint8_t buf[8];
      if (!bin_.read(buf, size)) return bin_.truncated(std::string(what) + " values");
      out->push_back(decodeReal(buf, type));
    }
    endBinary();
    return Status::ok();
  }
  for (uint64_t i = 0; i < count; ++i) {
    double v;
    TETLOD_RETURN_IF_ERROR(text_.nextDouble(&v, what));
    out->push_back(v);
  }
  return Status::ok();
}

Status VtkReader::readInts(ValueType type, uint64_t count, const char* what,
                           std::vector<int64_t>* out) {
  if (!isIntegerType(type)) {
    return text_.error(std::string(what) + ": expected an integer data type");
  }
  TETLOD_RETURN_IF_ERROR(checkRoom(count, type, what));
  out->clear();
  out->reserve(size_t(count));
  if (binary_) {
    beginBinary();
    const size_t size = valueSize(type);
    for (uint64_t i = 0; i < count; ++i) {
      uint8_t buf[8];
      if (!bin_.read(buf, size)) return bin_.truncated(std::string(what) + " values");
      int64_t v;
      if (!decodeInt(buf, type, &v)) {
        return Status(StatusCode::kOutOfRange, path_ + ": byte " + num(bin_.offset() - size) +
                                                   ": " + what + " value too large");
      }
      out->push_back(v);
    }
    endBinary();
    return Status::ok();
  }
  for (uint64_t i = 0; i < count; ++i) {
    int64_t v;
    TETLOD_RETURN_IF_ERROR(text_.nextInt(&v, what));
    out->push_back(v);
  }
  return Status::ok();
}

Status VtkReader::skipValues(ValueType type, uint64_t count, const char* what) {
  if (type == ValueType::kString) {
    return Status(StatusCode::kUnsupported, path_ + ":" + num(text_.line()) + ": " + what +
                                                ": string arrays are not supported");
  }
  TETLOD_RETURN_IF_ERROR(checkRoom(count, type, what));
  if (binary_) {
    beginBinary();
    uint64_t bytes = type == ValueType::kBit ? (count + 7) / 8 : count * valueSize(type);
    if (!bin_.skip(size_t(bytes))) return bin_.truncated(std::string(what) + " values");
    endBinary();
    return Status::ok();
  }
  for (uint64_t i = 0; i < count; ++i) {
    std::string_view tok;
    if (!text_.next(&tok)) return text_.endOfFile(std::string(what) + " values");
  }
  return Status::ok();
}

Status VtkReader::readHeader() {
  std::string_view line;
  if (text_.text().empty()) {
    return Status(StatusCode::kTruncated,
                  path_ + ": empty file, expected '# vtk DataFile Version'");
  }
  text_.nextLine(&line);
  constexpr std::string_view kMagic = "# vtk DataFile Version";
  if (line.size() < kMagic.size() || !equalsNoCase(line.substr(0, kMagic.size()), kMagic)) {
    return Status(StatusCode::kParseError,
                  path_ + ":1: expected '# vtk DataFile Version x.y' (a VTK legacy file), found '" +
                      std::string(line.substr(0, 40)) + "'");
  }
  std::vector<std::string_view> v = splitTokens(line.substr(kMagic.size()));
  double version = 0;
  if (v.empty() || !parseDouble(v[0], &version)) {
    return Status(StatusCode::kParseError,
                  path_ + ":1: expected a version number after '" + std::string(kMagic) + "'");
  }
  if (version < 2.0 || version > 5.1 + 1e-9) {
    return Status(StatusCode::kUnsupported, path_ + ":1: VTK legacy version " + std::string(v[0]) +
                                                " is not supported (expected 2.0 to 5.1)");
  }
  version_major_ = int(version);
  if (!text_.nextLine(&line)) return text_.endOfFile("the title line");
  std::string_view mode;
  if (!text_.next(&mode)) return text_.endOfFile("ASCII or BINARY");
  if (equalsNoCase(mode, "ASCII")) {
    binary_ = false;
  } else if (equalsNoCase(mode, "BINARY")) {
    binary_ = true;
  } else {
    return text_.error("expected ASCII or BINARY, found '" + std::string(mode.substr(0, 40)) + "'");
  }
  lineArgs();
  std::string_view tok;
  if (!text_.next(&tok)) return text_.endOfFile("'DATASET UNSTRUCTURED_GRID'");
  if (!equalsNoCase(tok, "DATASET")) {
    return text_.error("expected 'DATASET', found '" + std::string(tok.substr(0, 40)) + "'");
  }
  auto args = lineArgs();
  if (args.empty()) return text_.error("DATASET: expected a dataset type");
  if (!equalsNoCase(args[0], "UNSTRUCTURED_GRID")) {
    return Status(StatusCode::kUnsupported, path_ + ":" + num(text_.line() - 1) + ": dataset " +
                                                std::string(args[0].substr(0, 40)) +
                                                " is not supported (expected UNSTRUCTURED_GRID)");
  }
  return Status::ok();
}

StatusOr<lod::TetMesh> VtkReader::run() {
  TETLOD_RETURN_IF_ERROR(readHeader());
  std::string_view tok;
  while (text_.next(&tok)) {
    std::string key(tok);
    std::transform(key.begin(), key.end(), key.begin(),
                   [](unsigned char c) { return char(std::toupper(c)); });
    const size_t keyword_line = text_.line();
    keyword_line_ = keyword_line;
    auto args = lineArgs();
    if (key == "POINTS") {
      TETLOD_RETURN_IF_ERROR(readPoints(args));
    } else if (key == "CELLS") {
      TETLOD_RETURN_IF_ERROR(readCells(args));
    } else if (key == "CELL_TYPES") {
      TETLOD_RETURN_IF_ERROR(readCellTypes(args));
    } else if (key == "CELL_DATA" || key == "POINT_DATA") {
      if (args.empty()) return missing(key.c_str(), "a count");
      TETLOD_RETURN_IF_ERROR(parseCount(args[0], "the number of values", &section_count_));
      if (section_count_ > kMaxCount)
        return text_.error(key + ": count " + num(section_count_) + " is too large");
      section_ = key == "CELL_DATA" ? Section::kCell : Section::kPoint;
    } else if (key == "FIELD") {
      TETLOD_RETURN_IF_ERROR(readField(args));
    } else if (key == "METADATA") {
      TETLOD_RETURN_IF_ERROR(skipMetadata());
    } else if (section_ != Section::kNone && key == "SCALARS") {
      TETLOD_RETURN_IF_ERROR(readScalars(args));
    } else if (section_ != Section::kNone &&
               (key == "VECTORS" || key == "NORMALS" || key == "TENSORS" || key == "TENSORS6" ||
                key == "GLOBAL_IDS" || key == "PEDIGREE_IDS" || key == "TEXTURE_COORDINATES")) {
      // VECTORS name type | TEXTURE_COORDINATES name dim type | GLOBAL_IDS name type
      size_t type_arg = key == "TEXTURE_COORDINATES" ? 2 : 1;
      if (args.size() <= type_arg) return missing(key.c_str(), "a name and a data type");
      uint64_t comps = key == "VECTORS" || key == "NORMALS" ? 3
                       : key == "TENSORS"                   ? 9
                       : key == "TENSORS6"                  ? 6
                                                            : 1;
      if (key == "TEXTURE_COORDINATES") {
        TETLOD_RETURN_IF_ERROR(parseCount(args[1], "the texture coordinate dimension", &comps));
        if (comps < 1 || comps > 3)
          return text_.error("TEXTURE_COORDINATES: expected dimension 1..3");
      }
      ValueType type;
      TETLOD_RETURN_IF_ERROR(parseType(args[type_arg], &type));
      TETLOD_RETURN_IF_ERROR(skipValues(type, section_count_ * comps, key.c_str()));
    } else if (section_ != Section::kNone && key == "COLOR_SCALARS") {
      if (args.size() < 2) return missing("COLOR_SCALARS", "a name and a component count");
      uint64_t comps;
      TETLOD_RETURN_IF_ERROR(parseCount(args[1], "the number of color components", &comps));
      if (comps > 16) return text_.error("COLOR_SCALARS: expected at most 16 components");
      TETLOD_RETURN_IF_ERROR(skipValues(binary_ ? ValueType::kU8 : ValueType::kF32,
                                        section_count_ * comps, "COLOR_SCALARS"));
    } else if (key == "LOOKUP_TABLE") {
      // A stand-alone table: LOOKUP_TABLE name size, then size RGBA entries.
      if (args.size() < 2) return missing("LOOKUP_TABLE", "a name and a size");
      uint64_t size;
      TETLOD_RETURN_IF_ERROR(parseCount(args[1], "the lookup table size", &size));
      if (size > (uint64_t(1) << 40)) return text_.error("LOOKUP_TABLE: size too large");
      TETLOD_RETURN_IF_ERROR(
          skipValues(binary_ ? ValueType::kU8 : ValueType::kF32, size * 4, "LOOKUP_TABLE"));
    } else {
      return Status(
          StatusCode::kParseError,
          path_ + ":" + num(keyword_line) + ": unexpected keyword '" +
              std::string(tok.substr(0, 40)) +
              "' (expected POINTS, CELLS, CELL_TYPES, CELL_DATA, POINT_DATA or an attribute)");
    }
  }
  lod::TetMesh mesh;
  TETLOD_RETURN_IF_ERROR(finish(&mesh));
  return mesh;
}

Status VtkReader::readPoints(const std::vector<std::string_view>& args) {
  if (have_points_) return text_.error("second POINTS section");
  have_points_ = true;
  if (args.size() < 2) return missing("POINTS", "a count and a data type");
  uint64_t n;
  ValueType type;
  TETLOD_RETURN_IF_ERROR(parseCount(args[0], "the number of points", &n));
  TETLOD_RETURN_IF_ERROR(parseType(args[1], &type));
  if (n >= uint64_t(UINT32_MAX)) {
    return Status(StatusCode::kUnsupported,
                  path_ + ":" + num(text_.line()) + ": more than 2^32-1 points");
  }
  auto nonFinite = [&](uint64_t i, double v, const std::string& where) {
    return Status(StatusCode::kNonFinite, path_ + where + ": point " + num(i / 3) +
                                              " has the coordinate " + std::to_string(v) +
                                              " (expected a finite float)");
  };
  if (type == ValueType::kString || type == ValueType::kBit) {
    return Status(
        StatusCode::kUnsupported,
        path_ + ":" + num(keyword_line_) + ": POINTS: bit and string arrays are not supported");
  }
  TETLOD_RETURN_IF_ERROR(checkRoom(n * 3, type, "POINTS"));
  positions_.resize(size_t(n) * 3);
  if (binary_) {
    beginBinary();
    const size_t size = valueSize(type);
    for (uint64_t i = 0; i < n * 3; ++i) {
      uint8_t buf[8];
      const size_t at = bin_.offset();
      if (!bin_.read(buf, size)) return bin_.truncated("POINTS values");
      double v = decodeReal(buf, type);
      if (!toFiniteFloat(v, &positions_[size_t(i)])) return nonFinite(i, v, ": byte " + num(at));
    }
    endBinary();
    return Status::ok();
  }
  for (uint64_t i = 0; i < n * 3; ++i) {
    double v;
    TETLOD_RETURN_IF_ERROR(text_.nextDouble(&v, "a point coordinate"));
    if (!toFiniteFloat(v, &positions_[size_t(i)])) return nonFinite(i, v, ":" + num(text_.line()));
  }
  return Status::ok();
}

Status VtkReader::readCells(const std::vector<std::string_view>& args) {
  if (have_cells_) return text_.error("second CELLS section");
  have_cells_ = true;
  if (args.size() < 2) return missing("CELLS", "two counts");
  uint64_t a, b;
  TETLOD_RETURN_IF_ERROR(parseCount(args[0], "the number of cells", &a));
  TETLOD_RETURN_IF_ERROR(parseCount(args[1], "the size of the cell list", &b));
  std::string_view next;
  if (version_major_ >= 5 && text_.peek(&next) && equalsNoCase(next, "OFFSETS")) {
    // VTK 5.1: CELLS nOffsets nConnectivity, then OFFSETS type / CONNECTIVITY type arrays.
    text_.next(&next);
    auto oargs = lineArgs();
    if (oargs.empty()) return missing("OFFSETS", "a data type");
    ValueType otype;
    TETLOD_RETURN_IF_ERROR(parseType(oargs[0], &otype));
    TETLOD_RETURN_IF_ERROR(readInts(otype, a, "OFFSETS", &offsets_));
    std::string_view kw;
    if (!text_.next(&kw)) return text_.endOfFile("'CONNECTIVITY'");
    if (!equalsNoCase(kw, "CONNECTIVITY")) {
      return text_.error("expected 'CONNECTIVITY', found '" + std::string(kw.substr(0, 40)) + "'");
    }
    auto cargs = lineArgs();
    if (cargs.empty()) return missing("CONNECTIVITY", "a data type");
    ValueType ctype;
    TETLOD_RETURN_IF_ERROR(parseType(cargs[0], &ctype));
    TETLOD_RETURN_IF_ERROR(readInts(ctype, b, "CONNECTIVITY", &connectivity_));
    if (offsets_.empty()) offsets_.push_back(0);
    if (offsets_[0] != 0) return text_.error("OFFSETS: expected the first offset to be 0");
    for (size_t i = 1; i < offsets_.size(); ++i) {
      if (offsets_[i] < offsets_[i - 1]) {
        return Status(StatusCode::kParseError, path_ + ": OFFSETS: offset " + num(i) + " (" +
                                                   std::to_string(offsets_[i]) +
                                                   ") is smaller than the one before it");
      }
    }
    if (uint64_t(offsets_.back()) != b) {
      return Status(StatusCode::kParseError, path_ + ": OFFSETS: the last offset is " +
                                                 std::to_string(offsets_.back()) +
                                                 ", expected the connectivity size " + num(b));
    }
    return Status::ok();
  }
  // Count + indices form: n cells, b integers in all (each cell: npts, then npts indices).
  if (a > b)
    return text_.error("CELLS: " + num(a) + " cells cannot fit in a list of " + num(b) +
                       " integers");
  std::vector<int64_t> list;
  TETLOD_RETURN_IF_ERROR(readInts(binary_ ? ValueType::kI32 : ValueType::kI64, b, "CELLS", &list));
  offsets_.clear();
  offsets_.reserve(size_t(a) + 1);
  connectivity_.clear();
  connectivity_.reserve(size_t(b - a));
  offsets_.push_back(0);
  size_t p = 0;
  for (uint64_t c = 0; c < a; ++c) {
    if (p >= list.size()) {
      return Status(StatusCode::kParseError, path_ + ": CELLS: the list of " + num(b) +
                                                 " integers ends before cell " + num(c));
    }
    int64_t npts = list[p++];
    if (npts < 0 || uint64_t(npts) > list.size() - p) {
      return Status(StatusCode::kParseError, path_ + ": CELLS: cell " + num(c) + " announces " +
                                                 std::to_string(npts) +
                                                 " points, more than the list holds");
    }
    connectivity_.insert(connectivity_.end(), list.begin() + std::ptrdiff_t(p),
                         list.begin() + std::ptrdiff_t(p + size_t(npts)));
    p += size_t(npts);
    offsets_.push_back(int64_t(connectivity_.size()));
  }
  if (p != list.size()) {
    return Status(StatusCode::kParseError, path_ + ": CELLS: " + num(a) + " cells use " + num(p) +
                                               " integers, but the header announces " + num(b));
  }
  return Status::ok();
}

Status VtkReader::readCellTypes(const std::vector<std::string_view>& args) {
  if (have_types_) return text_.error("second CELL_TYPES section");
  have_types_ = true;
  if (args.empty()) return missing("CELL_TYPES", "a count");
  uint64_t n;
  TETLOD_RETURN_IF_ERROR(parseCount(args[0], "the number of cell types", &n));
  return readInts(binary_ ? ValueType::kI32 : ValueType::kI64, n, "CELL_TYPES", &types_);
}

Status VtkReader::readScalars(const std::vector<std::string_view>& args) {
  // SCALARS name type [numComp], then LOOKUP_TABLE name, then the values.
  if (args.size() < 2) return missing("SCALARS", "a name and a data type");
  ValueType type;
  TETLOD_RETURN_IF_ERROR(parseType(args[1], &type));
  uint64_t comps = 1;
  if (args.size() >= 3)
    TETLOD_RETURN_IF_ERROR(parseCount(args[2], "the number of components", &comps));
  if (comps < 1 || comps > 4) return text_.error("SCALARS: expected 1 to 4 components");
  // vtkDataReader requires the table name line too ("LOOKUP_TABLE default").
  std::string_view next;
  if (!text_.next(&next)) return text_.endOfFile("'LOOKUP_TABLE' after SCALARS");
  if (!equalsNoCase(next, "LOOKUP_TABLE")) {
    return text_.error("expected 'LOOKUP_TABLE' after SCALARS, found '" +
                       std::string(next.substr(0, 40)) + "'");
  }
  lineArgs();
  int rank = labelRank(args[0]);
  if (section_ == Section::kCell && comps == 1 && rank >= 0 &&
      (labels_rank_ < 0 || rank < labels_rank_) && type != ValueType::kBit) {
    labels_rank_ = rank;
    return readReals(type, section_count_, "SCALARS", &labels_);
  }
  return skipValues(type, section_count_ * comps, "SCALARS");
}

Status VtkReader::readField(const std::vector<std::string_view>& args) {
  // FIELD name numArrays; per array: name numComponents numTuples type, then the values.
  if (args.size() < 2) return missing("FIELD", "a name and the number of arrays");
  uint64_t arrays;
  TETLOD_RETURN_IF_ERROR(parseCount(args[1], "the number of arrays", &arrays));
  for (uint64_t i = 0; i < arrays; ++i) {
    std::string_view name;
    if (!text_.next(&name)) return text_.endOfFile("a FIELD array name");
    keyword_line_ = text_.line();
    auto a = lineArgs();
    if (name == "NULL_ARRAY") continue;
    if (a.size() < 3) return missing("FIELD array", "numComponents numTuples dataType");
    uint64_t comps, tuples;
    ValueType type;
    TETLOD_RETURN_IF_ERROR(parseCount(a[0], "the number of components", &comps));
    TETLOD_RETURN_IF_ERROR(parseCount(a[1], "the number of tuples", &tuples));
    TETLOD_RETURN_IF_ERROR(parseType(a[2], &type));
    if (comps > 1024) return text_.error("FIELD array: expected at most 1024 components");
    if (tuples > kMaxCount)
      return text_.error("FIELD array: " + num(tuples) + " tuples is too many");
    int rank = labelRank(name);
    if (section_ == Section::kCell && comps == 1 && tuples == section_count_ && rank >= 0 &&
        (labels_rank_ < 0 || rank < labels_rank_) && type != ValueType::kBit &&
        type != ValueType::kString) {
      labels_rank_ = rank;
      TETLOD_RETURN_IF_ERROR(readReals(type, tuples, "FIELD array", &labels_));
    } else {
      TETLOD_RETURN_IF_ERROR(skipValues(type, comps * tuples, "FIELD array"));
    }
    std::string_view next;
    if (text_.peek(&next) && equalsNoCase(next, "METADATA")) {
      text_.next(&next);
      lineArgs();
      TETLOD_RETURN_IF_ERROR(skipMetadata());
    }
  }
  return Status::ok();
}

Status VtkReader::skipMetadata() {
  // METADATA blocks (VTK 8+) are text lines ending with an empty line.
  std::string_view line;
  while (text_.nextLine(&line)) {
    if (line.find_first_not_of(" \t\r") == std::string_view::npos) return Status::ok();
  }
  return Status::ok();
}

Status VtkReader::finish(lod::TetMesh* mesh) {
  // VTK writes CELLS 0 0 and CELL_TYPES 0 for a grid without cells, so both are required: a
  // file cut short before them is reported as truncated, not read as a mesh without tets.
  if (!have_points_) return text_.endOfFile("a POINTS section");
  if (!have_cells_) return text_.endOfFile("a CELLS section");
  if (!have_types_) return text_.endOfFile("a CELL_TYPES section");
  const size_t cells = offsets_.empty() ? 0 : offsets_.size() - 1;
  if (types_.size() != cells) {
    return Status(StatusCode::kParseError, path_ + ": CELL_TYPES lists " + num(types_.size()) +
                                               " types for " + num(cells) + " cells");
  }
  const size_t nv = positions_.size() / 3;
  mesh->positions = std::move(positions_);
  std::vector<size_t> tet_cells;
  for (size_t c = 0; c < cells; ++c) {
    int64_t type = types_[c];
    if (type != kVtkTetra && type != kVtkQuadraticTetra) continue;
    const int64_t npts = offsets_[c + 1] - offsets_[c];
    const int64_t want = type == kVtkTetra ? 4 : 10;
    if (npts != want) {
      return Status(StatusCode::kParseError,
                    path_ + ": cell " + num(c) + " of type " + std::to_string(type) + " has " +
                        std::to_string(npts) + " points, expected " + std::to_string(want));
    }
    for (int k = 0; k < 4; ++k) {
      int64_t v = connectivity_[size_t(offsets_[c]) + size_t(k)];
      if (v < 0 || uint64_t(v) >= nv) {
        return Status(StatusCode::kOutOfRange, path_ + ": cell " + num(c) + " references point " +
                                                   std::to_string(v) + ", but there are " +
                                                   num(nv) + " points");
      }
      mesh->tets.push_back(uint32_t(v));
    }
    tet_cells.push_back(c);
  }
  if (labels_rank_ >= 0) {
    if (labels_.size() != cells) {
      return Status(StatusCode::kParseError, path_ + ": CELL_DATA holds " + num(labels_.size()) +
                                                 " values for " + num(cells) + " cells");
    }
    bool integral = true;
    for (size_t c : tet_cells) {
      double v = labels_[c];
      if (!(v == std::floor(v) && v >= double(INT32_MIN) && v <= double(INT32_MAX)))
        integral = false;
    }
    if (integral && !tet_cells.empty()) {
      mesh->tet_labels.reserve(tet_cells.size());
      for (size_t c : tet_cells) mesh->tet_labels.push_back(int32_t(labels_[c]));
    }
  }
  return validateReadMesh(path_, *mesh);
}

// ------------------------------------------------------------------------------- writer

template <typename T>
void writeBigEndian(AtomicFile& file, T value) {
  uint8_t buf[sizeof(T)];
  std::memcpy(buf, &value, sizeof(T));
  std::reverse(buf, buf + sizeof(T));
  file.write(buf, sizeof(T));
}

}  // namespace

StatusOr<lod::TetMesh> readVtkLegacy(const std::string& path, const std::vector<uint8_t>& bytes) {
  VtkReader reader(path, bytes);
  return reader.run();
}

Status writeVtkLegacy(AtomicFile& file, const lod::TetMesh& mesh, TetMeshFormat format) {
  if (format != TetMeshFormat::kVtkAscii && format != TetMeshFormat::kVtkBinary) {
    return Status(
        StatusCode::kInvalidArgument,
        file.path() + ": writeVtkLegacy called with the format " + tetMeshFormatName(format));
  }
  const bool binary = format == TetMeshFormat::kVtkBinary;
  const size_t nv = mesh.vertexCount(), nt = mesh.tetCount();
  if (nv > size_t(INT32_MAX) || nt > size_t(INT32_MAX) / 5) {
    return Status(StatusCode::kInvalidArgument,
                  file.path() +
                      ": VTK legacy 4.2 stores cells as 32-bit ints; the mesh is too large "
                      "(use .vtu)");
  }
  file.write("# vtk DataFile Version 4.2\ntetlod tet mesh\n");
  file.write(binary ? "BINARY\n" : "ASCII\n");
  file.write("DATASET UNSTRUCTURED_GRID\nPOINTS ");
  file.writeInt(int64_t(nv));
  file.write(" float\n");
  for (size_t v = 0; v < nv; ++v) {
    for (int k = 0; k < 3; ++k) {
      float c = mesh.positions[3 * v + size_t(k)];
      if (binary) {
        writeBigEndian(file, c);
      } else {
        file.writeFloat(c);
        file.write(k < 2 ? " " : "\n");
      }
    }
  }
  if (binary) file.write("\n");
  file.write("CELLS ");
  file.writeInt(int64_t(nt));
  file.write(" ");
  file.writeInt(int64_t(nt * 5));
  file.write("\n");
  for (size_t t = 0; t < nt; ++t) {
    if (binary) {
      writeBigEndian<int32_t>(file, 4);
      for (int k = 0; k < 4; ++k)
        writeBigEndian<int32_t>(file, int32_t(mesh.tets[4 * t + size_t(k)]));
    } else {
      file.write("4");
      for (int k = 0; k < 4; ++k) {
        file.write(" ");
        file.writeInt(mesh.tets[4 * t + size_t(k)]);
      }
      file.write("\n");
    }
  }
  if (binary) file.write("\n");
  file.write("CELL_TYPES ");
  file.writeInt(int64_t(nt));
  file.write("\n");
  for (size_t t = 0; t < nt; ++t) {
    if (binary) {
      writeBigEndian<int32_t>(file, kVtkTetra);
    } else {
      file.write("10\n");
    }
  }
  if (binary) file.write("\n");
  if (!mesh.tet_labels.empty()) {
    file.write("CELL_DATA ");
    file.writeInt(int64_t(nt));
    file.write("\nSCALARS label int 1\nLOOKUP_TABLE default\n");
    for (size_t t = 0; t < nt; ++t) {
      if (binary) {
        writeBigEndian<int32_t>(file, mesh.tet_labels[t]);
      } else {
        file.writeInt(mesh.tet_labels[t]);
        file.write("\n");
      }
    }
    if (binary) file.write("\n");
  }
  return Status::ok();
}

}  // namespace tetlod::io::detail
