// Tests of the contour thinning (lod/src/contour_thinning.cpp): error bound against the original
// chains, simple thinned arrangement (brute force over all segment pairs of the plane), loop
// orientation, area and nesting preserved, sharp corners, junctions and shared contours of the
// two regions, tolerance 0, determinism, the option and input errors; on voxelized discs,
// squares, L-shapes, rings, two overlapping slabs, seeded random volumes and the liver CT.
#include "tetlod/lod/contour_thinning.h"

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <iostream>
#include <map>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "random_volumes.h"
#include "liver_fixture.h"
#include "test_support.h"
#include "tetlod/io/volume_io.h"
#include "tetlod/lod/layer_grouping.h"
#include "tetlod/lod/layered_model.h"
#include "tetlod/lod/plane_sections.h"
#include "tetlod/lod/predicates.h"
#include "tetlod/lod/voxel_mesher.h"

using namespace tetlod;
using namespace tetlod::lod;

namespace {

struct P2 {
  double v[2];
};

P2 at(const TetMesh& mesh, uint32_t i) {
  return {{double(mesh.positions[3 * size_t(i)]), double(mesh.positions[3 * size_t(i) + 1])}};
}

double shoelace(const TetMesh& mesh, const std::vector<uint32_t>& loop) {
  double sum = 0;
  for (size_t i = 0; i < loop.size(); ++i) {
    const P2 a = at(mesh, loop[i]), b = at(mesh, loop[(i + 1) % loop.size()]);
    sum += a.v[0] * b.v[1] - a.v[1] * b.v[0];
  }
  return 0.5 * sum;
}

double perimeter(const TetMesh& mesh, const std::vector<uint32_t>& loop) {
  double sum = 0;
  for (size_t i = 0; i < loop.size(); ++i) {
    const P2 a = at(mesh, loop[i]), b = at(mesh, loop[(i + 1) % loop.size()]);
    sum += std::hypot(b.v[0] - a.v[0], b.v[1] - a.v[1]);
  }
  return sum;
}

double distanceToSegment(const P2& a, const P2& b, const P2& p) {
  const double dx = b.v[0] - a.v[0], dy = b.v[1] - a.v[1];
  const double len2 = dx * dx + dy * dy;
  double t = len2 > 0 ? ((p.v[0] - a.v[0]) * dx + (p.v[1] - a.v[1]) * dy) / len2 : 0;
  t = std::max(0.0, std::min(1.0, t));
  return std::hypot(p.v[0] - (a.v[0] + t * dx), p.v[1] - (a.v[1] + t * dy));
}

bool onClosedSegment(const P2& a, const P2& b, const P2& p) {
  return orient2d(a.v, b.v, p.v) == 0 && std::min(a.v[0], b.v[0]) <= p.v[0] &&
         p.v[0] <= std::max(a.v[0], b.v[0]) && std::min(a.v[1], b.v[1]) <= p.v[1] &&
         p.v[1] <= std::max(a.v[1], b.v[1]);
}

/// Even-odd point in polygon, exact for points not on the polygon (orient2d).
bool insidePolygon(const TetMesh& mesh, const std::vector<uint32_t>& loop, const P2& p) {
  bool in = false;
  for (size_t i = 0; i < loop.size(); ++i) {
    P2 a = at(mesh, loop[i]), b = at(mesh, loop[(i + 1) % loop.size()]);
    if ((a.v[1] > p.v[1]) == (b.v[1] > p.v[1])) continue;
    if (a.v[1] > b.v[1]) std::swap(a, b);
    if (orient2d(a.v, b.v, p.v) > 0) in = !in;  // p left of the upward edge: crossing at right
  }
  return in;
}

std::vector<std::vector<uint32_t>> loopsOf(const SectionRegion& r) {
  std::vector<std::vector<uint32_t>> out;
  for (const ContourLoop& l : r.loops) out.push_back(l.vertices);
  return out;
}

/// Distinct contour neighbours of every vertex over both regions' loops.
std::map<uint32_t, std::set<uint32_t>> neighbours(
    const std::vector<std::vector<std::vector<uint32_t>>>& regions) {
  std::map<uint32_t, std::set<uint32_t>> n;
  for (const auto& loops : regions)
    for (const auto& l : loops)
      for (size_t i = 0; i < l.size(); ++i) {
        n[l[i]].insert(l[(i + 1) % l.size()]);
        n[l[(i + 1) % l.size()]].insert(l[i]);
      }
  return n;
}

/// One region's thinned loops against its original loops.
void requireRegionThinned(const TetMesh& mesh, const SectionRegion& original,
                          const std::vector<ThinnedLoop>& thinned, double tolerance) {
  REQUIRE(thinned.size() == original.loops.size());
  for (size_t l = 0; l < thinned.size(); ++l) {
    INFO("loop " << l);
    const auto& orig = original.loops[l].vertices;
    const auto& thin = thinned[l].vertices;
    REQUIRE(thin.size() >= 3);
    CHECK(thinned[l].hole == original.loops[l].hole);
    CHECK(thinned[l].parent == original.loops[l].parent);
    // A subsequence in the same cyclic order, with every removed vertex within the tolerance of
    // the segment replacing it.
    std::vector<size_t> kept_at;
    size_t j = 0;
    for (size_t i = 0; i < orig.size() && j < thin.size(); ++i)
      if (orig[i] == thin[j]) {
        kept_at.push_back(i);
        ++j;
      }
    REQUIRE(j == thin.size());
    for (size_t k = 0; k < kept_at.size(); ++k) {
      const size_t from = kept_at[k], to = kept_at[(k + 1) % kept_at.size()];
      const P2 a = at(mesh, orig[from]), b = at(mesh, orig[to]);
      for (size_t i = (from + 1) % orig.size(); i != to; i = (i + 1) % orig.size())
        CHECK(distanceToSegment(a, b, at(mesh, orig[i])) <= tolerance * (1 + 1e-9) + 1e-12);
    }
    // Orientation kept, area change bounded by perimeter * tolerance.
    const double area0 = shoelace(mesh, orig), area1 = shoelace(mesh, thin);
    CHECK((area1 > 0) == (area0 > 0));
    CHECK(area1 != 0);
    CHECK(std::fabs(area1 - area0) <= perimeter(mesh, orig) * tolerance + 1e-9);
  }
  // Nesting: whether loop i lies inside loop k is unchanged (tested on a kept vertex of i that is
  // on no other loop of the region... any vertex of i not on loop k).
  for (size_t i = 0; i < thinned.size(); ++i)
    for (size_t k = 0; k < thinned.size(); ++k) {
      if (i == k) continue;
      const auto& ok = original.loops[k].vertices;
      const auto& tk = thinned[k].vertices;
      for (uint32_t v : thinned[i].vertices) {
        if (std::find(ok.begin(), ok.end(), v) != ok.end()) continue;
        const P2 p = at(mesh, v);
        INFO("loop " << i << " vertex " << v << " in loop " << k);
        CHECK(insidePolygon(mesh, ok, p) == insidePolygon(mesh, tk, p));
        break;
      }
    }
}

/// Every property of a thinned plane, brute force.
void requireThinned(const TetMesh& mesh, const PlaneSection& s, const ThinnedPlane& t,
                    const ContourThinningOptions& options) {
  INFO("plane " << s.plane);
  CHECK(t.plane == s.plane);
  requireRegionThinned(mesh, s.below, t.below, options.tolerance_mm);
  requireRegionThinned(mesh, s.above, t.above, options.tolerance_mm);

  // Shared vertices: kept in one region exactly when kept in the other.
  std::set<uint32_t> below0, above0, below1, above1;
  for (const auto& l : s.below.loops) below0.insert(l.vertices.begin(), l.vertices.end());
  for (const auto& l : s.above.loops) above0.insert(l.vertices.begin(), l.vertices.end());
  for (const auto& l : t.below) below1.insert(l.vertices.begin(), l.vertices.end());
  for (const auto& l : t.above) above1.insert(l.vertices.begin(), l.vertices.end());
  for (uint32_t v : below0)
    if (above0.count(v)) CHECK(below1.count(v) == above1.count(v));
  // Junctions and pinches kept.
  const auto n0 = neighbours({loopsOf(s.below), loopsOf(s.above)});
  std::set<uint32_t> kept = below1;
  kept.insert(above1.begin(), above1.end());
  std::map<uint32_t, int> loops_per_vertex[2];
  for (const auto& l : s.below.loops)
    for (uint32_t v : l.vertices) ++loops_per_vertex[0][v];
  for (const auto& l : s.above.loops)
    for (uint32_t v : l.vertices) ++loops_per_vertex[1][v];
  for (const auto& [v, nb] : n0) {
    if (nb.size() > 2 || loops_per_vertex[0][v] > 1 || loops_per_vertex[1][v] > 1) {
      INFO("junction or pinch " << v);
      CHECK(kept.count(v) == 1);
    }
  }
  // The thinned arrangement is simple: no two distinct segments meet except at a shared end
  // point, and those do not overlap.
  std::set<std::pair<uint32_t, uint32_t>> segs;
  for (const auto* region : {&t.below, &t.above})
    for (const ThinnedLoop& l : *region)
      for (size_t i = 0; i < l.vertices.size(); ++i) {
        uint32_t a = l.vertices[i], b = l.vertices[(i + 1) % l.vertices.size()];
        segs.insert({std::min(a, b), std::max(a, b)});
      }
  const std::vector<std::pair<uint32_t, uint32_t>> list(segs.begin(), segs.end());
  for (size_t i = 0; i < list.size(); ++i)
    for (size_t k = i + 1; k < list.size(); ++k) {
      const auto [a, b] = list[i];
      const auto [c, d] = list[k];
      const P2 pa = at(mesh, a), pb = at(mesh, b), pc = at(mesh, c), pd = at(mesh, d);
      INFO("segments " << a << "-" << b << " and " << c << "-" << d);
      if (a == c || a == d || b == c || b == d) {
        const uint32_t shared = (a == c || a == d) ? a : b;
        const uint32_t mine = shared == a ? b : a, other = shared == c ? d : c;
        const P2 ps = at(mesh, shared), pm = at(mesh, mine), po = at(mesh, other);
        CHECK_FALSE((onClosedSegment(ps, pm, po) || onClosedSegment(ps, po, pm)));
        continue;
      }
      const int o1 = orient2d(pa.v, pb.v, pc.v), o2 = orient2d(pa.v, pb.v, pd.v);
      const int o3 = orient2d(pc.v, pd.v, pa.v), o4 = orient2d(pc.v, pd.v, pb.v);
      CHECK_FALSE((o1 * o2 < 0 && o3 * o4 < 0));
      CHECK_FALSE(onClosedSegment(pa, pb, pc));
      CHECK_FALSE(onClosedSegment(pa, pb, pd));
      CHECK_FALSE(onClosedSegment(pc, pd, pa));
      CHECK_FALSE(onClosedSegment(pc, pd, pb));
    }
  // Stats.
  const ContourThinningStats& st = t.stats;
  CHECK(st.vertices_before == n0.size());
  CHECK(st.vertices_after == kept.size());
  CHECK(st.removed == st.vertices_before - st.vertices_after);
  CHECK(st.kept_junction + st.kept_pinch + st.kept_sharp + st.kept_degenerate + st.kept_error +
            st.kept_intersect ==
        st.vertices_after);
  CHECK(st.max_error_mm <= options.tolerance_mm);
  if (st.removed == 0) CHECK(st.max_error_mm == 0);
}

void requireSameThinned(const ThinnedPlane& a, const ThinnedPlane& b) {
  REQUIRE(a.below.size() == b.below.size());
  REQUIRE(a.above.size() == b.above.size());
  for (size_t i = 0; i < a.below.size(); ++i) CHECK(a.below[i].vertices == b.below[i].vertices);
  for (size_t i = 0; i < a.above.size(); ++i) CHECK(a.above[i].vertices == b.above[i].vertices);
  CHECK(a.stats.vertices_after == b.stats.vertices_after);
  CHECK(a.stats.max_error_mm == b.stats.max_error_mm);
  CHECK(a.stats.kept_intersect == b.stats.kept_intersect);
}

/// A voxel mesh of one or more z slices, each slice an (i, j) predicate, and its model.
template <typename F>
VoxelMeshResult meshSlices(int64_t nx, int64_t ny, int64_t nz, F inside) {
  VoxelMask mask = test::emptyMask({nx, ny, nz});
  for (int64_t k = 0; k < nz; ++k)
    for (int64_t j = 0; j < ny; ++j)
      for (int64_t i = 0; i < nx; ++i) mask.inside[mask.index(i, j, k)] = inside(i, j, k) ? 1 : 0;
  auto voxels = meshVoxels(mask, {});
  REQUIRE(voxels.isOk());
  return std::move(*voxels);
}

PlaneSection sectionOf(const TetMesh& mesh, size_t plane) {
  auto model = analyzeLayeredModel(mesh);
  REQUIRE(model.isOk());
  auto s = planeSection(mesh, *model, plane);
  REQUIRE(s.isOk());
  return std::move(*s);
}

ThinnedPlane thin(const PlaneSection& s, const TetMesh& mesh, const ContourThinningOptions& o) {
  auto t = thinPlaneContours(s, mesh, o);
  REQUIRE(t.isOk());
  requireThinned(mesh, s, *t, o);
  auto again = thinPlaneContours(s, mesh, o);
  REQUIRE(again.isOk());
  requireSameThinned(*t, *again);
  return std::move(*t);
}

std::vector<uint32_t> cornerVertices(const TetMesh& mesh, const std::vector<uint32_t>& loop) {
  std::vector<uint32_t> out;
  for (size_t i = 0; i < loop.size(); ++i) {
    const P2 a = at(mesh, loop[(i + loop.size() - 1) % loop.size()]), b = at(mesh, loop[i]),
             c = at(mesh, loop[(i + 1) % loop.size()]);
    if (orient2d(a.v, b.v, c.v) != 0) out.push_back(loop[i]);
  }
  return out;
}

}  // namespace

