// STL surfaces. Binary: an 80-byte header, a uint32 triangle count n, then n records of 50 bytes
// (normal, three vertices as float32, a uint16 attribute); a file is binary exactly when its
// size is 84 + 50 * n, because binary headers may start with "solid" too. ASCII: solid / facet
// normal / outer loop / vertex x3 / endloop / endfacet / endsolid, one or more solids.
// STL repeats the corners of every facet: corners with bit-identical coordinates (with -0 taken
// as +0) are merged so that the surface is connected, in order of first appearance.
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <unordered_map>

#include "surface_formats.h"

namespace tetlod::io::detail {

namespace {

struct CornerKey {
  uint32_t bits[3];
  bool operator==(const CornerKey& o) const {
    return bits[0] == o.bits[0] && bits[1] == o.bits[1] && bits[2] == o.bits[2];
  }
};

struct CornerHash {
  size_t operator()(const CornerKey& k) const {
    uint64_t h = 0x9e3779b97f4a7c15ull;
    for (uint32_t b : k.bits) {
      h ^= b;
      h *= 0xff51afd7ed558ccdull;
      h ^= h >> 32;
    }
    return size_t(h);
  }
};

/// Collects facet corners and merges bit-identical ones.
class CornerMerger {
 public:
  explicit CornerMerger(size_t expected_corners) { index_.reserve(expected_corners); }
  void add(const float p[3]) {
    CornerKey key;
    for (int c = 0; c < 3; ++c) {
      float v = p[c] + 0.0f;  // -0 becomes +0: the same point
      std::memcpy(&key.bits[c], &v, 4);
    }
    auto [it, inserted] = index_.emplace(key, uint32_t(mesh_.vertexCount()));
    if (inserted) mesh_.positions.insert(mesh_.positions.end(), {p[0] + 0.0f, p[1] + 0.0f, p[2] + 0.0f});
    mesh_.triangles.push_back(it->second);
  }
  lod::TriangleMesh take() { return std::move(mesh_); }

