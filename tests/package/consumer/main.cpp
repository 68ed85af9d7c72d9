// Meshes a 3x3x3 block of voxels with the installed library and checks the result.
#include <cstdio>

#include "tetlod/lod/mesh_check.h"
#include "tetlod/lod/voxel_mesher.h"

int main() {
  tetlod::lod::VoxelMask mask;
  mask.dims = {5, 5, 5};
  mask.inside.assign(mask.voxelCount(), 0);
  for (int k = 1; k < 4; ++k)
    for (int j = 1; j < 4; ++j)
      for (int i = 1; i < 4; ++i) mask.inside[mask.index(i, j, k)] = 1;
  auto result = tetlod::lod::meshVoxels(mask, {});
  if (!result) {
    std::printf("%s\n", result.status().toString().c_str());
    return 1;
  }
  tetlod::lod::MeshReport report = tetlod::lod::checkTetMesh(result->mesh);
  std::printf("%zu tets, valid %d\n", result->mesh.tetCount(), int(report.valid()));
  return result->mesh.tetCount() == 162 && report.valid() ? 0 : 1;
}
