// Tests of the in-plane coarsening of a conforming level (plane_coarsening.h).
#include "tetlod/lod/plane_coarsening.h"

#include <catch2/catch.hpp>
#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <set>

#include "../../lod/src/slab_quality.h"
#include "liver_fixture.h"
#include "mesh_asserts.h"
#include "tetlod/lod/layered_model.h"
#include "tetlod/lod/mesh_check.h"
#include "tetlod/lod/plane_conformity.h"
#include "tetlod/lod/predicates.h"
#include "tetlod/lod/slab_mesh.h"
#include "tetlod/lod/surface_distance.h"

using namespace tetlod;
using namespace tetlod::lod;

namespace {

std::vector<SlabMesh> liverSlabs() { return test::liverOneLayerSlabs(); }

double volume(const TetMesh& mesh) { return checkTetMesh(mesh).tet_volume; }

/// `after` has the parts, boundary shells and planes of `before`, and its boundary is within
/// `tolerance` (mm) of before's; returns that distance.
double requireSamePartsWithin(const TetMesh& before, const TetMesh& after, double tolerance) {
  const MeshReport a = checkTetMesh(before), b = checkTetMesh(after);
  CHECK(b.components == a.components);
  CHECK(b.boundary_components == a.boundary_components);
  CHECK(b.layers.planes == a.layers.planes);
  const double d = boundaryDistance(before, after, {}).hausdorff;
  CHECK(d <= tolerance * (1 + 1e-6));
  return d;
}

}  // namespace

TEST_CASE("plane_coarsening: collapsing plane vertices keeps a conforming, valid level and its "
          "volume") {
  std::vector<SlabMesh> slabs = liverSlabs();
  if (slabs.empty()) return;
  const TetMesh before = assembleLevel(slabs, 1);
  test::requireValidTetMesh(before);
  PlaneCoarseningStats stats;
  REQUIRE(coarsenLevelPlanes(slabs, {}, &stats).isOk());
  const TetMesh after = assembleLevel(slabs, 1);
  // Conforming on both shared planes, closed and manifold: the checker sees one valid mesh.
  test::requireValidTetMesh(after);
  CHECK(stats.tets_before == before.tetCount());
  CHECK(stats.tets_after == after.tetCount());
  CHECK(after.tetCount() < before.tetCount());
  CHECK(stats.removed_shared > 0);
  CHECK(after.vertexCount() + stats.removed_shared + stats.removed_single == before.vertexCount());
  // Only vertices inside the plane regions move: the solid is the same.
  CHECK(volume(after) == Approx(volume(before)).epsilon(1e-9));
  const MeshReport a = checkTetMesh(before), b = checkTetMesh(after);
  CHECK(b.components == a.components);
  CHECK(b.boundary_components == a.boundary_components);
  CHECK(b.layers.planes == a.layers.planes);
  std::printf("plane coarsening liver layers 9-11: tets %zu -> %zu, %zu shared and %zu one-side "
              "vertices collapsed, %zu refused\n",
              stats.tets_before, stats.tets_after, stats.removed_shared, stats.removed_single,
              stats.refused);
}

TEST_CASE("plane_coarsening: stops at the target and is deterministic") {
  std::vector<SlabMesh> slabs = liverSlabs();
  if (slabs.empty()) return;
  size_t total = 0;
  for (const SlabMesh& s : slabs) total += s.tetCount();
  const size_t target = total - 40;
  std::vector<SlabMesh> once = slabs, twice = slabs;
  PlaneCoarseningStats stats;
  REQUIRE(coarsenLevelPlanes(once, {target, 0.0}, &stats).isOk());
  REQUIRE(coarsenLevelPlanes(twice, {target, 0.0}).isOk());
  CHECK(stats.tets_after <= target);
  CHECK(stats.tets_after + 12 >= target);  // one collapse removes a few tets, not dozens
  for (size_t i = 0; i < slabs.size(); ++i) {
    CHECK(once[i].tets == twice[i].tets);
    CHECK(once[i].positions == twice[i].positions);
  }
  test::requireValidTetMesh(assembleLevel(once, 1));
  // Nothing to do when the level is already small enough.
  std::vector<SlabMesh> same = slabs;
  REQUIRE(coarsenLevelPlanes(same, {total, 0.0}).isOk());
  for (size_t i = 0; i < slabs.size(); ++i) CHECK(same[i].tets == slabs[i].tets);
}

