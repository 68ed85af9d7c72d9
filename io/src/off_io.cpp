// Object File Format (OFF) surfaces: an optional keyword line (OFF, COFF, NOFF, CNOFF, STOFF,
// ... : letters that only add per-vertex data, which is skipped), a counts line
// "vertices faces [edges]" (it may share the keyword's line), the vertices one per line, then the
// faces as "n i0 ... i(n-1) [colour]" with 0-based indices. '#' starts a comment. Polygons are
// split into triangle fans. 4OFF / nOFF (other dimensions) and binary OFF are unsupported.
#include <cmath>
#include <limits>

#include "surface_formats.h"

namespace tetlod::io::detail {

namespace {

/// Next line that holds something besides whitespace and comments, split into tokens.
bool nextContentLine(LineReader& lines, std::vector<std::string_view>* tokens) {
  std::string_view line;
  while (lines.next(&line)) {
    splitTokens(line, tokens, '#');
    if (!tokens->empty()) return true;
  }
  return false;
}

}  // namespace

StatusOr<lod::TriangleMesh> readOff(const std::string& path, const uint8_t* data, size_t size) {
  std::string_view text(reinterpret_cast<const char*>(data), size);
  LineReader lines(text);
  std::vector<std::string_view> tokens;
  auto at = [&](size_t line) { return path + ":" + std::to_string(line); };
  if (!nextContentLine(lines, &tokens)) {
    return Status(StatusCode::kTruncated,
                  path + ":1: unexpected end of file, expected the 'OFF' keyword or the counts");
  }
  size_t first_count = 0;
  std::string_view keyword = tokens[0];
  int64_t probe;
  if (!parseInt(keyword, &probe)) {
    const size_t k = keyword.size();
    bool is_off = k >= 3 && keyword.substr(k - 3) == "OFF";
    if (!is_off) {
      return Status(StatusCode::kParseError,
                    at(lines.line()) + ": expected the 'OFF' keyword or the counts line, found " +
                        quoted(keyword));
    }
    for (char c : keyword.substr(0, k - 3)) {
      if (c == '4' || c == 'n') {
        return Status(StatusCode::kUnsupported,
                      at(lines.line()) + ": " + quoted(keyword) +
                          " (a dimension other than 3) is not supported, expected OFF");
      }
      if (c != 'S' && c != 'T' && c != 'C' && c != 'N') {
        return Status(StatusCode::kParseError, at(lines.line()) + ": unknown OFF keyword " +
                                                   quoted(keyword) + ", expected OFF");
      }
    }
    if (tokens.size() > 1 && tokens[1] == "BINARY") {
      return Status(StatusCode::kUnsupported,
                    at(lines.line()) + ": binary OFF is not supported, expected ASCII OFF");
    }
    first_count = 1;
    if (tokens.size() == 1) {
      if (!nextContentLine(lines, &tokens)) {
        return Status(StatusCode::kTruncated,
                      at(lines.line()) + ": unexpected end of file, expected the counts line "
                                         "'vertices faces edges'");
      }
      first_count = 0;
    }
  }
  const size_t counts_line = lines.line();
  const size_t n_counts = tokens.size() - first_count;
  if (n_counts < 2 || n_counts > 3) {
    return Status(StatusCode::kParseError,
                  at(counts_line) + ": expected the counts 'vertices faces [edges]', found " +
                      std::to_string(n_counts) + " values");
  }
  int64_t counts[3] = {0, 0, 0};
  for (size_t i = 0; i < n_counts; ++i) {
    if (!parseInt(tokens[first_count + i], &counts[i]) || counts[i] < 0) {
      return Status(StatusCode::kParseError, at(counts_line) + ": expected a count >= 0, found " +
                                                 quoted(tokens[first_count + i]));
    }
  }
  const int64_t nv = counts[0], nf = counts[1];
  // Every vertex and face takes a line of at least 2 bytes: counts beyond that are truncated
  // files (checked before the arrays are reserved).
  const uint64_t left = lines.remaining();
  if (uint64_t(nv) + uint64_t(nf) > (left + 1) / 2) {
    return Status(StatusCode::kTruncated,
                  at(counts_line) + ": announces " + std::to_string(nv) + " vertices and " +
                      std::to_string(nf) + " faces, but only " + std::to_string(left) +
                      " bytes follow");
  }
  lod::TriangleMesh mesh;
  mesh.positions.reserve(size_t(nv) * 3);
  mesh.triangles.reserve(size_t(nf) * 3);
  for (int64_t v = 0; v < nv; ++v) {
    if (!nextContentLine(lines, &tokens)) {
      return Status(StatusCode::kTruncated, at(lines.line()) + ": unexpected end of file, expected vertex " +
                                                std::to_string(v) + " of " + std::to_string(nv));
    }
    if (tokens.size() < 3) {
      return Status(StatusCode::kParseError, at(lines.line()) + ": vertex " + std::to_string(v) +
                                                 " has " + std::to_string(tokens.size()) +
                                                 " values, expected 'x y z'");
    }
    const std::string where = at(lines.line());
    for (int c = 0; c < 3; ++c) {
      float f;
      TETLOD_RETURN_IF_ERROR(parseCoordinate(tokens[size_t(c)], where, size_t(v), &f));
      mesh.positions.push_back(f);
    }
  }
  std::vector<uint32_t> polygon;
  for (int64_t f = 0; f < nf; ++f) {
    if (!nextContentLine(lines, &tokens)) {
      return Status(StatusCode::kTruncated, at(lines.line()) + ": unexpected end of file, expected face " +
                                                std::to_string(f) + " of " + std::to_string(nf));
    }
    int64_t n;
    if (!parseInt(tokens[0], &n)) {
      return Status(StatusCode::kParseError,
                    at(lines.line()) + ": expected the vertex count of face " + std::to_string(f) +
                        ", found " + quoted(tokens[0]));
    }
    if (n < 3) {
      return Status(StatusCode::kParseError, at(lines.line()) + ": face " + std::to_string(f) +
                                                 " has " + std::to_string(n) +
                                                 " vertices, expected at least 3");
    }
    if (uint64_t(n) > tokens.size() - 1) {
      return Status(StatusCode::kParseError, at(lines.line()) + ": face " + std::to_string(f) +
                                                 " announces " + std::to_string(n) +
                                                 " vertices, the line has " +
                                                 std::to_string(tokens.size() - 1) + " indices");
    }
    polygon.clear();
    for (int64_t i = 0; i < n; ++i) {
      int64_t index;
      std::string_view tok = tokens[size_t(i) + 1];
      if (!parseInt(tok, &index)) {
        return Status(StatusCode::kParseError,
                      at(lines.line()) + ": expected a vertex index, found " + quoted(tok));
      }
      if (index < 0 || index >= nv) {
        return Status(StatusCode::kOutOfRange,
                      at(lines.line()) + ": face " + std::to_string(f) + " uses vertex " +
                          std::to_string(index) + ", expected 0 <= index < " + std::to_string(nv));
      }
      polygon.push_back(uint32_t(index));
    }
    appendFan(polygon, &mesh.triangles);
  }
  return mesh;
}

void writeOff(AtomicFile& file, const lod::TriangleMesh& mesh) {
  file.write("OFF\n");
  file.writeInt(int64_t(mesh.vertexCount()));
  file.write(" ");
  file.writeInt(int64_t(mesh.triangleCount()));
  file.write(" 0\n");
  for (size_t v = 0; v < mesh.vertexCount(); ++v) {
    writeCoords(file, &mesh.positions[3 * v]);
    file.write("\n");
  }
  for (size_t t = 0; t < mesh.triangleCount(); ++t) {
    file.write("3 ");
    file.writeInt(mesh.triangles[3 * t]);
    file.write(" ");
    file.writeInt(mesh.triangles[3 * t + 1]);
    file.write(" ");
    file.writeInt(mesh.triangles[3 * t + 2]);
    file.write("\n");
  }
}

}  // namespace tetlod::io::detail
