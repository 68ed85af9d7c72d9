// Internal: compressed adjacency lists (vertex -> tets, vertex -> faces) built from pairs.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace tetlod::lod::detail {

/// Compressed lists: the items of key k are items[start[k] .. start[k + 1]).
struct Csr {
  std::vector<uint32_t> start, items;
  template <class Pairs>
  void build(size_t keys, const Pairs& pairs) {  // pairs of (key, item)
    start.assign(keys + 1, 0);
    for (const auto& [k, i] : pairs) ++start[k + 1];
    for (size_t k = 0; k < keys; ++k) start[k + 1] += start[k];
    items.resize(pairs.size());
    std::vector<uint32_t> next(start.begin(), start.end() - 1);
    for (const auto& [k, i] : pairs) items[next[k]++] = i;
  }
  const uint32_t* begin(size_t k) const { return items.data() + start[k]; }
  const uint32_t* end(size_t k) const { return items.data() + start[k + 1]; }
};

}  // namespace tetlod::lod::detail
