#include "atlas_fixture.h"

#include <catch2/catch.hpp>
#include <map>
#include <memory>
#include <tuple>

#include "test_support.h"
#include "tetlod/io/volume_io.h"

namespace tetlod::test {

const lod::VoxelMeshResult* atlasVoxelMesh(const std::string& file, int label,
                                           std::array<int, 3> downsample) {
  using Key = std::tuple<std::string, int, std::array<int, 3>>;
  static std::map<Key, std::unique_ptr<lod::VoxelMeshResult>> cache;
  const Key key{file, label, downsample};
  auto found = cache.find(key);
  if (found != cache.end()) return found->second.get();
  const std::string path = fetchedDataPath("mricron/" + file);
  if (path.empty()) {
    WARN("data/mricron/" + file + " not fetched (scripts/setup): skipped");
    return nullptr;
  }
  auto volume = io::readLabelVolume(path);
  REQUIRE(volume.isOk());
  lod::VoxelMesherOptions options;
  options.largest_component = true;
  options.downsample = downsample;
  auto voxels = lod::meshLabelVolume(*volume, {{double(label)}, std::nullopt}, options);
  REQUIRE(voxels.isOk());
  auto& slot = cache[key];
  slot = std::make_unique<lod::VoxelMeshResult>(std::move(voxels).value());
  return slot.get();
}

}  // namespace tetlod::test
