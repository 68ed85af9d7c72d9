// `tetlod simplify` and `tetlod table`: the layered simplifier (Hong, Yan, Shi 2000) on a
// layered tet mesh, or on a volume / surface meshed first as `tetlod mesh` would.
#include <cmath>
#include <cstdio>
#include <optional>
#include <sstream>
#include <vector>

#include "commands.h"
#include "mesh_input.h"
#include "tetlod/io/report_json.h"
#include "tetlod/io/tet_mesh_io.h"
#include "tetlod/lod/simplify_layered.h"

namespace tetlod::cli {

namespace {

struct SimplifyArgs {
  std::string input;
  std::string output;
  double rate = 0.9;
  std::string method = "layered";
  std::string report;
  std::string format;
  MeshInputArgs mesh;
  std::optional<double> scale;
  std::optional<double> tolerance_ratio;
  std::string planes = "chosen";
  std::string layering = "collapses";
  std::optional<size_t> extra_slabs;
  std::optional<int> plane_rebuilds;
  std::string search = "auto";
  bool no_fitting = false;
  bool no_smoothing = false;
  unsigned threads = 0;
  bool verbose = false;
  std::string dump_invalid;
};

struct TableArgs {
  std::string input;
  std::string rates = "0.5,0.75,0.9,0.95,0.99";
  std::string json;
  std::string planes = "chosen";
  std::string layering = "collapses";
  std::optional<size_t> extra_slabs;
  std::optional<int> plane_rebuilds;
  std::string search = "auto";
  bool no_fitting = false;
  bool no_smoothing = false;
  unsigned threads = 0;
  MeshInputArgs mesh;
};

// --planes: "chosen" (the estimate's choice, the default) or "every-m" (the paper's).
bool parsePlanes(const std::string& value, lod::LayeredSimplifyOptions* options) {
  if (value == "chosen") options->adaptive_planes = true;
  else if (value == "every-m") options->adaptive_planes = false;
  else return false;
  return true;
}

// --layering: how a slab's intermediate vertices go (lod::SlabLayering).
bool parseLayering(const std::string& value, lod::LayeredSimplifyOptions* options) {
  if (value == "collapses") options->layering = lod::SlabLayering::kCollapses;
  else if (value == "sections") options->layering = lod::SlabLayering::kSections;
  else if (value == "collapses-only") options->layering = lod::SlabLayering::kCollapsesOnly;
  else return false;
  return true;
}

constexpr const char* kLayeringHelp =
    "how a slab loses its intermediate planes: collapses (default: the paper's vertex removal, "
    "a slab they cannot layer, or of more than 20 000 input tets, built from its two "
    "sections), sections (every slab built from its "
    "two sections, collapses where that is refused) or collapses-only (a stuck slab is split)";

constexpr const char* kNoFittingHelp =
    "keep the level's boundary vertices where the method put them (no in-plane fitting towards "
    "the input's boundary)";
constexpr const char* kNoSmoothingHelp =
    "leave the slivers as built (no in-plane moves of their vertices off the boundary)";
constexpr const char* kThreadsHelp =
    "threads for the per-slab steps (0, the default: one per hardware thread); the level does "
    "not depend on it";
constexpr const char* kExtraSlabsHelp =
    "also build the level on 1 .. N slabs more than the paper's (chosen planes only) and keep "
    "the closest within the budget (default 3; 0: the paper's count only)";

constexpr const char* kPlaneRebuildsHelp =
    "rebuild the level up to N times on planes chosen again from the slab errors measured on "
    "it, keeping the closest (chosen planes only; default 2; 0: the estimate's choice only, "
    "faster)";

constexpr const char* kSearchHelp =
    "auto (default: full up to 1 000 000 input tets, reduced above; full when --extra-slabs or "
    "--plane-rebuilds is given), full (the extra slab counts and rebuilds as set) or reduced "
    "(the paper's slab count on the estimate's planes only: much faster on large inputs)";

constexpr const char* kPlanesHelp =
    "kept planes: chosen (default: the paper's count, placed where the estimated boundary error "
    "of the worst slab is smallest) or every-m (every M-th plane, as in the paper)";

// Writes `text` to `path` atomically enough for a report (whole file or nothing on error).
Status writeText(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) return Status(StatusCode::kIoError, path + ": cannot open for writing");
  const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  const bool closed = std::fclose(f) == 0;
  if (!ok || !closed || std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    return Status(StatusCode::kIoError, path + ": write failed");
  }
  return Status();
}

// The options simplify and table share (both argument structs have these fields) into
// `options`; an error message for a value neither knows, else empty.
template <class Args>
std::string applySharedOptions(const Args& args, lod::LayeredSimplifyOptions* options) {
  if (!parsePlanes(args.planes, options))
    return "unknown --planes '" + args.planes + "' (chosen or every-m)";
  if (!parseLayering(args.layering, options))
    return "unknown --layering '" + args.layering + "' (collapses, sections or collapses-only)";
  if (args.extra_slabs) options->extra_slabs = *args.extra_slabs;
  if (args.plane_rebuilds) options->plane_refinements = *args.plane_rebuilds;
  if (args.search == "auto")
    options->search = args.extra_slabs || args.plane_rebuilds ? lod::SearchEffort::kFull
                                                              : lod::SearchEffort::kAuto;
  else if (args.search == "full")
    options->search = lod::SearchEffort::kFull;
  else if (args.search == "reduced")
    options->search = lod::SearchEffort::kReduced;
  else
    return "unknown --search '" + args.search + "' (auto, full or reduced)";
  if (args.no_fitting) options->fit_boundary = false;
  if (args.no_smoothing) options->smooth_slivers = false;
  options->threads = args.threads;
  return std::string();
}

// Their command-line flags, in the same order for both.
template <class Args>
void addSharedOptions(CLI::App* app, Args* args) {
  app->add_option("--planes", args->planes, kPlanesHelp);
  app->add_option("--layering", args->layering, kLayeringHelp);
  app->add_option("--extra-slabs", args->extra_slabs, kExtraSlabsHelp);
  app->add_option("--plane-rebuilds", args->plane_rebuilds, kPlaneRebuildsHelp)
      ->check(CLI::Range(0, 16));
  app->add_option("--search", args->search, kSearchHelp);
  app->add_flag("--no-fitting", args->no_fitting, kNoFittingHelp);
  app->add_flag("--no-smoothing", args->no_smoothing, kNoSmoothingHelp);
  app->add_option("--threads", args->threads, kThreadsHelp)->check(CLI::Range(0u, 1024u));
}

int runSimplify(const SimplifyArgs& args) {
  const std::string cmd = "simplify";
  if (args.method != "layered")
    return reportError(cmd, "unknown --method '" + args.method + "' (available: layered)");
  if (!(args.rate >= 0 && args.rate < 1))
    return reportError(cmd, "--rate must be in [0, 1), got " + std::to_string(args.rate));
  auto format = outputFormat(args.format, args.output);
  if (!format) return reportError(cmd, format.status());
  auto input = loadLayeredInput(args.input, args.mesh, /*verbose=*/true);
  if (!input) return reportError(cmd, input.status());
  lod::LayeredSimplifyOptions options;
  options.rate = args.rate;
  if (const std::string error = applySharedOptions(args, &options); !error.empty())
    return reportError(cmd, error);
  if (args.scale) options.fixed_scale = *args.scale;
  if (args.tolerance_ratio) options.tolerance_ratio = *args.tolerance_ratio;
  if (args.verbose)
    options.trace = [](const std::string& line) { std::fprintf(stderr, "  %s\n", line.c_str()); };
  bool dumped = false;
  if (!args.dump_invalid.empty()) {
    options.on_invalid_level = [&](const lod::TetMesh& mesh, const lod::MeshReport&) {
      if (dumped) return;
      dumped = io::writeTetMesh(args.dump_invalid, mesh, io::TetMeshFormat::kVtuAppendedZlib).isOk();
      if (dumped) std::fprintf(stderr, "  the first invalid attempt was written to %s\n",
                               args.dump_invalid.c_str());
    };
  }
  auto level = lod::simplifyLayeredInPlace(*input, options);
  if (!level) return reportError(cmd, level.status().withContext(args.input));
  std::printf("\n%s\n", lod::formatLevelReport(level->report).c_str());
  Status written = io::writeTetMesh(args.output, level->mesh, *format);
  if (!written.isOk()) return reportError(cmd, written);
  std::printf("wrote      %s (%s, %s bytes)\n", args.output.c_str(),
              io::tetMeshFormatName(*format),
              groupDigits(fileSize(args.output)).c_str());
  if (!args.report.empty()) {
    Status r = writeText(args.report, io::levelReportToJson(level->report) + "\n");
    if (!r.isOk()) return reportError(cmd, r);
    std::printf("wrote      %s (level report)\n", args.report.c_str());
  }
  return kExitOk;
}

bool parseRates(const std::string& text, std::vector<double>* rates, std::string* error) {
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    const double v = std::strtod(item.c_str(), &end);
    if (item.empty() || end == item.c_str() || *end != '\0' || !(v >= 0 && v < 1)) {
      *error = "'" + item + "' is not a rate in [0, 1)";
      return false;
    }
    rates->push_back(v);
  }
  if (rates->empty()) *error = "empty list";
  return !rates->empty();
}

