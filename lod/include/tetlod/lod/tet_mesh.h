// TetMesh and TriangleMesh: the plain data every tetlod module exchanges.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace tetlod::lod {

/// A tetrahedral mesh as flat arrays, in millimetres.
///
/// Invariants of a *valid* mesh (checked by checkTetMesh, not by the type):
/// - positions.size() == 3 * vertexCount(); every coordinate finite.
/// - tets.size() == 4 * tetCount(); every index < vertexCount(); the 4 indices of a tet distinct.
/// - every tet positively oriented: orient3d(p0, p1, p2, p3) > 0, i.e. p3 lies on the side of
///   the triangle (p0, p1, p2) that its counter-clockwise normal points to
///   (det[p1-p0, p2-p0, p3-p0] > 0).
/// - every face shared by at most two tets; every vertex referenced by a tet.
struct TetMesh {
  /// x, y, z of vertex i at [3i, 3i+1, 3i+2].
  std::vector<float> positions;
  /// Vertex indices of tet t at [4t, 4t+4).
  std::vector<uint32_t> tets;
  /// Optional region id per tet (Gmsh physical tag, MEDIT reference, label value): either empty
  /// or exactly tetCount() entries.
  std::vector<int32_t> tet_labels;

  size_t vertexCount() const { return positions.size() / 3; }
  size_t tetCount() const { return tets.size() / 4; }
  std::array<float, 3> position(size_t v) const {
    return {positions[3 * v], positions[3 * v + 1], positions[3 * v + 2]};
  }
};

/// A triangle surface mesh as flat arrays, in millimetres.
///
/// Invariants of a closed surface accepted by the voxelizer: finite coordinates, indices in
/// range, triangles counter-clockwise seen from outside (outward normals). Orientation is not
/// required by the voxelizer's inside test, which uses the winding of the whole surface.
struct TriangleMesh {
  /// x, y, z of vertex i at [3i, 3i+1, 3i+2].
  std::vector<float> positions;
  /// Vertex indices of triangle t at [3t, 3t+3).
  std::vector<uint32_t> triangles;

  size_t vertexCount() const { return positions.size() / 3; }
  size_t triangleCount() const { return triangles.size() / 3; }
};

}  // namespace tetlod::lod