 private:
  std::unordered_map<CornerKey, uint32_t, CornerHash> index_;
  lod::TriangleMesh mesh_;
};

bool startsWithSolid(const uint8_t* data, size_t size) {
  size_t i = 0;
  while (i < size && (data[i] == ' ' || data[i] == '\t' || data[i] == '\r' || data[i] == '\n')) ++i;
  static const char kSolid[] = "solid";
  if (size - i < 5) return false;
  for (size_t k = 0; k < 5; ++k) {
    if (std::tolower(data[i + k]) != kSolid[k]) return false;
  }
  return size - i == 5 || std::isspace(data[i + 5]);
}

StatusOr<lod::TriangleMesh> readBinaryStl(const std::string& path, const uint8_t* data,
                                          size_t size, uint32_t count) {
  ByteCursor cur(data, size, path);
  cur.seek(84);
  CornerMerger merger(size_t(count) * 3);
  for (uint32_t t = 0; t < count; ++t) {
    size_t record = cur.offset();
    float values[12];
    uint16_t attribute;
    if (!cur.read(values, sizeof values) || !cur.readValue(&attribute)) {
      return cur.truncated("facet " + std::to_string(t) + " of " + std::to_string(count));
    }
    for (int c = 3; c < 12; ++c) {
      if (!std::isfinite(values[c])) {
        return Status(StatusCode::kNonFinite,
                      path + ": byte " + std::to_string(record + 4 * size_t(c)) + ": facet " +
                          std::to_string(t) + " has a non-finite vertex coordinate");
      }
    }
    for (int k = 0; k < 3; ++k) merger.add(values + 3 + 3 * k);
  }
  return merger.take();
}

StatusOr<lod::TriangleMesh> readAsciiStl(const std::string& path, const uint8_t* data,
                                         size_t size) {
  std::string_view text(reinterpret_cast<const char*>(data), size);
  TextCursor cur(text, path);
  CornerMerger merger(size / 64);
  std::string_view tok;
  auto expectWord = [&](const char* word) -> Status {
    if (!cur.next(&tok)) return cur.endOfFile(std::string("'") + word + "'");
    if (!equalsNoCase(tok, word)) {
      return cur.error(std::string("expected '") + word + "', found " + quoted(tok));
    }
    return Status::ok();
  };
  size_t solids = 0;
  while (!cur.atEnd()) {
    TETLOD_RETURN_IF_ERROR(expectWord("solid"));
    std::string_view name;
    cur.nextLine(&name);  // the solid's name, possibly empty
    ++solids;
    while (true) {
      if (!cur.next(&tok)) return cur.endOfFile("'facet' or 'endsolid'");
      if (equalsNoCase(tok, "endsolid")) {
        cur.nextLine(&name);
        break;
      }
      if (!equalsNoCase(tok, "facet")) {
        return cur.error("expected 'facet' or 'endsolid', found " + quoted(tok));
      }
      TETLOD_RETURN_IF_ERROR(expectWord("normal"));
      for (int c = 0; c < 3; ++c) {
        double n;
        TETLOD_RETURN_IF_ERROR(cur.nextDouble(&n, "a facet normal component"));
      }
      TETLOD_RETURN_IF_ERROR(expectWord("outer"));
      TETLOD_RETURN_IF_ERROR(expectWord("loop"));
      float corners[3][3];
      int corner_count = 0;
      while (true) {
        if (!cur.next(&tok)) return cur.endOfFile("'vertex' or 'endloop'");
        if (equalsNoCase(tok, "endloop")) break;
        if (!equalsNoCase(tok, "vertex")) {
          return cur.error("expected 'vertex' or 'endloop', found " + quoted(tok));
        }
        float p[3];
        for (int c = 0; c < 3; ++c) {
          double x;
          TETLOD_RETURN_IF_ERROR(cur.nextDouble(&x, "a vertex coordinate"));
          p[c] = float(x);
          if (!std::isfinite(p[c])) {
            return Status(StatusCode::kNonFinite,
                          path + ":" + std::to_string(cur.line()) +
                              ": non-finite vertex coordinate");
          }
        }
        // Loops with more than 3 vertices (rare) are split into fans.
        if (corner_count < 3) {
          std::memcpy(corners[corner_count], p, sizeof p);
          if (++corner_count == 3) {
            for (auto& q : corners) merger.add(q);
          }
        } else {
          merger.add(corners[0]);
          merger.add(corners[2]);
          merger.add(p);
          std::memcpy(corners[2], p, sizeof p);
        }
      }
      if (corner_count < 3) {
        return cur.error("facet loop has " + std::to_string(corner_count) +
                         " vertices, expected 3");
      }
      TETLOD_RETURN_IF_ERROR(expectWord("endfacet"));
    }
  }
  if (solids == 0) return cur.endOfFile("'solid'");
  return merger.take();
}

}  // namespace

StatusOr<lod::TriangleMesh> readStl(const std::string& path, const uint8_t* data, size_t size) {
  uint32_t count = 0;
  if (size >= 84) std::memcpy(&count, data + 80, 4);
  const uint64_t binary_size = 84 + 50 * uint64_t(count);
  if (size >= 84 && binary_size == size) return readBinaryStl(path, data, size, count);
  if (startsWithSolid(data, size)) {
    auto mesh = readAsciiStl(path, data, size);
    if (mesh || size < 84) return mesh;
    return Status(mesh.status().code(),
                  mesh.status().message() + " (read as ASCII STL; as binary STL it would need " +
                      std::to_string(binary_size) + " bytes for its " + std::to_string(count) +
                      " facets, the file has " + std::to_string(size) + ")");
  }
  if (size < 84) {
    return Status(StatusCode::kTruncated,
                  path + ": byte " + std::to_string(size) + ": file ends after " +
                      std::to_string(size) +
                      " bytes, expected an ASCII STL starting with 'solid' or an 84-byte "
                      "binary STL header");
  }
  if (binary_size > size) {
    return Status(StatusCode::kTruncated,
                  path + ": byte " + std::to_string(size) + ": file ends after " +
                      std::to_string(size) + " bytes, expected " + std::to_string(binary_size) +
                      " bytes for the " + std::to_string(count) + " facets of a binary STL");
  }
  return Status(StatusCode::kParseError,
                path + ": byte " + std::to_string(binary_size) + ": binary STL with " +
                    std::to_string(count) + " facets should end here, but the file has " +
                    std::to_string(size - binary_size) + " more bytes");
}

void writeStl(AtomicFile& file, const lod::TriangleMesh& mesh) {
  char header[80] = {};
  std::snprintf(header, sizeof header, "binary STL written by tetlod");
  file.write(header, sizeof header);
  file.writeLE(uint32_t(mesh.triangleCount()));
  for (size_t t = 0; t < mesh.triangleCount(); ++t) {
    const float* p[3];
    for (int k = 0; k < 3; ++k) p[k] = &mesh.positions[3 * size_t(mesh.triangles[3 * t + size_t(k)])];
    double u[3], v[3];
    for (int c = 0; c < 3; ++c) {
      u[c] = double(p[1][c]) - p[0][c];
      v[c] = double(p[2][c]) - p[0][c];
    }
    double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
    double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    float record[12];
    for (int c = 0; c < 3; ++c) record[c] = len > 0 && std::isfinite(len) ? float(n[c] / len) : 0.0f;
    for (int k = 0; k < 3; ++k) {
      for (int c = 0; c < 3; ++c) record[3 + 3 * k + c] = p[k][c];
    }
    file.write(record, sizeof record);
    file.writeLE(uint16_t(0));
  }
}

}  // namespace tetlod::io::detail
