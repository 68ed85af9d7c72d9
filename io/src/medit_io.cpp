// MEDIT .mesh (ASCII) reader and writer, after the INRIA "MEDIT: an interactive mesh
// visualization software" format notes (libMeshb keywords): MeshVersionFormatted v, Dimension 3,
// then sections "Keyword n" followed by n entries of fixed size, ended by End.
//
// Kept: Vertices (x y z ref) and Tetrahedra (a b c d ref, 1-based); TetrahedraP2 keep their four
// corners. Every other section of a known entry size (Triangles, Edges, Corners, Ridges,
// Required*, Normals, ...) is skipped by its count. Tet references become tet_labels unless they
// are all zero. The binary variant (.meshb) is recognised and rejected with a clear message.
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <limits>

#include "tet_mesh_formats.h"

namespace tetlod::io::detail {
namespace {

/// Numbers of tokens per entry of the sections a reader can skip or keep.
struct MeditSection {
  const char* name;
  int tokens;
};

constexpr MeditSection kSections[] = {
    {"Vertices", 4},           {"Edges", 3},
    {"Triangles", 4},          {"Quadrilaterals", 5},
    {"Tetrahedra", 5},         {"Prisms", 7},
    {"Pentahedra", 7},         {"Hexahedra", 9},
    {"Pyramids", 6},           {"Corners", 1},
    {"Ridges", 1},             {"RequiredVertices", 1},
    {"RequiredEdges", 1},      {"RequiredTriangles", 1},
    {"RequiredQuadrilaterals", 1}, {"RequiredTetrahedra", 1},
    {"RequiredHexahedra", 1},  {"Normals", 3},
    {"Tangents", 3},           {"NormalAtVertices", 2},
    {"NormalAtTriangleVertices", 3}, {"NormalAtQuadrilateralVertices", 3},
    {"TangentAtVertices", 2},  {"TangentAtEdges", 3},
    {"EdgesP2", 4},            {"TrianglesP2", 7},
    {"TetrahedraP2", 11},      {"QuadrilateralsQ2", 10},
    {"HexahedraQ2", 28},       {"Crack", 2},
};

/// True when the bytes look like a binary .meshb file: its first word is the int32 code 1
/// (either byte order), or it holds NUL bytes where text is expected.
bool looksBinary(const std::vector<uint8_t>& bytes) {
  if (bytes.size() >= 4) {
    uint32_t code;
    std::memcpy(&code, bytes.data(), 4);
    if (code == 1 || code == 0x01000000u) return true;
  }
  size_t n = std::min<size_t>(bytes.size(), 256);
  return std::find(bytes.begin(), bytes.begin() + std::ptrdiff_t(n), uint8_t(0)) !=
         bytes.begin() + std::ptrdiff_t(n);
}

class MeditReader {
 public:
  MeditReader(const std::string& path, const std::vector<uint8_t>& bytes)
      : bytes_(bytes),
        cur_(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()), path) {
    cur_.setCommentChar('#');
  }

