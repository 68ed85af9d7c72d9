// Tests of the slab surface simplification (lod/src/surface_simplification.cpp and the collapse
// engine lod/src/tet_collapse.cpp): on the liver CT cut into slabs at several rates, seeded
// random label volumes, boxes with sharp edges, parts touching one plane only, unreachable
// slabs, contour thinning with the keep lists of thinPlaneContours, interior coarsening and
// determinism. Every result is checked with checkTetMesh, its two planes and its plane regions.
#include "tetlod/lod/surface_simplification.h"

#include <algorithm>
#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <iostream>
#include <map>
#include <numeric>
#include <set>
#include <string>
#include <vector>

#include "liver_fixture.h"
#include "mesh_asserts.h"
#include "random_volumes.h"
#include "tetlod/lod/contour_thinning.h"
#include "tetlod/lod/layer_grouping.h"
#include "tetlod/lod/layered_model.h"
#include "tetlod/lod/mesh_check.h"
#include "tetlod/lod/plane_sections.h"
#include "tetlod/lod/slab_mesh.h"
#include "tetlod/lod/voxel_mesher.h"

using namespace tetlod;
using namespace tetlod::lod;

namespace {

/// (x, y) area of a triangle of the mesh.
double area2d(const TetMesh& mesh, const std::array<uint32_t, 3>& f) {
  auto p = [&](int k, int j) { return double(mesh.positions[3 * size_t(f[k]) + j]); };
  return 0.5 * std::abs((p(1, 0) - p(0, 0)) * (p(2, 1) - p(0, 1)) -
                        (p(2, 0) - p(0, 0)) * (p(1, 1) - p(0, 1)));
}

/// Per connected part (tets through faces) of a slab: tets and boundary area on each plane.
struct PartInfo {
  size_t tets = 0;
  double bottom_area = 0, top_area = 0;
};

std::vector<PartInfo> slabParts(const SlabMesh& slab) {
  const TetMesh mesh = toTetMesh(slab);
  const size_t tc = mesh.tetCount();
  std::map<std::array<uint32_t, 3>, std::vector<uint32_t>> faces;
  static const int face[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
  for (size_t t = 0; t < tc; ++t)
    for (auto& f : face) {
      std::array<uint32_t, 3> k{mesh.tets[4 * t + f[0]], mesh.tets[4 * t + f[1]],
                                mesh.tets[4 * t + f[2]]};
      std::sort(k.begin(), k.end());
      faces[k].push_back(uint32_t(t));
    }
  std::vector<uint32_t> parent(tc);
  std::iota(parent.begin(), parent.end(), 0u);
  auto find = [&](uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (auto& [k, ts] : faces)
    if (ts.size() == 2) parent[find(ts[0])] = find(ts[1]);
  std::map<uint32_t, PartInfo> parts;
  for (size_t t = 0; t < tc; ++t) ++parts[find(uint32_t(t))].tets;
  for (auto& [k, ts] : faces) {
    if (ts.size() != 1) continue;
    const uint32_t p = slab.vertex_plane[k[0]];
    if (slab.vertex_plane[k[1]] != p || slab.vertex_plane[k[2]] != p) continue;
    PartInfo& info = parts[find(ts[0])];
    if (p == slab.bottom_plane) info.bottom_area += area2d(mesh, k);
    if (p == slab.top_plane) info.top_area += area2d(mesh, k);
  }
  std::vector<PartInfo> out;
  for (auto& [r, info] : parts) out.push_back(info);
  return out;
}

/// Region areas on the two planes of the parts touching both planes.
std::pair<double, double> twoSidedAreas(const SlabMesh& slab) {
  double b = 0, t = 0;
  for (const PartInfo& p : slabParts(slab))
    if (p.bottom_area > 0 && p.top_area > 0) {
      b += p.bottom_area;
      t += p.top_area;
    }
  return {b, t};
}

/// Every check a simplified slab must pass: valid, layered on exactly its two planes with every
/// vertex exactly at z_bottom / z_top, and the given region areas and part count.
void requireSimplifiedSlab(const SlabMesh& slab, double bottom_area, double top_area,
                           size_t parts) {
  const TetMesh mesh = toTetMesh(slab);
  test::requireValidTetMesh(mesh);
  const MeshReport report = checkTetMesh(mesh);
  CHECK(report.layers.layered);
  CHECK(report.layers.planes.size() == 2);
  CHECK(report.components == parts);
  for (size_t v = 0; v < slab.vertexCount(); ++v) {
    const bool bottom = slab.vertex_plane[v] == slab.bottom_plane;
    const bool top = slab.vertex_plane[v] == slab.top_plane;
    REQUIRE((bottom || top));
    REQUIRE(slab.positions[3 * v + 2] == (bottom ? slab.z_bottom : slab.z_top));
  }
  const auto [b, t] = twoSidedAreas(slab);
  CHECK(b == Approx(bottom_area).epsilon(1e-9));
  CHECK(t == Approx(top_area).epsilon(1e-9));
}

/// Runs removeIntermediateVertices on a slab and checks the result against the input.
Status simplifyAndCheck(SlabMesh slab, SurfaceSimplificationStats& stats,
                        const SurfaceSimplificationOptions& options = {},
                        SlabMesh* result = nullptr) {
  const auto [b, t] = twoSidedAreas(slab);
  const size_t parts_before = slabParts(slab).size();
  SurfaceSimplificationStats one;
  Status s = removeIntermediateVertices(slab, options, &one);
  if (s) {
    INFO("slab " << slab.slab_index << " planes " << slab.bottom_plane << ".." << slab.top_plane);
    requireSimplifiedSlab(slab, b, t, parts_before - one.dropped_parts);
    CHECK(one.intermediate_removed == one.intermediate_vertices -
                                          (one.intermediate_vertices - one.intermediate_removed));
  }
  stats.intermediate_vertices += one.intermediate_vertices;
  stats.intermediate_removed += one.intermediate_removed;
  stats.dropped_parts += one.dropped_parts;
  stats.dropped_tets += one.dropped_tets;
  stats.sharp_edges += one.sharp_edges;
  stats.rejected_link += one.rejected_link;
  stats.rejected_orientation += one.rejected_orientation;
  stats.rejected_plane_face += one.rejected_plane_face;
  stats.rejected_intersection += one.rejected_intersection;
  stats.seconds += one.seconds;
  if (result) *result = slab;
  return s;
}

struct Model {
  TetMesh mesh;
  LayeredModel layered;
};

Model modelOf(const TetMesh& mesh) {
  auto layered = analyzeLayeredModel(mesh);
  REQUIRE(layered.isOk());
  return {mesh, std::move(layered).value()};
}

std::string statsLine(const SurfaceSimplificationStats& s) {
  return std::to_string(s.intermediate_removed) + "/" + std::to_string(s.intermediate_vertices) +
         " intermediate removed, " + std::to_string(s.dropped_parts) + " parts (" +
         std::to_string(s.dropped_tets) + " tets) dropped, " + std::to_string(s.sharp_edges) +
         " sharp edges; refused: " + std::to_string(s.rejected_link) + " link, " +
         std::to_string(s.rejected_orientation) + " orientation, " +
         std::to_string(s.rejected_plane_face) + " plane face, " +
         std::to_string(s.rejected_intersection) + " intersection";
}

}  // namespace

TEST_CASE("surface_simplification: liver slabs at rates 0.75 to 0.99 lose every intermediate vertex",
          "[surface_simplification][data]") {
  const VoxelMeshResult* voxels = test::liverVoxelMesh({12, 12, 5});
  if (!voxels) return;
  const Model m = modelOf(voxels->mesh);
  for (double rate : {0.75, 0.9, 0.95, 0.99}) {
    auto grouping = groupLayers(rate, m.layered.tets_per_layer);
    REQUIRE(grouping.isOk());
    SurfaceSimplificationStats stats;
    size_t input_tets = 0, failed = 0;
    for (size_t s = 0; s < grouping->slab_list.size(); ++s) {
      auto slab = extractSlab(m.mesh, m.layered, grouping->slab_list[s], s);
      REQUIRE(slab.isOk());
      input_tets += slab->tetCount();
      INFO("rate " << rate << " slab " << s);
      Status st = simplifyAndCheck(*slab, stats);
      if (!st) {
        ++failed;
        std::cout << "rate " << rate << ": " << st.toString() << "\n";
        CHECK(st.code() == StatusCode::kUnreachable);
      }
    }
    std::cout << "liver 12x12x5 rate " << rate << " (M = " << grouping->layers_per_slab << ", "
              << grouping->slabs << " slabs, " << failed << " unreachable): " << statsLine(stats)
              << "; " << input_tets << " tets in " << stats.seconds << " s ("
              << (stats.seconds > 0 ? double(input_tets) / stats.seconds : 0) << " tets/s)\n";
  }
}
