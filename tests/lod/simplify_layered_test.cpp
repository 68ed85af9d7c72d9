// Tests of the layered simplifier's driver: every level of real and random inputs at the five
// rates of the paper's Table 1 is valid, on budget and layered on a subset of the input planes.
// Hidden ([.]) until the pipeline reaches every rate (issue 3, lod/LAYERED_SIMPLIFIER_PLAN.md):
// run them with `tetlod_lod_tests "[issue3]"`; the liver at 90 % runs by default.
#include "tetlod/lod/simplify_layered.h"

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <set>

#include "atlas_fixture.h"
#include "liver_fixture.h"
#include "mesh_asserts.h"
#include "random_volumes.h"
#include "tetlod/lod/mesh_check.h"
#include "tetlod/lod/voxel_mesher.h"

using namespace tetlod;

namespace {

const double kRates[] = {0.5, 0.75, 0.9, 0.95, 0.99};

// Every property issue 3 asks of a level.
void requireGoodLevel(const lod::TetMesh& input, const lod::LayeredLevel& level, double rate,
                      double budget = 0.05) {
  INFO("rate " << rate << ": " << lod::formatLevelReport(level.report));
  test::requireValidTetMesh(level.mesh);
  const lod::MeshReport in = lod::checkTetMesh(input);
  const lod::MeshReport out = lod::checkTetMesh(level.mesh);
  const double target = (1.0 - rate) * double(input.tetCount());
  CHECK(std::abs(double(level.mesh.tetCount()) - target) <= budget * target);
  CHECK(level.report.tets == level.mesh.tetCount());
  CHECK(level.report.vertices == level.mesh.vertexCount());
  CHECK(out.components == in.components);
  CHECK(out.boundary_components == in.boundary_components);
  REQUIRE(out.layers.layered);
  // The level's planes are input planes: the kept ones.
  REQUIRE(out.layers.planes.size() == level.report.kept_planes.size());
  for (size_t i = 0; i < out.layers.planes.size(); ++i)
    CHECK(out.layers.planes[i] == Approx(in.layers.planes[level.report.kept_planes[i]]).margin(1e-6));
  // One more plane than slabs, unless the input has empty layers between its parts (a plane on
  // each side of the gap).
  CHECK(level.report.layers + 1 <= level.report.kept_planes.size());
  CHECK(level.report.valid);
  CHECK(level.report.hausdorff_mm > 0);
  CHECK(level.report.dihedral_min > 0);
  const int32_t label = input.tet_labels.empty() ? 0 : input.tet_labels.front();
  for (int32_t l : level.mesh.tet_labels) CHECK(l == label);
}

// A 6 x 6 x 9 block and, beside it, one voxel in layer 4.
lod::TetMesh blockAndVoxel() {
  lod::VoxelMask mask = test::emptyMask({10, 6, 9});
  for (int64_t z = 0; z < 9; ++z)
    for (int64_t y = 0; y < 6; ++y)
      for (int64_t x = 0; x < 6; ++x) mask.inside[mask.index(x, y, z)] = 1;
  mask.inside[mask.index(8, 2, 4)] = 1;
  auto voxels = lod::meshVoxels(mask, {});
  REQUIRE(voxels.isOk());
  return std::move(voxels->mesh);
}

// One build of the paper's planes at a fixed core spacing of 11 mm (no budget search), without
// the fitting and the smoothing.
lod::LayeredSimplifyOptions oneBuildOptions() {
  lod::LayeredSimplifyOptions options{0.9};
  options.fixed_scale = 11;
  options.extra_slabs = 0;
  options.adaptive_planes = false;
  options.fit_boundary = false;
  options.smooth_slivers = false;
  return options;
}

}  // namespace

TEST_CASE("simplify_layered: the liver at every rate of Table 1", "[.][issue3]") {
  const lod::VoxelMeshResult* liver = test::liverVoxelMesh({12, 12, 5});
  if (!liver) return;
  for (double rate : kRates) {
    auto level = lod::simplifyLayered(liver->mesh, lod::LayeredSimplifyOptions{rate});
    INFO("rate " << rate);
    REQUIRE(level.isOk());
    requireGoodLevel(liver->mesh, *level, rate);
  }
}

