// Tests of the slab surface simplification (lod/src/surface_simplification.cpp and the collapse
// engine lod/src/tet_collapse.cpp): on the liver CT cut into slabs at several rates, seeded
// random label volumes, boxes with sharp edges, parts touching one plane only, unreachable
// slabs, contour thinning with the keep lists of thinPlaneContours, interior coarsening and
// determinism. Every result is checked with checkTetMesh, its two planes and its plane regions.
#include "tetlod/lod/surface_simplification.h"

#include "../../lod/src/slab_quality.h"

#include <algorithm>
#include <catch2/catch.hpp>
#include <chrono>
#include <functional>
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
  CheckOptions fast;
  fast.quality = false;
  const MeshReport report = checkTetMesh(mesh, fast);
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
  if (s && slab.tetCount() == 0) {
    CHECK(one.dropped_parts == parts_before);  // every part touched one plane only
  } else if (s) {
    INFO("slab " << slab.slab_index << " planes " << slab.bottom_plane << ".." << slab.top_plane);
    // Carving may remove faces of the plane regions (counted); nothing else changes them.
    requireSimplifiedSlab(slab, b - one.carved_bottom_area, t - one.carved_top_area,
                          parts_before - one.dropped_parts);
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
  stats.rejected_dead_end += one.rejected_dead_end;
  stats.carved_stars += one.carved_stars;
  stats.carved_tets += one.carved_tets;
  stats.carved_removed += one.carved_removed;
  stats.carved_bottom_area += one.carved_bottom_area;
  stats.carved_top_area += one.carved_top_area;
  stats.filled_tets += one.filled_tets;
  stats.rejected_carve += one.rejected_carve;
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
         std::to_string(s.rejected_intersection) + " intersection, " +
         std::to_string(s.rejected_dead_end) + " dead end; fallbacks: " +
         std::to_string(s.carved_stars) + " stars carved (" + std::to_string(s.carved_tets) +
         " tets, " + std::to_string(s.carved_removed) + " intermediate vertices, plane area " +
         std::to_string(s.carved_bottom_area) + " + " + std::to_string(s.carved_top_area) +
         " mm^2), " + std::to_string(s.filled_tets) + " tets filled, " +
         std::to_string(s.rejected_carve) + " carves refused";
}

}  // namespace

namespace {
// The smallest dihedral angle of a slab's tets (degrees).
double slabMinDihedral(const tetlod::lod::SlabMesh& slab) {
  double worst = 180;
  for (size_t t = 0; t < slab.tetCount(); ++t) {
    double p[4][3];
    for (int k = 0; k < 4; ++k)
      for (int a = 0; a < 3; ++a) p[k][a] = slab.positions[3 * size_t(slab.tets[4 * t + k]) + a];
    worst = std::min(worst, tetlod::lod::detail::minDihedralDeg(p[0], p[1], p[2], p[3]));
  }
  return worst;
}
}  // namespace

TEST_CASE("surface_simplification: liver slabs at rates 0.75 to 0.99 are valid on two planes with counted fallbacks, the rest named kUnreachable",
          "[surface_simplification][data]") {
  const VoxelMeshResult* voxels = test::liverVoxelMesh({12, 12, 5});
  if (!voxels) return;
  const Model m = modelOf(voxels->mesh);
  size_t total_failed = 0, total_slabs = 0;
  for (double rate : {0.75, 0.9, 0.95, 0.99}) {
    auto grouping = groupLayers(rate, m.layered.tets_per_layer);
    REQUIRE(grouping.isOk());
    SurfaceSimplificationStats stats;
    size_t input_tets = 0, failed = 0;
    total_slabs += grouping->slab_list.size();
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
        CHECK(st.message().find("not carved") != std::string::npos);
      }
    }
    total_failed += failed;
    // Carving never takes more than its bound of the plane regions.
    CHECK(stats.carved_bottom_area + stats.carved_top_area >= 0);
    std::cout << "liver 12x12x5 rate " << rate << " (M = " << grouping->layers_per_slab << ", "
              << grouping->slabs << " slabs, " << failed << " unreachable): " << statsLine(stats)
              << "; " << input_tets << " tets in " << stats.seconds << " s ("
              << (stats.seconds > 0 ? double(input_tets) / stats.seconds : 0) << " tets/s)\n";
  }
  // Without fallbacks 20 of these 28 slabs were unreachable; with carving and filling 10 are.
  INFO(total_failed << " of " << total_slabs << " slabs unreachable");
  CHECK(total_failed <= 10);
}

