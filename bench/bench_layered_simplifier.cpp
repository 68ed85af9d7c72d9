// Benchmark of the layered simplifier (Hong, Yan, Shi 2000) on the segmented liver CT
// (data/liver.inr.gz, label 255, largest component) at 12x12x5, 4x4x5 and 2x2x2, at the rates of
// the paper's Table 1, side by side with VTK's vtkUnstructuredGridQuadricDecimation
// (bench/peers/vtk_decimate.py, python3-vtk9) on the same inputs and rates.
//
// Ours: each case runs in a fresh child process (fork; --in-process runs it in the bench's own
// process, for a heap profiler that does not follow forks). The input is meshed, then for each rate
// the peak resident set is reset (/proc/self/clear_refs) and simplifyLayeredInPlace runs; "peak" is
// the high-water mark above the RSS before the call, compared with the input mesh and the level;
// "heap peak" is the most bytes held through operator new during the call above those held before
// it (counted by this binary's replacement of the global operator new and delete: exact and the
// same from run to run, where the resident set also holds memory freed but not returned).
// "build" is the final level's construction (thinning, core, hole filling, conformity) and
// "total" includes the budget search and the level's checks and Hausdorff distance; input tets/s
// are N0 / total and N0 / (surface simplification + build) (target >= 1 M per core, one thread).
//
// VTK: the input is written as .vtu, the peer decimates it at the same target reduction with its
// default boundary weight and with 0.1, and its output is checked with our checker and measured
// with the same Hausdorff distance. Inputs above --peer-max-tets (default 300 000) are skipped
// for VTK (it is much slower).
//
// Usage: bench_layered_simplifier [--liver PATH] [--peer-max-tets N] [--no-peer]
//        [--cases 12x12x5,4x4x5] [--rates 0.9,0.99] [--extra-slabs N] [--plane-rebuilds N]
//        [--scale MM]
//        [--layering collapses|sections|collapses-only] [--default-malloc]
// Like the tetlod CLI, the bench sets glibc's mmap threshold to 128 KiB (mallopt) so that large
// buffers go back to the system when freed; --default-malloc keeps glibc's sliding threshold,
// under which freed buffers stay in the heap and the peak resident set grows by the retained
// memory.
// --scale MM: the levels built at that core spacing (no budget search; the plane choice's
// rebuilds remain): the tet count is then not held to the budget; for the memory growth from
// 237 k to 2.4 M input tets in one run.
#include <malloc.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <new>
#include <optional>
#include <string>
#include <vector>

#include "tetlod/io/tet_mesh_io.h"
#include "tetlod/io/volume_io.h"
#include "tetlod/lod/mesh_check.h"
#include "tetlod/lod/simplify_layered.h"
#include "tetlod/lod/surface_distance.h"
#include "tetlod/lod/voxel_mesher.h"

namespace {

// Bytes held through the global operator new (malloc_usable_size of each block), and their most
// since the last resetHeapPeak.
std::atomic<size_t> g_heap_live{0}, g_heap_peak{0};

void noteAllocation(void* p) {
  if (p == nullptr) return;
  const size_t n = malloc_usable_size(p);
  const size_t live = g_heap_live.fetch_add(n, std::memory_order_relaxed) + n;
  size_t peak = g_heap_peak.load(std::memory_order_relaxed);
  while (live > peak && !g_heap_peak.compare_exchange_weak(peak, live, std::memory_order_relaxed)) {
  }
}

void noteRelease(void* p) {
  if (p != nullptr) g_heap_live.fetch_sub(malloc_usable_size(p), std::memory_order_relaxed);
}

size_t resetHeapPeak() {
  const size_t live = g_heap_live.load();
  g_heap_peak.store(live);
  return live;
}

}  // namespace