int runTable(const TableArgs& args) {
  const std::string cmd = "table";
  std::vector<double> rates;
  std::string error;
  if (!parseRates(args.rates, &rates, &error)) return reportError(cmd, "--rates: " + error);
  lod::LayeredSimplifyOptions shared;
  if (const std::string error = applySharedOptions(args, &shared); !error.empty())
    return reportError(cmd, error);
  auto input = loadLayeredInput(args.input, args.mesh, /*verbose=*/true);
  if (!input) return reportError(cmd, input.status());
  lod::CheckOptions quick;
  quick.quality = false;
  const lod::MeshReport in = lod::checkTetMesh(*input, quick);
  std::printf("\n%-9s %6s %9s %9s %9s %8s %10s %9s %8s %6s %8s\n", "rate", "layers", "vertices",
              "tets", "target", "reached", "vol.err", "Hausdorff", "min.dih", "<5deg", "time");
  std::printf("%-9s %6zu %9zu %9zu %9s %8s %10s %9s %8s %6s %8s\n", "original",
              in.layers.tets_per_layer.size(), input->vertexCount(), input->tetCount(), "", "",
              "", "", "", "", "");
  std::string json = "[";
  int status = kExitOk;
  for (size_t i = 0; i < rates.size(); ++i) {
    lod::LayeredSimplifyOptions options = shared;
    options.rate = rates[i];
    auto level = lod::simplifyLayeredInPlace(*input, options);
    if (!level) {
      std::printf("%-9.4g %s\n", rates[i], level.status().message().c_str());
      status = kExitError;
      continue;
    }
    const lod::LevelReport& r = level->report;
    char rate[16], reached[16], vol[16], haus[16], dih[16], time[16];
    std::snprintf(rate, sizeof rate, "%g%%", 100 * r.rate);
    std::snprintf(reached, sizeof reached, "%.1f%%", 100 * r.achieved_rate);
    std::snprintf(vol, sizeof vol, "%+.2f%%", 100 * r.volume_error);
    std::snprintf(haus, sizeof haus, "%.2f%%", r.hausdorff_percent);
    std::snprintf(dih, sizeof dih, "%.1f", r.dihedral_min);
    std::snprintf(time, sizeof time, "%.2fs", r.seconds);
    std::printf("%-9s %6zu %9zu %9zu %9.0f %8s %10s %9s %8s %6zu %8s\n", rate, r.layers,
                r.vertices, r.tets, r.target_tets, reached, vol, haus, dih, r.tets_below[1], time);
    if (json.size() > 1) json += ",";
    json += io::levelReportToJson(r, -1);
  }
  json += "]\n";
  std::printf("\nHausdorff: two-sided boundary distance to the input, %% of its bounding-box "
              "diagonal; vol.err: volume change; min.dih: smallest dihedral angle (deg); <5deg: "
              "tets with a dihedral angle below 5 deg\n");
  if (!args.json.empty()) {
    Status r = writeText(args.json, json);
    if (!r.isOk()) return reportError(cmd, r);
    std::printf("wrote      %s\n", args.json.c_str());
  }
  return status;
}

}  // namespace

