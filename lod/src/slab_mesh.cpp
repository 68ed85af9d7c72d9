// SlabMesh helpers: extracting a slab of input layers and viewing it as a TetMesh.
#include "tetlod/lod/slab_mesh.h"

#include <algorithm>
#include <string>
#include <vector>

#include "union_find.h"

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

namespace {

// extractSlab, or with `sections` extractSlabSections: the vertices the same, the tets all or
// those with a face on a kept plane (and the parts over all of them).
StatusOr<SlabMesh> extract(const TetMesh& mesh, const LayeredModel& model, const LayerSlab& slab,
                           size_t slab_index, SlabSections* sections) {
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
  const size_t vertices = size_t(std::count(used.begin(), used.end(), uint8_t(1)));
  out.positions.reserve(3 * vertices);
  out.input_vertex.reserve(vertices);
  out.vertex_plane.reserve(vertices);
  out.vertex_flags.reserve(vertices);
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
  std::vector<uint8_t>().swap(used);
  if (!have_bottom) out.z_bottom = static_cast<float>(model.planes[out.bottom_plane]);
  if (!have_top) out.z_top = static_cast<float>(model.planes[out.top_plane]);
  if (sections == nullptr) {
    out.tets.reserve(4 * tet_count);
    for (size_t t = 0; t < mesh.tetCount(); ++t) {
      const uint32_t layer = model.tetLayer(mesh, t);
      if (layer < slab.first_layer || layer >= slab.first_layer + slab.layer_count) continue;
      for (int k = 0; k < 4; ++k) out.tets.push_back(remap[mesh.tets[4 * t + k]]);
    }
    return out;
  }
  // The parts by union-find, each root its part's least vertex (whatever the order of joins).
  detail::LeastRootSets parts(out.vertexCount());
  const uint32_t plane_of[2] = {uint32_t(out.bottom_plane), uint32_t(out.top_plane)};
  for (size_t t = 0; t < mesh.tetCount(); ++t) {
    const uint32_t layer = model.tetLayer(mesh, t);
    if (layer < slab.first_layer || layer >= slab.first_layer + slab.layer_count) continue;
    uint32_t q[4];
    int on[2] = {0, 0};
    for (int k = 0; k < 4; ++k) {
      q[k] = remap[mesh.tets[4 * t + k]];
      for (int s = 0; s < 2; ++s) on[s] += out.vertex_plane[q[k]] == plane_of[s];
    }
    for (int k = 1; k < 4; ++k) parts.join(q[0], q[k]);
    if (on[0] >= 3 || on[1] >= 3) out.tets.insert(out.tets.end(), q, q + 4);
  }
  for (uint32_t v = 0; v < uint32_t(parts.parent.size()); ++v) parts.parent[v] = parts.find(v);
  sections->parts = std::move(parts.parent);
  out.tets.shrink_to_fit();
  sections->tets = tet_count;
  return out;
}

}  // namespace

StatusOr<SlabMesh> extractSlab(const TetMesh& mesh, const LayeredModel& model,
                               const LayerSlab& slab, size_t slab_index) {
  return extract(mesh, model, slab, slab_index, nullptr);
}

StatusOr<SlabSections> extractSlabSections(const TetMesh& mesh, const LayeredModel& model,
                                           const LayerSlab& slab, size_t slab_index) {
  SlabSections sections;
  auto slab_mesh = extract(mesh, model, slab, slab_index, &sections);
  if (!slab_mesh) return slab_mesh.status();
  sections.slab = std::move(*slab_mesh);
  return sections;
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
