// TetGen .node / .ele reader and writer, after the TetGen 1.5 user manual (section 5.2, file
// formats): a .node file starts with "<#points> <dimension 3> <#attributes> <boundary markers
// 0|1>" followed by "<index> <x> <y> <z> [attributes] [marker]"; an .ele file starts with
// "<#tets> <nodes per tet 4|10> <#attributes>" followed by "<index> <n1> ... [attributes]".
// Numbering starts at 0 or 1, as the first node index says; '#' starts a comment.
//
// The first region attribute of a tet becomes its label; 10-node tets keep their four corners.
// The writer uses TetGen's default 1-based numbering.
#include <charconv>
#include <cmath>
#include <limits>

#include "tet_mesh_formats.h"

namespace tetlod::io::detail {
namespace {

StatusOr<std::vector<uint8_t>> readTextFile(const std::string& path, const char* what) {
  auto bytes = readFileBytes(path);
  if (!bytes) return bytes.status();
  std::string_view text(reinterpret_cast<const char*>(bytes->data()), bytes->size());
  if (text.find('\0') != std::string_view::npos) {
    return Status(StatusCode::kParseError,
                  path + ": byte " + std::to_string(text.find('\0')) +
                      ": NUL byte in a text file, expected a TetGen " + what + " file");
  }
  return bytes;
}

/// Reads `count` header integers; "unexpected end" messages say which field was expected.
Status readHeader(TextCursor& cur, const char* const* fields, int required, int total,
                  int64_t* values) {
  std::string_view line;
  std::string_view first;
  if (!cur.peek(&first)) {
    return Status(StatusCode::kTruncated,
                  cur.path() + ":" + std::to_string(cur.line()) + ": " +
                      (cur.text().empty() ? "empty file" : "no header line") + ", expected " +
                      fields[0]);
  }
  // The header is one line: read its tokens, later fields being optional.
  cur.atEnd();  // move to the first token
  size_t header_line = cur.line();
  if (!cur.nextLine(&line)) return cur.endOfFile(fields[0]);
  size_t hash = line.find('#');
  if (hash != std::string_view::npos) line = line.substr(0, hash);
  TextCursor fields_cur(line, cur.path());
  for (int i = 0; i < total; ++i) {
    std::string_view tok;
    if (!fields_cur.next(&tok)) {
      if (i < required) {
        return Status(StatusCode::kParseError,
                      cur.path() + ":" + std::to_string(header_line) +
                          ": header line ends early, expected " + fields[i]);
      }
      values[i] = -1;
      continue;
    }
    if (!parseInt(tok, &values[i]) || values[i] < 0) {
      return Status(StatusCode::kParseError, cur.path() + ":" + std::to_string(header_line) +
                                                 ": expected " + fields[i] +
                                                 " (a non-negative integer), found " + shown(tok));
    }
  }
  return Status::ok();
}

Status checkCount(const TextCursor& cur, int64_t count, int64_t tokens, const char* what) {
  uint64_t remaining = cur.text().size() - cur.offset();
  if (uint64_t(count) > (remaining + 1) / (2 * uint64_t(tokens))) {
    return Status(StatusCode::kTruncated,
                  cur.path() + ":" + std::to_string(cur.line()) + ": header announces " +
                      std::to_string(count) + " " + what + " of " + std::to_string(tokens) +
                      " numbers each, but only " + std::to_string(remaining) + " bytes remain");
  }
  return Status::ok();
}

Status readIndex(TextCursor& cur, int64_t expected, const char* what, int64_t i) {
  int64_t index = 0;
  std::string label = "the index of " + std::string(what) + " " + std::to_string(i);
  TETLOD_RETURN_IF_ERROR(cur.nextInt(&index, label.c_str()));
  if (index != expected) {
    return cur.error(std::string(what) + " index " + std::to_string(index) + ", expected " +
                     std::to_string(expected) + " (indices must be consecutive)");
  }
  return Status::ok();
}

}  // namespace

StatusOr<lod::TetMesh> readTetgen(const std::string& node_path, const std::string& ele_path) {
  auto node_bytes = readTextFile(node_path, ".node");
  if (!node_bytes) return node_bytes.status();
  auto ele_bytes = readTextFile(ele_path, ".ele");
  if (!ele_bytes) return ele_bytes.status();
  lod::TetMesh mesh;

  // ---- .node
  TextCursor node(std::string_view(reinterpret_cast<const char*>(node_bytes->data()),
                                   node_bytes->size()),
                  node_path);
  node.setCommentChar('#');
  static const char* const kNodeFields[] = {"the number of points", "the dimension (3)",
                                            "the number of attributes",
                                            "the boundary marker flag (0 or 1)"};
  int64_t nh[4];
  TETLOD_RETURN_IF_ERROR(readHeader(node, kNodeFields, 1, 4, nh));
  const int64_t num_points = nh[0];
  if (nh[1] == -1) nh[1] = 3;
  if (nh[2] == -1) nh[2] = 0;
  if (nh[3] == -1) nh[3] = 0;
  if (nh[1] != 3) {
    return Status(StatusCode::kUnsupported, node_path + ":" + std::to_string(node.line() - 1) +
                                                ": dimension " + std::to_string(nh[1]) +
                                                " is not supported, expected 3");
  }
  if (nh[3] > 1) {
    return Status(StatusCode::kParseError, node_path + ":" + std::to_string(node.line() - 1) +
                                               ": boundary marker flag " + std::to_string(nh[3]) +
                                               ", expected 0 or 1");
  }
  if (nh[2] > 1000000) {
    return Status(StatusCode::kOutOfRange, node_path + ":" + std::to_string(node.line() - 1) +
                                               ": " + std::to_string(nh[2]) +
                                               " attributes per point, expected at most 1000000");
  }
  const int64_t node_attrs = nh[2];
  const int64_t node_tokens = 4 + node_attrs + nh[3];
  TETLOD_RETURN_IF_ERROR(checkCount(node, num_points, node_tokens, "points"));
  if (num_points > int64_t(std::numeric_limits<uint32_t>::max())) {
    return Status(StatusCode::kOutOfRange, node_path + ": " + std::to_string(num_points) +
                                               " points, more than tetlod supports");
  }
  int64_t base = 1;
  if (num_points > 0) {
    std::string_view tok;
    if (!node.peek(&tok)) return node.endOfFile("the index of point 0");
    int64_t first = 0;
    if (!parseInt(tok, &first) || (first != 0 && first != 1)) {
      return node.error("expected the first point index 0 or 1, found " + shown(tok));
    }
    base = first;
  }
  mesh.positions.resize(size_t(num_points) * 3);
  std::string_view tok;
  for (int64_t i = 0; i < num_points; ++i) {
    TETLOD_RETURN_IF_ERROR(readIndex(node, base + i, "point", base + i));
    for (int k = 0; k < 3; ++k) {
      if (!node.next(&tok)) {
        return node.endOfFile("coordinate " + std::to_string(k + 1) + " of point " +
                              std::to_string(base + i));
      }
      if (!parseFloat32(tok, &mesh.positions[size_t(3 * i + k)])) {
        return node.error("expected coordinate " + std::to_string(k + 1) + " of point " +
                          std::to_string(base + i) + ", found " + shown(tok));
      }
    }
    for (int64_t k = 0; k < node_attrs + nh[3]; ++k) {
      double v;
      if (!node.next(&tok)) {
        return node.endOfFile(std::string(k < node_attrs ? "an attribute" : "the boundary marker") +
                              " of point " + std::to_string(base + i));
      }
      if (!parseDouble(tok, &v)) {
        return node.error("expected " +
                          std::string(k < node_attrs ? "an attribute" : "the boundary marker") +
                          " of point " + std::to_string(base + i) + ", found " + shown(tok));
      }
    }
  }
  if (!node.atEnd()) {
    node.peek(&tok);
    return node.error("unexpected " + shown(tok) + " after the " + std::to_string(num_points) +
                      " points the header announces");
  }

  // ---- .ele
  TextCursor ele(std::string_view(reinterpret_cast<const char*>(ele_bytes->data()),
                                  ele_bytes->size()),
                 ele_path);
  ele.setCommentChar('#');
  static const char* const kEleFields[] = {"the number of tetrahedra",
                                           "the nodes per tetrahedron (4 or 10)",
                                           "the number of attributes"};
  int64_t eh[3];
  TETLOD_RETURN_IF_ERROR(readHeader(ele, kEleFields, 1, 3, eh));
  const int64_t num_tets = eh[0];
  const int64_t nodes = eh[1] == -1 ? 4 : eh[1];
  const int64_t attrs = eh[2] == -1 ? 0 : eh[2];
  if (nodes != 4 && nodes != 10) {
    return Status(StatusCode::kUnsupported, ele_path + ":" + std::to_string(ele.line() - 1) +
                                                ": " + std::to_string(nodes) +
                                                " nodes per tetrahedron is not supported, "
                                                "expected 4 or 10");
  }
  if (attrs > 1000000) return Status(StatusCode::kOutOfRange, ele_path + ": too many attributes");
  TETLOD_RETURN_IF_ERROR(checkCount(ele, num_tets, 1 + nodes + attrs, "tetrahedra"));
  int64_t ele_base = base;
  if (num_tets > 0) {
    if (!ele.peek(&tok)) return ele.endOfFile("the index of tetrahedron " + std::to_string(base));
    int64_t first = 0;
    if (!parseInt(tok, &first) || (first != 0 && first != 1)) {
      return ele.error("expected the first tetrahedron index 0 or 1, found " + shown(tok));
    }
    ele_base = first;
  }
  mesh.tets.resize(size_t(num_tets) * 4);
  if (attrs > 0) mesh.tet_labels.resize(size_t(num_tets));
  for (int64_t t = 0; t < num_tets; ++t) {
    TETLOD_RETURN_IF_ERROR(readIndex(ele, ele_base + t, "tetrahedron", ele_base + t));
    for (int64_t k = 0; k < nodes; ++k) {
      int64_t v = 0;
      std::string what = "node " + std::to_string(k + 1) + " of tetrahedron " + std::to_string(ele_base + t);
      TETLOD_RETURN_IF_ERROR(ele.nextInt(&v, what.c_str()));
      if (v < base || v >= base + num_points) {
        return Status(StatusCode::kOutOfRange,
                      ele_path + ":" + std::to_string(ele.line()) + ": " + what + " is " +
                          std::to_string(v) + ", expected " + std::to_string(base) + " to " +
                          std::to_string(base + num_points - 1) + " (the points of " + node_path + ")");
      }
      if (k < 4) mesh.tets[size_t(4 * t + k)] = uint32_t(v - base);
    }
    for (int64_t k = 0; k < attrs; ++k) {
      if (!ele.next(&tok)) {
        return ele.endOfFile("attribute " + std::to_string(k + 1) + " of tetrahedron " +
                             std::to_string(ele_base + t));
      }
      double a = 0;
      if (!parseDouble(tok, &a)) {
        return ele.error("expected attribute " + std::to_string(k + 1) + " of tetrahedron " +
                         std::to_string(ele_base + t) + ", found " + shown(tok));
      }
      if (k == 0) {
        if (!(a == std::floor(a)) || a < double(std::numeric_limits<int32_t>::min()) ||
            a > double(std::numeric_limits<int32_t>::max())) {
          return Status(StatusCode::kUnsupported,
                        ele_path + ":" + std::to_string(ele.line()) + ": region attribute " +
                            shown(tok) + " of tetrahedron " + std::to_string(ele_base + t) +
                            " is not a 32-bit integer, expected an integer region label");
        }
        mesh.tet_labels[size_t(t)] = int32_t(a);
      }
    }
  }
  if (!ele.atEnd()) {
    ele.peek(&tok);
    return ele.error("unexpected " + shown(tok) + " after the " + std::to_string(num_tets) +
                     " tetrahedra the header announces");
  }
  TETLOD_RETURN_IF_ERROR(validateReadMesh(ele_path, mesh));
  return mesh;
}

Status writeTetgen(const std::string& node_path, const std::string& ele_path,
                   const lod::TetMesh& mesh) {
  if (!mesh.tet_labels.empty() && mesh.tet_labels.size() != mesh.tetCount()) {
    return Status(StatusCode::kInvalidArgument,
                  ele_path + ": mesh has " + std::to_string(mesh.tet_labels.size()) +
                      " tet labels for " + std::to_string(mesh.tetCount()) + " tets");
  }
  AtomicFile node;
  TETLOD_RETURN_IF_ERROR(node.open(node_path));
  node.writeInt(int64_t(mesh.vertexCount()));
  node.write("  3  0  0\n");
  for (size_t v = 0; v < mesh.vertexCount(); ++v) {
    node.writeInt(int64_t(v) + 1);
    for (int k = 0; k < 3; ++k) {
      node.write("  ");
      node.writeFloat(mesh.positions[3 * v + size_t(k)]);
    }
    node.write("\n");
  }
  node.write("# Generated by tetlod\n");

  AtomicFile ele;
  TETLOD_RETURN_IF_ERROR(ele.open(ele_path));
  const bool labels = !mesh.tet_labels.empty();
  ele.writeInt(int64_t(mesh.tetCount()));
  ele.write(labels ? "  4  1\n" : "  4  0\n");
  for (size_t t = 0; t < mesh.tetCount(); ++t) {
    ele.writeInt(int64_t(t) + 1);
    for (int k = 0; k < 4; ++k) {
      ele.write("  ");
      ele.writeInt(int64_t(mesh.tets[4 * t + size_t(k)]) + 1);
    }
    if (labels) {
      ele.write("  ");
      ele.writeInt(mesh.tet_labels[t]);
    }
    ele.write("\n");
  }
  ele.write("# Generated by tetlod\n");
  TETLOD_RETURN_IF_ERROR(node.commit());
  return ele.commit();
}

}  // namespace tetlod::io::detail
