// Gmsh MSH reader and writer: versions 2.x (2.0-2.2) and 4.1, ASCII and binary, following the
// "MSH file format" chapter of the Gmsh reference manual (sections $MeshFormat, $PhysicalNames,
// $Entities, $Nodes, $Elements; every other section is skipped up to its $End line).
//
// Reading keeps every node in file order and the linear tets (type 4) and the corners of
// second-order tets (type 11); other elements are skipped. Node tags may be sparse and
// unordered: they are mapped to indices through a dense table when the largest tag is small
// next to the node count, else through a sorted table. Labels (TetMesh::tet_labels) come from
// the physical tag of each tet (2.x: its first tag; 4.1: the first physical tag of its volume
// entity in $Entities). When no tet has a nonzero physical tag (no physical groups, or a 4.1
// file without $Entities), the elementary (entity) tags are the labels if there are several,
// else the mesh has no labels. Label 0 therefore means "no physical group": a mesh whose labels
// are all 0 reads back without labels.
//
// Binary files are little-endian with data-size 8 (the only variant Gmsh writes); a file whose
// endianness check int is byte-swapped is reported as unsupported.
#include <algorithm>
#include <cfloat>
#include <cmath>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "io_util.h"
#include "tet_mesh_formats.h"

namespace tetlod::io::detail {

namespace {

// clang-format off
/// Nodes per Gmsh element type 1..31 (0 = unknown), from the manual's list of element types.
constexpr int kNodesPerType[32] = {
    0,  2,  3,  4,  4,  8,  6,  5,   // -, line, tri, quad, tet, hex, prism, pyramid
    3,  6,  9,  10, 27, 18, 14, 1,   // line3, tri6, quad9, tet10, hex27, prism18, pyramid14, point
    8,  20, 15, 13, 9,  10, 12, 15,  // quad8, hex20, prism15, pyramid13, tri9, tri10, tri12, tri15
    15, 21, 4,  5,  6,  20, 35, 56,  // tri15 incomplete, tri21, line4/5/6, tet20/35/56
};
// clang-format on

/// Nodes per element of a Gmsh element type, 0 when the type is unknown.
int gmshElementNodeCount(int64_t type) {
  if (type >= 0 && type < 32) return kNodesPerType[type];
  if (type == 92) return 64;   // 64-node hexahedron
  if (type == 93) return 125;  // 125-node hexahedron
  return 0;
}

/// Element types whose first four nodes are the corners of a tet that we keep.
bool isTetType(int64_t type) {
  return type == 4 || type == 11;
}

std::string num(uint64_t v) {
  return std::to_string(v);
}

/// Node tag -> index, dense when tags are compact, sorted otherwise.
class TagIndex {
 public:
  /// Builds the table; false (with *dup set) when a tag appears twice.
  bool build(const std::vector<uint64_t>& tags, uint64_t* dup) {
    uint64_t max_tag = 0;
    for (uint64_t t : tags) max_tag = std::max(max_tag, t);
    dense_.clear();
    sorted_.clear();
    if (max_tag <= 4 * uint64_t(tags.size()) + 1024) {
      use_dense_ = true;
      dense_.assign(size_t(max_tag) + 1, 0);
      for (size_t i = 0; i < tags.size(); ++i) {
        if (dense_[size_t(tags[i])] != 0) {
          *dup = tags[i];
          return false;
        }
        dense_[size_t(tags[i])] = uint32_t(i + 1);
      }
      return true;
    }
    use_dense_ = false;
    sorted_.reserve(tags.size());
    for (size_t i = 0; i < tags.size(); ++i) sorted_.emplace_back(tags[i], uint32_t(i));
    std::sort(sorted_.begin(), sorted_.end());
    for (size_t i = 1; i < sorted_.size(); ++i) {
      if (sorted_[i].first == sorted_[i - 1].first) {
        *dup = sorted_[i].first;
        return false;
      }
    }
    return true;
  }
  /// Index of `tag`, or false when no node has it.
  bool find(uint64_t tag, uint32_t* index) const {
    if (use_dense_) {
      if (tag >= dense_.size() || dense_[size_t(tag)] == 0) return false;
      *index = dense_[size_t(tag)] - 1;
      return true;
    }
    auto it = std::lower_bound(sorted_.begin(), sorted_.end(), std::make_pair(tag, uint32_t(0)));
    if (it == sorted_.end() || it->first != tag) return false;
    *index = it->second;
    return true;
  }

 private:
  bool use_dense_ = true;
  std::vector<uint32_t> dense_;
  std::vector<std::pair<uint64_t, uint32_t>> sorted_;
};

class GmshReader {
 public:
  GmshReader(const std::string& path, const std::vector<uint8_t>& bytes)
      : path_(path),
        text_(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()), path),
        bin_(bytes.data(), bytes.size(), path) {}

  StatusOr<lod::TetMesh> run();

 private:
  Status readMeshFormat();
  Status readEntities();
  Status readNodes22();
  Status readNodes41();
  Status readElements22();
  Status readElements41();
  Status skipSection(std::string_view name);
  Status expectEnd(std::string_view name);
  Status finish(lod::TetMesh* mesh);

  // ---- text helpers
  Status textCount(uint64_t* value, const char* what) {
    int64_t v;
    TETLOD_RETURN_IF_ERROR(text_.nextInt(&v, what));
    if (v < 0)
      return text_.error(std::string("expected ") + what + " >= 0, found " + std::to_string(v));
    *value = uint64_t(v);
    return Status::ok();
  }
  Status textInt(int64_t* value, const char* what) { return text_.nextInt(value, what); }
  /// Fails when `count` items of `tokens_each` tokens cannot fit in the remaining text
  /// (every token takes at least one character and one separator).
  Status textCanHold(uint64_t count, uint64_t tokens_each, const char* what) {
    uint64_t remaining = text_.text().size() - text_.offset();
    if (count > 0 && count > (remaining + 1) / (2 * tokens_each)) {
      return Status(StatusCode::kTruncated, path_ + ":" + num(text_.line()) + ": announces " +
                                                num(count) + " " + what + " but only " +
                                                num(remaining) + " bytes remain");
    }
    return Status::ok();
  }
  Status textCoord(float* out) {
    double v;
    TETLOD_RETURN_IF_ERROR(text_.nextDouble(&v, "a node coordinate"));
    if (!toFiniteFloat(v, out)) {
      return Status(StatusCode::kNonFinite, path_ + ":" + num(text_.line()) + ": node coordinate " +
                                                std::to_string(v) +
                                                " is not finite (or exceeds float range)");
    }
    return Status::ok();
  }

