// The layered simplifier (Hong, Yan, Shi 2000): a layered tet model and a rate r in [0, 1) give
// a level with about (1 - r) * N0 tets, layered on a subset of the input planes.
//
// The steps, each in its own file: layer grouping (eq. 1-2, layer_grouping.h), border/internal
// classification (layered_model.h), plane sections and contour thinning on the kept planes
// (plane_sections.h, contour_thinning.h), per slab of M input layers the surface simplification
// (section 3.2, surface_simplification.h) and the hexahedral core with hole filling (sections
// 3.3-3.5, hole_filling.h), then the conformity of the slabs on their shared planes
// (plane_conformity.h). This file drives them:
// - Budget: the grid spacing h of the core and the contour thinning tolerance grow together
//   with one length scale s (h = s, tolerance = tolerance_ratio * s), found by bisection on
//   log s until the level's tet count is within budget_tolerance of (1 - r) * N0 (the paper
//   misses by up to 34 %). When no s reaches it, kUnreachable says why and how close it came.
//   Within one build the count is brought down to the target by in-plane collapses (the
//   coarsening), again with an earlier stop when the quality pass then took it below the budget,
//   so any scale whose build has enough tets meets the budget; the search's refinements then
//   look for the finest contour tolerance that does.
// - Slabs that cannot be layered between their two planes (a part of the model that starts and
//   ends between them) are split into thinner slabs: the level then has more layers than L_S,
//   and the report says so.
// - Every level is checked (checkTetMesh) before it is returned; an invalid level is a
//   kInternal error, never a result.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "tetlod/lod/boundary_fitting.h"
#include "tetlod/lod/contour_thinning.h"
#include "tetlod/lod/hole_filling.h"
#include "tetlod/lod/mesh_check.h"
#include "tetlod/lod/plane_choice.h"
#include "tetlod/lod/plane_coarsening.h"
#include "tetlod/lod/plane_conformity.h"
#include "tetlod/lod/plane_refinement.h"
#include "tetlod/lod/sliver_smoothing.h"
#include "tetlod/lod/status.h"
#include "tetlod/lod/surface_distance.h"
#include "tetlod/lod/surface_simplification.h"
#include "tetlod/lod/tet_mesh.h"