TEST_CASE("simplify_layered: AAL Thalamus_R and JHU labels at every rate", "[.][issue3]") {
  struct Case { const char* file; int label; std::array<int, 3> downsample; };
  const Case cases[] = {
      {"aal.nii.gz", 78, {2, 2, 1}},                    // Thalamus_R: 23 layers
      {"aal.nii.gz", 42, {1, 1, 1}},                    // Amygdala_R
      {"JHU-WhiteMatter-labels-1mm.nii.gz", 4, {2, 2, 2}},  // body of the corpus callosum
  };
  for (const Case& c : cases) {
    const lod::VoxelMeshResult* atlas = test::atlasVoxelMesh(c.file, c.label, c.downsample);
    if (!atlas) return;
    for (double rate : kRates) {
      INFO(c.file << " label " << c.label << " rate " << rate);
      auto level = lod::simplifyLayered(atlas->mesh, lod::LayeredSimplifyOptions{rate});
      if (!level.isOk()) {
        // Only an honest "cannot reach" for tiny inputs at the highest rates is acceptable.
        INFO(level.status().message());
        CHECK(level.status().code() == StatusCode::kUnreachable);
        CHECK(rate >= 0.95);
        continue;
      }
      requireGoodLevel(atlas->mesh, *level, rate);
    }
  }
}

TEST_CASE("simplify_layered: seeded random volumes at every rate", "[.][issue3]") {
  size_t levels = 0, unreachable = 0;
  for (uint64_t seed = 1; seed <= 10; ++seed) {
    std::string kind;
    lod::VoxelMask mask = test::randomVolume(seed, {18, 16, 14}, &kind);
    lod::VoxelMesherOptions options;
    auto voxels = lod::meshVoxels(mask, options);
    REQUIRE(voxels.isOk());
    if (voxels->mesh.tetCount() < 600) continue;
    for (double rate : kRates) {
      INFO("seed " << seed << " (" << kind << "), rate " << rate << ", "
                   << voxels->mesh.tetCount() << " input tets");
      auto level = lod::simplifyLayered(voxels->mesh, lod::LayeredSimplifyOptions{rate});
      if (!level.isOk()) {
        INFO(level.status().message());
        REQUIRE(level.status().code() == StatusCode::kUnreachable);
        CHECK(level.status().message().find("needs") != std::string::npos);
        ++unreachable;
        continue;
      }
      requireGoodLevel(voxels->mesh, *level, rate);
      ++levels;
    }
  }
  WARN(levels << " random levels valid and on budget, " << unreachable << " unreachable");
  CHECK(levels > 0);
}

TEST_CASE("simplify_layered: the same input gives the same level", "[.][issue3]") {
  const lod::VoxelMeshResult* liver = test::liverVoxelMesh({12, 12, 5});
  if (!liver) return;
  auto a = lod::simplifyLayered(liver->mesh, lod::LayeredSimplifyOptions{0.9});
  auto b = lod::simplifyLayered(liver->mesh, lod::LayeredSimplifyOptions{0.9});
  REQUIRE(a.isOk());
  REQUIRE(b.isOk());
  CHECK(a->mesh.positions == b->mesh.positions);
  CHECK(a->mesh.tets == b->mesh.tets);
}

