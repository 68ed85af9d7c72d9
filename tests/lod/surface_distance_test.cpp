// Tests for lod/src/surface_distance.cpp: sampled Hausdorff and mean distances between surfaces.
#include "tetlod/lod/surface_distance.h"

#include <algorithm>
#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <limits>
#include <random>

#include "liver_fixture.h"
#include "mesh_asserts.h"
#include "tetlod/lod/mesh_check.h"

using tetlod::lod::boundaryDistance;
using tetlod::lod::boundarySurface;
using tetlod::lod::SurfaceClosestPoint;
using tetlod::lod::SurfaceDistance;
using tetlod::lod::SurfaceDistanceOptions;
using tetlod::lod::surfaceDistance;
using tetlod::lod::surfaceSamplePoints;
using tetlod::lod::TetMesh;
using tetlod::lod::TriangleMesh;

namespace {

/// Brute-force distance from p to triangle (a, b, c): the plane projection when it falls inside,
/// else the nearest of the three segments (independent of the library's Voronoi-region walk).
double bruteTriangleDistance(const double p[3], const double a[3], const double b[3],
                             const double c[3]) {
  auto sub = [](const double* u, const double* v, double* out) {
    for (int k = 0; k < 3; ++k) out[k] = u[k] - v[k];
  };
  auto dot = [](const double* u, const double* v) { return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]; };
  auto cross = [](const double* u, const double* v, double* out) {
    out[0] = u[1] * v[2] - u[2] * v[1];
    out[1] = u[2] * v[0] - u[0] * v[2];
    out[2] = u[0] * v[1] - u[1] * v[0];
  };
  auto segment = [&](const double* s0, const double* s1) {
    double d[3], w[3];
    sub(s1, s0, d);
    sub(p, s0, w);
    const double len2 = dot(d, d);
    const double t = len2 > 0 ? std::clamp(dot(w, d) / len2, 0.0, 1.0) : 0.0;
    double q[3];
    for (int k = 0; k < 3; ++k) q[k] = s0[k] + t * d[k] - p[k];
    return std::sqrt(dot(q, q));
  };
  double best = std::min({segment(a, b), segment(b, c), segment(c, a)});
  double ab[3], ac[3], n[3], ap[3];
  sub(b, a, ab);
  sub(c, a, ac);
  cross(ab, ac, n);
  const double n2 = dot(n, n);
  if (n2 > 1e-24) {
    sub(p, a, ap);
    const double h = dot(ap, n) / n2;
    double q[3];
    for (int k = 0; k < 3; ++k) q[k] = p[k] - h * n[k];
    const double* v[3] = {a, b, c};
    bool inside = true;
    for (int k = 0; k < 3; ++k) {
      double e[3], qv[3], x[3];
      sub(v[(k + 1) % 3], v[k], e);
      sub(q, v[k], qv);
      cross(e, qv, x);
      inside = inside && dot(x, n) >= 0;
    }
    if (inside) best = std::min(best, std::abs(h) * std::sqrt(n2));
  }
  return best;
}

double bruteDistance(const double p[3], const TriangleMesh& m) {
  double best = std::numeric_limits<double>::infinity();
  for (size_t t = 0; t < m.triangleCount(); ++t) {
    double v[3][3];
    for (int k = 0; k < 3; ++k)
      for (int c = 0; c < 3; ++c) v[k][c] = m.positions[3 * size_t(m.triangles[3 * t + k]) + c];
    best = std::min(best, bruteTriangleDistance(p, v[0], v[1], v[2]));
  }
  return best;
}

