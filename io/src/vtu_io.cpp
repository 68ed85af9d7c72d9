// VTK XML UnstructuredGrid (.vtu) reader and writer.
//
// Follows the "VTK File Formats" document (XML formats section): a VTKFile element of type
// UnstructuredGrid holding Piece elements with Points, Cells (connectivity, offsets, types) and
// CellData. DataArray payloads are ascii text, inline base64 ("binary") or offsets into an
// AppendedData block (raw bytes after '_' or base64). Binary payloads start with a header of
// header_type words (UInt32 or UInt64): the byte count when uncompressed, or
// [nblocks, blocksize, lastblocksize, compressed size of each block] with vtkZLibDataCompressor.
// VTK base64-encodes a compressed header and its blocks as separate runs, so the decoder here
// works group by group (4 characters -> up to 3 bytes) and accepts padding at any group end:
// one run or several runs decode to the same bytes.
//
// Only tetrahedra are kept (cell type 10; quadratic tets, type 24, keep their 4 corners);
// every other cell is skipped. The cell data array "label" (else "gmsh:physical", "medit:ref",
// else the first single-component integer array) becomes tet_labels.
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <map>
#include <memory>

#include "tet_mesh_formats.h"

namespace tetlod::io::detail {
namespace {

constexpr int kVtkTetra = 10;
constexpr int kVtkQuadraticTetra = 24;
// zlib cannot expand data by more than about 1032:1; a block claiming more is corrupt, and
// checking this before allocating keeps a tiny file from asking for gigabytes.
constexpr uint64_t kMaxZlibRatio = 1100;

bool isXmlSpace(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }

std::string quoted(std::string_view s) {
  std::string out = "'";
  out += s.substr(0, 60);
  if (s.size() > 60) out += "...";
  out += "'";
  return out;
}

// ------------------------------------------------------------------ tolerant XML tag scanner

struct XmlTag {
  std::string name;
  std::map<std::string, std::string> attrs;
  bool is_end = false;        // </name>
  bool self_closing = false;  // <name ... />
  size_t begin = 0;           // offset of '<'
  size_t end = 0;             // offset just past '>'
  size_t line = 1;
  const std::string* attr(const std::string& key) const {
    auto it = attrs.find(key);
    return it == attrs.end() ? nullptr : &it->second;
  }
};

/// Scans elements of an XML text one tag at a time. Enough XML for VTK files: attributes in
/// single or double quotes, comments, processing instructions, and the common entities.
class XmlScanner {
 public:
  XmlScanner(std::string_view text, const std::string& path) : text_(text), path_(path) {}

  /// Next tag at or after the current position. Returns false at the end of the text
  /// (no more '<'), or sets *status on malformed markup.
  bool next(XmlTag* tag, Status* status) {
    while (true) {
      size_t lt = text_.find('<', pos_);
      if (lt == std::string_view::npos) {
        advanceTo(text_.size());
        return false;
      }
      advanceTo(lt);
      if (text_.compare(lt, 4, "<!--") == 0) {
        size_t close = text_.find("-->", lt + 4);
        if (close == std::string_view::npos) {
          *status = truncated("'-->' closing the comment");
          return false;
        }
        advanceTo(close + 3);
        continue;
      }
      if (text_.compare(lt, 2, "<?") == 0 || text_.compare(lt, 2, "<!") == 0) {
        size_t close = text_.find('>', lt + 2);
        if (close == std::string_view::npos) {
          *status = truncated("'>' closing the declaration");
          return false;
        }
        advanceTo(close + 1);
        continue;
      }
      return parseTag(tag, status);
    }
  }

  size_t pos() const { return pos_; }
  size_t line() const { return line_; }
  void advanceTo(size_t pos) {
    pos = std::min(pos, text_.size());
    if (pos > pos_) line_ += size_t(std::count(text_.begin() + pos_, text_.begin() + pos, '\n'));
    pos_ = pos;
  }
  Status error(const std::string& message) const {
    return Status(StatusCode::kParseError,
                  path_ + ":" + std::to_string(line_) + ": " + message);
  }
  Status truncated(const std::string& what) const {
    return Status(StatusCode::kTruncated,
                  path_ + ":" + std::to_string(line_) + ": unexpected end of file, expected " + what);
  }

 private:
  static bool isNameChar(char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == ':' || c == '-' ||
           c == '.';
  }

  bool parseTag(XmlTag* tag, Status* status) {
    *tag = XmlTag();
    tag->begin = pos_;
    tag->line = line_;
    size_t p = pos_ + 1;
    if (p < text_.size() && text_[p] == '/') {
      tag->is_end = true;
      ++p;
    }
    size_t name_begin = p;
    while (p < text_.size() && isNameChar(text_[p])) ++p;
    if (p == text_.size()) {
      *status = truncated("the rest of a tag");
      return false;
    }
    if (p == name_begin) {
      *status = error("expected an element name after '<', found " + quoted(text_.substr(p, 20)));
      return false;
    }
    tag->name = std::string(text_.substr(name_begin, p - name_begin));
    while (true) {
      while (p < text_.size() && isXmlSpace(text_[p])) ++p;
      if (p >= text_.size()) {
        *status = truncated("'>' closing <" + tag->name + ">");
        return false;
      }
      char c = text_[p];
      if (c == '>') {
        ++p;
        break;
      }
      if (c == '/' && p + 1 < text_.size() && text_[p + 1] == '>') {
        tag->self_closing = true;
        p += 2;
        break;
      }
      if (c == '/' && p + 1 >= text_.size()) {
        *status = truncated("'>' closing <" + tag->name + ">");
        return false;
      }
      size_t key_begin = p;
      while (p < text_.size() && isNameChar(text_[p])) ++p;
      if (p == key_begin) {
        *status = error("unexpected " + quoted(text_.substr(p, 1)) + " in <" + tag->name + ">");
        return false;
      }
      std::string key(text_.substr(key_begin, p - key_begin));
      while (p < text_.size() && isXmlSpace(text_[p])) ++p;
      if (p >= text_.size()) {
        *status = truncated("'=' after attribute " + key);
        return false;
      }
      if (text_[p] != '=') {
        *status = error("expected '=' after attribute " + key + " of <" + tag->name + ">");
        return false;
      }
      ++p;
      while (p < text_.size() && isXmlSpace(text_[p])) ++p;
      if (p >= text_.size()) {
        *status = truncated("a quoted value for attribute " + key);
        return false;
      }
      char quote = text_[p];
      if (quote != '"' && quote != '\'') {
        *status = error("expected a quoted value for attribute " + key + " of <" + tag->name + ">");
        return false;
      }
      size_t close = text_.find(quote, p + 1);
      if (close == std::string_view::npos) {
        *status = truncated("the closing quote of attribute " + key);
        return false;
      }
      tag->attrs[key] = unescape(text_.substr(p + 1, close - p - 1));
      p = close + 1;
    }
    tag->end = p;
    advanceTo(p);
    return true;
  }

  static std::string unescape(std::string_view v) {
    std::string out;
    for (size_t i = 0; i < v.size(); ++i) {
      if (v[i] == '&') {
        static const std::pair<const char*, char> kEntities[] = {
            {"&amp;", '&'}, {"&lt;", '<'}, {"&gt;", '>'}, {"&quot;", '"'}, {"&apos;", '\''}};
        bool done = false;
        for (const auto& e : kEntities) {
          size_t n = std::strlen(e.first);
          if (v.compare(i, n, e.first) == 0) {
            out += e.second;
            i += n - 1;
            done = true;
            break;
          }
        }
        if (done) continue;
      }
      out += v[i];
    }
    return out;
  }