  StatusOr<lod::TetMesh> read() {
    const std::string& path = cur_.path();
    if (looksBinary(bytes_)) {
      return Status(StatusCode::kUnsupported,
                    path + ": byte 0: binary MEDIT (.meshb) files are not supported, expected the "
                           "ASCII .mesh format starting with MeshVersionFormatted");
    }
    if (cur_.atEnd()) {
      return Status(StatusCode::kTruncated,
                    path + ": empty file, expected 'MeshVersionFormatted' starting a MEDIT mesh");
    }
    std::string_view tok;
    cur_.next(&tok);
    if (!equalsNoCase(tok, "MeshVersionFormatted")) {
      return cur_.error("expected 'MeshVersionFormatted' starting a MEDIT mesh, found " + shown(tok));
    }
    int64_t version = 0;
    TETLOD_RETURN_IF_ERROR(cur_.nextInt(&version, "the MeshVersionFormatted number"));
    if (version < 1 || version > 4) {
      return Status(StatusCode::kUnsupported,
                    path + ":" + std::to_string(cur_.line()) + ": MeshVersionFormatted " +
                        std::to_string(version) + " is not supported, expected 1 to 4");
    }
    lod::TetMesh mesh;
    bool seen_dimension = false, seen_vertices = false, seen_end = false;
    int64_t vertex_count = 0;
    std::vector<size_t> tet_lines;  // line of each tet, for index messages
    while (true) {
      if (!cur_.next(&tok)) break;
      if (equalsNoCase(tok, "End")) {
        seen_end = true;
        break;
      }
      if (equalsNoCase(tok, "Dimension")) {
        int64_t dim = 0;
        TETLOD_RETURN_IF_ERROR(cur_.nextInt(&dim, "the Dimension value"));
        if (dim != 3) {
          return Status(StatusCode::kUnsupported,
                        path + ":" + std::to_string(cur_.line()) + ": Dimension " +
                            std::to_string(dim) + " is not supported, expected 3");
        }
        seen_dimension = true;
        continue;
      }
      const MeditSection* section = nullptr;
      for (const MeditSection& s : kSections) {
        if (equalsNoCase(tok, s.name)) section = &s;
      }
      if (!section) {
        return cur_.error("unknown MEDIT keyword " + shown(tok) +
                          ", expected a section such as Vertices, Tetrahedra, Triangles or End");
      }
      if (!seen_dimension) {
        return cur_.error("section " + std::string(section->name) + " before 'Dimension 3'");
      }
      int64_t count = 0;
      std::string what = "the entry count of " + std::string(section->name);
      TETLOD_RETURN_IF_ERROR(cur_.nextInt(&count, what.c_str()));
      if (count < 0) {
        return cur_.error(std::string(section->name) + " count " + std::to_string(count) +
                          " is negative");
      }
      // Each token takes at least one character and one separator.
      uint64_t remaining = cur_.text().size() - cur_.offset();
      if (uint64_t(count) > (remaining + 1) / (2 * uint64_t(section->tokens))) {
        return Status(StatusCode::kTruncated,
                      path + ":" + std::to_string(cur_.line()) + ": " + section->name +
                          " announces " + std::to_string(count) + " entries of " +
                          std::to_string(section->tokens) + " numbers but only " +
                          std::to_string(remaining) + " bytes remain");
      }
      std::string name = section->name;
      if (name == "Vertices") {
        if (seen_vertices) return cur_.error("a second Vertices section");
        seen_vertices = true;
        if (uint64_t(count) > uint64_t(std::numeric_limits<uint32_t>::max())) {
          return Status(StatusCode::kOutOfRange, path + ":" + std::to_string(cur_.line()) +
                                                     ": more vertices than tetlod supports");
        }
        vertex_count = count;
        TETLOD_RETURN_IF_ERROR(readVertices(count, &mesh));
      } else if (name == "Tetrahedra" || name == "TetrahedraP2") {
        TETLOD_RETURN_IF_ERROR(readTets(count, name == "Tetrahedra" ? 4 : 10, &mesh, &tet_lines));
      } else {
        TETLOD_RETURN_IF_ERROR(skip(*section, count));
      }
    }
    if (!seen_end) return cur_.endOfFile("'End' closing the MEDIT mesh");
    if (!seen_dimension) return cur_.error("no 'Dimension 3' in the file");
    for (size_t t = 0; t < mesh.tetCount(); ++t) {
      for (int k = 0; k < 4; ++k) {
        uint32_t v = mesh.tets[4 * t + size_t(k)];
        if (int64_t(v) >= vertex_count) {
          return Status(StatusCode::kOutOfRange,
                        path + ":" + std::to_string(tet_lines[t]) + ": tetrahedron " +
                            std::to_string(t + 1) + " uses vertex " + std::to_string(v + 1) +
                            ", expected 1 to " + std::to_string(vertex_count));
        }
      }
    }
    if (std::all_of(mesh.tet_labels.begin(), mesh.tet_labels.end(),
                    [](int32_t l) { return l == 0; })) {
      mesh.tet_labels.clear();
    }
    TETLOD_RETURN_IF_ERROR(validateReadMesh(path, mesh));
    return mesh;
  }

 private:
  Status readVertices(int64_t count, lod::TetMesh* mesh) {
    mesh->positions.resize(size_t(count) * 3);
    std::string_view tok;
    for (int64_t i = 0; i < count; ++i) {
      for (int k = 0; k < 3; ++k) {
        if (!cur_.next(&tok)) {
          return cur_.endOfFile("coordinate " + std::to_string(k + 1) + " of vertex " +
                                std::to_string(i + 1) + " of " + std::to_string(count));
        }
        if (!parseFloat32(tok, &mesh->positions[size_t(3 * i + k)])) {
          return cur_.error("expected coordinate " + std::to_string(k + 1) + " of vertex " +
                            std::to_string(i + 1) + ", found " + shown(tok));
        }
      }
      int64_t ref = 0;
      std::string what = "the reference of vertex " + std::to_string(i + 1);
      TETLOD_RETURN_IF_ERROR(cur_.nextInt(&ref, what.c_str()));
    }
    return Status::ok();
  }

