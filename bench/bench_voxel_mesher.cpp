// Benchmark of the voxel mesher on the segmented liver CT (data/liver.inr.gz, label 255, largest
// component) at the downsampling factors of DATA.md: counts, meshing speed and peak memory.
//
// Each case runs in a fresh child process (fork), so the peaks are separate. In the child the
// volume is read and the label selected, the volume freed, and then the peak resident set is
// reset (writing "5" to /proc/self/clear_refs resets VmHWM to the current RSS), so "peak" is the
// high-water mark while meshVoxels runs: the caller's mask, the mesher's working mask, its
// scratch and the produced mesh. "load peak" is the high-water mark before the reset (reading
// and inflating the file). On Linux the reset also resets ru_maxrss, so VmHWM is read directly.
//
// Usage: bench_voxel_mesher [path/to/liver.inr.gz]
#include <malloc.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "tetlod/io/volume_io.h"
#include "tetlod/lod/voxel_mesher.h"

namespace {

using namespace tetlod;

struct CaseResult {
  int ok = 0;
  char error[512] = {0};
  size_t voxels = 0, vertices = 0, tets = 0, layers = 0;
  size_t input_voxels = 0, blocks_filled = 0, voxels_added = 0, components = 0;
  double preprocess_s = 0, meshing_s = 0, total_s = 0;
  double cpu_s = 0;             // user + system CPU time of the meshVoxels call
  double meshing_cpu_s = 0;     // CPU time of the meshing step
  double peak_mib = 0;          // VmHWM during meshVoxels (after the reset)
  double load_peak_mib = 0;     // VmHWM of the child after reading and selecting
  double baseline_mib = 0;      // RSS just before meshVoxels
  int hwm_reset = 0;            // 1 when clear_refs worked
};

// VmHWM or VmRSS from /proc/self/status, in MiB (-1 when unavailable).
double procStatusMiB(const char* key) {
  std::ifstream in("/proc/self/status");
  std::string line;
  const size_t n = std::strlen(key);
  while (std::getline(in, line)) {
    if (line.compare(0, n, key) == 0 && line.size() > n && line[n] == ':') {
      return std::stod(line.substr(n + 1)) / 1024.0;  // kB
    }
  }
  return -1;
}

bool resetPeak() {
  std::ofstream out("/proc/self/clear_refs");
  if (!out) return false;
  out << "5";
  out.close();
  return bool(out);
}

double cpuSeconds() {
  struct rusage usage;
  getrusage(RUSAGE_SELF, &usage);
  return double(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
         1e-6 * double(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
}

void fail(CaseResult& r, const std::string& message) {
  std::snprintf(r.error, sizeof(r.error), "%s", message.c_str());
}

CaseResult runCase(const std::string& path, std::array<int, 3> factors) {
  CaseResult r;
  lod::VoxelMask mask;
  {
    StatusOr<lod::LabelVolume> volume = io::readLabelVolume(path);
    if (!volume) {
      fail(r, volume.status().toString());
      return r;
    }
    StatusOr<lod::VoxelMask> selected = lod::selectVoxels(*volume, {{255}, std::nullopt});
    if (!selected) {
      fail(r, selected.status().toString());
      return r;
    }
    mask = std::move(selected).value();
  }  // the volume is freed here
  r.load_peak_mib = procStatusMiB("VmHWM");
  malloc_trim(0);  // give the freed volume and inflate buffers back, so the baseline is live data
  r.hwm_reset = resetPeak();
  r.baseline_mib = procStatusMiB("VmRSS");
  lod::VoxelMesherOptions options;
  options.downsample = factors;
  options.largest_component = true;
  const double cpu_start = cpuSeconds();
  const auto start = std::chrono::steady_clock::now();
  StatusOr<lod::VoxelMeshResult> result = lod::meshVoxels(mask, options);
  r.total_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r.cpu_s = cpuSeconds() - cpu_start;
  r.peak_mib = procStatusMiB("VmHWM");
  if (!result) {
    fail(r, result.status().toString());
    return r;
  }
  const lod::VoxelMeshStats& s = result->stats;
  r.ok = 1;
  r.voxels = s.kept_voxels;
  r.vertices = result->mesh.vertexCount();
  r.tets = result->mesh.tetCount();
  r.layers = s.layers;
  r.input_voxels = s.input_voxels;
  r.blocks_filled = s.critical_blocks_filled;
  r.voxels_added = s.manifold_voxels_added;
  r.components = s.components_found;
  r.preprocess_s = s.preprocess_seconds;
  r.meshing_s = s.meshing_seconds;
  r.meshing_cpu_s = s.meshing_cpu_seconds;
  return r;
}

// Runs `runCase` in a child and returns its result through a pipe.
CaseResult runInChild(const std::string& path, std::array<int, 3> factors) {
  CaseResult r;
  int fds[2];
  if (pipe(fds) != 0) {
    fail(r, "pipe() failed");
    return r;
  }
  std::fflush(stdout);
  const pid_t pid = fork();
  if (pid < 0) {
    fail(r, "fork() failed");
    return r;
  }
  if (pid == 0) {
    close(fds[0]);
    const CaseResult child = runCase(path, factors);
    const char* p = reinterpret_cast<const char*>(&child);
    size_t left = sizeof(child);
    while (left > 0) {
      const ssize_t n = write(fds[1], p, left);
      if (n <= 0) break;
      p += n;
      left -= size_t(n);
    }
    close(fds[1]);
    _exit(0);
  }
  close(fds[1]);
  char* p = reinterpret_cast<char*>(&r);
  size_t got = 0;
  while (got < sizeof(r)) {
    const ssize_t n = read(fds[0], p + got, sizeof(r) - got);
    if (n <= 0) break;
    got += size_t(n);
  }
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  if (got != sizeof(r)) {
    r = CaseResult();
    fail(r, "the child process died (status " + std::to_string(status) + ")");
  }
  return r;
}

std::string defaultPath() {
  std::string here = __FILE__;  // <source>/bench/bench_voxel_mesher.cpp
  const size_t slash = here.rfind('/');
  here = slash == std::string::npos ? "." : here.substr(0, slash);
  return here + "/../data/liver.inr.gz";
}

}  // namespace

int main(int argc, char** argv) {
  const std::string path = argc > 1 ? argv[1] : defaultPath();
  const std::array<int, 3> cases[] = {{12, 12, 5}, {4, 4, 5}, {2, 2, 2}, {1, 1, 1}};
  std::printf("voxel mesher on %s, label 255, largest component, 1 thread\n\n", path.c_str());
  std::printf(
      "| factors | voxels | vertices | tets | layers | repair blocks (voxels) | preprocess (s) "
      "| meshing wall / CPU (s) | M tets/s (wall / CPU) | total wall / CPU (s) | baseline (MiB) | peak (MiB) "
      "| load peak (MiB) | mesh (MiB) | peak/mesh | (peak - baseline)/mesh | tets/s total (M) |\n");
  std::printf("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  int failures = 0;
  bool reset_ok = true;
  for (const auto& f : cases) {
    const CaseResult r = runInChild(path, f);
    if (!r.ok) {
      std::printf("| %d x %d x %d | error: %s |\n", f[0], f[1], f[2], r.error);
      ++failures;
      continue;
    }
    reset_ok = reset_ok && r.hwm_reset;
    const double mesh_mib = (12.0 * double(r.vertices) + 16.0 * double(r.tets)) / 1048576.0;
    std::printf(
        "| %d x %d x %d | %zu | %zu | %zu | %zu | %zu (%zu) | %.3f | %.3f / %.3f | %.1f / %.1f | %.3f / %.3f "
        "| %.1f | %.1f | %.1f | %.1f | %.2f | %.2f | %.1f |\n",
        f[0], f[1], f[2], r.voxels, r.vertices, r.tets, r.layers, r.blocks_filled,
        r.voxels_added, r.preprocess_s, r.meshing_s, r.meshing_cpu_s,
        r.meshing_s > 0 ? double(r.tets) / r.meshing_s / 1e6 : 0.0,
        r.meshing_cpu_s > 0 ? double(r.tets) / r.meshing_cpu_s / 1e6 : 0.0, r.total_s, r.cpu_s,
        r.baseline_mib, r.peak_mib,
        r.load_peak_mib, mesh_mib, r.peak_mib / mesh_mib, (r.peak_mib - r.baseline_mib) / mesh_mib,
        r.total_s > 0 ? double(r.tets) / r.total_s / 1e6 : 0.0);
    std::fflush(stdout);
  }
  std::printf(
      "\nbaseline: RSS just before meshVoxels (the input mask alive); peak: VmHWM while meshVoxels runs (reset via /proc/self/clear_refs%s), including the "
      "caller's input mask; load peak: VmHWM after reading the file and selecting the label, before the reset; "
      "mesh: 12 B/vertex + 16 B/tet; (peak - baseline)/mesh: what meshVoxels needs beyond its input, "
      "per byte of output (target < 2); tets/s total: tets / (preprocess + meshing) on one thread "
      "(target >= 10 M).\n",
      reset_ok ? "" : " FAILED: peak includes loading");
  return failures == 0 ? 0 : 1;
}