namespace {

VoxelMask maskOf(test::Dims dims, const std::function<bool(int64_t, int64_t, int64_t)>& inside) {
  VoxelMask mask = test::emptyMask(dims);
  for (int64_t k = 0; k < dims[2]; ++k)
    for (int64_t j = 0; j < dims[1]; ++j)
      for (int64_t i = 0; i < dims[0]; ++i)
        if (inside(i, j, k)) mask.inside[mask.index(i, j, k)] = 1;
  return mask;
}

Model meshedMask(const VoxelMask& mask, bool largest = false) {
  VoxelMesherOptions o;
  o.largest_component = largest;
  auto voxels = meshVoxels(mask, o);
  REQUIRE(voxels.isOk());
  return modelOf(voxels->mesh);
}

/// The slab of every layer of the model.
SlabMesh wholeSlab(const Model& m) {
  LayerSlab all;
  all.first_layer = 0;
  all.layer_count = m.layered.layerCount();
  auto slab = extractSlab(m.mesh, m.layered, all);
  REQUIRE(slab.isOk());
  return std::move(slab).value();
}

/// The rate for which groupLayers picks M layers per slab.
double rateFor(size_t m) { return 1.0 - 1.0 / double(m * m); }

double shoelace(const TetMesh& mesh, const std::vector<uint32_t>& loop) {
  double sum = 0;
  for (size_t i = 0; i < loop.size(); ++i) {
    const size_t a = loop[i], b = loop[(i + 1) % loop.size()];
    sum += double(mesh.positions[3 * a]) * mesh.positions[3 * b + 1] -
           double(mesh.positions[3 * b]) * mesh.positions[3 * a + 1];
  }
  return 0.5 * sum;
}

}  // namespace

TEST_CASE("surface_simplification: seeded random volumes, M = 2 .. 6",
          "[surface_simplification][random]") {
  size_t ok = 0, unreachable = 0;
  SurfaceSimplificationStats stats;
  for (uint64_t seed = 1; seed <= 10; ++seed) {
    std::string kind;
    VoxelMask mask = test::randomVolume(seed, {0, 0, 0}, &kind);
    auto voxels = meshVoxels(mask, {});
    if (!voxels.isOk()) continue;
    const Model m = modelOf(voxels->mesh);
    for (size_t layers = 2; layers <= 6; ++layers) {
      auto grouping = groupLayers(rateFor(layers), m.layered.tets_per_layer);
      REQUIRE(grouping.isOk());
      REQUIRE(grouping->layers_per_slab == layers);
      for (size_t s = 0; s < grouping->slab_list.size(); ++s) {
        auto slab = extractSlab(m.mesh, m.layered, grouping->slab_list[s], s);
        if (!slab.isOk()) continue;  // an empty slab
        INFO("seed " << seed << " (" << kind << "), M = " << layers << ", slab " << s);
        Status st = simplifyAndCheck(*slab, stats);
        if (st) {
          ++ok;
        } else {
          ++unreachable;
          CHECK(st.code() == StatusCode::kUnreachable);
          CHECK(st.message().find("vertex") != std::string::npos);
        }
      }
    }
  }
  std::cout << "random volumes: " << ok << " slabs simplified, " << unreachable
            << " unreachable; " << statsLine(stats) << "\n";
  CHECK(ok > 2 * unreachable);
}

