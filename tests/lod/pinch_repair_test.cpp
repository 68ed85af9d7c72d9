// Tests of the shared-plane pinch repair (lod/src/pinch_repair.cpp): two valid slabs whose caps
// meet at a vertex only are made one manifold level by filling a notch, and a configuration the
// fill cannot reach is left as it was.
#include "../../lod/src/pinch_repair.h"

#include <algorithm>
#include <array>
#include <catch2/catch.hpp>
#include <cmath>
#include <set>
#include <string>
#include <vector>

#include "tetlod/lod/mesh_check.h"
#include "tetlod/lod/plane_conformity.h"
#include "tetlod/lod/predicates.h"
#include "tetlod/lod/slab_mesh.h"

using namespace tetlod;
using namespace tetlod::lod;

namespace {

// Appends the prism (a, b, c) x (A, B, C) as three positive tets; every quad's diagonal runs
// through its smallest vertex index, so neighbouring prisms of one slab conform.
void addPrism(SlabMesh& s, std::array<uint32_t, 3> bottom, std::array<uint32_t, 3> top) {
  // Rotate so that the smallest of the six indices is bottom[0] (or top[0], then swap planes).
  uint32_t lowest = UINT32_MAX;
  int at = 0;
  for (int i = 0; i < 3; ++i) {
    if (bottom[size_t(i)] < lowest) lowest = bottom[size_t(i)], at = i;
    if (top[size_t(i)] < lowest) lowest = top[size_t(i)], at = i + 3;
  }
  if (at >= 3) std::swap(bottom, top), at -= 3;
  std::rotate(bottom.begin(), bottom.begin() + at, bottom.end());
  std::rotate(top.begin(), top.begin() + at, top.end());
  const uint32_t a = bottom[0], b = bottom[1], c = bottom[2], A = top[0], B = top[1], C = top[2];
  std::vector<std::array<uint32_t, 4>> tets{{a, b, c, A}};
  if (std::min(b, C) < std::min(c, B)) {
    tets.push_back({A, b, c, C});
    tets.push_back({A, b, C, B});
  } else {
    tets.push_back({A, b, c, B});
    tets.push_back({A, c, C, B});
  }
  for (auto t : tets) {
    double p[4][3];
    for (int k = 0; k < 4; ++k)
      for (int d = 0; d < 3; ++d) p[k][d] = s.positions[3 * t[size_t(k)] + size_t(d)];
    const int o = orient3d(p[0], p[1], p[2], p[3]);
    REQUIRE(o != 0);
    if (o < 0) std::swap(t[2], t[3]);
    s.tets.insert(s.tets.end(), t.begin(), t.end());
  }
}

// A slab between z0 and z1 (planes p0, p1) over the triangles (0, i, i + 1) of a hexagon fan
// around the origin, for the sectors listed. Vertices: 0..6 on the bottom plane (the centre,
// then the ring), 7..13 on the top plane.
SlabMesh hexagonSlab(float z0, float z1, size_t p0, const std::vector<int>& sectors) {
  SlabMesh s;
  s.bottom_plane = p0;
  s.top_plane = p0 + 1;
  s.slab_index = p0;
  s.z_bottom = z0;
  s.z_top = z1;
  for (int level = 0; level < 2; ++level) {
    const float z = level ? z1 : z0;
    const uint32_t plane = uint32_t(p0) + uint32_t(level);
    s.addVertex({0.0f, 0.0f, z}, plane);
    for (int i = 0; i < 6; ++i) {
      const double angle = 2.0 * M_PI * i / 6.0;
      s.addVertex({float(4.0 * std::cos(angle)), float(4.0 * std::sin(angle)), z}, plane);
    }
  }
  for (int i : sectors) {
    const uint32_t p = uint32_t(1 + i), q = uint32_t(1 + (i + 1) % 6);
    addPrism(s, {0, p, q}, {7, p + 7, q + 7});
  }
  return s;
}

// A slab of unit cubes [x, x+1] x [y, y+1] x [z0, z1], each split into six tets along the main
// diagonal (Kuhn), on a 3 x 3 grid of points per plane.
SlabMesh cubeSlab(float z0, float z1, size_t p0, const std::vector<std::array<int, 2>>& cells) {
  SlabMesh s;
  s.bottom_plane = p0;
  s.top_plane = p0 + 1;
  s.z_bottom = z0;
  s.z_top = z1;
  for (int level = 0; level < 2; ++level)
    for (int y = 0; y < 3; ++y)
      for (int x = 0; x < 3; ++x)
        s.addVertex({float(x), float(y), level ? z1 : z0}, uint32_t(p0) + uint32_t(level));
  auto id = [](int x, int y, int z) { return uint32_t(x + 3 * y + 9 * z); };
  for (const auto& c : cells) {
    const int x = c[0], y = c[1];
    // The six Kuhn tets of a cube: paths from corner 000 to 111.
    const std::array<std::array<int, 3>, 6> orders{
        {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}}};
    for (const auto& order : orders) {
      std::array<int, 3> p{0, 0, 0};
      std::array<uint32_t, 4> t{};
      t[0] = id(x, y, 0);
      for (int k = 0; k < 3; ++k) {
        p[size_t(order[size_t(k)])] = 1;
        t[size_t(k) + 1] = id(x + p[0], y + p[1], p[2]);
      }
      double q[4][3];
      for (int k = 0; k < 4; ++k)
        for (int d = 0; d < 3; ++d) q[k][d] = s.positions[3 * t[size_t(k)] + size_t(d)];
      if (orient3d(q[0], q[1], q[2], q[3]) < 0) std::swap(t[2], t[3]);
      s.tets.insert(s.tets.end(), t.begin(), t.end());
    }
  }
  // Drop the grid points no cube uses.
  SlabMesh out = s;
  out.positions.clear();
  out.input_vertex.clear();
  out.vertex_plane.clear();
  out.vertex_flags.clear();
  std::vector<uint32_t> index(s.vertexCount(), UINT32_MAX);
  for (uint32_t& v : out.tets) {
    if (index[v] == UINT32_MAX) index[v] = out.addVertex(s.position(v), s.vertex_plane[v]);
    v = index[v];
  }
  return out;
}

