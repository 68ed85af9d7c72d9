#include "liver_fixture.h"

#include <catch2/catch.hpp>
#include <map>
#include <memory>

#include "test_support.h"
#include "tetlod/io/volume_io.h"

namespace tetlod::test {

const lod::VoxelMeshResult* liverVoxelMesh(std::array<int, 3> downsample) {
  static std::map<std::array<int, 3>, std::unique_ptr<lod::VoxelMeshResult>> cache;
  auto found = cache.find(downsample);
  if (found != cache.end()) return found->second.get();
  const std::string path = fetchedDataPath("liver.inr.gz");
  if (path.empty()) {
    WARN("data/liver.inr.gz not fetched (scripts/setup): skipped");
    return nullptr;
  }
  auto volume = io::readLabelVolume(path);
  REQUIRE(volume.isOk());
  lod::VoxelMesherOptions options;
  options.largest_component = true;
  options.downsample = downsample;
  auto voxels = lod::meshLabelVolume(*volume, {{255}, std::nullopt}, options);
  REQUIRE(voxels.isOk());
  auto& slot = cache[downsample];
  slot = std::make_unique<lod::VoxelMeshResult>(std::move(voxels).value());
  return slot.get();
}

}  // namespace tetlod::test
