// The bundled liver CT as a test fixture, meshed once per test process and downsampling.
#pragma once

#include <array>
#include <vector>

#include "tetlod/lod/simplify_layered.h"
#include "tetlod/lod/slab_mesh.h"
#include "tetlod/lod/voxel_mesher.h"

namespace tetlod::test {

/// The liver (label 255, largest component) meshed with block-majority `downsample`, read and
/// meshed once per process. nullptr, after a WARN saying the test is skipped, when
/// data/liver.inr.gz has not been fetched (scripts/setup); a failed read or mesh fails the test.
const lod::VoxelMeshResult* liverVoxelMesh(std::array<int, 3> downsample);

/// The liver at 12 x 12 x 5 simplified at 90 % in one build at a core spacing of 40 mm (no
/// budget search, the paper's slab count), without the boundary fitting and the sliver
/// smoothing: a level as the method builds it, for the tests of those two passes. Built once per
/// process; nullptr when the liver is not fetched (see liverVoxelMesh).
const lod::LayeredLevel* liverLevelAsBuilt();

/// The one-layer slabs of the liver at 12 x 12 x 5 for layers 9, 10 and 11, in order: they
/// conform on their two shared planes, as the input does. Empty when the liver is not fetched.
std::vector<lod::SlabMesh> liverOneLayerSlabs();

}  // namespace tetlod::test
