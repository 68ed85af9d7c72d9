// tetlod command-line tool: one binary, one subcommand per job.
#if defined(__GLIBC__) || defined(__linux__)
#include <malloc.h>
#endif

#include <vector>

#include "commands.h"

int main(int argc, char** argv) {
#ifdef M_MMAP_THRESHOLD
  // Buffers of 128 KiB and more are mapped, so that freeing one gives its memory back. glibc's
  // default threshold slides up to 32 MiB after the first large free, and the search's many
  // level-sized buffers then stay in the heap: on the liver at 2 x 2 x 2 the peak was a third
  // higher.
  mallopt(M_MMAP_THRESHOLD, 128 * 1024);
#endif
  CLI::App app{"tetlod: layered tetrahedral levels of detail for surgical simulation"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("tetlod ") + TETLOD_VERSION);
  // Bad arguments get one clear line, whatever CLI11 found wrong.
  app.failure_message([](const CLI::App* failed, const CLI::Error& e) {
    std::string where = "tetlod";
    if (failed && failed->get_parent()) where += " " + failed->get_name();
    return where + ": " + e.what() + " (see " + where + " --help)\n";
  });

  std::vector<tetlod::cli::Command> commands = {
      tetlod::cli::addMeshCommand(app),
      tetlod::cli::addCheckCommand(app),
      tetlod::cli::addConvertCommand(app),
      tetlod::cli::addSimplifyCommand(app),
      tetlod::cli::addTableCommand(app),
  };

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? tetlod::cli::kExitOk : tetlod::cli::kExitError;
  }
  for (auto& command : commands) {
    if (command.app->parsed()) return command.run();
  }
  return tetlod::cli::kExitError;
}