TEST_CASE("simplify_layered: the liver at 90 % is valid, on budget, layered on input planes, "
          "and the same twice") {
  // The one rate of the issue-3 acceptance tests run by default (the others are [issue3]).
  const lod::VoxelMeshResult* liver = test::liverVoxelMesh({12, 12, 5});
  if (!liver) return;
  // No refinement of the contour tolerance or of the planes (the defaults make two each), to keep
  // the test short.
  lod::LayeredSimplifyOptions options{0.9};
  options.tolerance_refinements = 0;
  options.plane_refinements = 0;  // tested in plane_choice_test
#if defined(__SANITIZE_ADDRESS__)
  // Under the sanitizers the paper's planes: their search takes fewer attempts on this input
  // (the chosen planes run under the sanitizers in plane_choice_test).
  options.adaptive_planes = false;
  options.fill_plane_notches = false;  // its search runs in the optimised build
  options.fit_boundary = false;        // tested under the sanitizers in boundary_fitting_test
#endif
  auto a = lod::simplifyLayered(liver->mesh, options);
  INFO(a.status().toString());
  REQUIRE(a.isOk());
  requireGoodLevel(liver->mesh, *a, 0.9);
  // The quality pass ran and did not lower the worst angle.
  CHECK(a->report.quality_flips23 + a->report.quality_flips32 > 0);
  // (The two are computed by different formulas: equal within rounding when nothing improved.)
  CHECK(a->report.quality_min_after >= a->report.quality_min_before * (1 - 1e-2));
  // The fitting lowers no angle below min(10, before), the smoothing none.
  CHECK(a->report.dihedral_min >= std::min(10.0, a->report.quality_min_after) * (1 - 1e-2));
  // The step times add up within the build's and the whole call's.
  const lod::BuildTimes& steps = a->report.build_times;
  const double step_sum = steps.thinning + steps.slabs + steps.conformity + steps.repair +
                          steps.coarsening + steps.quality;
  for (double t : {steps.thinning, steps.slabs, steps.conformity, steps.repair, steps.coarsening,
                   steps.quality})
    CHECK(t >= 0);
  CHECK(steps.slabs > 0);
  CHECK(step_sum <= a->report.build_seconds * (1 + 1e-9) + 1e-6);
  CHECK(step_sum >= 0.5 * a->report.build_seconds);
  CHECK(a->report.layering_seconds > 0);
  CHECK(a->report.layering_seconds + a->report.fit_seconds + a->report.smooth_seconds <=
        a->report.seconds);
  // Each slab of the level was layered once (cached), and a split or a moved plane follows a
  // slab that could not be layered; the failures' time is part of the layering's.
  CHECK(a->report.layered_slabs >= a->report.layers);
  CHECK(a->report.unlayered_slabs < a->report.layered_slabs);
  // The largest input slab extracted: the level's slabs split the input's tets between them,
  // so one of them holds at least the mean; its arrays are 16 bytes a tet and more.
  CHECK(a->report.largest_slab_tets <= liver->mesh.tetCount());
  CHECK(a->report.largest_slab_tets * a->report.layers >= liver->mesh.tetCount());
  CHECK(a->report.largest_slab_bytes >= 16 * a->report.largest_slab_tets);
  if (a->report.slab_splits + a->report.plane_shifts > 0) CHECK(a->report.unlayered_slabs > 0);
  CHECK((a->report.unlayered_slabs > 0) == (a->report.unlayered_seconds > 0));
  CHECK(a->report.unlayered_seconds <= a->report.layering_seconds);
#if defined(__SANITIZE_ADDRESS__)
  CHECK_FALSE(a->report.boundary_fitted);
  // Under the sanitizers one level is enough (a search takes minutes there); the optimised
  // build's run of this test checks determinism.
  return;
#endif
  // The sliver smoothing never lowers the smallest angle.
  CHECK(a->report.slivers.min_after_deg >= a->report.slivers.min_before_deg);
  CHECK(a->report.slivers.slivers_after <= a->report.slivers.slivers_before);
  // The boundary fitting brought it closer (checked and measured again: requireGoodLevel).
  CHECK(a->report.boundary_fitted);
  CHECK(a->report.fitting.vertices_moved > 0);
  CHECK(a->report.hausdorff_mm < a->report.hausdorff_before_fit_mm);
  // The same level again, on one thread (the per-slab steps run in parallel by default).
  options.threads = 1;
  auto b = lod::simplifyLayered(liver->mesh, options);
  REQUIRE(b.isOk());
  CHECK(a->mesh.positions == b->mesh.positions);
  CHECK(a->mesh.tets == b->mesh.tets);
}

TEST_CASE("simplify_layered: a level the quality pass takes below the budget is coarsened again, "
          "stopping earlier") {
  // The liver at 90 % on a 30 mm core: the coarsening reaches the target, then the quality
  // pass's 3-2 flips and edge removals take the level some 9 % lower, out of the budget.
  const lod::VoxelMeshResult* liver = test::liverVoxelMesh({12, 12, 5});
  if (!liver) return;
  lod::LayeredSimplifyOptions options{0.9};
  options.fixed_scale = 30;
  options.extra_slabs = 0;
  options.plane_refinements = 0;
  options.fit_boundary = false;
  options.smooth_slivers = false;
  // The 30 mm core was chosen for the slabs of the collapses alone (split where stuck): with
  // the sections' slabs the level has fewer slabs and lands below the budget at that spacing.
  options.layering = lod::SlabLayering::kCollapsesOnly;
  auto level = lod::simplifyLayered(liver->mesh, options);
  INFO(level.status().toString());
  REQUIRE(level.isOk());
  INFO(lod::formatLevelReport(level->report));
  CHECK(level->report.coarsening_rounds >= 2);
  CHECK(double(level->report.coarsening_goal) > level->report.target_tets);
  CHECK(level->report.coarsening.tets_after <= level->report.coarsening_goal);
  requireGoodLevel(liver->mesh, *level, 0.9);
}

