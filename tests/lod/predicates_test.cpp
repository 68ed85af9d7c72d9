// Tests for lod/src/predicates.cpp: orient3d/orient2d signs against an exact integer reference.
#include "tetlod/lod/predicates.h"

#include <array>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

using tetlod::lod::orient2d;
using tetlod::lod::orient3d;

namespace {

using P3 = std::array<float, 3>;
using P2 = std::array<float, 2>;
using i128 = __int128;

int sign128(i128 v) {
  return v > 0 ? 1 : (v < 0 ? -1 : 0);
}

/// Scales all values by one power of two so every one becomes an integer; fails the test if the
/// integers would not leave room for an exact __int128 determinant (|value| < 2^40).
std::vector<int64_t> toScaledIntegers(const std::vector<float>& values) {
  // The finest grid 2^g all values lie on: v = m * 2^(e - 24) with an integer m for a float32
  // (no subnormals here), refined by the trailing zero bits of m.
  int grid = 1000;
  for (float v : values) {
    if (v == 0.0f) continue;
    int e;
    std::frexp(v, &e);
    const auto m = static_cast<int64_t>(std::ldexp(static_cast<double>(v), 24 - e));
    grid = std::min(grid, e - 24 + __builtin_ctzll(static_cast<unsigned long long>(m)));
  }
  std::vector<int64_t> out;
  for (float v : values) {
    const double scaled = std::ldexp(static_cast<double>(v), -grid);
    REQUIRE(std::fabs(scaled) < std::ldexp(1.0, 40));
    REQUIRE(scaled == std::floor(scaled));
    out.push_back(static_cast<int64_t>(scaled));
  }
  return out;
}

int referenceOrient3d(const P3& a, const P3& b, const P3& c, const P3& d) {
  const auto q =
      toScaledIntegers({a[0], a[1], a[2], b[0], b[1], b[2], c[0], c[1], c[2], d[0], d[1], d[2]});
  const i128 ux = q[3] - q[0], uy = q[4] - q[1], uz = q[5] - q[2];
  const i128 vx = q[6] - q[0], vy = q[7] - q[1], vz = q[8] - q[2];
  const i128 wx = q[9] - q[0], wy = q[10] - q[1], wz = q[11] - q[2];
  return sign128(ux * (vy * wz - vz * wy) + uy * (vz * wx - vx * wz) + uz * (vx * wy - vy * wx));
}

int referenceOrient2d(const P2& a, const P2& b, const P2& c) {
  const auto q = toScaledIntegers({a[0], a[1], b[0], b[1], c[0], c[1]});
  const i128 ux = q[2] - q[0], uy = q[3] - q[1], vx = q[4] - q[0], vy = q[5] - q[1];
  return sign128(ux * vy - uy * vx);
}

int tested3d(const P3& a, const P3& b, const P3& c, const P3& d) {
  const double da[3] = {a[0], a[1], a[2]}, db[3] = {b[0], b[1], b[2]};
  const double dc[3] = {c[0], c[1], c[2]}, dd[3] = {d[0], d[1], d[2]};
  return orient3d(da, db, dc, dd);
}

int tested2d(const P2& a, const P2& b, const P2& c) {
  const double da[2] = {a[0], a[1]}, db[2] = {b[0], b[1]}, dc[2] = {c[0], c[1]};
  return orient2d(da, db, dc);
}

/// A float m * 2^e with a random full 24-bit mantissa m and e in [min_exp, max_exp].
float randomFloat(std::mt19937_64& rng, int min_exp = -28, int max_exp = -24) {
  // A full 24-bit mantissa keeps the exponent spread (and so the scaled integers) bounded.
  std::uniform_int_distribution<int64_t> mant(int64_t(1) << 23, (int64_t(1) << 24) - 1);
  std::uniform_int_distribution<int> ex(min_exp, max_exp);
  std::uniform_int_distribution<int> sign(0, 1);
  const double m = static_cast<double>(mant(rng)) * (sign(rng) ? 1.0 : -1.0);
  return static_cast<float>(std::ldexp(m, ex(rng)));
}

float nudge(float x, int ulps) {
  for (int i = 0; i < std::abs(ulps); ++i) x = std::nextafter(x, ulps > 0 ? 1e30f : -1e30f);
  return x;
}

// orient3d and its exact stage alone against the integer reference; returns the sign.
int checkBothStages(const std::array<P3, 4>& o) {
  const int expected = referenceOrient3d(o[0], o[1], o[2], o[3]);
  REQUIRE(tested3d(o[0], o[1], o[2], o[3]) == expected);
  const double p[4][3] = {{o[0][0], o[0][1], o[0][2]}, {o[1][0], o[1][1], o[1][2]},
                          {o[2][0], o[2][1], o[2][2]}, {o[3][0], o[3][1], o[3][2]}};
  REQUIRE(tetlod::lod::orient3dUnfiltered(p[0], p[1], p[2], p[3]) == expected);
  return expected;
}

}  // namespace