TEST_CASE("plane_coarsening: contour vertices move along their contours within the tolerance") {
  std::vector<SlabMesh> slabs = liverSlabs();
  if (slabs.empty()) return;
  const TetMesh before = assembleLevel(slabs, 1);
  std::vector<SlabMesh> inside_only = slabs;
  PlaneCoarseningStats inside_stats, stats;
  REQUIRE(coarsenLevelPlanes(inside_only, {}, &inside_stats).isOk());
  const double tolerance = 6.0;  // mm; half a downsampled voxel is 4.3 mm in x and y
  REQUIRE(coarsenLevelPlanes(slabs, {0, tolerance}, &stats).isOk());
  const TetMesh after = assembleLevel(slabs, 1);
  test::requireValidTetMesh(after);
  CHECK(stats.removed_contour > 0);
  CHECK(stats.tets_after < inside_stats.tets_after);
  CHECK(inside_stats.removed_contour == 0);
  // The boundary moved by at most the tolerance: every contour point stays within it in its
  // plane, and the lateral triangles between two planes follow their contours.
  const double hausdorff = requireSamePartsWithin(before, after, tolerance);
  CHECK(hausdorff > 0);
  std::printf("plane coarsening with contours (%.1f mm): tets %zu -> %zu (inside only %zu), %zu "
              "contour vertices moved, Hausdorff %.3f mm\n",
              tolerance, stats.tets_before, stats.tets_after, inside_stats.tets_after,
              stats.removed_contour, hausdorff);
  // Bad tolerances are refused.
  std::vector<SlabMesh> copy = liverSlabs();
  CHECK(coarsenLevelPlanes(copy, {0, -1.0}).code() == StatusCode::kInvalidArgument);
  CHECK(coarsenLevelPlanes(copy, {0, std::nan("")}).code() == StatusCode::kInvalidArgument);
}

namespace {

// Tets of the level with a dihedral angle below 10 degrees, as the checker counts them.
size_t below10(const TetMesh& mesh) {
  static_assert(kSliverDegrees[2] == 10.0, "the checker's third sliver angle");
  return checkTetMesh(mesh).tets_below[2];
}

// Makes slivers: every third vertex inside a shared plane's regions moves 92 % of the way to
// its first plane neighbour, on both slabs, where every tet of it stays positive.
size_t makeSlivers(std::vector<SlabMesh>& slabs) {
  const TetMesh level = assembleLevel(slabs, 1);
  std::map<std::array<uint32_t, 3>, int> faces;
  for (size_t t = 0; t < level.tetCount(); ++t)
    for (int f = 0; f < 4; ++f) {
      std::array<uint32_t, 3> key;
      for (int k = 0, n = 0; k < 4; ++k)
        if (k != f) key[n++] = level.tets[4 * t + k];
      std::sort(key.begin(), key.end());
      ++faces[key];
    }
  std::set<std::array<float, 3>> boundary;  // the level's boundary vertices
  for (const auto& [key, count] : faces)
    if (count == 1)
      for (uint32_t v : key)
        boundary.insert({level.positions[3 * size_t(v)], level.positions[3 * size_t(v) + 1],
                         level.positions[3 * size_t(v) + 2]});
  size_t moved = 0, seen = 0;
  for (size_t i = 0; i + 1 < slabs.size(); ++i) {
    SlabMesh& below = slabs[i];
    SlabMesh& above = slabs[i + 1];
    const uint32_t plane = below.top_plane;
    for (uint32_t v = 0; v < below.vertexCount(); ++v) {
      if (below.vertex_plane[v] != plane || boundary.count(below.position(v))) continue;
      if (seen++ % 3 != 0) continue;
      uint32_t u = UINT32_MAX;  // the first plane neighbour in below's tets
      for (size_t t = 0; t < below.tetCount() && u == UINT32_MAX; ++t) {
        const uint32_t* q = &below.tets[4 * t];
        if (std::find(q, q + 4, v) == q + 4) continue;
        for (int k = 0; k < 4; ++k)
          if (q[k] != v && below.vertex_plane[q[k]] == plane) u = q[k];
      }
      if (u == UINT32_MAX) continue;
      const std::array<float, 3> from = below.position(v), to = below.position(u);
      const std::array<float, 3> at = {from[0] + 0.92f * (to[0] - from[0]),
                                       from[1] + 0.92f * (to[1] - from[1]), from[2]};
      // Every tet of either slab at this point must stay positive.
      bool ok = true;
      std::vector<std::pair<SlabMesh*, uint32_t>> copies;
      for (SlabMesh* s : {&below, &above})
        for (uint32_t w = 0; w < s->vertexCount(); ++w)
          if (s->position(w) == from) copies.push_back({s, w});
      for (auto [s, w] : copies)
        for (size_t t = 0; t < s->tetCount() && ok; ++t) {
          const uint32_t* q = &s->tets[4 * t];
          if (std::find(q, q + 4, w) == q + 4) continue;
          double p[4][3];
          for (int k = 0; k < 4; ++k)
            for (int x = 0; x < 3; ++x)
              p[k][x] = q[k] == w ? double(at[x]) : double(s->positions[3 * size_t(q[k]) + x]);
          ok = orient3d(p[0], p[1], p[2], p[3]) > 0;
        }
      if (!ok) continue;
      for (auto [s, w] : copies)
        for (int x = 0; x < 3; ++x) s->positions[3 * size_t(w) + x] = at[x];
      ++moved;
    }
  }
  return moved;
}

}  // namespace

