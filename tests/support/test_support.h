// Shared helpers for every tetlod test executable.
#pragma once

#include <cstdint>
#include <random>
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
/// `text` with the first occurrence of `from` replaced by `to`; fails the current Catch2 test
/// when `from` does not occur (so that a fixture edit cannot silently do nothing).
std::string replacedOnce(std::string text, const std::string& from, const std::string& to);
/// A copy of `bytes` (not empty) with 1 + trial % 4 bytes at random places overwritten: with
/// random values on odd trials, with values drawn from `interesting` on even ones (seeded
/// corruption tests of the readers).
std::vector<uint8_t> corruptedCopy(const std::vector<uint8_t>& bytes, int trial, std::mt19937& rng,
                                   const std::vector<uint8_t>& interesting);

}  // namespace tetlod::test
