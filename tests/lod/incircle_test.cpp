// Tests for incircle in lod/src/predicates.cpp: exact signs against an __int128 reference on
// power-of-two scaled integer coordinates, cocircular and one-unit perturbed configurations far
// from the origin (where the floating-point filter cannot decide).
#include <array>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <random>

#include "tetlod/lod/predicates.h"

using tetlod::lod::incircle;

namespace {

using i128 = __int128;
using I2 = std::array<int64_t, 2>;

int sign128(i128 v) {
  return v > 0 ? 1 : (v < 0 ? -1 : 0);
}

/// Exact in-circle sign for integer points (|coordinate differences| < 2^26).
int referenceIncircle(I2 a, I2 b, I2 c, I2 d) {
  const i128 adx = a[0] - d[0], ady = a[1] - d[1];
  const i128 bdx = b[0] - d[0], bdy = b[1] - d[1];
  const i128 cdx = c[0] - d[0], cdy = c[1] - d[1];
  const i128 det = (adx * adx + ady * ady) * (bdx * cdy - cdx * bdy) +
                   (bdx * bdx + bdy * bdy) * (cdx * ady - adx * cdy) +
                   (cdx * cdx + cdy * cdy) * (adx * bdy - bdx * ady);
  return sign128(det);
}

/// The double point offset + m * 2^scale (exact by construction in the callers).
std::array<double, 2> place(I2 m, double offset, int scale) {
  return {offset + std::ldexp(static_cast<double>(m[0]), scale),
          offset + std::ldexp(static_cast<double>(m[1]), scale)};
}

int evaluate(I2 a, I2 b, I2 c, I2 d, double offset, int scale) {
  const auto pa = place(a, offset, scale), pb = place(b, offset, scale);
  const auto pc = place(c, offset, scale), pd = place(d, offset, scale);
  return incircle(pa.data(), pb.data(), pc.data(), pd.data());
}

}  // namespace

TEST_CASE("incircle: sign convention (+1 inside for counter-clockwise a, b, c)") {
  const double a[2] = {1, 0}, b[2] = {0, 1}, c[2] = {-1, 0};
  const double in[2] = {0, 0}, on[2] = {0, -1}, out[2] = {2, 2};
  CHECK(incircle(a, b, c, in) == 1);
  CHECK(incircle(a, b, c, on) == 0);
  CHECK(incircle(a, b, c, out) == -1);
  CHECK(incircle(c, b, a, in) == -1);  // clockwise flips the sign
  CHECK(incircle(c, b, a, out) == 1);
}

TEST_CASE("incircle: random integer points scaled by powers of two match the exact reference") {
  std::mt19937_64 rng(20261213);
  std::uniform_int_distribution<int64_t> coord(-(int64_t{1} << 24), int64_t{1} << 24);
  std::uniform_int_distribution<int64_t> small(-8, 8);
  std::uniform_int_distribution<int> scale(-60, 60);
  int disagreements = 0, zeros = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    const bool tiny = trial % 2 == 0;  // small coordinates give many exact zeros
    auto draw = [&]() { return I2{tiny ? small(rng) : coord(rng), tiny ? small(rng) : coord(rng)}; };
    const I2 a = draw(), b = draw(), c = draw(), d = draw();
    const int s = scale(rng);
    const int expected = referenceIncircle(a, b, c, d);
    zeros += expected == 0;
    if (evaluate(a, b, c, d, 0.0, s) != expected) ++disagreements;
  }
  CHECK(disagreements == 0);
  CHECK(zeros > 100);  // the degenerate case was exercised
}

TEST_CASE("incircle: cocircular points far from the origin give 0, one-unit moves the exact sign") {
  // Lattice points on the circle x^2 + y^2 = 65^2 (65 = 5 * 13 has many representations).
  const std::vector<I2> circle = {{65, 0},  {63, 16},  {60, 25},  {56, 33},  {52, 39},
                                  {39, 52}, {33, 56},  {25, 60},  {16, 63},  {0, 65},
                                  {-16, 63}, {-33, -56}, {-60, -25}, {25, -60}, {63, -16}};
  // offset + m * 2^-28 with offset = 2^24 is exact in double (24 + 28 < 53) and far from 0:
  // the plain determinant cancels catastrophically.
  const double offset = std::ldexp(1.0, 24);
  const int scale = -28;
  std::mt19937 rng(7);
  std::uniform_int_distribution<size_t> pick(0, circle.size() - 1);
  std::uniform_int_distribution<int64_t> nudge(-1, 1);
  int checked = 0;
  for (int trial = 0; trial < 4000; ++trial) {
    const size_t i = pick(rng), j = pick(rng), k = pick(rng), l = pick(rng);
    if (i == j || j == k || i == k) continue;
    I2 a = circle[i], b = circle[j], c = circle[k], d = circle[l];
    if (trial % 2 == 1) {
      d[0] += nudge(rng);
      d[1] += nudge(rng);
    }
    const int expected = referenceIncircle(a, b, c, d);
    if (trial % 2 == 0) REQUIRE(expected == 0);
    CHECK(evaluate(a, b, c, d, offset, scale) == expected);
    // Symmetries: swapping two of a, b, c flips the sign; a cyclic shift keeps it.
    CHECK(evaluate(b, a, c, d, offset, scale) == -expected);
    CHECK(evaluate(b, c, a, d, offset, scale) == expected);
    ++checked;
  }
  CHECK(checked > 1000);
}

TEST_CASE("incircle: nearly cocircular points with large random offsets") {
  std::mt19937_64 rng(99);
  std::uniform_int_distribution<int64_t> coord(-(int64_t{1} << 20), int64_t{1} << 20);
  std::uniform_int_distribution<int> offsetExp(0, 30);
  int nonzero = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    // d within a unit or two of a: the in-circle determinant is tiny against its permanent.
    const I2 a{coord(rng), coord(rng)}, b{coord(rng), coord(rng)}, c{coord(rng), coord(rng)};
    const I2 d{a[0] + (coord(rng) % 3), a[1] + (coord(rng) % 3)};
    const int e = offsetExp(rng);
    const double offset = std::ldexp(1.0, e);  // offset + m (|m| < 2^21) exact for e <= 30
    const int expected = referenceIncircle(a, b, c, d);
    nonzero += expected != 0;
    CHECK(evaluate(a, b, c, d, offset, 0) == expected);
  }
  CHECK(nonzero > 0);
}