TEST_CASE("simplify_layered: sliver collapses and plane edge splits leave fewer slivers, the "
          "count and the boundary") {
  // The liver at 90 % on a 30 mm core, with and without the sliver rounds (no fitting or
  // smoothing, which would move the boundary and the vertices afterwards).
  const lod::VoxelMeshResult* liver = test::liverVoxelMesh({12, 12, 5});
  if (!liver) return;
  lod::LayeredSimplifyOptions options{0.9};
  options.fixed_scale = 30;
  options.extra_slabs = 0;
  options.plane_refinements = 0;
  options.fit_boundary = false;
  options.smooth_slivers = false;
  // The 30 mm core was chosen for the slabs of the collapses alone (split where stuck): with
  // the sections' slabs the level has fewer slabs and lands below the budget at that spacing.
  options.layering = lod::SlabLayering::kCollapsesOnly;
  lod::LayeredSimplifyOptions off = options;
  off.sliver_collapse_deg = 0;
  lod::LayeredSimplifyOptions inside_only = options;  // contour vertices stay
  inside_only.sliver_contour_ratio = 0;
  auto with = lod::simplifyLayered(liver->mesh, inside_only);
  auto without = lod::simplifyLayered(liver->mesh, off);
  auto along = lod::simplifyLayered(liver->mesh, options);
  REQUIRE(with.isOk());
  REQUIRE(without.isOk());
  REQUIRE(along.isOk());
  INFO(lod::formatLevelReport(with->report));
  INFO(lod::formatLevelReport(without->report));
  requireGoodLevel(liver->mesh, *with, 0.9);
  const lod::LevelReport& w = with->report;
  const lod::LevelReport& wo = without->report;
  CHECK(w.sliver_rounds >= 1);
  CHECK(w.sliver_collapses.removed_shared + w.sliver_collapses.removed_single > 0);
  CHECK(w.refinement.edges_split > 0);
  CHECK(wo.sliver_rounds == 0);
  CHECK(wo.refinement.edges_split == 0);
  // The splits gave the collapses' tets back: the count the search found stays, within the
  // few tets the flips after each round take.
  CHECK(std::abs(double(w.refinement.tets_after) - double(w.sliver_collapses.tets_before)) <=
        0.01 * double(w.sliver_collapses.tets_before));
  // Fewer tets below 5 and 10 degrees, and the same boundary (collapses inside the planes'
  // regions, splits at exact midpoints): the same volume and distance, up to the sampling.
  CHECK(w.tets_below[1] < wo.tets_below[1]);
  CHECK(w.tets_below[2] < wo.tets_below[2]);
  CHECK(w.volume == Approx(wo.volume).epsilon(1e-9));
  CHECK(w.hausdorff_mm == Approx(wo.hausdorff_mm).epsilon(0.02));
  // Along the contours too (the default): fewer slivers still, the contours moved by at most
  // the ratio of the thinning tolerance, the count within 1 %.
  INFO(lod::formatLevelReport(along->report));
  requireGoodLevel(liver->mesh, *along, 0.9);
  const lod::LevelReport& a = along->report;
  CHECK(a.sliver_collapses.removed_contour > 0);
  CHECK(a.tets_below[1] <= w.tets_below[1]);
  CHECK(std::abs(double(a.refinement.tets_after) - double(a.sliver_collapses.tets_before)) <=
        0.01 * double(a.sliver_collapses.tets_before));
  CHECK(a.hausdorff_mm <=
        wo.hausdorff_mm * 1.02 + options.sliver_contour_ratio * a.tolerance);
}

