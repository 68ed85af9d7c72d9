// Internal: the one hexahedron split every tetlod construction uses (voxel mesher, hexahedral
// core). Conformity between neighbouring voxels, core cells and slabs depends on all of them
// using exactly this table, so it lives here once.
#pragma once

#include <cstdint>
#include <sstream>
#include <string>

namespace tetlod::lod::detail {

/// The 6 positive tets of the unit cube (Kuhn/Freudenthal split around the diagonal 0-7), as
/// corner numbers dx + 2dy + 4dz. Each follows a path 0 -> e_a -> e_a + e_b -> 7 along a
/// permutation (a, b, c) of the axes; det[e_a, e_b, e_c] is the permutation's sign, so the odd
/// ones swap their last two vertices. Every face is cut along the diagonal through corner 0's
/// side ((0,0)-(1,1) in its plane), so any two cubes of one grid agree on a shared face.
constexpr uint8_t kCubeTets[6][4] = {
    {0, 1, 3, 7},  // x, y, z (even)
    {0, 2, 6, 7},  // y, z, x (even)
    {0, 4, 5, 7},  // z, x, y (even)
    {0, 1, 7, 5},  // x, z, y (odd)
    {0, 2, 7, 3},  // y, x, z (odd)
    {0, 4, 7, 6},  // z, y, x (odd)
};

/// A number for a message, with up to 10 significant digits ("0.6171875", "1e-300").
inline std::string formatNumber(double x) {
  std::ostringstream out;
  out.precision(10);
  out << x;
  return out.str();
}

}  // namespace tetlod::lod::detail
