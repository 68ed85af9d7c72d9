// The bundled liver CT as a test fixture, meshed once per test process and downsampling.
#pragma once

#include <array>

#include "tetlod/lod/voxel_mesher.h"

namespace tetlod::test {

/// The liver (label 255, largest component) meshed with block-majority `downsample`, read and
/// meshed once per process. nullptr, after a WARN saying the test is skipped, when
/// data/liver.inr.gz has not been fetched (scripts/setup); a failed read or mesh fails the test.
const lod::VoxelMeshResult* liverVoxelMesh(std::array<int, 3> downsample);

}  // namespace tetlod::test