TEST_CASE("contour_thinning: a voxelized disc loses most vertices within the tolerance",
          "[contour_thinning]") {
  const double r = 12.5, c = 13.0;
  auto voxels = meshSlices(26, 26, 1, [&](int64_t i, int64_t j, int64_t) {
    return (i + 0.5 - c) * (i + 0.5 - c) + (j + 0.5 - c) * (j + 0.5 - c) <= r * r;
  });
  const PlaneSection s = sectionOf(voxels.mesh, 0);
  REQUIRE(s.above.loops.size() == 1);
  ContourThinningOptions o;
  o.tolerance_mm = 1.0;
  const ThinnedPlane t = thin(s, voxels.mesh, o);
  INFO("before " << t.stats.vertices_before << " after " << t.stats.vertices_after);
  CHECK(t.stats.vertices_after * 4 < t.stats.vertices_before);
  CHECK(t.stats.vertices_after >= 8);
  CHECK(t.stats.kept_sharp == 0);  // a staircase is not a corner at this feature scale
  CHECK(t.stats.kept_junction == 0);
  CHECK(t.stats.max_error_mm > 0);
  // Tighter tolerance keeps more.
  o.tolerance_mm = 0.3;
  const ThinnedPlane tight = thin(s, voxels.mesh, o);
  CHECK(tight.stats.vertices_after > t.stats.vertices_after);
  // The same on the top plane (below region).
  o.tolerance_mm = 1.0;
  const PlaneSection top = sectionOf(voxels.mesh, 1);
  const ThinnedPlane tt = thin(top, voxels.mesh, o);
  CHECK(tt.stats.vertices_after == t.stats.vertices_after);
}

