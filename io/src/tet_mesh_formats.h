// Internal: one reader and one writer per tet mesh format, dispatched by tet_mesh_io.cpp.
// Readers take the file's path (for messages) and its bytes; writers write through an
// AtomicFile that the dispatcher opens and commits.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "io_util.h"
#include "tetlod/io/tet_mesh_io.h"
#include "tetlod/lod/tet_mesh.h"

namespace tetlod::io::detail {

StatusOr<lod::TetMesh> readGmsh(const std::string& path, const std::vector<uint8_t>& bytes);
Status writeGmsh(AtomicFile& file, const lod::TetMesh& mesh, TetMeshFormat format);

StatusOr<lod::TetMesh> readVtkLegacy(const std::string& path, const std::vector<uint8_t>& bytes);
Status writeVtkLegacy(AtomicFile& file, const lod::TetMesh& mesh, TetMeshFormat format);

StatusOr<lod::TetMesh> readVtu(const std::string& path, const std::vector<uint8_t>& bytes);
Status writeVtu(AtomicFile& file, const lod::TetMesh& mesh, TetMeshFormat format);

StatusOr<lod::TetMesh> readMedit(const std::string& path, const std::vector<uint8_t>& bytes);
Status writeMedit(AtomicFile& file, const lod::TetMesh& mesh);

/// TetGen needs two files: the dispatcher passes both paths (node first).
StatusOr<lod::TetMesh> readTetgen(const std::string& node_path, const std::string& ele_path);
Status writeTetgen(const std::string& node_path, const std::string& ele_path,
                   const lod::TetMesh& mesh);

/// Checks that every index is < vertexCount() and every coordinate finite; the message names
/// `path`, the first bad tet or vertex and its value. Every reader calls it before returning.
Status validateReadMesh(const std::string& path, const lod::TetMesh& mesh);

}  // namespace tetlod::io::detail