TEST_CASE("predicates: orient3d sign convention is TetMesh's positive orientation") {
  const double a[3] = {0, 0, 0}, b[3] = {1, 0, 0}, c[3] = {0, 1, 0}, d[3] = {0, 0, 1};
  const double below[3] = {0, 0, -1};
  CHECK(orient3d(a, b, c, d) == 1);
  CHECK(orient3d(a, c, b, d) == -1);
  CHECK(orient3d(a, b, c, below) == -1);
  CHECK(orient3d(a, b, c, a) == 0);
  const double p[2] = {0, 0}, q[2] = {1, 0}, r[2] = {0, 1};
  CHECK(orient2d(p, q, r) == 1);
  CHECK(orient2d(p, r, q) == -1);
  CHECK(orient2d(p, q, q) == 0);
}

TEST_CASE("predicates: random orient3d matches exact integer reference") {
  std::mt19937_64 rng(12345);
  for (int i = 0; i < 20000; ++i) {
    P3 a, b, c, d;
    for (auto* p : {&a, &b, &c, &d})
      for (auto& x : *p) x = randomFloat(rng);
    REQUIRE(tested3d(a, b, c, d) == referenceOrient3d(a, b, c, d));
  }
}

TEST_CASE("predicates: exactly coplanar points give 0, one-ulp perturbations the exact sign") {
  std::mt19937_64 rng(777);
  std::uniform_int_distribution<int> small(-50, 50);
  std::uniform_int_distribution<int> which(0, 2);
  int zeros = 0, nonzero_perturbed = 0;
  for (int i = 0; i < 5000; ++i) {
    // a, b, c on a grid with spacing 2^-10 around a large offset; d = a + s(b-a) + t(c-a) is
    // exactly representable and exactly on the plane.
    const float offset = static_cast<float>(small(rng)) * 8.0f + 100.0f;
    P3 a, b, c, d;
    for (int k = 0; k < 3; ++k) {
      a[k] = offset + std::ldexp(static_cast<float>(small(rng)), -10);
      b[k] = a[k] + std::ldexp(static_cast<float>(small(rng)), -10);
      c[k] = a[k] + std::ldexp(static_cast<float>(small(rng)), -10);
    }
    const int s = small(rng) / 10, t = small(rng) / 10;
    for (int k = 0; k < 3; ++k) d[k] = a[k] + s * (b[k] - a[k]) + t * (c[k] - a[k]);
    REQUIRE(referenceOrient3d(a, b, c, d) == 0);
    REQUIRE(tested3d(a, b, c, d) == 0);
    ++zeros;
    // Perturb one coordinate of d by +-1 ulp: the sign must still match the exact reference.
    for (int ulps : {-1, 1, 2}) {
      P3 e = d;
      const int k = which(rng);
      e[k] = nudge(e[k], ulps);
      const int expected = referenceOrient3d(a, b, c, e);
      REQUIRE(tested3d(a, b, c, e) == expected);
      if (expected != 0) ++nonzero_perturbed;
    }
  }
  CHECK(zeros == 5000);
  CHECK(nonzero_perturbed > 1000);
}

