// Shared helpers for every tetlod test executable.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace tetlod::test {

/// A fresh empty directory for this test process (under $TMPDIR or /tmp), removed at exit.
const std::string& scratchDir();
/// scratchDir() + "/" + name.
std::string scratchPath(const std::string& name);
/// Path of a file in tests/data/.
std::string dataPath(const std::string& name);
/// Path of a file in the fetched data/ folder (scripts/setup), or "" when it is not there.
std::string fetchedDataPath(const std::string& name);
/// Writes bytes / text to a file (test fixtures; not atomic).
void writeBytes(const std::string& path, const std::vector<uint8_t>& bytes);
void writeText(const std::string& path, const std::string& text);
std::vector<uint8_t> readBytes(const std::string& path);
bool fileExists(const std::string& path);
/// Files in `dir` whose name starts with `prefix` (to find leftover temporary files).
std::vector<std::string> listDir(const std::string& dir);

}  // namespace tetlod::test
