// Shared test checkers and small tet mesh builders (used by the tests of every module).
#pragma once

#include <array>
#include <vector>

#include "tetlod/lod/mesh_check.h"
#include "tetlod/lod/tet_mesh.h"

namespace tetlod::test {

/// Runs checkTetMesh and fails the current Catch2 test, listing report.problems(), when the mesh
/// is not valid.
void requireValidTetMesh(const lod::TetMesh& mesh);

/// The n x n x n block of unit cubes [0, n]^3, 6 positive tets per cube (Freudenthal split along
/// each cube's (0,0,0)-(1,1,1) diagonal), vertices shared. n >= 1.
lod::TetMesh unitCubeMesh(int n);

/// The tet (0,0,0), (1,0,0), (0,1,0), (0,0,1), positively oriented.
lod::TetMesh singleTet();

/// Unit cubes at the given integer cells (cell (i,j,k) spans [i,i+1] x [j,j+1] x [k,k+1]), split
/// like unitCubeMesh, with vertices shared between cells that touch.
lod::TetMesh cubeCellsMesh(const std::vector<std::array<int, 3>>& cells);

}  // namespace tetlod::test