TEST_CASE("plane_coarsening: sliver collapses remove slivers and keep the boundary") {
  std::vector<SlabMesh> slabs = liverSlabs();
  if (slabs.empty()) return;
  REQUIRE(makeSlivers(slabs) > 10);
  const TetMesh before = assembleLevel(slabs, 1);
  test::requireValidTetMesh(before);
  const size_t bad_before = below10(before);
  REQUIRE(bad_before > 20);
  std::vector<SlabMesh> again = slabs;
  PlaneCoarseningStats stats;
  REQUIRE(collapsePlaneSlivers(slabs, 10, 0, &stats).isOk());
  REQUIRE(collapsePlaneSlivers(again, 10).isOk());
  const TetMesh after = assembleLevel(slabs, 1);
  test::requireValidTetMesh(after);
  const MeshReport a = checkTetMesh(before), b = checkTetMesh(after);
  const size_t bad_after = below10(after);
  // Each collapse replaces a vertex's tets by tets whose smallest angle is larger than theirs.
  CHECK(bad_after < bad_before / 2);
  CHECK(b.dihedral_min > a.dihedral_min);
  CHECK(stats.removed_shared + stats.removed_single > 0);
  CHECK(after.vertexCount() + stats.removed_shared + stats.removed_single == before.vertexCount());
  CHECK(stats.tets_before == before.tetCount());
  CHECK(stats.tets_after == after.tetCount());
  // Only vertices inside the plane regions move: the solid and its boundary are the same.
  CHECK(volume(after) == Approx(volume(before)).epsilon(1e-9));
  CHECK(boundaryDistance(before, after, {}).hausdorff < 1e-6);  // mm (the samples round)
  CHECK(b.components == a.components);
  CHECK(b.layers.planes == a.layers.planes);
  for (size_t i = 0; i < slabs.size(); ++i) CHECK(again[i].tets == slabs[i].tets);
  std::printf("sliver collapses on the liver layers 9-11: tets below 10 deg %zu -> %zu, min %.2f "
              "-> %.2f deg, %zu + %zu vertices collapsed, tets %zu -> %zu\n",
              bad_before, bad_after, a.dihedral_min, b.dihedral_min, stats.removed_shared,
              stats.removed_single, stats.tets_before, stats.tets_after);
  // Nothing below the angle: nothing changes; a bad angle is refused.
  std::vector<SlabMesh> clean = liverSlabs();
  const std::vector<SlabMesh> clean_copy = clean;
  REQUIRE(collapsePlaneSlivers(clean, 0.5).isOk());
  for (size_t i = 0; i < clean.size(); ++i) CHECK(clean[i].tets == clean_copy[i].tets);
  CHECK(collapsePlaneSlivers(clean, -1).code() == StatusCode::kInvalidArgument);
  CHECK(collapsePlaneSlivers(clean, std::nan("")).code() == StatusCode::kInvalidArgument);
}

TEST_CASE("plane_coarsening: sliver collapses along the contours stay within their tolerance") {
  // A level coarsened inside its plane regions has slivers at its contours too, whose straight
  // runs of voxel steps can move along themselves.
  std::vector<SlabMesh> slabs = liverSlabs();
  if (slabs.empty()) return;
  REQUIRE(coarsenLevelPlanes(slabs, {}).isOk());
  const TetMesh before = assembleLevel(slabs, 1);
  test::requireValidTetMesh(before);
  std::vector<SlabMesh> inside_only = slabs;
  PlaneCoarseningStats inside_stats, stats;
  const double tolerance = 1.0;  // mm
  REQUIRE(collapsePlaneSlivers(inside_only, 10, 0, &inside_stats).isOk());
  REQUIRE(collapsePlaneSlivers(slabs, 10, 0, &stats, tolerance).isOk());
  const TetMesh inside = assembleLevel(inside_only, 1), after = assembleLevel(slabs, 1);
  test::requireValidTetMesh(after);
  CHECK(inside_stats.removed_contour == 0);
  CHECK(boundaryDistance(before, inside, {}).hausdorff < 1e-4);  // mm (the samples round)
  CHECK(stats.removed_contour > 0);
  CHECK(below10(after) < below10(inside));
  // The contours moved in their planes by at most the tolerance (the error each collapse adds
  // to its neighbours is carried, so a chain of them stays within it too).
  const double hausdorff = requireSamePartsWithin(before, after, tolerance);
  std::printf("sliver collapses along the contours (%.1f mm): tets below 10 deg %zu (inside only "
              "%zu, before %zu), %zu contour vertices collapsed, Hausdorff %.3f mm\n",
              tolerance, below10(after), below10(inside), below10(before),
              stats.removed_contour, hausdorff);
  std::vector<SlabMesh> copy = liverSlabs();
  CHECK(collapsePlaneSlivers(copy, 10, 0, nullptr, -1.0).code() == StatusCode::kInvalidArgument);
  CHECK(collapsePlaneSlivers(copy, 10, 0, nullptr, std::nan("")).code() ==
        StatusCode::kInvalidArgument);
}
