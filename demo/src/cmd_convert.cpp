// `tetlod convert`: tet mesh to tet mesh, or label volume to label volume, by extension.
#include <cstdio>

#include "commands.h"
#include "tetlod/io/tet_mesh_io.h"
#include "tetlod/io/volume_io.h"

namespace tetlod::cli {

namespace {
struct ConvertArgs {
  std::string input;
  std::string output;
  std::string format;
};

int runConvert(const ConvertArgs& args) {
  const std::string cmd = "convert";
  if (isVolumePath(args.input) || isVolumePath(args.output)) {
    if (!isVolumePath(args.input) || !isVolumePath(args.output)) {
      return reportError(cmd, "cannot convert between a volume and a mesh (" + args.input +
                                  " -> " + args.output + "); use `tetlod mesh` to mesh a volume");
    }
    if (!args.format.empty()) return reportError(cmd, "--format applies to tet meshes only");
    auto volume = io::readLabelVolume(args.input);
    if (!volume) return reportError(cmd, volume.status());
    Status s = io::writeLabelVolume(args.output, *volume);
    if (!s.isOk()) return reportError(cmd, s);
    std::printf("wrote %s (%lld x %lld x %lld %s)\n", args.output.c_str(),
                (long long)volume->dims[0], (long long)volume->dims[1],
                (long long)volume->dims[2], lod::voxelTypeName(volume->type));
    return kExitOk;
  }
  auto format = outputFormat(args.format, args.output);
  if (!format) return reportError(cmd, format.status());
  auto mesh = io::readTetMesh(args.input);
  if (!mesh) return reportError(cmd, mesh.status());
  Status s = io::writeTetMesh(args.output, *mesh, *format);
  if (!s.isOk()) return reportError(cmd, s);
  std::printf("wrote %s (%s: %s vertices, %s tets)\n", args.output.c_str(),
              io::tetMeshFormatName(*format),
              groupDigits(mesh->vertexCount()).c_str(), groupDigits(mesh->tetCount()).c_str());
  return kExitOk;
}
}  // namespace

Command addConvertCommand(CLI::App& parent) {
  auto args = std::make_shared<ConvertArgs>();
  CLI::App* app = parent.add_subcommand(
      "convert", "Convert a tet mesh (or a label volume) to another format, by extension");
  app->add_option("input", args->input, "tet mesh or label volume to read")->required();
  app->add_option("output", args->output, "file to write; its extension picks the format")
      ->required();
  app->add_option("--format", args->format,
                  "mesh output variant, e.g. msh22-ascii, msh41-binary, vtk-ascii, vtu-base64");
  return {app, [args] { return runConvert(*args); }};
}

}  // namespace tetlod::cli
