// Tests of the plane sections (lod/src/plane_sections.cpp): cross-sections R_p^- and R_p^+,
// their contours (simple loops, outer counter-clockwise, holes clockwise with their parent),
// areas, the arrangement and its caps; against voxel counts, flood-filled slice topology and
// extractBoundary on voxel meshes of seeded random volumes and the liver CT, hand-made pinches,
// and the errors for non-conforming, inverted and overlapping faces.
#include "tetlod/lod/plane_sections.h"

#include <algorithm>
#include <array>
#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <iostream>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "mesh_asserts.h"
#include "random_volumes.h"
#include "liver_fixture.h"
#include "test_support.h"
#include "tetlod/io/volume_io.h"
#include "tetlod/lod/layer_grouping.h"
#include "tetlod/lod/layered_model.h"
#include "tetlod/lod/mesh_check.h"
#include "tetlod/lod/predicates.h"
#include "tetlod/lod/voxel_mesher.h"

using namespace tetlod;
using namespace tetlod::lod;

namespace {

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

std::vector<size_t> allPlanes(const LayeredModel& model) {
  std::vector<size_t> planes(model.planes.size());
  for (size_t p = 0; p < planes.size(); ++p) planes[p] = p;
  return planes;
}

void xy(const TetMesh& mesh, uint32_t v, double out[2]) {
  out[0] = mesh.positions[3 * size_t(v)];
  out[1] = mesh.positions[3 * size_t(v) + 1];
}

double shoelace(const TetMesh& mesh, const std::vector<uint32_t>& loop) {
  double sum = 0;
  for (size_t i = 0; i < loop.size(); ++i) {
    double a[2], b[2];
    xy(mesh, loop[i], a);
    xy(mesh, loop[(i + 1) % loop.size()], b);
    sum += a[0] * b[1] - a[1] * b[0];
  }
  return 0.5 * sum;
}

/// Every property a region must have, checked independently of how it was built.
void requireRegionInvariants(const TetMesh& mesh, const SectionRegion& region) {
  double area = 0;
  std::map<uint64_t, int> uses;
  std::vector<std::pair<uint32_t, uint32_t>> directed;
  for (const SectionTriangle& tri : region.triangles) {
    double a[2], b[2], c[2];
    xy(mesh, tri.v[0], a);
    xy(mesh, tri.v[1], b);
    xy(mesh, tri.v[2], c);
    REQUIRE(orient2d(a, b, c) > 0);
    area += 0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]));
    for (int k = 0; k < 3; ++k) {
      ++uses[edgeKey(tri.v[k], tri.v[(k + 1) % 3])];
      directed.push_back({tri.v[k], tri.v[(k + 1) % 3]});
    }
  }
  CHECK(region.area == Approx(area));
  std::vector<std::pair<uint32_t, uint32_t>> boundary;
  for (const auto& e : directed)
    if (uses[edgeKey(e.first, e.second)] == 1) boundary.push_back(e);
  std::sort(boundary.begin(), boundary.end());

  std::vector<std::pair<uint32_t, uint32_t>> loop_edges;
  double loop_sum = 0;
  for (size_t l = 0; l < region.loops.size(); ++l) {
    const ContourLoop& loop = region.loops[l];
    INFO("loop " << l);
    REQUIRE(loop.vertices.size() >= 3);
    CHECK(loop.vertices[0] == *std::min_element(loop.vertices.begin(), loop.vertices.end()));
    std::vector<uint32_t> sorted = loop.vertices;
    std::sort(sorted.begin(), sorted.end());
    CHECK(std::adjacent_find(sorted.begin(), sorted.end()) == sorted.end());  // simple
    CHECK(loop.signed_area == Approx(shoelace(mesh, loop.vertices)));
    CHECK(loop.hole == (loop.signed_area < 0));
    if (loop.hole) {
      REQUIRE(loop.parent >= 0);
      REQUIRE(size_t(loop.parent) < region.loops.size());
      CHECK(!region.loops[size_t(loop.parent)].hole);
      CHECK(region.loops[size_t(loop.parent)].signed_area > -loop.signed_area);
    } else {
      CHECK(loop.parent == -1);
    }
    loop_sum += loop.signed_area;
    for (size_t i = 0; i < loop.vertices.size(); ++i)
      loop_edges.push_back({loop.vertices[i], loop.vertices[(i + 1) % loop.vertices.size()]});
    if (l > 0) {
      const auto& prev = region.loops[l - 1].vertices;
      CHECK(std::make_pair(prev[0], prev[1]) < std::make_pair(loop.vertices[0], loop.vertices[1]));
    }
  }
  std::sort(loop_edges.begin(), loop_edges.end());
  CHECK(loop_edges == boundary);  // every boundary edge in exactly one loop, region on the left
  CHECK(loop_sum == Approx(region.area).margin(1e-9));
  for (size_t i = 1; i < region.triangles.size(); ++i)
    CHECK(region.triangles[i - 1].tet < region.triangles[i].tet);
}

/// Boundary faces of the mesh with all three vertices on plane p, in (tet, face) order.
std::vector<BoundaryFace> boundaryOnPlane(const std::vector<BoundaryFace>& boundary,
                                          const LayeredModel& model, size_t p) {
  std::vector<BoundaryFace> out;
  for (const BoundaryFace& f : boundary)
    if (model.vertex_plane[f.v[0]] == p && model.vertex_plane[f.v[1]] == p &&
        model.vertex_plane[f.v[2]] == p)
      out.push_back(f);
  return out;
}

void requireSameFaces(const std::vector<BoundaryFace>& a, const std::vector<BoundaryFace>& b) {
  REQUIRE(a.size() == b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    CHECK(a[i].tet == b[i].tet);
    CHECK(a[i].face == b[i].face);
    CHECK(a[i].v == b[i].v);
  }
}

