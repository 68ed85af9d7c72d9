// Adaptive exact orientation and in-circle predicates (orient2d, orient3d, incircle).
//
// Method: J. R. Shewchuk, "Adaptive Precision Floating-Point Arithmetic and Fast Robust Geometric
// Predicates", Discrete Comput. Geom. 18 (1997). Stage A is the plain floating-point determinant
// with the forward error bound of section 4.3 (errboundA = (7 + 56 eps) eps * permanent for
// orient3d, (3 + 16 eps) eps * permanent for orient2d, (10 + 96 eps) eps * permanent for
// incircle), enlarged slightly to stay conservative.
// When the bound cannot decide the sign of a 2D cross product (orient2d, and orient3d's cases
// on two planes), it is first taken from the plain doubles when every difference (Two-Diff tail
// zero) and both products (fused multiply-add error zero, no underflow) were exact: then the
// rounded difference of the products has the exact sign. This is the usual case of collinear
// points on voxel data. Otherwise, and for the other predicates, the determinant is evaluated
// exactly with floating-point expansions: Two-Sum (Theorem 7), Two-Product via fused
// multiply-add, expansion sum (Theorem 13, merge then Two-Sum chain) and scale-expansion
// (Theorem 19). The sign of a nonoverlapping expansion is the sign of its most significant
// nonzero component.
//
// Exactness holds whenever no intermediate product underflows or overflows; any coordinates that
// came from float32 values satisfy this. Tiny permanents (where underflow could hide error) are
// always sent to the exact stage.
#include "tetlod/lod/predicates.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <utility>