TEST_CASE("predicates: points on the plane z = const and on a line are degenerate") {
  std::mt19937_64 rng(99);
  for (int i = 0; i < 2000; ++i) {
    const float z = randomFloat(rng, -24, -24);
    P3 a{randomFloat(rng), randomFloat(rng), z}, b{randomFloat(rng), randomFloat(rng), z};
    P3 c{randomFloat(rng), randomFloat(rng), z}, d{randomFloat(rng), randomFloat(rng), z};
    REQUIRE(tested3d(a, b, c, d) == 0);
    P3 e = d;
    e[2] = nudge(z, 1);
    REQUIRE(tested3d(a, b, c, e) == referenceOrient3d(a, b, c, e));
  }
  // Collinear points with float-representable coordinates: any fourth point gives 0.
  const P3 p{1.5f, -2.25f, 3.0f}, dir{0.125f, 0.375f, -0.0625f};
  const P3 q{p[0] + dir[0], p[1] + dir[1], p[2] + dir[2]};
  const P3 r{p[0] + 3 * dir[0], p[1] + 3 * dir[1], p[2] + 3 * dir[2]};
  CHECK(tested3d(p, q, r, P3{7, 8, 9}) == 0);
  CHECK(tested3d(p, q, P3{7, 8, 9}, r) == 0);
}

TEST_CASE("predicates: (x, x + ulp) configurations far from the origin") {
  // A thin tet whose vertices differ only in the last bits of large coordinates: a naive
  // double evaluation is exact here too, but the filter must not be fooled by the tiny volume.
  const float x = 1000.0f;
  const float u = nudge(x, 1), v = nudge(x, 2);
  const P3 a{x, x, x}, b{u, x, x}, c{x, u, x}, d{x, x, u};
  CHECK(tested3d(a, b, c, d) == 1);
  CHECK(tested3d(a, c, b, d) == -1);
  const P3 e{u, u, x};  // on the plane through a, b, c
  CHECK(tested3d(a, b, c, e) == 0);
  const P3 f{v, nudge(x, -1), u};
  CHECK(tested3d(a, b, c, f) == referenceOrient3d(a, b, c, f));
  // Coordinates spanning many binades, where the differences themselves are not exact doubles.
  std::mt19937_64 rng(4242);
  for (int i = 0; i < 5000; ++i) {
    P3 p, q, r, s;
    for (auto* pt : {&p, &q, &r})
      for (auto& c2 : *pt) c2 = randomFloat(rng, -34, -24);
    for (int k = 0; k < 3; ++k) s[k] = p[k] + (q[k] - p[k]) + (r[k] - p[k]);
    REQUIRE(tested3d(p, q, r, s) == referenceOrient3d(p, q, r, s));
  }
}

TEST_CASE("predicates: orient2d random, collinear and perturbed inputs match the reference") {
  std::mt19937_64 rng(2024);
  std::uniform_int_distribution<int> small(-40, 40);
  for (int i = 0; i < 20000; ++i) {
    P2 a{randomFloat(rng), randomFloat(rng)}, b{randomFloat(rng), randomFloat(rng)};
    P2 c{randomFloat(rng), randomFloat(rng)};
    REQUIRE(tested2d(a, b, c) == referenceOrient2d(a, b, c));
  }
  for (int i = 0; i < 5000; ++i) {
    // Half-integer offsets keep every coordinate away from 0 (no subnormal nudges).
    const float ox = 50.5f + small(rng), oy = -20.5f + small(rng);
    const P2 a{ox, oy};
    const P2 dir{std::ldexp(static_cast<float>(small(rng)), -12),
                 std::ldexp(static_cast<float>(small(rng)), -12)};
    const int k = small(rng) / 4;
    const P2 b{a[0] + dir[0], a[1] + dir[1]}, c{a[0] + k * dir[0], a[1] + k * dir[1]};
    REQUIRE(referenceOrient2d(a, b, c) == 0);
    REQUIRE(tested2d(a, b, c) == 0);
    for (int ulps : {-1, 1}) {
      const P2 cx{nudge(c[0], ulps), c[1]};
      const P2 cy{c[0], nudge(c[1], ulps)};
      REQUIRE(tested2d(a, b, cx) == referenceOrient2d(a, b, cx));
      REQUIRE(tested2d(a, b, cy) == referenceOrient2d(a, b, cy));
    }
  }
}