TEST_CASE("contour_thinning: real corners of a square and an L-shape are kept",
          "[contour_thinning]") {
  SECTION("square") {
    auto voxels = meshSlices(20, 20, 1, [](int64_t, int64_t, int64_t) { return true; });
    const PlaneSection s = sectionOf(voxels.mesh, 0);
    for (double tol : {0.0, 1.0, 3.0}) {
      ContourThinningOptions o;
      o.tolerance_mm = tol;
      const ThinnedPlane t = thin(s, voxels.mesh, o);
      REQUIRE(t.above.size() == 1);
      CHECK(t.above[0].vertices.size() == 4);
      CHECK(t.above[0].vertices == cornerVertices(voxels.mesh, s.above.loops[0].vertices));
      if (tol > 0) CHECK(t.stats.kept_sharp == 4);
    }
    // A limit above 90 degrees: the corners are no longer sharp, but cutting one would cost
    // 14 mm, far above the tolerance.
    ContourThinningOptions o;
    o.tolerance_mm = 3.0;
    o.sharp_angle_deg = 100;
    const ThinnedPlane t = thin(s, voxels.mesh, o);
    CHECK(t.stats.kept_sharp == 0);
    CHECK(t.stats.kept_error == 4);
    CHECK(t.above[0].vertices.size() == 4);
  }
  SECTION("L-shape") {
    auto voxels = meshSlices(20, 20, 1, [](int64_t i, int64_t j, int64_t) {
      return i < 8 || j < 8;
    });
    const PlaneSection s = sectionOf(voxels.mesh, 0);
    ContourThinningOptions o;
    o.tolerance_mm = 2.0;
    const ThinnedPlane t = thin(s, voxels.mesh, o);
    REQUIRE(t.above.size() == 1);
    CHECK(t.above[0].vertices.size() == 6);
    CHECK(t.above[0].vertices == cornerVertices(voxels.mesh, s.above.loops[0].vertices));
    // With sharp corners not protected, a large tolerance may cut the reflex corner, but the
    // outline stays simple and within the tolerance (checked by thin()).
    o.sharp_angle_deg = 180;
    o.tolerance_mm = 5.0;
    const ThinnedPlane loose = thin(s, voxels.mesh, o);
    CHECK(loose.stats.kept_sharp == 0);
    CHECK(loose.above[0].vertices.size() >= 3);
  }
}

