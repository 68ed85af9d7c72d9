// `tetlod mesh`: a segmented volume (or a closed surface) becomes a layered tet mesh file.
#include <cmath>
#include <cstdio>
#include <optional>
#include <sstream>

#include "commands.h"
#include "tetlod/io/surface_io.h"
#include "tetlod/io/tet_mesh_io.h"
#include "tetlod/io/volume_io.h"
#include "tetlod/lod/mesh_check.h"
#include "tetlod/lod/surface_voxelizer.h"
#include "tetlod/lod/voxel_mesher.h"

namespace tetlod::cli {

namespace {

struct MeshArgs {
  std::string input;
  std::string output;
  std::string labels;
  std::optional<double> threshold;
  std::string downsample;
  bool largest_component = false;
  bool keep_cavities = false;
  bool no_repair = false;
  std::optional<double> slice_spacing;
  std::optional<double> voxel_size;
  std::string format;
  bool check = false;
};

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

std::string formatMm(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

int runMesh(const MeshArgs& args) {
  const std::string cmd = "mesh";
  bool surface = isSurfacePath(args.input);

  lod::VoxelMesherOptions options;
  options.largest_component = args.largest_component;
  options.fill_cavities = !args.keep_cavities;
  options.make_manifold = !args.no_repair;
  if (!args.downsample.empty()) {
    std::vector<double> f;
    std::string err;
    if (!parseNumberList(args.downsample, &f, &err) || (f.size() != 1 && f.size() != 3)) {
      return reportError(cmd, "--downsample expects X,Y,Z or N (positive integers), got '" +
                                  args.downsample + "'");
    }
    if (f.size() == 1) f = {f[0], f[0], f[0]};
    for (int a = 0; a < 3; ++a) {
      if (f[a] < 1 || f[a] != std::floor(f[a]) || f[a] > 1e6) {
        return reportError(cmd, "--downsample factors must be positive integers, got '" +
                                    args.downsample + "'");
      }
      options.downsample[a] = int(f[a]);
    }
  }
  std::optional<io::TetMeshFormat> format;
  if (!args.format.empty()) {
    format = io::tetMeshFormatFromName(args.format);
    if (!format) return reportError(cmd, "unknown --format '" + args.format + "'");
  } else if (!io::tetMeshFormatForPath(args.output)) {
    return reportError(cmd, args.output +
                                ": unknown mesh extension (use .msh, .vtk, .vtu, .mesh or .node)");
  }

  double t_read = 0;  // seconds spent reading (and voxelizing) the input
  StatusOr<lod::VoxelMeshResult> result = Status(StatusCode::kInternal, "not run");
  if (surface) {
    if (!args.slice_spacing || !args.voxel_size) {
      return reportError(cmd, args.input +
                                  ": a surface input needs --slice-spacing S and --voxel-size V (mm)");
    }
    if (!args.labels.empty() || args.threshold) {
      return reportError(cmd, "--label and --threshold apply to volumes, not to the surface " +
                                  args.input);
    }
    double t0 = nowSeconds();
    auto surf = io::readSurfaceMesh(args.input);
    if (!surf) return reportError(cmd, surf.status());
    lod::SurfaceVoxelizerOptions vox;
    vox.slice_spacing = *args.slice_spacing;
    vox.voxel_size = *args.voxel_size;
    auto mask = lod::voxelizeSurface(*surf, vox);
    if (!mask) return reportError(cmd, mask.status().withContext(args.input));
    t_read = nowSeconds() - t0;
    std::printf("input      %s: %s vertices, %s triangles\n", args.input.c_str(),
                groupDigits(surf->vertexCount()).c_str(),
                groupDigits(surf->triangleCount()).c_str());
    std::printf("voxelized  %lld x %lld x %lld grid, voxel %s x %s x %s mm\n",
                (long long)mask->dims[0], (long long)mask->dims[1], (long long)mask->dims[2],
                formatMm(mask->spacing[0]).c_str(), formatMm(mask->spacing[1]).c_str(),
                formatMm(mask->spacing[2]).c_str());
    result = lod::meshVoxels(*mask, options);
    if (!result) return reportError(cmd, result.status().withContext(args.input));
  } else {
    if (args.slice_spacing || args.voxel_size) {
      return reportError(cmd, "--slice-spacing and --voxel-size apply to surface inputs "
                              "(.obj .stl .off .ply), not to the volume " + args.input);
    }
    lod::VoxelSelection selection;
    if (!args.labels.empty()) {
      std::string err;
      if (!parseNumberList(args.labels, &selection.labels, &err)) {
        return reportError(cmd, "--label expects N[,N...]: " + err);
      }
    } else if (args.threshold) {
      selection.threshold = *args.threshold;
    } else {
      return reportError(cmd, "choose the voxels of " + args.input +
                                  " with --label N[,N...] or --threshold T");
    }
    double t0 = nowSeconds();
    auto volume = io::readLabelVolume(args.input);
    if (!volume) return reportError(cmd, volume.status());
    t_read = nowSeconds() - t0;
    std::printf("input      %s: %lld x %lld x %lld %s, spacing %s x %s x %s mm\n",
                args.input.c_str(), (long long)volume->dims[0], (long long)volume->dims[1],
                (long long)volume->dims[2], lod::voxelTypeName(volume->type),
                formatMm(volume->spacing[0]).c_str(), formatMm(volume->spacing[1]).c_str(),
                formatMm(volume->spacing[2]).c_str());
    result = lod::meshLabelVolume(*volume, selection, options);
    if (!result) return reportError(cmd, result.status().withContext(args.input));
  }
  const double t_mesh = result->stats.preprocess_seconds + result->stats.meshing_seconds;

  const lod::VoxelMeshStats& s = result->stats;
  const lod::TetMesh& mesh = result->mesh;
  std::printf("selection  %s voxels\n", groupDigits(s.input_voxels).c_str());
  if (options.downsample != std::array<int, 3>{1, 1, 1}) {
    std::printf("downsample %d x %d x %d (block majority): %s voxels of %s x %s x %s mm\n",
                options.downsample[0], options.downsample[1], options.downsample[2],
                groupDigits(s.downsampled_voxels).c_str(), formatMm(s.voxel_size[0]).c_str(),
                formatMm(s.voxel_size[1]).c_str(), formatMm(s.voxel_size[2]).c_str());
  }
  std::printf("repair     %s critical 2x2x2 blocks filled (+%s voxels)\n",
              groupDigits(s.critical_blocks_filled).c_str(),
              groupDigits(s.manifold_voxels_added).c_str());
  std::printf("components %s found, %s removed (-%s voxels)\n",
              groupDigits(s.components_found).c_str(), groupDigits(s.components_removed).c_str(),
              groupDigits(s.component_voxels_removed).c_str());
  std::printf("cavities   %s filled (+%s voxels)%s\n", groupDigits(s.cavities_filled).c_str(),
              groupDigits(s.cavity_voxels_added).c_str(),
              args.keep_cavities ? " (cavities kept as inner shells)" : "");
  std::printf("mesh       %s voxels -> %s vertices, %s tets, %s layers (read %.3f s, mesh %.3f s)\n",
              groupDigits(s.kept_voxels).c_str(), groupDigits(mesh.vertexCount()).c_str(),
              groupDigits(mesh.tetCount()).c_str(), groupDigits(s.layers).c_str(), t_read, t_mesh);

  int status = kExitOk;
  if (args.check) {
    lod::MeshReport report = lod::checkTetMesh(mesh);
    std::printf("\n%s\n", lod::formatMeshReport(report).c_str());
    if (!report.valid()) {
      // Should not happen: the mesher guarantees validity. Say so loudly, but still write.
      std::fprintf(stderr, "tetlod mesh: the produced mesh is not valid; please report this\n");
      status = kExitInvalid;
    }
  }

  Status written = io::writeTetMesh(args.output, mesh, format);
  if (!written.isOk()) return reportError(cmd, written);
  std::printf("wrote      %s (%s, %s bytes)\n", args.output.c_str(),
              io::tetMeshFormatName(format ? *format : *io::tetMeshFormatForPath(args.output)),
              groupDigits(fileSize(args.output)).c_str());
  return status;
}

}  // namespace

Command addMeshCommand(CLI::App& parent) {
  auto args = std::make_shared<MeshArgs>();
  CLI::App* app = parent.add_subcommand(
      "mesh", "Mesh a segmented volume (or a closed surface) into a layered tet mesh");
  app->add_option("input", args->input,
                  "label volume (.nii .nii.gz .inr .inr.gz .mhd .mha) or closed surface "
                  "(.obj .stl .off .ply)")
      ->required();
  app->add_option("-o,--output", args->output,
                  "tet mesh to write; the format follows the extension (.msh .vtk .vtu .mesh .node)")
      ->required();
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
  app->add_option("--format", args->format,
                  "output variant, e.g. msh22-ascii, msh41-binary, vtk-ascii, vtu-ascii, "
                  "vtu-appended-zlib");
  app->add_flag("--check", args->check, "run the checker on the mesh and print its report");
  return {app, [args] { return runMesh(*args); }};
}

}  // namespace tetlod::cli