/// The arrangement against its two regions, and its caps against the mesh's boundary.
void requireArrangement(const TetMesh& mesh, const LayeredModel& model,
                        const std::vector<BoundaryFace>& boundary, const PlaneSection& s) {
  std::map<std::array<uint32_t, 3>, std::pair<uint32_t, uint32_t>> expected;
  auto key = [](std::array<uint32_t, 3> v) {
    std::sort(v.begin(), v.end());
    return v;
  };
  for (const SectionTriangle& t : s.below.triangles) {
    auto& e =
        expected.emplace(key(t.v), std::make_pair(kNoSectionTet, kNoSectionTet)).first->second;
    e.first = t.tet;
  }
  for (const SectionTriangle& t : s.above.triangles) {
    auto& e =
        expected.emplace(key(t.v), std::make_pair(kNoSectionTet, kNoSectionTet)).first->second;
    e.second = t.tet;
  }
  REQUIRE(s.arrangement.size() == expected.size());
  size_t i = 0;
  for (const auto& [k, tets] : expected) {
    const ArrangementTriangle& a = s.arrangement[i++];
    CHECK(key(a.v) == k);
    CHECK(a.tet_below == tets.first);
    CHECK(a.tet_above == tets.second);
    CHECK(a.sides == ((tets.first != kNoSectionTet ? kSectionBelow : 0) |
                      (tets.second != kNoSectionTet ? kSectionAbove : 0)));
    double p[3][2];
    for (int c = 0; c < 3; ++c) xy(mesh, a.v[c], p[c]);
    CHECK(orient2d(p[0], p[1], p[2]) > 0);
  }
  requireSameFaces(s.caps, boundaryOnPlane(boundary, model, s.plane));
  if (s.plane == 0) CHECK(s.below.triangles.empty());
  if (s.plane + 1 == model.planes.size()) CHECK(s.above.triangles.empty());
}

void requireSameRegion(const SectionRegion& a, const SectionRegion& b) {
  REQUIRE(a.triangles.size() == b.triangles.size());
  for (size_t i = 0; i < a.triangles.size(); ++i) {
    CHECK(a.triangles[i].v == b.triangles[i].v);
    CHECK(a.triangles[i].tet == b.triangles[i].tet);
    CHECK(a.triangles[i].face == b.triangles[i].face);
  }
  REQUIRE(a.loops.size() == b.loops.size());
  for (size_t i = 0; i < a.loops.size(); ++i) {
    CHECK(a.loops[i].vertices == b.loops[i].vertices);
    CHECK(a.loops[i].hole == b.loops[i].hole);
    CHECK(a.loops[i].parent == b.loops[i].parent);
    CHECK(a.loops[i].signed_area == b.loops[i].signed_area);
  }
  CHECK(a.area == b.area);
}

void requireSameSection(const PlaneSection& a, const PlaneSection& b) {
  CHECK(a.plane == b.plane);
  CHECK(a.z == b.z);
  requireSameRegion(a.below, b.below);
  requireSameRegion(a.above, b.above);
  REQUIRE(a.arrangement.size() == b.arrangement.size());
  for (size_t i = 0; i < a.arrangement.size(); ++i) {
    CHECK(a.arrangement[i].v == b.arrangement[i].v);
    CHECK(a.arrangement[i].sides == b.arrangement[i].sides);
    CHECK(a.arrangement[i].tet_below == b.arrangement[i].tet_below);
    CHECK(a.arrangement[i].tet_above == b.arrangement[i].tet_above);
  }
  requireSameFaces(a.caps, b.caps);
}

/// 2D topology of one voxel slice by flood fill: 4-connected components of the inside voxels,
/// and background components (4-connected) not reaching the outside.
struct SliceTopology {
  size_t inside = 0;
  size_t components = 0;
  size_t holes = 0;
  std::vector<int> component;  ///< per (i, j): component id or -1
  std::vector<size_t> component_voxels;
  bool pinched = false;  ///< a 2x2 block with two inside voxels on one diagonal only
};

SliceTopology sliceTopology(const VoxelMask& mask, int64_t k) {
  const int64_t nx = mask.dims[0], ny = mask.dims[1];
  SliceTopology t;
  t.component.assign(size_t(nx * ny), -1);
  auto in = [&](int64_t i, int64_t j) {
    return k >= 0 && k < mask.dims[2] && i >= 0 && j >= 0 && i < nx && j < ny &&
           mask.inside[mask.index(i, j, k)] != 0;
  };
  const int di[4] = {1, -1, 0, 0}, dj[4] = {0, 0, 1, -1};
  std::vector<std::pair<int64_t, int64_t>> stack;
  for (int64_t j = 0; j < ny; ++j)
    for (int64_t i = 0; i < nx; ++i) {
      if (!in(i, j)) continue;
      ++t.inside;
      if (t.component[size_t(i + nx * j)] >= 0) continue;
      const int id = int(t.components++);
      t.component_voxels.push_back(0);
      stack.push_back({i, j});
      t.component[size_t(i + nx * j)] = id;
      while (!stack.empty()) {
        auto [ci, cj] = stack.back();
        stack.pop_back();
        ++t.component_voxels[size_t(id)];
        for (int d = 0; d < 4; ++d) {
          const int64_t a = ci + di[d], b = cj + dj[d];
          if (in(a, b) && t.component[size_t(a + nx * b)] < 0) {
            t.component[size_t(a + nx * b)] = id;
            stack.push_back({a, b});
          }
        }
      }
    }
  // Background on the grid padded by one voxel: what the border does not reach is a hole.
  const int64_t px = nx + 2, py = ny + 2;
  std::vector<uint8_t> seen(size_t(px * py), 0);
  auto bg = [&](int64_t i, int64_t j) {  // padded coordinates
    return i >= 0 && j >= 0 && i < px && j < py && !in(i - 1, j - 1);
  };
  auto fill = [&](int64_t si, int64_t sj) {
    stack.push_back({si, sj});
    seen[size_t(si + px * sj)] = 1;
    while (!stack.empty()) {
      auto [ci, cj] = stack.back();
      stack.pop_back();
      for (int d = 0; d < 4; ++d) {
        const int64_t a = ci + di[d], b = cj + dj[d];
        if (bg(a, b) && !seen[size_t(a + px * b)]) {
          seen[size_t(a + px * b)] = 1;
          stack.push_back({a, b});
        }
      }
    }
  };
  fill(0, 0);
  for (int64_t j = 0; j < py; ++j)
    for (int64_t i = 0; i < px; ++i)
      if (bg(i, j) && !seen[size_t(i + px * j)]) {
        ++t.holes;
        fill(i, j);
      }
  for (int64_t j = -1; j < ny; ++j)
    for (int64_t i = -1; i < nx; ++i) {
      const bool a = in(i, j), b = in(i + 1, j), c = in(i, j + 1), d = in(i + 1, j + 1);
      if ((a && d && !b && !c) || (b && c && !a && !d)) t.pinched = true;
    }
  return t;
}