TEST_CASE("simplify_layered: in place gives the same level and leaves the input as it was") {
  // The liver's voxel mesh is on a lattice, so the in-place call snaps it for the search and
  // must put the positions back before the fitting (which measures against the original).
  const lod::VoxelMeshResult* liver = test::liverVoxelMesh({12, 12, 5});
  if (!liver) return;
  lod::LayeredSimplifyOptions options{0.9};
  options.fixed_scale = 30;
  options.extra_slabs = 0;
  options.plane_refinements = 0;
#if defined(__SANITIZE_ADDRESS__)
  // The fitting takes most of the time; under the sanitizers the search alone (the optimised
  // build checks that the fitting sees the original positions).
  options.fit_boundary = false;
  options.smooth_slivers = false;
#endif
  auto copied = lod::simplifyLayered(liver->mesh, options);
  INFO(copied.status().toString());
  REQUIRE(copied.isOk());
  lod::TetMesh mesh = liver->mesh;
  auto in_place = lod::simplifyLayeredInPlace(mesh, options);
  REQUIRE(in_place.isOk());
  CHECK(mesh.positions == liver->mesh.positions);
  CHECK(mesh.tets == liver->mesh.tets);
  CHECK(mesh.tet_labels == liver->mesh.tet_labels);
  CHECK(in_place->mesh.positions == copied->mesh.positions);
  CHECK(in_place->mesh.tets == copied->mesh.tets);
  CHECK(in_place->report.hausdorff_mm == copied->report.hausdorff_mm);
  CHECK(in_place->report.hausdorff_before_fit_mm == copied->report.hausdorff_before_fit_mm);
  CHECK(in_place->report.boundary_fitted == copied->report.boundary_fitted);
  // An input the method refuses is left as it was too.
  lod::TetMesh two_labels = liver->mesh;
  two_labels.tet_labels.assign(two_labels.tetCount(), 1);
  two_labels.tet_labels.back() = 2;
  const lod::TetMesh before = two_labels;
  auto refused = lod::simplifyLayeredInPlace(two_labels, options);
  CHECK(refused.status().code() == StatusCode::kInvalidArgument);
  CHECK(two_labels.positions == before.positions);
  // Bit for bit, -0 included (the snap's keys do not tell -0 from +0): the mesh moved so that
  // its lowest x is 0, written as -0.
  lod::TetMesh signed_zeros = liver->mesh;
  float min_x = signed_zeros.positions[0];
  for (size_t v = 0; v < signed_zeros.vertexCount(); ++v)
    min_x = std::min(min_x, signed_zeros.positions[3 * v]);
  size_t negative = 0;
  for (size_t v = 0; v < signed_zeros.vertexCount(); ++v) {
    float& x = signed_zeros.positions[3 * v];
    x -= min_x;
    if (x == 0.0f) {
      x = -0.0f;
      ++negative;
    }
  }
  REQUIRE(negative > 0);
  const lod::TetMesh signed_before = signed_zeros;
  auto moved = lod::simplifyLayeredInPlace(signed_zeros, options);
  REQUIRE(moved.isOk());
  REQUIRE(signed_zeros.positions.size() == signed_before.positions.size());
  CHECK(std::memcmp(signed_zeros.positions.data(), signed_before.positions.data(),
                    signed_zeros.positions.size() * sizeof(float)) == 0);
}

TEST_CASE("simplify_layered: bad input gets one clear error") {
  // Not layered: a single tet spanning three planes.
  lod::TetMesh skew;
  skew.positions = {0, 0, 0, 1, 0, 0, 0, 1, 1, 0, 0, 2};
  skew.tets = {0, 1, 2, 3};
  auto r = lod::simplifyLayered(skew, lod::LayeredSimplifyOptions{0.5});
  REQUIRE_FALSE(r.isOk());
  CHECK(r.status().code() == StatusCode::kNotLayered);
  CHECK(r.status().message().find("tet 0") != std::string::npos);

  lod::TetMesh cube = test::unitCubeMesh(3);
  auto bad_rate = lod::simplifyLayered(cube, lod::LayeredSimplifyOptions{1.0});
  CHECK(bad_rate.status().code() == StatusCode::kInvalidArgument);
  auto nan_rate = lod::simplifyLayered(cube, lod::LayeredSimplifyOptions{std::nan("")});
  CHECK(nan_rate.status().code() == StatusCode::kInvalidArgument);

  lod::TetMesh two_labels = cube;
  two_labels.tet_labels.assign(cube.tetCount(), 1);
  two_labels.tet_labels.back() = 2;
  auto labels = lod::simplifyLayered(two_labels, lod::LayeredSimplifyOptions{0.5});
  CHECK(labels.status().code() == StatusCode::kInvalidArgument);
  CHECK(labels.status().message().find("label") != std::string::npos);

  lod::TetMesh nan_mesh = cube;
  nan_mesh.positions[4] = std::nanf("");
  auto nan_pos = lod::simplifyLayered(nan_mesh, lod::LayeredSimplifyOptions{0.5});
  CHECK(nan_pos.status().code() == StatusCode::kInvalidMesh);

  // A tiny input cannot lose 99 % of its tets and stay a closed solid.
  lod::TetMesh voxel = test::unitCubeMesh(1);
  auto tiny = lod::simplifyLayered(voxel, lod::LayeredSimplifyOptions{0.99});
  REQUIRE_FALSE(tiny.isOk());
  CHECK(tiny.status().code() == StatusCode::kUnreachable);
  CHECK(tiny.status().message().find("needs") != std::string::npos);
}

