// Closed surface readers (and simple writers): Wavefront OBJ, STL (ASCII and binary), OFF,
// PLY (ASCII and binary little-endian). Polygons are split into triangle fans.
#pragma once

#include <string>

#include "tetlod/lod/status.h"
#include "tetlod/lod/tet_mesh.h"

namespace tetlod::io {

/// Reads a triangle surface by extension (.obj, .stl, .off, .ply). STL vertices are merged when
/// bit-identical, so that the surface is connected. Failures name the file and line/byte.
StatusOr<lod::TriangleMesh> readSurfaceMesh(const std::string& path);

/// Writes a triangle surface by extension (.obj, .stl binary, .off, .ply binary LE), atomically.
Status writeSurfaceMesh(const std::string& path, const lod::TriangleMesh& mesh);

}  // namespace tetlod::io