TEST_CASE("contour_thinning: a ring keeps its hole inside the outer loop",
          "[contour_thinning]") {
  const double c = 14.0;
  auto voxels = meshSlices(28, 28, 1, [&](int64_t i, int64_t j, int64_t) {
    const double d2 = (i + 0.5 - c) * (i + 0.5 - c) + (j + 0.5 - c) * (j + 0.5 - c);
    return d2 <= 13.0 * 13.0 && d2 >= 4.5 * 4.5;
  });
  const PlaneSection s = sectionOf(voxels.mesh, 0);
  REQUIRE(s.above.loops.size() == 2);
  REQUIRE(s.above.holeCount() == 1);
  for (double tol : {0.5, 1.0, 2.0, 4.0}) {
    ContourThinningOptions o;
    o.tolerance_mm = tol;
    const ThinnedPlane t = thin(s, voxels.mesh, o);
    for (const ThinnedLoop& l : t.above) {
      if (!l.hole) continue;
      const auto& outer = t.above[size_t(l.parent)].vertices;
      for (uint32_t v : l.vertices) CHECK(insidePolygon(voxels.mesh, outer, at(voxels.mesh, v)));
    }
    CHECK(t.stats.removed > 0);
  }
}

TEST_CASE("contour_thinning: two regions sharing part of their contour thin it identically",
          "[contour_thinning]") {
  // Slice 0: a disc-like blob; slice 1: a rectangle overlapping it, sharing its lower boundary.
  auto voxels = meshSlices(30, 30, 2, [](int64_t i, int64_t j, int64_t k) {
    if (k == 0) return j < 12 && (i - 15) * (i - 15) <= 14 * 14 - (j - 0) * (j - 0) / 2;
    return j < 20 && i >= 5 && i < 25;
  });
  const PlaneSection s = sectionOf(voxels.mesh, 1);
  REQUIRE(!s.below.loops.empty());
  REQUIRE(!s.above.loops.empty());
  const auto n0 = neighbours({loopsOf(s.below), loopsOf(s.above)});
  std::set<uint32_t> below0, above0;
  for (const auto& l : s.below.loops) below0.insert(l.vertices.begin(), l.vertices.end());
  for (const auto& l : s.above.loops) above0.insert(l.vertices.begin(), l.vertices.end());
  size_t shared = 0, junctions = 0;
  for (uint32_t v : below0)
    if (above0.count(v)) {
      ++shared;
      if (n0.at(v).size() > 2) ++junctions;
    }
  REQUIRE(shared > 10);
  REQUIRE(junctions >= 2);
  for (double tol : {0.0, 1.0, 3.0}) {
    ContourThinningOptions o;
    o.tolerance_mm = tol;
    const ThinnedPlane t = thin(s, voxels.mesh, o);  // checks shared / junction properties
    CHECK(t.stats.kept_junction >= junctions);
    CHECK(t.stats.removed > 0);
  }
}

