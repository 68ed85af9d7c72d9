// Internal: small exact-aware 2D helpers shared by the in-plane steps (contour thinning, plane
// coarsening).
#pragma once

#include <cmath>

#include "tetlod/lod/predicates.h"

namespace tetlod::lod::detail {

/// Distance of p to the closed segment a-b in (x, y); exactly 0 for a point of the segment
/// (exact orient2d), so collinear points cost nothing.
inline double segmentDistance2d(const double a[2], const double b[2], const double p[2]) {
  const double dx = b[0] - a[0], dy = b[1] - a[1];
  const double len2 = dx * dx + dy * dy;
  const double px = p[0] - a[0], py = p[1] - a[1];
  if (len2 <= 0) return std::hypot(px, py);
  const double t = (px * dx + py * dy) / len2;
  if (t <= 0) return std::hypot(px, py);
  if (t >= 1) return std::hypot(p[0] - b[0], p[1] - b[1]);
  if (orient2d(a, b, p) == 0) return 0.0;
  return std::fabs(px * dy - py * dx) / std::sqrt(len2);
}

}  // namespace tetlod::lod::detail