  std::string_view text_;
  const std::string& path_;
  size_t pos_ = 0;
  size_t line_ = 1;
};

// ------------------------------------------------------------------ data types

enum class VtkType { kInt8, kUInt8, kInt16, kUInt16, kInt32, kUInt32, kInt64, kUInt64,
                     kFloat32, kFloat64 };

bool parseVtkType(const std::string& name, VtkType* type) {
  static const std::pair<const char*, VtkType> kTypes[] = {
      {"Int8", VtkType::kInt8},       {"UInt8", VtkType::kUInt8},     {"Int16", VtkType::kInt16},
      {"UInt16", VtkType::kUInt16},   {"Int32", VtkType::kInt32},     {"UInt32", VtkType::kUInt32},
      {"Int64", VtkType::kInt64},     {"UInt64", VtkType::kUInt64},   {"Float32", VtkType::kFloat32},
      {"Float64", VtkType::kFloat64}, {"Char", VtkType::kInt8},       {"UChar", VtkType::kUInt8},
      {"Short", VtkType::kInt16},     {"UShort", VtkType::kUInt16},   {"Int", VtkType::kInt32},
      {"UInt", VtkType::kUInt32},     {"Float", VtkType::kFloat32},   {"Double", VtkType::kFloat64},
      {"vtkIdType", VtkType::kInt64}};
  for (const auto& t : kTypes) {
    if (name == t.first) {
      *type = t.second;
      return true;
    }
  }
  return false;
}

size_t vtkTypeSize(VtkType t) {
  switch (t) {
    case VtkType::kInt8: case VtkType::kUInt8: return 1;
    case VtkType::kInt16: case VtkType::kUInt16: return 2;
    case VtkType::kInt32: case VtkType::kUInt32: case VtkType::kFloat32: return 4;
    case VtkType::kInt64: case VtkType::kUInt64: case VtkType::kFloat64: return 8;
  }
  return 1;
}

bool vtkTypeIsFloat(VtkType t) { return t == VtkType::kFloat32 || t == VtkType::kFloat64; }

// ------------------------------------------------------------------ byte sources

/// Bytes of one binary payload, raw or base64-decoded on the fly, with the position for
/// messages. The base64 variant decodes 4-character groups and accepts '=' padding at the end
/// of any group, so separately encoded runs (header, then blocks) decode seamlessly.
class PayloadReader {
 public:
  /// Raw bytes [begin, end) of `data`; `base_offset` is added to positions in messages.
  static PayloadReader raw(const uint8_t* data, size_t size, size_t base_offset) {
    PayloadReader r;
    r.raw_ = data;
    r.size_ = size;
    r.base_offset_ = base_offset;
    return r;
  }
  static PayloadReader base64(std::string_view text, size_t base_offset) {
    PayloadReader r;
    r.text_ = text;
    r.is_base64_ = true;
    r.base_offset_ = base_offset;
    return r;
  }

  /// Upper bound of the bytes still available (exact for raw data).
  uint64_t remainingBound() const {
    if (!is_base64_) return size_ - pos_;
    return uint64_t(text_.size() - pos_) / 4 * 3 + pending_size_ - pending_pos_ + 3;
  }
  /// Offset (bytes for raw, characters for base64) reached, for messages.
  size_t offset() const { return base_offset_ + pos_; }

  /// Reads n bytes. Returns 0 on success, 1 when the data ends first, 2 on invalid base64.
  int read(uint8_t* out, size_t n) {
    if (!is_base64_) {
      if (n > size_ - pos_) return 1;
      if (n) std::memcpy(out, raw_ + pos_, n);
      pos_ += n;
      return 0;
    }
    size_t done = 0;
    while (done < n) {
      if (pending_pos_ < pending_size_) {
        size_t take = std::min(n - done, pending_size_ - pending_pos_);
        std::memcpy(out + done, pending_ + pending_pos_, take);
        pending_pos_ += take;
        done += take;
        continue;
      }
      int r = decodeGroup();
      if (r != 0) return r;
    }
    return 0;
  }

 private:
  // Decodes the next 4-character group into pending_. 0 ok, 1 end of data, 2 invalid.
  int decodeGroup() {
    char chars[4];
    int n = 0;
    while (n < 4) {
      while (pos_ < text_.size() && isXmlSpace(text_[pos_])) ++pos_;
      if (pos_ >= text_.size()) {
        if (n == 0) return 1;
        if (n == 1) return 2;
        // An unpadded last group (some writers omit '='): decode it as if padded.
        while (n < 4) chars[n++] = '=';
        break;
      }
      chars[n++] = text_[pos_++];
    }
    int pad = 0;
    uint32_t acc = 0;
    for (int i = 0; i < 4; ++i) {
      if (chars[i] == '=') {
        if (i < 2) return 2;
        ++pad;
        acc <<= 6;
        continue;
      }
      if (pad) return 2;  // data after padding inside one group
      int v = base64Value(chars[i]);
      if (v < 0) {
        pos_ -= size_t(4 - i);
        return 2;
      }
      acc = (acc << 6) | uint32_t(v);
    }
    pending_[0] = uint8_t(acc >> 16);
    pending_[1] = uint8_t(acc >> 8);
    pending_[2] = uint8_t(acc);
    pending_size_ = size_t(3 - pad);
    pending_pos_ = 0;
    return 0;
  }

  const uint8_t* raw_ = nullptr;
  size_t size_ = 0;
  std::string_view text_;
  bool is_base64_ = false;
  size_t pos_ = 0;
  size_t base_offset_ = 0;
  uint8_t pending_[3] = {};
  size_t pending_size_ = 0;
  size_t pending_pos_ = 0;
};

// ------------------------------------------------------------------ file structure

enum class Section { kNone, kPoints, kCells, kCellData, kOther };

struct ArrayDesc {
  Section section = Section::kNone;
  std::string name;
  VtkType type = VtkType::kFloat32;
  int64_t components = 1;
  std::string format;        // ascii, binary, appended
  uint64_t offset = 0;       // into the appended data, for format="appended"
  size_t content_begin = 0;  // ascii / binary: text between the tags
  size_t content_end = 0;
  size_t line = 1;
};

struct PieceDesc {
  int64_t num_points = 0;
  int64_t num_cells = 0;
  size_t line = 1;
  std::vector<ArrayDesc> arrays;
};

struct FileDesc {
  bool big_endian = false;
  size_t header_size = 4;  // bytes per header word
  bool zlib = false;
  std::vector<PieceDesc> pieces;
  bool has_appended = false;
  bool appended_base64 = false;
  size_t appended_begin = 0;  // first byte after '_'
  size_t appended_end = 0;    // raw: end of file; base64: '<' of </AppendedData> (or end)
};

/// Numbers of one array: floats widened to double (float -> double exact); integers parsed from
/// text as int64, binary integers kept as their file bytes (little-endian after decoding) and read
/// one at a time, so a large connectivity array is not copied into a wider type.
struct NumArray {
  bool is_float = false;
  std::vector<double> floats;
  std::vector<int64_t> ints;  ///< ascii integers
  std::vector<uint8_t> raw;   ///< binary integers of type `type` (range checked by decode)
  VtkType type = VtkType::kInt64;
  size_t raw_count = 0;