/// The slice index of the mask whose bottom is at height z (vertices at origin + (k - 0.5) s).
int64_t maskPlane(const VoxelMask& mask, double z) {
  return int64_t(std::lround((z - mask.origin[2]) / mask.spacing[2] + 0.5));
}

/// A voxel region against its slice: area = voxels * xy area, contours = boundary components,
/// each outer loop with its holes = one 4-connected component of the slice.
void requireMatchesSlice(const TetMesh& mesh, const VoxelMask& mask, const SectionRegion& region,
                         int64_t k, double epsilon) {
  INFO("voxel slice " << k);
  const SliceTopology topo = sliceTopology(mask, k);
  const double voxel_area = mask.spacing[0] * mask.spacing[1];
  CHECK(region.area == Approx(double(topo.inside) * voxel_area).epsilon(epsilon));
  CHECK(region.triangles.size() == 2 * topo.inside);
  if (topo.pinched) return;  // make_manifold meshes have none (checked by the caller)
  CHECK(region.outerCount() == topo.components);
  CHECK(region.holeCount() == topo.holes);
  // Which component each outer loop bounds: the voxel on the left of its first edge.
  std::vector<double> component_area(topo.components, 0.0);
  std::vector<int> outer_of_component(topo.components, -1);
  for (size_t l = 0; l < region.loops.size(); ++l) {
    const ContourLoop& loop = region.loops[l];
    const ContourLoop& outer = loop.hole ? region.loops[size_t(loop.parent)] : loop;
    double a[2], b[2];
    xy(mesh, outer.vertices[0], a);
    xy(mesh, outer.vertices[1], b);
    double m[2] = {0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])};
    const double dx = b[0] - a[0], dy = b[1] - a[1];
    if (std::abs(dx) > std::abs(dy)) {
      m[1] += (dx > 0 ? 0.5 : -0.5) * mask.spacing[1];  // left of +x is +y
    } else {
      m[0] += (dy > 0 ? -0.5 : 0.5) * mask.spacing[0];  // left of +y is -x
    }
    const int64_t i = std::lround((m[0] - mask.origin[0]) / mask.spacing[0]);
    const int64_t j = std::lround((m[1] - mask.origin[1]) / mask.spacing[1]);
    REQUIRE(i >= 0);
    REQUIRE(j >= 0);
    REQUIRE(i < mask.dims[0]);
    REQUIRE(j < mask.dims[1]);
    const int c = topo.component[size_t(i + mask.dims[0] * j)];
    REQUIRE(c >= 0);
    component_area[size_t(c)] += loop.signed_area;
    if (!loop.hole) {
      CHECK(outer_of_component[size_t(c)] == -1);  // one outer loop per component
      outer_of_component[size_t(c)] = int(l);
    }
  }
  for (size_t c = 0; c < topo.components; ++c)
    CHECK(component_area[c] ==
          Approx(double(topo.component_voxels[c]) * voxel_area).epsilon(epsilon));
}