TEST_CASE("simplify_layered: a part too small for the rate makes it unreachable, with the reason") {
  // The block and voxel of blockAndVoxel: at 90 % (3 layers per slab) the voxel touches one
  // kept plane of its slab only, so every level would lose it.
  const lod::TetMesh mesh = blockAndVoxel();
  REQUIRE(lod::checkTetMesh(mesh).components == 2);
  lod::LayeredSimplifyOptions paper{0.9};
  paper.extra_slabs = 0;  // on more slabs the voxel can keep a slab of its own (test below)
  auto level = lod::simplifyLayered(mesh, paper);
  REQUIRE_FALSE(level.isOk());
  INFO(level.status().toString());
  CHECK(level.status().code() == StatusCode::kUnreachable);
  CHECK(level.status().message().find("needs") != std::string::npos);
  CHECK(level.status().message().find("part") != std::string::npos);
  // The same failure at every scale ends each search after max_repeated_failures attempts: the
  // first search and the three tolerance searches after it build at most 4 levels each.
  const std::string& message = level.status().message();
  const size_t at = message.find("each of the ");
  REQUIRE(at != std::string::npos);
  CHECK(std::stoi(message.substr(at + 12)) <= 4 * 4);

  lod::LayeredSimplifyOptions no_failures = paper;
  no_failures.max_repeated_failures = 0;
  CHECK(lod::simplifyLayered(mesh, no_failures).status().code() ==
        StatusCode::kInvalidArgument);
}

TEST_CASE("simplify_layered: a rate at which every part vanishes is unreachable, with the reason") {
  // Random blobs of 1 896 tets on few layers: at 99 % (M = 10) one slab holds every layer, and
  // each part touches only one of its kept planes.
  std::string kind;
  lod::VoxelMask mask = test::randomVolume(10, {18, 16, 14}, &kind);
  auto voxels = lod::meshVoxels(mask, {});
  REQUIRE(voxels.isOk());
  REQUIRE(voxels->mesh.tetCount() == 1896);
  lod::LayeredSimplifyOptions paper{0.99};
  paper.extra_slabs = 0;  // the paper's single slab
  auto level = lod::simplifyLayered(voxels->mesh, paper);
  REQUIRE_FALSE(level.isOk());
  INFO(level.status().toString());
  CHECK(level.status().code() == StatusCode::kUnreachable);
  CHECK(level.status().message().find("needs") != std::string::npos);
  // More slabs do not reach 19 tets either, and the message says they were tried.
  auto more = lod::simplifyLayered(voxels->mesh, lod::LayeredSimplifyOptions{0.99});
  REQUIRE_FALSE(more.isOk());
  INFO(more.status().toString());
  CHECK(more.status().code() == StatusCode::kUnreachable);
  CHECK(more.status().message().find(level.status().message()) == 0);
  CHECK(more.status().message().find("(extra slabs) no level was reached either") !=
        std::string::npos);
}

TEST_CASE("simplify_layered: extra slabs keep a part the paper's slabs lose") {
  // The block and voxel of blockAndVoxel: at 90 % the paper's 3 slabs of 3 layers lose the
  // voxel in layer 4, but with more slabs it can lie in a slab of its own.
  const lod::TetMesh mesh = blockAndVoxel();
  lod::LayeredSimplifyOptions options{0.9};
  options.extra_slabs = 3;
  auto level = lod::simplifyLayered(mesh, options);
  INFO((level ? lod::formatLevelReport(level->report) : level.status().toString()));
  REQUIRE(level.isOk());
  const lod::LevelReport& r = level->report;
  CHECK(r.paper_layers == 3);
  CHECK(r.extra_slabs >= 1);
  CHECK(r.extra_slabs_tried == 3);
  CHECK(r.layers >= r.paper_layers + r.extra_slabs);
  requireGoodLevel(mesh, *level, 0.9);  // valid, on budget, both parts, on input planes
  CHECK(lod::formatLevelReport(r).find("3 + " + std::to_string(r.extra_slabs) + " slabs") !=
        std::string::npos);
  CHECK_FALSE(r.search_reduced);  // kAuto on a small input: the full search
  // A reduced search tries the paper's count only (and rebuilds nothing): here it loses the
  // voxel, so the rate is out of reach, and the message does not mention extra slabs.
  options.search = lod::SearchEffort::kReduced;
  auto reduced = lod::simplifyLayered(mesh, options);
  REQUIRE_FALSE(reduced.isOk());
  INFO(reduced.status().toString());
  CHECK(reduced.status().code() == StatusCode::kUnreachable);
  CHECK(reduced.status().message().find("extra slabs") == std::string::npos);
}