MeshReport check(const TetMesh& mesh) {
  CheckOptions options;
  options.quality = false;
  return checkTetMesh(mesh, options);
}

double volume(const TetMesh& mesh) {
  double sum = 0;
  for (size_t t = 0; t < mesh.tetCount(); ++t) {
    double p[4][3];
    for (int k = 0; k < 4; ++k)
      for (int d = 0; d < 3; ++d)
        p[k][d] = mesh.positions[3 * mesh.tets[4 * t + size_t(k)] + size_t(d)];
    double e[3][3];
    for (int k = 0; k < 3; ++k)
      for (int d = 0; d < 3; ++d) e[k][d] = p[k + 1][d] - p[0][d];
    sum += (e[0][0] * (e[1][1] * e[2][2] - e[1][2] * e[2][1]) -
            e[0][1] * (e[1][0] * e[2][2] - e[1][2] * e[2][0]) +
            e[0][2] * (e[1][0] * e[2][1] - e[1][1] * e[2][0])) /
           6.0;
  }
  return sum;
}

}  // namespace

TEST_CASE("pinch_repair: caps meeting at a vertex from opposite sides are made one disk") {
  // Below the plane z = 1 every sector but 5, above it every sector but 2: each slab alone is
  // valid, the level is pinched at the centre (the gaps above sector 2 and below sector 5 touch
  // there only).
  std::vector<SlabMesh> slabs{hexagonSlab(0, 1, 0, {0, 1, 2, 3, 4}),
                              hexagonSlab(1, 2, 1, {0, 1, 3, 4, 5})};
  slabs[1].slab_index = 1;
  for (const SlabMesh& s : slabs) REQUIRE(check(toTetMesh(s)).valid());
  const TetMesh before = assembleLevel(slabs, 1);
  const MeshReport pinched = check(before);
  REQUIRE(pinched.non_manifold_vertices.count == 1);
  CHECK(pinched.non_manifold_edges.count == 0);
  const std::vector<uint32_t> lower_tets = slabs[0].tets;

  detail::PinchRepairStats stats;
  CHECK(detail::repairPlanePinches(slabs, 1, 16, &stats) == 1);
  CHECK(stats.pinched == 1);
  CHECK(stats.repaired == 1);
  // The upper slab's walls at the notch meet at the top centre: one tet (centre, ring 2, ring 3,
  // top centre) fills the notch's plane triangle.
  CHECK(stats.tets_added == 1);
  CHECK(slabs[0].tets == lower_tets);
  CHECK(slabs[1].tetCount() == 16);
  const TetMesh after = assembleLevel(slabs, 1);
  const MeshReport repaired = check(after);
  INFO((repaired.problems().empty() ? std::string() : repaired.problems().front()));
  CHECK(repaired.valid());
  CHECK(repaired.layers.layered);
  // A third of a sector prism (a triangle of side 4, height 1) more.
  CHECK(volume(after) - volume(before) == Approx(std::sqrt(3.0) / 4.0 * 16.0 / 3.0).epsilon(1e-6));
  // Nothing left to repair.
  detail::PinchRepairStats again;
  CHECK(detail::repairPlanePinches(slabs, 1, 16, &again) == 0);
  CHECK(again.pinched == 0);
}

