// Adaptive exact orientation predicates (orient2d, orient3d).
//
// Method: J. R. Shewchuk, "Adaptive Precision Floating-Point Arithmetic and Fast Robust Geometric
// Predicates", Discrete Comput. Geom. 18 (1997). Stage A is the plain floating-point determinant
// with the forward error bound of section 4.3 (errboundA = (7 + 56 eps) eps * permanent for
// orient3d, (3 + 16 eps) eps * permanent for orient2d), enlarged slightly to stay conservative.
// When the bound cannot decide the sign, the determinant is evaluated exactly with floating-point
// expansions: Two-Sum (Theorem 7), Two-Product via fused multiply-add, expansion sum
// (Theorem 13, merge then Two-Sum chain) and scale-expansion (Theorem 19). The sign of a
// nonoverlapping expansion is the sign of its most significant nonzero component.
//
// Exactness holds whenever no intermediate product underflows or overflows; any coordinates that
// came from float32 values satisfy this. Tiny permanents (where underflow could hide error) are
// always sent to the exact stage.
#include "tetlod/lod/predicates.h"

#include <cmath>
#include <cstddef>

namespace tetlod::lod {

namespace {

constexpr double kEpsilon = 1.1102230246251565e-16;  // 2^-53, half an ulp of 1
// Shewchuk's stage-A constants, with one extra eps of slack each.
constexpr double kOrient3dBound = (8.0 + 64.0 * kEpsilon) * kEpsilon;
constexpr double kOrient2dBound = (4.0 + 32.0 * kEpsilon) * kEpsilon;
// Below this permanent the rounding-error model ignores underflow; decide exactly instead.
constexpr double kTinyPermanent = 1e-250;

/// x + y = s + e exactly, |e| <= ulp(s)/2 (Knuth's Two-Sum, no branch).
inline void twoSum(double a, double b, double& s, double& e) {
  s = a + b;
  const double bv = s - a;
  const double av = s - bv;
  e = (a - av) + (b - bv);
}

/// a * b = p + e exactly, via fused multiply-add.
inline void twoProduct(double a, double b, double& p, double& e) {
  p = a * b;
  e = std::fma(a, b, -p);
}

/// A nonoverlapping expansion, components in increasing magnitude, zeros eliminated.
/// Capacity covers the largest expansion orient3d builds (3 * 64 components).
struct Expansion {
  static constexpr size_t kCapacity = 192;
  double c[kCapacity];
  size_t n = 0;
};

/// h = e + f (Shewchuk's fast expansion sum: merge by magnitude, then a Two-Sum chain).
void expansionSum(const Expansion& e, const Expansion& f, Expansion& h) {
  // Merge into h by increasing magnitude.
  double merged[Expansion::kCapacity];
  size_t i = 0, j = 0, m = 0;
  while (i < e.n && j < f.n) {
    if (std::fabs(e.c[i]) <= std::fabs(f.c[j])) {
      merged[m++] = e.c[i++];
    } else {
      merged[m++] = f.c[j++];
    }
  }
  while (i < e.n) merged[m++] = e.c[i++];
  while (j < f.n) merged[m++] = f.c[j++];
  h.n = 0;
  if (m == 0) return;
  double q = merged[0];
  for (size_t k = 1; k < m; ++k) {
    double s, err;
    twoSum(q, merged[k], s, err);
    if (err != 0.0) h.c[h.n++] = err;
    q = s;
  }
  if (q != 0.0 || h.n == 0) h.c[h.n++] = q;
}

/// h = e * b (Shewchuk's scale-expansion with zero elimination).
void scaleExpansion(const Expansion& e, double b, Expansion& h) {
  h.n = 0;
  if (e.n == 0 || b == 0.0) return;
  double q, hh;
  twoProduct(e.c[0], b, q, hh);
  if (hh != 0.0) h.c[h.n++] = hh;
  for (size_t i = 1; i < e.n; ++i) {
    double p1, p0, sum;
    twoProduct(e.c[i], b, p1, p0);
    twoSum(q, p0, sum, hh);
    if (hh != 0.0) h.c[h.n++] = hh;
    twoSum(p1, sum, q, hh);  // |p1| >= |sum| is not guaranteed after rounding; Two-Sum is safe
    if (hh != 0.0) h.c[h.n++] = hh;
  }
  if (q != 0.0 || h.n == 0) h.c[h.n++] = q;
}

/// h = e * f, the sum of e scaled by every component of f.
void expansionProduct(const Expansion& e, const Expansion& f, Expansion& h) {
  h.n = 0;
  Expansion term, acc;
  for (size_t j = 0; j < f.n; ++j) {
    scaleExpansion(e, f.c[j], term);
    expansionSum(h, term, acc);
    h = acc;
  }
}

void negate(Expansion& e) {
  for (size_t i = 0; i < e.n; ++i) e.c[i] = -e.c[i];
}

/// The exact difference a - b as an expansion of at most two components.
Expansion difference(double a, double b) {
  Expansion d;
  double s, e;
  twoSum(a, -b, s, e);
  if (e != 0.0) d.c[d.n++] = e;
  if (s != 0.0) d.c[d.n++] = s;
  return d;
}

int expansionSign(const Expansion& e) {
  for (size_t i = e.n; i-- > 0;) {
    if (e.c[i] > 0.0) return 1;
    if (e.c[i] < 0.0) return -1;
  }
  return 0;
}

/// Exact x1 * y2 - x2 * y1 for expansions.
Expansion cross2(const Expansion& x1, const Expansion& y2, const Expansion& x2,
                 const Expansion& y1) {
  Expansion p, q, r;
  expansionProduct(x1, y2, p);
  expansionProduct(x2, y1, q);
  negate(q);
  expansionSum(p, q, r);
  return r;
}

int orient3dExact(const double a[3], const double b[3], const double c[3], const double d[3]) {
  const Expansion ux = difference(b[0], a[0]), uy = difference(b[1], a[1]),
                  uz = difference(b[2], a[2]);
  const Expansion vx = difference(c[0], a[0]), vy = difference(c[1], a[1]),
                  vz = difference(c[2], a[2]);
  const Expansion wx = difference(d[0], a[0]), wy = difference(d[1], a[1]),
                  wz = difference(d[2], a[2]);
  // det = ux (vy wz - vz wy) + uy (vz wx - vx wz) + uz (vx wy - vy wx).
  const Expansion m1 = cross2(vy, wz, vz, wy);
  const Expansion m2 = cross2(vz, wx, vx, wz);
  const Expansion m3 = cross2(vx, wy, vy, wx);
  Expansion t1, t2, t3, s12, det;
  expansionProduct(m1, ux, t1);
  expansionProduct(m2, uy, t2);
  expansionProduct(m3, uz, t3);
  expansionSum(t1, t2, s12);
  expansionSum(s12, t3, det);
  return expansionSign(det);
}

int orient2dExact(const double a[2], const double b[2], const double c[2]) {
  const Expansion ux = difference(b[0], a[0]), uy = difference(b[1], a[1]);
  const Expansion vx = difference(c[0], a[0]), vy = difference(c[1], a[1]);
  return expansionSign(cross2(ux, vy, uy, vx));
}

}  // namespace

int orient3d(const double a[3], const double b[3], const double c[3], const double d[3]) {
  const double ux = b[0] - a[0], uy = b[1] - a[1], uz = b[2] - a[2];
  const double vx = c[0] - a[0], vy = c[1] - a[1], vz = c[2] - a[2];
  const double wx = d[0] - a[0], wy = d[1] - a[1], wz = d[2] - a[2];
  const double p1 = vy * wz, q1 = vz * wy;
  const double p2 = vz * wx, q2 = vx * wz;
  const double p3 = vx * wy, q3 = vy * wx;
  const double det = ux * (p1 - q1) + uy * (p2 - q2) + uz * (p3 - q3);
  const double permanent = std::fabs(ux) * (std::fabs(p1) + std::fabs(q1)) +
                           std::fabs(uy) * (std::fabs(p2) + std::fabs(q2)) +
                           std::fabs(uz) * (std::fabs(p3) + std::fabs(q3));
  const double bound = kOrient3dBound * permanent;
  // The comparisons are false for NaN, which then falls through to the exact stage.
  if (permanent > kTinyPermanent) {
    if (det > bound) return 1;
    if (-det > bound) return -1;
  }
  return orient3dExact(a, b, c, d);
}

int orient2d(const double a[2], const double b[2], const double c[2]) {
  const double ux = b[0] - a[0], uy = b[1] - a[1];
  const double vx = c[0] - a[0], vy = c[1] - a[1];
  const double left = ux * vy, right = uy * vx;
  const double det = left - right;
  const double permanent = std::fabs(left) + std::fabs(right);
  const double bound = kOrient2dBound * permanent;
  if (permanent > kTinyPermanent) {
    if (det > bound) return 1;
    if (-det > bound) return -1;
  }
  return orient2dExact(a, b, c);
}

}  // namespace tetlod::lod