TEST_CASE(
    "simplify_layered: a reduced search on the liver starts at a finer tolerance and steps by a "
    "count model and stops its refinements near the slab error") {
  const lod::VoxelMeshResult* liver = test::liverVoxelMesh({12, 12, 5});
  if (!liver) return;
  lod::LayeredSimplifyOptions options{0.9};
  options.search = lod::SearchEffort::kReduced;
  std::vector<std::string> trace;
  options.trace = [&](const std::string& line) { trace.push_back(line); };
  auto level = lod::simplifyLayered(liver->mesh, options);
  REQUIRE(level.isOk());
  requireGoodLevel(liver->mesh, *level, 0.9);
  const lod::LevelReport& r = level->report;
  CHECK(r.search_reduced);
  CHECK(r.extra_slabs_tried == 0);
  CHECK(r.plane_rebuilds == 0);
  REQUIRE(r.plane_estimate_mm > 0);
  std::string all;
  for (const std::string& line : trace) all += line + "\n";
  INFO(all);
  // No finer contour tolerance than one halving below a quarter of the estimated worst slab
  // error, and the carved triangles' search left out.
  CHECK(r.tolerance > 0.125 * r.plane_estimate_mm);
  CHECK(all.find("carved triangles given back") == std::string::npos);
  // It starts at half the tolerance ratio and refines once at most: at least a quarter of it
  // (the full search goes down to an eighth).
  CHECK(r.tolerance >= 0.25 * options.tolerance_ratio * r.scale * (1 - 1e-9));
  CHECK(r.tolerance <= 0.5 * options.tolerance_ratio * r.scale * (1 + 1e-9));
  // Each search's tries (the trace names those outside the budget; a search starts again at
  // try 1): each step goes towards the target (coarser after too many tets, finer after too
  // few) by a factor of at most 1.6 (and the spacing's rounding to the lattice), or stays
  // inside the bracket that the search's earlier tries made.
  std::vector<std::vector<std::pair<double, double>>> searches;  // core spacing, tets
  for (const std::string& line : trace) {
    int k = 0;
    double scale = 0, tets = 0;
    if (std::sscanf(line.c_str(), "try %d: core spacing %lf mm: %lf tets", &k, &scale, &tets) != 3)
      continue;
    if (k == 1 || searches.empty()) searches.emplace_back();
    searches.back().emplace_back(scale, tets);
  }
  REQUIRE(searches.size() >= 2);
  const double target = 0.1 * double(liver->mesh.tetCount());
  size_t steps = 0;
  for (const auto& tries : searches) {
    double s_lo = 0, s_hi = INFINITY;  // too many tets at s_lo, too few at s_hi
    for (size_t i = 0; i + 1 < tries.size(); ++i, ++steps) {
      const auto [scale, tets] = tries[i];
      const double next = tries[i + 1].first;
      INFO("try " << i + 1 << ": " << scale << " mm, " << tets << " tets; next " << next);
      if (tets > target) {
        s_lo = std::max(s_lo, scale);
        CHECK(next > scale);
      } else {
        s_hi = std::min(s_hi, scale);
        CHECK(next < scale);
      }
      if (s_lo > 0 && std::isfinite(s_hi)) {
        CHECK(next > s_lo);
        CHECK(next < s_hi);
      } else {
        CHECK(std::max(next / scale, scale / next) <= 1.6 * 1.05);
      }
    }
  }
  CHECK(steps >= 2);
}

TEST_CASE("simplify_layered: slabs the collapses cannot layer are built from their sections, not "
          "split") {
  const lod::VoxelMeshResult* liver = test::liverVoxelMesh({12, 12, 5});
  if (!liver) return;
  // One build at a fixed core spacing (no budget search) per way of layering.
  lod::LayeredSimplifyOptions options = oneBuildOptions();
  const lod::MeshReport in = lod::checkTetMesh(liver->mesh);
  lod::LevelReport reports[3];
  const lod::SlabLayering ways[3] = {lod::SlabLayering::kCollapsesOnly,
                                     lod::SlabLayering::kCollapses, lod::SlabLayering::kSections};
  for (int w = 0; w < 3; ++w) {
    options.layering = ways[w];
    auto level = lod::simplifyLayered(liver->mesh, options);
    INFO("layering " << w << ": " << level.status().toString());
    REQUIRE(level.isOk());
    INFO(lod::formatLevelReport(level->report));
    test::requireValidTetMesh(level->mesh);
    const lod::MeshReport out = lod::checkTetMesh(level->mesh);
    CHECK(out.components == in.components);
    CHECK(out.boundary_components == in.boundary_components);
    CHECK(out.layers.layered);
    CHECK(level->report.layering == ways[w]);
    CHECK(level->report.hausdorff_percent < 6.0);  // no fitting, the paper's planes
    reports[w] = level->report;
  }
  const lod::LevelReport &only = reports[0], &collapses = reports[1], &sections = reports[2];
  // The collapses alone get stuck on this liver and split slabs; with the sections to fall back
  // on, some of those slabs are built whole, so the level has fewer splits and slabs.
  CHECK(only.surface.sections.slabs == 0);
  CHECK(only.slab_splits > 0);
  CHECK(collapses.surface.sections.slabs > 0);
  CHECK(collapses.slab_splits < only.slab_splits);
  CHECK(collapses.layers < only.layers);
  // Built from their sections first, every slab of two or more layers that allows it is.
  CHECK(sections.surface.sections.slabs >= collapses.surface.sections.slabs);
  CHECK(sections.slab_splits <= collapses.slab_splits);
  // What the section builds changed is counted and bounded (10 % of the regions by default).
  for (const lod::LevelReport* r : {&collapses, &sections})
    CHECK(r->surface.sections.lost_area + r->surface.sections.gained_area >= 0);
  CHECK(sections.surface.sections.triangles > 0);
}