/// All sections of a voxel mesh against its mask and boundary; returns the number of holes.
size_t requireVoxelSections(const VoxelMeshResult& voxels, bool expect_no_pinch, double epsilon) {
  const TetMesh& mesh = voxels.mesh;
  auto model = analyzeLayeredModel(mesh);
  REQUIRE(model.isOk());
  auto sections = planeSections(mesh, *model, allPlanes(*model));
  REQUIRE(sections.isOk());
  REQUIRE(sections->size() == model->planes.size());
  const std::vector<BoundaryFace> boundary = extractBoundary(mesh);
  size_t caps = 0, holes = 0;
  for (const PlaneSection& s : *sections) {
    holes += s.below.holeCount() + s.above.holeCount();
    INFO("plane " << s.plane << " at z = " << s.z);
    requireRegionInvariants(mesh, s.below);
    requireRegionInvariants(mesh, s.above);
    requireArrangement(mesh, *model, boundary, s);
    const int64_t k = maskPlane(voxels.mask, s.z);
    if (expect_no_pinch) {
      CHECK_FALSE(sliceTopology(voxels.mask, k - 1).pinched);
      CHECK_FALSE(sliceTopology(voxels.mask, k).pinched);
    }
    requireMatchesSlice(mesh, voxels.mask, s.below, k - 1, epsilon);
    requireMatchesSlice(mesh, voxels.mask, s.above, k, epsilon);
    caps += s.caps.size();
  }
  // Voxel boundaries are caps or vertical walls: every horizontal boundary face is a cap.
  size_t horizontal = 0;
  for (const BoundaryFace& f : boundary)
    if (model->vertex_plane[f.v[0]] == model->vertex_plane[f.v[1]] &&
        model->vertex_plane[f.v[1]] == model->vertex_plane[f.v[2]])
      ++horizontal;
  CHECK(caps == horizontal);

  // Deterministic, and independent of the order of the tets and of their vertices.
  auto again = planeSections(mesh, *model, allPlanes(*model));
  REQUIRE(again.isOk());
  for (size_t p = 0; p < sections->size(); ++p) requireSameSection((*sections)[p], (*again)[p]);
  TetMesh shuffled = mesh;
  test::Rng rng(77);
  const size_t n = shuffled.tetCount();
  for (size_t t = n; t > 1; --t) {
    const size_t u = size_t(rng.range(0, int64_t(t) - 1));
    for (int c = 0; c < 4; ++c) std::swap(shuffled.tets[4 * (t - 1) + c], shuffled.tets[4 * u + c]);
  }
  for (size_t t = 0; t < n; ++t)  // an even permutation keeps the orientation
    std::rotate(&shuffled.tets[4 * t], &shuffled.tets[4 * t] + (t % 3), &shuffled.tets[4 * t] + 3);
  auto shuffled_model = analyzeLayeredModel(shuffled);
  REQUIRE(shuffled_model.isOk());
  auto shuffled_sections = planeSections(shuffled, *shuffled_model, allPlanes(*shuffled_model));
  REQUIRE(shuffled_sections.isOk());
  for (size_t p = 0; p < sections->size(); ++p) {
    const PlaneSection& a = (*sections)[p];
    const PlaneSection& b = (*shuffled_sections)[p];
    for (const auto* pair : {&a.below, &a.above}) {
      const SectionRegion& ra = *pair;
      const SectionRegion& rb = pair == &a.below ? b.below : b.above;
      REQUIRE(ra.loops.size() == rb.loops.size());
      for (size_t l = 0; l < ra.loops.size(); ++l) {
        CHECK(ra.loops[l].vertices == rb.loops[l].vertices);
        CHECK(ra.loops[l].parent == rb.loops[l].parent);
      }
    }
    CHECK(a.arrangement.size() == b.arrangement.size());
    CHECK(a.caps.size() == b.caps.size());
  }
  return holes;
}

/// Voxel cells (i, j, 0) of one layer as a tet mesh, with its model.
struct Layer {
  TetMesh mesh;
  LayeredModel model;
};

Layer cellsLayer(const std::vector<std::array<int, 2>>& cells) {
  std::vector<std::array<int, 3>> cubes;
  for (const auto& c : cells) cubes.push_back({c[0], c[1], 0});
  Layer layer;
  layer.mesh = test::cubeCellsMesh(cubes);
  auto model = analyzeLayeredModel(layer.mesh);
  REQUIRE(model.isOk());
  layer.model = std::move(*model);
  return layer;
}

/// Index of the vertex at (x, y, z), which must exist.
uint32_t vertexAt(const TetMesh& mesh, float x, float y, float z) {
  for (size_t v = 0; v < mesh.vertexCount(); ++v)
    if (mesh.positions[3 * v] == x && mesh.positions[3 * v + 1] == y &&
        mesh.positions[3 * v + 2] == z)
      return uint32_t(v);
  FAIL("no vertex at (" << x << ", " << y << ", " << z << ")");
  return 0;
}

uint32_t addVertex(TetMesh& mesh, float x, float y, float z) {
  mesh.positions.insert(mesh.positions.end(), {x, y, z});
  return uint32_t(mesh.vertexCount() - 1);
}

/// Appends the tet (a, b, c, d), swapped to positive orientation.
void addPositiveTet(TetMesh& mesh, uint32_t a, uint32_t b, uint32_t c, uint32_t d) {
  double p[4][3];
  const uint32_t v[4] = {a, b, c, d};
  for (int k = 0; k < 4; ++k)
    for (int c2 = 0; c2 < 3; ++c2) p[k][c2] = mesh.positions[3 * size_t(v[k]) + size_t(c2)];
  if (orient3d(p[0], p[1], p[2], p[3]) > 0)
    mesh.tets.insert(mesh.tets.end(), {a, b, c, d});
  else
    mesh.tets.insert(mesh.tets.end(), {b, a, c, d});
}

size_t firstTetOfType(const TetMesh& mesh, const LayeredModel& model, LayeredTetType type) {
  for (size_t t = 0; t < mesh.tetCount(); ++t)
    if (model.tetType(mesh, t) == type) return t;
  FAIL("no tet of that type");
  return 0;
}

}  // namespace