  size_t size() const { return is_float ? floats.size() : (raw.empty() ? ints.size() : raw_count); }
  int64_t intAt(size_t i) const {
    if (raw.empty()) return ints[i];
    const uint8_t* q = raw.data() + i * vtkTypeSize(type);
    switch (type) {
      case VtkType::kInt8: { int8_t x; std::memcpy(&x, q, 1); return x; }
      case VtkType::kUInt8: { uint8_t x; std::memcpy(&x, q, 1); return x; }
      case VtkType::kInt16: { int16_t x; std::memcpy(&x, q, 2); return x; }
      case VtkType::kUInt16: { uint16_t x; std::memcpy(&x, q, 2); return x; }
      case VtkType::kInt32: { int32_t x; std::memcpy(&x, q, 4); return x; }
      case VtkType::kUInt32: { uint32_t x; std::memcpy(&x, q, 4); return x; }
      case VtkType::kInt64:
      case VtkType::kUInt64: { int64_t x; std::memcpy(&x, q, 8); return x; }
      default: return 0;
    }
  }
};

class VtuReader {
 public:
  VtuReader(const std::string& path, const std::vector<uint8_t>& bytes)
      : path_(path), bytes_(bytes),
        text_(reinterpret_cast<const char*>(bytes.data()), bytes.size()) {}

  StatusOr<lod::TetMesh> read() {
    if (bytes_.empty()) {
      return Status(StatusCode::kTruncated, path_ + ": empty file, expected a VTK XML file");
    }
    FileDesc file;
    TETLOD_RETURN_IF_ERROR(scan(&file));
    lod::TetMesh mesh;
    bool any_labels = false;
    for (const PieceDesc& piece : file.pieces) {
      if (pieceHasLabels(piece)) any_labels = true;
    }
    for (const PieceDesc& piece : file.pieces) {
      TETLOD_RETURN_IF_ERROR(readPiece(file, piece, any_labels, &mesh));
    }
    TETLOD_RETURN_IF_ERROR(validateReadMesh(path_, mesh));
    return mesh;
  }

 private:
  Status parseCount(const XmlTag& tag, const char* key, bool required, int64_t* value,
                    XmlScanner& xml) {
    const std::string* v = tag.attr(key);
    if (!v) {
      if (!required) return Status::ok();
      return xml.error("<" + tag.name + "> has no " + key + " attribute");
    }
    if (!parseInt(*v, value) || *value < 0) {
      return xml.error("expected a non-negative integer " + std::string(key) + " in <" +
                       tag.name + ">, found " + quoted(*v));
    }
    return Status::ok();
  }

  Status scan(FileDesc* file) {
    XmlScanner xml(text_, path_);
    XmlTag tag;
    Status status;
    bool seen_vtkfile = false;
    bool seen_grid = false;
    bool in_piece = false;
    Section section = Section::kNone;
    ArrayDesc* open_array = nullptr;
    ArrayDesc skipped_array;
    bool seen_nested = false;
    int nested_depth = 0;
    while (xml.next(&tag, &status)) {
      if (!seen_vtkfile) {
        if (tag.name != "VTKFile" || tag.is_end) {
          return xml.error("expected <VTKFile>, found <" + std::string(tag.is_end ? "/" : "") +
                           tag.name + ">");
        }
        TETLOD_RETURN_IF_ERROR(parseVtkFileTag(tag, xml, file));
        seen_vtkfile = true;
        continue;
      }
      if (open_array) {
        // The data is the text before the first nested element (VTK writes InformationKey
        // elements after the values); nested elements are skipped by depth.
        if (tag.is_end) {
          if (nested_depth > 0) {
            --nested_depth;
            continue;
          }
          if (tag.name != "DataArray") {
            return xml.error("expected </DataArray>, found </" + tag.name + ">");
          }
          if (!seen_nested) open_array->content_end = tag.begin;
          open_array = nullptr;
          continue;
        }
        if (!seen_nested) open_array->content_end = tag.begin;
        seen_nested = true;
        if (!tag.self_closing) ++nested_depth;
        continue;
      }
      if (tag.name == "UnstructuredGrid") {
        if (!tag.is_end) seen_grid = true;
        continue;
      }
      if (tag.name == "Piece") {
        if (tag.is_end) {
          in_piece = false;
          continue;
        }
        if (!seen_grid) return xml.error("<Piece> outside <UnstructuredGrid>");
        PieceDesc piece;
        piece.line = tag.line;
        TETLOD_RETURN_IF_ERROR(parseCount(tag, "NumberOfPoints", true, &piece.num_points, xml));
        TETLOD_RETURN_IF_ERROR(parseCount(tag, "NumberOfCells", true, &piece.num_cells, xml));
        file->pieces.push_back(std::move(piece));
        in_piece = !tag.self_closing;
        section = Section::kNone;
        continue;
      }
      if (tag.name == "Points" || tag.name == "Cells" || tag.name == "CellData" ||
          tag.name == "PointData" || tag.name == "FieldData" || tag.name == "Verts" ||
          tag.name == "Lines" || tag.name == "Strips" || tag.name == "Polys") {
        if (tag.is_end || tag.self_closing) {
          section = Section::kNone;
        } else if (tag.name == "Points") {
          section = Section::kPoints;
        } else if (tag.name == "Cells") {
          section = Section::kCells;
        } else if (tag.name == "CellData") {
          section = Section::kCellData;
        } else {
          section = Section::kOther;
        }
        continue;
      }
      if (tag.name == "DataArray") {
        if (tag.is_end) return xml.error("</DataArray> without <DataArray>");
        ArrayDesc array;
        TETLOD_RETURN_IF_ERROR(parseDataArrayTag(tag, xml, *file, section, &array));
        seen_nested = false;
        nested_depth = 0;
        if (!in_piece || section == Section::kNone || section == Section::kOther) {
          // Field data or arrays we do not use; their content is still skipped correctly.
          skipped_array = std::move(array);
          if (!tag.self_closing) open_array = &skipped_array;
          continue;
        }
        file->pieces.back().arrays.push_back(std::move(array));
        if (!tag.self_closing) open_array = &file->pieces.back().arrays.back();
        continue;
      }
      if (tag.name == "AppendedData" && !tag.is_end) {
        return scanAppended(tag, xml, file);
      }
      if (tag.name == "VTKFile" && tag.is_end) return finishScan(*file, xml, seen_grid);
      // Other elements (InformationKey, etc.) carry nothing we need.
    }
    if (!status.isOk()) return status;
    if (!seen_vtkfile) {
      return Status(StatusCode::kParseError, path_ + ": byte 0: not a VTK XML file, expected "
                                                      "<VTKFile type=\"UnstructuredGrid\">");
    }
    return xml.truncated(open_array ? "</DataArray>" : "</VTKFile>");
  }

  Status finishScan(const FileDesc& file, XmlScanner& xml, bool seen_grid) {
    if (!seen_grid) return xml.error("no <UnstructuredGrid> element in the file");
    if (file.pieces.empty()) return xml.error("no <Piece> element in <UnstructuredGrid>");
    return Status::ok();
  }

