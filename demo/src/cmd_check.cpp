// `tetlod check`: the checker's report of a tet mesh file; exit 0 when valid, 1 when not.
#include <cstdio>

#include "commands.h"
#include "tetlod/io/report_json.h"
#include "tetlod/io/tet_mesh_io.h"
#include "tetlod/lod/mesh_check.h"

namespace tetlod::cli {

namespace {
struct CheckArgs {
  std::string input;
  bool json = false;
  double plane_tolerance = -1.0;
  size_t max_listed = 8;
};

int runCheck(const CheckArgs& args) {
  auto mesh = io::readTetMesh(args.input);
  if (!mesh) return reportError("check", mesh.status());
  lod::CheckOptions options;
  options.plane_tolerance = args.plane_tolerance;
  options.max_listed = args.max_listed;
  lod::MeshReport report = lod::checkTetMesh(*mesh, options);
  if (args.json) {
    std::printf("%s\n", io::meshReportToJson(report).c_str());
  } else {
    std::printf("File\n  path:                   %s\n%s", args.input.c_str(),
                lod::formatMeshReport(report).c_str());
  }
  return report.valid() ? kExitOk : kExitInvalid;
}
}  // namespace

Command addCheckCommand(CLI::App& parent) {
  auto args = std::make_shared<CheckArgs>();
  CLI::App* app = parent.add_subcommand(
      "check", "Check a tet mesh: validity, boundary, topology, layers and quality "
               "(exit 0 when valid, 1 when not, 2 on error)");
  app->add_option("mesh", args->input, "tet mesh (.msh .vtk .vtu .mesh .node/.ele)")->required();
  app->add_flag("--json", args->json, "print the report as JSON");
  app->add_option("--plane-tolerance", args->plane_tolerance,
                  "vertices within this z distance (mm) share a plane (default: 1e-6 of the "
                  "bounding-box diagonal)");
  app->add_option("--max-listed", args->max_listed,
                  "offending elements listed per problem")->check(CLI::Range(0, 1000000));
  return {app, [args] { return runCheck(*args); }};
}

}  // namespace tetlod::cli
