// Tests of the kept-plane choice (lod/src/plane_choice.cpp): the slab error estimate on shapes
// whose answer is known, the dynamic program against brute force, and its effect on a level.
#include "tetlod/lod/plane_choice.h"

#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <functional>
#include <random>

#include "atlas_fixture.h"
#include "random_volumes.h"
#include "tetlod/lod/layered_model.h"
#include "tetlod/lod/mesh_check.h"
#include "tetlod/lod/simplify_layered.h"
#include "tetlod/lod/voxel_mesher.h"

using namespace tetlod;
using namespace tetlod::lod;

namespace {

struct Meshed {
  TetMesh mesh;
  LayeredModel model;
};

Meshed meshOf(test::Dims dims, const std::function<bool(int64_t, int64_t, int64_t)>& inside,
              std::array<double, 3> spacing = {1.0, 1.0, 1.0}) {
  VoxelMask mask = test::emptyMask(dims, spacing);
  for (int64_t k = 0; k < dims[2]; ++k)
    for (int64_t j = 0; j < dims[1]; ++j)
      for (int64_t i = 0; i < dims[0]; ++i)
        if (inside(i, j, k)) mask.inside[mask.index(i, j, k)] = 1;
  auto voxels = meshVoxels(mask, {});
  REQUIRE(voxels.isOk());
  auto model = analyzeLayeredModel(voxels->mesh);
  REQUIRE(model.isOk());
  return {std::move(voxels->mesh), std::move(*model)};
}

std::vector<size_t> uniformPlanes(size_t layers, size_t slabs) {
  // Every M-th plane for M = ceil(layers / slabs), as groupLayers cuts them.
  const size_t m = (layers + slabs - 1) / slabs;
  std::vector<size_t> planes;
  for (size_t p = 0; p < layers; p += m) planes.push_back(p);
  planes.push_back(layers);
  REQUIRE(planes.size() == slabs + 1);
  return planes;
}

// A 10 x 10 block on a 2 x 2 column: the section changes at plane `step` only.
Meshed columnThenBlock(int64_t step) {
  return meshOf({14, 14, 12}, [step](int64_t i, int64_t j, int64_t k) {
    if (k < step) return i >= 6 && i < 8 && j >= 6 && j < 8;
    return i >= 2 && i < 12 && j >= 2 && j < 12;
  });
}

struct Scored {
  double worst = 0, sum = 0;
};

Scored scoreOf(const SlabErrorTable& t, const std::vector<size_t>& planes) {
  Scored s;
  for (size_t i = 0; i + 1 < planes.size(); ++i) {
    const double e = planes[i + 1] - planes[i] > t.span ? INFINITY : t.error(planes[i], planes[i + 1]);
    s.worst = std::max(s.worst, e);
    s.sum += e;
  }
  return s;
}

}  // namespace

TEST_CASE("plane_choice: a prism's slabs have no error and keep the paper's planes") {
  const Meshed prism = meshOf({8, 7, 9}, [](int64_t i, int64_t j, int64_t) {
    return i >= 1 && i < 7 && j >= 1 && j < 6 && !(i >= 3 && i < 5 && j == 3);
  });
  REQUIRE(prism.model.layerCount() == 9);
  auto table = slabErrorTable(prism.mesh, prism.model, 9);
  REQUIRE(table.isOk());
  for (size_t a = 0; a < 9; ++a)
    for (size_t b = a + 1; b <= 9; ++b) CHECK(table->error(a, b) == 0.0);
  const std::vector<size_t> uniform = uniformPlanes(9, 3);
  auto choice = chooseKeptPlanes(prism.mesh, prism.model, 3, uniform);
  REQUIRE(choice.isOk());
  CHECK(choice->kept_planes == uniform);
  CHECK(choice->estimate_mm == 0.0);
}

TEST_CASE("plane_choice: the plane a section changes on is kept") {
  const Meshed m = columnThenBlock(4);
  REQUIRE(m.model.layerCount() == 12);
  const std::vector<size_t> uniform = uniformPlanes(12, 4);  // 0 3 6 9 12: skips plane 4
  auto table = slabErrorTable(m.mesh, m.model, 12);
  REQUIRE(table.isOk());
  // Slabs that do not span plane 4 are prisms; those that do miss the block's overhang.
  for (size_t a = 0; a < 12; ++a)
    for (size_t b = a + 1; b <= 12; ++b) {
      INFO("slab " << a << " .. " << b);
      if (a < 4 && b > 4)
        CHECK(table->error(a, b) >= 0.5);  // the overhang is 4 voxels wide
      else
        CHECK(table->error(a, b) == 0.0);
    }
  auto choice = chooseKeptPlanes(*table, 4, uniform);
  REQUIRE(choice.isOk());
  CHECK(std::count(choice->kept_planes.begin(), choice->kept_planes.end(), size_t(4)) == 1);
  CHECK(choice->estimate_mm == 0.0);
  CHECK(choice->uniform_estimate_mm >= 1.0);
  CHECK(choice->kept_planes.size() == 5);
}

