// Tests for lod/src/plane_triangulation.cpp: validity (counter-clockwise triangles, manifold
// edges, Euler count, area), the Delaunay and constrained Delaunay properties by brute force with
// exact predicates, determinism on cocircular grids, domain loops with holes, and input errors.
#include "tetlod/lod/plane_triangulation.h"

#include <algorithm>
#include <array>
#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <map>
#include <random>
#include <set>
#include <vector>

#include "tetlod/lod/predicates.h"

using tetlod::StatusCode;
using tetlod::lod::incircle;
using tetlod::lod::orient2d;
using tetlod::lod::PlaneTriangulation;
using tetlod::lod::PlaneTriangulationInput;
using tetlod::lod::triangulatePlane;

namespace {

using Pt = std::array<double, 2>;
using Tri = std::array<uint32_t, 3>;

uint64_t key(uint32_t a, uint32_t b) {
  return (static_cast<uint64_t>(a) << 32) | b;
}

double shoelace(const std::vector<Pt>& pts, const std::vector<uint32_t>& loop) {
  double area = 0;
  for (size_t i = 0; i < loop.size(); ++i) {
    const Pt& a = pts[loop[i]];
    const Pt& b = pts[loop[(i + 1) % loop.size()]];
    area += a[0] * b[1] - a[1] * b[0];
  }
  return area / 2;
}

double triangleArea(const std::vector<Pt>& pts, const Tri& t) {
  const Pt &a = pts[t[0]], &b = pts[t[1]], &c = pts[t[2]];
  return ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])) / 2;
}

/// Convex hull (strict, counter-clockwise) by Andrew's monotone chain with exact orient2d.
std::vector<uint32_t> hull(const std::vector<Pt>& pts) {
  std::vector<uint32_t> idx(pts.size());
  for (uint32_t i = 0; i < idx.size(); ++i) idx[i] = i;
  std::sort(idx.begin(), idx.end(), [&](uint32_t a, uint32_t b) { return pts[a] < pts[b]; });
  std::vector<uint32_t> h;
  for (int pass = 0; pass < 2; ++pass) {
    const size_t base = h.size();
    for (uint32_t i : idx) {
      while (h.size() >= base + 2 &&
             orient2d(pts[h[h.size() - 2]].data(), pts[h.back()].data(), pts[i].data()) <= 0) {
        h.pop_back();
      }
      h.push_back(i);
    }
    h.pop_back();
    std::reverse(idx.begin(), idx.end());
  }
  return h;
}

/// Directed edge -> triangle; fails the test on a clockwise/degenerate triangle or on a directed
/// edge used twice (which also means an undirected edge in more than two triangles or two
/// triangles on the same side of an edge).
std::map<uint64_t, size_t> checkValid(const std::vector<Pt>& pts, const std::vector<Tri>& tris) {
  std::map<uint64_t, size_t> edges;
  size_t badOrientation = 0, repeated = 0;
  for (size_t t = 0; t < tris.size(); ++t) {
    const Tri& v = tris[t];
    if (orient2d(pts[v[0]].data(), pts[v[1]].data(), pts[v[2]].data()) <= 0) ++badOrientation;
    for (int i = 0; i < 3; ++i) {
      if (!edges.emplace(key(v[i], v[(i + 1) % 3]), t).second) ++repeated;
    }
  }
  CHECK(badOrientation == 0);
  CHECK(repeated == 0);
  return edges;
}

/// Number of directed edges whose reverse is absent (the boundary of the triangulated region).
size_t boundaryEdges(const std::map<uint64_t, size_t>& edges) {
  size_t count = 0;
  for (const auto& [k, t] : edges) {
    (void)t;
    if (edges.count(key(static_cast<uint32_t>(k & 0xffffffffu),
                        static_cast<uint32_t>(k >> 32))) == 0) {
      ++count;
    }
  }
  return count;
}

/// Every interior edge (both directions present) that is not a constraint is locally Delaunay:
/// the vertex across it is not strictly inside the circumcircle of the triangle. Returns the
/// number of violations.
size_t localDelaunayViolations(const std::vector<Pt>& pts, const std::vector<Tri>& tris,
                               const std::map<uint64_t, size_t>& edges,
                               const std::set<uint64_t>& constraints) {
  size_t bad = 0;
  for (const Tri& v : tris) {
    for (int i = 0; i < 3; ++i) {
      const uint32_t x = v[i], y = v[(i + 1) % 3];
      if (constraints.count(key(std::min(x, y), std::max(x, y))) > 0) continue;
      const auto it = edges.find(key(y, x));
      if (it == edges.end()) continue;
      const Tri& u = tris[it->second];
      uint32_t opposite = u[0];
      for (uint32_t w : u) {
        if (w != x && w != y) opposite = w;
      }
      if (incircle(pts[v[0]].data(), pts[v[1]].data(), pts[v[2]].data(),
                   pts[opposite].data()) > 0) {
        ++bad;
      }
    }
  }
  return bad;
}