/// A seeded random triangle soup in [0, 1]^3: independent vertices, a few shared, some tiny,
/// some large, one degenerate (repeated vertex) and one flat (collinear) triangle.
TriangleMesh randomSoup(uint32_t seed, size_t triangles) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f), small(-0.05f, 0.05f);
  TriangleMesh m;
  for (size_t t = 0; t < triangles; ++t) {
    const float cx = unit(rng), cy = unit(rng), cz = unit(rng);
    const bool tiny = t % 4 == 0;
    const uint32_t base = uint32_t(m.vertexCount());
    for (int k = 0; k < 3; ++k) {
      if (tiny) {
        m.positions.insert(m.positions.end(), {cx + small(rng), cy + small(rng), cz + small(rng)});
      } else {
        m.positions.insert(m.positions.end(), {unit(rng), unit(rng), unit(rng)});
      }
    }
    if (t % 5 == 3 && base >= 3) {
      m.triangles.insert(m.triangles.end(), {base - 3, base, base + 1});  // shares a vertex
    } else {
      m.triangles.insert(m.triangles.end(), {base, base + 1, base + 2});
    }
  }
  const uint32_t nv = uint32_t(m.vertexCount());
  m.triangles.insert(m.triangles.end(), {0, 0, 1});  // repeated vertex
  m.positions.insert(m.positions.end(), {0.2f, 0.2f, 0.2f, 0.4f, 0.4f, 0.4f, 0.8f, 0.8f, 0.8f});
  m.triangles.insert(m.triangles.end(), {nv, nv + 1, nv + 2});  // collinear
  return m;
}

uint32_t vertexAt(const TetMesh& mesh, float x, float y, float z) {
  for (size_t v = 0; v < mesh.vertexCount(); ++v)
    if (mesh.positions[3 * v] == x && mesh.positions[3 * v + 1] == y &&
        mesh.positions[3 * v + 2] == z)
      return uint32_t(v);
  FAIL("no vertex at the given position");
  return 0;
}

/// Mean distance from the surface of [-e, side + e]^3 to the surface of [0, side]^3 (midpoint
/// rule): per face, sqrt(e^2 + dy^2 + dz^2) with dy, dz the distances of the point to [0, side].
double scaledCubeMeanBToA(double side, double e) {
  const int n = 2000;
  const double step = (side + 2 * e) / n;
  double sum = 0;
  for (int i = 0; i < n; ++i) {
    const double y = -e + (i + 0.5) * step;
    const double dy = std::max({0.0, -y, y - side});
    for (int j = 0; j < n; ++j) {
      const double z = -e + (j + 0.5) * step;
      const double dz = std::max({0.0, -z, z - side});
      sum += std::sqrt(e * e + dy * dy + dz * dz);
    }
  }
  return sum / (double(n) * n);
}

}  // namespace

TEST_CASE("surface_distance: boundarySurface keeps only the used vertices, outward") {
  const TetMesh cube = tetlod::test::unitCubeMesh(2);
  const TriangleMesh s = boundarySurface(cube);
  CHECK(s.triangleCount() == 48);
  CHECK(s.vertexCount() == 26);  // the centre (1, 1, 1) is not on the boundary
  for (uint32_t v : s.triangles) CHECK(v < s.vertexCount());
  for (size_t v = 0; v < s.vertexCount(); ++v)
    CHECK_FALSE((s.positions[3 * v] == 1 && s.positions[3 * v + 1] == 1 &&
                 s.positions[3 * v + 2] == 1));
  // Outward: the divergence-theorem volume is +8.
  double volume = 0;
  for (size_t t = 0; t < s.triangleCount(); ++t) {
    const float* a = &s.positions[3 * size_t(s.triangles[3 * t])];
    const float* b = &s.positions[3 * size_t(s.triangles[3 * t + 1])];
    const float* c = &s.positions[3 * size_t(s.triangles[3 * t + 2])];
    volume += (double(a[0]) * (double(b[1]) * c[2] - double(b[2]) * c[1]) -
               double(a[1]) * (double(b[0]) * c[2] - double(b[2]) * c[0]) +
               double(a[2]) * (double(b[0]) * c[1] - double(b[1]) * c[0])) /
              6;
  }
  CHECK(volume == Approx(8.0));
  CHECK(boundarySurface(TetMesh{}).triangleCount() == 0);
}

TEST_CASE("surface_distance: identical surfaces are at distance zero") {
  const TetMesh cube = tetlod::test::unitCubeMesh(3);
  SurfaceDistanceOptions options;
  options.sample_spacing = 0.05;
  const SurfaceDistance d = boundaryDistance(cube, cube, options);
  CHECK(d.hausdorff <= 1e-12);
  CHECK(d.a_to_b <= 1e-12);
  CHECK(d.b_to_a <= 1e-12);
  CHECK(d.mean_a_to_b <= 1e-12);
  CHECK(d.mean_b_to_a <= 1e-12);
  CHECK(d.diagonal == Approx(3 * std::sqrt(3.0)));
  CHECK(d.spacing == 0.05);
  CHECK(d.samples_a == d.samples_b);
  CHECK(d.samples_a > 100 * 108);  // 108 triangles with ~ (1 / 0.05)^2 / 2 samples each
}

