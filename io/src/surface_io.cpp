// Surface mesh dispatch: picks the reader or writer by extension, validates what readers return
// (at least one triangle, indices in range, finite coordinates) and what writers are given.
#include "tetlod/io/surface_io.h"

#include <cmath>

#include "surface_formats.h"

namespace tetlod::io {

namespace {

/// The checks every surface passes on its way in and out; `what` names the file.
Status validateSurface(const std::string& what, const lod::TriangleMesh& mesh, bool reading) {
  if (mesh.positions.size() % 3 != 0 || mesh.triangles.size() % 3 != 0) {
    return Status(StatusCode::kInvalidArgument,
                  what + ": positions and triangles must hold multiples of 3 values");
  }
  if (mesh.triangleCount() == 0) {
    return Status(reading ? StatusCode::kParseError : StatusCode::kInvalidArgument,
                  what + (reading ? ": the file contains no triangles"
                                  : ": the surface has no triangles to write"));
  }
  const size_t nv = mesh.vertexCount();
  for (size_t v = 0; v < nv; ++v) {
    for (int c = 0; c < 3; ++c) {
      float x = mesh.positions[3 * v + size_t(c)];
      if (!std::isfinite(x)) {
        return Status(StatusCode::kNonFinite, what + ": vertex " + std::to_string(v) +
                                                  " has a non-finite coordinate (" +
                                                  std::to_string(x) + ")");
      }
    }
  }
  for (size_t i = 0; i < mesh.triangles.size(); ++i) {
    if (mesh.triangles[i] >= nv) {
      return Status(StatusCode::kOutOfRange,
                    what + ": triangle " + std::to_string(i / 3) + " uses vertex " +
                        std::to_string(mesh.triangles[i]) + ", expected an index below " +
                        std::to_string(nv));
    }
  }
  return Status::ok();
}

}  // namespace

std::optional<SurfaceFormat> surfaceFormatForPath(const std::string& path) {
  std::string ext = detail::extensionOf(path);
  if (ext.size() > 3 && ext.compare(ext.size() - 3, 3, ".gz") == 0) {
    ext.resize(ext.size() - 3);
  }
  if (ext == ".obj") return SurfaceFormat::kObj;
  if (ext == ".stl") return SurfaceFormat::kStl;
  if (ext == ".off") return SurfaceFormat::kOff;
  if (ext == ".ply") return SurfaceFormat::kPly;
  return std::nullopt;
}

StatusOr<lod::TriangleMesh> parseSurfaceMesh(const uint8_t* data, size_t size,
                                             SurfaceFormat format, const std::string& name) {
  if (size == 0) {
    return Status(StatusCode::kTruncated, name + ": byte 0: the file is empty, expected a " +
                                              (format == SurfaceFormat::kObj   ? "OBJ"
                                               : format == SurfaceFormat::kStl ? "STL"
                                               : format == SurfaceFormat::kOff ? "OFF"
                                                                               : "PLY") +
                                              " surface");
  }
  StatusOr<lod::TriangleMesh> mesh = Status(StatusCode::kInternal, name + ": no reader ran");
  switch (format) {
    case SurfaceFormat::kObj: mesh = detail::readObj(name, data, size); break;
    case SurfaceFormat::kStl: mesh = detail::readStl(name, data, size); break;
    case SurfaceFormat::kOff: mesh = detail::readOff(name, data, size); break;
    case SurfaceFormat::kPly: mesh = detail::readPly(name, data, size); break;
  }
  if (!mesh) return mesh;
  TETLOD_RETURN_IF_ERROR(validateSurface(name, *mesh, true));
  return mesh;
}

StatusOr<lod::TriangleMesh> readSurfaceMesh(const std::string& path) {
  std::optional<SurfaceFormat> format = surfaceFormatForPath(path);
  if (!format) {
    return Status(StatusCode::kUnsupported,
                  path + ": unknown surface extension '" + detail::extensionOf(path) +
                      "', expected .obj, .stl, .off or .ply");
  }
  auto bytes = detail::readMaybeGzipped(path);
  if (!bytes) return bytes.status();
  return parseSurfaceMesh(bytes->data(), bytes->size(), *format, path);
}

Status writeSurfaceMesh(const std::string& path, const lod::TriangleMesh& mesh) {
  std::string ext = detail::extensionOf(path);
  std::optional<SurfaceFormat> format = surfaceFormatForPath(path);
  if (!format || (ext.size() > 3 && ext.compare(ext.size() - 3, 3, ".gz") == 0)) {
    return Status(StatusCode::kInvalidArgument,
                  path + ": cannot write surface extension '" + ext +
                      "', expected .obj, .stl, .off or .ply");
  }
  TETLOD_RETURN_IF_ERROR(validateSurface(path, mesh, false));
  detail::AtomicFile file;
  TETLOD_RETURN_IF_ERROR(file.open(path));
  switch (*format) {
    case SurfaceFormat::kObj: detail::writeObj(file, mesh); break;
    case SurfaceFormat::kStl: detail::writeStl(file, mesh); break;
    case SurfaceFormat::kOff: detail::writeOff(file, mesh); break;
    case SurfaceFormat::kPly: detail::writePly(file, mesh); break;
  }
  return file.commit();
}

}  // namespace tetlod::io