namespace tetlod::lod {

/// How a slab's intermediate vertices are removed (LayeredSimplifyOptions::layering).
enum class SlabLayering : uint8_t {
  /// The paper's vertex removal (half-edge collapses, surface_simplification.h); a slab the
  /// collapses cannot layer is built from its two sections (section_slab.h), and only when that
  /// fails too is its top plane moved or the slab split. A slab of more than
  /// LayeredSimplifyOptions::sections_first_tets input tets goes as in kSections.
  kCollapses = 0,
  /// Every slab built from its two sections; the collapses where that is refused.
  kSections = 1,
  /// The collapses only: a slab they cannot layer is moved or split.
  kCollapsesOnly = 2,
};

/// How much of the budget search runs beyond the paper's slab count on the estimate's planes
/// (LayeredSimplifyOptions::search).
enum class SearchEffort : uint8_t {
  /// kFull for an input of at most kReducedSearchTets tets, kReduced above.
  kAuto = 0,
  /// extra_slabs and plane_refinements as set.
  kFull = 1,
  /// The paper's slab count on the estimate's planes only: extra_slabs and plane_refinements
  /// taken as 0. Each of those levels is a search of its own; on a large input one costs
  /// minutes and they buy little. The search also starts at half the tolerance ratio (the full
  /// search's first refinement) and refines it once at most, and not below a quarter of the
  /// estimated worst slab error; it steps the scale by a model of the count (c * s^-p, p from
  /// its last two levels) instead of by factors of 1.6 and halvings; and the carved triangles'
  /// short search is left out. (The liver at 2 x 2 x 2, 2.3 M tets, at 90 %: 682 s and 0.93 %
  /// of the diagonal in full, 33 s and 1.10 % reduced.)
  kReduced = 2,
};
/// Inputs above this many tets get SearchEffort::kReduced under kAuto.
constexpr size_t kReducedSearchTets = 1000000;

/// Options of simplifyLayered.
struct LayeredSimplifyOptions {
  /// r: the reduction, in [0, 1). The level keeps (1 - r) * N0 tets.
  double rate = 0.9;
  /// Accepted relative deviation of the tet count from (1 - r) * N0.
  double budget_tolerance = 0.05;
  /// Keep the paper's number of planes but place them where the estimated boundary error of
  /// the worst slab is smallest (plane_choice.h); false: every M-th plane, as in the paper.
  bool adaptive_planes = true;
  PlaneChoiceOptions plane_choice;  ///< its raster and objective; threads 0 follows `threads`
  /// A level of at most this many slabs (high rates, cheap to build) is also built on the planes
  /// of the other objective (PlaneObjective), and the one closer to the input is kept.
  size_t both_objectives_max_slabs = 4;
  /// The choice's error table is an estimate. When the level built on the chosen planes is
  /// farther from the input than the estimate of its worst slab, every chosen slab's entry is
  /// raised to the distance measured inside it, the planes are chosen again, and the level is
  /// rebuilt when the choice changed; at most this many rebuilds, the closest level kept.
  int plane_refinements = 2;
  /// Beyond the paper: the level is built on L_S + 1 .. L_S + extra_slabs slabs too (planes
  /// spread evenly, then chosen as for L_S; adaptive_planes only), and the one closest to the
  /// input within the budget is kept. More planes with fewer vertices on each: a lobe or a nub
  /// that starts and ends between the paper's planes gets a plane of its own. Each count is a
  /// search of its own (about as long as the paper's count's).
  size_t extra_slabs = 3;
  /// Whether extra_slabs and plane_refinements apply (SearchEffort; by default, up to
  /// kReducedSearchTets input tets).
  SearchEffort search = SearchEffort::kAuto;
  /// Beyond the paper: the returned level's boundary vertices are moved in their planes towards
  /// the input's boundary (boundary_fitting.h). The fitted level is checked (checkTetMesh) and
  /// measured again, and kept only when it is valid and closer to the input (by more than a
  /// relative 1e-4). A level within
  /// 0.01 % of the diagonal of the input is not fitted.
  bool fit_boundary = true;
  BoundaryFittingOptions fitting;
  /// Beyond the paper: after the fitting, the vertices of tets below slivers.target_deg that do
  /// not shape the boundary move in their planes to open them (sliver_smoothing.h); the level is
  /// checked again and kept as before when the check fails.
  bool smooth_slivers = true;
  SliverSmoothingOptions slivers;
  /// Give back to a slab the triangles of a shared plane it lost to carving where the other
  /// slab covers them (pinch_repair.h, fillPlaneNotches).
  bool fill_plane_notches = true;
  /// Contour thinning tolerance as a fraction of the core grid spacing h.
  double tolerance_ratio = 0.5;
  /// After a level within the budget is found, the tolerance ratio is halved this many times,
  /// each with its own search on the scale (from the scale found, then coarser cores), and the
  /// level with the smallest contour tolerance within the budget is kept: the core's resolution
  /// does not change the boundary, the contour tolerance does, and the coarsening takes a finer
  /// core down to the budget. 0: the first level found is kept.
  int tolerance_refinements = 3;
  /// Most search steps of each of those refinements.
  int refinement_steps = 6;
  /// The final in-plane coarsening may move the contours by this fraction of the contour
  /// thinning tolerance (plane_coarsening.h); 0 keeps the contours as thinned.
  double contour_coarsening_ratio = 0.5;
  /// The quality pass flips inside each slab while a tet has a dihedral angle below this
  /// (degrees) that a flip can raise; 0 turns it off.
  double quality_target_deg = 20.0;
  /// In every build, after the budget coarsening and the quality pass: a vertex inside the kept
  /// planes' regions with a tet below this (degrees) is collapsed into a plane neighbour when
  /// that raises the smallest angle of its tets (collapsePlaneSlivers), the tets this takes are
  /// given back by splitting plane edges (refinePlaneEdges), so the count stays, and the quality
  /// pass runs again; up to three rounds. 0 turns it off.
  double sliver_collapse_deg = 10.0;
  /// The sliver collapses may move a contour along itself by this fraction of the contour
  /// thinning tolerance (0: contour vertices stay).
  double sliver_contour_ratio = 0.1;
  /// The plane edge splits that give the tets back keep every child at this angle or above.
  double refine_min_deg = 15.0;
  /// Contour thinning: a contour corner turning by more than this (degrees) is kept.
  double sharp_corner_deg = 60.0;
  /// Contour thinning feature scale as a multiple of its tolerance.
  double feature_scale_ratio = 2.0;
  /// A fixed length scale s (mm) instead of the budget search; non-positive: search.
  double fixed_scale = -1.0;
  /// Threads for the per-slab steps (contour thinning, core and hole filling); 0: one per
  /// hardware thread. The level does not depend on it.
  unsigned threads = 0;
  /// Most budget search steps.
  int max_search_steps = 40;
  /// A search gives up after this many attempts in a row failing with the same message (the
  /// failure does not depend on the scale).
  int max_repeated_failures = 4;
  /// Surface simplification (sharp edges).
  SurfaceSimplificationOptions surface;
  /// Core and hole filling.
  HoleFillingOptions fill;
  /// Sample spacing of the Hausdorff distance in the report (SurfaceDistanceOptions).
  double distance_spacing = -1.0;
  /// A slab that cannot be layered (an intermediate vertex no collapse removes) is split, which
  /// adds a slab. When that misses the budget, the level is built again with such a slab first
  /// trying its top plane moved by 1 .. this many layers (down, then up) before it is split;
  /// then on every M-th plane (when adaptive_planes), split, and moved. 0: splits only.
  int max_plane_shift = 2;
  /// How the intermediate vertices of a slab of two or more layers go (see SlabLayering).
  SlabLayering layering = SlabLayering::kCollapses;
  /// kCollapses: the visiting orders the collapses get before the slab is built from its
  /// sections (SurfaceSimplificationOptions::visiting_orders caps it too), and one only for a
  /// slab of more input tets than large_slab_tets: a failed order costs time in proportion to
  /// the slab, while on small slabs the other orders often succeed and give better tets.
  int collapse_orders_before_sections = 4;
  size_t large_slab_tets = 10000;
  /// kCollapses: a slab of more input tets than this is built from its sections first, the
  /// collapses (one order) only where that is refused. On slabs this large the collapses
  /// mostly get stuck after a pass over the whole slab (every slab of the liver at 2 x 2 x 2,
  /// 12 of the 18 slabs that one 4 x 4 x 5 build at 11 mm layered), which made most of such a
  /// build's layering time. 0: no slab.
  size_t sections_first_tets = 20000;
  /// The slabs built from their sections (section_slab.h).
  SectionSlabOptions sections;
  /// Most times a slab is split when it cannot be layered, over the whole level.
  int max_slab_splits = 64;
  /// Most kept planes dropped (their two slabs merged) where the slabs could not be made to
  /// conform, over the whole search.
  int max_plane_drops = 64;
  /// Check every slab after every step (checkTetMesh) and fail with kInternal naming the step
  /// and slab at the first invalid one. Slow; for tests and debugging.
  bool check_steps = false;
  /// Called with one line per budget-search attempt (scale, outcome); empty: silent.
  std::function<void(const std::string&)> trace;
  /// Called with every attempt's level that failed checkTetMesh or lost or split a part of the
  /// input (for debugging: it can be written out and looked at); empty: not called.
  std::function<void(const TetMesh&, const MeshReport&)> on_invalid_level;
};

/// How often a local step fell back, and why.
struct FallbackCount {
  std::string what;  ///< "contour vertex kept: collapse refused", "slab split", ...
  size_t count = 0;
};

/// Wall time of each step of one level's construction (seconds).
struct BuildTimes {
  double thinning = 0;     ///< contour thinning on the kept planes
  double slabs = 0;        ///< per slab: thinned contours collapsed, core, hole filling, fallback
  /// The per-slab steps summed over the slabs (they run in parallel, so these add up to more
  /// than `slabs` with several threads): the thinned contours' collapses, the core and hole
  /// filling, and the fallback coarsening of the components the filling left.
  double slab_contours = 0, slab_fill = 0, slab_fallback = 0;
  double conformity = 0;   ///< shared planes made identical (flips, overlay)
  double repair = 0;       ///< plane notches and pinches
  double coarsening = 0;   ///< in-plane collapses down to the budget
  double quality = 0;      ///< flips inside the slabs and on their planes
};

/// The report of one level (issue 3): the paper's Table 1 columns and ours.
struct LevelReport {
  double rate = 0;             ///< r asked for
  size_t input_vertices = 0;
  size_t input_tets = 0;       ///< N0
  size_t input_layers = 0;     ///< L_T
  size_t layers_per_slab = 0;  ///< M (eq. 1-2)
  size_t paper_layers = 0;     ///< L_S = ceil(L_T / M)
  size_t layers = 0;           ///< layers of the level (L_S, extra slabs and slab splits)
  /// Slabs the kept planes were chosen for beyond L_S (extra_slabs), and how many such counts
  /// were tried.
  size_t extra_slabs = 0;
  size_t extra_slabs_tried = 0;
  /// The search ran reduced (SearchEffort::kReduced, asked for or by kAuto on a large input):
  /// no extra slab counts and no rebuilds on measured slab errors.
  bool search_reduced = false;
  std::vector<size_t> kept_planes;  ///< input plane indices of the level's planes
  /// Whether the kept planes were chosen by chooseKeptPlanes (else every M-th plane), and the
  /// estimated worst slab error of its choice and of the uniform one (mm; plane_choice.h).
  bool adaptive_planes = false;
  PlaneObjective plane_objective = PlaneObjective::kWorstSlab;  ///< when adaptive_planes
  double plane_estimate_mm = 0;
  double uniform_plane_estimate_mm = 0;
  /// Levels rebuilt on planes chosen again with measured slab errors (plane_refinements), and
  /// whether the kept level is one of them.
  size_t plane_rebuilds = 0;
  /// Levels the call built in all (each plane variant, other objective, rebuild and slab count
  /// whose slabs differ from every earlier one's; a repeat takes the earlier level).
  size_t levels_built = 0;
  bool planes_refined = false;
  size_t vertices = 0;
  size_t tets = 0;
  double target_tets = 0;      ///< (1 - r) * N0
  double achieved_rate = 0;    ///< 1 - tets / N0
  double input_volume = 0;     ///< mm^3
  double volume = 0;           ///< mm^3
  double volume_error = 0;     ///< (volume - input_volume) / input_volume
  SurfaceDistance distance;    ///< boundary of the input (A) against the level's (B)
  double hausdorff_mm = 0;     ///< distance.hausdorff
  double hausdorff_percent = 0;  ///< 100 * hausdorff / input bounding-box diagonal
  double dihedral_min = 0;     ///< degrees
  double dihedral_median = 0;
  /// Tets with a dihedral angle below 1, 5 and 10 degrees (MeshReport::tets_below).
  std::array<size_t, 3> tets_below{0, 0, 0};
  double scale = 0;            ///< s: the core grid spacing h (mm)
  double tolerance = 0;        ///< contour thinning tolerance used (mm)
  int search_steps = 0;        ///< budget search evaluations
  size_t failed_attempts = 0;  ///< evaluations that failed and were retried at another scale
  double seconds = 0;          ///< wall time of simplifyLayered (search and checks included)
  double build_seconds = 0;    ///< wall time of the final level's construction alone
  BuildTimes build_times;      ///< its steps
  /// Wall time of removeIntermediateVertices over the whole search (each layering once: they
  /// are cached), of the sliver smoothing and of the level's final measurement.
  double layering_seconds = 0;
  /// The layerings behind layering_seconds: the slabs extracted and layered (each once), those
  /// of them that could not be layered between their planes (split, moved or merged instead),
  /// and the wall time those failures took (part of layering_seconds).
  size_t layered_slabs = 0;
  size_t unlayered_slabs = 0;
  double unlayered_seconds = 0;
  /// The largest input slab the search extracted (its tets between two kept planes), in tets
  /// and in the bytes of its SlabMesh arrays: the slab in work that the memory target compares
  /// the peak with.
  size_t largest_slab_tets = 0;
  size_t largest_slab_bytes = 0;
  /// How the slabs lost their intermediate planes (options.layering); the slabs built from
  /// their sections are counted in surface.sections.
  SlabLayering layering = SlabLayering::kCollapses;
  double smooth_seconds = 0;
  SurfaceSimplificationStats surface;
  ContourThinningStats thinning;  ///< summed over the kept planes
  HoleFillingStats fill;
  PlaneConformityStats conformity;
  PlaneCoarseningStats coarsening;
  /// The coarsening's goal (tets) and how many times it ran: more than once when the quality
  /// pass took a level coarsened to the target below the budget, so that it stopped earlier.
  size_t coarsening_goal = 0;
  int coarsening_rounds = 0;
  /// The sliver collapses after the coarsening and its quality pass (sliver_collapse_deg), the
  /// plane edge splits that gave their tets back, summed over the rounds (each followed by the
  /// quality pass again); tets_before is the count before the first round.
  PlaneCoarseningStats sliver_collapses;
  PlaneRefinementStats refinement;
  int sliver_rounds = 0;
  /// The quality pass (flips inside the slabs, which change no plane or boundary triangle).
  size_t quality_plane_flips = 0;  ///< plane edges flipped (both slabs of a shared plane)
  size_t quality_flips23 = 0, quality_flips32 = 0;
  size_t quality_edge_removals = 0;  ///< edges with 4 or more tets around them removed
  double quality_min_before = 0;  ///< smallest dihedral angle before the pass (degrees)
  double quality_min_after = 0;   ///< and after it (before the fitting and the smoothing)
  /// The boundary fitting (fit_boundary): whether the fitted level was kept, its statistics, the
  /// Hausdorff distance before it (mm) and its time (s).
  bool boundary_fitted = false;
  BoundaryFittingStats fitting;
  double hausdorff_before_fit_mm = 0;
  double fit_seconds = 0;
  /// The sliver smoothing (smooth_slivers): whether it was kept, and its statistics.
  bool slivers_smoothed = false;
  SliverSmoothingStats slivers;
  size_t slab_splits = 0;
  size_t plane_shifts = 0;  ///< slabs layered after their top plane was moved (max_plane_shift)
  /// Kept planes dropped because the two slabs on them could not be made to conform there
  /// (the two slabs were rebuilt as one).
  size_t planes_dropped = 0;
  std::vector<FallbackCount> fallbacks;
  bool valid = false;          ///< checkTetMesh verdict (always true for a returned level)
};

/// A level and its report.
struct LayeredLevel {
  TetMesh mesh;
  LevelReport report;
};

/// Simplifies a layered tet mesh at options.rate. The input must be layered
/// (analyzeLayeredModel: kNotLayered names the first tet breaking the structure), valid
/// (checkTetMesh; kInvalidMesh with its first problem otherwise) and carry one label (or none:
/// kInvalidArgument names the labels otherwise). The level's tets carry that label.
/// kInvalidArgument for a rate outside [0, 1) or a bad option; kUnreachable when the budget
/// cannot be met (the message gives the target and the closest count reached).
StatusOr<LayeredLevel> simplifyLayered(const TetMesh& input,
                                       const LayeredSimplifyOptions& options = {});

/// The same level (byte for byte), with `input` as the search's working mesh: it is snapped to
/// its lattice in place instead of copied (at fine resolution the copy is the largest single
/// allocation: 2.3 M tets are 37 MiB) and its positions are put back before the fitting, so it
/// holds the same mesh again when the call returns. No other thread may read `input` during
/// the call.
StatusOr<LayeredLevel> simplifyLayeredInPlace(TetMesh& input,
                                              const LayeredSimplifyOptions& options = {});

/// The level report as text lines (the CLI prints them).
std::string formatLevelReport(const LevelReport& report);

}  // namespace tetlod::lod