TEST_CASE("contour_thinning: hand-built section with a junction and a pinch",
          "[contour_thinning]") {
  // Vertices on z = 0: a row of 5 along y = 0 and points above and below.
  TetMesh mesh;
  auto add = [&](double x, double y) {
    mesh.positions.insert(mesh.positions.end(), {float(x), float(y), 0.f});
    return uint32_t(mesh.vertexCount() - 1);
  };
  const uint32_t a0 = add(0, 0), a1 = add(1, 0), a2 = add(2, 0), a3 = add(3, 0), a4 = add(4, 0);
  const uint32_t t4 = add(4, 3), t0 = add(0, 3);
  const uint32_t b2 = add(2, -3), b1 = add(1, -0.05);
  PlaneSection s;
  // Below: the rectangle above the row, counter-clockwise.
  ContourLoop up;
  up.vertices = {a0, a1, a2, a3, a4, t4, t0};
  s.below.loops.push_back(up);
  // Above: a region under the row sharing a0..a2 with the rectangle, counter-clockwise (the
  // row is walked towards -x).
  ContourLoop down;
  down.vertices = {a0, b1, b2, a2, a1};
  s.above.loops.push_back(down);
  ContourThinningOptions o;
  o.tolerance_mm = 0.5;
  o.sharp_angle_deg = 180;
  auto t = thinPlaneContours(s, mesh, o);
  REQUIRE(t.isOk());
  // a1 is on both loops with the same neighbours a0, a2: removed from both.
  auto has = [](const std::vector<uint32_t>& l, uint32_t v) {
    return std::find(l.begin(), l.end(), v) != l.end();
  };
  CHECK_FALSE(has(t->below[0].vertices, a1));
  CHECK_FALSE(has(t->above[0].vertices, a1));
  // a0 and a2 are junctions (3 distinct neighbours): kept in both.
  for (uint32_t v : {a0, a2}) {
    CHECK(has(t->below[0].vertices, v));
    CHECK(has(t->above[0].vertices, v));
  }
  // a3 is collinear on the rectangle only: removed. b1 is 0.8 from the segment a0-b2: kept.
  CHECK_FALSE(has(t->below[0].vertices, a3));
  CHECK(has(t->above[0].vertices, b1));
  CHECK(t->stats.kept_junction >= 2);
  CHECK(t->stats.kept_error >= 1);
  CHECK(t->stats.max_error_mm <= 0.5);
  requireThinned(mesh, s, *t, o);
}