  Status parseVtkFileTag(const XmlTag& tag, XmlScanner& xml, FileDesc* file) {
    const std::string* type = tag.attr("type");
    if (!type) return xml.error("<VTKFile> has no type attribute, expected UnstructuredGrid");
    if (*type != "UnstructuredGrid") {
      return Status(StatusCode::kUnsupported,
                    path_ + ":" + std::to_string(tag.line) + ": VTKFile type " + quoted(*type) +
                        " is not supported, expected UnstructuredGrid");
    }
    if (const std::string* version = tag.attr("version")) {
      double v = 0;
      if (!parseDouble(*version, &v)) {
        return xml.error("expected a number for the VTKFile version, found " + quoted(*version));
      }
      if (v >= 3.0) {
        return Status(StatusCode::kUnsupported,
                      path_ + ":" + std::to_string(tag.line) + ": VTKFile version " + *version +
                          " is not supported, expected 0.1 to 2.x");
      }
    }
    if (const std::string* order = tag.attr("byte_order")) {
      if (*order == "BigEndian") {
        file->big_endian = true;
      } else if (*order != "LittleEndian") {
        return Status(StatusCode::kUnsupported, path_ + ":" + std::to_string(tag.line) +
                                                    ": byte_order " + quoted(*order) +
                                                    " is not supported, expected LittleEndian or "
                                                    "BigEndian");
      }
    }
    if (const std::string* header = tag.attr("header_type")) {
      if (*header == "UInt32") {
        file->header_size = 4;
      } else if (*header == "UInt64") {
        file->header_size = 8;
      } else {
        return Status(StatusCode::kUnsupported, path_ + ":" + std::to_string(tag.line) +
                                                    ": header_type " + quoted(*header) +
                                                    " is not supported, expected UInt32 or UInt64");
      }
    }
    if (const std::string* compressor = tag.attr("compressor")) {
      if (*compressor == "vtkZLibDataCompressor") {
        file->zlib = true;
      } else if (!compressor->empty()) {
        return Status(StatusCode::kUnsupported,
                      path_ + ":" + std::to_string(tag.line) + ": compressor " + quoted(*compressor) +
                          " is not supported, expected vtkZLibDataCompressor or none");
      }
    }
    return Status::ok();
  }

  Status parseDataArrayTag(const XmlTag& tag, XmlScanner& xml, const FileDesc& file,
                           Section section, ArrayDesc* array) {
    array->section = section;
    array->line = tag.line;
    array->content_begin = array->content_end = tag.end;
    if (const std::string* name = tag.attr("Name")) array->name = *name;
    const std::string* type = tag.attr("type");
    if (!type) return xml.error("<DataArray> " + quoted(array->name) + " has no type attribute");
    if (!parseVtkType(*type, &array->type)) {
      if (section == Section::kNone || section == Section::kOther) return Status::ok();
      return Status(StatusCode::kUnsupported, path_ + ":" + std::to_string(tag.line) +
                                                  ": DataArray " + quoted(array->name) +
                                                  " has unsupported type " + quoted(*type));
    }
    if (const std::string* comps = tag.attr("NumberOfComponents")) {
      if (!parseInt(*comps, &array->components) || array->components < 1 ||
          array->components > 1000) {
        return xml.error("expected a positive NumberOfComponents in DataArray " +
                         quoted(array->name) + ", found " + quoted(*comps));
      }
    }
    const std::string* format = tag.attr("format");
    array->format = format ? *format : "ascii";
    if (array->format == "appended") {
      const std::string* offset = tag.attr("offset");
      int64_t off = 0;
      if (!offset || !parseInt(*offset, &off) || off < 0) {
        return xml.error("appended DataArray " + quoted(array->name) +
                         " needs a non-negative offset attribute");
      }
      array->offset = uint64_t(off);
    } else if (array->format != "ascii" && array->format != "binary") {
      return Status(StatusCode::kUnsupported, path_ + ":" + std::to_string(tag.line) +
                                                  ": DataArray format " + quoted(array->format) +
                                                  " is not supported, expected ascii, binary or "
                                                  "appended");
    }
    (void)file;
    return Status::ok();
  }

  Status scanAppended(const XmlTag& tag, XmlScanner& xml, FileDesc* file) {
    const std::string* encoding = tag.attr("encoding");
    std::string enc = encoding ? *encoding : "raw";
    if (enc == "base64") {
      file->appended_base64 = true;
    } else if (enc != "raw") {
      return Status(StatusCode::kUnsupported, path_ + ":" + std::to_string(tag.line) +
                                                  ": AppendedData encoding " + quoted(enc) +
                                                  " is not supported, expected raw or base64");
    }
    size_t p = tag.end;
    while (p < text_.size() && isXmlSpace(text_[p])) ++p;
    if (p >= text_.size()) return xml.truncated("'_' starting the appended data");
    if (text_[p] != '_') {
      return Status(StatusCode::kParseError,
                    path_ + ": byte " + std::to_string(p) +
                        ": expected '_' starting the appended data, found " +
                        quoted(text_.substr(p, 1)));
    }
    file->has_appended = true;
    file->appended_begin = p + 1;
    // The file must end with </AppendedData> </VTKFile>: raw data may hold any byte, so this
    // tail is what tells a complete file from a truncated one, and it bounds the data.
    size_t tail = text_.size();
    while (tail > file->appended_begin && isXmlSpace(text_[tail - 1])) --tail;
    static constexpr std::string_view kEndFile = "</VTKFile>";
    static constexpr std::string_view kEndData = "</AppendedData>";
    size_t end_data = std::string_view::npos;
    if (tail >= file->appended_begin + kEndFile.size() &&
        text_.substr(tail - kEndFile.size(), kEndFile.size()) == kEndFile) {
      size_t q = tail - kEndFile.size();
      while (q > file->appended_begin && isXmlSpace(text_[q - 1])) --q;
      if (q >= file->appended_begin + kEndData.size() &&
          text_.substr(q - kEndData.size(), kEndData.size()) == kEndData) {
        end_data = q - kEndData.size();
      }
    }
    if (end_data == std::string_view::npos) {
      return Status(StatusCode::kTruncated,
                    path_ + ": byte " + std::to_string(bytes_.size()) +
                        ": file ends without '</AppendedData></VTKFile>' after the appended data "
                        "(truncated?)");
    }
    file->appended_end = end_data;
    if (file->appended_base64) {
      size_t lt = text_.find('<', file->appended_begin);
      file->appended_end = std::min(end_data, lt);
    }
    // Raw data may contain any byte, so the structure is complete here: the closing tags that
    // follow the data are not parsed (a truncated file shows up as missing data instead).
    bool seen_grid = !file->pieces.empty();
    return finishScan(*file, xml, seen_grid);
  }

  // ---------------------------------------------------------------- decoding arrays

  std::string arrayWhere(const ArrayDesc& a) const {
    return path_ + ":" + std::to_string(a.line) + ": DataArray " + quoted(a.name);
  }

  /// Decodes an array. `expected` is the number of values it must hold, or -1 when unknown
  /// (the connectivity length comes from the last offset; binary headers give it otherwise).
  /// The reader of a binary or appended array's payload (`chars`: its offsets count base64
  /// characters).
  Status payloadReader(const FileDesc& file, const ArrayDesc& a, PayloadReader* reader,
                       bool* chars) {
    if (a.format == "binary") {
      std::string_view content = text_.substr(a.content_begin, a.content_end - a.content_begin);
      *reader = PayloadReader::base64(content, a.content_begin);
      *chars = true;
      return Status::ok();
    }
    if (!file.has_appended) {
      return Status(StatusCode::kParseError,
                    arrayWhere(a) + " is appended but the file has no <AppendedData>");
    }
    size_t size = file.appended_end - file.appended_begin;
    if (a.offset > size) {
      return Status(StatusCode::kTruncated,
                    arrayWhere(a) + ": offset " + std::to_string(a.offset) +
                        " lies past the end of the appended data (" + std::to_string(size) +
                        (file.appended_base64 ? " characters)" : " bytes)"));
    }
    size_t begin = file.appended_begin + size_t(a.offset);
    *reader = file.appended_base64
                  ? PayloadReader::base64(text_.substr(begin, file.appended_end - begin), begin)
                  : PayloadReader::raw(bytes_.data() + begin, file.appended_end - begin, begin);
    *chars = file.appended_base64;
    return Status::ok();
  }