  // ---- binary helpers: the binary cursor runs over the same bytes as the text cursor.
  /// Ends the current text line and moves the binary cursor to the start of the next line.
  void beginBinary() {
    std::string_view rest;
    text_.nextLine(&rest);
    bin_.seek(text_.offset());
  }
  void endBinary() { text_.setOffset(bin_.offset()); }
  Status binInt(int32_t* v, const char* what) {
    if (!bin_.readValue(v)) return bin_.truncated(what);
    return Status::ok();
  }
  Status binSize(uint64_t* v, const char* what) {
    if (!bin_.readValue(v)) return bin_.truncated(what);
    return Status::ok();
  }
  Status binCanHold(uint64_t count, uint64_t elem_size, const char* what) {
    if (!bin_.canHold(count, elem_size)) {
      return Status(StatusCode::kTruncated, path_ + ": byte " + num(bin_.offset()) +
                                                ": announces " + num(count) + " " + what + " (" +
                                                num(elem_size) + " bytes each) but only " +
                                                num(bin_.remaining()) + " bytes remain");
    }
    return Status::ok();
  }
  Status binCoord(float* out) {
    double v;
    size_t at = bin_.offset();
    if (!bin_.readValue(&v)) return bin_.truncated("a node coordinate (8-byte double)");
    if (!toFiniteFloat(v, out)) {
      return Status(StatusCode::kNonFinite, path_ + ": byte " + num(at) + ": node coordinate " +
                                                std::to_string(v) +
                                                " is not finite (or exceeds float range)");
    }
    return Status::ok();
  }

  Status addNode(uint64_t tag, const float xyz[3], size_t where, bool binary_where) {
    if (tag == 0) {
      return Status(StatusCode::kOutOfRange,
                    binary_where ? path_ + ": byte " + num(where) + ": node tag 0 (tags start at 1)"
                                 : path_ + ":" + num(where) + ": node tag 0 (tags start at 1)");
    }
    if (node_tags_.size() >= size_t(UINT32_MAX)) {
      return Status(StatusCode::kUnsupported, path_ + ": more than 2^32-1 nodes");
    }
    node_tags_.push_back(tag);
    positions_.insert(positions_.end(), xyz, xyz + 3);
    return Status::ok();
  }
  /// Records a tet whose element ended at the current position (line or byte, for messages).
  void addTet(const uint64_t nodes[4], uint64_t elem_tag, int64_t physical, int64_t entity) {
    tet_where_.push_back(binary_ ? bin_.offset() : text_.line());
    tet_nodes_.insert(tet_nodes_.end(), nodes, nodes + 4);
    tet_elem_tags_.push_back(elem_tag);
    tet_physical_.push_back(physical);
    tet_entity_.push_back(entity);
  }

  const std::string& path_;
  TextCursor text_;
  ByteCursor bin_;
  bool binary_ = false;
  int major_ = 0;
  bool seen_nodes_ = false;
  bool seen_elements_ = false;
  bool seen_entities_ = false;
  /// 4.1: volume entity tag -> its first physical tag (0 = none), from $Entities.
  std::vector<std::pair<int64_t, int64_t>> volume_physical_;