std::vector<Pt> randomPoints(size_t n, uint32_t seed, double scale = 100.0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-scale, scale);
  std::vector<Pt> pts(n);
  for (Pt& p : pts) p = {u(rng), u(rng)};
  return pts;
}

/// A star-shaped simple polygon around (cx, cy): sorted random angles, random radii.
std::vector<Pt> starPolygon(size_t n, uint32_t seed, double cx, double cy, double rmin,
                            double rmax) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> angle(0, 2 * M_PI), radius(rmin, rmax);
  std::vector<double> angles(n);
  for (double& a : angles) a = angle(rng);
  std::sort(angles.begin(), angles.end());
  std::vector<Pt> out;
  for (double a : angles) {
    const double r = radius(rng);
    out.push_back({cx + r * std::cos(a), cy + r * std::sin(a)});
  }
  return out;
}

bool insidePolygon(const std::vector<Pt>& pts, const std::vector<uint32_t>& loop, Pt q) {
  bool in = false;
  for (size_t i = 0, j = loop.size() - 1; i < loop.size(); j = i++) {
    const Pt &a = pts[loop[i]], &b = pts[loop[j]];
    if ((a[1] > q[1]) != (b[1] > q[1]) &&
        q[0] < (b[0] - a[0]) * (q[1] - a[1]) / (b[1] - a[1]) + a[0]) {
      in = !in;
    }
  }
  return in;
}

Pt centroid(const std::vector<Pt>& pts, const Tri& t) {
  return {(pts[t[0]][0] + pts[t[1]][0] + pts[t[2]][0]) / 3,
          (pts[t[0]][1] + pts[t[1]][1] + pts[t[2]][1]) / 3};
}

}  // namespace

TEST_CASE("plane triangulation: random points give a valid Delaunay triangulation of the hull") {
  for (uint32_t seed : {1u, 2u, 3u}) {
    for (size_t n : {3u, 4u, 10u, 300u}) {
      PlaneTriangulationInput in;
      in.points = randomPoints(n, seed * 1000 + static_cast<uint32_t>(n));
      const auto result = triangulatePlane(in);
      REQUIRE(result.isOk());
      const auto& tris = result->triangles;
      const auto edges = checkValid(in.points, tris);
      const auto h = hull(in.points);
      CHECK(tris.size() == 2 * n - 2 - h.size());
      CHECK(boundaryEdges(edges) == h.size());
      double area = 0;
      for (const Tri& t : tris) area += triangleArea(in.points, t);
      const double hullArea = shoelace(in.points, h);
      CHECK(std::fabs(area - hullArea) <= 1e-9 * hullArea);
      // Brute force Delaunay: no point strictly inside any circumcircle.
      size_t violations = 0;
      for (const Tri& t : tris) {
        for (const Pt& p : in.points) {
          if (incircle(in.points[t[0]].data(), in.points[t[1]].data(), in.points[t[2]].data(),
                       p.data()) > 0) {
            ++violations;
          }
        }
      }
      CHECK(violations == 0);
    }
  }
}

TEST_CASE("plane triangulation: 20000 random points, locally Delaunay everywhere, fast") {
  PlaneTriangulationInput in;
  in.points = randomPoints(20000, 77);
  const auto start = std::chrono::steady_clock::now();
  const auto result = triangulatePlane(in);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  REQUIRE(result.isOk());
  const auto edges = checkValid(in.points, result->triangles);
  CHECK(result->triangles.size() == 2 * in.points.size() - 2 - hull(in.points).size());
  CHECK(localDelaunayViolations(in.points, result->triangles, edges, {}) == 0);
  CHECK(seconds < 20.0);  // generous: sanitizer builds are slow
}