TEST_CASE("plane_sections: a 2 x 2 x 2 cube block", "[plane_sections]") {
  const TetMesh mesh = test::unitCubeMesh(2);
  auto model = analyzeLayeredModel(mesh);
  REQUIRE(model.isOk());
  auto sections = planeSections(mesh, *model, {0, 1, 2});
  REQUIRE(sections.isOk());
  REQUIRE(sections->size() == 3);
  const std::vector<BoundaryFace> boundary = extractBoundary(mesh);
  for (const PlaneSection& s : *sections) {
    INFO("plane " << s.plane);
    CHECK(s.z == double(s.plane));
    requireRegionInvariants(mesh, s.below);
    requireRegionInvariants(mesh, s.above);
    requireArrangement(mesh, *model, boundary, s);
  }
  const PlaneSection& bottom = (*sections)[0];
  const PlaneSection& middle = (*sections)[1];
  const PlaneSection& top = (*sections)[2];
  CHECK(bottom.below.triangles.empty());
  CHECK(bottom.below.loops.empty());
  CHECK(bottom.below.area == 0);
  CHECK(bottom.above.triangles.size() == 8);
  CHECK(bottom.above.area == 4.0);
  REQUIRE(bottom.above.loops.size() == 1);
  CHECK(!bottom.above.loops[0].hole);
  CHECK(bottom.above.loops[0].signed_area == 4.0);
  // The 8 boundary grid points of z = 0 counter-clockwise, from vertex 0 = (0, 0, 0).
  CHECK(bottom.above.loops[0].vertices == std::vector<uint32_t>{0, 1, 2, 5, 8, 7, 6, 3});
  CHECK(bottom.caps.size() == 8);
  CHECK(middle.below.area == 4.0);
  CHECK(middle.above.area == 4.0);
  CHECK(middle.arrangement.size() == 8);
  for (const ArrangementTriangle& a : middle.arrangement)
    CHECK(a.sides == (kSectionBelow | kSectionAbove));
  CHECK(middle.caps.empty());
  CHECK(top.above.triangles.empty());
  CHECK(top.below.loops.size() == 1);
  CHECK(top.caps.size() == 8);

  // The single-plane call gives the same as the pass over several planes.
  for (size_t p = 0; p < 3; ++p) {
    auto one = planeSection(mesh, *model, p);
    REQUIRE(one.isOk());
    requireSameSection(*one, (*sections)[p]);
  }
  auto none = planeSections(mesh, *model, {});
  REQUIRE(none.isOk());
  CHECK(none->empty());
}

TEST_CASE("plane_sections: a ring of cells has an outer loop and a hole", "[plane_sections]") {
  std::vector<std::array<int, 2>> ring;
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i)
      if (i != 1 || j != 1) ring.push_back({i, j});
  const Layer layer = cellsLayer(ring);
  const std::vector<BoundaryFace> boundary = extractBoundary(layer.mesh);
  for (size_t p = 0; p < 2; ++p) {
    auto s = planeSection(layer.mesh, layer.model, p);
    REQUIRE(s.isOk());
    const SectionRegion& r = p == 0 ? s->above : s->below;
    requireRegionInvariants(layer.mesh, r);
    requireArrangement(layer.mesh, layer.model, boundary, *s);
    CHECK(r.area == 8.0);
    REQUIRE(r.loops.size() == 2);
    CHECK(r.outerCount() == 1);
    CHECK(r.holeCount() == 1);
    const ContourLoop& outer = r.loops[0].hole ? r.loops[1] : r.loops[0];
    const ContourLoop& hole = r.loops[0].hole ? r.loops[0] : r.loops[1];
    CHECK(outer.vertices.size() == 12);
    CHECK(outer.signed_area == 9.0);
    CHECK(hole.vertices.size() == 4);
    CHECK(hole.signed_area == -1.0);
    CHECK(&r.loops[size_t(hole.parent)] == &outer);
    CHECK(s->caps.size() == 16);
  }
}

TEST_CASE("plane_sections: a voxel pit gives a hole above and an upward cap", "[plane_sections]") {
  // Slice 0: a solid 4 x 4 block; slices 1 and 2: the block minus its central 2 x 2 (open at
  // the top, so not a cavity).
  VoxelMask mask = test::emptyMask({6, 6, 3});
  for (int64_t k = 0; k < 3; ++k)
    for (int64_t j = 1; j <= 4; ++j)
      for (int64_t i = 1; i <= 4; ++i)
        if (k == 0 || !(i >= 2 && i <= 3 && j >= 2 && j <= 3)) mask.inside[mask.index(i, j, k)] = 1;
  auto voxels = meshVoxels(mask, {});
  REQUIRE(voxels.isOk());
  requireVoxelSections(*voxels, true, 1e-12);
  auto model = analyzeLayeredModel(voxels->mesh);
  REQUIRE(model.isOk());
  REQUIRE(model->planes.size() == 4);
  auto s = planeSection(voxels->mesh, *model, 1);
  REQUIRE(s.isOk());
  CHECK(s->below.loops.size() == 1);
  CHECK(s->below.area == 16.0);
  REQUIRE(s->above.loops.size() == 2);
  CHECK(s->above.holeCount() == 1);
  CHECK(s->above.area == 12.0);
  CHECK(s->arrangement.size() == 32);
  size_t both = 0;
  for (const ArrangementTriangle& a : s->arrangement)
    both += a.sides == (kSectionBelow | kSectionAbove);
  CHECK(both == 24);
  REQUIRE(s->caps.size() == 8);  // the bottom of the pit, facing up
  for (const BoundaryFace& cap : s->caps) {
    CHECK(model->tetLayer(voxels->mesh, cap.tet) == 0);
    double p[3][2];
    for (int c = 0; c < 3; ++c) xy(voxels->mesh, cap.v[c], p[c]);
    CHECK(orient2d(p[0], p[1], p[2]) > 0);  // outward +z
  }
  auto top = planeSection(voxels->mesh, *model, 3);
  REQUIRE(top.isOk());
  for (const BoundaryFace& cap : top->caps) {
    double p[3][2];
    for (int c = 0; c < 3; ++c) xy(voxels->mesh, cap.v[c], p[c]);
    CHECK(orient2d(p[0], p[1], p[2]) > 0);
  }
  auto bottom = planeSection(voxels->mesh, *model, 0);
  REQUIRE(bottom.isOk());
  REQUIRE(bottom->caps.size() == 32);
  for (const BoundaryFace& cap : bottom->caps) {
    double p[3][2];
    for (int c = 0; c < 3; ++c) xy(voxels->mesh, cap.v[c], p[c]);
    CHECK(orient2d(p[0], p[1], p[2]) < 0);  // outward -z
  }
}