TEST_CASE("surface_distance: a cube against the cube scaled by 1.1 about its centre") {
  // The cube [0, 10]^3 (so that the scaled cube [-0.5, 10.5]^3 is exact in float).
  TriangleMesh a = boundarySurface(tetlod::test::unitCubeMesh(1));
  for (float& x : a.positions) x *= 10;
  TriangleMesh b = a;
  for (float& x : b.positions) x = x == 0 ? -0.5f : 10.5f;
  SurfaceDistanceOptions options;
  options.sample_spacing = 0.2;
  const SurfaceDistance d = surfaceDistance(a, b, options);
  // Every point of A is exactly 0.5 from B (the parallel face); B's corners are 0.5 sqrt(3)
  // from A's, the farthest points of B.
  CHECK(d.a_to_b == Approx(0.5).epsilon(1e-12));
  CHECK(d.mean_a_to_b == Approx(0.5).epsilon(1e-12));
  CHECK(d.b_to_a == Approx(0.5 * std::sqrt(3.0)).epsilon(1e-12));
  CHECK(d.hausdorff == d.b_to_a);
  const double mean = scaledCubeMeanBToA(10, 0.5);
  INFO("exact mean " << mean);
  CHECK(d.mean_b_to_a == Approx(mean).epsilon(1e-3));  // O(spacing^2): 8e-4 at 0.2
  CHECK(d.mean_b_to_a > d.mean_a_to_b);
  CHECK(d.diagonal == Approx(10 * std::sqrt(3.0)));

  // Swapped arguments swap the sides.
  const SurfaceDistance r = surfaceDistance(b, a, options);
  CHECK(r.a_to_b == d.b_to_a);
  CHECK(r.b_to_a == d.a_to_b);
  CHECK(r.diagonal == Approx(11 * std::sqrt(3.0)));
}

TEST_CASE("surface_distance: a cube with one corner pulled out") {
  const TetMesh cube = tetlod::test::unitCubeMesh(1);
  TetMesh pulled = cube;
  const uint32_t corner = vertexAt(pulled, 1, 1, 1);
  const float delta = 0.25f;
  for (int k = 0; k < 3; ++k) pulled.positions[3 * corner + k] = 1 + delta;
  tetlod::test::requireValidTetMesh(pulled);
  SurfaceDistanceOptions options;
  options.sample_spacing = 0.02;
  const SurfaceDistance d = boundaryDistance(cube, pulled, options);
  // The pulled surface lies outside the cube, where the distance to the cube is convex: its
  // maximum on each triangle is at a vertex, the moved corner at delta sqrt(3).
  const double exact = double(delta) * std::sqrt(3.0);
  CHECK(d.b_to_a == Approx(exact).epsilon(1e-12));
  CHECK(d.hausdorff == Approx(exact).epsilon(1e-12));
  // ... and that is where the report says the farthest point of the pulled surface lies.
  for (int k = 0; k < 3; ++k) CHECK(d.b_to_a_at[size_t(k)] == Approx(1 + delta).margin(1e-9));
  // The cube's own corner is closer to the bulge than the bulge's tip is to the cube.
  CHECK(d.a_to_b > 0.05);
  CHECK(d.a_to_b < d.b_to_a - 0.1);
  CHECK(d.mean_a_to_b > 0);
  CHECK(d.mean_b_to_a > 0);
  // The one-sided value agrees with brute force over the same samples.
  const TriangleMesh sa = boundarySurface(cube), sb = boundarySurface(pulled);
  const std::vector<double> samples = surfaceSamplePoints(sa, d.spacing);
  double brute = 0;
  for (size_t i = 0; i < samples.size(); i += 3)
    brute = std::max(brute, bruteDistance(&samples[i], sb));
  CHECK(d.a_to_b == Approx(brute).margin(1e-12));
  CHECK(d.samples_a == samples.size() / 3);
  // The farthest sample of the cube is one of the samples and is at that distance.
  const double at[3] = {d.a_to_b_at[0], d.a_to_b_at[1], d.a_to_b_at[2]};
  CHECK(bruteDistance(at, sb) == Approx(d.a_to_b).margin(1e-12));
}