TEST_CASE("plane_choice: the dynamic program agrees with brute force") {
  std::mt19937 rng(7);
  for (int round = 0; round < 40; ++round) {
    SlabErrorTable t;
    t.planes = 4 + size_t(round % 7);  // 3 .. 9 layers
    const size_t layers = t.planes - 1;
    t.span = round % 3 == 0 ? 3 : layers;
    t.errors.assign(t.planes * t.span, 0.0);
    std::uniform_int_distribution<int> value(0, 5);  // few values: many ties
    for (size_t a = 0; a < t.planes; ++a)
      for (size_t b = a + 2; b <= layers && b <= a + t.span; ++b)
        t.errors[a * t.span + (b - a - 1)] = 0.5 * value(rng);
    for (PlaneObjective objective : {PlaneObjective::kWorstSlab, PlaneObjective::kSlabSum})
    for (size_t slabs = 1; slabs <= layers; ++slabs) {
      const bool by_sum = objective == PlaneObjective::kSlabSum;
      INFO("round " << round << ", " << layers << " layers, span " << t.span << ", " << slabs
                    << " slabs, " << (by_sum ? "sum" : "worst"));
      // Every choice of slabs - 1 inner planes.
      Scored best{INFINITY, INFINITY};
      std::vector<size_t> any_feasible;
      for (uint32_t bits = 0; bits < (1u << (layers - 1)); ++bits) {
        std::vector<size_t> planes{0};
        for (size_t p = 1; p < layers; ++p)
          if (bits & (1u << (p - 1))) planes.push_back(p);
        planes.push_back(layers);
        if (planes.size() != slabs + 1) continue;
        const Scored s = scoreOf(t, planes);
        if (!std::isfinite(s.worst)) continue;
        if (any_feasible.empty()) any_feasible = planes;
        const bool better = by_sum ? (s.sum < best.sum || (s.sum == best.sum && s.worst < best.worst))
                                   : (s.worst < best.worst || (s.worst == best.worst && s.sum < best.sum));
        if (better) best = s;
      }
      // A uniform reference: the first feasible choice, or any when none is.
      std::vector<size_t> reference = any_feasible;
      if (reference.empty()) {
        for (size_t p = 0; p < slabs; ++p) reference.push_back(p);
        reference.push_back(layers);
      }
      auto choice = chooseKeptPlanes(t, slabs, reference, objective);
      if (any_feasible.empty()) {
        CHECK_FALSE(choice.isOk());
        continue;
      }
      REQUIRE(choice.isOk());
      REQUIRE(choice->kept_planes.size() == slabs + 1);
      CHECK(choice->kept_planes.front() == 0);
      CHECK(choice->kept_planes.back() == layers);
      for (size_t i = 1; i < choice->kept_planes.size(); ++i)
        CHECK(choice->kept_planes[i] > choice->kept_planes[i - 1]);
      const Scored got = scoreOf(t, choice->kept_planes);
      CHECK(got.worst == best.worst);
      CHECK(got.sum == best.sum);
      CHECK(choice->estimate_mm == got.worst);
      CHECK(choice->uniform_estimate_mm == scoreOf(t, reference).worst);
    }
  }
}

TEST_CASE("plane_choice: bad arguments are refused") {
  SlabErrorTable t;
  t.planes = 7;
  t.span = 6;
  t.errors.assign(7 * 6, 0.0);
  CHECK(chooseKeptPlanes(t, 0, {0, 6}).status().code() == StatusCode::kInvalidArgument);
  CHECK(chooseKeptPlanes(t, 7, {0, 1, 2, 3, 4, 5, 6, 6}).status().code() ==
        StatusCode::kInvalidArgument);
  CHECK(chooseKeptPlanes(t, 2, {0, 3}).status().code() == StatusCode::kInvalidArgument);
  CHECK(chooseKeptPlanes(t, 2, {0, 4, 3}).status().code() == StatusCode::kInvalidArgument);
  CHECK(chooseKeptPlanes(t, 2, {1, 3, 6}).status().code() == StatusCode::kInvalidArgument);
  auto ok = chooseKeptPlanes(t, 2, {0, 3, 6});
  REQUIRE(ok.isOk());
  CHECK(ok->kept_planes == std::vector<size_t>{0, 3, 6});  // all ties: the uniform planes
  const Meshed m = columnThenBlock(4);
  PlaneChoiceOptions coarse;
  coarse.raster_cells = 2;
  CHECK(chooseKeptPlanes(m.mesh, m.model, 4, uniformPlanes(12, 4), coarse).status().code() ==
        StatusCode::kInvalidArgument);
  CHECK(slabErrorTable(m.mesh, m.model, 0).status().code() == StatusCode::kInvalidArgument);
}

