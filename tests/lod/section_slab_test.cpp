// Tests of the slab built from its two kept-plane sections (lod/src/section_slab.cpp): stepped
// blocks whose sections differ by wide rings, a branching, parts that would join or split, lobe
// ends, the liver slabs the collapses cannot layer, and determinism. Every result is checked with
// checkTetMesh, its two planes, its plane regions and its volume against the input's.
#include "tetlod/lod/section_slab.h"

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <iostream>
#include <string>
#include <vector>

#include "atlas_fixture.h"
#include "liver_fixture.h"
#include "mesh_asserts.h"
#include "tetlod/lod/layer_grouping.h"
#include "tetlod/lod/layered_model.h"
#include "tetlod/lod/mesh_check.h"
#include "tetlod/lod/slab_mesh.h"
#include "tetlod/lod/surface_simplification.h"

using namespace tetlod;
using namespace tetlod::lod;

namespace {

struct Model {
  TetMesh mesh;
  LayeredModel layered;
};

Model modelOf(const TetMesh& mesh) {
  auto layered = analyzeLayeredModel(mesh);
  REQUIRE(layered.isOk());
  return {mesh, std::move(layered).value()};
}

SlabMesh slabOf(const Model& m, size_t first, size_t count) {
  LayerSlab s;
  s.first_layer = first;
  s.layer_count = count;
  auto slab = extractSlab(m.mesh, m.layered, s);
  REQUIRE(slab.isOk());
  return std::move(slab).value();
}

/// (x, y) area of the slab's boundary faces on plane p (every face there is one).
double planeArea(const SlabMesh& slab, size_t p) {
  static const int face[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
  double area = 0;
  for (size_t t = 0; t < slab.tetCount(); ++t)
    for (const auto& f : face) {
      const uint32_t a = slab.tets[4 * t + f[0]], b = slab.tets[4 * t + f[1]],
                     c = slab.tets[4 * t + f[2]];
      if (slab.vertex_plane[a] != p || slab.vertex_plane[b] != p || slab.vertex_plane[c] != p)
        continue;
      auto x = [&](uint32_t v, int k) { return double(slab.positions[3 * size_t(v) + k]); };
      area += 0.5 * std::abs((x(b, 0) - x(a, 0)) * (x(c, 1) - x(a, 1)) -
                             (x(c, 0) - x(a, 0)) * (x(b, 1) - x(a, 1)));
    }
  return area;
}

/// Checks the result: valid, every vertex on one of the two planes, tets on both planes.
void requireTwoPlaneSlab(const SlabMesh& out) {
  test::requireValidTetMesh(toTetMesh(out));
  for (size_t v = 0; v < out.vertexCount(); ++v) {
    const float z = out.positions[3 * v + 2];
    const bool bottom = out.vertex_plane[v] == out.bottom_plane && z == out.z_bottom;
    const bool top = out.vertex_plane[v] == out.top_plane && z == out.z_top;
    REQUIRE((bottom || top));
  }
  for (size_t t = 0; t < out.tetCount(); ++t) {
    int on_bottom = 0;
    for (int k = 0; k < 4; ++k)
      on_bottom += out.vertex_plane[out.tets[4 * t + k]] == out.bottom_plane;
    REQUIRE(on_bottom >= 1);
    REQUIRE(on_bottom <= 3);
  }
}

double meshVolume(const SlabMesh& slab) {
  return checkTetMesh(toTetMesh(slab)).tet_volume;
}

/// Unit cells of the square [c - w, c + w)^2 at height z.
void addSquare(std::vector<std::array<int, 3>>& cells, int cx, int cy, int w, int z) {
  for (int y = cy - w; y < cy + w; ++y)
    for (int x = cx - w; x < cx + w; ++x) cells.push_back({x, y, z});
}

/// The slab of layers 0 .. layers of the unit cells, built from its sections: required to
/// succeed and to be a valid two-plane slab.
SlabMesh builtFromCells(const std::vector<std::array<int, 3>>& cells, size_t layers,
                        SectionSlabStats* stats) {
  const Model m = modelOf(test::cubeCellsMesh(cells));
  auto out = buildSlabFromSections(slabOf(m, 0, layers), {}, stats);
  INFO(out.status().toString());
  REQUIRE(out.isOk());
  requireTwoPlaneSlab(*out);
  return std::move(out).value();
}

}  // namespace

TEST_CASE("section_slab: a stepped pyramid (rings wider than the slab is thick) keeps its regions",
          "[section_slab]") {
  std::vector<std::array<int, 3>> cells;
  for (int z = 0; z < 4; ++z) addSquare(cells, 10, 10, 8 - 2 * z, z);  // 16, 12, 8, 4 wide
  SectionSlabStats stats;
  const SlabMesh out = builtFromCells(cells, 4, &stats);
  CHECK(stats.slabs == 1);
  CHECK(stats.dropped_parts == 0);
  // The ring between the two squares is a strip after the flips: nothing lost or gained.
  CHECK(stats.flips > 0);
  CHECK(stats.lost_area == 0);
  CHECK(stats.gained_area == 0);
  // The bottom region is the 16 x 16 square and the top the 4 x 4 one, up to what was counted.
  const double bottom = planeArea(out, 0), top = planeArea(out, 4);
  CHECK(std::abs(bottom - 256.0) + std::abs(top - 16.0) <=
        stats.lost_area + stats.gained_area + 1e-9);
  CHECK(stats.lost_area + stats.gained_area <= 0.1 * (256 + 16));
  // A frustum between the two squares: (h / 3) (A + B + sqrt(A B)) = 4 / 3 * 336 = 448, up to the
  // corners the triangulation cuts.
  const double volume = meshVolume(out);
  INFO("volume " << volume << ", lost " << stats.lost_area << ", gained " << stats.gained_area);
  CHECK(std::abs(volume - 448.0) < 0.05 * 448.0);
}

TEST_CASE("section_slab: an overhang (top wider than bottom) and a hole through the slab",
          "[section_slab]") {
  std::vector<std::array<int, 3>> cells;
  for (int z = 0; z < 3; ++z)
    for (int y = 0; y < 14; ++y)
      for (int x = 0; x < 14; ++x) {
        const int w = 3 + 2 * z;  // the block widens upwards
        if (x < 7 - w || x >= 7 + w || y < 7 - w || y >= 7 + w) continue;
        if (x >= 6 && x < 8 && y >= 6 && y < 8) continue;  // a 2 x 2 hole all the way through
        cells.push_back({x, y, z});
      }
  SectionSlabStats stats;
  const SlabMesh out = builtFromCells(cells, 3, &stats);
  CHECK(stats.lost_area == 0);
  CHECK(stats.gained_area == 0);
  const MeshReport report = checkTetMesh(toTetMesh(out));
  CHECK(report.components == 1);
  CHECK(report.genus == 1);  // the hole goes through
  const double bottom = planeArea(out, 0), top = planeArea(out, 3);
  CHECK(std::abs(bottom - (36.0 - 4)) + std::abs(top - (196.0 - 4)) <=
        stats.lost_area + stats.gained_area + 1e-9);
}

TEST_CASE("section_slab: a wide overhang over a corner block keeps its far corners",
          "[section_slab]") {
  // The top is a 10 x 10 square, the bottom a 4 x 4 block in one of its corners: the overhang's
  // far corners see the block only along the square's own sides.
  std::vector<std::array<int, 3>> cells;
  for (int y = 0; y < 4; ++y)
    for (int x = 6; x < 10; ++x) cells.push_back({x, y, 0});
  addSquare(cells, 5, 5, 5, 1);
  addSquare(cells, 5, 5, 5, 2);
  SectionSlabStats stats;
  const SlabMesh out = builtFromCells(cells, 3, &stats);
  CHECK(stats.lost_area == 0);
  CHECK(stats.gained_area == 0);
  CHECK(planeArea(out, 0) == 16.0);
  CHECK(planeArea(out, 3) == 100.0);
}

TEST_CASE("section_slab: a branching (one block below, two above) stays one part",
          "[section_slab]") {
  std::vector<std::array<int, 3>> cells;
  addSquare(cells, 10, 10, 6, 0);  // 12 x 12
  addSquare(cells, 10, 10, 6, 1);
  addSquare(cells, 6, 10, 2, 2);  // two 4 x 4 towers
  addSquare(cells, 14, 10, 2, 2);
  addSquare(cells, 6, 10, 2, 3);
  addSquare(cells, 14, 10, 2, 3);
  SectionSlabStats stats;
  const SlabMesh out = builtFromCells(cells, 4, &stats);
  CHECK(checkTetMesh(toTetMesh(out)).components == 1);
  CHECK(std::abs(planeArea(out, 4) - 32.0) <= stats.lost_area + stats.gained_area + 1e-9);
}

TEST_CASE("section_slab: parts it would join or split, and lobe ends, are handled and named",
          "[section_slab]") {
  SECTION("a slanted bar whose two sections do not overlap would split in two") {
    std::vector<std::array<int, 3>> cells;
    for (int z = 0; z < 4; ++z) addSquare(cells, 4 + 2 * z, 5, 1, z);
    const Model m = modelOf(test::cubeCellsMesh(cells));
    auto out = buildSlabFromSections(slabOf(m, 0, 4));
    REQUIRE(out.status().code() == StatusCode::kUnreachable);
    CHECK(out.status().message().find("the slab of planes 0 .. 4") != std::string::npos);
  }
  SECTION("two separate towers under one roof block are one part, and stay one") {
    std::vector<std::array<int, 3>> cells;
    addSquare(cells, 4, 6, 2, 0);
    addSquare(cells, 12, 6, 2, 0);
    addSquare(cells, 8, 6, 6, 1);
    const Model m = modelOf(test::cubeCellsMesh(cells));
    auto out = buildSlabFromSections(slabOf(m, 0, 2));
    REQUIRE(out.isOk());
    requireTwoPlaneSlab(*out);
    CHECK(checkTetMesh(toTetMesh(*out)).components == 1);
  }
  SECTION("a lobe ending inside the slab is dropped and counted") {
    std::vector<std::array<int, 3>> cells;
    addSquare(cells, 5, 5, 3, 0);
    addSquare(cells, 5, 5, 3, 1);
    addSquare(cells, 5, 5, 3, 2);
    addSquare(cells, 16, 5, 2, 0);  // a second part, ending at z = 1
    const Model m = modelOf(test::cubeCellsMesh(cells));
    SectionSlabStats stats;
    auto out = buildSlabFromSections(slabOf(m, 0, 3), {}, &stats);
    INFO(out.status().toString());
    REQUIRE(out.isOk());
    requireTwoPlaneSlab(*out);
    CHECK(stats.dropped_parts == 1);
    CHECK(checkTetMesh(toTetMesh(*out)).components == 1);
  }
  SECTION("a part floating between the planes is refused") {
    std::vector<std::array<int, 3>> cells;
    addSquare(cells, 5, 5, 3, 0);
    addSquare(cells, 5, 5, 3, 1);
    addSquare(cells, 5, 5, 3, 2);
    addSquare(cells, 16, 5, 2, 1);  // touches neither plane 0 nor plane 3
    const Model m = modelOf(test::cubeCellsMesh(cells));
    auto out = buildSlabFromSections(slabOf(m, 0, 3));
    REQUIRE(out.status().code() == StatusCode::kUnreachable);
    CHECK(out.status().message().find("touches neither") != std::string::npos);
  }
  SECTION("an impossible option is an argument error") {
    std::vector<std::array<int, 3>> cells;
    addSquare(cells, 5, 5, 3, 0);
    const Model m = modelOf(test::cubeCellsMesh(cells));
    SectionSlabOptions bad;
    bad.max_area_change = std::nan("");
    CHECK(buildSlabFromSections(slabOf(m, 0, 1), bad).status().code() ==
          StatusCode::kInvalidArgument);
  }
}

TEST_CASE("section_slab: the liver slabs the collapses cannot layer, built from their sections",
          "[section_slab][data]") {
  const VoxelMeshResult* voxels = test::liverVoxelMesh({4, 4, 5});
  if (!voxels) return;
  const Model m = modelOf(voxels->mesh);
  size_t stuck = 0, built = 0;
  SectionSlabStats stats;
#if defined(__SANITIZE_ADDRESS__)
  const std::vector<double> rates = {0.9};  // the collapses' failures take long there
#else
  const std::vector<double> rates = {0.9, 0.95};
#endif
  for (double rate : rates) {
    auto grouping = groupLayers(rate, m.layered.tets_per_layer);
    REQUIRE(grouping.isOk());
    for (size_t s = 0; s < grouping->slab_list.size(); ++s) {
      if (grouping->slab_list[s].input_tets == 0) continue;
      auto slab = extractSlab(m.mesh, m.layered, grouping->slab_list[s], s);
      REQUIRE(slab.isOk());
      SlabMesh collapsed = *slab;
      const Status layered = removeIntermediateVertices(collapsed, {});
      if (layered) continue;
      REQUIRE(layered.code() == StatusCode::kUnreachable);
      ++stuck;
      INFO("rate " << rate << " slab " << s);
      auto out = buildSlabFromSections(*slab, {}, &stats);
      if (!out) {
        std::cout << "rate " << rate << " slab " << s << ": " << out.status().toString() << "\n";
        CHECK(out.status().code() == StatusCode::kUnreachable);
        continue;
      }
      ++built;
      requireTwoPlaneSlab(*out);
      // Same input, same output.
      auto again = buildSlabFromSections(*slab);
      REQUIRE(again.isOk());
      CHECK(again->positions == out->positions);
      CHECK(again->tets == out->tets);
    }
  }
  std::cout << "liver 4x4x5: " << built << " of " << stuck
            << " slabs the collapses could not layer built from their sections (" << stats.flips
            << " flips, " << stats.lost_triangles << " triangles / " << stats.lost_area
            << " mm^2 lost, " << stats.gained_triangles << " / " << stats.gained_area
            << " mm^2 gained, " << stats.dropped_parts << " lobe ends, " << stats.seconds
            << " s)\n";
  CHECK(stuck > 0);
  CHECK(built * 4 >= stuck * 3);
}

TEST_CASE("section_slab: every slab of 2 to 4 layers of AAL Thalamus_R, with its ears closed",
          "[section_slab][data]") {
  const VoxelMeshResult* thalamus = test::atlasVoxelMesh("aal.nii.gz", 78, {2, 2, 1});
  if (!thalamus) return;
  const Model m = modelOf(thalamus->mesh);
  SectionSlabStats stats;
  size_t slabs = 0;
  for (size_t layers = 2; layers <= 4; ++layers)
    for (size_t first = 0; first + layers <= m.layered.layerCount(); ++first) {
      const SlabMesh slab = slabOf(m, first, layers);
      INFO("layers " << first << " .. " << first + layers);
      auto out = buildSlabFromSections(slab, {}, &stats);
      REQUIRE(out.isOk());
      requireTwoPlaneSlab(*out);
      ++slabs;
    }
  CHECK(stats.slabs == slabs);
  // Ears of the rings whose neighbour reaches the other plane are closed by one tet each; the
  // few left are lost (their area counted), a few mm^2 in all.
  CHECK(stats.ears > 0);
  CHECK(stats.gained_area == 0);
  CHECK(stats.lost_area <= 20.0);
}

namespace {

/// Every slab of 2 .. 4 layers of `m`: the slab built from extractSlabSections is the whole
/// slab's build, array for array, or the same error, word for word. Returns the slabs compared.
size_t requireSectionsAsWhole(const Model& m, size_t* refused) {
  size_t compared = 0;
  for (size_t count = 2; count <= 4; ++count)
    for (size_t first = 0; first + count <= m.layered.layerCount(); ++first) {
      const LayerSlab s{first, count, 0};
      auto whole = extractSlab(m.mesh, m.layered, s, 7);
      auto thin = extractSlabSections(m.mesh, m.layered, s, 7);
      REQUIRE(whole.isOk() == thin.isOk());
      if (!whole) {
        CHECK(whole.status().message() == thin.status().message());
        continue;
      }
      INFO("layers " << first << " .. " << first + count);
      // The same vertices; of the tets, those with a face on a kept plane, in order.
      const SlabMesh& t = thin->slab;
      REQUIRE(t.positions == whole->positions);
      REQUIRE(t.input_vertex == whole->input_vertex);
      REQUIRE(t.vertex_plane == whole->vertex_plane);
      REQUIRE(t.vertex_flags == whole->vertex_flags);
      REQUIRE(t.z_bottom == whole->z_bottom);
      REQUIRE(t.z_top == whole->z_top);
      REQUIRE(t.slab_index == 7);
      REQUIRE(thin->tets == whole->tetCount());
      std::vector<uint32_t> on_planes;
      std::vector<uint32_t> root(whole->vertexCount());
      for (uint32_t v = 0; v < root.size(); ++v) root[v] = v;
      auto find = [&](uint32_t x) {
        while (root[x] != x) x = root[x];
        return x;
      };
      for (size_t k = 0; k < whole->tetCount(); ++k) {
        const uint32_t* q = &whole->tets[4 * k];
        int bottom = 0, top = 0;
        for (int j = 0; j < 4; ++j) {
          bottom += whole->vertex_plane[q[j]] == whole->bottom_plane;
          top += whole->vertex_plane[q[j]] == whole->top_plane;
          const uint32_t a = find(q[0]), b = find(q[j]);
          root[std::max(a, b)] = std::min(a, b);
        }
        if (bottom == 3 || top == 3) on_planes.insert(on_planes.end(), q, q + 4);
      }
      REQUIRE(t.tets == on_planes);
      for (uint32_t v = 0; v < root.size(); ++v) REQUIRE(thin->parts[v] == find(v));
      // The builds agree.
      SectionSlabStats whole_stats, thin_stats;
      auto a = buildSlabFromSections(*whole, {}, &whole_stats);
      auto b = buildSlabFromSections(*thin, {}, &thin_stats);
      REQUIRE(a.isOk() == b.isOk());
      ++compared;
      if (!a) {
        CHECK(a.status().code() == b.status().code());
        CHECK(a.status().message() == b.status().message());
        ++*refused;
        continue;
      }
      CHECK(a->positions == b->positions);
      CHECK(a->tets == b->tets);
      CHECK(a->input_vertex == b->input_vertex);
      CHECK(a->vertex_plane == b->vertex_plane);
      CHECK(a->vertex_flags == b->vertex_flags);
      CHECK(whole_stats.dropped_parts == thin_stats.dropped_parts);
      CHECK(whole_stats.lost_area == thin_stats.lost_area);
      CHECK(whole_stats.gained_area == thin_stats.gained_area);
    }
  return compared;
}

}  // namespace

TEST_CASE("section_slab: built from its plane faces and parts, a slab comes out as built whole",
          "[section_slab]") {
  size_t compared = 0, refused = 0;
  SECTION("blocks with lobe ends, floating parts, splits and branchings") {
    std::vector<std::array<int, 3>> cells;
    for (int z = 0; z < 5; ++z) addSquare(cells, 6, 6, 3, z);           // a column
    addSquare(cells, 18, 6, 2, 0);                                      // a lobe ending at z = 1
    addSquare(cells, 18, 16, 2, 2);                                     // floating in z 2 .. 3
    for (int z = 0; z < 5; ++z) addSquare(cells, 6 + 2 * z, 18, 1, z);  // a slanted bar
    addSquare(cells, 28, 8, 2, 1);                                      // a branching: two below,
    addSquare(cells, 34, 8, 2, 1);
    addSquare(cells, 31, 8, 6, 2);  // one above
    compared = requireSectionsAsWhole(modelOf(test::cubeCellsMesh(cells)), &refused);
    CHECK(compared >= 9);
    CHECK(refused > 0);
    CHECK(refused < compared);
  }
  SECTION("AAL Thalamus_R at 2 x 2 x 1") {
    const VoxelMeshResult* thalamus = test::atlasVoxelMesh("aal.nii.gz", 78, {2, 2, 1});
    if (!thalamus) return;
    compared = requireSectionsAsWhole(modelOf(thalamus->mesh), &refused);
    CHECK(compared >= 60);
  }
}

TEST_CASE("section_slab: parts that do not fit the slab are an argument error, naming it",
          "[section_slab]") {
  std::vector<std::array<int, 3>> cells;
  for (int z = 0; z < 3; ++z) addSquare(cells, 5, 5, 2, z);
  const Model m = modelOf(test::cubeCellsMesh(cells));
  auto thin = extractSlabSections(m.mesh, m.layered, LayerSlab{0, 3, 0});
  REQUIRE(thin.isOk());
  REQUIRE(buildSlabFromSections(*thin).isOk());
  SlabSections short_parts = *thin;
  short_parts.parts.pop_back();
  auto a = buildSlabFromSections(short_parts);
  CHECK(a.status().code() == StatusCode::kInvalidArgument);
  CHECK(a.status().message().find("the slab of planes 0 .. 3") != std::string::npos);
  SlabSections not_least = *thin;
  not_least.parts[0] = 1;  // a part's root above the vertex
  auto b = buildSlabFromSections(not_least);
  CHECK(b.status().code() == StatusCode::kInvalidArgument);
  CHECK(b.status().message().find("not the least vertex") != std::string::npos);
  CHECK(extractSlabSections(m.mesh, m.layered, LayerSlab{2, 5, 0}).status().code() ==
        StatusCode::kInvalidArgument);
}