TEST_CASE("plane_sections: pinches split into simple loops", "[plane_sections]") {
  SECTION("two cells touching at a corner: two outer loops through the pinch") {
    const Layer layer = cellsLayer({{0, 0}, {1, 1}});
    auto s = planeSection(layer.mesh, layer.model, 0);
    REQUIRE(s.isOk());
    requireRegionInvariants(layer.mesh, s->above);
    requireArrangement(layer.mesh, layer.model, extractBoundary(layer.mesh), *s);
    REQUIRE(s->above.loops.size() == 2);
    const uint32_t pinch = vertexAt(layer.mesh, 1, 1, 0);
    for (const ContourLoop& loop : s->above.loops) {
      CHECK(!loop.hole);
      CHECK(loop.vertices.size() == 4);
      CHECK(loop.signed_area == 1.0);
      CHECK(std::count(loop.vertices.begin(), loop.vertices.end(), pinch) == 1);
    }
  }
  SECTION("a ring whose ends touch at a corner: the outer loop and the hole meet at the pinch") {
    std::vector<std::array<int, 2>> cells;
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 3; ++i)
        if ((i != 1 || j != 1) && (i != 2 || j != 2)) cells.push_back({i, j});
    const Layer layer = cellsLayer(cells);
    auto s = planeSection(layer.mesh, layer.model, 1);
    REQUIRE(s.isOk());
    requireRegionInvariants(layer.mesh, s->below);
    REQUIRE(s->below.loops.size() == 2);
    const ContourLoop& outer = s->below.loops[0].hole ? s->below.loops[1] : s->below.loops[0];
    const ContourLoop& hole = s->below.loops[0].hole ? s->below.loops[0] : s->below.loops[1];
    CHECK(outer.signed_area == 8.0);
    CHECK(outer.vertices.size() == 12);
    CHECK(hole.signed_area == -1.0);
    CHECK(hole.vertices.size() == 4);
    CHECK(&s->below.loops[size_t(hole.parent)] == &outer);
    const uint32_t pinch = vertexAt(layer.mesh, 2, 2, 1);
    CHECK(std::count(outer.vertices.begin(), outer.vertices.end(), pinch) == 1);
    CHECK(std::count(hole.vertices.begin(), hole.vertices.end(), pinch) == 1);
  }
  SECTION("four cells around an empty one, touching at corners: four squares (wedge rule)") {
    const Layer layer = cellsLayer({{1, 0}, {0, 1}, {2, 1}, {1, 2}});
    auto s = planeSection(layer.mesh, layer.model, 0);
    REQUIRE(s.isOk());
    requireRegionInvariants(layer.mesh, s->above);
    REQUIRE(s->above.loops.size() == 4);
    for (const ContourLoop& loop : s->above.loops) {
      CHECK(!loop.hole);
      CHECK(loop.signed_area == 1.0);
    }
  }
  SECTION("a checkerboard: one loop per cell, each pinch vertex in up to four loops") {
    std::vector<std::array<int, 2>> cells;
    for (int j = 0; j < 4; ++j)
      for (int i = 0; i < 4; ++i)
        if ((i + j) % 2 == 0) cells.push_back({i, j});
    const Layer layer = cellsLayer(cells);
    auto s = planeSection(layer.mesh, layer.model, 0);
    REQUIRE(s.isOk());
    requireRegionInvariants(layer.mesh, s->above);
    CHECK(s->above.loops.size() == 8);
    CHECK(s->above.holeCount() == 0);
    const uint32_t centre = vertexAt(layer.mesh, 2, 2, 0);
    size_t through = 0;
    for (const ContourLoop& loop : s->above.loops)
      through += size_t(std::count(loop.vertices.begin(), loop.vertices.end(), centre));
    CHECK(through == 2);
  }
}

TEST_CASE("plane_sections: seeded random voxel meshes match their slices", "[plane_sections]") {
  size_t tested = 0, holes = 0;
  for (uint64_t seed = 1; seed <= 30; ++seed) {
    std::string kind;
    VoxelMask mask = test::randomVolume(seed, {0, 0, 0}, &kind);
    INFO("seed " << seed << " (" << kind << ")");
    if (test::countInside(mask) == 0) continue;
    VoxelMesherOptions options;
    options.fill_cavities = seed % 2 == 0;
    auto voxels = meshVoxels(mask, options);
    if (!voxels.isOk()) continue;
    auto model = analyzeLayeredModel(voxels->mesh);
    if (!model.isOk()) continue;  // non-contiguous slices
    holes += requireVoxelSections(*voxels, true, 1e-6);
    ++tested;
  }
  CHECK(tested >= 20);
  CHECK(holes > 10);
}

TEST_CASE("plane_sections: raw voxel sets with edge and corner contacts", "[plane_sections]") {
  size_t pinched_slices = 0;
  for (uint64_t seed = 100; seed < 116; ++seed) {
    INFO("seed " << seed);
    VoxelMask mask = test::randomNoise(seed, {7, 6, 4}, 0.45);
    VoxelMesherOptions options;
    options.make_manifold = false;
    options.fill_cavities = false;
    auto voxels = meshVoxels(mask, options);
    if (!voxels.isOk()) continue;
    auto model = analyzeLayeredModel(voxels->mesh);
    if (!model.isOk()) continue;
    requireVoxelSections(*voxels, false, 1e-6);
    for (int64_t k = 0; k < voxels->mask.dims[2]; ++k)
      pinched_slices += sliceTopology(voxels->mask, k).pinched;
  }
  CHECK(pinched_slices > 10);  // the pinch handling was exercised
}

