// See packed_slab.h.
#include "packed_slab.h"

#include <zlib.h>

#include <cstring>
#include <string>

namespace tetlod::lod::detail {

namespace {

// Index i as the zigzag-coded difference from the one before it (wraps modulo 2^32, so any
// values round-trip).
void putDeltas(const std::vector<uint32_t>& values, std::vector<uint8_t>& out) {
  uint32_t prev = 0;
  const size_t at = out.size();
  out.resize(at + 4 * values.size());
  uint8_t* p = out.data() + at;
  for (uint32_t v : values) {
    const int32_t d = static_cast<int32_t>(v - prev);
    const uint32_t z = (static_cast<uint32_t>(d) << 1) ^ static_cast<uint32_t>(d >> 31);
    std::memcpy(p, &z, 4);
    p += 4;
    prev = v;
  }
}

void getDeltas(const uint8_t*& p, size_t n, std::vector<uint32_t>& values) {
  values.resize(n);
  uint32_t prev = 0;
  for (size_t i = 0; i < n; ++i) {
    uint32_t z;
    std::memcpy(&z, p, 4);
    p += 4;
    const uint32_t d = (z >> 1) ^ (0u - (z & 1u));
    prev += d;
    values[i] = prev;
  }
}

template <typename T>
void putRaw(const std::vector<T>& values, std::vector<uint8_t>& out) {
  const size_t at = out.size();
  out.resize(at + sizeof(T) * values.size());
  if (!values.empty()) std::memcpy(out.data() + at, values.data(), sizeof(T) * values.size());
}

template <typename T>
void getRaw(const uint8_t*& p, size_t n, std::vector<T>& values) {
  values.resize(n);
  if (n > 0) std::memcpy(values.data(), p, sizeof(T) * n);
  p += sizeof(T) * n;
}

}  // namespace

StatusOr<PackedSlab> PackedSlab::pack(const SlabMesh& slab) {
  const size_t n = slab.positions.size() / 3;
  if (slab.positions.size() != 3 * n || slab.input_vertex.size() != n ||
      slab.vertex_plane.size() != n || slab.vertex_flags.size() != n || slab.tets.size() % 4 != 0)
    return Status(StatusCode::kInvalidArgument,
                  "PackedSlab: the slab's per-vertex arrays or its tet list have the wrong size");
  std::vector<uint8_t> raw;
  raw.reserve(21 * n + 4 * slab.tets.size());
  putRaw(slab.positions, raw);
  putDeltas(slab.tets, raw);
  putDeltas(slab.input_vertex, raw);
  putDeltas(slab.vertex_plane, raw);
  putRaw(slab.vertex_flags, raw);
  PackedSlab out;
  out.header_ = emptyLike(slab);
  out.vertices_ = n;
  out.tets_ = slab.tets.size() / 4;
  out.raw_bytes_ = raw.size();
  uLongf size = compressBound(static_cast<uLong>(raw.size()));
  out.data_.resize(size);
  const int rc = compress2(out.data_.data(), &size, raw.data(), static_cast<uLong>(raw.size()),
                           Z_BEST_SPEED);
  if (rc != Z_OK)
    return Status(StatusCode::kInternal, "PackedSlab: zlib compress2 failed (" +
                                             std::to_string(rc) + ")");
  out.data_.resize(size);
  out.data_.shrink_to_fit();
  return out;
}

StatusOr<SlabMesh> PackedSlab::unpack() const {
  std::vector<uint8_t> raw(raw_bytes_);
  uLongf size = static_cast<uLongf>(raw.size());
  const int rc = uncompress(raw.data(), &size, data_.data(), static_cast<uLong>(data_.size()));
  if (rc != Z_OK || size != raw.size())
    return Status(StatusCode::kInternal, "PackedSlab: the packed slab does not inflate to its " +
                                             std::to_string(raw_bytes_) + " bytes (zlib " +
                                             std::to_string(rc) + ")");
  SlabMesh slab = header_;
  const uint8_t* p = raw.data();
  getRaw(p, 3 * vertices_, slab.positions);
  getDeltas(p, 4 * tets_, slab.tets);
  getDeltas(p, vertices_, slab.input_vertex);
  getDeltas(p, vertices_, slab.vertex_plane);
  getRaw(p, vertices_, slab.vertex_flags);
  return slab;
}

}  // namespace tetlod::lod::detail
