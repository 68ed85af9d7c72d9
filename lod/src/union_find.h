// Internal: union-find over indices whose roots are the least index of each set, so that a root
// depends on the partition only, not on the order of the joins (a slab's parts found while it
// is extracted and the parts found from its tets afterwards agree, root for root).
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <numeric>
#include <vector>

namespace tetlod::lod::detail {

struct LeastRootSets {
  std::vector<uint32_t> parent;
  explicit LeastRootSets(size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0u); }
  /// The least index of x's set (path halving on the way).
  uint32_t find(uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  void join(uint32_t a, uint32_t b) {
    a = find(a);
    b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

}  // namespace tetlod::lod::detail