TEST_CASE("contour_thinning: removal is refused when it would sweep over another contour",
          "[contour_thinning]") {
  // An outer pentagon whose top vertex bulges out by 1, with a tiny hole in the bulge.
  TetMesh mesh;
  auto add = [&](double x, double y) {
    mesh.positions.insert(mesh.positions.end(), {float(x), float(y), 0.f});
    return uint32_t(mesh.vertexCount() - 1);
  };
  // Outer: (0,0) (10,0) (10,10) (5,11) (0,10), counter-clockwise.
  const uint32_t o0 = add(0, 0), o1 = add(10, 0), o2 = add(10, 10), o3 = add(5, 11),
                 o4 = add(0, 10);
  // Hole: a small clockwise triangle in the triangle (10,10) (5,11) (0,10).
  const uint32_t h0 = add(4.8, 10.3), h1 = add(5.0, 10.6), h2 = add(5.2, 10.3);
  PlaneSection s;
  ContourLoop outer;
  outer.vertices = {o0, o1, o2, o3, o4};
  ContourLoop hole;
  hole.vertices = {h0, h1, h2};
  hole.hole = true;
  hole.parent = 0;
  s.above.loops = {outer, hole};
  ContourThinningOptions o;
  o.tolerance_mm = 2.0;
  o.sharp_angle_deg = 180;
  auto t = thinPlaneContours(s, mesh, o);
  REQUIRE(t.isOk());
  CHECK(std::find(t->above[0].vertices.begin(), t->above[0].vertices.end(), o3) !=
        t->above[0].vertices.end());
  CHECK(t->stats.kept_intersect >= 1);
  requireThinned(mesh, s, *t, o);
  // Without the hole the dip goes.
  s.above.loops = {outer};
  auto t2 = thinPlaneContours(s, mesh, o);
  REQUIRE(t2.isOk());
  CHECK(t2->above[0].vertices.size() == 4);
  CHECK(t2->stats.max_error_mm == Approx(1.0));
}

