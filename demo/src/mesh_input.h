// The inputs `tetlod mesh` meshes (a label volume or a closed surface) and their options, shared
// by every command that accepts them (`mesh`, `simplify`, `table`).
#pragma once

#include <CLI/CLI.hpp>
#include <optional>
#include <string>

#include "tetlod/lod/status.h"
#include "tetlod/lod/tet_mesh.h"
#include "tetlod/lod/voxel_mesher.h"

namespace tetlod::cli {

/// Options that choose and prepare the voxels of a volume (or voxelize a surface).
struct MeshInputArgs {
  std::string labels;
  std::optional<double> threshold;
  std::string downsample;
  bool largest_component = false;
  bool keep_cavities = false;
  bool no_repair = false;
  std::optional<double> slice_spacing;
  std::optional<double> voxel_size;
};

/// Registers --label, --threshold, --downsample, --largest-component, --keep-cavities,
/// --no-repair, --slice-spacing and --voxel-size on `app`.
void addMeshInputOptions(CLI::App* app, MeshInputArgs* args);

/// Meshes the volume or surface `path` with `args` (the voxel mesher). When `verbose`, prints
/// the lines `tetlod mesh` prints (input, selection, downsample, repair, components, cavities).
/// `read_seconds` receives the time spent reading (and voxelizing). Errors name `path`.
StatusOr<lod::VoxelMeshResult> meshInput(const std::string& path, const MeshInputArgs& args,
                                         bool verbose, double* read_seconds = nullptr);

/// A layered tet mesh for the simplifier: a tet mesh file as it is, or a volume or surface
/// meshed by meshInput. Prints one summary line when `verbose`.
StatusOr<lod::TetMesh> loadLayeredInput(const std::string& path, const MeshInputArgs& args,
                                        bool verbose);

/// "%.4g" of a length in mm.
std::string formatMm(double v);

}  // namespace tetlod::cli