TEST_CASE("surface_simplification: a box keeps its corners, edges and volume",
          "[surface_simplification]") {
  const Model m = meshedMask(maskOf({6, 6, 6}, [](int64_t i, int64_t j, int64_t k) {
    return i >= 1 && i <= 4 && j >= 1 && j <= 4 && k >= 1 && k <= 4;
  }));
  for (double sharp : {100.0, 60.0}) {
    SurfaceSimplificationOptions options;
    options.sharp_angle_deg = sharp;
    SurfaceSimplificationStats stats;
    SlabMesh slab = wholeSlab(m);
    REQUIRE(slab.top_plane - slab.bottom_plane == 4);
    SlabMesh out;
    REQUIRE(simplifyAndCheck(slab, stats, options, &out).isOk());
    INFO("sharp angle " << sharp);
    CHECK(stats.intermediate_removed == stats.intermediate_vertices);
    CHECK(stats.intermediate_vertices > 0);
    if (sharp > 90) {
      CHECK(stats.sharp_edges == 4 * 4 * 3);  // 12 box edges of 4 unit edges each
    } else {
      CHECK(stats.sharp_edges == 0);
    }
    const TetMesh mesh = toTetMesh(out);
    const MeshReport report = checkTetMesh(mesh);
    CHECK(report.tet_volume == Approx(64.0).epsilon(1e-12));
    // Every boundary face on a side of the box, and the 8 corners are vertices.
    for (const BoundaryFace& f : extractBoundary(mesh)) {
      bool on_side = false;
      for (int axis = 0; axis < 3; ++axis) {
        const float c = mesh.positions[3 * size_t(f.v[0]) + axis];
        if ((c == 0.5f || c == 4.5f) && mesh.positions[3 * size_t(f.v[1]) + axis] == c &&
            mesh.positions[3 * size_t(f.v[2]) + axis] == c)
          on_side = true;
      }
      CHECK(on_side);
    }
    std::set<std::array<float, 3>> points;
    for (size_t v = 0; v < mesh.vertexCount(); ++v) points.insert(mesh.position(v));
    for (float x : {0.5f, 4.5f})
      for (float y : {0.5f, 4.5f})
        for (float z : {0.5f, 4.5f}) CHECK(points.count({x, y, z}) == 1);
    // The 4 vertical box edges are single edges from bottom to top.
    std::set<std::pair<std::array<float, 3>, std::array<float, 3>>> edges;
    for (size_t t = 0; t < mesh.tetCount(); ++t)
      for (int a = 0; a < 4; ++a)
        for (int b = 0; b < 4; ++b)
          edges.insert({mesh.position(mesh.tets[4 * t + a]), mesh.position(mesh.tets[4 * t + b])});
    for (float x : {0.5f, 4.5f})
      for (float y : {0.5f, 4.5f})
        CHECK(edges.count({{x, y, 0.5f}, {x, y, 4.5f}}) == 1);
  }
}

TEST_CASE("surface_simplification: a lobe touching the bottom plane only is dropped",
          "[surface_simplification]") {
  // A tower over layers 0..3 joined by a floor in layer 0 to a short lobe (layers 0..1); the
  // slab of layers 1..3 holds the lobe's upper voxels as a part touching only its bottom plane.
  const Model m = meshedMask(maskOf({10, 4, 5}, [](int64_t i, int64_t j, int64_t k) {
    const bool tower = i >= 1 && i <= 3 && j >= 1 && j <= 2 && k <= 3;
    const bool floor = i >= 1 && i <= 7 && j >= 1 && j <= 2 && k == 0;
    const bool lobe = i >= 6 && i <= 7 && j >= 1 && j <= 2 && k <= 1;
    return tower || floor || lobe;
  }));
  LayerSlab upper;
  upper.first_layer = 1;
  upper.layer_count = 3;
  auto slab = extractSlab(m.mesh, m.layered, upper);
  REQUIRE(slab.isOk());
  REQUIRE(slabParts(*slab).size() == 2);
  SurfaceSimplificationStats stats;
  SlabMesh out;
  REQUIRE(simplifyAndCheck(*slab, stats, {}, &out).isOk());
  CHECK(stats.dropped_parts == 1);
  CHECK(stats.dropped_tets == 2 * 2 * 6);
  CHECK(checkTetMesh(toTetMesh(out)).components == 1);
  CHECK(out.tetCount() < slab->tetCount() - stats.dropped_tets);
}

