#include "test_support.h"

#include <dirent.h>
#include <sys/stat.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <stdexcept>

namespace tetlod::test {

namespace {
void removeTree(const std::string& dir) {
  if (DIR* d = opendir(dir.c_str())) {
    while (dirent* e = readdir(d)) {
      std::string name = e->d_name;
      if (name == "." || name == "..") continue;
      std::string p = dir + "/" + name;
      struct stat st;
      if (lstat(p.c_str(), &st) == 0 && S_ISDIR(st.st_mode)) {
        removeTree(p);
      } else {
        unlink(p.c_str());
      }
    }
    closedir(d);
  }
  rmdir(dir.c_str());
}

struct ScratchDir {
  std::string path;
  ScratchDir() {
    const char* tmp = std::getenv("TMPDIR");
    std::string tmpl = std::string(tmp && *tmp ? tmp : "/tmp") + "/tetlod-test-XXXXXX";
    std::vector<char> buf(tmpl.begin(), tmpl.end());
    buf.push_back('\0');
    if (!mkdtemp(buf.data())) throw std::runtime_error("cannot create scratch directory");
    path = buf.data();
  }
  ~ScratchDir() {
    if (!std::getenv("TETLOD_KEEP_SCRATCH")) removeTree(path);
  }
};
}  // namespace

const std::string& scratchDir() {
  static ScratchDir dir;
  return dir.path;
}

std::string scratchPath(const std::string& name) { return scratchDir() + "/" + name; }

std::string dataPath(const std::string& name) { return std::string(TETLOD_TEST_DATA_DIR) + "/" + name; }

std::string fetchedDataPath(const std::string& name) {
  std::string p = std::string(TETLOD_SOURCE_DIR) + "/data/" + name;
  return fileExists(p) ? p : std::string();
}

void writeBytes(const std::string& path, const std::vector<uint8_t>& bytes) {
  std::ofstream f(path, std::ios::binary);
  f.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
  if (!f) throw std::runtime_error("cannot write " + path);
}

void writeText(const std::string& path, const std::string& text) {
  writeBytes(path, std::vector<uint8_t>(text.begin(), text.end()));
}

std::vector<uint8_t> readBytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

bool fileExists(const std::string& path) {
  struct stat st;
  return stat(path.c_str(), &st) == 0;
}

std::vector<std::string> listDir(const std::string& dir) {
  std::vector<std::string> names;
  if (DIR* d = opendir(dir.c_str())) {
    while (dirent* e = readdir(d)) {
      std::string name = e->d_name;
      if (name != "." && name != "..") names.push_back(name);
    }
    closedir(d);
  }
  return names;
}

std::string replacedOnce(std::string text, const std::string& from, const std::string& to) {
  size_t at = text.find(from);
  REQUIRE(at != std::string::npos);
  return text.replace(at, from.size(), to);
}

std::vector<uint8_t> corruptedCopy(const std::vector<uint8_t>& bytes, int trial, std::mt19937& rng,
                                   const std::vector<uint8_t>& interesting) {
  std::uniform_int_distribution<size_t> pos(0, bytes.size() - 1);
  std::uniform_int_distribution<int> byte(0, 255);
  std::vector<uint8_t> b = bytes;
  int edits = 1 + trial % 4;
  for (int e = 0; e < edits; ++e) {
    b[pos(rng)] =
        trial % 2 ? uint8_t(byte(rng)) : interesting[size_t(byte(rng)) % interesting.size()];
  }
  return b;
}

}  // namespace tetlod::test
