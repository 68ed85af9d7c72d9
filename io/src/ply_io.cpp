// PLY (Stanford polygon format) surfaces: a text header ("ply", "format ascii|binary_little_endian
// 1.0", "element <name> <count>", "property <type> <name>", "property list <count type>
// <index type> <name>", comments, "end_header"), then the elements in header order. Vertices
// take the x, y, z properties; faces the list 'vertex_indices' (or 'vertex_index'); every other
// element and property is skipped. Types: char/uchar/short/ushort/int/uint/float/double and the
// int8..float64 aliases. binary_big_endian is reported as unsupported.
#include <cmath>
#include <cstring>
#include <limits>

#include "surface_formats.h"

namespace tetlod::io::detail {

namespace {

enum class PlyType { kInt8, kUInt8, kInt16, kUInt16, kInt32, kUInt32, kFloat32, kFloat64 };

bool parsePlyType(std::string_view name, PlyType* type) {
  static const struct {
    const char* name;
    PlyType type;
  } kTypes[] = {{"char", PlyType::kInt8},      {"int8", PlyType::kInt8},
                {"uchar", PlyType::kUInt8},    {"uint8", PlyType::kUInt8},
                {"short", PlyType::kInt16},    {"int16", PlyType::kInt16},
                {"ushort", PlyType::kUInt16},  {"uint16", PlyType::kUInt16},
                {"int", PlyType::kInt32},      {"int32", PlyType::kInt32},
                {"uint", PlyType::kUInt32},    {"uint32", PlyType::kUInt32},
                {"float", PlyType::kFloat32},  {"float32", PlyType::kFloat32},
                {"double", PlyType::kFloat64}, {"float64", PlyType::kFloat64}};
  for (const auto& t : kTypes) {
    if (name == t.name) {
      *type = t.type;
      return true;
    }
  }
  return false;
}

size_t plyTypeSize(PlyType type) {
  switch (type) {
    case PlyType::kInt8:
    case PlyType::kUInt8: return 1;
    case PlyType::kInt16:
    case PlyType::kUInt16: return 2;
    case PlyType::kInt32:
    case PlyType::kUInt32:
    case PlyType::kFloat32: return 4;
    case PlyType::kFloat64: return 8;
  }
  return 1;
}

bool isIntegral(PlyType type) { return type != PlyType::kFloat32 && type != PlyType::kFloat64; }

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::kFloat32;  ///< value type, or the item type of a list
  bool is_list = false;
  PlyType count_type = PlyType::kUInt8;
};

struct PlyElement {
  std::string name;
  int64_t count = 0;
  size_t header_line = 0;
  std::vector<PlyProperty> properties;
};

/// Reads one binary value as double (all PLY types fit a double exactly).
bool readBinary(ByteCursor& cur, PlyType type, double* out) {
  switch (type) {
    case PlyType::kInt8: { int8_t v; if (!cur.readValue(&v)) return false; *out = v; return true; }
    case PlyType::kUInt8: { uint8_t v; if (!cur.readValue(&v)) return false; *out = v; return true; }
    case PlyType::kInt16: { int16_t v; if (!cur.readValue(&v)) return false; *out = v; return true; }
    case PlyType::kUInt16: { uint16_t v; if (!cur.readValue(&v)) return false; *out = v; return true; }
    case PlyType::kInt32: { int32_t v; if (!cur.readValue(&v)) return false; *out = v; return true; }
    case PlyType::kUInt32: { uint32_t v; if (!cur.readValue(&v)) return false; *out = v; return true; }
    case PlyType::kFloat32: { float v; if (!cur.readValue(&v)) return false; *out = v; return true; }
    case PlyType::kFloat64: { double v; if (!cur.readValue(&v)) return false; *out = v; return true; }
  }
  return false;
}

/// Where the values of the data section come from: a ByteCursor (binary) or a token stream.
class PlyValueSource {
 public:
  PlyValueSource(const std::string& path, std::string_view text, size_t data_offset,
                 size_t data_line, bool binary)
      : path_(path), binary_(binary),
        bytes_(reinterpret_cast<const uint8_t*>(text.data()), text.size(), path),
        lines_(text, data_offset, data_line) {
    bytes_.seek(data_offset);
  }