TEST_CASE("plane_sections: the kept planes of a layer grouping", "[plane_sections]") {
  VoxelMask mask = test::randomBlobs(5, {14, 12, 9});
  auto voxels = meshVoxels(mask, {});
  REQUIRE(voxels.isOk());
  auto model = analyzeLayeredModel(voxels->mesh);
  REQUIRE(model.isOk());
  auto grouping = groupLayers(0.9, model->tets_per_layer);
  REQUIRE(grouping.isOk());
  REQUIRE(grouping->layers_per_slab == 3);
  auto kept = planeSections(voxels->mesh, *model, grouping->kept_planes);
  auto all = planeSections(voxels->mesh, *model, allPlanes(*model));
  REQUIRE(kept.isOk());
  REQUIRE(all.isOk());
  REQUIRE(kept->size() == grouping->kept_planes.size());
  for (size_t i = 0; i < kept->size(); ++i)
    requireSameSection((*kept)[i], (*all)[grouping->kept_planes[i]]);
  // Slab s: bottom R_a^+ (faces of layer a), top R_b^- (faces of layer b - 1).
  for (size_t s = 0; s < grouping->slabs; ++s) {
    const LayerSlab& slab = grouping->slab_list[s];
    const SectionRegion& bottom = (*kept)[s].above;
    const SectionRegion& top = (*kept)[s + 1].below;
    for (const SectionTriangle& t : bottom.triangles)
      CHECK(model->tetLayer(voxels->mesh, t.tet) == slab.first_layer);
    for (const SectionTriangle& t : top.triangles)
      CHECK(model->tetLayer(voxels->mesh, t.tet) == slab.first_layer + slab.layer_count - 1);
  }
}

TEST_CASE("plane_sections: the liver CT at 12 x 12 x 5", "[plane_sections][data]") {
  const lod::VoxelMeshResult* voxels = test::liverVoxelMesh({12, 12, 5});
  if (!voxels) return;
  requireVoxelSections(*voxels, true, 1e-5);
  auto model = analyzeLayeredModel(voxels->mesh);
  REQUIRE(model.isOk());
  auto grouping = groupLayers(0.95, model->tets_per_layer);
  REQUIRE(grouping.isOk());
  auto kept = planeSections(voxels->mesh, *model, grouping->kept_planes);
  REQUIRE(kept.isOk());
  size_t loops = 0, holes = 0;
  for (const PlaneSection& s : *kept) {
    loops += s.below.loops.size() + s.above.loops.size();
    holes += s.below.holeCount() + s.above.holeCount();
  }
  std::cout << "liver 12x12x5: " << kept->size() << " kept planes, " << loops << " contour loops ("
            << holes << " holes)\n";
  CHECK(loops >= kept->size());
}

TEST_CASE("plane_sections: a face shared by two tets of one layer is not conforming",
          "[plane_sections]") {
  TetMesh mesh = test::unitCubeMesh(1);
  auto model0 = analyzeLayeredModel(mesh);
  REQUIRE(model0.isOk());
  const size_t t0 = firstTetOfType(mesh, *model0, LayeredTetType::kT0);
  for (int c = 0; c < 4; ++c) mesh.tets.push_back(mesh.tets[4 * t0 + size_t(c)]);
  auto model = analyzeLayeredModel(mesh);
  REQUIRE(model.isOk());
  auto sections = planeSections(mesh, *model, {0, 1});
  REQUIRE(!sections.isOk());
  CHECK(sections.status().code() == StatusCode::kInvalidMesh);
  const std::string& msg = sections.status().message();
  INFO(msg);
  CHECK(contains(msg, "plane 1 (z = 1)"));
  CHECK(contains(msg, "tet " + std::to_string(t0) + " and tet 6"));
  CHECK(contains(msg, "not conforming"));
  // Plane 0 alone is fine: the duplicated tet has no face there.
  CHECK(planeSection(mesh, *model, 0).isOk());
}

TEST_CASE("plane_sections: an inverted tet gives a clockwise face", "[plane_sections]") {
  for (LayeredTetType type : {LayeredTetType::kT0, LayeredTetType::kT1}) {
    TetMesh mesh = test::unitCubeMesh(1);
    auto model0 = analyzeLayeredModel(mesh);
    REQUIRE(model0.isOk());
    const size_t t = firstTetOfType(mesh, *model0, type);
    std::swap(mesh.tets[4 * t], mesh.tets[4 * t + 1]);
    auto model = analyzeLayeredModel(mesh);
    REQUIRE(model.isOk());
    auto sections = planeSections(mesh, *model, {0, 1});
    REQUIRE(!sections.isOk());
    CHECK(sections.status().code() == StatusCode::kInvalidMesh);
    const std::string& msg = sections.status().message();
    INFO(msg);
    CHECK(contains(msg, type == LayeredTetType::kT0 ? "plane 1" : "plane 0"));
    CHECK(contains(msg, "of tet " + std::to_string(t) + " is clockwise"));
    CHECK(contains(msg, "inverted"));
  }
}

