// Internal: a hash table from a face (three vertex indices) to the tets on it, for the slab
// quality pass (slab_quality.cpp) and the hole filling's tet components (hole_filling.cpp); and
// a table of face ids whose keys live in the caller's face list (the collapse engines' face
// index, tet_collapse.h).
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

namespace tetlod::lod::detail {

using FaceKey = std::array<uint32_t, 3>;

/// The home slot of a face key in a power-of-two table of 2^(64 - shift) slots.
inline size_t faceSlot(const FaceKey& key, int shift) {
  uint64_t h = key[0];
  h = h * 0x9E3779B97F4A7C15ull ^ key[1];
  h = h * 0x9E3779B97F4A7C15ull ^ key[2];
  return size_t(((h ^ (h >> 29)) * 0x9E3779B97F4A7C15ull) >> shift);
}

/// The tets on each face (at most two; kNone for a free side), by the face's sorted vertices:
/// open addressing with linear probing in a power-of-two table, kept at most half full, and
/// backward-shift deletion (no tombstones). A table may be let fill further (`max_load_eighths`:
/// 6 is three quarters) where memory counts more than the probes. The slab quality pass looks faces
/// up far more often than it changes them, and a node-based map spent most of that pass in its
/// buckets. A key's first entry may not be kNone (that marks an empty slot).
class FaceTable {
 public:
  static constexpr uint32_t kNone = UINT32_MAX;
  using Value = std::array<uint32_t, 2>;
  explicit FaceTable(unsigned max_load_eighths = 4) : load_eighths_(max_load_eighths) {}
  size_t size() const { return size_; }
  void reserve(size_t faces) {
    size_t capacity = 16;
    while (capacity * load_eighths_ < 8 * faces) capacity *= 2;
    if (capacity > slots_.size()) rehash(capacity);
  }
  Value* find(const FaceKey& key) {
    if (slots_.empty()) return nullptr;
    for (size_t i = home(key);; i = (i + 1) & mask_) {
      Slot& s = slots_[i];
      if (s.key[0] == kNone) return nullptr;
      if (s.key == key) return &s.value;
    }
  }
  const Value* find(const FaceKey& key) const { return const_cast<FaceTable*>(this)->find(key); }
  bool contains(const FaceKey& key) const { return find(key) != nullptr; }
  /// The value of `key`, inserted as `value` when absent; the flag says whether it was.
  std::pair<Value*, bool> tryEmplace(const FaceKey& key, const Value& value) {
    if (8 * (size_ + 1) > load_eighths_ * slots_.size())
      rehash(std::max<size_t>(16, 2 * slots_.size()));
    for (size_t i = home(key);; i = (i + 1) & mask_) {
      Slot& s = slots_[i];
      if (s.key[0] == kNone) {
        s.key = key;
        s.value = value;
        ++size_;
        return {&s.value, true};
      }
      if (s.key == key) return {&s.value, false};
    }
  }
  /// Removes `key`, which must be present.
  void erase(const FaceKey& key) {
    size_t i = home(key);
    while (slots_[i].key != key) i = (i + 1) & mask_;
    // Backward shift: move each later entry of the run into the hole when its home allows.
    for (size_t j = (i + 1) & mask_;; j = (j + 1) & mask_) {
      Slot& s = slots_[j];
      if (s.key[0] == kNone) break;
      const size_t h = home(s.key);
      // s may fill the hole at i when i lies cyclically in [h, j).
      if (((j - h) & mask_) >= ((j - i) & mask_)) {
        slots_[i] = s;
        i = j;
      }
    }
    slots_[i].key[0] = kNone;
    --size_;
  }