TEST_CASE("simplify_layered: with the collapses, a slab above sections_first_tets is built from "
          "its sections first") {
  const lod::VoxelMeshResult* liver = test::liverVoxelMesh({12, 12, 5});
  if (!liver) return;
  lod::LayeredSimplifyOptions options = oneBuildOptions();
  // Every slab of two or more layers counts as large: the collapses' layering then builds the
  // same level as the sections' (both try the sections first, the same collapses after).
  options.layering = lod::SlabLayering::kCollapses;
  options.sections_first_tets = 1;
  auto first = lod::simplifyLayered(liver->mesh, options);
  REQUIRE(first.isOk());
  test::requireValidTetMesh(first->mesh);
  CHECK(first->report.layering == lod::SlabLayering::kCollapses);
  options.layering = lod::SlabLayering::kSections;
  auto sections = lod::simplifyLayered(liver->mesh, options);
  REQUIRE(sections.isOk());
  CHECK(first->mesh.tets == sections->mesh.tets);
  CHECK(first->mesh.positions == sections->mesh.positions);
  CHECK(first->report.surface.sections.slabs == sections->report.surface.sections.slabs);
  // No slab above the threshold (its default, 20 000 tets, is above every slab of this liver):
  // the collapses come first and get stuck on some slabs, which then come from their sections;
  // a different level.
  options.layering = lod::SlabLayering::kCollapses;
  options.sections_first_tets = 0;
  auto collapses = lod::simplifyLayered(liver->mesh, options);
  REQUIRE(collapses.isOk());
  CHECK(collapses->report.surface.sections.slabs > 0);
  CHECK(collapses->report.surface.sections.slabs < sections->report.surface.sections.slabs);
  CHECK(collapses->mesh.tets != sections->mesh.tets);
}

TEST_CASE("simplify_layered: a shared-plane vertex pinched in a wide fan of the two caps is mended "
          "over several rounds") {
  // Seed 2 of the random volumes (noise) at 75 % and this core spacing: after the conformity a
  // vertex of plane 4 has cap triangles of the lower slab on one side and of the upper one on
  // the other, two cones meeting at it; a notch filled at a neighbouring vertex and then one
  // at the vertex itself (a walk of five wall faces) make it one disk. With one round, or walks
  // of at most four faces, every build of this search was invalid there.
  std::string kind;
  lod::VoxelMask mask = test::randomVolume(2, {18, 16, 14}, &kind);
  auto voxels = lod::meshVoxels(mask, {});
  REQUIRE(voxels.isOk());
  lod::LayeredSimplifyOptions options{0.75};
  options.fixed_scale = 1.07675;
  options.extra_slabs = 0;
  options.plane_refinements = 0;
  auto level = lod::simplifyLayered(voxels->mesh, options);
  INFO((level ? lod::formatLevelReport(level->report) : level.status().toString()));
  REQUIRE(level.isOk());
  test::requireValidTetMesh(level->mesh);
  const lod::MeshReport in = lod::checkTetMesh(voxels->mesh);
  const lod::MeshReport out = lod::checkTetMesh(level->mesh);
  CHECK(out.components == in.components);
  CHECK(out.boundary_components == in.boundary_components);
  CHECK(out.layers.layered);
  size_t mended = 0;
  for (const lod::FallbackCount& f : level->report.fallbacks)
    if (f.what.find("pinched shared-plane vertex") != std::string::npos) mended += f.count;
  CHECK(mended >= 1);
}
