// Internal: the exact-region closest point on a triangle, shared by the surface distance and the
// boundary fitting.
#pragma once

namespace tetlod::lod::detail {

/// Closest point to p on the triangle given as 9 doubles (a, b, c), by the Voronoi region of p;
/// a (nearly) flat triangle is treated as its three edges.
void closestPointOnTriangle(const double p[3], const double* tri, double out[3]);

}  // namespace tetlod::lod::detail