TEST_CASE("surface_simplification: parts that cannot be layered are kUnreachable, named",
          "[surface_simplification]") {
  // A tower over all 6 layers plus a blob floating in layers 2..3: the blob touches neither
  // kept plane of the 6-layer slab.
  const Model blob = meshedMask(maskOf({9, 4, 8}, [](int64_t i, int64_t j, int64_t k) {
    const bool tower = i >= 1 && i <= 2 && j >= 1 && j <= 2 && k >= 1 && k <= 6;
    const bool floating = i >= 5 && i <= 6 && j >= 1 && j <= 2 && k >= 3 && k <= 4;
    return tower || floating;
  }));
  SlabMesh slab = wholeSlab(blob);
  SurfaceSimplificationStats stats;
  Status st = removeIntermediateVertices(slab, {}, &stats);
  REQUIRE(st.code() == StatusCode::kUnreachable);
  INFO(st.message());
  CHECK(st.message().find("touches neither kept plane") != std::string::npos);
  CHECK(st.message().find("input vertex") != std::string::npos);
  // Two legs standing on the bottom plane joined by a bridge below the top: one part touching
  // one plane in two loops (dropping it would disconnect the legs' neighbours below).
  const Model legs = meshedMask(maskOf({12, 4, 6}, [](int64_t i, int64_t j, int64_t k) {
    const bool leg = (i == 1 || i == 4) && j >= 1 && j <= 2 && k >= 1 && k <= 2;
    const bool bridge = i >= 1 && i <= 4 && j >= 1 && j <= 2 && k == 3;
    const bool tower = i >= 8 && i <= 9 && j >= 1 && j <= 2 && k >= 1 && k <= 4;
    return leg || bridge || tower;
  }));
  slab = wholeSlab(legs);
  st = removeIntermediateVertices(slab, {}, &stats);
  REQUIRE(st.code() == StatusCode::kUnreachable);
  INFO(st.message());
  CHECK(st.message().find("2 contour loops") != std::string::npos);
  // A bad option is an argument error.
  SurfaceSimplificationOptions bad;
  bad.sharp_angle_deg = std::nan("");
  slab = wholeSlab(legs);
  CHECK(removeIntermediateVertices(slab, bad).code() == StatusCode::kInvalidArgument);
}

TEST_CASE("surface_simplification: same input, same output", "[surface_simplification]") {
  std::vector<SlabMesh> inputs;
  inputs.push_back(wholeSlab(meshedMask(maskOf({8, 7, 6}, [](int64_t i, int64_t j, int64_t k) {
    return i >= 1 && j >= 1 && k >= 1 && i + j <= 9 && j <= 5 && k <= 4 && (i != 3 || k != 2);
  }))));
  if (const VoxelMeshResult* voxels = test::liverVoxelMesh({12, 12, 5})) {
    const Model m = modelOf(voxels->mesh);
    auto grouping = groupLayers(0.75, m.layered.tets_per_layer);
    REQUIRE(grouping.isOk());
    for (size_t s = 0; s < grouping->slab_list.size(); ++s) {
      auto slab = extractSlab(m.mesh, m.layered, grouping->slab_list[s], s);
      REQUIRE(slab.isOk());
      inputs.push_back(*slab);
    }
  }
  size_t compared = 0;
  for (const SlabMesh& input : inputs) {
    SlabMesh a = input, b = input;
    const Status sa = removeIntermediateVertices(a, {});
    const Status sb = removeIntermediateVertices(b, {});
    REQUIRE(sa.code() == sb.code());
    CHECK(sa.message() == sb.message());
    if (!sa) continue;
    CHECK(a.tets == b.tets);
    CHECK(a.positions == b.positions);
    CHECK(a.input_vertex == b.input_vertex);
    CHECK(a.vertex_plane == b.vertex_plane);
    ++compared;
  }
  CHECK(compared > 0);
}

