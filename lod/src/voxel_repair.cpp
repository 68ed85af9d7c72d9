// Voxel-set repairs before meshing (see voxel_repair.h).
//
// Well-composed sets (L. Latecki, "3D well-composed pictures", Graphical Models and Image
// Processing 59(3), 1997): a 3D binary picture is well-composed when no 2x2x2 block holds one of
// the critical configurations (two voxels sharing only an edge or a vertex, in the foreground or
// in the background). Then 6- and 26-connectivity agree and the boundary of the union of voxel
// cubes is a 2-manifold. The per-vertex test used here ("inside, resp. outside, voxels of the
// block face-connected within the block") covers both configurations: an edge-only contact
// makes both end vertices of that edge critical, a vertex-only contact makes that vertex
// critical.
//
// Component and cavity passes use a span (scanline) flood fill: the stack holds one seed per
// run of voxels in a neighbouring row, so it stays small even for a background of 20 M voxels,
// and no per-voxel label array is needed (the mask itself holds temporary marks 2 and 3).
#include "tetlod/lod/voxel_repair.h"

#include <array>
#include <cassert>
#include <vector>

namespace tetlod::lod {

namespace {

// True when the voxels in `set` (bit dx + 2dy + 4dz) are face-connected within the block.
bool connectedInBlock(unsigned set) {
  if (set == 0) return true;
  unsigned seen = set & (~set + 1);  // lowest voxel
  unsigned frontier = seen;
  while (frontier) {
    unsigned next = 0;
    for (unsigned v = 0; v < 8; ++v) {
      if (!(frontier & (1u << v))) continue;
      for (unsigned axis = 1; axis <= 4; axis <<= 1) {
        unsigned n = 1u << (v ^ axis);
        if ((set & n) && !(seen & n)) next |= n;
      }
    }
    seen |= next;
    frontier = next;
  }
  return seen == set;
}

struct CriticalTable {
  std::array<bool, 256> critical{};
  CriticalTable() {
    for (unsigned p = 0; p < 256; ++p) {
      critical[p] = !connectedInBlock(p) || !connectedInBlock(~p & 0xffu);
    }
  }
};

const CriticalTable& criticalTable() {
  static const CriticalTable table;
  return table;
}

struct Grid {
  int64_t nx, ny, nz;
  explicit Grid(const VoxelMask& m) : nx(m.dims[0]), ny(m.dims[1]), nz(m.dims[2]) {}
  bool contains(int64_t i, int64_t j, int64_t k) const {
    return i >= 0 && j >= 0 && k >= 0 && i < nx && j < ny && k < nz;
  }
  size_t index(int64_t i, int64_t j, int64_t k) const { return size_t(i + nx * (j + ny * k)); }
};

void assertValidMask(const VoxelMask& mask) {
  (void)mask;
  assert(mask.dims[0] >= 0 && mask.dims[1] >= 0 && mask.dims[2] >= 0);
  assert(mask.inside.size() == mask.voxelCount());
}

// Pattern of vertex (a, b, c) with bounds checks (voxels outside the grid are background).
unsigned vertexPattern(const VoxelMask& mask, const Grid& g, int64_t a, int64_t b, int64_t c) {
  unsigned p = 0;
  for (int bit = 0; bit < 8; ++bit) {
    int64_t i = a - 1 + (bit & 1), j = b - 1 + ((bit >> 1) & 1), k = c - 1 + ((bit >> 2) & 1);
    if (g.contains(i, j, k) && mask.inside[g.index(i, j, k)]) p |= 1u << bit;
  }
  return p;
}

// Calls visit(vertex_index, pattern) for every critical vertex, scanning rows of vertices and
// building each pattern from the previous one (one new column of 4 voxels per vertex).
template <typename Visit>
void forEachCriticalVertex(const VoxelMask& mask, Visit&& visit) {
  const CriticalTable& table = criticalTable();
  const Grid g(mask);
  const int64_t vx = g.nx + 1, vy = g.ny + 1;
  const uint8_t* data = mask.inside.data();
  for (int64_t c = 0; c <= g.nz; ++c) {
    for (int64_t b = 0; b <= g.ny; ++b) {
      // Voxel rows of this vertex row, with their bit offset (2dy + 4dz); null outside.
      const uint8_t* rows[4];
      for (int r = 0; r < 4; ++r) {
        int64_t j = b - 1 + (r & 1), k = c - 1 + (r >> 1);
        rows[r] = (j >= 0 && j < g.ny && k >= 0 && k < g.nz) ? data + g.index(0, j, k) : nullptr;
      }
      if (!rows[0] && !rows[1] && !rows[2] && !rows[3]) continue;
      unsigned prev = 0;  // column a - 1 at bits 0, 2, 4, 6
      for (int64_t a = 0; a <= g.nx; ++a) {
        unsigned cur = 0;
        if (a < g.nx) {
          for (int r = 0; r < 4; ++r) {
            if (rows[r] && rows[r][a]) cur |= 1u << (2 * r);
          }
        }
        unsigned pattern = prev | (cur << 1);
        prev = cur;
        if (table.critical[pattern]) visit(size_t(a + vx * (b + vy * c)));
      }
    }
  }
}

// Span flood fill over 6-connectivity: every voxel with value `from` reachable from `seed`
// through voxels of value `from` becomes `to`. Returns the number of voxels changed.
size_t floodFill(VoxelMask& mask, size_t seed, uint8_t from, uint8_t to,
                 std::vector<size_t>& stack) {
  assert(from != to);
  const Grid g(mask);
  uint8_t* v = mask.inside.data();
  size_t filled = 0;
  stack.clear();
  stack.push_back(seed);
  while (!stack.empty()) {
    size_t idx = stack.back();
    stack.pop_back();
    if (v[idx] != from) continue;
    const int64_t i = int64_t(idx % size_t(g.nx));
    const size_t rest = idx / size_t(g.nx);
    const int64_t j = int64_t(rest % size_t(g.ny));
    const int64_t k = int64_t(rest / size_t(g.ny));
    uint8_t* row = v + g.index(0, j, k);
    int64_t lo = i, hi = i;
    while (lo > 0 && row[lo - 1] == from) --lo;
    while (hi + 1 < g.nx && row[hi + 1] == from) ++hi;
    for (int64_t x = lo; x <= hi; ++x) row[x] = to;
    filled += size_t(hi - lo + 1);
    const int64_t nbr[4][2] = {{j - 1, k}, {j + 1, k}, {j, k - 1}, {j, k + 1}};
    for (const auto& n : nbr) {
      if (n[0] < 0 || n[0] >= g.ny || n[1] < 0 || n[1] >= g.nz) continue;
      const size_t base = g.index(0, n[0], n[1]);
      const uint8_t* other = v + base;
      for (int64_t x = lo; x <= hi; ++x) {
        if (other[x] == from && (x == lo || other[x - 1] != from)) stack.push_back(base + size_t(x));
      }
    }
  }
  return filled;
}

}  // namespace

bool isCriticalPattern(uint8_t pattern) { return criticalTable().critical[pattern]; }

size_t countCriticalVertices(const VoxelMask& mask) {
  assertValidMask(mask);
  size_t count = 0;
  if (mask.voxelCount() == 0) return 0;
  forEachCriticalVertex(mask, [&](size_t) { ++count; });
  return count;
}

WellComposedStats makeWellComposed(VoxelMask& mask) {
  assertValidMask(mask);
  WellComposedStats stats;
  if (mask.voxelCount() == 0) return stats;
  const CriticalTable& table = criticalTable();
  const Grid g(mask);
  const int64_t vx = g.nx + 1, vy = g.ny + 1, vz = g.nz + 1;

  std::vector<size_t> work;
  forEachCriticalVertex(mask, [&](size_t vertex) { work.push_back(vertex); });

  while (!work.empty()) {
    const size_t vertex = work.back();
    work.pop_back();
    const int64_t a = int64_t(vertex % size_t(vx));
    const int64_t b = int64_t((vertex / size_t(vx)) % size_t(vy));
    const int64_t c = int64_t(vertex / (size_t(vx) * size_t(vy)));
    if (!table.critical[vertexPattern(mask, g, a, b, c)]) continue;  // fixed by an earlier fill
    // Fill the block's voxels inside the grid. Outside the grid the block's voxels form a
    // face-connected sub-box of background, the inside ones a sub-box of foreground: the
    // vertex is no longer critical, and at least one voxel was added (else it was not critical).
    for (int bit = 0; bit < 8; ++bit) {
      int64_t i = a - 1 + (bit & 1), j = b - 1 + ((bit >> 1) & 1), k = c - 1 + ((bit >> 2) & 1);
      if (!g.contains(i, j, k)) continue;
      uint8_t& voxel = mask.inside[g.index(i, j, k)];
      if (!voxel) {
        voxel = 1;
        ++stats.voxels_added;
      }
    }
    ++stats.blocks_filled;
    // Vertices whose block shares a voxel with this block: offsets -1..1 on every axis.
    for (int64_t dc = -1; dc <= 1; ++dc) {
      for (int64_t db = -1; db <= 1; ++db) {
        for (int64_t da = -1; da <= 1; ++da) {
          if (da == 0 && db == 0 && dc == 0) continue;
          const int64_t na = a + da, nb = b + db, nc = c + dc;
          if (na < 0 || nb < 0 || nc < 0 || na >= vx || nb >= vy || nc >= vz) continue;
          if (table.critical[vertexPattern(mask, g, na, nb, nc)]) {
            work.push_back(size_t(na + vx * (nb + vy * nc)));
          }
        }
      }
    }
  }
  return stats;
}

ComponentStats keepLargestComponent(VoxelMask& mask, bool keep_largest) {
  assertValidMask(mask);
  ComponentStats stats;
  const size_t n = mask.voxelCount();
  uint8_t* v = mask.inside.data();
  std::vector<size_t> stack;
  size_t largest_size = 0, largest_seed = 0;
  for (size_t idx = 0; idx < n; ++idx) {
    if (v[idx] != 1) continue;
    const size_t size = floodFill(mask, idx, 1, 2, stack);
    ++stats.components;
    if (size > largest_size) {  // strict: ties keep the earlier component
      largest_size = size;
      largest_seed = idx;
    }
  }
  if (keep_largest && stats.components > 1) {
    floodFill(mask, largest_seed, 2, 3, stack);
    for (size_t idx = 0; idx < n; ++idx) {
      if (v[idx] == 2) ++stats.voxels_removed;
      v[idx] = v[idx] == 3 ? 1 : 0;
    }
    stats.removed = stats.components - 1;
  } else {
    for (size_t idx = 0; idx < n; ++idx) v[idx] = v[idx] != 0 ? 1 : 0;
  }
  return stats;
}

CavityStats fillCavities(VoxelMask& mask, bool fill) {
  assertValidMask(mask);
  CavityStats stats;
  const size_t n = mask.voxelCount();
  if (n == 0) return stats;
  const Grid g(mask);
  uint8_t* v = mask.inside.data();
  std::vector<size_t> stack;
  // Background reachable from the padding: flood from every background voxel on the grid faces.
  auto seedAt = [&](int64_t i, int64_t j, int64_t k) {
    const size_t idx = g.index(i, j, k);
    if (v[idx] == 0) floodFill(mask, idx, 0, 2, stack);
  };
  for (int64_t k = 0; k < g.nz; ++k) {
    for (int64_t j = 0; j < g.ny; ++j) {
      const bool face = k == 0 || k == g.nz - 1 || j == 0 || j == g.ny - 1;
      if (face) {
        for (int64_t i = 0; i < g.nx; ++i) seedAt(i, j, k);
      } else {
        seedAt(0, j, k);
        seedAt(g.nx - 1, j, k);
      }
    }
  }
  for (size_t idx = 0; idx < n; ++idx) {
    if (v[idx] != 0) continue;
    stats.cavity_voxels += floodFill(mask, idx, 0, 3, stack);
    ++stats.cavities;
  }
  const uint8_t cavity_value = fill ? 1 : 0;
  for (size_t idx = 0; idx < n; ++idx) {
    const uint8_t x = v[idx];
    v[idx] = x == 1 ? 1 : (x == 3 ? cavity_value : 0);
  }
  return stats;
}

}  // namespace tetlod::lod
