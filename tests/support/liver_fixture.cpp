#include "liver_fixture.h"

#include <catch2/catch.hpp>
#include <map>
#include <memory>

#include "test_support.h"
#include "tetlod/lod/layered_model.h"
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

const lod::LayeredLevel* liverLevelAsBuilt() {
  static std::unique_ptr<lod::LayeredLevel> level;
  if (level) return level.get();
  const lod::VoxelMeshResult* liver = liverVoxelMesh({12, 12, 5});
  if (!liver) return nullptr;
  lod::LayeredSimplifyOptions options{0.9};
  options.fixed_scale = 40.0;
  options.extra_slabs = 0;
  options.fit_boundary = false;
  options.smooth_slivers = false;
  auto built = lod::simplifyLayered(liver->mesh, options);
  INFO(built.status().toString());
  REQUIRE(built.isOk());
  level = std::make_unique<lod::LayeredLevel>(std::move(built).value());
  return level.get();
}

std::vector<lod::SlabMesh> liverOneLayerSlabs() {
  const lod::VoxelMeshResult* liver = liverVoxelMesh({12, 12, 5});
  if (!liver) return {};
  auto model = lod::analyzeLayeredModel(liver->mesh);
  REQUIRE(model.isOk());
  std::vector<lod::SlabMesh> slabs;
  for (size_t layer = 9; layer < 12; ++layer) {
    lod::LayerSlab one;
    one.first_layer = layer;
    one.layer_count = 1;
    one.input_tets = model->tets_per_layer[layer];
    auto slab = lod::extractSlab(liver->mesh, *model, one, slabs.size());
    REQUIRE(slab.isOk());
    slabs.push_back(std::move(*slab));
  }
  return slabs;
}

}  // namespace tetlod::test
