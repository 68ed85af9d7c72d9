// The tetlod CLI's subcommands. Each registers itself as a subcommand of the app and returns
// what to run when it is the one chosen: the exit status is 0 on success, 1 for a negative
// verdict (an invalid mesh for `check`), 2 for an error (one line on stderr).
#pragma once

#include <CLI/CLI.hpp>
#include <cstddef>
#include <functional>
#include <string>

#include "tetlod/io/tet_mesh_io.h"
#include "tetlod/lod/status.h"

namespace tetlod::cli {

constexpr int kExitOk = 0;
constexpr int kExitInvalid = 1;
constexpr int kExitError = 2;

struct Command {
  CLI::App* app;             ///< the subcommand, owned by the parent app
  std::function<int()> run;  ///< runs it after a successful parse
};

Command addMeshCommand(CLI::App& parent);
Command addCheckCommand(CLI::App& parent);
Command addConvertCommand(CLI::App& parent);
Command addSimplifyCommand(CLI::App& parent);
Command addTableCommand(CLI::App& parent);

/// Prints "tetlod <command>: <message>" on stderr and returns kExitError.
int reportError(const std::string& command, const Status& status);
int reportError(const std::string& command, const std::string& message);

/// The tet mesh format to write `path` in: `--format NAME` when `name` is not empty, else the
/// one of the path's extension. kInvalidArgument naming the name or the path otherwise.
StatusOr<io::TetMeshFormat> outputFormat(const std::string& name, const std::string& path);

/// True when the path names a surface format (.obj .stl .off .ply).
bool isSurfacePath(const std::string& path);
/// True when the path names a label volume format (.nii[.gz] .inr[.gz] .mhd .mha).
bool isVolumePath(const std::string& path);
/// 1234567 -> "1 234 567".
std::string groupDigits(size_t value);
/// Size of a file in bytes, or 0.
size_t fileSize(const std::string& path);
/// Seconds since an arbitrary start (steady clock).
double nowSeconds();

}  // namespace tetlod::cli
