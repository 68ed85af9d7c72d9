// `tetlod mesh`: a segmented volume (or a closed surface) becomes a layered tet mesh file.
#include <cstdio>
#include <optional>

#include "commands.h"
#include "mesh_input.h"
#include "tetlod/io/tet_mesh_io.h"
#include "tetlod/lod/mesh_check.h"
#include "tetlod/lod/voxel_mesher.h"

namespace tetlod::cli {

namespace {

struct MeshArgs {
  std::string input;
  std::string output;
  MeshInputArgs mesh;
  std::string format;
  bool check = false;
};

int runMesh(const MeshArgs& args) {
  const std::string cmd = "mesh";
  auto format = outputFormat(args.format, args.output);
  if (!format) return reportError(cmd, format.status());
  double t_read = 0;  // seconds spent reading (and voxelizing) the input
  auto result = meshInput(args.input, args.mesh, /*verbose=*/true, &t_read);
  if (!result) return reportError(cmd, result.status());
  const double t_mesh = result->stats.preprocess_seconds + result->stats.meshing_seconds;

  const lod::VoxelMeshStats& s = result->stats;
  const lod::TetMesh& mesh = result->mesh;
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

  Status written = io::writeTetMesh(args.output, mesh, *format);
  if (!written.isOk()) return reportError(cmd, written);
  std::printf("wrote      %s (%s, %s bytes)\n", args.output.c_str(),
              io::tetMeshFormatName(*format),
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
  addMeshInputOptions(app, &args->mesh);
  app->add_option("--format", args->format,
                  "output variant, e.g. msh22-ascii, msh41-binary, vtk-ascii, vtu-ascii, "
                  "vtu-appended-zlib");
  app->add_flag("--check", args->check, "run the checker on the mesh and print its report");
  return {app, [args] { return runMesh(*args); }};
}

}  // namespace tetlod::cli