  Status readTets(int64_t count, int nodes, lod::TetMesh* mesh, std::vector<size_t>* lines) {
    mesh->tets.reserve(mesh->tets.size() + size_t(count) * 4);
    mesh->tet_labels.reserve(mesh->tet_labels.size() + size_t(count));
    for (int64_t i = 0; i < count; ++i) {
      for (int k = 0; k < nodes; ++k) {
        int64_t v = 0;
        std::string what = "node " + std::to_string(k + 1) + " of tetrahedron " + std::to_string(i + 1);
        TETLOD_RETURN_IF_ERROR(cur_.nextInt(&v, what.c_str()));
        if (k == 0) lines->push_back(cur_.line());
        if (v < 1 || v > int64_t(std::numeric_limits<uint32_t>::max())) {
          return Status(StatusCode::kOutOfRange,
                        cur_.path() + ":" + std::to_string(cur_.line()) + ": node " +
                            std::to_string(k + 1) + " of tetrahedron " + std::to_string(i + 1) +
                            " is " + std::to_string(v) + ", expected a 1-based vertex number");
        }
        if (k < 4) mesh->tets.push_back(uint32_t(v - 1));
      }
      int64_t ref = 0;
      std::string what = "the reference of tetrahedron " + std::to_string(i + 1);
      TETLOD_RETURN_IF_ERROR(cur_.nextInt(&ref, what.c_str()));
      if (ref < std::numeric_limits<int32_t>::min() || ref > std::numeric_limits<int32_t>::max()) {
        return Status(StatusCode::kOutOfRange, cur_.path() + ":" + std::to_string(cur_.line()) +
                                                   ": reference " + std::to_string(ref) +
                                                   " of tetrahedron " + std::to_string(i + 1) +
                                                   " does not fit 32 bits");
      }
      mesh->tet_labels.push_back(int32_t(ref));
    }
    return Status::ok();
  }

  Status skip(const MeditSection& section, int64_t count) {
    std::string_view tok;
    for (int64_t i = 0; i < count; ++i) {
      for (int k = 0; k < section.tokens; ++k) {
        if (!cur_.next(&tok)) {
          return cur_.endOfFile("entry " + std::to_string(i + 1) + " of " + std::to_string(count) +
                                " in section " + section.name);
        }
        double v;
        if (!parseDouble(tok, &v)) {
          return cur_.error("expected a number in entry " + std::to_string(i + 1) + " of " +
                            section.name + ", found " + shown(tok));
        }
      }
    }
    return Status::ok();
  }

  const std::vector<uint8_t>& bytes_;
  TextCursor cur_;
};

}  // namespace

StatusOr<lod::TetMesh> readMedit(const std::string& path, const std::vector<uint8_t>& bytes) {
  return MeditReader(path, bytes).read();
}

Status writeMedit(AtomicFile& file, const lod::TetMesh& mesh) {
  if (!mesh.tet_labels.empty() && mesh.tet_labels.size() != mesh.tetCount()) {
    return Status(StatusCode::kInvalidArgument,
                  file.path() + ": mesh has " + std::to_string(mesh.tet_labels.size()) +
                      " tet labels for " + std::to_string(mesh.tetCount()) + " tets");
  }
  file.write("MeshVersionFormatted 2\n\nDimension 3\n\nVertices\n");
  file.writeInt(int64_t(mesh.vertexCount()));
  file.write("\n");
  for (size_t v = 0; v < mesh.vertexCount(); ++v) {
    for (int k = 0; k < 3; ++k) {
      file.writeFloat(mesh.positions[3 * v + size_t(k)]);
      file.write(" ");
    }
    file.write("0\n");
  }
  file.write("\nTetrahedra\n");
  file.writeInt(int64_t(mesh.tetCount()));
  file.write("\n");
  for (size_t t = 0; t < mesh.tetCount(); ++t) {
    for (int k = 0; k < 4; ++k) {
      file.writeInt(int64_t(mesh.tets[4 * t + size_t(k)]) + 1);
      file.write(" ");
    }
    file.writeInt(mesh.tet_labels.empty() ? 0 : mesh.tet_labels[t]);
    file.write("\n");
  }
  file.write("\nEnd\n");
  return Status::ok();
}

}  // namespace tetlod::io::detail