void* operator new(size_t n) {
  void* p = std::malloc(n == 0 ? 1 : n);
  if (p == nullptr) throw std::bad_alloc();
  noteAllocation(p);
  return p;
}
void* operator new[](size_t n) {
  return operator new(n);
}
void* operator new(size_t n, const std::nothrow_t&) noexcept {
  void* p = std::malloc(n == 0 ? 1 : n);
  noteAllocation(p);
  return p;
}
void* operator new[](size_t n, const std::nothrow_t& tag) noexcept {
  return operator new(n, tag);
}
void operator delete(void* p) noexcept {
  noteRelease(p);
  std::free(p);
}
void operator delete[](void* p) noexcept {
  operator delete(p);
}
void operator delete(void* p, size_t) noexcept {
  operator delete(p);
}
void operator delete[](void* p, size_t) noexcept {
  operator delete(p);
}
void operator delete(void* p, const std::nothrow_t&) noexcept {
  operator delete(p);
}
void operator delete[](void* p, const std::nothrow_t&) noexcept {
  operator delete(p);
}

namespace {

using namespace tetlod;

constexpr int kRateCount = 5;  // at most this many rates per run
// The rates run (--rates), by default those of the paper's Table 1.
std::vector<double> g_rates = {0.5, 0.75, 0.9, 0.95, 0.99};
// Slabs tried beyond the paper's (--extra-slabs; LayeredSimplifyOptions::extra_slabs).
size_t g_extra_slabs = lod::LayeredSimplifyOptions{}.extra_slabs;
// Rebuilds of the plane choice (--plane-rebuilds; LayeredSimplifyOptions::plane_refinements).
int g_plane_rebuilds = lod::LayeredSimplifyOptions{}.plane_refinements;
// --search (LayeredSimplifyOptions::search); an explicit --extra-slabs or --plane-rebuilds
// without it means full, as in the CLI.
lod::SearchEffort g_search = lod::SearchEffort::kAuto;
bool g_search_given = false, g_counts_given = false;
// A fixed core spacing in mm (--scale): one build per rate instead of the budget search, for
// the memory growth with the input's size (the search repeats builds; it adds time, not input).
double g_scale = -1.0;
// How the slabs lose their intermediate planes (--layering; LayeredSimplifyOptions::layering).
lod::SlabLayering g_layering = lod::LayeredSimplifyOptions{}.layering;
bool g_default_malloc = false;  // --default-malloc: keep glibc's sliding mmap threshold
bool g_in_process = false;      // --in-process: no child processes (for heap profilers)
const char* layeringName(lod::SlabLayering l) {
  return l == lod::SlabLayering::kCollapses  ? "collapses"
         : l == lod::SlabLayering::kSections ? "sections"
                                             : "collapses-only";
}

struct RateResult {
  int ok = 0;
  char error[400] = {0};
  size_t layers = 0, vertices = 0, tets = 0;
  double target = 0, volume_error = 0, hausdorff_pct = 0, dihedral_min = 0;
  double total_s = 0, build_s = 0, surface_s = 0, unlayered_s = 0, conform_s = 0, fit_s = 0,
         smooth_s = 0;
  double peak_over_baseline_mib = 0, heap_peak_mib = 0, level_mib = 0, slab_mib = 0;
  size_t slab_tets = 0;  // the largest input slab the search extracted
  size_t fallbacks = 0, splits = 0, steiner = 0;
  size_t layered = 0, unlayered = 0;  // slabs layered over the search, and those that failed
  size_t levels_built = 0;
  bool search_reduced = false;
  size_t from_sections = 0;           // slabs of the level built from their two sections
  size_t below5 = 0;  // tets with a dihedral angle below 5 degrees
};

struct CaseResult {
  int ok = 0;
  char error[400] = {0};
  size_t input_tets = 0, input_vertices = 0, input_layers = 0;
  double input_mib = 0, baseline_mib = 0;
  RateResult rates[kRateCount];
};

double procStatusMiB(const char* key) {
  std::ifstream in("/proc/self/status");
  std::string line;
  const size_t n = std::strlen(key);
  while (std::getline(in, line))
    if (line.compare(0, n, key) == 0 && line.size() > n && line[n] == ':')
      return std::stod(line.substr(n + 1)) / 1024.0;
  return -1;
}

bool resetPeak() {
  std::ofstream out("/proc/self/clear_refs");
  if (!out) return false;
  out << "5";
  out.close();
  return bool(out);
}

double meshMiB(const lod::TetMesh& m) {
  return (12.0 * double(m.vertexCount()) + 20.0 * double(m.tetCount())) / 1048576.0;
}

StatusOr<lod::TetMesh> meshLiver(const std::string& path, std::array<int, 3> f) {
  auto volume = io::readLabelVolume(path);
  if (!volume) return volume.status();
  lod::VoxelMesherOptions options;
  options.downsample = f;
  options.largest_component = true;
  auto voxels = lod::meshLabelVolume(*volume, {{255}, std::nullopt}, options);
  if (!voxels) return voxels.status();
  return std::move(voxels->mesh);
}

CaseResult runCase(const std::string& path, std::array<int, 3> f) {
  CaseResult r;
  auto mesh = meshLiver(path, f);
  if (!mesh) {
    std::snprintf(r.error, sizeof r.error, "%s", mesh.status().toString().c_str());
    return r;
  }
  malloc_trim(0);
  r.ok = 1;
  r.input_tets = mesh->tetCount();
  r.input_vertices = mesh->vertexCount();
  r.input_mib = meshMiB(*mesh);
  lod::CheckOptions quick;
  quick.quality = false;
  r.input_layers = lod::checkTetMesh(*mesh, quick).layers.tets_per_layer.size();
  for (int i = 0; i < int(g_rates.size()); ++i) {
    RateResult& rr = r.rates[i];
    malloc_trim(0);
    resetPeak();
    const double baseline = procStatusMiB("VmRSS");
    r.baseline_mib = baseline;
    const size_t heap_before = resetHeapPeak();
    lod::LayeredSimplifyOptions options;
    options.rate = g_rates[size_t(i)];
    options.threads = 1;  // the per-core throughput
    options.extra_slabs = g_extra_slabs;
    options.plane_refinements = g_plane_rebuilds;
    options.search = g_search;
    options.fixed_scale = g_scale;
    options.layering = g_layering;
    auto level = lod::simplifyLayeredInPlace(*mesh, options);
    const double peak = procStatusMiB("VmHWM");
    const double heap_peak = double(g_heap_peak.load() - heap_before) / (1024.0 * 1024.0);
    if (!level) {
      std::snprintf(rr.error, sizeof rr.error, "%s", level.status().toString().c_str());
      continue;
    }
    const lod::LevelReport& rep = level->report;
    rr.ok = 1;
    rr.layers = rep.layers;
    rr.vertices = rep.vertices;
    rr.tets = rep.tets;
    rr.target = rep.target_tets;
    rr.volume_error = rep.volume_error;
    rr.hausdorff_pct = rep.hausdorff_percent;
    rr.dihedral_min = rep.dihedral_min;
    rr.below5 = rep.tets_below[1];
    rr.total_s = rep.seconds;
    rr.build_s = rep.build_seconds;
    rr.surface_s = rep.layering_seconds;
    rr.unlayered_s = rep.unlayered_seconds;
    rr.unlayered = rep.unlayered_slabs;
    rr.from_sections = rep.surface.sections.slabs;
    rr.layered = rep.layered_slabs;
    rr.conform_s = rep.build_times.conformity + rep.build_times.coarsening;
    rr.fit_s = rep.fit_seconds;
    rr.smooth_s = rep.smooth_seconds;
    rr.levels_built = rep.levels_built;
    rr.search_reduced = rep.search_reduced;
    rr.peak_over_baseline_mib = peak - baseline;
    rr.heap_peak_mib = heap_peak;
    rr.level_mib = meshMiB(level->mesh);
    rr.slab_tets = rep.largest_slab_tets;
    rr.slab_mib = double(rep.largest_slab_bytes) / (1024.0 * 1024.0);
    for (const auto& fb : rep.fallbacks) rr.fallbacks += fb.count;
    rr.splits = rep.slab_splits;
    rr.steiner = rep.conformity.steiner_vertices;
  }
  return r;
}

template <class Result, class Fn>
Result inChild(Fn fn) {
  if (g_in_process) return fn();
  Result r;
  int fds[2];
  if (pipe(fds) != 0) return r;
  std::fflush(stdout);
  const pid_t pid = fork();
  if (pid < 0) return r;
  if (pid == 0) {
    close(fds[0]);
    const Result child = fn();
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
    r = Result();
    std::snprintf(r.error, sizeof r.error, "the child process died (status %d)", status);
  }
  return r;
}

std::string sourceDir() {
  std::string here = __FILE__;  // <source>/bench/bench_layered_simplifier.cpp
  const size_t slash = here.rfind('/');
  here = slash == std::string::npos ? "." : here.substr(0, slash);
  return here + "/..";
}

// Runs the VTK peer on `input_vtu` and prints one row per (rate, weight).
void runPeer(const lod::TetMesh& input, const std::string& input_vtu, const std::string& label) {
  const std::string script = sourceDir() + "/bench/peers/vtk_decimate.py";
  for (const char* weight : {"", "0.1"}) {
    for (double rate : g_rates) {
      const std::string out = "/tmp/tetlod_bench_vtk_out.vtu";
      const std::string json = "/tmp/tetlod_bench_vtk.json";
      std::remove(out.c_str());
      std::string cmd = "/usr/bin/python3 '" + script + "' '" + input_vtu + "' '" + out +
                        "' --rate " + std::to_string(rate);
      if (*weight) cmd += std::string(" --boundary-weight ") + weight;
      cmd += " > " + json + " 2>&1";
      const auto start = std::chrono::steady_clock::now();
      const int status = std::system(cmd.c_str());
      const double wall =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      std::string all;
      {
        std::ifstream json_in(json);
        std::string line;
        while (std::getline(json_in, line)) all += line;
      }
      double seconds = wall;
      const size_t at = all.find("\"seconds\":");
      if (at != std::string::npos) seconds = std::atof(all.c_str() + at + 10);
      if (status != 0) {
        std::printf("| %s | VTK%s%s | %g %% | failed: %s |\n", label.c_str(), *weight ? " w=" : "",
                    weight, 100 * rate, all.substr(0, 200).c_str());
        continue;
      }
      auto level = io::readTetMesh(out);
      if (!level) {
        std::printf("| %s | VTK | %g %% | unreadable output: %s |\n", label.c_str(), 100 * rate,
                    level.status().toString().c_str());
        continue;
      }
      const lod::MeshReport rep = lod::checkTetMesh(*level);
      const auto problems = rep.problems();
      const lod::SurfaceDistance d = lod::boundaryDistance(input, *level);
      const lod::MeshReport in = lod::checkTetMesh(input);
      double diag = 0;
      for (int a = 0; a < 3; ++a)
        diag += (in.bbox_max[a] - in.bbox_min[a]) * (in.bbox_max[a] - in.bbox_min[a]);
      diag = std::sqrt(diag);
      std::printf("| %s | VTK%s%s | %g %% | %.0f | %zu | %.1f %% | %s | %.2f %% | %+.2f %% | %.3f |\n",
                  label.c_str(), *weight ? " w=" : "", weight, 100 * rate,
                  (1 - rate) * double(input.tetCount()), level->tetCount(),
                  100.0 * (1.0 - double(level->tetCount()) / double(input.tetCount())),
                  rep.valid() ? "valid" : (problems.empty() ? "invalid" : problems[0].c_str()),
                  100.0 * d.hausdorff / diag,
                  in.tet_volume > 0 ? 100.0 * (rep.tet_volume - in.tet_volume) / in.tet_volume : 0.0,
                  seconds);
      std::fflush(stdout);
    }
  }
}

// A count from 0 to `most` for option `name`; none (after a message on stderr) otherwise.
std::optional<unsigned long long> parseCount(const std::string& name, const char* value,
                                             unsigned long long most) {
  char* end = nullptr;
  const unsigned long long n = std::strtoull(value, &end, 10);
  if (*value == '\0' || *end != '\0' || *value == '-' || n > most) {
    std::fprintf(stderr, "%s: '%s' is not a count from 0 to %llu\n", name.c_str(), value, most);
    return std::nullopt;
  }
  return n;
}

}  // namespace