Command addSimplifyCommand(CLI::App& parent) {
  auto args = std::make_shared<SimplifyArgs>();
  CLI::App* app = parent.add_subcommand(
      "simplify", "Simplify a layered tet mesh (or a volume, meshed first) at a rate");
  app->add_option("input", args->input,
                  "layered tet mesh (.msh .vtk .vtu .mesh .node), label volume or closed surface")
      ->required();
  app->add_option("-o,--output", args->output, "tet mesh to write (format from the extension)")
      ->required();
  app->add_option("--rate", args->rate, "reduction r in [0, 1): keep (1 - r) of the tets")
      ->required();
  app->add_option("--method", args->method, "simplification method (layered)");
  app->add_option("--report", args->report, "write the level report as JSON to this file");
  app->add_option("--format", args->format, "output variant (see tetlod mesh --help)");
  app->add_option("--scale", args->scale,
                  "fixed core grid spacing in mm instead of the budget search");
  addSharedOptions(app, args.get());
  app->add_option("--tolerance-ratio", args->tolerance_ratio,
                  "contour thinning tolerance as a fraction of the core spacing (default 0.5)");
  app->add_flag("-v,--verbose", args->verbose, "print every budget-search attempt on stderr");
  app->add_option("--dump-invalid", args->dump_invalid,
                  "write the first attempt that failed the checker to this .vtu (debugging)");
  addMeshInputOptions(app, &args->mesh);
  return {app, [args] { return runSimplify(*args); }};
}

Command addTableCommand(CLI::App& parent) {
  auto args = std::make_shared<TableArgs>();
  CLI::App* app = parent.add_subcommand(
      "table", "The paper's Table 1 for an input: levels at several rates, with fidelity");
  app->add_option("input", args->input,
                  "layered tet mesh, label volume or closed surface")
      ->required();
  app->add_option("--rates", args->rates, "rates to build, comma separated");
  app->add_option("--json", args->json, "also write every level report as a JSON array");
  addSharedOptions(app, args.get());
  addMeshInputOptions(app, &args->mesh);
  return {app, [args] { return runTable(*args); }};
}

}  // namespace tetlod::cli
