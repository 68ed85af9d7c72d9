// Closed surface readers (and simple writers): Wavefront OBJ, STL (ASCII and binary), OFF,
// PLY (ASCII and binary little-endian). Polygons are split into triangle fans.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include "tetlod/lod/status.h"
#include "tetlod/lod/tet_mesh.h"

namespace tetlod::io {

/// The surface formats tetlod reads and writes.
enum class SurfaceFormat {
  kObj,  ///< Wavefront OBJ: 'v' and 'f' lines (v, v/vt, v/vt/vn, v//vn, negative indices)
  kStl,  ///< STL: read ASCII or binary (detected by size), written binary
  kOff,  ///< Object File Format (OFF, COFF, NOFF, ... variants with extra per-vertex data)
  kPly,  ///< PLY: read ASCII and binary_little_endian, written binary_little_endian
};

/// Format for a path's extension (.obj, .stl, .off, .ply; case-insensitive, ".gz" allowed on
/// reads). Empty for other extensions.
std::optional<SurfaceFormat> surfaceFormatForPath(const std::string& path);

/// Reads a triangle surface by extension (.obj, .stl, .off, .ply). STL vertices are merged when
/// bit-identical, so that the surface is connected. Failures name the file and line/byte.
/// Gzip-compressed content is inflated first. A file without any triangle is an error; indices
/// out of range (kOutOfRange) and NaN/Inf coordinates (kNonFinite) are errors too.
StatusOr<lod::TriangleMesh> readSurfaceMesh(const std::string& path);

/// Parses a surface from `size` bytes at `data` as `format`; `name` stands for the file in
/// messages. Same checks as readSurfaceMesh (which calls it); for fuzzing and in-memory data.
StatusOr<lod::TriangleMesh> parseSurfaceMesh(const uint8_t* data, size_t size,
                                             SurfaceFormat format, const std::string& name);

/// Writes a triangle surface by extension (.obj, .stl binary, .off, .ply binary LE), atomically.
/// kInvalidArgument for an unknown extension or a mesh without triangles, kOutOfRange for
/// indices >= vertexCount(), kNonFinite for NaN/Inf coordinates (nothing is written then).
Status writeSurfaceMesh(const std::string& path, const lod::TriangleMesh& mesh);

}  // namespace tetlod::io
