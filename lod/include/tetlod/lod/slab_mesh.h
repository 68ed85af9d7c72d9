// One slab of a level under construction by the layered simplifier (Hong, Yan, Shi 2000,
// section 3: "fetch M layers, output one layer"): the tets of M consecutive input layers, then,
// step by step, the simplified tets between the slab's two kept planes.
//
// Every step of the layered simplifier (surface_simplification, hole_filling,
// plane_conformity) reads and writes this one plain struct, so a slab can be built alone (and in
// parallel) and the slabs are joined only at the end (plane_conformity.h).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

#include "tetlod/lod/layer_grouping.h"
#include "tetlod/lod/layered_model.h"
#include "tetlod/lod/status.h"
#include "tetlod/lod/tet_mesh.h"

namespace tetlod::lod {

/// SlabMesh::input_vertex of a vertex the simplifier created (core grid point, overlay point).
inline constexpr uint32_t kNoInputVertex = UINT32_MAX;

/// SlabMesh::vertex_flags bits.
enum SlabVertexFlag : uint8_t {
  /// A vertex of the hexahedral core (an arris end): later steps must not move or remove it.
  kSlabVertexCore = 1,
  /// A vertex no later step may remove (for example a sharp corner kept by contour thinning).
  kSlabVertexLocked = 2,
};

/// The bits of a coordinate as a key, with -0 and +0 the same. Vertices of different slabs (and
/// of an overlay) are the same point when their plane and the keys of their x and y are equal:
/// exact float equality, never a tolerance.
inline uint32_t coordinateBits(float f) {
  if (f == 0.0f) f = 0.0f;
  uint32_t bits = 0;
  std::memcpy(&bits, &f, sizeof bits);
  return bits;
}

/// The tets of one slab and their own vertices.
///
/// Invariants once a slab is simplified (after removeIntermediateVertices): every vertex has
/// z == z_bottom or z == z_top exactly (float equality), every tet has vertices on both planes
/// and is positively oriented (orient3d > 0, TetMesh's convention), and the tets form a
/// conforming mesh whose boundary is closed and manifold (checkTetMesh(toTetMesh(slab)) valid).
/// Before that the slab holds input tets, vertices on the input planes between its two.
struct SlabMesh {
  size_t slab_index = 0;    ///< position in LayerGrouping::slab_list
  size_t bottom_plane = 0;  ///< input plane index of the bottom kept plane
  size_t top_plane = 0;     ///< input plane index of the top kept plane
  float z_bottom = 0;       ///< z of every bottom vertex once simplified
  float z_top = 0;          ///< z of every top vertex once simplified
  std::vector<float> positions;  ///< xyz per vertex
  std::vector<uint32_t> tets;    ///< 4 vertex indices per tet
  /// Per vertex: its index in the input mesh, or kNoInputVertex for a vertex made here.
  std::vector<uint32_t> input_vertex;
  /// Per vertex: the input plane it lies on (LayeredModel::planes index).
  std::vector<uint32_t> vertex_plane;
  /// Per vertex: SlabVertexFlag bits.
  std::vector<uint8_t> vertex_flags;

  size_t vertexCount() const { return positions.size() / 3; }
  size_t tetCount() const { return tets.size() / 4; }
  std::array<float, 3> position(size_t v) const {
    return {positions[3 * v], positions[3 * v + 1], positions[3 * v + 2]};
  }
  /// Appends a vertex and returns its index.
  uint32_t addVertex(const std::array<float, 3>& p, uint32_t plane, uint32_t input = kNoInputVertex,
                     uint8_t flags = 0);
};

/// The input tets of `slab` (layers [first_layer, first_layer + layer_count)) with the vertices
/// they use, renumbered in increasing input index; z_bottom / z_top are the float z of the first
/// vertex found on the bottom / top plane (the voxel mesher's planes are flat).
/// Preconditions: `model` is analyzeLayeredModel(mesh). kInvalidArgument when the slab lies
/// outside the model's layers or holds no tet.
StatusOr<SlabMesh> extractSlab(const TetMesh& mesh, const LayeredModel& model,
                               const LayerSlab& slab, size_t slab_index = 0);

/// What buildSlabFromSections reads of a slab, without the rest of its tets: the slab as
/// extractSlab gives it (the same vertices, numbering and z), but of its tets only those with a
/// face on its bottom or top plane (in the same order), with
/// - `parts`: per vertex, the least vertex of its part (vertex-connected over all the slab's
///   tets), and
/// - `tets`: the number of tets of the whole slab.
/// A slab built from its sections needs no more (the slab held whole is several times this).
/// Errors as extractSlab's.
struct SlabSections {
  SlabMesh slab;
  std::vector<uint32_t> parts;
  size_t tets = 0;
};
StatusOr<SlabSections> extractSlabSections(const TetMesh& mesh, const LayeredModel& model,
                                           const LayerSlab& slab, size_t slab_index = 0);

/// A slab with the index, planes and z of `slab`, and no vertices or tets
/// (for steps that rebuild a slab).
SlabMesh emptyLike(const SlabMesh& slab);

/// A copy of the slab's vertices and tets as a TetMesh (labels empty), for checkTetMesh and the
/// core classification.
TetMesh toTetMesh(const SlabMesh& slab);

}  // namespace tetlod::lod