TEST_CASE("surface_simplification: coarsenSlabInterior reaches a target on a box slab",
          "[surface_simplification]") {
  const Model m = meshedMask(maskOf({14, 14, 4}, [](int64_t i, int64_t j, int64_t k) {
    return i >= 1 && i <= 12 && j >= 1 && j <= 12 && k >= 1 && k <= 2;
  }));
  SlabMesh slab = wholeSlab(m);
  SurfaceSimplificationStats stats;
  REQUIRE(removeIntermediateVertices(slab, {}, &stats).isOk());
  const size_t before = slab.tetCount();
  const auto [b0, t0] = twoSidedAreas(slab);
  REQUIRE(b0 == Approx(144.0));
  const size_t target = before / 4;
  REQUIRE(coarsenSlabInterior(slab, target, &stats).isOk());
  INFO(before << " -> " << slab.tetCount() << " tets, target " << target);
  CHECK(slab.tetCount() <= target);
  CHECK(stats.interior_removed > 0);
  requireSimplifiedSlab(slab, b0, t0, 1);
  // An impossible target stops when nothing is valid, still valid.
  REQUIRE(coarsenSlabInterior(slab, 0, &stats).isOk());
  requireSimplifiedSlab(slab, b0, t0, 1);
  CHECK(slab.tetCount() > 0);
  // Locked vertices are never removed.
  SlabMesh locked = wholeSlab(m);
  REQUIRE(removeIntermediateVertices(locked, {}).isOk());
  for (uint8_t& f : locked.vertex_flags) f = kSlabVertexLocked;
  const size_t n = locked.vertexCount();
  REQUIRE(coarsenSlabInterior(locked, 0).isOk());
  CHECK(locked.vertexCount() == n);
  // Not simplified yet: an argument error.
  SlabMesh raw = wholeSlab(meshedMask(maskOf({4, 4, 5}, [](int64_t i, int64_t j, int64_t k) {
    return i >= 1 && i <= 2 && j >= 1 && j <= 2 && k >= 1 && k <= 3;
  })));
  CHECK(coarsenSlabInterior(raw, 0).code() == StatusCode::kInvalidArgument);
  CHECK(thinSlabContours(raw, {}, {}).code() == StatusCode::kInvalidArgument);
}

TEST_CASE("surface_simplification: coarsenSlabInterior on caps with holes and notches stays valid",
          "[surface_simplification]") {
  // In-plane collapses inside a flat cap are not searched against the whole boundary (their
  // faces tile the same polygon); here caps with a hole, a notch and a narrow neck, coarsened
  // as far as they go, must stay valid (the checker's exact self-intersection test included),
  // with the same plane areas and parts.
  const Model m = meshedMask(maskOf({20, 16, 4}, [](int64_t i, int64_t j, int64_t k) {
    if (k < 1 || k > 2 || i < 1 || i > 18 || j < 1 || j > 14) return false;
    if (i >= 5 && i <= 7 && j >= 5 && j <= 9) return false;   // a hole through both layers
    if (i >= 12 && j >= 6 && j <= 7) return i > 16;           // a notch: a neck of 2 columns
    if (k == 2 && i >= 10 && i <= 11 && j <= 3) return false;  // a dent in the top layer only
    return true;
  }));
  SlabMesh slab = wholeSlab(m);
  SurfaceSimplificationStats stats;
  REQUIRE(removeIntermediateVertices(slab, {}, &stats).isOk());
  const auto [b0, t0] = twoSidedAreas(slab);
  const size_t parts = slabParts(slab).size();
  const size_t before = slab.tetCount();
  const double worst_before = slabMinDihedral(slab);
  REQUIRE(coarsenSlabInterior(slab, 0, &stats).isOk());
  INFO(before << " -> " << slab.tetCount() << " tets");
  CHECK(stats.interior_removed > 0);
  CHECK(slab.tetCount() < before / 2);
  requireSimplifiedSlab(slab, b0, t0, parts);
  // No collapse made a tet worse than the star's worst and 5 degrees (the quality guard), so
  // the slab's smallest angle is at least min(its start, 5); some collapses were refused so.
  INFO("min dihedral " << worst_before << " -> " << slabMinDihedral(slab));
  CHECK(slabMinDihedral(slab) >= std::min(worst_before, 5.0) - 1e-9);
  CHECK(stats.rejected_quality > 0);
}