  /// Next value as a double; `integral` asks for an integer token in ASCII files.
  Status next(PlyType type, bool integral, const std::string& what, double* out) {
    if (binary_) {
      if (!readBinary(bytes_, type, out)) return bytes_.truncated(what);
      return Status::ok();
    }
    while (token_ == tokens_.size()) {
      std::string_view line;
      if (!lines_.next(&line)) {
        return Status(StatusCode::kTruncated, path_ + ":" + std::to_string(lines_.line()) +
                                                  ": unexpected end of file, expected " + what);
      }
      splitTokens(line, &tokens_);
      token_ = 0;
    }
    std::string_view tok = tokens_[token_++];
    if (integral || isIntegral(type)) {
      int64_t v;
      if (!parseInt(tok, &v)) return error("expected " + what + ", found " + quoted(tok));
      *out = double(v);
    } else if (!parseDouble(tok, out)) {
      return error("expected " + what + ", found " + quoted(tok));
    }
    return Status::ok();
  }

  /// Error at the current position ("path:line" or "path: byte N").
  Status error(const std::string& message, StatusCode code = StatusCode::kParseError) const {
    return Status(code, where() + ": " + message);
  }
  std::string where() const {
    return binary_ ? path_ + ": byte " + std::to_string(bytes_.offset())
                   : path_ + ":" + std::to_string(lines_.line());
  }
  bool binary() const { return binary_; }
  size_t remaining() const { return binary_ ? bytes_.remaining() : lines_.remaining(); }

 private:
  const std::string& path_;
  bool binary_;
  ByteCursor bytes_;
  LineReader lines_;
  std::vector<std::string_view> tokens_;
  size_t token_ = 0;
};

}  // namespace