  /// The element count of a payload of `bytes` bytes, checked against `expected` (-1: any).
  Status payloadCount(const ArrayDesc& a, uint64_t bytes, int64_t expected, size_t* count) {
    size_t elem = vtkTypeSize(a.type);
    if (bytes % elem != 0) {
      return Status(StatusCode::kParseError, arrayWhere(a) + ": " + std::to_string(bytes) +
                                                 " data bytes is not a multiple of the " +
                                                 std::to_string(elem) + "-byte element size");
    }
    *count = size_t(bytes / elem);
    if (expected >= 0 && uint64_t(*count) != uint64_t(expected)) {
      return Status(StatusCode::kParseError, arrayWhere(a) + " holds " + std::to_string(*count) +
                                                 " values, expected " + std::to_string(expected));
    }
    return Status::ok();
  }

  Status decode(const FileDesc& file, const ArrayDesc& a, int64_t expected, NumArray* out) {
    out->is_float = vtkTypeIsFloat(a.type);
    if (a.format == "ascii") return decodeAscii(a, expected, out);
    std::vector<uint8_t> raw;
    PayloadReader reader;
    bool chars = false;
    TETLOD_RETURN_IF_ERROR(payloadReader(file, a, &reader, &chars));
    TETLOD_RETURN_IF_ERROR(readPayload(file, a, reader, chars, &raw));
    size_t elem = vtkTypeSize(a.type);
    size_t count = 0;
    TETLOD_RETURN_IF_ERROR(payloadCount(a, raw.size(), expected, &count));
    if (file.big_endian && elem > 1) {
      for (size_t i = 0; i < count; ++i) std::reverse(raw.begin() + i * elem, raw.begin() + (i + 1) * elem);
    }
    return widen(a, std::move(raw), count, out);
  }

  /// The values of an integer array handed to `sink` one at a time, in order, after the same
  /// checks as decode (count, then each UInt64 value's range): the memory of one compressed
  /// block, where decode holds the whole array (a 2.3 M-tet mesh's connectivity as Int64 is
  /// 75 MB).
  Status decodeIntsStreaming(const FileDesc& file, const ArrayDesc& a, int64_t expected,
                             const std::function<Status(int64_t)>& sink) {
    if (a.format == "ascii") {
      NumArray values;
      TETLOD_RETURN_IF_ERROR(decode(file, a, expected, &values));
      for (size_t i = 0; i < values.size(); ++i) TETLOD_RETURN_IF_ERROR(sink(values.intAt(i)));
      return Status::ok();
    }
    PayloadReader reader;
    bool chars = false;
    TETLOD_RETURN_IF_ERROR(payloadReader(file, a, &reader, &chars));
    const size_t elem = vtkTypeSize(a.type);
    uint8_t carry[8];
    size_t carried = 0, index = 0;
    NumArray one;  // one value at a time, read as decode would
    one.type = a.type;
    one.raw_count = 1;
    one.raw.resize(elem);
    auto value = [&](const uint8_t* q) -> Status {
      std::memcpy(one.raw.data(), q, elem);
      if (file.big_endian && elem > 1) std::reverse(one.raw.begin(), one.raw.end());
      if (a.type == VtkType::kUInt64)
        TETLOD_RETURN_IF_ERROR(uint64InRange(a, one.raw.data(), index));
      ++index;
      return sink(one.intAt(0));
    };
    auto onTotal = [&](uint64_t bytes) {
      size_t count = 0;
      return payloadCount(a, bytes, expected, &count);
    };
    auto onBytes = [&](const uint8_t* data, size_t n) -> Status {
      size_t i = 0;
      while (carried > 0 && i < n) {
        carry[carried++] = data[i++];
        if (carried == elem) {
          carried = 0;
          TETLOD_RETURN_IF_ERROR(value(carry));
        }
      }
      for (; i + elem <= n; i += elem) TETLOD_RETURN_IF_ERROR(value(data + i));
      for (; i < n; ++i) carry[carried++] = data[i];
      return Status::ok();
    };
    return readPayloadBlocks(file, a, reader, chars, onTotal, onBytes);
  }

  // A UInt64 value (8 bytes at p, host order) must fit the Int64 the cells are read as.
  Status uint64InRange(const ArrayDesc& a, const uint8_t* p, size_t index) const {
    uint64_t x;
    std::memcpy(&x, p, 8);
    if (x <= uint64_t(std::numeric_limits<int64_t>::max())) return Status::ok();
    return Status(StatusCode::kOutOfRange, arrayWhere(a) + ": value " + std::to_string(index) +
                                               " (" + std::to_string(x) + ") is out of range");
  }

  Status widen(const ArrayDesc& a, std::vector<uint8_t>&& raw, size_t count, NumArray* out) {
    const uint8_t* p = raw.data();
    if (out->is_float) {
      out->floats.resize(count);
      for (size_t i = 0; i < count; ++i) {
        if (a.type == VtkType::kFloat32) {
          float f;
          std::memcpy(&f, p + 4 * i, 4);
          out->floats[i] = f;
        } else {
          std::memcpy(&out->floats[i], p + 8 * i, 8);
        }
      }
      return Status::ok();
    }
    if (a.type == VtkType::kUInt64)
      for (size_t i = 0; i < count; ++i) TETLOD_RETURN_IF_ERROR(uint64InRange(a, p + 8 * i, i));
    out->type = a.type;
    out->raw_count = count;
    out->raw = std::move(raw);
    return Status::ok();
  }

  Status decodeAscii(const ArrayDesc& a, int64_t expected, NumArray* out) {
    std::string_view content = text_.substr(a.content_begin, a.content_end - a.content_begin);
    // Every value takes at least one character and one separator: a count the text cannot
    // hold is an error before anything is allocated.
    if (expected >= 0 && uint64_t(expected) > (uint64_t(content.size()) + 1) / 2) {
      return Status(StatusCode::kTruncated,
                    arrayWhere(a) + " announces " + std::to_string(expected) +
                        " values but its text has only " + std::to_string(content.size()) +
                        " characters");
    }
    if (expected >= 0) {
      if (out->is_float) out->floats.reserve(size_t(expected)); else out->ints.reserve(size_t(expected));
    }
    size_t p = 0;
    size_t line = a.line;
    size_t count = 0;
    while (true) {
      while (p < content.size() && isXmlSpace(content[p])) {
        if (content[p] == '\n') ++line;
        ++p;
      }
      if (p >= content.size()) break;
      size_t b = p;
      while (p < content.size() && !isXmlSpace(content[p])) ++p;
      std::string_view tok = content.substr(b, p - b);
      if (expected >= 0 && count == uint64_t(expected)) {
        return Status(StatusCode::kParseError,
                      path_ + ":" + std::to_string(line) + ": DataArray " + quoted(a.name) +
                          " has more than the expected " + std::to_string(expected) + " values");
      }
      bool ok;
      if (out->is_float) {
        double v = 0;
        if (a.type == VtkType::kFloat32) {
          float f = 0;
          ok = parseFloat32(tok, &f);
          v = f;
        } else {
          ok = parseDouble(tok, &v);
        }
        if (ok) out->floats.push_back(v);
      } else {
        int64_t v = 0;
        ok = parseInt(tok, &v);
        if (ok) out->ints.push_back(v);
      }
      if (!ok) {
        return Status(StatusCode::kParseError,
                      path_ + ":" + std::to_string(line) + ": DataArray " + quoted(a.name) +
                          ": expected " + (out->is_float ? "a number" : "an integer") +
                          ", found " + quoted(tok));
      }
      ++count;
    }
    if (expected >= 0 && count != uint64_t(expected)) {
      return Status(StatusCode::kTruncated,
                    path_ + ":" + std::to_string(line) + ": DataArray " + quoted(a.name) +
                        " ends after " + std::to_string(count) + " values, expected " +
                        std::to_string(expected));
    }
    return Status::ok();
  }