 private:
  struct Slot {
    FaceKey key{kNone, kNone, kNone};
    Value value{kNone, kNone};
  };
  size_t home(const FaceKey& key) const { return faceSlot(key, shift_); }
  void rehash(size_t capacity) {
    std::vector<Slot> old = std::move(slots_);
    slots_.assign(capacity, Slot{});
    mask_ = capacity - 1;
    shift_ = 64;
    for (size_t c = capacity; c > 1; c >>= 1) --shift_;
    size_ = 0;
    for (const Slot& s : old)
      if (s.key[0] != kNone) *tryEmplace(s.key, s.value).first = s.value;
  }
  std::vector<Slot> slots_;
  size_t load_eighths_ = 4;
  size_t mask_ = 0, size_ = 0;
  int shift_ = 64;
};

/// Ids of faces by their sorted vertices, for faces kept in a caller's list that never changes
/// an entry once made (ids are not reused): open addressing with linear probing over the ids
/// alone (4 bytes a slot; a slot's key is its face's sorted vertices, read from the list), at
/// most three quarters full, backward-shift deletion. put() gives a key its newest id.
class FaceIdTable {
 public:
  static constexpr uint32_t kNone = UINT32_MAX;
  using Faces = std::vector<FaceKey>;
  /// Empty, with room for `faces` entries before it grows.
  void reset(size_t faces) {
    size_t capacity = 16;
    while (capacity * 6 < 8 * faces) capacity *= 2;
    resize(capacity);
    size_ = 0;
  }
  /// The id stored for `key` (sorted), or kNone.
  uint32_t find(const FaceKey& key, const Faces& faces) const {
    if (slots_.empty()) return kNone;
    for (size_t i = home(key);; i = (i + 1) & mask_) {
      const uint32_t id = slots_[i];
      if (id == kNone) return kNone;
      if (sorted(faces[id]) == key) return id;
    }
  }
  /// Stores `id` (whose face in `faces` has the sorted vertices `key`), replacing the id of an
  /// equal key.
  void put(const FaceKey& key, uint32_t id, const Faces& faces) {
    if (8 * (size_ + 1) > 6 * slots_.size()) grow(faces);
    for (size_t i = home(key);; i = (i + 1) & mask_) {
      uint32_t& slot = slots_[i];
      if (slot == kNone) {
        slot = id;
        ++size_;
        return;
      }
      if (sorted(faces[slot]) == key) {
        slot = id;
        return;
      }
    }
  }
  /// Removes `key`, which must be present.
  void erase(const FaceKey& key, const Faces& faces) {
    size_t i = home(key);
    while (sorted(faces[slots_[i]]) != key) i = (i + 1) & mask_;
    for (size_t j = (i + 1) & mask_;; j = (j + 1) & mask_) {
      const uint32_t id = slots_[j];
      if (id == kNone) break;
      const size_t h = home(sorted(faces[id]));
      if (((j - h) & mask_) >= ((j - i) & mask_)) {
        slots_[i] = id;
        i = j;
      }
    }
    slots_[i] = kNone;
    --size_;
  }

 private:
  static FaceKey sorted(FaceKey f) {
    if (f[0] > f[1]) std::swap(f[0], f[1]);
    if (f[1] > f[2]) std::swap(f[1], f[2]);
    if (f[0] > f[1]) std::swap(f[0], f[1]);
    return f;
  }
  size_t home(const FaceKey& key) const { return faceSlot(key, shift_); }
  void resize(size_t capacity) {
    slots_.assign(capacity, kNone);
    mask_ = capacity - 1;
    shift_ = 64;
    for (size_t c = capacity; c > 1; c >>= 1) --shift_;
  }
  void grow(const Faces& faces) {
    std::vector<uint32_t> old = std::move(slots_);
    resize(std::max<size_t>(16, 2 * old.size()));
    for (uint32_t id : old) {
      if (id == kNone) continue;
      size_t i = home(sorted(faces[id]));
      while (slots_[i] != kNone) i = (i + 1) & mask_;
      slots_[i] = id;
    }
  }
  std::vector<uint32_t> slots_;
  size_t mask_ = 0, size_ = 0;
  int shift_ = 64;
};

}  // namespace tetlod::lod::detail