TEST_CASE("predicates: near-collinear floats of very different magnitudes match the reference") {
  // Coordinates spread over 2^-14 .. 2^12 with full mantissas: the differences are exact in a
  // double but their products are not, so the shortcut from exact doubles must decline and the
  // expansions decide. (2D reference: integers below 2^60, an exact __int128 cross product.)
  auto reference = [](const P2& a, const P2& b, const P2& c) {
    int grid = 1000;
    for (float v : {a[0], a[1], b[0], b[1], c[0], c[1]}) {
      if (v == 0.0f) continue;
      int e;
      std::frexp(v, &e);
      const auto m = static_cast<int64_t>(std::ldexp(static_cast<double>(v), 24 - e));
      grid = std::min(grid, e - 24 + __builtin_ctzll(static_cast<unsigned long long>(m)));
    }
    auto q = [&](float v) {
      const double scaled = std::ldexp(static_cast<double>(v), -grid);
      REQUIRE(std::fabs(scaled) < std::ldexp(1.0, 60));
      return static_cast<i128>(static_cast<int64_t>(scaled));
    };
    const i128 ux = q(b[0]) - q(a[0]), uy = q(b[1]) - q(a[1]);
    const i128 vx = q(c[0]) - q(a[0]), vy = q(c[1]) - q(a[1]);
    return sign128(ux * vy - uy * vx);
  };
  std::mt19937_64 rng(77);
  int zero = 0, nonzero = 0;
  for (int i = 0; i < 20000; ++i) {
    const P2 a{randomFloat(rng, -14 - 23, 12 - 23), randomFloat(rng, -14 - 23, 12 - 23)};
    const P2 dir{randomFloat(rng, -14 - 23, -4 - 23), randomFloat(rng, -14 - 23, -4 - 23)};
    std::uniform_int_distribution<int> k(-3, 3);
    const int ks = k(rng);
    const P2 b{a[0] + dir[0], a[1] + dir[1]};
    const P2 c{a[0] + ks * dir[0], a[1] + ks * dir[1]};  // rounded: near the line, or on it
    const int expected = reference(a, b, c);
    (expected == 0 ? zero : nonzero) += 1;
    REQUIRE(tested2d(a, b, c) == expected);
    REQUIRE(tested2d(b, c, a) == expected);
    REQUIRE(tested2d(b, a, c) == -expected);
  }
  CHECK(zero > 100);
  CHECK(nonzero > 100);
  // Adversarial: a far point (A, A) and two near ones (beta, beta + d1), (gamma, gamma + d2)
  // with d1, d2 and beta - gamma a few ulps: the products have about 70 bits and round by
  // about 2^-29, while the determinant, d2 (beta - A) - d1 (gamma - A), is near 2^-40 or 0.
  std::uniform_int_distribution<int> ulps(-4, 4);
  for (int i = 0; i < 20000; ++i) {
    const float big = std::fabs(randomFloat(rng, -12, -12)) + 2048.0f;  // [2048, 4096)
    const float beta = std::fabs(randomFloat(rng, -24, -24));          // [0.5, 1)
    const float unit = std::ldexp(1.0f, -24);
    const float gamma = beta + float(ulps(rng)) * unit;
    const float d1 = float(ulps(rng)) * unit, d2 = d1 + float(ulps(rng) / 2) * unit;
    const P2 a{big, big}, b{beta, beta + d1}, c{gamma, gamma + d2};
    const int expected = reference(a, b, c);
    REQUIRE(tested2d(a, b, c) == expected);
    REQUIRE(tested2d(c, a, b) == expected);
  }
}