  Status payloadError(const ArrayDesc& a, const PayloadReader& r, int code, bool chars,
                      const std::string& what) {
    std::string where = arrayWhere(a) + ": " + (chars ? "character " : "byte ") +
                        std::to_string(r.offset()) + ": ";
    if (code == 2) return Status(StatusCode::kParseError, where + "invalid base64 data, expected " + what);
    return Status(StatusCode::kTruncated, where + "data ends early, expected " + what);
  }

  Status readWord(const FileDesc& file, const ArrayDesc& a, PayloadReader& r, bool chars,
                  const char* what, uint64_t* value) {
    uint8_t buf[8] = {};
    int code = r.read(buf, file.header_size);
    if (code) return payloadError(a, r, code, chars, what);
    if (file.big_endian) std::reverse(buf, buf + file.header_size);
    if (file.header_size == 4) {
      uint32_t v;
      std::memcpy(&v, buf, 4);
      *value = v;
    } else {
      std::memcpy(value, buf, 8);
    }
    return Status::ok();
  }

  Status readPayload(const FileDesc& file, const ArrayDesc& a, PayloadReader& r, bool chars,
                     std::vector<uint8_t>* out) {
    size_t written = 0;
    return readPayloadBlocks(
        file, a, r, chars,
        [&](uint64_t total) {
          out->resize(size_t(total));
          return Status::ok();
        },
        [&](const uint8_t* data, size_t n) {
          if (n) std::memcpy(out->data() + written, data, n);
          written += n;
          return Status::ok();
        });
  }

  /// The payload's size (`on_total`, once, after the header's checks and before any data), then
  /// its bytes in order (`on_bytes`, a block at a time).
  Status readPayloadBlocks(const FileDesc& file, const ArrayDesc& a, PayloadReader& r, bool chars,
                           const std::function<Status(uint64_t)>& on_total,
                           const std::function<Status(const uint8_t*, size_t)>& on_bytes) {
    if (!file.zlib) {
      uint64_t nbytes = 0;
      TETLOD_RETURN_IF_ERROR(readWord(file, a, r, chars, "the byte-count header", &nbytes));
      if (nbytes > r.remainingBound()) {
        return Status(StatusCode::kTruncated,
                      arrayWhere(a) + ": header announces " + std::to_string(nbytes) +
                          " bytes but only " + std::to_string(r.remainingBound()) +
                          " remain (at " + (chars ? "character " : "byte ") +
                          std::to_string(r.offset()) + ")");
      }
      TETLOD_RETURN_IF_ERROR(on_total(nbytes));
      // In pieces of at most 1 MiB (the error names the whole span, as one read did).
      std::vector<uint8_t> piece;
      for (uint64_t done = 0; done < nbytes;) {
        const size_t take = size_t(std::min<uint64_t>(nbytes - done, uint64_t(1) << 20));
        piece.resize(take);
        int code = r.read(piece.data(), take);
        if (code) return payloadError(a, r, code, chars, std::to_string(nbytes) + " data bytes");
        TETLOD_RETURN_IF_ERROR(on_bytes(piece.data(), take));
        done += take;
      }
      return Status::ok();
    }
    uint64_t nblocks = 0, block_size = 0, last_size = 0;
    TETLOD_RETURN_IF_ERROR(readWord(file, a, r, chars, "the block count of the compression header", &nblocks));
    TETLOD_RETURN_IF_ERROR(readWord(file, a, r, chars, "the block size of the compression header", &block_size));
    TETLOD_RETURN_IF_ERROR(readWord(file, a, r, chars, "the last block size of the compression header", &last_size));
    if (nblocks > r.remainingBound() / file.header_size) {
      return Status(StatusCode::kTruncated,
                    arrayWhere(a) + ": compression header announces " + std::to_string(nblocks) +
                        " blocks but only " + std::to_string(r.remainingBound()) + " bytes remain");
    }
    if (nblocks > 0 && (block_size == 0 || last_size > block_size)) {
      return Status(StatusCode::kParseError,
                    arrayWhere(a) + ": bad compression header: block size " +
                        std::to_string(block_size) + ", last block size " + std::to_string(last_size));
    }
    std::vector<uint64_t> comp(static_cast<size_t>(nblocks));
    uint64_t comp_total = 0;
    for (uint64_t i = 0; i < nblocks; ++i) {
      TETLOD_RETURN_IF_ERROR(readWord(file, a, r, chars, "a compressed block size", &comp[i]));
      if (comp[i] > r.remainingBound()) {
        return Status(StatusCode::kTruncated,
                      arrayWhere(a) + ": compressed block " + std::to_string(i) + " of " +
                          std::to_string(comp[i]) + " bytes is longer than the " +
                          std::to_string(r.remainingBound()) + " bytes left");
      }
      comp_total += comp[i];
    }
    if (comp_total > r.remainingBound()) {
      return Status(StatusCode::kTruncated,
                    arrayWhere(a) + ": compressed blocks total " + std::to_string(comp_total) +
                        " bytes but only " + std::to_string(r.remainingBound()) + " remain");
    }
    uint64_t total = 0;
    if (nblocks > 0) {
      uint64_t last = last_size ? last_size : block_size;
      if (block_size > (uint64_t(1) << 40) ||
          (nblocks - 1) > (uint64_t(1) << 62) / block_size) {
        return Status(StatusCode::kParseError, arrayWhere(a) + ": compression header sizes overflow");
      }
      total = (nblocks - 1) * block_size + last;
      for (uint64_t i = 0; i < nblocks; ++i) {
        uint64_t raw = i + 1 == nblocks ? last : block_size;
        if (raw > comp[i] * kMaxZlibRatio + 64) {
          return Status(StatusCode::kParseError,
                        arrayWhere(a) + ": block " + std::to_string(i) + " claims " +
                            std::to_string(raw) + " bytes from " + std::to_string(comp[i]) +
                            " compressed bytes, more than zlib can produce");
        }
      }
    }
    TETLOD_RETURN_IF_ERROR(on_total(total));
    std::vector<uint8_t> block, plain;
    for (uint64_t i = 0; i < nblocks; ++i) {
      uint64_t raw = i + 1 == nblocks ? (last_size ? last_size : block_size) : block_size;
      block.resize(size_t(comp[i]));
      size_t at = r.offset();
      int code = r.read(block.data(), block.size());
      if (code) {
        return payloadError(a, r, code, chars,
                            "compressed block " + std::to_string(i) + " of " +
                                std::to_string(comp[i]) + " bytes");
      }
      plain.resize(size_t(raw));
      TETLOD_RETURN_IF_ERROR(
          zlibUncompress(block.data(), block.size(), plain.data(), size_t(raw),
                         arrayWhere(a) + ": " + (chars ? "character " : "byte ") +
                             std::to_string(at) + ": block " + std::to_string(i)));
      TETLOD_RETURN_IF_ERROR(on_bytes(plain.data(), plain.size()));
    }
    return Status::ok();
  }

