// Tet mesh format dispatch: names of the formats, the default format for a path, readTetMesh
// (by extension, by content when the extension is unknown) and writeTetMesh (an AtomicFile per
// output file, committed only when the per-format writer succeeded), and the checks every reader
// runs before returning a mesh (validateReadMesh).
#include "tetlod/io/tet_mesh_io.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <string_view>

#include "io_util.h"
#include "tet_mesh_formats.h"

namespace tetlod::io {

namespace {

struct FormatName {
  TetMeshFormat format;
  const char* name;
};

constexpr FormatName kFormatNames[] = {
    {TetMeshFormat::kGmsh22Ascii, "msh22-ascii"},
    {TetMeshFormat::kGmsh22Binary, "msh22-binary"},
    {TetMeshFormat::kGmsh41Ascii, "msh41-ascii"},
    {TetMeshFormat::kGmsh41Binary, "msh41-binary"},
    {TetMeshFormat::kVtkAscii, "vtk-ascii"},
    {TetMeshFormat::kVtkBinary, "vtk-binary"},
    {TetMeshFormat::kVtuAscii, "vtu-ascii"},
    {TetMeshFormat::kVtuBase64, "vtu-base64"},
    {TetMeshFormat::kVtuBase64Zlib, "vtu-base64-zlib"},
    {TetMeshFormat::kVtuAppendedRaw, "vtu-appended-raw"},
    {TetMeshFormat::kVtuAppendedZlib, "vtu-appended-zlib"},
    {TetMeshFormat::kMedit, "medit"},
    {TetMeshFormat::kTetgen, "tetgen"},
};

/// The extension without a trailing ".gz" (readers accept gzip-compressed content).
std::string baseExtension(const std::string& path) {
  std::string ext = detail::extensionOf(path);
  if (ext.size() > 3 && ext.compare(ext.size() - 3, 3, ".gz") == 0) ext.resize(ext.size() - 3);
  return ext;
}

/// Node and element paths of a TetGen mesh named by either file or by their common base.
void tetgenPaths(const std::string& path, std::string* node, std::string* ele) {
  std::string ext = detail::extensionOf(path);
  std::string base =
      (ext == ".node" || ext == ".ele") ? path.substr(0, path.size() - ext.size()) : path;
  *node = base + ".node";
  *ele = base + ".ele";
}

enum class Reader { kNone, kGmsh, kVtkLegacy, kVtu, kMedit };

Reader readerForExtension(const std::string& ext) {
  if (ext == ".msh") return Reader::kGmsh;
  if (ext == ".vtk") return Reader::kVtkLegacy;
  if (ext == ".vtu") return Reader::kVtu;
  if (ext == ".mesh" || ext == ".meshb") return Reader::kMedit;  // readMedit rejects binary .meshb clearly
  return Reader::kNone;
}

/// Guesses the format from the first bytes, for files with an unknown extension.
Reader readerForContent(const std::vector<uint8_t>& bytes) {
  std::string_view head(reinterpret_cast<const char*>(bytes.data()),
                        std::min<size_t>(bytes.size(), 512));
  size_t start = head.find_first_not_of(" \t\r\n");
  if (start == std::string_view::npos) return Reader::kNone;
  head = head.substr(start);
  auto starts = [&](std::string_view prefix) { return head.substr(0, prefix.size()) == prefix; };
  if (starts("$MeshFormat") || starts("$NOD")) return Reader::kGmsh;
  if (starts("# vtk DataFile")) return Reader::kVtkLegacy;
  if (starts("<?xml") || starts("<VTKFile")) return Reader::kVtu;
  if (starts("MeshVersionFormatted")) return Reader::kMedit;
  return Reader::kNone;
}

}  // namespace

const char* tetMeshFormatName(TetMeshFormat format) {
  for (const FormatName& f : kFormatNames) {
    if (f.format == format) return f.name;
  }
  return "unknown";
}

std::optional<TetMeshFormat> tetMeshFormatFromName(const std::string& name) {
  for (const FormatName& f : kFormatNames) {
    if (name == f.name) return f.format;
  }
  return std::nullopt;
}

std::optional<TetMeshFormat> tetMeshFormatForPath(const std::string& path) {
  std::string ext = detail::extensionOf(path);
  if (ext == ".msh") return TetMeshFormat::kGmsh41Binary;
  if (ext == ".vtk") return TetMeshFormat::kVtkBinary;
  if (ext == ".vtu") return TetMeshFormat::kVtuAppendedZlib;
  if (ext == ".mesh") return TetMeshFormat::kMedit;
  if (ext == ".node" || ext == ".ele") return TetMeshFormat::kTetgen;
  return std::nullopt;
}

StatusOr<lod::TetMesh> readTetMesh(const std::string& path) {
  std::string ext = baseExtension(path);
  const std::string plain_ext = detail::extensionOf(path);
  if (plain_ext == ".node" || plain_ext == ".ele") {
    std::string node, ele;
    tetgenPaths(path, &node, &ele);
    return detail::readTetgen(node, ele);
  }
  auto bytes = detail::readMaybeGzipped(path);
  if (!bytes) return bytes.status();
  Reader reader = readerForExtension(ext);
  if (reader == Reader::kNone) reader = readerForContent(*bytes);
  switch (reader) {
    case Reader::kGmsh:
      return detail::readGmsh(path, *bytes);
    case Reader::kVtkLegacy:
      return detail::readVtkLegacy(path, *bytes);
    case Reader::kVtu:
      return detail::readVtu(path, *bytes);
    case Reader::kMedit:
      return detail::readMedit(path, *bytes);
    case Reader::kNone:
      break;
  }
  return Status(StatusCode::kUnsupported,
                path +
                    ": unknown tet mesh format (expected the extension .msh, .vtk, .vtu, .mesh, "
                    ".node or .ele, or content starting like one of them)");
}

Status writeTetMesh(const std::string& path, const lod::TetMesh& mesh,
                    std::optional<TetMeshFormat> format) {
  if (!format) format = tetMeshFormatForPath(path);
  if (!format) {
    return Status(StatusCode::kInvalidArgument,
                  path + ": cannot choose a tet mesh format from the extension '" +
                      detail::extensionOf(path) + "' (use .msh, .vtk, .vtu, .mesh, .node or .ele)");
  }
  // A mesh that could not be read back is refused before any file is touched.
  TETLOD_RETURN_IF_ERROR(detail::validateReadMesh(path, mesh).withContext("refusing to write"));
  if (*format == TetMeshFormat::kTetgen) {
    std::string node, ele;
    tetgenPaths(path, &node, &ele);
    return detail::writeTetgen(node, ele, mesh);
  }
  detail::AtomicFile file;
  TETLOD_RETURN_IF_ERROR(file.open(path));
  Status status;
  switch (*format) {
    case TetMeshFormat::kGmsh22Ascii:
    case TetMeshFormat::kGmsh22Binary:
    case TetMeshFormat::kGmsh41Ascii:
    case TetMeshFormat::kGmsh41Binary:
      status = detail::writeGmsh(file, mesh, *format);
      break;
    case TetMeshFormat::kVtkAscii:
    case TetMeshFormat::kVtkBinary:
      status = detail::writeVtkLegacy(file, mesh, *format);
      break;
    case TetMeshFormat::kVtuAscii:
    case TetMeshFormat::kVtuBase64:
    case TetMeshFormat::kVtuBase64Zlib:
    case TetMeshFormat::kVtuAppendedRaw:
    case TetMeshFormat::kVtuAppendedZlib:
      status = detail::writeVtu(file, mesh, *format);
      break;
    case TetMeshFormat::kMedit:
      status = detail::writeMedit(file, mesh);
      break;
    case TetMeshFormat::kTetgen:
      break;  // handled above
  }
  if (!status.isOk()) {
    file.abandon();
    return status;
  }
  return file.commit();
}

namespace detail {

Status validateReadMesh(const std::string& path, const lod::TetMesh& mesh) {
  if (mesh.positions.size() % 3 != 0) {
    return Status(StatusCode::kInvalidMesh, path + ": positions hold " +
                                                std::to_string(mesh.positions.size()) +
                                                " floats, not a multiple of 3");
  }
  if (mesh.tets.size() % 4 != 0) {
    return Status(
        StatusCode::kInvalidMesh,
        path + ": tets hold " + std::to_string(mesh.tets.size()) + " indices, not a multiple of 4");
  }
  if (!mesh.tet_labels.empty() && mesh.tet_labels.size() != mesh.tetCount()) {
    return Status(StatusCode::kInvalidMesh,
                  path + ": " + std::to_string(mesh.tet_labels.size()) + " tet labels for " +
                      std::to_string(mesh.tetCount()) + " tets (expected none or one per tet)");
  }
  const size_t nv = mesh.vertexCount();
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    if (!std::isfinite(mesh.positions[i])) {
      return Status(StatusCode::kNonFinite,
                    path + ": vertex " + std::to_string(i / 3) + " has the non-finite coordinate " +
                        std::to_string(mesh.positions[i]) + " (expected finite coordinates)");
    }
  }
  for (size_t i = 0; i < mesh.tets.size(); ++i) {
    if (mesh.tets[i] >= nv) {
      return Status(StatusCode::kOutOfRange,
                    path + ": tet " + std::to_string(i / 4) + " references vertex " +
                        std::to_string(mesh.tets[i]) + ", but there are only " +
                        std::to_string(nv) + " vertices");
    }
  }
  return Status::ok();
}

}  // namespace detail

}  // namespace tetlod::io
