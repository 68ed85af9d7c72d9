// Robust geometric predicates: exact signs for float/double inputs.
// A floating-point filter answers almost every call; when its error bound cannot decide the sign,
// the determinant is evaluated exactly with floating-point expansion arithmetic, so the sign
// returned is always the sign of the exact determinant of the given (double) inputs.
#pragma once

namespace tetlod::lod {

/// Sign (+1, 0, -1) of det[b - a, c - a, d - a]: +1 when d lies on the side of the triangle
/// (a, b, c) that its counter-clockwise normal points to. This is TetMesh's positive orientation.
int orient3d(const double a[3], const double b[3], const double c[3], const double d[3]);

/// orient3d without its floating-point filter: the exact stage every undecided call takes (with
/// shortcuts for four points on one plane z = const, three of them on one, or two on each of
/// two). Same result
/// as orient3d, slower; for tests of the exact stage.
int orient3dUnfiltered(const double a[3], const double b[3], const double c[3], const double d[3]);

/// Sign (+1, 0, -1) of det[b - a, c - a] in the plane: +1 when (a, b, c) turn counter-clockwise.
int orient2d(const double a[2], const double b[2], const double c[2]);

/// Sign (+1, 0, -1) of the in-circle determinant: for (a, b, c) counter-clockwise, +1 when d lies
/// strictly inside the circle through a, b and c, 0 on it, -1 outside. The sign flips when
/// (a, b, c) is clockwise; for collinear (a, b, c) it is the side of the line d lies on.
int incircle(const double a[2], const double b[2], const double c[2], const double d[2]);

}  // namespace tetlod::lod