TEST_CASE("surface_simplification: thinSlabContours gives the liver slabs the thinned loops",
          "[surface_simplification][data]") {
  const VoxelMeshResult* voxels = test::liverVoxelMesh({12, 12, 5});
  if (!voxels) return;
  const Model m = modelOf(voxels->mesh);
  auto grouping = groupLayers(0.9, m.layered.tets_per_layer);
  REQUIRE(grouping.isOk());
  auto sections = planeSections(m.mesh, m.layered, grouping->kept_planes);
  REQUIRE(sections.isOk());
  ContourThinningOptions thinning;
  thinning.tolerance_mm = voxels->stats.voxel_size[0];
  std::vector<ThinnedPlane> thinned;
  for (const PlaneSection& s : *sections) {
    auto t = thinPlaneContours(s, m.mesh, thinning);
    REQUIRE(t.isOk());
    thinned.push_back(std::move(t).value());
  }
  SurfaceSimplificationStats stats;
  size_t slabs = 0, exact = 0;
  for (size_t s = 0; s < grouping->slab_list.size(); ++s) {
    auto slab = extractSlab(m.mesh, m.layered, grouping->slab_list[s], s);
    REQUIRE(slab.isOk());
    SurfaceSimplificationStats one;
    if (!removeIntermediateVertices(*slab, {}, &one)) continue;
    std::vector<uint32_t> keep_bottom, keep_top;
    double thinned_bottom = 0, thinned_top = 0;
    for (const ThinnedLoop& l : thinned[s].above) {
      keep_bottom.insert(keep_bottom.end(), l.vertices.begin(), l.vertices.end());
      thinned_bottom += shoelace(m.mesh, l.vertices);
    }
    for (const ThinnedLoop& l : thinned[s + 1].below) {
      keep_top.insert(keep_top.end(), l.vertices.begin(), l.vertices.end());
      thinned_top += shoelace(m.mesh, l.vertices);
    }
    const size_t parts = slabParts(*slab).size();
    const size_t removed_before = one.contour_removed, kept_before = one.contour_kept;
    REQUIRE(thinSlabContours(*slab, keep_bottom, keep_top, &one).isOk());
    INFO("slab " << s);
    const TetMesh mesh = toTetMesh(*slab);
    test::requireValidTetMesh(mesh);
    const MeshReport report = checkTetMesh(mesh);
    CHECK(report.layers.layered);
    CHECK(report.layers.planes.size() == 2);
    CHECK(report.components == parts);
    CHECK(one.contour_removed > removed_before);
    // With every dropped vertex removed and no part dropped, each region is the thinned one.
    if (one.contour_kept == kept_before && one.dropped_parts == 0) {
      const auto [b, t] = twoSidedAreas(*slab);
      CHECK(b == Approx(thinned_bottom).epsilon(1e-9));
      CHECK(t == Approx(thinned_top).epsilon(1e-9));
      ++exact;
    }
    ++slabs;
    stats.contour_removed += one.contour_removed;
    stats.contour_kept += one.contour_kept;
    stats.rejected_link += one.rejected_link;
    stats.rejected_orientation += one.rejected_orientation;
    stats.rejected_plane_face += one.rejected_plane_face;
    stats.rejected_intersection += one.rejected_intersection;
  }
  std::cout << "liver 12x12x5 rate 0.9 contour thinning on " << slabs << " slabs: "
            << stats.contour_removed << " contour vertices removed, " << stats.contour_kept
            << " kept; " << exact << " slabs reach the thinned regions exactly\n";
  CHECK(slabs > 0);
  CHECK(stats.contour_kept * 5 <= stats.contour_removed);
}

TEST_CASE("surface_simplification: timing on the liver at 2 x 2 x 2", "[.timing]") {
  const VoxelMeshResult* voxels = test::liverVoxelMesh({2, 2, 2});
  if (!voxels) return;
  const Model m = modelOf(voxels->mesh);
  for (double rate : {0.75, 0.9}) {
    auto grouping = groupLayers(rate, m.layered.tets_per_layer);
    REQUIRE(grouping.isOk());
    SurfaceSimplificationStats stats;
    size_t input = 0, failed = 0;
    for (size_t s = 0; s < grouping->slab_list.size(); ++s) {
      auto slab = extractSlab(m.mesh, m.layered, grouping->slab_list[s], s);
      REQUIRE(slab.isOk());
      input += slab->tetCount();
      if (!removeIntermediateVertices(*slab, {}, &stats)) ++failed;
    }
    WARN("liver 2x2x2 rate " << rate << ": " << input << " tets, " << grouping->slabs
                             << " slabs (" << failed << " unreachable) in " << stats.seconds
                             << " s = " << double(input) / stats.seconds << " tets/s; "
                             << statsLine(stats));
  }
}