TEST_CASE("surface_distance: the liver against itself translated by 0.5 mm") {
  const auto* liver = tetlod::test::liverVoxelMesh({12, 12, 5});
  if (liver == nullptr) return;
  const TriangleMesh a = boundarySurface(liver->mesh);
  TriangleMesh b = a;
  for (size_t v = 0; v < b.vertexCount(); ++v) b.positions[3 * v] += 0.5f;
  SurfaceDistanceOptions options;
  options.max_samples = 100000;
  const SurfaceDistance d = surfaceDistance(a, b, options);
  INFO("samples " << d.samples_a << " spacing " << d.spacing);
  // Each point p of A has p + (0.5, 0, 0) on B, so no distance exceeds 0.5 (up to float
  // rounding of the translated coordinates); the middle of an x-facing voxel face attains it.
  CHECK(d.hausdorff == Approx(0.5).margin(1e-4));
  CHECK(d.a_to_b == Approx(0.5).margin(1e-4));
  CHECK(d.b_to_a == Approx(0.5).margin(1e-4));
  CHECK(d.mean_a_to_b > 0.0);
  CHECK(d.mean_a_to_b < 0.5);
  CHECK(d.samples_a <= options.max_samples);
  CHECK(d.samples_a > options.max_samples / 2);
  const auto& bbox_report = tetlod::lod::checkTetMesh(liver->mesh, {});
  const double dx = bbox_report.bbox_max[0] - bbox_report.bbox_min[0],
               dy = bbox_report.bbox_max[1] - bbox_report.bbox_min[1],
               dz = bbox_report.bbox_max[2] - bbox_report.bbox_min[2];
  CHECK(d.diagonal == Approx(std::sqrt(dx * dx + dy * dy + dz * dz)));
}

TEST_CASE("surface_distance: grid search agrees with brute force on random triangle soups") {
  for (uint32_t seed = 1; seed <= 6; ++seed) {
    INFO("seed " << seed);
    const TriangleMesh a = randomSoup(seed, 12 + seed);
    const TriangleMesh b = randomSoup(100 + seed, 30 + 3 * seed);
    SurfaceDistanceOptions options;
    options.sample_spacing = 0.06;
    const SurfaceDistance d = surfaceDistance(a, b, options);
    REQUIRE(d.spacing == 0.06);

    for (int side = 0; side < 2; ++side) {
      const TriangleMesh& from = side == 0 ? a : b;
      const TriangleMesh& to = side == 0 ? b : a;
      const std::vector<double> samples = surfaceSamplePoints(from, d.spacing);
      SurfaceClosestPoint grid(to);
      double brute_max = 0;
      size_t mismatches = 0;
      for (size_t i = 0; i < samples.size(); i += 3) {
        const double brute = bruteDistance(&samples[i], to);
        double closest[3];
        uint32_t triangle = 0;
        const double found = grid.distance(&samples[i], closest, &triangle);
        if (std::abs(found - brute) > 1e-12) {
          ++mismatches;
          WARN("dist " << found << " brute " << brute << " tri " << triangle);
        }
        // The reported point is on the reported triangle at the reported distance.
        double v[3][3];
        for (int k = 0; k < 3; ++k)
          for (int c = 0; c < 3; ++c)
            v[k][c] = to.positions[3 * size_t(to.triangles[3 * triangle + k]) + c];
        if (bruteTriangleDistance(closest, v[0], v[1], v[2]) > 1e-12) {
          ++mismatches;
          WARN("on-tri " << bruteTriangleDistance(closest, v[0], v[1], v[2]) << " tri " << triangle);
        }
        const double dx = closest[0] - samples[i], dy = closest[1] - samples[i + 1],
                     dz = closest[2] - samples[i + 2];
        if (std::abs(std::sqrt(dx * dx + dy * dy + dz * dz) - found) > 1e-12) ++mismatches;
        brute_max = std::max(brute_max, brute);
      }
      CHECK(mismatches == 0);
      CHECK((side == 0 ? d.a_to_b : d.b_to_a) == Approx(brute_max).margin(1e-12));
      CHECK((side == 0 ? d.samples_a : d.samples_b) == samples.size() / 3);
    }

    // Query points far outside the surface's grid.
    SurfaceClosestPoint grid(b);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> wide(-3.0, 4.0);
    for (int i = 0; i < 200; ++i) {
      const double p[3] = {wide(rng), wide(rng), wide(rng)};
      const double d_grid = grid.distance(p);
      CHECK(d_grid == Approx(bruteDistance(p, b)).margin(1e-12));
      // The last answer, tried first, does not change the distance: bit for bit that of a
      // fresh object.
      SurfaceClosestPoint fresh(b);
      CHECK(fresh.distance(p) == d_grid);
    }
  }
}

