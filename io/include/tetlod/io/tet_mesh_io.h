// Tet mesh readers and writers: Gmsh .msh 2.2 and 4.1 (ASCII and binary), VTK legacy .vtk
// (ASCII and binary), VTK XML .vtu (ASCII, inline base64, appended raw; optionally zlib),
// MEDIT .mesh, TetGen .node/.ele. Readers keep linear tets (cell types other than tetrahedra,
// such as boundary triangles or points, are skipped; second-order tets keep their corners) and
// all nodes in file order.
#pragma once

#include <optional>
#include <string>

#include "tetlod/lod/status.h"
#include "tetlod/lod/tet_mesh.h"

namespace tetlod::io {

enum class TetMeshFormat {
  kGmsh22Ascii,
  kGmsh22Binary,
  kGmsh41Ascii,
  kGmsh41Binary,
  kVtkAscii,          ///< legacy .vtk, ASCII
  kVtkBinary,         ///< legacy .vtk, big-endian binary
  kVtuAscii,
  kVtuBase64,         ///< inline base64
  kVtuBase64Zlib,     ///< inline base64, zlib-compressed blocks
  kVtuAppendedRaw,    ///< appended raw binary
  kVtuAppendedZlib,   ///< appended raw binary, zlib-compressed blocks
  kMedit,             ///< MEDIT .mesh, ASCII
  kTetgen,            ///< TetGen .node + .ele (path names either, or the common base)
};

/// Short name ("msh41-binary", "vtu-appended-zlib", ...) for messages and CLI options.
const char* tetMeshFormatName(TetMeshFormat format);
/// Parses a name from tetMeshFormatName.
std::optional<TetMeshFormat> tetMeshFormatFromName(const std::string& name);
/// Default format for a path's extension: .msh -> Gmsh 4.1 binary, .vtk -> legacy binary,
/// .vtu -> appended zlib, .mesh -> MEDIT, .node/.ele -> TetGen. Empty for unknown extensions.
std::optional<TetMeshFormat> tetMeshFormatForPath(const std::string& path);

/// Reads a tet mesh, choosing the reader by extension and, where a format has variants, by the
/// file's header. Every failure names the file, the line or byte offset and what was expected;
/// counts are checked against the bytes present before anything is allocated; indices out of
/// range and non-finite coordinates are errors.
StatusOr<lod::TetMesh> readTetMesh(const std::string& path);

/// Writes a tet mesh atomically (temporary file + rename; nothing is left behind on failure).
/// `format` defaults to tetMeshFormatForPath(path). tet_labels, when present, are written as the
/// format's region ids (Gmsh physical tag, VTK cell data "label", MEDIT reference, TetGen
/// attribute).
Status writeTetMesh(const std::string& path, const lod::TetMesh& mesh,
                    std::optional<TetMeshFormat> format = std::nullopt);

}  // namespace tetlod::io