TEST_CASE("contour_thinning: tolerance 0 removes exactly the collinear vertices",
          "[contour_thinning]") {
  const double r = 9.5, c = 10.0;
  auto voxels = meshSlices(20, 20, 1, [&](int64_t i, int64_t j, int64_t) {
    return (i + 0.5 - c) * (i + 0.5 - c) + (j + 0.5 - c) * (j + 0.5 - c) <= r * r;
  });
  const PlaneSection s = sectionOf(voxels.mesh, 0);
  ContourThinningOptions o;
  o.tolerance_mm = 0;
  const ThinnedPlane t = thin(s, voxels.mesh, o);
  REQUIRE(t.above.size() == 1);
  CHECK(t.above[0].vertices == cornerVertices(voxels.mesh, s.above.loops[0].vertices));
  CHECK(t.stats.max_error_mm == 0);
  CHECK(t.stats.removed > 0);
}

TEST_CASE("contour_thinning: options and inputs are checked", "[contour_thinning]") {
  TetMesh mesh;
  mesh.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  PlaneSection s;
  ContourLoop l;
  l.vertices = {0, 1, 2};
  s.above.loops.push_back(l);
  ContourThinningOptions o;
  CHECK(thinPlaneContours(s, mesh, o).isOk());
  o.tolerance_mm = -1;
  CHECK(thinPlaneContours(s, mesh, o).status().code() == StatusCode::kInvalidArgument);
  o.tolerance_mm = std::nan("");
  CHECK(thinPlaneContours(s, mesh, o).status().code() == StatusCode::kInvalidArgument);
  o = {};
  o.sharp_angle_deg = -5;
  CHECK(thinPlaneContours(s, mesh, o).status().code() == StatusCode::kInvalidArgument);
  o = {};
  s.above.loops[0].vertices = {0, 1, 7};
  auto bad = thinPlaneContours(s, mesh, o);
  CHECK(bad.status().code() == StatusCode::kInvalidArgument);
  CHECK(bad.status().message().find("vertex 7") != std::string::npos);
  s.above.loops[0].vertices = {0, 1};
  CHECK(thinPlaneContours(s, mesh, o).status().code() == StatusCode::kInvalidArgument);
  mesh.positions[0] = std::nanf("");
  s.above.loops[0].vertices = {0, 1, 2};
  CHECK(thinPlaneContours(s, mesh, o).status().code() == StatusCode::kInvalidArgument);
  // An empty section is fine.
  auto empty = thinPlaneContours(PlaneSection{}, mesh, o);
  REQUIRE(empty.isOk());
  CHECK(empty->stats.vertices_before == 0);
}