TEST_CASE("surface_distance: samples respect the spacing and the sample budget") {
  TriangleMesh tri;
  tri.positions = {0, 0, 0, 1, 0, 0, 0, 2, 0};
  tri.triangles = {0, 1, 2};
  // Longest edge sqrt(5): n = ceil(sqrt(5) / 0.1) = 23 steps; edges 10, 20 and 23 parts.
  const std::vector<double> samples = surfaceSamplePoints(tri, 0.1);
  CHECK(samples.size() / 3 == 3 + 9 + 19 + 22 + 22 * 21 / 2);  // vertices, edges, interior
  // Every point of a fine grid on the triangle is within the spacing of a sample.
  double worst = 0;
  for (int i = 0; i <= 100; ++i) {
    for (int j = 0; i + j <= 100; ++j) {
      const double p[3] = {i / 100.0, 2 * j / 100.0, 0};
      double best = 1e9;
      for (size_t s = 0; s < samples.size(); s += 3) {
        const double dx = samples[s] - p[0], dy = samples[s + 1] - p[1];
        best = std::min(best, std::sqrt(dx * dx + dy * dy));
      }
      worst = std::max(worst, best);
    }
  }
  CHECK(worst <= 0.1);
  // Only the vertices at a non-positive spacing.
  CHECK(surfaceSamplePoints(tri, 0).size() == 9);
  // The visitor hands out the same samples in the same order.
  for (const TriangleMesh& m : {tri, boundarySurface(tetlod::test::unitCubeMesh(2))}) {
    std::vector<double> visited;
    visitSurfaceSamples(m, 0.1, [&](const double* p) { visited.insert(visited.end(), p, p + 3); });
    CHECK(visited == surfaceSamplePoints(m, 0.1));
  }

  // The budget: the spacing grows until both sides fit.
  const TriangleMesh cube = boundarySurface(tetlod::test::unitCubeMesh(1));
  SurfaceDistanceOptions options;
  options.sample_spacing = 1e-4;
  options.max_samples = 5000;
  const SurfaceDistance d = surfaceDistance(cube, cube, options);
  CHECK(d.samples_a <= 5000);
  CHECK(d.samples_a > 2500);
  CHECK(d.spacing > 1e-4);
  // A budget below the vertex count keeps the vertices.
  options.max_samples = 3;
  const SurfaceDistance v = surfaceDistance(cube, cube, options);
  CHECK(v.samples_a == 8);
  // Default spacing: 0.1 % of the larger diagonal (two small triangles 10 mm apart, and the
  // same scaled by 2).
  TriangleMesh pair;
  pair.positions = {0, 0, 0, 0.01f, 0, 0, 0, 0.01f, 0, 10, 0, 0, 10.01f, 0, 0, 10, 0.01f, 0};
  pair.triangles = {0, 1, 2, 3, 4, 5};
  TriangleMesh big = pair;
  for (float& x : big.positions) x *= 2;
  const SurfaceDistance defaults = surfaceDistance(pair, big);
  CHECK(defaults.spacing == Approx(1e-3 * std::hypot(20.02, 0.02)));
  CHECK(defaults.diagonal == Approx(std::hypot(10.01, 0.01)));
}