TEST_CASE("plane_choice: the chosen planes give a closer level than every M-th plane") {
  // A block that widens by two voxels on one side at plane 4.
  const Meshed m = meshOf({11, 10, 12}, [](int64_t i, int64_t j, int64_t k) {
    return i >= 1 && i < (k < 4 ? 7 : 9) && j >= 1 && j < 9;
  });
  LayeredSimplifyOptions options;
  options.rate = 0.9;  // M = 3: planes 0 3 6 9 12 on the paper's grouping
  options.tolerance_refinements = 0;  // the planes are under test, not the contour tolerance
  options.plane_refinements = 0;      // the first choice (its refinement is tested below)
  options.fill_plane_notches = false;  // the planes are under test (fills: pinch_repair_test)
  options.extra_slabs = 0;             // the paper's count of planes
  auto adaptive = simplifyLayered(m.mesh, options);
  REQUIRE(adaptive.isOk());
  options.adaptive_planes = false;
  auto uniform = simplifyLayered(m.mesh, options);
  REQUIRE(uniform.isOk());
  INFO(formatLevelReport(adaptive->report));
  INFO(formatLevelReport(uniform->report));
  CHECK(adaptive->report.adaptive_planes);
  CHECK_FALSE(uniform->report.adaptive_planes);
  CHECK(uniform->report.kept_planes == std::vector<size_t>{0, 3, 6, 9, 12});
  CHECK(std::count(adaptive->report.kept_planes.begin(), adaptive->report.kept_planes.end(),
                   size_t(4)) == 1);
  CHECK(adaptive->report.hausdorff_mm < 0.5 * uniform->report.hausdorff_mm);
}

TEST_CASE("plane_choice: planes chosen again with measured slab errors give a closer level") {
  // AAL Thalamus_R at 2 x 2 x 1 (23 layers) at 90 %: the estimate of the chosen planes' worst
  // slab is below what the level measures there, so the table learns the measured distances
  // and a second choice is built; the closer level is kept.
#if defined(__SANITIZE_ADDRESS__)
  return;  // three budget searches: minutes under the sanitizers
#endif
  const VoxelMeshResult* thalamus = test::atlasVoxelMesh("aal.nii.gz", 78, {2, 2, 1});
  if (!thalamus) return;
  LayeredSimplifyOptions options;
  options.rate = 0.9;
  options.tolerance_refinements = 0;
  options.plane_refinements = 0;
  options.extra_slabs = 0;  // the paper's count of planes (extra slabs: simplify_layered_test)
  // Measured for the collapses alone: with one visiting order before the slabs built from their
  // sections, this case's level with the planes chosen again came out farther (1.87 mm against
  // 1.58 mm).
  options.layering = SlabLayering::kCollapsesOnly;
  auto first = simplifyLayered(thalamus->mesh, options);
  REQUIRE(first.isOk());
  options.plane_refinements = 2;
  auto refined = simplifyLayered(thalamus->mesh, options);
  REQUIRE(refined.isOk());
  INFO(formatLevelReport(first->report));
  INFO(formatLevelReport(refined->report));
  CHECK(first->report.plane_rebuilds == 0);
  CHECK_FALSE(first->report.planes_refined);
  CHECK(first->report.hausdorff_mm > first->report.plane_estimate_mm);
  CHECK(refined->report.plane_rebuilds >= 1);
  CHECK(refined->report.planes_refined);
  CHECK(refined->report.kept_planes != first->report.kept_planes);
  CHECK(refined->report.hausdorff_mm < first->report.hausdorff_mm);
  // Still a level of the budget.
  const double target = 0.1 * double(thalamus->mesh.tetCount());
  CHECK(std::abs(double(refined->mesh.tetCount()) - target) <= 0.05 * target);
  CHECK(checkTetMesh(refined->mesh).valid());
}