namespace tetlod::lod {

namespace {

constexpr double kEpsilon = 1.1102230246251565e-16;  // 2^-53, half an ulp of 1
// Shewchuk's stage-A constants, with one extra eps of slack each.
constexpr double kOrient3dBound = (8.0 + 64.0 * kEpsilon) * kEpsilon;
constexpr double kOrient2dBound = (4.0 + 32.0 * kEpsilon) * kEpsilon;
// Shewchuk's iccerrboundA is (10 + 96 eps) eps; one extra eps of slack as above.
constexpr double kIncircleBound = (11.0 + 128.0 * kEpsilon) * kEpsilon;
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
/// incircle's exact stage uses larger capacities (ExpansionOf<512>, <1536>).
template <size_t Capacity>
struct ExpansionOf {
  static constexpr size_t kCapacity = Capacity;
  double c[kCapacity];
  size_t n = 0;
};
using Expansion = ExpansionOf<192>;

/// h = e + f (Shewchuk's fast expansion sum: merge by magnitude, then a Two-Sum chain).
template <size_t A, size_t B, size_t H>
void expansionSum(const ExpansionOf<A>& e, const ExpansionOf<B>& f, ExpansionOf<H>& h) {
  // Merge into h by increasing magnitude.
  double merged[A + B];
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
template <size_t A, size_t H>
void scaleExpansion(const ExpansionOf<A>& e, double b, ExpansionOf<H>& h) {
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
template <size_t A, size_t B, size_t H>
void expansionProduct(const ExpansionOf<A>& e, const ExpansionOf<B>& f, ExpansionOf<H>& h) {
  h.n = 0;
  ExpansionOf<2 * A> term;
  ExpansionOf<H> acc;
  for (size_t j = 0; j < f.n; ++j) {
    scaleExpansion(e, f.c[j], term);
    expansionSum(h, term, acc);
    // Only the components in use (a whole-struct copy would move the full capacity each time).
    std::copy(acc.c, acc.c + acc.n, h.c);
    h.n = acc.n;
  }
}

template <size_t A>
void negate(ExpansionOf<A>& e) {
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

template <size_t A>
int expansionSign(const ExpansionOf<A>& e) {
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

/// True when x = fl(a - b) is a - b exactly (Shewchuk's Two-Diff tail is zero).
bool exactDifference(double a, double b, double x) {
  const double bvirt = a - x, avirt = x + bvirt;
  const double bround = bvirt - b, around = a - avirt;
  return around + bround == 0;
}

/// The sign of ux * wy - uy * wx when both products are exact doubles (no rounding and no
/// underflow; a rounded difference of two exact values has the exact sign), else 2. The
/// common degenerate case on voxel data: float-derived coordinates whose differences and
/// products fit in a double, where the filter cannot decide a zero.
int exactProductsSign(double ux, double wy, double uy, double wx) {
  auto exact = [](double a, double b, double product) {
    if (product == 0) return a == 0 || b == 0;
    return std::fabs(product) > 1e-280 && std::fma(a, b, -product) == 0;
  };
  const double left = ux * wy, right = uy * wx;
  if (!exact(ux, wy, left) || !exact(uy, wx, right)) return 2;
  return (left > right) - (left < right);
}

/// The sign of (q - p) x (r - s) from doubles when every difference and product is exact, else
/// 2.
int crossSignOfExactDoubles(const double p[2], const double q[2], const double r[2],
                            const double s[2]) {
  const double ux = q[0] - p[0], uy = q[1] - p[1];
  const double wx = r[0] - s[0], wy = r[1] - s[1];
  if (!exactDifference(q[0], p[0], ux) || !exactDifference(q[1], p[1], uy) ||
      !exactDifference(r[0], s[0], wx) || !exactDifference(r[1], s[1], wy))
    return 2;
  return exactProductsSign(ux, wy, uy, wx);
}

/// Exact sign of (q - p) x (r - s) in the plane.
int crossExact(const double p[2], const double q[2], const double r[2], const double s[2]) {
  if (const int sign = crossSignOfExactDoubles(p, q, r, s); sign != 2) return sign;
  const Expansion ux = difference(q[0], p[0]), uy = difference(q[1], p[1]);
  const Expansion wx = difference(r[0], s[0]), wy = difference(r[1], s[1]);
  return expansionSign(cross2(ux, wy, uy, wx));
}

/// Sign of (q - p) x (r - s): orient2d's filter (the same four rounded differences and two
/// products), then the exact stage.
int crossSign(const double p[2], const double q[2], const double r[2], const double s[2]) {
  const double ux = q[0] - p[0], uy = q[1] - p[1];
  const double wx = r[0] - s[0], wy = r[1] - s[1];
  const double left = ux * wy, right = uy * wx;
  const double det = left - right;
  const double bound = kOrient2dBound * (std::fabs(left) + std::fabs(right));
  if (std::fabs(left) + std::fabs(right) > kTinyPermanent) {
    if (det > bound) return 1;
    if (-det > bound) return -1;
  }
  return crossExact(p, q, r, s);
}

int orient2dExact(const double a[2], const double b[2], const double c[2]) {
  // (b - a) x (c - a).
  if (const int sign = crossSignOfExactDoubles(a, b, c, a); sign != 2) return sign;
  const Expansion ux = difference(b[0], a[0]), uy = difference(b[1], a[1]);
  const Expansion vx = difference(c[0], a[0]), vy = difference(c[1], a[1]);
  return expansionSign(cross2(ux, vy, uy, vx));
}

/// Exact a * a + b * b for two-component expansions (at most 16 components).
Expansion lift(const Expansion& a, const Expansion& b) {
  Expansion aa, bb, sum;
  expansionProduct(a, a, aa);
  expansionProduct(b, b, bb);
  expansionSum(aa, bb, sum);
  return sum;
}

int incircleExact(const double a[2], const double b[2], const double c[2], const double d[2]) {
  const Expansion adx = difference(a[0], d[0]), ady = difference(a[1], d[1]);
  const Expansion bdx = difference(b[0], d[0]), bdy = difference(b[1], d[1]);
  const Expansion cdx = difference(c[0], d[0]), cdy = difference(c[1], d[1]);
  // det = alift (bdx cdy - cdx bdy) + blift (cdx ady - adx cdy) + clift (adx bdy - bdx ady).
  // Component bounds: differences 2, lifts and 2x2 minors 16, products 512, sum 1536.
  const Expansion alift = lift(adx, ady), blift = lift(bdx, bdy), clift = lift(cdx, cdy);
  const Expansion m1 = cross2(bdx, cdy, cdx, bdy);
  const Expansion m2 = cross2(cdx, ady, adx, cdy);
  const Expansion m3 = cross2(adx, bdy, bdx, ady);
  ExpansionOf<512> t1, t2, t3;
  expansionProduct(alift, m1, t1);
  expansionProduct(blift, m2, t2);
  expansionProduct(clift, m3, t3);
  ExpansionOf<1024> s12;
  ExpansionOf<1536> det;
  expansionSum(t1, t2, s12);
  expansionSum(s12, t3, det);
  return expansionSign(det);
}

}  // namespace

int incircle(const double a[2], const double b[2], const double c[2], const double d[2]) {
  const double adx = a[0] - d[0], ady = a[1] - d[1];
  const double bdx = b[0] - d[0], bdy = b[1] - d[1];
  const double cdx = c[0] - d[0], cdy = c[1] - d[1];
  const double bc1 = bdx * cdy, bc2 = cdx * bdy;
  const double ca1 = cdx * ady, ca2 = adx * cdy;
  const double ab1 = adx * bdy, ab2 = bdx * ady;
  const double alift = adx * adx + ady * ady;
  const double blift = bdx * bdx + bdy * bdy;
  const double clift = cdx * cdx + cdy * cdy;
  const double det = alift * (bc1 - bc2) + blift * (ca1 - ca2) + clift * (ab1 - ab2);
  const double permanent = (std::fabs(bc1) + std::fabs(bc2)) * alift +
                           (std::fabs(ca1) + std::fabs(ca2)) * blift +
                           (std::fabs(ab1) + std::fabs(ab2)) * clift;
  const double bound = kIncircleBound * permanent;
  if (permanent > kTinyPermanent) {
    if (det > bound) return 1;
    if (-det > bound) return -1;
  }
  return incircleExact(a, b, c, d);
}

/// The exact stage for the layered models' common degenerate cases. Four points on one plane
/// z = const: every row of the determinant has a zero z difference, so it is exactly 0. Three on
/// z = z0 and one (q) off it: with q moved to the last place (a swap flips the sign), the
/// determinant is (q.z - z0) times the 2D orientation of the other three, both signs exact. Two
/// and two on two planes: the height times the cross product of the two pairs' differences.
/// Anything else goes to the expansion arithmetic.
int orient3dUnfiltered(const double a[3], const double b[3], const double c[3], const double d[3]) {
  const bool ab = a[2] == b[2], ac = a[2] == c[2], ad = a[2] == d[2], bc = b[2] == c[2],
             bd = b[2] == d[2], cd = c[2] == d[2];
  const int equal = ab + ac + ad + bc + bd + cd;
  if (equal == 6) return 0;
  if (equal == 3) {
    const double* p[4] = {a, b, c, d};
    int odd = 3, sign = 1;
    if (ab && ac) odd = 3;
    else if (ab && ad) odd = 2;
    else if (ac && ad) odd = 1;
    else odd = 0;  // b, c, d share z
    if (odd != 3) std::swap(p[odd], p[3]), sign = -1;
    const int height = p[3][2] > p[0][2] ? 1 : -1;
    return sign * height * orient2d(p[0], p[1], p[2]);
  }
  if (equal == 2) {
    // Two disjoint pairs (two equal pairs sharing a point would make three): two on z0 (p, q),
    // two on z1 (r, s): the determinant is (z1 - z0) ((q - p) x (r - s)).
    // (a, c, b, d) is one swap from (a, b, c, d), (a, d, b, c) two.
    const double *p = a, *q = b, *r = c, *s = d;
    int sign = 1;
    if (ac) q = c, r = b, sign = -1;
    else if (ad) q = d, r = b, s = c;
    const int height = r[2] > p[2] ? 1 : -1;
    return sign * height * crossSign(p, q, r, s);
  }
  return orient3dExact(a, b, c, d);
}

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
  return orient3dUnfiltered(a, b, c, d);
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
