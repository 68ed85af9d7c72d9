// Internal: one reader and one writer per surface format, dispatched by surface_io.cpp, and the
// small text helpers the text readers share (a line reader, a whitespace tokenizer, coordinate
// parsing and polygon fans).
// Readers take the file's name (for messages) and its bytes; writers write through an
// AtomicFile that the dispatcher opens and commits, after it has validated the mesh.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "io_util.h"
#include "tetlod/io/surface_io.h"
#include "tetlod/lod/tet_mesh.h"

namespace tetlod::io::detail {

StatusOr<lod::TriangleMesh> readObj(const std::string& path, const uint8_t* data, size_t size);
void writeObj(AtomicFile& file, const lod::TriangleMesh& mesh);

/// ASCII or binary, decided by the size rule 84 + 50 * n == file size.
StatusOr<lod::TriangleMesh> readStl(const std::string& path, const uint8_t* data, size_t size);
/// Binary STL with per-facet normals computed from the vertices.
void writeStl(AtomicFile& file, const lod::TriangleMesh& mesh);

StatusOr<lod::TriangleMesh> readOff(const std::string& path, const uint8_t* data, size_t size);
void writeOff(AtomicFile& file, const lod::TriangleMesh& mesh);

StatusOr<lod::TriangleMesh> readPly(const std::string& path, const uint8_t* data, size_t size);
/// binary_little_endian, float x y z, faces as 'list uchar uint vertex_indices'.
void writePly(AtomicFile& file, const lod::TriangleMesh& mesh);

/// Lines of a text buffer with their 1-based numbers; '\r' before '\n' is dropped.
class LineReader {
 public:
  explicit LineReader(std::string_view text, size_t start = 0, size_t first_line = 1)
      : text_(text), pos_(start), next_line_(first_line) {}
  /// Next line (without its terminator); false at the end of the text.
  bool next(std::string_view* line) {
    if (pos_ >= text_.size()) return false;
    size_t start = pos_;
    size_t end = text_.find('\n', start);
    if (end == std::string_view::npos) end = text_.size();
    pos_ = end + 1;
    line_ = next_line_++;
    size_t stop = end;
    if (stop > start && text_[stop - 1] == '\r') --stop;
    *line = text_.substr(start, stop - start);
    return true;
  }
  /// Number of the line last returned by next().
  size_t line() const { return line_; }
  /// Bytes not yet returned.
  size_t remaining() const { return pos_ >= text_.size() ? 0 : text_.size() - pos_; }

 private:
  std::string_view text_;
  size_t pos_;
  size_t next_line_;
  size_t line_ = 0;
};

/// Splits `line` at ASCII whitespace into `tokens` (cleared first); text from `comment` on is
/// dropped when comment != 0.
inline void splitTokens(std::string_view line, std::vector<std::string_view>* tokens,
                        char comment = 0) {
  tokens->clear();
  if (comment) {
    size_t c = line.find(comment);
    if (c != std::string_view::npos) line = line.substr(0, c);
  }
  size_t i = 0;
  auto space = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; };
  while (i < line.size()) {
    while (i < line.size() && space(line[i])) ++i;
    size_t start = i;
    while (i < line.size() && !space(line[i])) ++i;
    if (i > start) tokens->push_back(line.substr(start, i - start));
  }
}

/// "'tok'" clipped to 40 characters, for messages.
inline std::string quoted(std::string_view token) {
  std::string s(token.substr(0, 40));
  if (token.size() > 40) s += "...";
  return "'" + s + "'";
}

/// Parses the coordinate `token` of vertex `vertex` (its number as the message shows it) as a
/// finite float. Errors start with `where` ("path:line"): kParseError "expected a coordinate,
/// found 'tok'", kNonFinite "vertex N has a non-finite coordinate 'tok'".
inline Status parseCoordinate(std::string_view token, const std::string& where, size_t vertex,
                              float* out) {
  double x;
  if (!parseDouble(token, &x)) {
    return Status(StatusCode::kParseError,
                  where + ": expected a coordinate, found " + quoted(token));
  }
  *out = float(x);
  if (!std::isfinite(*out)) {
    return Status(StatusCode::kNonFinite, where + ": vertex " + std::to_string(vertex) +
                                              " has a non-finite coordinate " + quoted(token));
  }
  return Status::ok();
}

/// Appends the polygon (at least 3 vertices) to `triangles` as a fan around its first vertex.
inline void appendFan(const std::vector<uint32_t>& polygon, std::vector<uint32_t>* triangles) {
  for (size_t i = 1; i + 1 < polygon.size(); ++i) {
    triangles->insert(triangles->end(), {polygon[0], polygon[i], polygon[i + 1]});
  }
}

}  // namespace tetlod::io::detail