  std::vector<float> positions_;
  std::vector<uint64_t> node_tags_;
  std::vector<uint64_t> tet_nodes_;  // node tags, 4 per tet, resolved in finish()
  std::vector<uint64_t> tet_elem_tags_;
  std::vector<size_t> tet_where_;  // line (ASCII) or end byte offset (binary) of each tet
  std::vector<int64_t> tet_physical_;
  std::vector<int64_t> tet_entity_;
};

StatusOr<lod::TetMesh> GmshReader::run() {
  std::string_view tok;
  if (!text_.peek(&tok)) {
    return Status(StatusCode::kTruncated,
                  path_ + ": empty file, expected a Gmsh $MeshFormat section");
  }
  if (tok == "$NOD" || tok == "$NOE") {
    return Status(StatusCode::kUnsupported,
                  path_ + ":1: MSH 1.0 file ($NOD); only MSH 2.x and 4.1 are supported");
  }
  if (tok != "$MeshFormat") {
    return text_.error("expected '$MeshFormat' (a Gmsh .msh file), found '" +
                       std::string(tok.substr(0, 40)) + "'");
  }
  text_.next(&tok);
  TETLOD_RETURN_IF_ERROR(readMeshFormat());

  while (text_.next(&tok)) {
    if (tok.size() < 2 || tok[0] != '$') {
      return text_.error("expected a section start such as '$Nodes', found '" +
                         std::string(tok.substr(0, 40)) + "'");
    }
    std::string_view name = tok.substr(1);
    if (name == "Nodes") {
      if (seen_nodes_) return text_.error("second $Nodes section (only one is supported)");
      seen_nodes_ = true;
      TETLOD_RETURN_IF_ERROR(major_ == 2 ? readNodes22() : readNodes41());
    } else if (name == "Elements") {
      if (seen_elements_) return text_.error("second $Elements section (only one is supported)");
      seen_elements_ = true;
      TETLOD_RETURN_IF_ERROR(major_ == 2 ? readElements22() : readElements41());
    } else if (name == "Entities" && major_ == 4) {
      if (seen_entities_) return text_.error("second $Entities section");
      seen_entities_ = true;
      TETLOD_RETURN_IF_ERROR(readEntities());
    } else if (name == "MeshFormat") {
      return text_.error("second $MeshFormat section");
    } else if (name.substr(0, 3) == "End") {
      return text_.error("'" + std::string(tok.substr(0, 40)) + "' without its section start");
    } else {
      // $PhysicalNames (names have no place in TetMesh), $NodeData, $Periodic, $Comments, ...
      TETLOD_RETURN_IF_ERROR(skipSection(name));
    }
  }
  if (!seen_nodes_) return text_.endOfFile("a $Nodes section");
  if (!seen_elements_) return text_.endOfFile("an $Elements section");
  lod::TetMesh mesh;
  TETLOD_RETURN_IF_ERROR(finish(&mesh));
  return mesh;
}

Status GmshReader::readMeshFormat() {
  std::string_view version;
  if (!text_.next(&version)) return text_.endOfFile("the MSH version number");
  double v = 0;
  if (!parseDouble(version, &v)) {
    return text_.error("expected the MSH version number, found '" +
                       std::string(version.substr(0, 40)) + "'");
  }
  if (v >= 2.0 && v < 3.0) {
    major_ = 2;
  } else if (version == "4.1") {
    major_ = 4;
  } else {
    return Status(StatusCode::kUnsupported, path_ + ":" + num(text_.line()) + ": MSH version " +
                                                std::string(version.substr(0, 40)) +
                                                " is not supported (expected 2.x or 4.1)");
  }
  int64_t file_type = 0, data_size = 0;
  TETLOD_RETURN_IF_ERROR(textInt(&file_type, "the file type (0 = ASCII, 1 = binary)"));
  if (file_type != 0 && file_type != 1) {
    return text_.error("expected the file type 0 (ASCII) or 1 (binary), found " +
                       std::to_string(file_type));
  }
  TETLOD_RETURN_IF_ERROR(textInt(&data_size, "the data size"));
  if (data_size != 8) {
    return Status(StatusCode::kUnsupported, path_ + ":" + num(text_.line()) + ": data size " +
                                                std::to_string(data_size) +
                                                " is not supported (expected 8)");
  }
  binary_ = file_type == 1;
  if (binary_) {
    beginBinary();
    int32_t one = 0;
    size_t at = bin_.offset();
    TETLOD_RETURN_IF_ERROR(binInt(&one, "the endianness check int 1"));
    if (one == 0x01000000) {
      return Status(
          StatusCode::kUnsupported,
          path_ + ": byte " + num(at) + ": big-endian binary MSH files are not supported");
    }
    if (one != 1) {
      return Status(StatusCode::kParseError, path_ + ": byte " + num(at) +
                                                 ": expected the endianness check int 1, found " +
                                                 std::to_string(one));
    }
    endBinary();
  }
  return expectEnd("MeshFormat");
}

Status GmshReader::expectEnd(std::string_view name) {
  return text_.expect("$End" + std::string(name));
}

Status GmshReader::skipSection(std::string_view name) {
  std::string end = "$End" + std::string(name);
  std::string_view all = text_.text();
  size_t from = text_.offset();
  while (true) {
    size_t at = all.find(end, from);
    if (at == std::string_view::npos) return text_.endOfFile("'" + end + "'");
    size_t after = at + end.size();
    bool starts_line = at == 0 || all[at - 1] == '\n' || all[at - 1] == '\r';
    bool ends_token = after == all.size() || all[after] == '\n' || all[after] == '\r' ||
                      all[after] == ' ' || all[after] == '\t';
    if (starts_line && ends_token) {
      text_.setOffset(after);
      return Status::ok();
    }
    from = at + 1;
  }
}

Status GmshReader::readEntities() {
  uint64_t counts[4];
  const char* names[4] = {"the number of points", "the number of curves", "the number of surfaces",
                          "the number of volumes"};
  if (!binary_) {
    for (int i = 0; i < 4; ++i) TETLOD_RETURN_IF_ERROR(textCount(&counts[i], names[i]));
    for (int dim = 0; dim < 4; ++dim) {
      // point: tag x y z nPhys phys...; others: tag 6 doubles nPhys phys... nBound bound...
      TETLOD_RETURN_IF_ERROR(textCanHold(counts[dim], dim == 0 ? 5 : 9, "entities"));
      for (uint64_t e = 0; e < counts[dim]; ++e) {
        int64_t tag;
        TETLOD_RETURN_IF_ERROR(textInt(&tag, "an entity tag"));
        double box;
        for (int k = 0; k < (dim == 0 ? 3 : 6); ++k) {
          TETLOD_RETURN_IF_ERROR(text_.nextDouble(&box, "an entity bounding box coordinate"));
        }
        uint64_t n_phys;
        TETLOD_RETURN_IF_ERROR(textCount(&n_phys, "the number of physical tags"));
        TETLOD_RETURN_IF_ERROR(textCanHold(n_phys, 1, "physical tags"));
        int64_t first_phys = 0;
        for (uint64_t p = 0; p < n_phys; ++p) {
          int64_t phys;
          TETLOD_RETURN_IF_ERROR(textInt(&phys, "a physical tag"));
          if (p == 0) first_phys = phys;
        }
        if (dim == 3) volume_physical_.emplace_back(tag, first_phys);
        if (dim > 0) {
          uint64_t n_bound;
          TETLOD_RETURN_IF_ERROR(textCount(&n_bound, "the number of bounding entities"));
          TETLOD_RETURN_IF_ERROR(textCanHold(n_bound, 1, "bounding entities"));
          for (uint64_t b = 0; b < n_bound; ++b) {
            int64_t bound;
            TETLOD_RETURN_IF_ERROR(textInt(&bound, "a bounding entity tag"));
          }
        }
      }
    }
  } else {
    beginBinary();
    for (int i = 0; i < 4; ++i) TETLOD_RETURN_IF_ERROR(binSize(&counts[i], names[i]));
    for (int dim = 0; dim < 4; ++dim) {
      const uint64_t min_size = dim == 0 ? 4 + 24 + 8 : 4 + 48 + 8 + 8;
      TETLOD_RETURN_IF_ERROR(binCanHold(counts[dim], min_size, "entities"));
      for (uint64_t e = 0; e < counts[dim]; ++e) {
        int32_t tag = 0;
        TETLOD_RETURN_IF_ERROR(binInt(&tag, "an entity tag"));
        if (!bin_.skip(dim == 0 ? 24 : 48)) return bin_.truncated("an entity bounding box");
        uint64_t n_phys;
        TETLOD_RETURN_IF_ERROR(binSize(&n_phys, "the number of physical tags"));
        TETLOD_RETURN_IF_ERROR(binCanHold(n_phys, 4, "physical tags"));
        int32_t first_phys = 0;
        for (uint64_t p = 0; p < n_phys; ++p) {
          int32_t phys = 0;
          TETLOD_RETURN_IF_ERROR(binInt(&phys, "a physical tag"));
          if (p == 0) first_phys = phys;
        }
        if (dim == 3) volume_physical_.emplace_back(tag, first_phys);
        if (dim > 0) {
          uint64_t n_bound;
          TETLOD_RETURN_IF_ERROR(binSize(&n_bound, "the number of bounding entities"));
          TETLOD_RETURN_IF_ERROR(binCanHold(n_bound, 4, "bounding entities"));
          if (!bin_.skip(size_t(n_bound) * 4)) return bin_.truncated("bounding entity tags");
        }
      }
    }
    endBinary();
  }
  std::sort(volume_physical_.begin(), volume_physical_.end());
  return expectEnd("Entities");
}

Status GmshReader::readNodes22() {
  uint64_t count;
  TETLOD_RETURN_IF_ERROR(textCount(&count, "the number of nodes"));
  if (!binary_) {
    TETLOD_RETURN_IF_ERROR(textCanHold(count, 4, "nodes"));
    positions_.reserve(size_t(count) * 3);
    node_tags_.reserve(size_t(count));
    for (uint64_t i = 0; i < count; ++i) {
      uint64_t tag = 0;
      TETLOD_RETURN_IF_ERROR(textCount(&tag, "a node tag"));
      size_t line = text_.line();
      float xyz[3];
      for (float& c : xyz) TETLOD_RETURN_IF_ERROR(textCoord(&c));
      TETLOD_RETURN_IF_ERROR(addNode(tag, xyz, line, false));
    }
  } else {
    beginBinary();
    TETLOD_RETURN_IF_ERROR(binCanHold(count, 4 + 24, "nodes"));
    positions_.reserve(size_t(count) * 3);
    node_tags_.reserve(size_t(count));
    for (uint64_t i = 0; i < count; ++i) {
      size_t at = bin_.offset();
      int32_t tag = 0;
      TETLOD_RETURN_IF_ERROR(binInt(&tag, "a node tag"));
      if (tag < 0) return bin_.error("negative node tag " + std::to_string(tag));
      float xyz[3];
      for (float& c : xyz) TETLOD_RETURN_IF_ERROR(binCoord(&c));
      TETLOD_RETURN_IF_ERROR(addNode(uint64_t(tag), xyz, at, true));
    }
    endBinary();
  }
  return expectEnd("Nodes");
}

Status GmshReader::readNodes41() {
  uint64_t blocks, count, min_tag, max_tag;
  if (!binary_) {
    TETLOD_RETURN_IF_ERROR(textCount(&blocks, "the number of node blocks"));
    TETLOD_RETURN_IF_ERROR(textCount(&count, "the number of nodes"));
    TETLOD_RETURN_IF_ERROR(textCount(&min_tag, "the minimum node tag"));
    TETLOD_RETURN_IF_ERROR(textCount(&max_tag, "the maximum node tag"));
    TETLOD_RETURN_IF_ERROR(textCanHold(blocks, 4, "node blocks"));
    TETLOD_RETURN_IF_ERROR(textCanHold(count, 4, "nodes"));
    positions_.reserve(size_t(count) * 3);
    node_tags_.reserve(size_t(count));
    for (uint64_t b = 0; b < blocks; ++b) {
      int64_t dim, entity, parametric;
      uint64_t n = 0;
      TETLOD_RETURN_IF_ERROR(textInt(&dim, "the entity dimension of a node block"));
      TETLOD_RETURN_IF_ERROR(textInt(&entity, "the entity tag of a node block"));
      TETLOD_RETURN_IF_ERROR(textInt(&parametric, "the parametric flag of a node block"));
      TETLOD_RETURN_IF_ERROR(textCount(&n, "the number of nodes in the block"));
      if (dim < 0 || dim > 3)
        return text_.error("expected an entity dimension 0..3, found " + std::to_string(dim));
      if (parametric != 0 && parametric != 1) {
        return text_.error("expected the parametric flag 0 or 1, found " +
                           std::to_string(parametric));
      }
      if (n > count - std::min<uint64_t>(count, node_tags_.size())) {
        return text_.error("node block holds " + num(n) + " nodes, more than the " + num(count) +
                           " announced in the $Nodes header");
      }
      const uint64_t coords = 3 + (parametric ? uint64_t(dim) : 0);
      TETLOD_RETURN_IF_ERROR(textCanHold(n, 1 + coords, "nodes in a block"));
      size_t first = node_tags_.size();
      for (uint64_t i = 0; i < n; ++i) {
        uint64_t tag = 0;
        TETLOD_RETURN_IF_ERROR(textCount(&tag, "a node tag"));
        if (tag == 0)
          return Status(StatusCode::kOutOfRange,
                        path_ + ":" + num(text_.line()) + ": node tag 0 (tags start at 1)");
        node_tags_.push_back(tag);
      }
      positions_.resize(node_tags_.size() * 3);
      for (uint64_t i = 0; i < n; ++i) {
        float* xyz = &positions_[3 * (first + size_t(i))];
        for (int k = 0; k < 3; ++k) TETLOD_RETURN_IF_ERROR(textCoord(&xyz[k]));
        for (uint64_t k = 3; k < coords; ++k) {
          double uvw;
          TETLOD_RETURN_IF_ERROR(text_.nextDouble(&uvw, "a parametric node coordinate"));
        }
      }
    }
  } else {
    beginBinary();
    TETLOD_RETURN_IF_ERROR(binSize(&blocks, "the number of node blocks"));
    TETLOD_RETURN_IF_ERROR(binSize(&count, "the number of nodes"));
    TETLOD_RETURN_IF_ERROR(binSize(&min_tag, "the minimum node tag"));
    TETLOD_RETURN_IF_ERROR(binSize(&max_tag, "the maximum node tag"));
    TETLOD_RETURN_IF_ERROR(binCanHold(blocks, 12 + 8, "node blocks"));
    TETLOD_RETURN_IF_ERROR(binCanHold(count, 8 + 24, "nodes"));
    positions_.reserve(size_t(count) * 3);
    node_tags_.reserve(size_t(count));
    for (uint64_t b = 0; b < blocks; ++b) {
      int32_t dim = 0, entity = 0, parametric = 0;
      uint64_t n = 0;
      TETLOD_RETURN_IF_ERROR(binInt(&dim, "the entity dimension of a node block"));
      TETLOD_RETURN_IF_ERROR(binInt(&entity, "the entity tag of a node block"));
      TETLOD_RETURN_IF_ERROR(binInt(&parametric, "the parametric flag of a node block"));
      if (dim < 0 || dim > 3)
        return bin_.error("expected an entity dimension 0..3, found " + std::to_string(dim));
      if (parametric != 0 && parametric != 1) {
        return bin_.error("expected the parametric flag 0 or 1, found " +
                          std::to_string(parametric));
      }
      TETLOD_RETURN_IF_ERROR(binSize(&n, "the number of nodes in the block"));
      if (n > count - std::min<uint64_t>(count, node_tags_.size())) {
        return bin_.error("node block holds " + num(n) + " nodes, more than the " + num(count) +
                          " announced in the $Nodes header");
      }
      const uint64_t coords = 3 + (parametric ? uint64_t(dim) : 0);
      TETLOD_RETURN_IF_ERROR(binCanHold(n, 8 + 8 * coords, "nodes in a block"));
      size_t first = node_tags_.size();
      for (uint64_t i = 0; i < n; ++i) {
        uint64_t tag = 0;
        TETLOD_RETURN_IF_ERROR(binSize(&tag, "a node tag"));
        if (tag == 0)
          return Status(StatusCode::kOutOfRange, path_ + ": byte " + num(bin_.offset() - 8) +
                                                     ": node tag 0 (tags start at 1)");
        node_tags_.push_back(tag);
      }
      positions_.resize(node_tags_.size() * 3);
      for (uint64_t i = 0; i < n; ++i) {
        float* xyz = &positions_[3 * (first + size_t(i))];
        for (int k = 0; k < 3; ++k) TETLOD_RETURN_IF_ERROR(binCoord(&xyz[k]));
        if (!bin_.skip(size_t(coords - 3) * 8))
          return bin_.truncated("parametric node coordinates");
      }
    }
    endBinary();
  }
  if (node_tags_.size() != count) {
    return text_.error("$Nodes announces " + num(count) + " nodes but its blocks hold " +
                       num(node_tags_.size()));
  }
  if (node_tags_.size() >= size_t(UINT32_MAX)) {
    return Status(StatusCode::kUnsupported, path_ + ": more than 2^32-1 nodes");
  }
  return expectEnd("Nodes");
}

Status GmshReader::readElements22() {
  uint64_t count;
  TETLOD_RETURN_IF_ERROR(textCount(&count, "the number of elements"));
  if (!binary_) {
    TETLOD_RETURN_IF_ERROR(textCanHold(count, 4, "elements"));
    for (uint64_t i = 0; i < count; ++i) {
      uint64_t tag, n_tags;
      int64_t type;
      TETLOD_RETURN_IF_ERROR(textCount(&tag, "an element tag"));
      TETLOD_RETURN_IF_ERROR(textInt(&type, "an element type"));
      TETLOD_RETURN_IF_ERROR(textCount(&n_tags, "the number of element tags"));
      TETLOD_RETURN_IF_ERROR(textCanHold(n_tags, 1, "element tags"));
      int64_t physical = 0, entity = 0;
      for (uint64_t t = 0; t < n_tags; ++t) {
        int64_t v;
        TETLOD_RETURN_IF_ERROR(textInt(&v, "an element tag value"));
        if (t == 0) physical = v;
        if (t == 1) entity = v;
      }
      int n = gmshElementNodeCount(type);
      if (n == 0) {  // unknown type: its nodes run to the end of the line
        std::string_view rest;
        text_.nextLine(&rest);
        continue;
      }
      uint64_t nodes[4] = {0, 0, 0, 0};
      for (int k = 0; k < n; ++k) {
        uint64_t node = 0;
        TETLOD_RETURN_IF_ERROR(textCount(&node, "a node tag of an element"));
        if (k < 4) nodes[k] = node;
      }
      if (isTetType(type)) addTet(nodes, tag, physical, entity);
    }
  } else {
    beginBinary();
    TETLOD_RETURN_IF_ERROR(binCanHold(count, 4, "elements"));
    uint64_t done = 0;
    while (done < count) {
      int32_t type = 0, n_follow = 0, n_tags = 0;
      TETLOD_RETURN_IF_ERROR(binInt(&type, "an element block type"));
      TETLOD_RETURN_IF_ERROR(binInt(&n_follow, "the number of elements in the block"));
      TETLOD_RETURN_IF_ERROR(binInt(&n_tags, "the number of tags per element"));
      int n = gmshElementNodeCount(type);
      if (n == 0) {
        return Status(StatusCode::kUnsupported,
                      path_ + ": byte " + num(bin_.offset() - 12) + ": unknown element type " +
                          std::to_string(type) + " (its node count is needed to skip it)");
      }
      if (n_follow < 0 || n_tags < 0) {
        return bin_.error("negative element or tag count in an element block header");
      }
      if (uint64_t(n_follow) > count - done) {
        return bin_.error("element block of " + std::to_string(n_follow) +
                          " elements exceeds the " + num(count) + " announced");
      }
      const uint64_t ints = 1 + uint64_t(n_tags) + uint64_t(n);
      TETLOD_RETURN_IF_ERROR(binCanHold(uint64_t(n_follow), 4 * ints, "elements"));
      for (int32_t e = 0; e < n_follow; ++e) {
        int32_t tag = 0;
        TETLOD_RETURN_IF_ERROR(binInt(&tag, "an element tag"));
        int64_t physical = 0, entity = 0;
        for (int32_t t = 0; t < n_tags; ++t) {
          int32_t v = 0;
          TETLOD_RETURN_IF_ERROR(binInt(&v, "an element tag value"));
          if (t == 0) physical = v;
          if (t == 1) entity = v;
        }
        uint64_t nodes[4] = {0, 0, 0, 0};
        for (int k = 0; k < n; ++k) {
          int32_t node = 0;
          TETLOD_RETURN_IF_ERROR(binInt(&node, "a node tag of an element"));
          if (k < 4) nodes[k] = node < 0 ? 0 : uint64_t(node);
        }
        if (isTetType(type)) addTet(nodes, uint64_t(uint32_t(tag)), physical, entity);
      }
      done += uint64_t(n_follow);
    }
    endBinary();
  }
  return expectEnd("Elements");
}

Status GmshReader::readElements41() {
  uint64_t blocks, count, min_tag, max_tag;
  const bool bin = binary_;
  if (!bin) {
    TETLOD_RETURN_IF_ERROR(textCount(&blocks, "the number of element blocks"));
    TETLOD_RETURN_IF_ERROR(textCount(&count, "the number of elements"));
    TETLOD_RETURN_IF_ERROR(textCount(&min_tag, "the minimum element tag"));
    TETLOD_RETURN_IF_ERROR(textCount(&max_tag, "the maximum element tag"));
    TETLOD_RETURN_IF_ERROR(textCanHold(blocks, 4, "element blocks"));
    TETLOD_RETURN_IF_ERROR(textCanHold(count, 2, "elements"));
  } else {
    beginBinary();
    TETLOD_RETURN_IF_ERROR(binSize(&blocks, "the number of element blocks"));
    TETLOD_RETURN_IF_ERROR(binSize(&count, "the number of elements"));
    TETLOD_RETURN_IF_ERROR(binSize(&min_tag, "the minimum element tag"));
    TETLOD_RETURN_IF_ERROR(binSize(&max_tag, "the maximum element tag"));
    TETLOD_RETURN_IF_ERROR(binCanHold(blocks, 12 + 8, "element blocks"));
    TETLOD_RETURN_IF_ERROR(binCanHold(count, 16, "elements"));
  }
  uint64_t done = 0;
  for (uint64_t b = 0; b < blocks; ++b) {
    int64_t dim, entity, type;
    uint64_t n_elems;
    if (!bin) {
      TETLOD_RETURN_IF_ERROR(textInt(&dim, "the entity dimension of an element block"));
      TETLOD_RETURN_IF_ERROR(textInt(&entity, "the entity tag of an element block"));
      TETLOD_RETURN_IF_ERROR(textInt(&type, "the element type of an element block"));
      TETLOD_RETURN_IF_ERROR(textCount(&n_elems, "the number of elements in the block"));
    } else {
      int32_t d = 0, e = 0, t = 0;
      TETLOD_RETURN_IF_ERROR(binInt(&d, "the entity dimension of an element block"));
      TETLOD_RETURN_IF_ERROR(binInt(&e, "the entity tag of an element block"));
      TETLOD_RETURN_IF_ERROR(binInt(&t, "the element type of an element block"));
      TETLOD_RETURN_IF_ERROR(binSize(&n_elems, "the number of elements in the block"));
      dim = d;
      entity = e;
      type = t;
    }
    if (n_elems > count - done) {
      std::string msg = "element block of " + num(n_elems) + " elements exceeds the " + num(count) +
                        " announced in the $Elements header";
      return bin ? bin_.error(msg) : text_.error(msg);
    }
    int n = gmshElementNodeCount(type);
    int64_t physical = 0;
    if (isTetType(type) && seen_entities_) {
      // Without $Entities there is no physical tag; finish() then falls back to entity tags.
      auto it = std::lower_bound(volume_physical_.begin(), volume_physical_.end(),
                                 std::make_pair(entity, INT64_MIN));
      if (it != volume_physical_.end() && it->first == entity) physical = it->second;
    }
    if (n == 0) {
      if (bin) {
        return Status(StatusCode::kUnsupported,
                      path_ + ": byte " + num(bin_.offset() - 20) + ": unknown element type " +
                          std::to_string(type) + " (its node count is needed to skip it)");
      }
      // ASCII: one element per line.
      std::string_view rest;
      text_.nextLine(&rest);
      TETLOD_RETURN_IF_ERROR(textCanHold(n_elems, 2, "elements"));
      for (uint64_t e = 0; e < n_elems; ++e) {
        if (!text_.nextLine(&rest)) return text_.endOfFile("an element line");
        if (rest.find_first_not_of(" \t\r") == std::string_view::npos) --e;  // blank line
      }
      done += n_elems;
      continue;
    }
    if (!bin) {
      TETLOD_RETURN_IF_ERROR(textCanHold(n_elems, 1 + uint64_t(n), "elements"));
    } else {
      TETLOD_RETURN_IF_ERROR(binCanHold(n_elems, 8 * (1 + uint64_t(n)), "elements"));
    }
    for (uint64_t e = 0; e < n_elems; ++e) {
      uint64_t tag = 0;
      uint64_t nodes[4] = {0, 0, 0, 0};
      if (!bin) {
        TETLOD_RETURN_IF_ERROR(textCount(&tag, "an element tag"));
        for (int k = 0; k < n; ++k) {
          uint64_t node = 0;
          TETLOD_RETURN_IF_ERROR(textCount(&node, "a node tag of an element"));
          if (k < 4) nodes[k] = node;
        }
      } else {
        TETLOD_RETURN_IF_ERROR(binSize(&tag, "an element tag"));
        for (int k = 0; k < n; ++k) {
          uint64_t node = 0;
          TETLOD_RETURN_IF_ERROR(binSize(&node, "a node tag of an element"));
          if (k < 4) nodes[k] = node;
        }
      }
      if (isTetType(type)) addTet(nodes, tag, physical, entity);
    }
    done += n_elems;
  }
  if (bin) endBinary();
  if (done != count) {
    return text_.error("$Elements announces " + num(count) + " elements but its blocks hold " +
                       num(done));
  }
  return expectEnd("Elements");
}

Status GmshReader::finish(lod::TetMesh* mesh) {
  auto where = [&](size_t t) {
    return binary_ ? path_ + ": byte " + num(tet_where_[t]) : path_ + ":" + num(tet_where_[t]);
  };
  TagIndex index;
  uint64_t dup = 0;
  if (!index.build(node_tags_, &dup)) {
    return Status(StatusCode::kParseError,
                  path_ + ": node tag " + num(dup) + " appears twice in $Nodes");
  }
  const size_t tet_count = tet_elem_tags_.size();
  mesh->positions = std::move(positions_);
  mesh->tets.resize(tet_count * 4);
  for (size_t i = 0; i < tet_count * 4; ++i) {
    uint32_t v = 0;
    if (!index.find(tet_nodes_[i], &v)) {
      return Status(StatusCode::kOutOfRange,
                    where(i / 4) + ": element " + num(tet_elem_tags_[i / 4]) +
                        " references node tag " + num(tet_nodes_[i]) +
                        ", which is not in $Nodes (expected an existing node tag)");
    }
    mesh->tets[i] = v;
  }
  bool any_physical = false;
  bool several_entities = false;
  for (size_t t = 0; t < tet_count; ++t) {
    if (tet_physical_[t] != 0) any_physical = true;
    if (tet_entity_[t] != tet_entity_[0]) several_entities = true;
  }
  const std::vector<int64_t>* source = any_physical       ? &tet_physical_
                                       : several_entities ? &tet_entity_
                                                          : nullptr;
  if (source) {
    mesh->tet_labels.resize(tet_count);
    for (size_t t = 0; t < tet_count; ++t) {
      int64_t v = (*source)[t];
      if (v < INT32_MIN || v > INT32_MAX) {
        return Status(StatusCode::kOutOfRange, where(t) + ": element " + num(tet_elem_tags_[t]) +
                                                   ": tag " + std::to_string(v) +
                                                   " does not fit a 32-bit label");
      }
      mesh->tet_labels[t] = int32_t(v);
    }
  }
  return validateReadMesh(path_, *mesh);
}

// ------------------------------------------------------------------------------- writer

/// Labels as region ids: per tet, the index of its label among the distinct labels (entity
/// tags 1..k); `distinct` lists the labels in order of first appearance.
void regionsOf(const lod::TetMesh& mesh, std::vector<int32_t>* distinct,
               std::vector<int32_t>* entity) {
  distinct->clear();
  entity->assign(mesh.tetCount(), 1);
  if (mesh.tet_labels.empty()) {
    distinct->push_back(0);
    return;
  }
  std::vector<std::pair<int32_t, int32_t>> seen;  // label -> entity, sorted by label
  for (size_t t = 0; t < mesh.tetCount(); ++t) {
    int32_t label = mesh.tet_labels[t];
    auto it = std::lower_bound(seen.begin(), seen.end(), std::make_pair(label, INT32_MIN));
    if (it == seen.end() || it->first != label) {
      distinct->push_back(label);
      it = seen.insert(it, {label, int32_t(distinct->size())});
    }
    (*entity)[t] = it->second;
  }
}

void writeHeader(AtomicFile& file, const char* version, bool binary) {
  file.write("$MeshFormat\n");
  file.write(version);
  file.write(binary ? " 1 8\n" : " 0 8\n");
  if (binary) {
    file.writeLE<int32_t>(1);
    file.write("\n");
  }
  file.write("$EndMeshFormat\n");
}

void writeAsciiCoords(AtomicFile& file, const lod::TetMesh& mesh, size_t v) {
  file.write(" ");
  writeCoords(file, &mesh.positions[3 * v]);
  file.write("\n");
}

Status writeGmsh22(AtomicFile& file, const lod::TetMesh& mesh, bool binary) {
  if (mesh.vertexCount() > size_t(INT32_MAX) - 1 || mesh.tetCount() > size_t(INT32_MAX) - 1) {
    return Status(
        StatusCode::kInvalidArgument,
        file.path() + ": MSH 2.2 stores tags as 32-bit ints; the mesh is too large (use MSH 4.1)");
  }
  std::vector<int32_t> distinct, entity;
  regionsOf(mesh, &distinct, &entity);
  writeHeader(file, "2.2", binary);
  const size_t nv = mesh.vertexCount(), nt = mesh.tetCount();
  file.write("$Nodes\n");
  file.writeInt(int64_t(nv));
  file.write("\n");
  for (size_t v = 0; v < nv; ++v) {
    if (binary) {
      file.writeLE<int32_t>(int32_t(v + 1));
      for (int k = 0; k < 3; ++k) file.writeLE<double>(mesh.positions[3 * v + size_t(k)]);
    } else {
      file.writeInt(int64_t(v + 1));
      writeAsciiCoords(file, mesh, v);
    }
  }
  if (binary) file.write("\n");
  file.write("$EndNodes\n$Elements\n");
  file.writeInt(int64_t(nt));
  file.write("\n");
  if (binary && nt > 0) {
    file.writeLE<int32_t>(4);
    file.writeLE<int32_t>(int32_t(nt));
    file.writeLE<int32_t>(2);
  }
  for (size_t t = 0; t < nt; ++t) {
    int32_t physical = mesh.tet_labels.empty() ? 0 : mesh.tet_labels[t];
    if (binary) {
      file.writeLE<int32_t>(int32_t(t + 1));
      file.writeLE<int32_t>(physical);
      file.writeLE<int32_t>(entity[t]);
      for (int k = 0; k < 4; ++k) file.writeLE<int32_t>(int32_t(mesh.tets[4 * t + size_t(k)] + 1));
    } else {
      file.writeInt(int64_t(t + 1));
      file.write(" 4 2 ");
      file.writeInt(physical);
      file.write(" ");
      file.writeInt(entity[t]);
      for (int k = 0; k < 4; ++k) {
        file.write(" ");
        file.writeInt(int64_t(mesh.tets[4 * t + size_t(k)]) + 1);
      }
      file.write("\n");
    }
  }
  if (binary) file.write("\n");
  file.write("$EndElements\n");
  return Status::ok();
}

Status writeGmsh41(AtomicFile& file, const lod::TetMesh& mesh, bool binary) {
  std::vector<int32_t> distinct, entity;
  regionsOf(mesh, &distinct, &entity);
  const size_t nv = mesh.vertexCount(), nt = mesh.tetCount();
  auto size_t_value = [&](uint64_t v, const char* sep) {
    if (binary) {
      file.writeLE<uint64_t>(v);
    } else {
      file.writeInt(int64_t(v));
      file.write(sep);
    }
  };
  auto int_value = [&](int64_t v, const char* sep) {
    if (binary) {
      file.writeLE<int32_t>(int32_t(v));
    } else {
      file.writeInt(v);
      file.write(sep);
    }
  };
  double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  for (size_t v = 0; v < nv; ++v) {
    for (int k = 0; k < 3; ++k) {
      double c = mesh.positions[3 * v + size_t(k)];
      lo[k] = v == 0 ? c : std::min(lo[k], c);
      hi[k] = v == 0 ? c : std::max(hi[k], c);
    }
  }
  writeHeader(file, "4.1", binary);

  // One volume entity per distinct label (tag 1..k) so that each can carry its physical tag.
  file.write("$Entities\n");
  size_t_value(0, " ");
  size_t_value(0, " ");
  size_t_value(0, " ");
  size_t_value(distinct.size(), "\n");
  for (size_t e = 0; e < distinct.size(); ++e) {
    int_value(int64_t(e + 1), " ");
    for (int k = 0; k < 6; ++k) {
      double c = k < 3 ? lo[k] : hi[k - 3];
      if (binary) {
        file.writeLE<double>(c);
      } else {
        file.writeDouble(c);
        file.write(" ");
      }
    }
    bool has_physical = !mesh.tet_labels.empty() && distinct[e] != 0;
    size_t_value(has_physical ? 1 : 0, " ");
    if (has_physical) int_value(distinct[e], " ");
    size_t_value(0, "\n");  // no bounding surfaces
  }
  if (binary) file.write("\n");
  file.write("$EndEntities\n");

  // All nodes in one block on volume entity 1.
  file.write("$Nodes\n");
  size_t_value(nv > 0 ? 1 : 0, " ");
  size_t_value(nv, " ");
  size_t_value(nv > 0 ? 1 : 0, " ");
  size_t_value(nv, "\n");
  if (nv > 0) {
    int_value(3, " ");
    int_value(1, " ");
    int_value(0, " ");
    size_t_value(nv, "\n");
    for (size_t v = 0; v < nv; ++v) size_t_value(v + 1, "\n");
    for (size_t v = 0; v < nv; ++v) {
      if (binary) {
        for (int k = 0; k < 3; ++k) file.writeLE<double>(mesh.positions[3 * v + size_t(k)]);
      } else {
        writeCoords(file, &mesh.positions[3 * v]);
        file.write("\n");
      }
    }
  }
  if (binary) file.write("\n");
  file.write("$EndNodes\n");

  // Elements: one block per run of tets on the same entity, keeping the tet order.
  size_t runs = 0;
  for (size_t t = 0; t < nt; ++t) {
    if (t == 0 || entity[t] != entity[t - 1]) ++runs;
  }
  file.write("$Elements\n");
  size_t_value(runs, " ");
  size_t_value(nt, " ");
  size_t_value(nt > 0 ? 1 : 0, " ");
  size_t_value(nt, "\n");
  for (size_t t = 0; t < nt;) {
    size_t end = t;
    while (end < nt && entity[end] == entity[t]) ++end;
    int_value(3, " ");
    int_value(entity[t], " ");
    int_value(4, " ");
    size_t_value(end - t, "\n");
    for (; t < end; ++t) {
      size_t_value(t + 1, " ");
      for (int k = 0; k < 4; ++k)
        size_t_value(uint64_t(mesh.tets[4 * t + size_t(k)]) + 1, k < 3 ? " " : "\n");
    }
  }
  if (binary) file.write("\n");
  file.write("$EndElements\n");
  return Status::ok();
}

}  // namespace

StatusOr<lod::TetMesh> readGmsh(const std::string& path, const std::vector<uint8_t>& bytes) {
  GmshReader reader(path, bytes);
  return reader.run();
}

Status writeGmsh(AtomicFile& file, const lod::TetMesh& mesh, TetMeshFormat format) {
  switch (format) {
    case TetMeshFormat::kGmsh22Ascii:
      return writeGmsh22(file, mesh, false);
    case TetMeshFormat::kGmsh22Binary:
      return writeGmsh22(file, mesh, true);
    case TetMeshFormat::kGmsh41Ascii:
      return writeGmsh41(file, mesh, false);
    case TetMeshFormat::kGmsh41Binary:
      return writeGmsh41(file, mesh, true);
    default:
      return Status(
          StatusCode::kInvalidArgument,
          file.path() + ": writeGmsh called with the non-Gmsh format " + tetMeshFormatName(format));
  }
}

}  // namespace tetlod::io::detail