  // ---------------------------------------------------------------- pieces

  static int labelPriority(const ArrayDesc& a) {
    if (a.section != Section::kCellData || a.components != 1 || vtkTypeIsFloat(a.type)) return 0;
    if (a.name == "label") return 4;
    if (a.name == "gmsh:physical") return 3;
    if (a.name == "medit:ref") return 2;
    return 1;
  }

  static const ArrayDesc* labelArray(const PieceDesc& piece) {
    const ArrayDesc* best = nullptr;
    for (const ArrayDesc& a : piece.arrays) {
      if (labelPriority(a) > (best ? labelPriority(*best) : 0)) best = &a;
    }
    return best;
  }
  static bool pieceHasLabels(const PieceDesc& piece) { return labelArray(piece) != nullptr; }

  const ArrayDesc* find(const PieceDesc& piece, Section section, const char* name) {
    for (const ArrayDesc& a : piece.arrays) {
      if (a.section == section && (!name || a.name == name)) return &a;
    }
    return nullptr;
  }

  Status missing(const PieceDesc& piece, const std::string& what) {
    return Status(StatusCode::kParseError, path_ + ":" + std::to_string(piece.line) +
                                               ": <Piece> has no " + what + " DataArray");
  }

  Status readPiece(const FileDesc& file, const PieceDesc& piece, bool any_labels,
                   lod::TetMesh* mesh) {
    const size_t base = mesh->vertexCount();
    if (uint64_t(piece.num_points) + base > uint64_t(std::numeric_limits<uint32_t>::max())) {
      return Status(StatusCode::kOutOfRange,
                    path_ + ":" + std::to_string(piece.line) + ": NumberOfPoints " +
                        std::to_string(piece.num_points) + " exceeds the 2^32-1 vertices tetlod supports");
    }
    if (piece.num_points > 0) {
      const ArrayDesc* pts = find(piece, Section::kPoints, nullptr);
      if (!pts) return missing(piece, "Points");
      if (pts->components != 3) {
        return Status(StatusCode::kUnsupported, arrayWhere(*pts) + " has " +
                                                    std::to_string(pts->components) +
                                                    " components, expected 3");
      }
      if (!vtkTypeIsFloat(pts->type)) {
        return Status(StatusCode::kUnsupported, arrayWhere(*pts) + " is not Float32 or Float64");
      }
      NumArray values;
      TETLOD_RETURN_IF_ERROR(decode(file, *pts, piece.num_points * 3, &values));
      mesh->positions.reserve(mesh->positions.size() + values.floats.size());
      for (size_t i = 0; i < values.floats.size(); ++i) {
        double v = values.floats[i];
        if (std::isfinite(v) && std::fabs(v) > double(std::numeric_limits<float>::max())) {
          return Status(StatusCode::kNonFinite,
                        arrayWhere(*pts) + ": coordinate " + std::to_string(i % 3) + " of point " +
                            std::to_string(i / 3) + " (" + std::to_string(v) +
                            ") does not fit a float");
        }
        mesh->positions.push_back(float(v));
      }
    }
    if (piece.num_cells == 0) return Status::ok();
    const ArrayDesc* conn_a = find(piece, Section::kCells, "connectivity");
    const ArrayDesc* offs_a = find(piece, Section::kCells, "offsets");
    const ArrayDesc* types_a = find(piece, Section::kCells, "types");
    if (!conn_a) return missing(piece, "Cells 'connectivity'");
    if (!offs_a) return missing(piece, "Cells 'offsets'");
    if (!types_a) return missing(piece, "Cells 'types'");
    for (const ArrayDesc* a : {conn_a, offs_a, types_a}) {
      if (vtkTypeIsFloat(a->type)) {
        return Status(StatusCode::kUnsupported, arrayWhere(*a) + " must have an integer type");
      }
    }
    NumArray offsets, types;
    TETLOD_RETURN_IF_ERROR(decode(file, *offs_a, piece.num_cells, &offsets));
    TETLOD_RETURN_IF_ERROR(decode(file, *types_a, piece.num_cells, &types));
    int64_t prev = 0;
    for (size_t i = 0; i < offsets.size(); ++i) {
      if (offsets.intAt(i) < prev) {
        return Status(StatusCode::kParseError,
                      arrayWhere(*offs_a) + ": offset of cell " + std::to_string(i) + " (" +
                          std::to_string(offsets.intAt(i)) + ") is smaller than the previous one");
      }
      prev = offsets.intAt(i);
    }
    const ArrayDesc* label_a = labelArray(piece);
    NumArray labels;
    if (label_a) TETLOD_RETURN_IF_ERROR(decode(file, *label_a, piece.num_cells, &labels));

    size_t tet_cells = 0;
    for (size_t c = 0; c < size_t(piece.num_cells); ++c) {
      const int64_t type = types.intAt(c);
      tet_cells += type == kVtkTetra || type == kVtkQuadraticTetra;
    }
    mesh->tets.reserve(mesh->tets.size() + 4 * tet_cells);
    if (any_labels) mesh->tet_labels.reserve(mesh->tet_labels.size() + tet_cells);
    // The connectivity streamed into the cells in order (it is the largest array: decoded whole
    // as Int64 it was most of the reader's memory). Cell c takes the values [start, end).
    const size_t cells = size_t(piece.num_cells);
    size_t c = 0;
    int64_t start = 0, end = 0, type = 0, at = 0;  // `at`: index of the next value
    // Moves to the next cell that takes values, checking each tet cell's node count on the way.
    auto nextCell = [&]() -> Status {
      for (; c < cells; ++c) {
        end = offsets.intAt(c);
        type = types.intAt(c);
        const int64_t n = end - start;
        if (type == kVtkTetra || type == kVtkQuadraticTetra) {
          const int64_t need = type == kVtkTetra ? 4 : 10;
          if (n != need) {
            return Status(StatusCode::kParseError,
                          arrayWhere(*conn_a) + ": cell " + std::to_string(c) + " of type " +
                              std::to_string(type) + " has " + std::to_string(n) +
                              " nodes, expected " + std::to_string(need));
          }
        }
        if (n > 0) return Status::ok();
        start = end;
      }
      return Status::ok();
    };
    auto take = [&](int64_t v) -> Status {
      const bool tet = type == kVtkTetra || type == kVtkQuadraticTetra;
      const int64_t k = at - start;
      if (tet && k < 4) {
        if (v < 0 || v >= piece.num_points) {
          return Status(StatusCode::kOutOfRange,
                        arrayWhere(*conn_a) + ": node " + std::to_string(k) + " of cell " +
                            std::to_string(c) + " is " + std::to_string(v) + ", expected 0 to " +
                            std::to_string(piece.num_points - 1));
        }
        mesh->tets.push_back(uint32_t(base + size_t(v)));
      }
      if (++at < end) return Status::ok();
      if (tet && any_labels) {
        int64_t label = label_a ? labels.intAt(c) : 0;
        if (label < std::numeric_limits<int32_t>::min() ||
            label > std::numeric_limits<int32_t>::max()) {
          return Status(StatusCode::kOutOfRange,
                        arrayWhere(*label_a) + ": label of cell " + std::to_string(c) + " (" +
                            std::to_string(label) + ") does not fit 32 bits");
        }
        mesh->tet_labels.push_back(int32_t(label));
      }
      start = end;
      ++c;
      return nextCell();
    };
    TETLOD_RETURN_IF_ERROR(nextCell());
    TETLOD_RETURN_IF_ERROR(decodeIntsStreaming(file, *conn_a, prev, take));
    return Status::ok();
  }