TEST_CASE("surface_distance: empty or invalid surfaces give infinite distances") {
  const TriangleMesh cube = boundarySurface(tetlod::test::unitCubeMesh(1));
  const TriangleMesh empty;
  const SurfaceDistance d = surfaceDistance(cube, empty);
  CHECK(std::isinf(d.hausdorff));
  CHECK(std::isinf(d.a_to_b));
  CHECK(std::isinf(d.mean_b_to_a));
  CHECK(d.diagonal == Approx(std::sqrt(3.0)));
  CHECK(std::isinf(surfaceDistance(empty, cube).b_to_a));
  // Out-of-range indices and non-finite coordinates are ignored, never read.
  TriangleMesh broken = cube;
  broken.triangles.insert(broken.triangles.end(), {0, 1, 99});
  broken.positions.insert(broken.positions.end(), {std::nanf(""), 0, 0});
  broken.triangles.insert(broken.triangles.end(), {0, 1, uint32_t(broken.vertexCount() - 1)});
  SurfaceDistanceOptions options;
  options.sample_spacing = 0.1;
  const SurfaceDistance same = surfaceDistance(cube, broken, options);
  CHECK(same.hausdorff <= 1e-12);
  CHECK(same.samples_a == same.samples_b);
  SurfaceClosestPoint none(empty);
  const double p[3] = {0, 0, 0};
  CHECK(none.empty());
  CHECK(std::isinf(none.distance(p)));
}

TEST_CASE("surface_distance: deterministic and symmetric in its reduction") {
  const TriangleMesh a = randomSoup(7, 40), b = randomSoup(8, 50);
  SurfaceDistanceOptions options;
  options.sample_spacing = 0.02;  // enough samples for several threads
  const SurfaceDistance d1 = surfaceDistance(a, b, options);
  const SurfaceDistance d2 = surfaceDistance(a, b, options);
  CHECK(d1.a_to_b == d2.a_to_b);
  CHECK(d1.mean_a_to_b == d2.mean_a_to_b);
  CHECK(d1.mean_b_to_a == d2.mean_b_to_a);
  CHECK(d1.samples_a == d2.samples_a);
  CHECK(d1.samples_a > 20000);
  // On one thread: the same distances, bit for bit.
  options.threads = 1;
  const SurfaceDistance d3 = surfaceDistance(a, b, options);
  CHECK(d3.a_to_b == d1.a_to_b);
  CHECK(d3.b_to_a == d1.b_to_a);
  CHECK(d3.mean_a_to_b == d1.mean_a_to_b);
  CHECK(d3.mean_b_to_a == d1.mean_b_to_a);
  CHECK(d3.a_to_b_at == d1.a_to_b_at);
  CHECK(d3.b_to_a_at == d1.b_to_a_at);
}

TEST_CASE("surface_distance: 10^6 samples against 10^5 triangles", "[.perf]") {
  // Two tori of 100 352 triangles each, the second with a slightly larger tube.
  auto torus = [](double tube) {
    TriangleMesh m;
    const int nu = 224, nv = 224;
    for (int i = 0; i < nu; ++i)
      for (int j = 0; j < nv; ++j) {
        const double u = 2 * M_PI * i / nu, v = 2 * M_PI * j / nv;
        m.positions.push_back(float((50 + tube * std::cos(v)) * std::cos(u)));
        m.positions.push_back(float((50 + tube * std::cos(v)) * std::sin(u)));
        m.positions.push_back(float(tube * std::sin(v)));
      }
    for (int i = 0; i < nu; ++i)
      for (int j = 0; j < nv; ++j) {
        const uint32_t a = uint32_t(i * nv + j), b = uint32_t(((i + 1) % nu) * nv + j),
                       c = uint32_t(((i + 1) % nu) * nv + (j + 1) % nv),
                       d = uint32_t(i * nv + (j + 1) % nv);
        m.triangles.insert(m.triangles.end(), {a, b, c, a, c, d});
      }
    return m;
  };
  const TriangleMesh a = torus(20), b = torus(20.5);
  SurfaceDistanceOptions options;
  options.sample_spacing = 1e-6;
  options.max_samples = 1000000;
  const auto start = std::chrono::steady_clock::now();
  const SurfaceDistance d = surfaceDistance(a, b, options);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  WARN("samples " << d.samples_a << " + " << d.samples_b << ", " << a.triangleCount()
                  << " triangles each: " << seconds << " s; hausdorff " << d.hausdorff);
  CHECK(d.hausdorff == Approx(0.5).margin(0.05));
}