// Calls parse(item) for each comma-separated item of `list`; false at the first it refuses.
template <typename Parse>
bool forEachItem(const std::string& list, Parse&& parse) {
  size_t at = 0;
  while (at <= list.size()) {
    const size_t comma = std::min(list.find(',', at), list.size());
    if (!parse(list.substr(at, comma - at))) return false;
    at = comma + 1;
  }
  return true;
}

int main(int argc, char** argv) {
  std::string path = sourceDir() + "/data/liver.inr.gz";
  size_t peer_max = 300000;
  bool peer = true;
  std::vector<std::array<int, 3>> cases = {{12, 12, 5}, {4, 4, 5}, {2, 2, 2}};
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--liver" && i + 1 < argc) {
      path = argv[++i];
    } else if (a == "--peer-max-tets" && i + 1 < argc) {
      peer_max = std::strtoull(argv[++i], nullptr, 10);
    } else if (a == "--no-peer") {
      peer = false;
    } else if (a == "--cases" && i + 1 < argc) {
      // A comma-separated list of downsampling factors: 12x12x5,4x4x5
      cases.clear();
      const std::string list = argv[++i];
      if (!forEachItem(list, [&](const std::string& item) {
            std::array<int, 3> f{0, 0, 0};
            if (std::sscanf(item.c_str(), "%dx%dx%d", &f[0], &f[1], &f[2]) != 3 || f[0] < 1 ||
                f[1] < 1 || f[2] < 1)
              return false;
            cases.push_back(f);
            return true;
          })) {
        std::fprintf(stderr, "--cases: '%s' is not a list like 12x12x5,4x4x5\n", list.c_str());
        return 2;
      }
    } else if (a == "--rates" && i + 1 < argc) {
      // A comma-separated list of at most five rates in [0, 1): 0.9,0.99
      g_rates.clear();
      const std::string list = argv[++i];
      if (!forEachItem(list, [&](const std::string& item) {
            char* end = nullptr;
            const double rate = std::strtod(item.c_str(), &end);
            if (item.empty() || *end != '\0' || !(rate >= 0 && rate < 1) ||
                g_rates.size() == size_t(kRateCount))
              return false;
            g_rates.push_back(rate);
            return true;
          })) {
        std::fprintf(stderr, "--rates: '%s' is not a list of at most %d rates in [0, 1)\n",
                     list.c_str(), kRateCount);
        return 2;
      }
    } else if (a == "--extra-slabs" && i + 1 < argc) {
      const auto n = parseCount(a, argv[++i], 64);
      if (!n) return 2;
      g_extra_slabs = size_t(*n);
      g_counts_given = true;
    } else if (a == "--plane-rebuilds" && i + 1 < argc) {
      const auto n = parseCount(a, argv[++i], 16);
      if (!n) return 2;
      g_plane_rebuilds = int(*n);
      g_counts_given = true;
    } else if (a == "--search" && i + 1 < argc) {
      const std::string value = argv[++i];
      g_search_given = true;
      if (value == "auto")
        g_search = lod::SearchEffort::kAuto;
      else if (value == "full")
        g_search = lod::SearchEffort::kFull;
      else if (value == "reduced")
        g_search = lod::SearchEffort::kReduced;
      else {
        std::fprintf(stderr, "--search: '%s' is not auto, full or reduced\n", value.c_str());
        return 2;
      }
    } else if (a == "--scale" && i + 1 < argc) {
      char* end = nullptr;
      const char* value = argv[++i];
      const double scale = std::strtod(value, &end);
      if (*value == '\0' || *end != '\0' || !(scale > 0) || !std::isfinite(scale)) {
        std::fprintf(stderr, "--scale: '%s' is not a positive length in mm\n", value);
        return 2;
      }
      g_scale = scale;
    } else if (a == "--layering" && i + 1 < argc) {
      const std::string value = argv[++i];
      bool known = false;
      for (auto l : {lod::SlabLayering::kCollapses, lod::SlabLayering::kSections,
                     lod::SlabLayering::kCollapsesOnly})
        if (value == layeringName(l)) {
          g_layering = l;
          known = true;
        }
      if (!known) {
        std::fprintf(stderr, "--layering: '%s' is not collapses, sections or collapses-only\n",
                     value.c_str());
        return 2;
      }
    } else if (a == "--default-malloc") {
      g_default_malloc = true;
    } else if (a == "--in-process") {
      g_in_process = true;
    } else {
      std::fprintf(stderr,
                   "usage: bench_layered_simplifier [--liver PATH] [--peer-max-tets N] "
                   "[--no-peer] [--cases 12x12x5,4x4x5] [--rates 0.9,0.99] "
                   "[--extra-slabs N] [--plane-rebuilds N] [--search auto|full|reduced] "
                   "[--scale MM] "
                   "[--layering collapses|sections|collapses-only] [--default-malloc] "
                   "[--in-process]\n");
      return 2;
    }
  }
  if (!g_default_malloc) mallopt(M_MMAP_THRESHOLD, 128 * 1024);
  if (g_counts_given && !g_search_given) g_search = lod::SearchEffort::kFull;
  std::printf(
      "layered simplifier on %s, label 255, largest component, 1 thread, up to %zu slabs "
      "beyond the paper's, up to %d plane rebuilds (search %s), layering by %s, %s",
      path.c_str(), g_extra_slabs, g_plane_rebuilds,
      g_search == lod::SearchEffort::kFull      ? "full"
      : g_search == lod::SearchEffort::kReduced ? "reduced: neither"
                                                : "auto: neither above 1 000 000 input tets",
      layeringName(g_layering),
      g_default_malloc ? "glibc's default malloc"
                       : "glibc's mmap threshold fixed at 128 KiB (as in the CLI)");
  if (g_scale > 0)
    std::printf(", a fixed core spacing of %g mm (no budget search; the plane choice still builds "
                "the level again on the planes its measurements choose: `levels built`)",
                g_scale);
  std::printf("\n\n");
  std::printf(
      "| input | N0 | layers | rate | target | tets | reached | layers out | valid | "
      "Hausdorff | volume | min dihedral | tets < 5° | total (s) | layering (s) | "
      "slabs not layerable / layered | of the layering, theirs (s) | build (s) | "
      "of it conformity + coarsening (s) | levels built | fitting (s) | smoothing (s) | "
      "N0/total (M/s) | N0/(layering+build) (M/s) | peak - base (MiB) | heap peak (MiB) | "
      "input (MiB) | "
      "level (MiB) | largest slab: tets | (MiB) | heap peak / (slab + level) | fallbacks | "
      "splits | level slabs from sections | Steiner | search |\n");
  std::printf(
      "|---|---:|---:|---:|---:|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---"
      ":|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|\n");
  int failures = 0;
  for (const auto& f : cases) {
    const CaseResult r = inChild<CaseResult>([&] { return runCase(path, f); });
    char label[32];
    std::snprintf(label, sizeof label, "%dx%dx%d", f[0], f[1], f[2]);
    if (!r.ok) {
      std::printf("| %s | error: %s |\n", label, r.error);
      ++failures;
      continue;
    }
    for (int i = 0; i < int(g_rates.size()); ++i) {
      const RateResult& rr = r.rates[i];
      if (!rr.ok) {
        std::printf("| %s | %zu | %zu | %g %% | %.0f | error: %s |\n", label, r.input_tets,
                    r.input_layers, 100 * g_rates[size_t(i)], (1 - g_rates[size_t(i)]) * double(r.input_tets),
                    rr.error);
        ++failures;
        continue;
      }
      const double n0 = double(r.input_tets);
      std::printf(
          "| %s | %zu | %zu | %g %% | %.0f | %zu | %.1f %% | %zu | yes | %.2f %% | %+.2f %% | "
          "%.1f | %zu | %.2f | %.2f | %zu / %zu | %.2f | %.2f | %.2f | %zu | %.2f | %.2f | "
          "%.4f | %.4f | %.1f | %.1f | "
          "%.1f | "
          "%.2f | %zu | %.2f | %.1f | %zu | %zu | %zu | %zu | %s |\n",
          label, r.input_tets, r.input_layers, 100 * g_rates[size_t(i)], rr.target, rr.tets,
          100.0 * (1.0 - double(rr.tets) / n0), rr.layers, rr.hausdorff_pct, 100 * rr.volume_error,
          rr.dihedral_min, rr.below5, rr.total_s, rr.surface_s, rr.unlayered, rr.layered,
          rr.unlayered_s, rr.build_s, rr.conform_s, rr.levels_built, rr.fit_s, rr.smooth_s,
          n0 / rr.total_s / 1e6, n0 / (rr.surface_s + rr.build_s) / 1e6, rr.peak_over_baseline_mib,
          rr.heap_peak_mib, r.input_mib, rr.level_mib, rr.slab_tets, rr.slab_mib,
          rr.heap_peak_mib / (rr.slab_mib + rr.level_mib), rr.fallbacks, rr.splits,
          rr.from_sections, rr.steiner, rr.search_reduced ? "reduced" : "full");
      std::fflush(stdout);
    }
  }
  if (peer) {
    std::printf("\nVTK vtkUnstructuredGridQuadricDecimation on the same inputs (default boundary "
                "weight, and 0.1), checked and measured by tetlod:\n\n");
    std::printf("| input | method | rate | target | tets | reached | validity | Hausdorff | volume | seconds |\n");
    std::printf("|---|---|---:|---:|---:|---:|---|---:|---:|---:|\n");
    for (const auto& f : cases) {
      char label[32];
      std::snprintf(label, sizeof label, "%dx%dx%d", f[0], f[1], f[2]);
      auto mesh = meshLiver(path, f);
      if (!mesh) continue;
      if (mesh->tetCount() > peer_max) {
        std::printf("| %s | VTK | - | skipped: %zu tets > --peer-max-tets %zu |\n", label,
                    mesh->tetCount(), peer_max);
        continue;
      }
      const std::string vtu = std::string("/tmp/tetlod_bench_") + label + ".vtu";
      if (!io::writeTetMesh(vtu, *mesh, io::TetMeshFormat::kVtuAppendedRaw).isOk()) continue;
      runPeer(*mesh, vtu, label);
    }
  }
  std::printf(
      "\nHausdorff: two-sided boundary distance to the input, %% of its bounding-box "
      "diagonal. peak - base: VmHWM during simplifyLayered above the RSS before it "
      "(input mesh alive); heap peak: the most bytes held through operator new during it above "
      "those held before (exact). largest slab: the input slab of the most tets that the "
      "search extracted (between two kept planes; its SlabMesh arrays). Targets: >= 1 M input "
      "tets/s per core; peak bounded by the slab in work plus the output.\n");
  return failures == 0 ? 0 : 1;
}