  const std::string& path_;
  const std::vector<uint8_t>& bytes_;
  std::string_view text_;
};

// ------------------------------------------------------------------ writer

constexpr uint64_t kBlockSize = 32768;

struct OutArray {
  const char* name;
  const char* type;
  int components;
  std::vector<uint8_t> data;  // little-endian values
};

/// Binary payload of one array as VTK lays it out: header words (UInt64) then data.
/// Returns header and body separately so inline compressed data can encode them as two runs.
void encodePayload(const std::vector<uint8_t>& data, bool zlib, std::vector<uint8_t>* header,
                   std::vector<uint8_t>* body) {
  auto put = [&](uint64_t v) {
    uint8_t b[8];
    std::memcpy(b, &v, 8);
    header->insert(header->end(), b, b + 8);
  };
  header->clear();
  body->clear();
  if (!zlib) {
    put(data.size());
    *body = data;
    return;
  }
  uint64_t nblocks = (data.size() + kBlockSize - 1) / kBlockSize;
  uint64_t last = data.size() % kBlockSize;
  put(nblocks);
  put(kBlockSize);
  put(last);
  for (uint64_t i = 0; i < nblocks; ++i) {
    size_t begin = size_t(i * kBlockSize);
    size_t n = std::min<size_t>(kBlockSize, data.size() - begin);
    std::vector<uint8_t> c = zlibCompress(data.data() + begin, n);
    put(c.size());
    body->insert(body->end(), c.begin(), c.end());
  }
}

template <typename T>
std::vector<uint8_t> toBytes(const std::vector<T>& v) {
  std::vector<uint8_t> out(v.size() * sizeof(T));
  if (!v.empty()) std::memcpy(out.data(), v.data(), out.size());
  return out;
}

void writeAsciiValues(AtomicFile& file, const OutArray& a) {
  std::string type = a.type;
  size_t elem = type == "UInt8" ? 1 : (type == "Int32" || type == "Float32") ? 4 : 8;
  size_t count = a.data.size() / elem;
  size_t per_line = type == "Float32" ? 6 : 12;
  for (size_t i = 0; i < count; ++i) {
    if (i % per_line == 0) file.write(i ? "\n          " : "          ");
    else file.write(" ");
    const uint8_t* p = a.data.data() + i * elem;
    if (type == "Float32") {
      float f;
      std::memcpy(&f, p, 4);
      file.writeFloat(f);
    } else if (type == "UInt8") {
      file.writeInt(*p);
    } else if (type == "Int32") {
      int32_t v;
      std::memcpy(&v, p, 4);
      file.writeInt(v);
    } else {
      int64_t v;
      std::memcpy(&v, p, 8);
      file.writeInt(v);
    }
  }
  if (count) file.write("\n");
}

}  // namespace

StatusOr<lod::TetMesh> readVtu(const std::string& path, const std::vector<uint8_t>& bytes) {
  return VtuReader(path, bytes).read();
}

Status writeVtu(AtomicFile& file, const lod::TetMesh& mesh, TetMeshFormat format) {
  bool ascii = format == TetMeshFormat::kVtuAscii;
  bool appended = format == TetMeshFormat::kVtuAppendedRaw || format == TetMeshFormat::kVtuAppendedZlib;
  bool zlib = format == TetMeshFormat::kVtuBase64Zlib || format == TetMeshFormat::kVtuAppendedZlib;
  if (!ascii && !appended && format != TetMeshFormat::kVtuBase64 && !zlib) {
    return Status(StatusCode::kInvalidArgument, file.path() + ": format " +
                                                    tetMeshFormatName(format) +
                                                    " is not a VTK XML (.vtu) format");
  }
  if (!mesh.tet_labels.empty() && mesh.tet_labels.size() != mesh.tetCount()) {
    return Status(StatusCode::kInvalidArgument,
                  file.path() + ": mesh has " + std::to_string(mesh.tet_labels.size()) +
                      " tet labels for " + std::to_string(mesh.tetCount()) + " tets");
  }
  const size_t nt = mesh.tetCount();
  std::vector<int64_t> conn(mesh.tets.begin(), mesh.tets.end());
  std::vector<int64_t> offsets(nt);
  for (size_t t = 0; t < nt; ++t) offsets[t] = int64_t(4 * (t + 1));
  std::vector<uint8_t> types(nt, uint8_t(kVtkTetra));

  std::vector<OutArray> arrays;
  arrays.push_back({"Points", "Float32", 3, toBytes(mesh.positions)});
  arrays.push_back({"connectivity", "Int64", 1, toBytes(conn)});
  arrays.push_back({"offsets", "Int64", 1, toBytes(offsets)});
  arrays.push_back({"types", "UInt8", 1, types});
  if (!mesh.tet_labels.empty()) arrays.push_back({"label", "Int32", 1, toBytes(mesh.tet_labels)});

  file.write("<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" "
             "byte_order=\"LittleEndian\" header_type=\"UInt64\"");
  if (zlib) file.write(" compressor=\"vtkZLibDataCompressor\"");
  file.write(">\n  <UnstructuredGrid>\n    <Piece NumberOfPoints=\"");
  file.writeInt(int64_t(mesh.vertexCount()));
  file.write("\" NumberOfCells=\"");
  file.writeInt(int64_t(nt));
  file.write("\">\n");

  std::vector<std::vector<uint8_t>> appended_parts;
  uint64_t appended_offset = 0;
  for (size_t i = 0; i < arrays.size(); ++i) {
    const OutArray& a = arrays[i];
    if (i == 0) file.write("      <Points>\n");
    if (i == 1) file.write("      <Cells>\n");
    if (i == 4) file.write("      <CellData Scalars=\"label\">\n");
    file.write("        <DataArray type=\"");
    file.write(a.type);
    file.write("\" Name=\"");
    file.write(a.name);
    file.write("\"");
    if (a.components != 1) {
      file.write(" NumberOfComponents=\"");
      file.writeInt(a.components);
      file.write("\"");
    }
    if (ascii) {
      file.write(" format=\"ascii\">\n");
      writeAsciiValues(file, a);
      file.write("        </DataArray>\n");
    } else {
      std::vector<uint8_t> header, body;
      encodePayload(a.data, zlib, &header, &body);
      if (appended) {
        file.write(" format=\"appended\" offset=\"");
        file.writeInt(int64_t(appended_offset));
        file.write("\"/>\n");
        appended_offset += header.size() + body.size();
        header.insert(header.end(), body.begin(), body.end());
        appended_parts.push_back(std::move(header));
      } else {
        file.write(" format=\"binary\">\n          ");
        if (zlib) {
          // VTK encodes the compression header and the blocks as two base64 runs.
          file.write(base64Encode(header.data(), header.size()));
          file.write(base64Encode(body.data(), body.size()));
        } else {
          header.insert(header.end(), body.begin(), body.end());
          file.write(base64Encode(header.data(), header.size()));
        }
        file.write("\n        </DataArray>\n");
      }
    }
    if (i == 0) file.write("      </Points>\n");
    if (i == 3) file.write("      </Cells>\n");
    if (i == 4) file.write("      </CellData>\n");
  }
  file.write("    </Piece>\n  </UnstructuredGrid>\n");
  if (appended) {
    file.write("  <AppendedData encoding=\"raw\">\n   _");
    for (const auto& part : appended_parts) file.write(part.data(), part.size());
    file.write("\n  </AppendedData>\n");
  }
  file.write("</VTKFile>\n");
  return Status::ok();
}

}  // namespace tetlod::io::detail