TEST_CASE("plane triangulation: random polygon constraints are edges, the rest is locally "
          "Delaunay") {
  for (uint32_t seed : {11u, 12u, 13u, 14u}) {
    PlaneTriangulationInput in;
    const auto poly = starPolygon(60, seed, 0, 0, 20, 90);
    in.points = poly;
    const auto extra = randomPoints(200, seed + 100);
    in.points.insert(in.points.end(), extra.begin(), extra.end());
    std::set<uint64_t> constraints;
    for (uint32_t i = 0; i < poly.size(); ++i) {
      const uint32_t j = (i + 1) % static_cast<uint32_t>(poly.size());
      in.segments.push_back({i, j});
      constraints.insert(key(std::min(i, j), std::max(i, j)));
    }
    const auto result = triangulatePlane(in);
    REQUIRE(result.isOk());
    const auto& tris = result->triangles;
    const auto edges = checkValid(in.points, tris);
    CHECK(tris.size() == 2 * in.points.size() - 2 - hull(in.points).size());
    size_t missing = 0;
    for (const auto& s : in.segments) {
      if (edges.count(key(s[0], s[1])) == 0 && edges.count(key(s[1], s[0])) == 0) ++missing;
    }
    CHECK(missing == 0);
    CHECK(result->constraints_inserted > 0);  // some polygon edges were not Delaunay edges
    CHECK(localDelaunayViolations(in.points, tris, edges, constraints) == 0);
    // Without the constraints the Delaunay triangulation is different (the test has teeth).
    PlaneTriangulationInput free = in;
    free.segments.clear();
    const auto plain = triangulatePlane(free);
    REQUIRE(plain.isOk());
    CHECK(plain->triangles != tris);
  }
}

TEST_CASE("plane triangulation: a square grid (cocircular everywhere) is valid and deterministic") {
  const int m = 12;
  PlaneTriangulationInput in;
  for (int y = 0; y < m; ++y) {
    for (int x = 0; x < m; ++x) in.points.push_back({0.5 * x, 0.5 * y});
  }
  const auto first = triangulatePlane(in);
  REQUIRE(first.isOk());
  checkValid(in.points, first->triangles);
  CHECK(first->triangles.size() == static_cast<size_t>(2 * (m - 1) * (m - 1)));
  const auto second = triangulatePlane(in);
  REQUIRE(second.isOk());
  CHECK(second->triangles == first->triangles);
  // A shuffled input order gives the same triangles (insertion order is lexicographic).
  std::vector<uint32_t> perm(in.points.size());
  for (uint32_t i = 0; i < perm.size(); ++i) perm[i] = i;
  std::shuffle(perm.begin(), perm.end(), std::mt19937(5));
  PlaneTriangulationInput shuffled;
  for (uint32_t i : perm) shuffled.points.push_back(in.points[i]);
  const auto third = triangulatePlane(shuffled);
  REQUIRE(third.isOk());
  std::set<std::array<uint32_t, 3>> a, b;
  for (const Tri& t : first->triangles) {
    std::array<uint32_t, 3> s = t;
    std::sort(s.begin(), s.end());
    a.insert(s);
  }
  for (const Tri& t : third->triangles) {
    std::array<uint32_t, 3> s{perm[t[0]], perm[t[1]], perm[t[2]]};
    std::sort(s.begin(), s.end());
    b.insert(s);
  }
  CHECK(a == b);
  // Every triangle is half a grid cell (area 0.125), none a sliver across cells.
  for (const Tri& t : first->triangles) CHECK(triangleArea(in.points, t) == 0.125);
}

TEST_CASE("plane triangulation: a grid with a constrained staircase keeps every constraint") {
  const int m = 8;
  PlaneTriangulationInput in;
  for (int y = 0; y < m; ++y) {
    for (int x = 0; x < m; ++x) in.points.push_back({double(x), double(y)});
  }
  auto id = [&](int x, int y) { return static_cast<uint32_t>(y * m + x); };
  // Anti-diagonals (1,0)-(0,1) style, across the grain of the Delaunay ties, and a long one.
  in.segments = {{id(1, 0), id(0, 1)}, {id(3, 2), id(2, 3)}, {id(6, 1), id(5, 2)},
                 {id(0, 7), id(1, 6)}, {id(4, 0), id(5, 3)}};
  const auto result = triangulatePlane(in);
  REQUIRE(result.isOk());
  const auto edges = checkValid(in.points, result->triangles);
  CHECK(result->triangles.size() == static_cast<size_t>(2 * (m - 1) * (m - 1)));
  std::set<uint64_t> constraints;
  for (const auto& s : in.segments) {
    CHECK((edges.count(key(s[0], s[1])) + edges.count(key(s[1], s[0]))) == 2);
    constraints.insert(key(std::min(s[0], s[1]), std::max(s[0], s[1])));
  }
  CHECK(localDelaunayViolations(in.points, result->triangles, edges, constraints) == 0);
}