TEST_CASE("plane_sections: overshared and overlapping faces", "[plane_sections]") {
  SECTION("an edge of the plane used by three faces") {
    TetMesh mesh = test::unitCubeMesh(1);
    const uint32_t a = vertexAt(mesh, 0, 0, 1), b = vertexAt(mesh, 1, 1, 1);
    const uint32_t x = addVertex(mesh, 2, -1, 1), bottom = addVertex(mesh, 1.5f, -0.5f, 0);
    addPositiveTet(mesh, a, b, x, bottom);
    auto model = analyzeLayeredModel(mesh);
    REQUIRE(model.isOk());
    auto sections = planeSections(mesh, *model, {1});
    REQUIRE(!sections.isOk());
    CHECK(sections.status().code() == StatusCode::kInvalidMesh);
    const std::string& msg = sections.status().message();
    INFO(msg);
    CHECK(contains(msg, "plane 1"));
    CHECK(contains(msg, "edge (" + std::to_string(std::min(a, b)) + ", " +
                            std::to_string(std::max(a, b)) + ") is used by 3 faces"));
    CHECK(contains(msg, "tet 6"));
  }
  SECTION("two faces on the same side of an edge") {
    TetMesh mesh = test::unitCubeMesh(1);
    const uint32_t a = vertexAt(mesh, 1, 0, 1), b = vertexAt(mesh, 1, 1, 1);
    const uint32_t x = addVertex(mesh, 0.5f, 0.5f, 1), bottom = addVertex(mesh, 0.5f, 0.5f, 0);
    addPositiveTet(mesh, a, b, x, bottom);
    auto model = analyzeLayeredModel(mesh);
    REQUIRE(model.isOk());
    auto sections = planeSections(mesh, *model, {1});
    REQUIRE(!sections.isOk());
    CHECK(sections.status().code() == StatusCode::kInvalidMesh);
    const std::string& msg = sections.status().message();
    INFO(msg);
    CHECK(contains(msg, "plane 1"));
    CHECK(contains(msg, "same side"));
    CHECK(contains(msg, "overlap"));
    CHECK(contains(msg, "tet 6"));
  }
  SECTION("layers 0 and 1 split the shared square along different diagonals") {
    TetMesh lower = test::cubeCellsMesh({{0, 0, 0}});
    TetMesh upper = test::cubeCellsMesh({{0, 0, 0}});
    TetMesh mesh = lower;
    std::map<std::array<float, 3>, uint32_t> index;
    for (size_t v = 0; v < lower.vertexCount(); ++v) index[lower.position(v)] = uint32_t(v);
    std::vector<uint32_t> remap(upper.vertexCount());
    for (size_t v = 0; v < upper.vertexCount(); ++v) {
      const std::array<float, 3> p{1.0f - upper.positions[3 * v], upper.positions[3 * v + 1],
                                   upper.positions[3 * v + 2] + 1.0f};  // mirrored in x, raised
      auto it = index.find(p);
      remap[v] = it != index.end() ? it->second : addVertex(mesh, p[0], p[1], p[2]);
      index[p] = remap[v];
    }
    for (size_t t = 0; t < upper.tetCount(); ++t)  // the mirror inverts: swap two vertices
      mesh.tets.insert(mesh.tets.end(),
                       {remap[upper.tets[4 * t + 1]], remap[upper.tets[4 * t]],
                        remap[upper.tets[4 * t + 2]], remap[upper.tets[4 * t + 3]]});
    auto model = analyzeLayeredModel(mesh);
    REQUIRE(model.isOk());
    REQUIRE(model->layerCount() == 2);
    // Each side alone is a fine region; together they do not match.
    auto sections = planeSections(mesh, *model, {1});
    REQUIRE(!sections.isOk());
    CHECK(sections.status().code() == StatusCode::kInvalidMesh);
    const std::string& msg = sections.status().message();
    INFO(msg);
    CHECK(contains(msg, "plane 1 (z = 1), the faces of layers 0 and 1"));
    CHECK(contains(msg, "(layer 0)"));
    CHECK(contains(msg, "(layer 1)"));
    CHECK(contains(msg, "overlap"));
    CHECK(planeSections(mesh, *model, {0, 2}).isOk());
  }
}

TEST_CASE("plane_sections: bad plane lists and a model of another mesh", "[plane_sections]") {
  const TetMesh mesh = test::unitCubeMesh(2);
  auto model = analyzeLayeredModel(mesh);
  REQUIRE(model.isOk());
  auto out_of_range = planeSections(mesh, *model, {0, 3});
  REQUIRE(!out_of_range.isOk());
  CHECK(out_of_range.status().code() == StatusCode::kInvalidArgument);
  CHECK(contains(out_of_range.status().message(), "plane 3 (entry 1) is not a plane"));
  auto repeated = planeSections(mesh, *model, {1, 1});
  REQUIRE(!repeated.isOk());
  CHECK(repeated.status().code() == StatusCode::kInvalidArgument);
  CHECK(contains(repeated.status().message(), "strictly increasing"));
  auto decreasing = planeSection(mesh, *model, 7);
  REQUIRE(!decreasing.isOk());
  CHECK(decreasing.status().code() == StatusCode::kInvalidArgument);
  const TetMesh other = test::unitCubeMesh(1);
  auto mismatch = planeSections(other, *model, {0});
  REQUIRE(!mismatch.isOk());
  CHECK(mismatch.status().code() == StatusCode::kInvalidArgument);
  CHECK(contains(mismatch.status().message(), "does not describe this mesh"));
}

TEST_CASE("plane_sections: every plane of a 80^3 cube block (timing)",
          "[.][bench][plane_sections]") {
  const TetMesh mesh = test::unitCubeMesh(80);
  auto model = analyzeLayeredModel(mesh);
  REQUIRE(model.isOk());
  const auto start = std::chrono::steady_clock::now();
  auto sections = planeSections(mesh, *model, allPlanes(*model));
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  REQUIRE(sections.isOk());
  std::cout << "plane sections of " << mesh.tetCount() << " tets, " << sections->size()
            << " planes: " << seconds << " s\n";
  for (const PlaneSection& s : *sections) {
    const SectionRegion& r = s.plane == 0 ? s.above : s.below;
    CHECK(r.area == 6400.0);
    CHECK(r.loops.size() == 1);
  }
}
