// Labels of the bundled brain atlases (data/mricron, fetched by scripts/setup) as test fixtures,
// meshed once per test process, label and downsampling.
#pragma once

#include <array>
#include <string>

#include "tetlod/lod/voxel_mesher.h"

namespace tetlod::test {

/// The voxels of `label` in data/mricron/`file` (largest component), meshed with block-majority
/// `downsample`. nullptr, after a WARN saying the test is skipped, when the atlas has not been
/// fetched; a failed read or mesh fails the test.
const lod::VoxelMeshResult* atlasVoxelMesh(const std::string& file, int label,
                                           std::array<int, 3> downsample);

}  // namespace tetlod::test
