// Internal: a slab mesh kept compressed in memory (the layered simplifier's store of layered
// slabs, which it reuses across the builds of its search).
//
// The layered slabs of one call cover the input several times over (every slab count and plane
// variant layers its own slabs, and at fine resolution most input planes are kept, so the slabs
// of one variant are about the input's size), and they are read only at the start of each build.
// Packed, a slab takes about a tenth of its size: the tets' and input vertices' indices are
// stored as differences from the previous index (small numbers for a mesh extracted in input
// order), every array is then deflated (zlib, fastest level). Unpacking gives back exactly the
// slab that was packed.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "tetlod/lod/slab_mesh.h"
#include "tetlod/lod/status.h"

namespace tetlod::lod::detail {

class PackedSlab {
 public:
  /// Packs `slab` (any contents; sizes must agree: 3 coordinates, 1 input vertex, 1 plane and
  /// 1 flag byte per vertex, 4 indices per tet). kInvalidArgument when they do not, kInternal
  /// when zlib fails.
  static StatusOr<PackedSlab> pack(const SlabMesh& slab);

  /// The slab as packed. kInternal when the data does not inflate to the recorded sizes.
  StatusOr<SlabMesh> unpack() const;

  size_t slabIndex() const { return header_.slab_index; }
  size_t bottomPlane() const { return header_.bottom_plane; }
  size_t topPlane() const { return header_.top_plane; }
  size_t vertexCount() const { return vertices_; }
  size_t tetCount() const { return tets_; }
  /// Bytes held (the compressed data).
  size_t packedBytes() const { return data_.size(); }
  /// Bytes of the arrays unpacked.
  size_t unpackedBytes() const { return raw_bytes_; }

 private:
  SlabMesh header_;  ///< the slab's planes and index, no vertex or tet (emptyLike)
  size_t vertices_ = 0, tets_ = 0;
  size_t raw_bytes_ = 0;
  std::vector<uint8_t> data_;
};

}  // namespace tetlod::lod::detail