TEST_CASE("plane triangulation: a polygon with a hole keeps exactly the triangles inside") {
  for (uint32_t seed : {21u, 22u, 23u}) {
    PlaneTriangulationInput in;
    const auto outer = starPolygon(40, seed, 0, 0, 60, 100);
    const auto hole = starPolygon(15, seed + 50, 5, -3, 15, 35);
    std::vector<uint32_t> outerLoop, holeLoop;
    for (const Pt& p : outer) {
      outerLoop.push_back(static_cast<uint32_t>(in.points.size()));
      in.points.push_back(p);
    }
    for (const Pt& p : hole) {
      holeLoop.push_back(static_cast<uint32_t>(in.points.size()));
      in.points.push_back(p);
    }
    std::reverse(holeLoop.begin(), holeLoop.end());  // holes clockwise
    // Points inside the ring, inside the hole and outside everything.
    size_t ringPoints = 0;
    for (const Pt& p : randomPoints(300, seed + 7, 120)) {
      in.points.push_back(p);
    }
    in.loops = {outerLoop, holeLoop};
    const auto result = triangulatePlane(in);
    REQUIRE(result.isOk());
    const auto& tris = result->triangles;
    checkValid(in.points, tris);
    double area = 0;
    for (const Tri& t : tris) {
      area += triangleArea(in.points, t);
      const Pt c = centroid(in.points, t);
      CHECK(insidePolygon(in.points, outerLoop, c));
      CHECK_FALSE(insidePolygon(in.points, holeLoop, c));
    }
    const double expected = shoelace(in.points, outerLoop) + shoelace(in.points, holeLoop);
    CHECK(std::fabs(area - expected) <= 1e-9 * std::fabs(shoelace(in.points, outerLoop)));
    // Euler: a ring (one hole) with I interior points and B boundary vertices has
    // 2 I + B triangles.
    for (size_t i = outer.size() + hole.size(); i < in.points.size(); ++i) {
      if (insidePolygon(in.points, outerLoop, in.points[i]) &&
          !insidePolygon(in.points, holeLoop, in.points[i])) {
        ++ringPoints;
      }
    }
    CHECK(tris.size() == 2 * ringPoints + outer.size() + hole.size());
  }
}

TEST_CASE("plane triangulation: nested loops (island in a hole) and a non-loop segment inside") {
  PlaneTriangulationInput in;
  in.points = {{0, 0}, {10, 0}, {10, 10}, {0, 10},  // outer, counter-clockwise
               {2, 2}, {2, 8},  {8, 8},   {8, 2},   // hole, clockwise
               {4, 4}, {6, 4},  {6, 6},   {4, 6},   // island, counter-clockwise
               {1, 1}, {9, 9}, {0.5, 5}, {1.5, 5}};
  in.loops = {{0, 1, 2, 3}, {4, 5, 6, 7}, {8, 9, 10, 11}};
  in.segments = {{14, 15}};  // a constraint inside the ring does not split the domain
  const auto result = triangulatePlane(in);
  REQUIRE(result.isOk());
  checkValid(in.points, result->triangles);
  double area = 0;
  for (const Tri& t : result->triangles) area += triangleArea(in.points, t);
  CHECK(area == Approx(100 - 36 + 4).epsilon(1e-12));
}