TEST_CASE("pinch_repair: a pinch no notch fill reaches is left as it was") {
  // Two L-shaped slabs of unit cubes: below every cell but (1, 1), above every cell but
  // (0, 0). The notches' corners (0, 0) and (2, 2) are missing from the filling side, so no
  // fill of the existing vertices exists; the slabs must come back unchanged.
  std::vector<SlabMesh> slabs{cubeSlab(0, 1, 0, {{0, 0}, {1, 0}, {0, 1}}),
                              cubeSlab(1, 2, 1, {{1, 0}, {0, 1}, {1, 1}})};
  for (const SlabMesh& s : slabs) {
    const MeshReport r = check(toTetMesh(s));
    INFO((r.problems().empty() ? std::string() : r.problems().front()));
    REQUIRE(r.valid());
  }
  REQUIRE(check(assembleLevel(slabs, 1)).non_manifold_vertices.count == 1);
  const std::vector<uint32_t> lower = slabs[0].tets, upper = slabs[1].tets;
  detail::PinchRepairStats stats;
  CHECK(detail::repairPlanePinches(slabs, 1, 16, &stats) == 0);
  CHECK(stats.pinched == 1);
  CHECK(stats.tets_added == 0);
  CHECK(slabs[0].tets == lower);
  CHECK(slabs[1].tets == upper);
}

TEST_CASE("pinch_repair: slabs that do not share a plane are not touched") {
  // The same pinched pair with the upper slab on another plane index: not a shared plane.
  std::vector<SlabMesh> slabs{hexagonSlab(0, 1, 0, {0, 1, 2, 3, 4}),
                              hexagonSlab(1, 2, 1, {0, 1, 3, 4, 5})};
  slabs[1].bottom_plane = 5;
  slabs[1].top_plane = 6;
  const std::vector<uint32_t> upper = slabs[1].tets;
  detail::PinchRepairStats stats;
  CHECK(detail::repairPlanePinches(slabs, 1, 16, &stats) == 0);
  CHECK(stats.pinched == 0);
  CHECK(slabs[1].tets == upper);
}

TEST_CASE("pinch_repair: a slab's lost triangle under the other slab's cap is given back") {
  // Below the plane every sector, above every sector but 2 (as if a star carved there): the
  // level is valid but has a step where the input had none. fillPlaneNotches gives sector 2's
  // plane triangle back to the upper slab.
  std::vector<SlabMesh> slabs{hexagonSlab(0, 1, 0, {0, 1, 2, 3, 4, 5}),
                              hexagonSlab(1, 2, 1, {0, 1, 3, 4, 5})};
  slabs[1].slab_index = 1;
  const TetMesh before = assembleLevel(slabs, 1);
  REQUIRE(check(before).valid());
  const std::vector<uint32_t> lower_tets = slabs[0].tets;
  detail::PinchRepairStats stats;
  detail::fillPlaneNotches(slabs, 1, &stats);
  CHECK(stats.notches_filled == 1);
  CHECK(stats.notch_tets == 1);
  CHECK(stats.notch_area_mm2 == Approx(std::sqrt(3.0) / 4.0 * 16.0));
  CHECK(stats.notch_fills_undone == 0);
  CHECK(slabs[0].tets == lower_tets);
  const TetMesh after = assembleLevel(slabs, 1);
  CHECK(check(after).valid());
  CHECK(check(toTetMesh(slabs[1])).valid());
  CHECK(volume(after) - volume(before) == Approx(std::sqrt(3.0) / 4.0 * 16.0 / 3.0).epsilon(1e-6));
  // Nothing left to give back.
  detail::PinchRepairStats again;
  detail::fillPlaneNotches(slabs, 1, &again);
  CHECK(again.notches_filled == 0);
}

TEST_CASE("pinch_repair: giving back lost triangles also mends a pinch") {
  std::vector<SlabMesh> slabs{hexagonSlab(0, 1, 0, {0, 1, 2, 3, 4}),
                              hexagonSlab(1, 2, 1, {0, 1, 3, 4, 5})};
  slabs[1].slab_index = 1;
  REQUIRE(check(assembleLevel(slabs, 1)).non_manifold_vertices.count == 1);
  detail::PinchRepairStats stats;
  detail::fillPlaneNotches(slabs, 1, &stats);
  // Sector 2 back to the upper slab, sector 5 back to the lower one.
  CHECK(stats.notches_filled == 2);
  const MeshReport r = check(assembleLevel(slabs, 1));
  CHECK(r.valid());
  CHECK(r.non_manifold_vertices.count == 0);
}
