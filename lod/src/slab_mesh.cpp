// SlabMesh helpers: extracting a slab of input layers and viewing it as a TetMesh.
#include "tetlod/lod/slab_mesh.h"

#include <string>

namespace tetlod::lod {

uint32_t SlabMesh::addVertex(const std::array<float, 3>& p, uint32_t plane, uint32_t input,
                             uint8_t flags) {
  const auto index = static_cast<uint32_t>(vertexCount());
  positions.insert(positions.end(), p.begin(), p.end());
  input_vertex.push_back(input);
  vertex_plane.push_back(plane);
  vertex_flags.push_back(flags);
  return index;
}

StatusOr<SlabMesh> extractSlab(const TetMesh& mesh, const LayeredModel& model,
                               const LayerSlab& slab, size_t slab_index) {
  const size_t layers = model.layerCount();
  if (slab.layer_count == 0 || slab.first_layer >= layers ||
      slab.layer_count > layers - slab.first_layer)
    return Status(StatusCode::kInvalidArgument,
                  "slab of layers " + std::to_string(slab.first_layer) + " .. " +
                      std::to_string(slab.first_layer + slab.layer_count) +
                      " lies outside the model's " + std::to_string(layers) + " layers");
  SlabMesh out;
  out.slab_index = slab_index;
  out.bottom_plane = slab.first_layer;
  out.top_plane = slab.first_layer + slab.layer_count;
  const size_t n = mesh.vertexCount();
  std::vector<uint32_t> remap(n, kNoInputVertex);
  std::vector<uint8_t> used(n, 0);
  size_t tet_count = 0;
  for (size_t t = 0; t < mesh.tetCount(); ++t) {
    const uint32_t layer = model.tetLayer(mesh, t);
    if (layer < slab.first_layer || layer >= slab.first_layer + slab.layer_count) continue;
    ++tet_count;
    for (int k = 0; k < 4; ++k) used[mesh.tets[4 * t + k]] = 1;
  }
  if (tet_count == 0)
    return Status(StatusCode::kInvalidArgument,
                  "slab of layers " + std::to_string(slab.first_layer) + " .. " +
                      std::to_string(slab.first_layer + slab.layer_count) + " holds no tet");
  bool have_bottom = false, have_top = false;
  for (size_t v = 0; v < n; ++v) {
    if (!used[v]) continue;
    remap[v] = out.addVertex(mesh.position(v), model.vertex_plane[v], static_cast<uint32_t>(v));
    if (!have_bottom && model.vertex_plane[v] == out.bottom_plane) {
      out.z_bottom = mesh.positions[3 * v + 2];
      have_bottom = true;
    }
    if (!have_top && model.vertex_plane[v] == out.top_plane) {
      out.z_top = mesh.positions[3 * v + 2];
      have_top = true;
    }
  }
  if (!have_bottom) out.z_bottom = static_cast<float>(model.planes[out.bottom_plane]);
  if (!have_top) out.z_top = static_cast<float>(model.planes[out.top_plane]);
  out.tets.reserve(4 * tet_count);
  for (size_t t = 0; t < mesh.tetCount(); ++t) {
    const uint32_t layer = model.tetLayer(mesh, t);
    if (layer < slab.first_layer || layer >= slab.first_layer + slab.layer_count) continue;
    for (int k = 0; k < 4; ++k) out.tets.push_back(remap[mesh.tets[4 * t + k]]);
  }
  return out;
}

SlabMesh emptyLike(const SlabMesh& slab) {
  SlabMesh out;
  out.slab_index = slab.slab_index;
  out.bottom_plane = slab.bottom_plane;
  out.top_plane = slab.top_plane;
  out.z_bottom = slab.z_bottom;
  out.z_top = slab.z_top;
  return out;
}

TetMesh toTetMesh(const SlabMesh& slab) {
  TetMesh mesh;
  mesh.positions = slab.positions;
  mesh.tets = slab.tets;
  return mesh;
}

}  // namespace tetlod::lod