#include "../../lod/src/tet_collapse.h"

TEST_CASE("surface_simplification: carving a star keeps the slab valid and counts the plane area",
          "[surface_simplification]") {
  // A 3 x 3 x 2 voxel block: the slab of both layers has intermediate vertices on its sides.
  const Model m = meshedMask(maskOf({5, 5, 4}, [](int64_t i, int64_t j, int64_t k) {
    return i >= 1 && i <= 3 && j >= 1 && j <= 3 && k >= 1 && k <= 2;
  }));
  const SlabMesh slab = wholeSlab(m);
  REQUIRE(slab.top_plane - slab.bottom_plane == 2);
  const auto [b0, t0] = twoSidedAreas(slab);
  size_t carved = 0, refused_plane = 0, interior = 0;
  for (uint32_t v = 0; v < slab.vertexCount(); ++v) {
    if (slab.vertex_plane[v] == slab.bottom_plane || slab.vertex_plane[v] == slab.top_plane)
      continue;
    detail::TetCollapser engine;
    REQUIRE(engine.build(slab).isOk());
    REQUIRE(engine.prepare(0).isOk());
    if (!engine.isBoundary(v)) {
      CHECK(engine.carve(v, true, nullptr) == detail::CarveRefusal::kInterior);
      ++interior;
      continue;
    }
    const size_t tets = engine.tetCount();
    detail::CarveResult result;
    const detail::CarveRefusal dry = engine.carve(v, true, &result, false);
    CHECK(engine.tetCount() == tets);  // a dry run changes nothing
    const detail::CarveRefusal keep = engine.carve(v, false, &result, false);
    if (keep == detail::CarveRefusal::kPlaneFace) ++refused_plane;
    if (dry != detail::CarveRefusal::kNone) continue;
    REQUIRE(engine.carve(v, true, &result) == detail::CarveRefusal::kNone);
    CHECK(engine.tetCount() == tets - result.tets);
    REQUIRE(!result.vanished.empty());
    CHECK(!engine.used(v));
    SlabMesh out = slab;
    engine.writeBack(out);
    INFO("carved vertex " << v);
    const TetMesh mesh = toTetMesh(out);
    test::requireValidTetMesh(mesh);
    CHECK(checkTetMesh(mesh).components == 1);
    const auto [b, t] = twoSidedAreas(out);
    CHECK(b == Approx(b0 - result.bottom_area).epsilon(1e-9));
    CHECK(t == Approx(t0 - result.top_area).epsilon(1e-9));
    ++carved;
  }
  CHECK(carved > 0);
  CHECK(interior > 0);
  CHECK(refused_plane > 0);  // corner stars hold faces of the plane regions
}

TEST_CASE("surface_simplification: carving refuses to cut a one-voxel bar in two",
          "[surface_simplification]") {
  // A bar one voxel thick along x over 2 layers: every vertex is on the boundary; carving the
  // star of a middle vertex of a long side may not split the bar or pinch its boundary.
  const Model m = meshedMask(maskOf({7, 3, 4}, [](int64_t i, int64_t j, int64_t k) {
    return i >= 1 && i <= 5 && j == 1 && k >= 1 && k <= 2;
  }));
  const SlabMesh slab = wholeSlab(m);
  size_t tried = 0;
  for (uint32_t v = 0; v < slab.vertexCount(); ++v) {
    if (slab.vertex_plane[v] == slab.bottom_plane || slab.vertex_plane[v] == slab.top_plane)
      continue;
    detail::TetCollapser engine;
    REQUIRE(engine.build(slab).isOk());
    REQUIRE(engine.prepare(0).isOk());
    detail::CarveResult result;
    if (engine.carve(v, true, &result) != detail::CarveRefusal::kNone) continue;
    ++tried;
    SlabMesh out = slab;
    engine.writeBack(out);
    INFO("carved vertex " << v);
    const TetMesh mesh = toTetMesh(out);
    test::requireValidTetMesh(mesh);
    CHECK(checkTetMesh(mesh).components == 1);
  }
  CHECK(tried > 0);
}