TEST_CASE("predicates: double inputs that a naive determinant gets wrong") {
  // Points on the line y = x (exact doubles), shifted by 2^-52 relative: the naive float
  // evaluation cancels catastrophically; the exact result is known.
  const double eps = std::ldexp(1.0, -52);
  const double a[2] = {0.5, 0.5}, b[2] = {12.0, 12.0};
  for (int i = 0; i < 64; ++i) {
    const double t = 0.5 + i * eps;
    const double on[2] = {t, t};
    const double above[2] = {t, t + eps};
    const double below[2] = {t + eps, t};
    CHECK(orient2d(a, b, on) == 0);
    CHECK(orient2d(a, b, above) == 1);
    CHECK(orient2d(a, b, below) == -1);
  }
  // orient3d with double coordinates whose differences are not representable.
  const double p[3] = {1e-20, 0, 0}, q[3] = {1, 1e-20, 0}, r[3] = {0, 1, 1e-20};
  const double s[3] = {1 + 1e-20, 1 + 1e-20, 1e-20};
  // det[q - p, r - p, s - p]: compare with the exact sign computed by hand via orient3d
  // antisymmetry: swapping two points must flip the sign and a repeated point gives 0.
  const int sign = orient3d(p, q, r, s);
  CHECK(orient3d(q, p, r, s) == -sign);
  CHECK(orient3d(p, q, s, r) == -sign);
  CHECK(orient3d(p, q, r, q) == 0);
}

TEST_CASE("predicates: three points on one plane z = const, the fourth off it, in every order") {
  // The layered models' common case: the shortcut (height times a 2D orientation) must give the
  // exact sign whichever of the four is off the plane, also for collinear and nearly collinear
  // triples on the plane.
  std::mt19937_64 rng(4242);
  std::uniform_int_distribution<int> small(-40, 40);
  int zeros = 0, signs = 0;
  for (int i = 0; i < 4000; ++i) {
    auto grid = [&] { return std::ldexp(float(small(rng)), -8); };
    const bool collinear = i % 2 == 0;  // then every coordinate on a grid of 2^-8
    auto any = [&] { return collinear ? grid() : randomFloat(rng); };
    const float z = any(), h = any();
    if (h == z) continue;
    P3 a{any(), any(), z}, b{any(), any(), z}, c{any(), any(), z};
    if (collinear) {
      // c on the line ab (exact on the grid), or one ulp off it.
      const int s = small(rng) / 8;
      for (int k = 0; k < 2; ++k)
        c[size_t(k)] = a[size_t(k)] + float(s) * (b[size_t(k)] - a[size_t(k)]);
      if (i % 4 == 0 && c[0] != 0) c[0] = nudge(c[0], 1);
    }
    const P3 d{any(), any(), h};
    const std::array<std::array<P3, 4>, 4> orders{{{d, a, b, c}, {a, d, b, c}, {a, b, d, c},
                                                    {a, b, c, d}}};
    for (const auto& o : orders) (checkBothStages(o) == 0 ? zeros : signs) += 1;
  }
  CHECK(zeros > 1000);
  CHECK(signs > 1000);
}

TEST_CASE("predicates: two points on each of two planes z = const, in every pairing") {
  // The two pairs' cross product times the height: exact for parallel and one-ulp-off pairs,
  // whichever two of the four share a plane.
  std::mt19937_64 rng(5151);
  std::uniform_int_distribution<int> small(-40, 40);
  int zeros = 0, signs = 0;
  for (int i = 0; i < 4000; ++i) {
    const bool parallel = i % 2 == 0;  // then every coordinate on a grid of 2^-8
    auto any = [&] { return parallel ? std::ldexp(float(small(rng)), -8) : randomFloat(rng); };
    const float z0 = any(), z1 = any();
    if (z0 == z1) continue;
    P3 a{any(), any(), z0}, b{any(), any(), z0}, c{any(), any(), z1}, d{any(), any(), z1};
    if (parallel) {
      // d - c parallel to b - a (exact on the grid), or one ulp off it.
      const int s = small(rng) / 8;
      for (int k = 0; k < 2; ++k)
        d[size_t(k)] = c[size_t(k)] + float(s) * (b[size_t(k)] - a[size_t(k)]);
      if (i % 4 == 0 && d[1] != 0) d[1] = nudge(d[1], -1);
    }
    const std::array<std::array<P3, 4>, 6> orders{{{a, b, c, d}, {a, c, b, d}, {a, c, d, b},
                                                    {c, a, d, b}, {c, d, a, b}, {d, a, b, c}}};
    for (const auto& o : orders) (checkBothStages(o) == 0 ? zeros : signs) += 1;
  }
  CHECK(zeros > 1000);
  CHECK(signs > 1000);
}
