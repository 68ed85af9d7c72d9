// Shared fixtures of the tet mesh format tests (tests/io/*_io_test.cpp): random meshes for
// bit-exact round trips, a small two-tet mesh, tet volumes and label statistics, and the checks
// that a mesh read back is the one written or the two-box mesh of tests/data/meshes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>

#include "tetlod/lod/tet_mesh.h"

namespace tetlod::test {

/// Signed volume of tet `t` of `m`, in double precision (positive for a positively oriented tet).
double signedTetVolume(const lod::TetMesh& m, size_t t);

/// Number of tets per label (empty when the mesh has no labels).
std::map<int32_t, size_t> labelCounts(const lod::TetMesh& m);

/// Total unsigned tet volume per label; the mesh must have labels.
std::map<int32_t, double> volumeByLabel(const lod::TetMesh& m);

/// Requires the two unit cubes of tests/data/meshes/make_gmsh_vtk.sh, which every reader must
/// find alike: `vertices` vertices, `tets` positive tets of total volume 2, vertex 0 at
/// (0, 0, 1), and labels 5 and 9 on half of the tets each.
void requireTwoBoxes(const lod::TetMesh& m, size_t vertices, size_t tets);

/// A seeded random mesh for bit-exact round trips (not valid geometry): `nv` >= 1 vertices whose
/// coordinates are random finite float bit patterns of every magnitude, so that the shortest
/// text form is exercised, the first four coordinates replaced (when nv >= 2) by 1e-42
/// (subnormal), -0, 0.1 and `fourth`; `nt` tets on random vertices, labelled uniformly in
/// [label_min, label_max] when `labels` is set.
lod::TetMesh randomBitsMesh(uint32_t seed, size_t nv, size_t nt, bool labels, float fourth,
                            int32_t label_min, int32_t label_max);

/// Requires the same positions bit for bit, the same tets and the same labels.
void requireSameBits(const lod::TetMesh& a, const lod::TetMesh& b);

/// Two tets sharing a face, labels 3 and 4; the fifth vertex (1.5, 1.25, 1) is not on the grid.
lod::TetMesh tinyMesh();

}  // namespace tetlod::test
