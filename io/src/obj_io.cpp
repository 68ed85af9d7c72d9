// Wavefront OBJ surfaces: 'v x y z [w]' and 'f' lines whose vertex references are v, v/vt,
// v/vt/vn or v//vn, 1-based or negative (relative to the vertices defined so far). Polygons are
// split into triangle fans; every other statement (vt, vn, g, o, s, usemtl, l, ...) is ignored.
#include <cmath>
#include <limits>

#include "surface_formats.h"

namespace tetlod::io::detail {

namespace {

struct ForwardRef {
  int64_t index;  // 0-based
  size_t line;
};

/// Parses one face vertex reference; returns the 0-based vertex index through `index`.
Status parseFaceRef(std::string_view token, size_t vertex_count, const std::string& where,
                    int64_t* index) {
  std::string_view parts[3];
  size_t n = 0;
  size_t start = 0;
  while (true) {
    size_t slash = token.find('/', start);
    if (n == 3) {
      return Status(StatusCode::kParseError,
                    where + ": face vertex " + quoted(token) + " has more than 3 '/' parts, "
                            "expected v, v/vt, v/vt/vn or v//vn");
    }
    parts[n++] = token.substr(start, slash == std::string_view::npos ? slash : slash - start);
    if (slash == std::string_view::npos) break;
    start = slash + 1;
  }
  int64_t v = 0;
  if (!parseInt(parts[0], &v)) {
    return Status(StatusCode::kParseError, where + ": face vertex " + quoted(token) +
                                               " does not start with a vertex index");
  }
  for (size_t i = 1; i < n; ++i) {
    int64_t other;
    bool may_be_empty = i == 1 && n == 3;  // v//vn
    if (!(parts[i].empty() && may_be_empty) && !parseInt(parts[i], &other)) {
      return Status(StatusCode::kParseError,
                    where + ": face vertex " + quoted(token) +
                        " has a malformed texture or normal index, expected v, v/vt, "
                        "v/vt/vn or v//vn");
    }
  }
  if (v == 0) {
    return Status(StatusCode::kOutOfRange,
                  where + ": vertex index 0 in " + quoted(token) + ", OBJ indices start at 1");
  }
  if (v < 0) {
    if (-v > int64_t(vertex_count)) {
      return Status(StatusCode::kOutOfRange,
                    where + ": relative vertex index " + std::to_string(v) +
                        " reaches before the first vertex (" + std::to_string(vertex_count) +
                        " vertices defined so far)");
    }
    *index = int64_t(vertex_count) + v;
  } else {
    if (v > int64_t(std::numeric_limits<uint32_t>::max())) {
      return Status(StatusCode::kOutOfRange,
                    where + ": vertex index " + std::to_string(v) + " exceeds 2^32 - 1");
    }
    *index = v - 1;
  }
  return Status::ok();
}

}  // namespace

StatusOr<lod::TriangleMesh> readObj(const std::string& path, const uint8_t* data, size_t size) {
  std::string_view text(reinterpret_cast<const char*>(data), size);
  LineReader lines(text);
  lod::TriangleMesh mesh;
  std::vector<std::string_view> tokens;
  std::vector<uint32_t> polygon;
  std::vector<ForwardRef> forward;
  std::string_view line;
  while (lines.next(&line)) {
    splitTokens(line, &tokens, '#');
    if (tokens.empty()) continue;
    const std::string where = path + ":" + std::to_string(lines.line());
    if (tokens[0] == "v") {
      if (tokens.size() < 4) {
        return Status(StatusCode::kParseError,
                      where + ": vertex has " + std::to_string(tokens.size() - 1) +
                          " coordinates, expected 'v x y z'");
      }
      if (mesh.vertexCount() >= std::numeric_limits<uint32_t>::max()) {
        return Status(StatusCode::kOutOfRange, where + ": more than 2^32 - 1 vertices");
      }
      const size_t vertex = mesh.vertexCount() + 1;  // 1-based, as OBJ counts
      for (int c = 0; c < 3; ++c) {
        float f;
        TETLOD_RETURN_IF_ERROR(parseCoordinate(tokens[size_t(c) + 1], where, vertex, &f));
        mesh.positions.push_back(f);
      }
    } else if (tokens[0] == "f") {
      if (tokens.size() < 4) {
        return Status(StatusCode::kParseError,
                      where + ": face has " + std::to_string(tokens.size() - 1) +
                          " vertices, expected at least 3");
      }
      polygon.clear();
      for (size_t i = 1; i < tokens.size(); ++i) {
        int64_t index;
        TETLOD_RETURN_IF_ERROR(parseFaceRef(tokens[i], mesh.vertexCount(), where, &index));
        if (index >= int64_t(mesh.vertexCount())) forward.push_back({index, lines.line()});
        polygon.push_back(uint32_t(index));
      }
      appendFan(polygon, &mesh.triangles);
    }
  }
  // References to vertices defined further down the file are allowed by many writers.
  for (const ForwardRef& ref : forward) {
    if (ref.index >= int64_t(mesh.vertexCount())) {
      return Status(StatusCode::kOutOfRange,
                    path + ":" + std::to_string(ref.line) + ": vertex index " +
                        std::to_string(ref.index + 1) + " is out of range, the file has " +
                        std::to_string(mesh.vertexCount()) + " vertices");
    }
  }
  if (mesh.triangles.empty()) {
    return Status(StatusCode::kParseError,
                  path + ":" + std::to_string(lines.line()) + ": no faces, expected 'f' lines");
  }
  return mesh;
}

void writeObj(AtomicFile& file, const lod::TriangleMesh& mesh) {
  file.write("# tetlod surface: " + std::to_string(mesh.vertexCount()) + " vertices, " +
             std::to_string(mesh.triangleCount()) + " triangles\n");
  for (size_t v = 0; v < mesh.vertexCount(); ++v) {
    file.write("v ");
    writeCoords(file, &mesh.positions[3 * v]);
    file.write("\n");
  }
  for (size_t t = 0; t < mesh.triangleCount(); ++t) {
    file.write("f ");
    file.writeInt(int64_t(mesh.triangles[3 * t]) + 1);
    file.write(" ");
    file.writeInt(int64_t(mesh.triangles[3 * t + 1]) + 1);
    file.write(" ");
    file.writeInt(int64_t(mesh.triangles[3 * t + 2]) + 1);
    file.write("\n");
  }
}

}  // namespace tetlod::io::detail