TEST_CASE("plane triangulation: invalid inputs are reported with what is wrong") {
  PlaneTriangulationInput base;
  base.points = {{0, 0}, {4, 0}, {4, 4}, {0, 4}, {2.5, 1}, {1, 2.5}};
  SECTION("crossing constraints name both segments") {
    PlaneTriangulationInput in = base;
    in.segments = {{0, 2}, {1, 3}};
    const auto r = triangulatePlane(in);
    REQUIRE_FALSE(r.isOk());
    CHECK(r.status().code() == StatusCode::kInvalidArgument);
    CHECK(r.status().message().find("segment 1") != std::string::npos);
    CHECK(r.status().message().find("segment 0") != std::string::npos);
    INFO(r.status().message());
  }
  SECTION("a constraint through another input point names the point") {
    PlaneTriangulationInput in = base;
    in.points.push_back({2, 2});
    in.segments = {{0, 2}};  // passes through point 6 = (2, 2)
    const auto r = triangulatePlane(in);
    REQUIRE_FALSE(r.isOk());
    CHECK(r.status().code() == StatusCode::kInvalidArgument);
    CHECK(r.status().message().find("point 6") != std::string::npos);
    CHECK(r.status().message().find("segment 0") != std::string::npos);
  }
  SECTION("overlapping collinear constraints") {
    PlaneTriangulationInput in;
    in.points = {{0, 0}, {1, 0}, {2, 0}, {3, 0}, {0, 1}};
    in.segments = {{0, 2}, {1, 3}};
    const auto r = triangulatePlane(in);
    REQUIRE_FALSE(r.isOk());
    CHECK(r.status().code() == StatusCode::kInvalidArgument);
  }
  SECTION("segments sharing an endpoint, collinear and touching, are fine") {
    PlaneTriangulationInput in;
    in.points = {{0, 0}, {1, 0}, {2, 0}, {3, 0}, {0, 1}, {3, 2}};
    in.segments = {{0, 1}, {1, 2}, {2, 3}, {0, 5}, {5, 0}, {4, 5}};
    const auto r = triangulatePlane(in);
    REQUIRE(r.isOk());
  }
  SECTION("duplicate points") {
    PlaneTriangulationInput in = base;
    in.points.push_back({4, 0});
    const auto r = triangulatePlane(in);
    REQUIRE_FALSE(r.isOk());
    CHECK(r.status().code() == StatusCode::kInvalidArgument);
    CHECK(r.status().message().find("points 1 and 6") != std::string::npos);
  }
  SECTION("collinear or too few points") {
    PlaneTriangulationInput in;
    in.points = {{0, 0}, {1, 1}, {2, 2}, {3, 3}};
    auto r = triangulatePlane(in);
    REQUIRE_FALSE(r.isOk());
    CHECK(r.status().code() == StatusCode::kInvalidArgument);
    in.points = {{0, 0}, {1, 1}};
    r = triangulatePlane(in);
    REQUIRE_FALSE(r.isOk());
    CHECK(r.status().code() == StatusCode::kInvalidArgument);
  }
  SECTION("NaN and infinity") {
    PlaneTriangulationInput in = base;
    in.points[3][1] = std::nan("");
    CHECK(triangulatePlane(in).status().code() == StatusCode::kNonFinite);
    in.points[3][1] = INFINITY;
    CHECK(triangulatePlane(in).status().code() == StatusCode::kNonFinite);
  }
  SECTION("indices out of range and degenerate segments or loops") {
    PlaneTriangulationInput in = base;
    in.segments = {{0, 6}};
    CHECK(triangulatePlane(in).status().code() == StatusCode::kOutOfRange);
    in.segments = {{2, 2}};
    CHECK(triangulatePlane(in).status().code() == StatusCode::kInvalidArgument);
    in.segments.clear();
    in.loops = {{0, 1}};
    CHECK(triangulatePlane(in).status().code() == StatusCode::kInvalidArgument);
    in.loops = {{0, 1, 9}};
    CHECK(triangulatePlane(in).status().code() == StatusCode::kOutOfRange);
  }
  SECTION("a hole given counter-clockwise contradicts the outer loop") {
    PlaneTriangulationInput in;
    in.points = {{0, 0}, {10, 0}, {10, 10}, {0, 10}, {2, 2}, {8, 2}, {8, 8}, {2, 8}};
    in.loops = {{0, 1, 2, 3}, {4, 5, 6, 7}};
    const auto r = triangulatePlane(in);
    REQUIRE_FALSE(r.isOk());
    CHECK(r.status().code() == StatusCode::kInvalidArgument);
    CHECK(r.status().message().find("disagree") != std::string::npos);
  }
}

TEST_CASE("plane triangulation: collinear start points and vertical columns") {
  // Many points on one vertical line first in lexicographic order, then a fan.
  PlaneTriangulationInput in;
  for (int i = 0; i < 20; ++i) in.points.push_back({0, double(i)});
  for (int i = 0; i < 20; ++i) in.points.push_back({1, double(i) + 0.5});
  in.points.push_back({5, -3});
  const auto result = triangulatePlane(in);
  REQUIRE(result.isOk());
  const auto edges = checkValid(in.points, result->triangles);
  CHECK(localDelaunayViolations(in.points, result->triangles, edges, {}) == 0);
  double area = 0;
  for (const Tri& t : result->triangles) area += triangleArea(in.points, t);
  const auto h = hull(in.points);
  CHECK(area == Approx(shoelace(in.points, h)).epsilon(1e-12));
  // All points lie on the boundary or inside: hull vertices with collinear ones count in Euler.
  CHECK(result->triangles.size() == 2 * in.points.size() - 2 - boundaryEdges(edges));
}