StatusOr<lod::TriangleMesh> readPly(const std::string& path, const uint8_t* data, size_t size) {
  std::string_view text(reinterpret_cast<const char*>(data), size);
  LineReader lines(text);
  std::vector<std::string_view> tokens;
  std::string_view line;
  auto at = [&]() { return path + ":" + std::to_string(lines.line()); };

  if (!lines.next(&line) || line != "ply") {
    return Status(StatusCode::kParseError, path + ":1: expected the magic line 'ply', found " +
                                               quoted(line.substr(0, 20)));
  }
  bool have_format = false, binary = false, have_end = false;
  std::vector<PlyElement> elements;
  while (lines.next(&line)) {
    splitTokens(line, &tokens);
    if (tokens.empty()) continue;
    std::string_view key = tokens[0];
    if (key == "comment" || key == "obj_info") continue;
    if (key == "end_header") {
      have_end = true;
      break;
    }
    if (key == "format") {
      if (tokens.size() != 3) {
        return Status(StatusCode::kParseError, at() + ": expected 'format <type> 1.0'");
      }
      if (tokens[1] == "ascii") {
        binary = false;
      } else if (tokens[1] == "binary_little_endian") {
        binary = true;
      } else if (tokens[1] == "binary_big_endian") {
        return Status(StatusCode::kUnsupported,
                      at() + ": binary_big_endian PLY is not supported, expected ascii or "
                             "binary_little_endian");
      } else {
        return Status(StatusCode::kParseError, at() + ": unknown PLY format " + quoted(tokens[1]) +
                                                   ", expected ascii or binary_little_endian");
      }
      if (tokens[2] != "1.0") {
        return Status(StatusCode::kUnsupported,
                      at() + ": PLY version " + quoted(tokens[2]) + ", expected 1.0");
      }
      have_format = true;
    } else if (key == "element") {
      PlyElement e;
      if (tokens.size() != 3 || !parseInt(tokens[2], &e.count) || e.count < 0) {
        return Status(StatusCode::kParseError, at() + ": expected 'element <name> <count>'");
      }
      e.name = std::string(tokens[1]);
      e.header_line = lines.line();
      elements.push_back(std::move(e));
    } else if (key == "property") {
      if (elements.empty()) {
        return Status(StatusCode::kParseError, at() + ": property before any element");
      }
      PlyProperty p;
      if (tokens.size() == 5 && tokens[1] == "list") {
        p.is_list = true;
        if (!parsePlyType(tokens[2], &p.count_type) || !parsePlyType(tokens[3], &p.type)) {
          return Status(StatusCode::kParseError,
                        at() + ": unknown type in list property, expected char, uchar, short, "
                               "ushort, int, uint, float, double or int8..float64");
        }
        if (!isIntegral(p.count_type)) {
          return Status(StatusCode::kParseError,
                        at() + ": list count type " + quoted(tokens[2]) + " is not an integer type");
        }
        p.name = std::string(tokens[4]);
      } else if (tokens.size() == 3) {
        if (!parsePlyType(tokens[1], &p.type)) {
          return Status(StatusCode::kParseError,
                        at() + ": unknown property type " + quoted(tokens[1]) +
                            ", expected char, uchar, short, ushort, int, uint, float, double or "
                            "int8..float64");
        }
        p.name = std::string(tokens[2]);
      } else {
        return Status(StatusCode::kParseError,
                      at() + ": expected 'property <type> <name>' or 'property list <count type> "
                             "<index type> <name>'");
      }
      elements.back().properties.push_back(std::move(p));
    } else {
      return Status(StatusCode::kParseError,
                    at() + ": unexpected header line starting with " + quoted(key));
    }
  }
  if (!have_end) {
    return Status(StatusCode::kTruncated,
                  at() + ": unexpected end of file, expected 'end_header'");
  }
  if (!have_format) {
    return Status(StatusCode::kParseError, at() + ": the header has no 'format' line");
  }
  const size_t data_offset = size - lines.remaining();
  const size_t data_line = lines.line() + 1;

  // Locate the vertex coordinates and face indices.
  const PlyElement* vertex_el = nullptr;
  const PlyElement* face_el = nullptr;
  int coord_prop[3] = {-1, -1, -1};
  int index_prop = -1;
  for (const PlyElement& e : elements) {
    if (e.name == "vertex" && !vertex_el) {
      vertex_el = &e;
      for (size_t i = 0; i < e.properties.size(); ++i) {
        for (int c = 0; c < 3; ++c) {
          if (e.properties[i].name == std::string(1, char('x' + c))) {
            if (e.properties[i].is_list) {
              return Status(StatusCode::kParseError,
                            path + ":" + std::to_string(e.header_line) + ": vertex property " +
                                e.properties[i].name + " is a list, expected a scalar");
            }
            coord_prop[c] = int(i);
          }
        }
      }
      for (int c = 0; c < 3; ++c) {
        if (coord_prop[c] < 0) {
          return Status(StatusCode::kParseError,
                        path + ":" + std::to_string(e.header_line) +
                            ": the vertex element has no property '" + char('x' + c) + "'");
        }
      }
    } else if (e.name == "face" && !face_el) {
      face_el = &e;
      for (size_t i = 0; i < e.properties.size(); ++i) {
        const PlyProperty& p = e.properties[i];
        if (p.is_list && (p.name == "vertex_indices" || p.name == "vertex_index")) {
          index_prop = int(i);
        }
      }
      if (index_prop < 0) {
        return Status(StatusCode::kParseError,
                      path + ":" + std::to_string(e.header_line) +
                          ": the face element has no list property 'vertex_indices'");
      }
      if (!isIntegral(e.properties[size_t(index_prop)].type)) {
        return Status(StatusCode::kParseError,
                      path + ":" + std::to_string(e.header_line) +
                          ": face indices have a floating-point type, expected an integer type");
      }
    }
  }
  if (!vertex_el) {
    return Status(StatusCode::kParseError, path + ": the header has no 'element vertex'");
  }
  if (!face_el) {
    return Status(StatusCode::kParseError, path + ": the header has no 'element face'");
  }
  if (vertex_el->count > int64_t(std::numeric_limits<uint32_t>::max())) {
    return Status(StatusCode::kOutOfRange,
                  path + ":" + std::to_string(vertex_el->header_line) +
                      ": more than 2^32 - 1 vertices");
  }

  // Every element needs a minimum number of bytes: check the counts against what is present
  // before anything is allocated.
  uint64_t needed = 0;
  const uint64_t available = size - data_offset;
  for (const PlyElement& e : elements) {
    uint64_t per = 0;
    for (const PlyProperty& p : e.properties) {
      // ASCII: a value takes one character and a separator.
      per += binary ? plyTypeSize(p.is_list ? p.count_type : p.type) : 2;
    }
    if (per == 0) continue;
    if (uint64_t(e.count) > (available + 1) / per ||
        needed + uint64_t(e.count) * per > available + 1) {
      return Status(StatusCode::kTruncated,
                    path + ":" + std::to_string(e.header_line) + ": element '" + e.name +
                        "' announces " + std::to_string(e.count) + " entries (at least " +
                        std::to_string(per) + " bytes each), but only " +
                        std::to_string(available) + " bytes of data follow the header");
    }
    needed += uint64_t(e.count) * per;
  }

  lod::TriangleMesh mesh;
  mesh.positions.reserve(size_t(vertex_el->count) * 3);
  PlyValueSource src(path, text, data_offset, data_line, binary);
  std::vector<uint32_t> polygon;
  for (const PlyElement& e : elements) {
    if (e.properties.empty()) continue;
    const bool is_vertex = &e == vertex_el, is_face = &e == face_el;
    for (int64_t n = 0; n < e.count; ++n) {
      float xyz[3] = {0, 0, 0};
      for (size_t pi = 0; pi < e.properties.size(); ++pi) {
        const PlyProperty& p = e.properties[pi];
        const std::string what = e.name + " " + std::to_string(n) + " property '" + p.name + "'";
        if (!p.is_list) {
          double v;
          TETLOD_RETURN_IF_ERROR(src.next(p.type, false, what, &v));
          for (int c = 0; c < 3; ++c) {
            if (is_vertex && coord_prop[c] == int(pi)) {
              xyz[c] = float(v);
              if (!std::isfinite(xyz[c])) {
                return src.error("vertex " + std::to_string(n) + " has a non-finite coordinate",
                                 StatusCode::kNonFinite);
              }
            }
          }
          continue;
        }
        double count_value;
        TETLOD_RETURN_IF_ERROR(src.next(p.count_type, true, "the length of " + what, &count_value));
        if (count_value < 0) {
          return src.error("negative list length " + std::to_string(int64_t(count_value)) +
                           " in " + what);
        }
        const uint64_t count = uint64_t(count_value);
        // Binary lists are checked against the bytes left; ASCII values are only ever stored
        // once read, so a wrong count there ends in a truncation error without a big allocation.
        if (src.binary() && count > src.remaining() / plyTypeSize(p.type)) {
          return src.error("list of " + std::to_string(count) + " values in " + what +
                               " does not fit in the " + std::to_string(src.remaining()) +
                               " bytes left",
                           StatusCode::kTruncated);
        }
        const bool indices = is_face && int(pi) == index_prop;
        if (indices && count < 3) {
          return src.error("face " + std::to_string(n) + " has " + std::to_string(count) +
                           " vertices, expected at least 3");
        }
        polygon.clear();
        for (uint64_t k = 0; k < count; ++k) {
          double v;
          TETLOD_RETURN_IF_ERROR(src.next(p.type, indices, what + " value", &v));
          if (!indices) continue;
          if (v < 0 || v >= double(vertex_el->count)) {
            return src.error("face " + std::to_string(n) + " uses vertex " +
                                 std::to_string(int64_t(v)) + ", expected 0 <= index < " +
                                 std::to_string(vertex_el->count),
                             StatusCode::kOutOfRange);
          }
          polygon.push_back(uint32_t(v));
        }
        appendFan(polygon, &mesh.triangles);
      }
      if (is_vertex) mesh.positions.insert(mesh.positions.end(), xyz, xyz + 3);
    }
  }
  return mesh;
}

void writePly(AtomicFile& file, const lod::TriangleMesh& mesh) {
  file.write("ply\nformat binary_little_endian 1.0\ncomment written by tetlod\nelement vertex ");
  file.writeInt(int64_t(mesh.vertexCount()));
  file.write("\nproperty float x\nproperty float y\nproperty float z\nelement face ");
  file.writeInt(int64_t(mesh.triangleCount()));
  file.write("\nproperty list uchar uint vertex_indices\nend_header\n");
  file.write(mesh.positions.data(), mesh.positions.size() * sizeof(float));
  for (size_t t = 0; t < mesh.triangleCount(); ++t) {
    file.writeLE(uint8_t(3));
    file.write(&mesh.triangles[3 * t], 3 * sizeof(uint32_t));
  }
}

}  // namespace tetlod::io::detail
