// Reading and meshing the inputs of `tetlod mesh`, `simplify` and `table` (mesh_input.h).
#include "mesh_input.h"

#include <cmath>
#include <cstdio>
#include <sstream>
#include <vector>

#include "commands.h"
#include "tetlod/io/surface_io.h"
#include "tetlod/io/tet_mesh_io.h"
#include "tetlod/io/volume_io.h"
#include "tetlod/lod/surface_voxelizer.h"

namespace tetlod::cli {

namespace {

// Parses "a,b,c" into numbers; false with a message on anything else.
bool parseNumberList(const std::string& text, std::vector<double>* out, std::string* error) {
  out->clear();
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    double v = std::strtod(item.c_str(), &end);
    if (item.empty() || end == item.c_str() || *end != '\0' || !std::isfinite(v)) {
      *error = "'" + item + "' is not a number";
      return false;
    }
    out->push_back(v);
  }
  if (out->empty()) {
    *error = "empty list";
    return false;
  }
  return true;
}

}  // namespace

std::string formatMm(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

void addMeshInputOptions(CLI::App* app, MeshInputArgs* args) {
  auto* label = app->add_option("--label", args->labels, "voxel values to keep, N[,N...]");
  auto* threshold =
      app->add_option("--threshold", args->threshold, "keep voxels whose value is >= T");
  label->excludes(threshold);
  threshold->excludes(label);
  app->add_option("--downsample", args->downsample,
                  "block-majority downsampling factors X,Y,Z (or one N for all axes)");
  app->add_flag("--largest-component", args->largest_component,
                "keep only the largest face-connected component");
  app->add_flag("--keep-cavities", args->keep_cavities,
                "keep enclosed cavities as inner boundary shells (default: fill them)");
  app->add_flag("--no-repair", args->no_repair,
                "do not fill critical 2x2x2 blocks (the boundary may be non-manifold)");
  app->add_option("--slice-spacing", args->slice_spacing,
                  "surface input: distance between slice planes along z (mm)");
  app->add_option("--voxel-size", args->voxel_size, "surface input: in-plane voxel size (mm)");
}

StatusOr<lod::VoxelMeshResult> meshInput(const std::string& path, const MeshInputArgs& args,
                                         bool verbose, double* read_seconds) {
  const bool surface = isSurfacePath(path);
  lod::VoxelMesherOptions options;
  options.largest_component = args.largest_component;
  options.fill_cavities = !args.keep_cavities;
  options.make_manifold = !args.no_repair;
  if (!args.downsample.empty()) {
    std::vector<double> f;
    std::string err;
    if (!parseNumberList(args.downsample, &f, &err) || (f.size() != 1 && f.size() != 3))
      return Status(StatusCode::kInvalidArgument,
                    "--downsample expects X,Y,Z or N (positive integers), got '" +
                        args.downsample + "'");
    if (f.size() == 1) f = {f[0], f[0], f[0]};
    for (int a = 0; a < 3; ++a) {
      if (f[a] < 1 || f[a] != std::floor(f[a]) || f[a] > 1e6)
        return Status(StatusCode::kInvalidArgument,
                      "--downsample factors must be positive integers, got '" + args.downsample +
                          "'");
      options.downsample[a] = int(f[a]);
    }
  }
  double t_read = 0;
  StatusOr<lod::VoxelMeshResult> result = Status(StatusCode::kInternal, "not run");
  if (surface) {
    if (!args.slice_spacing || !args.voxel_size)
      return Status(StatusCode::kInvalidArgument,
                    path + ": a surface input needs --slice-spacing S and --voxel-size V (mm)");
    if (!args.labels.empty() || args.threshold)
      return Status(StatusCode::kInvalidArgument,
                    "--label and --threshold apply to volumes, not to the surface " + path);
    const double t0 = nowSeconds();
    auto surf = io::readSurfaceMesh(path);
    if (!surf) return surf.status();
    lod::SurfaceVoxelizerOptions vox;
    vox.slice_spacing = *args.slice_spacing;
    vox.voxel_size = *args.voxel_size;
    auto mask = lod::voxelizeSurface(*surf, vox);
    if (!mask) return mask.status().withContext(path);
    t_read = nowSeconds() - t0;
    if (verbose) {
      std::printf("input      %s: %s vertices, %s triangles\n", path.c_str(),
                  groupDigits(surf->vertexCount()).c_str(),
                  groupDigits(surf->triangleCount()).c_str());
      std::printf("voxelized  %lld x %lld x %lld grid, voxel %s x %s x %s mm\n",
                  (long long)mask->dims[0], (long long)mask->dims[1], (long long)mask->dims[2],
                  formatMm(mask->spacing[0]).c_str(), formatMm(mask->spacing[1]).c_str(),
                  formatMm(mask->spacing[2]).c_str());
    }
    result = lod::meshVoxels(*mask, options);
    if (!result) return result.status().withContext(path);
  } else {
    if (args.slice_spacing || args.voxel_size)
      return Status(StatusCode::kInvalidArgument,
                    "--slice-spacing and --voxel-size apply to surface inputs (.obj .stl .off "
                    ".ply), not to the volume " + path);
    lod::VoxelSelection selection;
    if (!args.labels.empty()) {
      std::string err;
      if (!parseNumberList(args.labels, &selection.labels, &err))
        return Status(StatusCode::kInvalidArgument, "--label expects N[,N...]: " + err);
    } else if (args.threshold) {
      selection.threshold = *args.threshold;
    } else {
      return Status(StatusCode::kInvalidArgument,
                    "choose the voxels of " + path + " with --label N[,N...] or --threshold T");
    }
    const double t0 = nowSeconds();
    auto volume = io::readLabelVolume(path);
    if (!volume) return volume.status();
    t_read = nowSeconds() - t0;
    if (verbose)
      std::printf("input      %s: %lld x %lld x %lld %s, spacing %s x %s x %s mm\n", path.c_str(),
                  (long long)volume->dims[0], (long long)volume->dims[1],
                  (long long)volume->dims[2], lod::voxelTypeName(volume->type),
                  formatMm(volume->spacing[0]).c_str(), formatMm(volume->spacing[1]).c_str(),
                  formatMm(volume->spacing[2]).c_str());
    result = lod::meshLabelVolume(*volume, selection, options);
    if (!result) return result.status().withContext(path);
  }
  if (read_seconds) *read_seconds = t_read;
  if (verbose) {
    const lod::VoxelMeshStats& s = result->stats;
    std::printf("selection  %s voxels\n", groupDigits(s.input_voxels).c_str());
    if (options.downsample != std::array<int, 3>{1, 1, 1})
      std::printf("downsample %d x %d x %d (block majority): %s voxels of %s x %s x %s mm\n",
                  options.downsample[0], options.downsample[1], options.downsample[2],
                  groupDigits(s.downsampled_voxels).c_str(), formatMm(s.voxel_size[0]).c_str(),
                  formatMm(s.voxel_size[1]).c_str(), formatMm(s.voxel_size[2]).c_str());
    std::printf("repair     %s critical 2x2x2 blocks filled (+%s voxels)\n",
                groupDigits(s.critical_blocks_filled).c_str(),
                groupDigits(s.manifold_voxels_added).c_str());
    std::printf("components %s found, %s removed (-%s voxels)\n",
                groupDigits(s.components_found).c_str(), groupDigits(s.components_removed).c_str(),
                groupDigits(s.component_voxels_removed).c_str());
    std::printf("cavities   %s filled (+%s voxels)%s\n", groupDigits(s.cavities_filled).c_str(),
                groupDigits(s.cavity_voxels_added).c_str(),
                args.keep_cavities ? " (cavities kept as inner shells)" : "");
  }
  return result;
}

StatusOr<lod::TetMesh> loadLayeredInput(const std::string& path, const MeshInputArgs& args,
                                        bool verbose) {
  if (isVolumePath(path) || isSurfacePath(path)) {
    auto result = meshInput(path, args, verbose);
    if (!result) return result.status();
    if (verbose)
      std::printf("mesh       %s voxels -> %s vertices, %s tets, %s layers\n",
                  groupDigits(result->stats.kept_voxels).c_str(),
                  groupDigits(result->mesh.vertexCount()).c_str(),
                  groupDigits(result->mesh.tetCount()).c_str(),
                  groupDigits(result->stats.layers).c_str());
    return std::move(result->mesh);
  }
  if (!args.labels.empty() || args.threshold || !args.downsample.empty() ||
      args.largest_component || args.keep_cavities || args.no_repair || args.slice_spacing ||
      args.voxel_size)
    return Status(StatusCode::kInvalidArgument,
                  "volume options (--label, --threshold, --downsample, ...) do not apply to the "
                  "tet mesh " + path);
  auto mesh = io::readTetMesh(path);
  if (!mesh) return mesh.status();
  if (verbose)
    std::printf("input      %s: %s vertices, %s tets\n", path.c_str(),
                groupDigits(mesh->vertexCount()).c_str(), groupDigits(mesh->tetCount()).c_str());
  return mesh;
}

}  // namespace tetlod::cli
