// Shared test checkers and small tet mesh builders.
#include "mesh_asserts.h"

#include <algorithm>
#include <catch2/catch.hpp>
#include <map>
#include <string>

namespace tetlod::test {

void requireValidTetMesh(const lod::TetMesh& mesh) {
  const lod::MeshReport report = lod::checkTetMesh(mesh);
  if (report.valid()) {
    SUCCEED("mesh is valid");
    return;
  }
  std::string message = "invalid tet mesh (" + std::to_string(report.vertices) + " vertices, " +
                        std::to_string(report.tets) + " tets):";
  for (const std::string& problem : report.problems()) message += "\n  - " + problem;
  FAIL(message);
}

lod::TetMesh cubeCellsMesh(const std::vector<std::array<int, 3>>& cells) {
  lod::TetMesh mesh;
  std::map<std::array<int, 3>, uint32_t> index;
  auto vertex = [&](int x, int y, int z) {
    const std::array<int, 3> key{x, y, z};
    auto it = index.find(key);
    if (it != index.end()) return it->second;
    const auto id = static_cast<uint32_t>(index.size());
    index.emplace(key, id);
    mesh.positions.insert(mesh.positions.end(),
                          {static_cast<float>(x), static_cast<float>(y), static_cast<float>(z)});
    return id;
  };
  // Path simplices 000 -> e_a -> e_a + e_b -> 111 for the 6 permutations (a, b, c);
  // det[e_a, e_b, e_c] is the permutation's sign, so odd ones swap the middle two vertices.
  const int perms[6][3] = {{0, 1, 2}, {1, 2, 0}, {2, 0, 1}, {0, 2, 1}, {2, 1, 0}, {1, 0, 2}};
  for (const auto& cell : cells) {
    for (int p = 0; p < 6; ++p) {
      std::array<int, 3> c0{0, 0, 0}, c1 = c0, c2 = c0, c3{1, 1, 1};
      c1[perms[p][0]] = 1;
      c2 = c1;
      c2[perms[p][1]] = 1;
      const std::array<int, 3>* corners[4] = {&c0, &c1, &c2, &c3};
      if (p >= 3) std::swap(corners[1], corners[2]);
      for (const auto* c : corners)
        mesh.tets.push_back(vertex(cell[0] + (*c)[0], cell[1] + (*c)[1], cell[2] + (*c)[2]));
    }
  }
  return mesh;
}

lod::TetMesh unitCubeMesh(int n) {
  // Built directly on the (n+1)^3 grid: the map-based builder is too slow for big benchmarks.
  lod::TetMesh mesh;
  const size_t side = static_cast<size_t>(n) + 1;
  mesh.positions.reserve(3 * side * side * side);
  for (size_t z = 0; z < side; ++z)
    for (size_t y = 0; y < side; ++y)
      for (size_t x = 0; x < side; ++x)
        mesh.positions.insert(mesh.positions.end(), {float(x), float(y), float(z)});
  auto id = [&](size_t x, size_t y, size_t z) { return uint32_t((z * side + y) * side + x); };
  const int perms[6][3] = {{0, 1, 2}, {1, 2, 0}, {2, 0, 1}, {0, 2, 1}, {2, 1, 0}, {1, 0, 2}};
  mesh.tets.reserve(24 * size_t(n) * n * n);
  for (size_t z = 0; z < size_t(n); ++z)
    for (size_t y = 0; y < size_t(n); ++y)
      for (size_t x = 0; x < size_t(n); ++x)
        for (int p = 0; p < 6; ++p) {
          size_t c[4][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}, {1, 1, 1}};
          c[1][perms[p][0]] = 1;
          c[2][perms[p][0]] = 1;
          c[2][perms[p][1]] = 1;
          int order[4] = {0, 1, 2, 3};
          if (p >= 3) std::swap(order[1], order[2]);
          for (int k : order) mesh.tets.push_back(id(x + c[k][0], y + c[k][1], z + c[k][2]));
        }
  return mesh;
}

lod::TetMesh singleTet() {
  lod::TetMesh mesh;
  mesh.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
  mesh.tets = {0, 1, 2, 3};
  return mesh;
}

}  // namespace tetlod::test