TEST_CASE("surface_distance: the pruned maximum is the full evaluation's, value and place") {
  // The liver against a simplified-looking surface: its own boundary with every vertex moved
  // by a deterministic pseudo-random offset up to 2 mm, so that distances vary everywhere.
  const auto* liver = tetlod::test::liverVoxelMesh({12, 12, 5});
  if (liver == nullptr) return;
  const TriangleMesh a = boundarySurface(liver->mesh);
  TriangleMesh b = a;
  for (size_t v = 0; v < b.vertexCount(); ++v)
    for (int k = 0; k < 3; ++k)
      b.positions[3 * v + size_t(k)] += float(2.0 * std::sin(double(7 * v + 3 * size_t(k)) * 1.7));
  SurfaceDistanceOptions full;
  full.max_samples = 400000;
  full.mean_samples = SIZE_MAX;  // every sample evaluated
  SurfaceDistanceOptions pruned = full;
  pruned.mean_samples = 20000;  // both sides above it: pruned maximum, coarse mean
  const SurfaceDistance f = surfaceDistance(a, b, full);
  const SurfaceDistance p = surfaceDistance(a, b, pruned);
  REQUIRE(f.samples_a > 20000);
  REQUIRE(f.samples_b > 20000);
  CHECK(p.a_to_b == f.a_to_b);
  CHECK(p.b_to_a == f.b_to_a);
  CHECK(p.hausdorff == f.hausdorff);
  CHECK(p.a_to_b_at == f.a_to_b_at);
  CHECK(p.b_to_a_at == f.b_to_a_at);
  CHECK(p.samples_a == f.samples_a);
  CHECK(p.samples_b == f.samples_b);
  CHECK(p.spacing == f.spacing);
  // The coarse mean (20 times fewer samples here) is near the full one.
  CHECK(p.mean_a_to_b == Approx(f.mean_a_to_b).epsilon(0.15));
  CHECK(p.mean_b_to_a == Approx(f.mean_b_to_a).epsilon(0.15));
}

TEST_CASE("surface_distance: a pruned maximum inside a triangle is placed as the full one") {
  // A: one large triangle; B: three small triangles at its corners. The sample of A farthest
  // from B lies near A's circumcentre, inside the triangle, so the pruned evaluation finds it
  // among its triangle blocks (and must give its place again at the end).
  TriangleMesh a;
  a.positions = {0, 0, 0, 100, 0, 0, 50, 86.6f, 0};
  a.triangles = {0, 1, 2};
  TriangleMesh b;
  for (int c = 0; c < 3; ++c) {
    const float x = a.positions[3 * size_t(c)], y = a.positions[3 * size_t(c) + 1];
    const uint32_t base = uint32_t(b.vertexCount());
    b.positions.insert(b.positions.end(), {x, y, 0, x + 1, y, 0, x, y + 1, 0});
    b.triangles.insert(b.triangles.end(), {base, base + 1, base + 2});
  }
  SurfaceDistanceOptions full;
  full.sample_spacing = 0.5;
  full.mean_samples = SIZE_MAX;
  SurfaceDistanceOptions pruned = full;
  pruned.mean_samples = 1000;
  const SurfaceDistance f = surfaceDistance(a, b, full);
  const SurfaceDistance p = surfaceDistance(a, b, pruned);
  REQUIRE(f.samples_a > 1000);
  CHECK(p.a_to_b == f.a_to_b);
  CHECK(p.a_to_b_at == f.a_to_b_at);
  CHECK(p.b_to_a_at == f.b_to_a_at);
  // Near the circumcentre (50, 28.87), about 57.7 from every corner.
  CHECK(f.a_to_b_at[0] == Approx(50).margin(1.5));
  CHECK(f.a_to_b_at[1] == Approx(28.87).margin(1.5));
  CHECK(f.a_to_b == Approx(57.7).margin(1.5));
}