TEST_CASE("contour_thinning: random volumes keep every property", "[contour_thinning]") {
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    std::string kind;
    VoxelMask mask = test::randomVolume(seed, {0, 0, 0}, &kind);
    INFO("seed " << seed << " (" << kind << ")");
    auto voxels = meshVoxels(mask, {});
    if (!voxels.isOk()) continue;  // nothing left to mesh
    auto model = analyzeLayeredModel(voxels->mesh);
    REQUIRE(model.isOk());
    std::vector<size_t> planes(model->planes.size());
    for (size_t p = 0; p < planes.size(); ++p) planes[p] = p;
    auto sections = planeSections(voxels->mesh, *model, planes);
    REQUIRE(sections.isOk());
    size_t before = 0, after = 0;
    for (const PlaneSection& s : *sections)
      for (double tol : {0.0, 1.0, 2.5}) {
        ContourThinningOptions o;
        o.tolerance_mm = tol;
        const ThinnedPlane t = thin(s, voxels->mesh, o);
        if (tol == 1.0) {
          before += t.stats.vertices_before;
          after += t.stats.vertices_after;
        }
      }
    CHECK(after <= before);
  }
}

TEST_CASE("contour_thinning: the liver CT at 12 x 12 x 5", "[contour_thinning][data]") {
  const lod::VoxelMeshResult* voxels = test::liverVoxelMesh({12, 12, 5});
  if (!voxels) return;
  auto model = analyzeLayeredModel(voxels->mesh);
  REQUIRE(model.isOk());
  auto grouping = groupLayers(0.95, model->tets_per_layer);
  REQUIRE(grouping.isOk());
  auto kept = planeSections(voxels->mesh, *model, grouping->kept_planes);
  REQUIRE(kept.isOk());
  ContourThinningOptions o;
  o.tolerance_mm = voxels->stats.voxel_size[0];
  ContourThinningStats total;
  for (const PlaneSection& s : *kept) {
    const ThinnedPlane t = thin(s, voxels->mesh, o);
    total.vertices_before += t.stats.vertices_before;
    total.vertices_after += t.stats.vertices_after;
    total.kept_junction += t.stats.kept_junction;
    total.kept_sharp += t.stats.kept_sharp;
    total.kept_intersect += t.stats.kept_intersect;
    total.max_error_mm = std::max(total.max_error_mm, t.stats.max_error_mm);
  }
  std::cout << "liver 12x12x5 contour thinning at " << o.tolerance_mm << " mm: "
            << total.vertices_before << " -> " << total.vertices_after << " vertices ("
            << total.kept_junction << " junction, " << total.kept_sharp << " sharp, "
            << total.kept_intersect << " blocked), max error " << total.max_error_mm << " mm\n";
  CHECK(total.vertices_after * 2 < total.vertices_before);
  // A coarser feature scale calls fewer vertices sharp.
  o.feature_scale_mm = 2 * o.tolerance_mm;
  size_t sharp = 0, after = 0;
  for (const PlaneSection& s : *kept) {
    const ThinnedPlane t = thin(s, voxels->mesh, o);
    sharp += t.stats.kept_sharp;
    after += t.stats.vertices_after;
  }
  std::cout << "  with feature scale " << o.feature_scale_mm << " mm: " << after << " vertices ("
            << sharp << " sharp)\n";
  CHECK(sharp <= total.kept_sharp);
}
