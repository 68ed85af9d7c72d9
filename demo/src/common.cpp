#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cstdio>

#include "commands.h"

namespace tetlod::cli {

int reportError(const std::string& command, const Status& status) {
  return reportError(command, status.message());
}

int reportError(const std::string& command, const std::string& message) {
  std::fprintf(stderr, "tetlod %s: %s\n", command.c_str(), message.c_str());
  return kExitError;
}

namespace {
bool endsWithAny(const std::string& path, std::initializer_list<const char*> exts) {
  std::string lower = path;
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char c) { return char(std::tolower(c)); });
  for (const char* ext : exts) {
    size_t n = std::char_traits<char>::length(ext);
    if (lower.size() >= n && lower.compare(lower.size() - n, n, ext) == 0) return true;
  }
  return false;
}
}  // namespace

StatusOr<io::TetMeshFormat> outputFormat(const std::string& name, const std::string& path) {
  if (!name.empty()) {
    auto format = io::tetMeshFormatFromName(name);
    if (!format) return Status(StatusCode::kInvalidArgument, "unknown --format '" + name + "'");
    return *format;
  }
  auto format = io::tetMeshFormatForPath(path);
  if (!format)
    return Status(StatusCode::kInvalidArgument,
                  path + ": unknown mesh extension (use .msh, .vtk, .vtu, .mesh or .node)");
  return *format;
}

bool isSurfacePath(const std::string& path) {
  return endsWithAny(path, {".obj", ".stl", ".off", ".ply"});
}

bool isVolumePath(const std::string& path) {
  return endsWithAny(path, {".nii", ".nii.gz", ".inr", ".inr.gz", ".mhd", ".mha"});
}

std::string groupDigits(size_t value) {
  std::string digits = std::to_string(value);
  std::string out;
  for (size_t i = 0; i < digits.size(); ++i) {
    if (i > 0 && (digits.size() - i) % 3 == 0) out += ' ';
    out += digits[i];
  }
  return out;
}

size_t fileSize(const std::string& path) {
  struct stat st;
  return stat(path.c_str(), &st) == 0 ? size_t(st.st_size) : 0;
}

double nowSeconds() {
  using clock = std::chrono::steady_clock;
  return std::chrono::duration<double>(clock::now().time_since_epoch()).count();
}

}  // namespace tetlod::cli
