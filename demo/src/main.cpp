// tetlod command-line tool (subcommands are added as the library grows).
#include <CLI/CLI.hpp>

int main(int argc, char** argv) {
  CLI::App app{"tetlod: layered tetrahedral levels of detail for surgical simulation"};
  app.require_subcommand(1);
  CLI11_PARSE(app, argc, argv);
  return 0;
}
