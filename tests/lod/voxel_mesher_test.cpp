// Tests of the voxel mesher (lod/src/voxel_mesher.cpp): selection, downsampling, preprocessing
// and the layered tet mesh, on hand-made cases and seeded random volumes.
#include "tetlod/lod/voxel_mesher.h"

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <map>
#include <numeric>
#include <set>
#include <vector>

#include "mesh_asserts.h"
#include "random_volumes.h"
#include "test_support.h"
#include "tetlod/io/volume_io.h"
#include "tetlod/lod/mesh_check.h"
#include "tetlod/lod/voxel_repair.h"

using namespace tetlod;
using namespace tetlod::lod;
using tetlod::test::emptyMask;

namespace {

// ---------------------------------------------------------------------------------------------
// A mesh checker of this test's own (orientation, conformity, boundary manifoldness, topology,
// layers), kept next to the shared requireValidTetMesh / checkTetMesh as a second, independent
// opinion.

struct UnionFind {
  std::vector<uint32_t> parent;
  explicit UnionFind(size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0u); }
  uint32_t find(uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  void unite(uint32_t a, uint32_t b) { parent[find(a)] = find(b); }
  size_t roots() {
    size_t n = 0;
    for (uint32_t i = 0; i < parent.size(); ++i) n += find(i) == i;
    return n;
  }
};

struct MeshFacts {
  size_t bad_sizes = 0;
  size_t out_of_range = 0;
  size_t non_positive = 0;
  size_t unreferenced = 0;
  size_t overshared_faces = 0;
  size_t boundary_faces = 0;
  size_t non_manifold_edges = 0;  // boundary edge not used once in each direction
  size_t non_manifold_vertices = 0;
  size_t components = 0;
  size_t shells = 0;
  size_t not_adjacent_planes = 0;
  size_t planes = 0;
  double volume = 0;
  bool valid() const {
    return bad_sizes == 0 && out_of_range == 0 && non_positive == 0 && unreferenced == 0 &&
           overshared_faces == 0 && non_manifold_edges == 0 && non_manifold_vertices == 0;
  }
};

double orient(const TetMesh& m, const uint32_t* t) {
  double p[4][3];
  for (int v = 0; v < 4; ++v) {
    for (int a = 0; a < 3; ++a) p[v][a] = m.positions[3 * size_t(t[v]) + size_t(a)];
  }
  double u[3], w[3], x[3];
  for (int a = 0; a < 3; ++a) {
    u[a] = p[1][a] - p[0][a];
    w[a] = p[2][a] - p[0][a];
    x[a] = p[3][a] - p[0][a];
  }
  return u[0] * (w[1] * x[2] - w[2] * x[1]) - u[1] * (w[0] * x[2] - w[2] * x[0]) +
         u[2] * (w[0] * x[1] - w[1] * x[0]);
}

MeshFacts examineMesh(const TetMesh& m) {
  MeshFacts f;
  if (m.positions.size() % 3 || m.tets.size() % 4) {
    f.bad_sizes = 1;
    return f;
  }
  const size_t nv = m.vertexCount(), nt = m.tetCount();
  for (uint32_t idx : m.tets) f.out_of_range += idx >= nv;
  if (f.out_of_range) return f;
  std::vector<uint8_t> referenced(nv, 0);
  for (uint32_t idx : m.tets) referenced[idx] = 1;
  for (uint8_t r : referenced) f.unreferenced += !r;
  for (size_t t = 0; t < nt; ++t) {
    const double d = orient(m, &m.tets[4 * t]);
    f.non_positive += !(d > 0);
    f.volume += d / 6.0;
  }
  // Faces: outward orientation of the face opposite local vertex i of a positive tet.
  static const int kFace[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
  struct Face {
    std::array<uint32_t, 3> key, v;
    uint32_t tet;
  };
  std::vector<Face> faces;
  faces.reserve(4 * nt);
  for (size_t t = 0; t < nt; ++t) {
    for (const auto& lf : kFace) {
      Face face;
      for (int i = 0; i < 3; ++i) face.v[i] = m.tets[4 * t + size_t(lf[i])];
      face.key = face.v;
      std::sort(face.key.begin(), face.key.end());
      face.tet = uint32_t(t);
      faces.push_back(face);
    }
  }
  std::sort(faces.begin(), faces.end(), [](const Face& a, const Face& b) { return a.key < b.key; });
  UnionFind tets_uf(nt);
  std::vector<std::array<uint32_t, 3>> boundary;
  for (size_t i = 0; i < faces.size();) {
    size_t j = i;
    while (j < faces.size() && faces[j].key == faces[i].key) ++j;
    if (j - i == 1) boundary.push_back(faces[i].v);
    if (j - i == 2) tets_uf.unite(faces[i].tet, faces[i + 1].tet);
    if (j - i > 2) ++f.overshared_faces;
    i = j;
  }
  f.components = tets_uf.roots();
  f.boundary_faces = boundary.size();
  // Boundary edges: each undirected edge used once in each direction.
  struct Edge {
    uint32_t a, b, face;
  };
  std::vector<Edge> edges;
  for (uint32_t t = 0; t < boundary.size(); ++t) {
    for (int i = 0; i < 3; ++i) edges.push_back({boundary[t][i], boundary[t][(i + 1) % 3], t});
  }
  std::sort(edges.begin(), edges.end(), [](const Edge& x, const Edge& y) {
    return std::minmax(x.a, x.b) < std::minmax(y.a, y.b);
  });
  UnionFind shells_uf(boundary.size());
  for (size_t i = 0; i < edges.size();) {
    size_t j = i;
    while (j < edges.size() && std::minmax(edges[j].a, edges[j].b) == std::minmax(edges[i].a, edges[i].b)) ++j;
    if (j - i != 2 || edges[i].a == edges[i + 1].a) {
      ++f.non_manifold_edges;
    } else {
      shells_uf.unite(edges[i].face, edges[i + 1].face);
    }
    i = j;
  }
  f.shells = shells_uf.roots();
  // Vertex manifoldness: the link edges around each boundary vertex form one cycle.
  struct Link {
    uint32_t v, from, to;
  };
  std::vector<Link> links;
  for (const auto& tri : boundary) {
    for (int i = 0; i < 3; ++i) links.push_back({tri[i], tri[(i + 1) % 3], tri[(i + 2) % 3]});
  }
  std::sort(links.begin(), links.end(), [](const Link& x, const Link& y) {
    return std::tie(x.v, x.from) < std::tie(y.v, y.from);
  });
  for (size_t i = 0; i < links.size();) {
    size_t j = i;
    while (j < links.size() && links[j].v == links[i].v) ++j;
    bool ok = true;
    for (size_t k = i + 1; k < j; ++k) ok = ok && links[k].from != links[k - 1].from;
    if (ok) {
      size_t steps = 0;
      uint32_t at = links[i].from;
      do {
        auto it = std::lower_bound(links.begin() + long(i), links.begin() + long(j), at,
                                   [](const Link& l, uint32_t from) { return l.from < from; });
        if (it == links.begin() + long(j) || it->from != at) {
          ok = false;
          break;
        }
        at = it->to;
        ++steps;
      } while (at != links[i].from && steps <= j - i);
      ok = ok && steps == j - i;
    }
    f.non_manifold_vertices += !ok;
    i = j;
  }
  // Layers: every tet spans two adjacent z planes.
  std::vector<float> zs;
  for (size_t v = 0; v < nv; ++v) zs.push_back(m.positions[3 * v + 2]);
  std::sort(zs.begin(), zs.end());
  zs.erase(std::unique(zs.begin(), zs.end()), zs.end());
  f.planes = zs.size();
  for (size_t t = 0; t < nt; ++t) {
    long lo = long(zs.size()), hi = -1;
    for (int i = 0; i < 4; ++i) {
      const float z = m.positions[3 * size_t(m.tets[4 * t + size_t(i)]) + 2];
      const long p = long(std::lower_bound(zs.begin(), zs.end(), z) - zs.begin());
      lo = std::min(lo, p);
      hi = std::max(hi, p);
    }
    f.not_adjacent_planes += hi - lo != 1;
  }
  return f;
}

// ---------------------------------------------------------------------------------------------
// Independent references on masks.

uint8_t at(const VoxelMask& m, int64_t i, int64_t j, int64_t k) {
  if (i < 0 || j < 0 || k < 0 || i >= m.dims[0] || j >= m.dims[1] || k >= m.dims[2]) return 0;
  return m.inside[m.index(i, j, k)] ? 1 : 0;
}

// Critical vertices by brute force: BFS over the block's voxels with explicit coordinates.
size_t referenceCriticalVertices(const VoxelMask& m) {
  size_t count = 0;
  for (int64_t c = 0; c <= m.dims[2]; ++c) {
    for (int64_t b = 0; b <= m.dims[1]; ++b) {
      for (int64_t a = 0; a <= m.dims[0]; ++a) {
        int value[2][2][2];
        for (int z = 0; z < 2; ++z)
          for (int y = 0; y < 2; ++y)
            for (int x = 0; x < 2; ++x) value[x][y][z] = at(m, a - 1 + x, b - 1 + y, c - 1 + z);
        bool critical = false;
        for (int side = 0; side < 2 && !critical; ++side) {
          std::vector<std::array<int, 3>> members, queue;
          for (int z = 0; z < 2; ++z)
            for (int y = 0; y < 2; ++y)
              for (int x = 0; x < 2; ++x)
                if (value[x][y][z] == side) members.push_back({x, y, z});
          if (members.empty()) continue;
          std::set<std::array<int, 3>> seen{members[0]};
          queue.push_back(members[0]);
          while (!queue.empty()) {
            auto p = queue.back();
            queue.pop_back();
            for (const auto& q : members) {
              const int d = std::abs(p[0] - q[0]) + std::abs(p[1] - q[1]) + std::abs(p[2] - q[2]);
              if (d == 1 && seen.insert(q).second) queue.push_back(q);
            }
          }
          critical = seen.size() != members.size();
        }
        count += critical;
      }
    }
  }
  return count;
}

// Face-connected components of voxels equal to `value`, on the grid padded by one voxel of
// background (so for value 0 the outside is one component).
size_t referenceComponents(const VoxelMask& m, uint8_t value, bool padded) {
  const int64_t p = padded ? 1 : 0;
  const int64_t nx = m.dims[0] + 2 * p, ny = m.dims[1] + 2 * p, nz = m.dims[2] + 2 * p;
  std::vector<uint8_t> seen(size_t(nx * ny * nz), 0);
  auto id = [&](int64_t i, int64_t j, int64_t k) { return size_t(i + nx * (j + ny * k)); };
  auto val = [&](int64_t i, int64_t j, int64_t k) { return at(m, i - p, j - p, k - p); };
  size_t components = 0;
  for (int64_t k = 0; k < nz; ++k)
    for (int64_t j = 0; j < ny; ++j)
      for (int64_t i = 0; i < nx; ++i) {
        if (val(i, j, k) != value || seen[id(i, j, k)]) continue;
        ++components;
        std::vector<std::array<int64_t, 3>> queue{{i, j, k}};
        seen[id(i, j, k)] = 1;
        while (!queue.empty()) {
          auto q = queue.back();
          queue.pop_back();
          const int64_t d[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
          for (const auto& s : d) {
            const int64_t x = q[0] + s[0], y = q[1] + s[1], z = q[2] + s[2];
            if (x < 0 || y < 0 || z < 0 || x >= nx || y >= ny || z >= nz) continue;
            if (val(x, y, z) != value || seen[id(x, y, z)]) continue;
            seen[id(x, y, z)] = 1;
            queue.push_back({x, y, z});
          }
        }
      }
  return components;
}

size_t distinctCorners(const VoxelMask& m) {
  std::set<std::array<int64_t, 3>> corners;
  for (int64_t k = 0; k < m.dims[2]; ++k)
    for (int64_t j = 0; j < m.dims[1]; ++j)
      for (int64_t i = 0; i < m.dims[0]; ++i)
        if (at(m, i, j, k))
          for (int c = 0; c < 8; ++c) corners.insert({i + (c & 1), j + ((c >> 1) & 1), k + (c >> 2)});
  return corners.size();
}

// Non-empty slices, and the number of maximal runs of consecutive non-empty slices.
std::pair<size_t, size_t> sliceRuns(const VoxelMask& m) {
  size_t slices = 0, runs = 0;
  bool previous = false;
  for (int64_t k = 0; k < m.dims[2]; ++k) {
    bool any = false;
    for (int64_t j = 0; j < m.dims[1] && !any; ++j)
      for (int64_t i = 0; i < m.dims[0] && !any; ++i) any = at(m, i, j, k);
    slices += any;
    runs += any && !previous;
    previous = any;
  }
  return {slices, runs};
}

// Everything a mesh from meshVoxels must satisfy, checked against the result's own mask.
void requireGoodVoxelMesh(const VoxelMeshResult& r, bool manifold_expected = true) {
  const MeshFacts f = examineMesh(r.mesh);
  INFO("inverted " << f.non_positive << ", unreferenced " << f.unreferenced << ", overshared "
                   << f.overshared_faces << ", bad edges " << f.non_manifold_edges
                   << ", bad vertices " << f.non_manifold_vertices);
  if (manifold_expected) REQUIRE(f.valid());
  REQUIRE(f.non_positive == 0);
  REQUIRE(f.overshared_faces == 0);
  REQUIRE(f.unreferenced == 0);
  REQUIRE(f.not_adjacent_planes == 0);
  const size_t kept = test::countInside(r.mask);
  REQUIRE(r.stats.kept_voxels == kept);
  REQUIRE(r.mesh.tetCount() == 6 * kept);
  REQUIRE(r.mesh.vertexCount() == distinctCorners(r.mask));
  const double voxel_volume = r.mask.spacing[0] * r.mask.spacing[1] * r.mask.spacing[2];
  REQUIRE(f.volume == Approx(double(kept) * voxel_volume).epsilon(1e-5));
  const auto [slices, runs] = sliceRuns(r.mask);
  REQUIRE(r.stats.layers == slices);
  REQUIRE(f.planes == slices + runs);
  REQUIRE(f.components == referenceComponents(r.mask, 1, false));
  if (manifold_expected) REQUIRE(referenceCriticalVertices(r.mask) == 0);
  // The shared checker agrees.
  if (manifold_expected) test::requireValidTetMesh(r.mesh);
  CheckOptions options;
  options.quality = false;
  const MeshReport report = checkTetMesh(r.mesh, options);
  REQUIRE(report.components == f.components);
  REQUIRE(report.boundary_faces == f.boundary_faces);
  REQUIRE(report.layers.planes.size() == f.planes);
  if (runs == 1) {
    REQUIRE(report.layers.layered);
    REQUIRE(report.layers.tets_per_layer.size() == r.stats.layers);
    REQUIRE(report.layers.t0 == 2 * kept);
    REQUIRE(report.layers.t1 == 2 * kept);
    REQUIRE(report.layers.t2 == 2 * kept);
  }
  if (manifold_expected) {
    REQUIRE(report.boundary_components == f.shells);
    REQUIRE(report.tet_volume == Approx(f.volume).epsilon(1e-9));
  }
}

VoxelMask maskWith(test::Dims dims, std::vector<std::array<int64_t, 3>> voxels,
                   std::array<double, 3> spacing = {1, 1, 1}) {
  VoxelMask m = emptyMask(dims, spacing);
  for (const auto& v : voxels) m.inside[m.index(v[0], v[1], v[2])] = 1;
  return m;
}

}  // namespace

TEST_CASE("voxel_mesher: single voxel gives 6 positive tets", "[voxel_mesher]") {
  VoxelMask m = maskWith({1, 1, 1}, {{0, 0, 0}}, {0.5, 0.75, 2.0});
  m.origin = {10, 20, 30};
  auto r = meshVoxels(m, {});
  REQUIRE(r.isOk());
  REQUIRE(r->mesh.vertexCount() == 8);
  REQUIRE(r->mesh.tetCount() == 6);
  for (size_t t = 0; t < 6; ++t) REQUIRE(orient(r->mesh, &r->mesh.tets[4 * t]) > 0);
  // Corners at origin +- half a voxel, numbered by z, then y, then x.
  for (size_t v = 0; v < 8; ++v) {
    REQUIRE(r->mesh.positions[3 * v] == Approx(10 + ((v & 1) ? 0.25 : -0.25)));
    REQUIRE(r->mesh.positions[3 * v + 1] == Approx(20 + ((v & 2) ? 0.375 : -0.375)));
    REQUIRE(r->mesh.positions[3 * v + 2] == Approx(30 + ((v & 4) ? 1.0 : -1.0)));
  }
  // Every tet contains the main diagonal (0,0,0)-(1,1,1).
  for (size_t t = 0; t < 6; ++t) {
    const uint32_t* tet = &r->mesh.tets[4 * t];
    REQUIRE(std::count(tet, tet + 4, 0u) == 1);
    REQUIRE(std::count(tet, tet + 4, 7u) == 1);
  }
  const MeshFacts f = examineMesh(r->mesh);
  REQUIRE(f.valid());
  REQUIRE(f.boundary_faces == 12);
  REQUIRE(f.volume == Approx(0.5 * 0.75 * 2.0));
  REQUIRE(r->stats.layers == 1);
  REQUIRE(f.planes == 2);
}

TEST_CASE("voxel_mesher: vertices are shared and numbered slice by slice", "[voxel_mesher]") {
  VoxelMask m = test::randomBlobs(11, {9, 8, 6});
  auto r = meshVoxels(m, {});
  REQUIRE(r.isOk());
  const TetMesh& mesh = r->mesh;
  for (size_t v = 1; v < mesh.vertexCount(); ++v) {
    const auto a = mesh.position(v - 1), b = mesh.position(v);
    REQUIRE(std::make_tuple(a[2], a[1], a[0]) < std::make_tuple(b[2], b[1], b[0]));
  }
  // Tets voxel by voxel in the same order: the first vertex of every tet (corner 0) increases.
  for (size_t t = 6; t < mesh.tetCount(); t += 6) {
    REQUIRE(mesh.tets[4 * t] > mesh.tets[4 * (t - 6)]);
  }
  requireGoodVoxelMesh(*r);
}

TEST_CASE("voxel_mesher: a mask handed over gives the same mesh as a borrowed one",
          "[voxel_mesher]") {
  for (uint64_t seed = 0; seed < 10; ++seed) {
    VoxelMask m = test::randomVolume(seed);
    if (test::countInside(m) == 0) continue;
    m.inside[0] = 7;  // any nonzero value is inside
    for (int factor : {1, 2}) {
      VoxelMesherOptions options;
      options.downsample = {factor, factor, 1};
      auto borrowed = meshVoxels(m, options);
      VoxelMask copy = m;
      auto owned = meshVoxels(std::move(copy), options);
      REQUIRE(borrowed.isOk() == owned.isOk());
      if (!borrowed.isOk()) continue;
      REQUIRE(borrowed->mesh.positions == owned->mesh.positions);
      REQUIRE(borrowed->mesh.tets == owned->mesh.tets);
      REQUIRE(borrowed->mask.inside == owned->mask.inside);
      REQUIRE(borrowed->stats.input_voxels == owned->stats.input_voxels);
    }
  }
}

TEST_CASE("voxel_mesher: neighbouring voxels share faces (conforming)", "[voxel_mesher]") {
  // A 3x2x2 box: 12 voxels, boundary = 2*(3*2 + 3*2 + 2*2) squares = 32 squares = 64 triangles.
  VoxelMask m = emptyMask({3, 2, 2});
  std::fill(m.inside.begin(), m.inside.end(), 1);
  auto r = meshVoxels(m, {});
  REQUIRE(r.isOk());
  const MeshFacts f = examineMesh(r->mesh);
  REQUIRE(f.valid());
  REQUIRE(f.boundary_faces == 64);
  REQUIRE(f.shells == 1);
  REQUIRE(f.components == 1);
  REQUIRE(r->mesh.vertexCount() == 4 * 3 * 3);
  requireGoodVoxelMesh(*r);
}

TEST_CASE("voxel_mesher: random volumes give valid layered meshes", "[voxel_mesher]") {
  size_t repaired = 0, multi_component = 0, with_cavities = 0;
  for (uint64_t seed = 0; seed < 150; ++seed) {
    std::string kind;
    VoxelMask m = test::randomVolume(seed, {0, 0, 0}, &kind);
    INFO("seed " << seed << " (" << kind << ", " << m.dims[0] << "x" << m.dims[1] << "x"
                 << m.dims[2] << ")");
    if (test::countInside(m) == 0) continue;
    VoxelMesherOptions options;
    options.fill_cavities = seed % 2 == 0;
    auto r = meshVoxels(m, options);
    REQUIRE(r.isOk());
    requireGoodVoxelMesh(*r);
    repaired += r->stats.critical_blocks_filled > 0;
    multi_component += r->stats.components_found > 1;
    with_cavities += r->stats.cavities_filled + r->stats.cavities_kept > 0;
    // Without largest_component the repairs only add voxels.
    for (size_t i = 0; i < m.inside.size(); ++i) {
      if (m.inside[i]) REQUIRE(r->mask.inside[i] == 1);
    }
    REQUIRE(r->stats.input_voxels == test::countInside(m));
    REQUIRE(r->stats.kept_voxels == r->stats.input_voxels + r->stats.manifold_voxels_added +
                                        r->stats.cavity_voxels_added);
    // Cavities left open are exactly the enclosed background components of the mask.
    if (!options.fill_cavities) {
      REQUIRE(r->stats.cavities_kept == referenceComponents(r->mask, 0, true) - 1);
    } else {
      REQUIRE(referenceComponents(r->mask, 0, true) == 1);
    }
  }
  // The generators exercise every repair.
  INFO("repaired " << repaired << ", multi-component " << multi_component << ", cavities "
                   << with_cavities);
  REQUIRE(repaired >= 30);
  REQUIRE(multi_component >= 30);
  REQUIRE(with_cavities >= 10);
}

TEST_CASE("voxel_mesher: larger random volumes with downsampling", "[voxel_mesher]") {
  for (uint64_t seed = 0; seed < 10; ++seed) {
    INFO("seed " << seed);
    VoxelMask m = seed % 2 ? test::randomBlobs(seed, {40, 36, 20})
                           : test::randomNoise(seed, {30, 30, 12}, 0.45);
    if (test::countInside(m) == 0) continue;
    VoxelMesherOptions options;
    options.downsample = {int(1 + seed % 3), int(1 + (seed / 3) % 2), int(1 + seed % 2)};
    options.largest_component = seed % 3 == 0;
    auto r = meshVoxels(m, options);
    if (!r.isOk()) {  // every block at most half inside
      REQUIRE(r.status().code() == StatusCode::kInvalidArgument);
      continue;
    }
    requireGoodVoxelMesh(*r);
    if (options.largest_component) REQUIRE(r->stats.components_found - r->stats.components_removed == 1);
    for (int a = 0; a < 3; ++a) {
      REQUIRE(r->stats.voxel_size[a] == Approx(m.spacing[a] * options.downsample[a]));
    }
  }
}

TEST_CASE("voxel_repair: no critical vertex remains on random volumes", "[voxel_mesher]") {
  for (uint64_t seed = 0; seed < 200; ++seed) {
    VoxelMask m = test::randomVolume(seed);
    INFO("seed " << seed);
    VoxelMask before = m;
    const size_t critical = countCriticalVertices(m);
    REQUIRE(critical == referenceCriticalVertices(m));
    const WellComposedStats s = makeWellComposed(m);
    REQUIRE(countCriticalVertices(m) == 0);
    REQUIRE(referenceCriticalVertices(m) == 0);
    REQUIRE(test::countInside(m) == test::countInside(before) + s.voxels_added);
    REQUIRE((critical == 0) == (s.blocks_filled == 0));
    for (size_t i = 0; i < m.inside.size(); ++i) {
      REQUIRE(m.inside[i] <= 1);
      if (before.inside[i]) REQUIRE(m.inside[i] == 1);
    }
    // Removing components and filling cavities keep the set well-composed.
    keepLargestComponent(m, true);
    REQUIRE(referenceCriticalVertices(m) == 0);
    fillCavities(m, true);
    REQUIRE(referenceCriticalVertices(m) == 0);
    REQUIRE(referenceComponents(m, 1, false) <= 1);
  }
}

TEST_CASE("voxel_repair: the critical pattern table", "[voxel_mesher]") {
  REQUIRE_FALSE(isCriticalPattern(0x00));
  REQUIRE_FALSE(isCriticalPattern(0xff));
  REQUIRE_FALSE(isCriticalPattern(0x01));       // one voxel
  REQUIRE_FALSE(isCriticalPattern(0x03));       // two face neighbours
  REQUIRE(isCriticalPattern(0x09));             // (0,0,0) + (1,1,0): edge contact
  REQUIRE(isCriticalPattern(0x81));             // (0,0,0) + (1,1,1): corner contact
  REQUIRE(isCriticalPattern(uint8_t(~0x81)));   // the complement: pinched background
  REQUIRE_FALSE(isCriticalPattern(0x0f));       // a half block
}

TEST_CASE("voxel_mesher: diagonal contacts are fixed", "[voxel_mesher]") {
  SECTION("edge contact") {
    VoxelMask m = maskWith({4, 4, 3}, {{1, 1, 1}, {2, 2, 1}});
    VoxelMesherOptions raw;
    raw.make_manifold = false;
    auto broken = meshVoxels(m, raw);
    REQUIRE(broken.isOk());
    const MeshFacts fb = examineMesh(broken->mesh);
    REQUIRE(fb.non_manifold_edges > 0);  // the checker sees the problem the repair removes
    REQUIRE(fb.components == 2);

    auto r = meshVoxels(m, {});
    REQUIRE(r.isOk());
    requireGoodVoxelMesh(*r);
    // Both ends of the shared edge are critical; filling one block fixes both.
    REQUIRE(r->stats.critical_blocks_filled == 1);
    REQUIRE(r->stats.manifold_voxels_added == 6);
    REQUIRE(r->stats.kept_voxels == 8);
    REQUIRE(r->stats.components_found == 1);
  }
  SECTION("corner contact") {
    VoxelMask m = maskWith({4, 4, 4}, {{1, 1, 1}, {2, 2, 2}});
    VoxelMesherOptions raw;
    raw.make_manifold = false;
    auto broken = meshVoxels(m, raw);
    REQUIRE(broken.isOk());
    REQUIRE(examineMesh(broken->mesh).non_manifold_vertices > 0);

    auto r = meshVoxels(m, {});
    REQUIRE(r.isOk());
    requireGoodVoxelMesh(*r);
    REQUIRE(r->stats.critical_blocks_filled == 1);
    REQUIRE(r->stats.manifold_voxels_added == 6);
    REQUIRE(r->stats.kept_voxels == 8);
  }
  SECTION("pinched background at the border of the grid") {
    // Two voxels touching along an edge that lies on the grid's face x = 0.
    VoxelMask m = maskWith({2, 2, 1}, {{0, 0, 0}, {1, 1, 0}});
    auto r = meshVoxels(m, {});
    REQUIRE(r.isOk());
    requireGoodVoxelMesh(*r);
    REQUIRE(r->stats.kept_voxels == 4);
  }
  SECTION("one-voxel-thin parts need no repair") {
    VoxelMask m = emptyMask({8, 6, 5});
    for (int64_t i = 0; i < 8; ++i) m.inside[m.index(i, 1, 1)] = 1;   // a line
    for (int64_t i = 0; i < 5; ++i)
      for (int64_t j = 0; j < 4; ++j) m.inside[m.index(i, j, 3)] = 1;  // a plate
    auto r = meshVoxels(m, {});
    REQUIRE(r.isOk());
    REQUIRE(r->stats.critical_blocks_filled == 0);
    REQUIRE(r->stats.components_found == 2);
    requireGoodVoxelMesh(*r);
  }
}

TEST_CASE("voxel_mesher: cavities kept or filled", "[voxel_mesher]") {
  SECTION("a hollow cube") {
    VoxelMask m = emptyMask({5, 5, 5});
    for (int64_t k = 1; k <= 3; ++k)
      for (int64_t j = 1; j <= 3; ++j)
        for (int64_t i = 1; i <= 3; ++i) m.inside[m.index(i, j, k)] = 1;
    m.inside[m.index(2, 2, 2)] = 0;
    auto filled = meshVoxels(m, {});
    REQUIRE(filled.isOk());
    requireGoodVoxelMesh(*filled);
    REQUIRE(filled->stats.cavities_filled == 1);
    REQUIRE(filled->stats.cavity_voxels_added == 1);
    REQUIRE(filled->stats.kept_voxels == 27);
    REQUIRE(examineMesh(filled->mesh).shells == 1);

    VoxelMesherOptions keep;
    keep.fill_cavities = false;
    auto kept = meshVoxels(m, keep);
    REQUIRE(kept.isOk());
    requireGoodVoxelMesh(*kept);
    REQUIRE(kept->stats.cavities_kept == 1);
    REQUIRE(kept->stats.kept_voxels == 26);
    const MeshFacts f = examineMesh(kept->mesh);
    REQUIRE(f.shells == 2);
    REQUIRE(f.boundary_faces == 12 * 9 + 12);  // outer 6 faces of 9 squares, inner cube
  }
  SECTION("random shells: one boundary shell per cavity kept") {
    size_t with_cavities = 0;
    for (uint64_t seed = 0; seed < 60; ++seed) {
      INFO("seed " << seed);
      VoxelMask m = seed % 2 ? test::randomShells(seed, {14, 12, 10})
                             : test::randomBlobs(seed, {14, 12, 10});
      if (test::countInside(m) == 0) continue;
      VoxelMesherOptions fill, keep;
      fill.largest_component = keep.largest_component = true;
      keep.fill_cavities = false;
      auto a = meshVoxels(m, fill);
      auto b = meshVoxels(m, keep);
      REQUIRE(a.isOk());
      REQUIRE(b.isOk());
      requireGoodVoxelMesh(*a);
      requireGoodVoxelMesh(*b);
      REQUIRE(a->stats.cavities_filled == b->stats.cavities_kept);
      const MeshFacts fa = examineMesh(a->mesh), fb = examineMesh(b->mesh);
      REQUIRE(fa.shells == 1);
      REQUIRE(fb.shells == 1 + b->stats.cavities_kept);
      REQUIRE(a->stats.kept_voxels == b->stats.kept_voxels + a->stats.cavity_voxels_added);
      with_cavities += b->stats.cavities_kept > 0;
    }
    REQUIRE(with_cavities >= 5);  // the generator does make cavities
  }
}

TEST_CASE("voxel_mesher: downsampling counts on a hand-computed example", "[voxel_mesher]") {
  // 5 x 3 x 2 voxels, factors 2 x 2 x 2: output 3 x 2 x 1, blocks clipped at x = 4 and y = 2.
  VoxelMask m = emptyMask({5, 3, 2}, {0.5, 0.5, 1.0}, {1.0, 2.0, 3.0});
  auto set = [&](int64_t i, int64_t j, int64_t k) { m.inside[m.index(i, j, k)] = 1; };
  // Block (0,0): 8 voxels, 5 inside -> inside.
  set(0, 0, 0); set(1, 0, 0); set(0, 1, 0); set(1, 1, 1); set(0, 0, 1);
  // Block (1,0): 8 voxels, 4 inside -> outside (not strictly more than half).
  set(2, 0, 0); set(3, 1, 0); set(2, 0, 1); set(3, 1, 1);
  // Block (2,0): x clipped, 4 voxels, 3 inside -> inside.
  set(4, 0, 0); set(4, 1, 0); set(4, 1, 1);
  // Block (0,1): y clipped, 4 voxels, 2 inside -> outside.
  set(0, 2, 0); set(1, 2, 1);
  // Block (1,1): 4 voxels, 3 inside -> inside.
  set(2, 2, 0); set(3, 2, 0); set(3, 2, 1);
  // Block (2,1): 2 voxels (x and y clipped), 1 inside -> outside.
  set(4, 2, 1);
  auto d = downsampleMajority(m, {2, 2, 2});
  REQUIRE(d.isOk());
  REQUIRE(d->dims == std::array<int64_t, 3>{3, 2, 1});
  REQUIRE(d->inside == std::vector<uint8_t>{1, 0, 1, 0, 1, 0});
  REQUIRE(d->spacing[0] == Approx(1.0));
  REQUIRE(d->spacing[2] == Approx(2.0));
  REQUIRE(d->origin[0] == Approx(1.25));
  REQUIRE(d->origin[1] == Approx(2.25));
  REQUIRE(d->origin[2] == Approx(3.5));

  set(4, 2, 0);  // block (2,1) now 2 of 2 -> inside
  d = downsampleMajority(m, {2, 2, 2});
  REQUIRE(d.isOk());
  REQUIRE(d->inside == std::vector<uint8_t>{1, 0, 1, 0, 1, 1});

  // Factors larger than the grid: one block covering everything (21 of 30 voxels inside).
  set(0, 1, 1); set(1, 0, 1);
  REQUIRE(test::countInside(m) == 21);
  d = downsampleMajority(m, {8, 8, 8});
  REQUIRE(d.isOk());
  REQUIRE(d->dims == std::array<int64_t, 3>{1, 1, 1});
  REQUIRE(d->inside == std::vector<uint8_t>{1});

  // Factor 1 on every axis is the identity.
  d = downsampleMajority(m, {1, 1, 1});
  REQUIRE(d.isOk());
  REQUIRE(d->inside == m.inside);
  REQUIRE(d->origin == m.origin);

  // meshVoxels reports the counts.
  VoxelMesherOptions options;
  options.downsample = {2, 2, 2};
  auto r = meshVoxels(m, options);
  REQUIRE(r.isOk());
  REQUIRE(r->stats.input_voxels == 21);
  REQUIRE(r->stats.downsampled_voxels == 4);
}

TEST_CASE("voxel_mesher: largest_component keeps the largest", "[voxel_mesher]") {
  VoxelMask m = emptyMask({10, 5, 5});
  auto cube = [&](int64_t x0, int64_t size) {
    for (int64_t k = 0; k < size; ++k)
      for (int64_t j = 0; j < size; ++j)
        for (int64_t i = 0; i < size; ++i) m.inside[m.index(x0 + i, j, k)] = 1;
  };
  cube(0, 2);  // 8 voxels
  cube(4, 3);  // 27 voxels
  m.inside[m.index(9, 4, 4)] = 1;  // 1 voxel
  VoxelMesherOptions options;
  options.largest_component = true;
  auto r = meshVoxels(m, options);
  REQUIRE(r.isOk());
  requireGoodVoxelMesh(*r);
  REQUIRE(r->stats.components_found == 3);
  REQUIRE(r->stats.components_removed == 2);
  REQUIRE(r->stats.component_voxels_removed == 9);
  REQUIRE(r->stats.kept_voxels == 27);
  REQUIRE(r->mask.inside[r->mask.index(5, 1, 1)] == 1);
  REQUIRE(r->mask.inside[r->mask.index(0, 0, 0)] == 0);

  auto all = meshVoxels(m, {});
  REQUIRE(all.isOk());
  REQUIRE(all->stats.components_found == 3);
  REQUIRE(all->stats.components_removed == 0);
  REQUIRE(examineMesh(all->mesh).components == 3);

  // Ties: the component whose first voxel comes first in index order.
  VoxelMask tie = emptyMask({7, 2, 2});
  for (int64_t x : {0, 1, 4, 5}) tie.inside[tie.index(x, 0, 0)] = 1;
  r = meshVoxels(tie, options);
  REQUIRE(r.isOk());
  REQUIRE(r->mask.inside[r->mask.index(0, 0, 0)] == 1);
  REQUIRE(r->mask.inside[r->mask.index(4, 0, 0)] == 0);
}

TEST_CASE("voxel_mesher: a wrong label names it and lists the labels present",
          "[voxel_mesher]") {
  VoxelMask m = maskWith({4, 3, 2}, {{0, 0, 0}, {1, 0, 0}});
  LabelVolume v = test::labelVolumeFromMask(m, 7);
  v.data[5] = 9;
  auto s = selectVoxels(v, {{3}, std::nullopt});
  REQUIRE_FALSE(s.isOk());
  REQUIRE(s.status().code() == StatusCode::kInvalidArgument);
  const std::string& msg = s.status().message();
  INFO(msg);
  REQUIRE(msg.find("label 3") != std::string::npos);
  REQUIRE(msg.find("labels present") != std::string::npos);
  REQUIRE(msg.find("0 (21 voxels)") != std::string::npos);
  REQUIRE(msg.find("7 (2 voxels)") != std::string::npos);
  REQUIRE(msg.find("9 (1 voxels)") != std::string::npos);

  // Many labels: at most 20 listed, the rest announced.
  LabelVolume many;
  many.dims = {40, 1, 1};
  many.type = VoxelType::kInt16;
  many.data.resize(80);
  for (int16_t i = 0; i < 40; ++i) {
    const int16_t value = int16_t(100 + i);
    std::memcpy(&many.data[2 * size_t(i)], &value, 2);
  }
  s = selectVoxels(many, {{3, 4}, std::nullopt});
  REQUIRE_FALSE(s.isOk());
  const std::string& msg2 = s.status().message();
  INFO(msg2);
  REQUIRE(msg2.find("labels 3, 4") != std::string::npos);
  REQUIRE(msg2.find("119 (1 voxels)") != std::string::npos);
  REQUIRE(msg2.find("120 (") == std::string::npos);
  REQUIRE(msg2.find("and more") != std::string::npos);

  auto mesh = meshLabelVolume(v, {{3}, std::nullopt}, {});
  REQUIRE_FALSE(mesh.isOk());
  REQUIRE(mesh.status().message().find("label 3") != std::string::npos);
}

TEST_CASE("voxel_mesher: labels and thresholds select voxels", "[voxel_mesher]") {
  LabelVolume v;
  v.dims = {3, 2, 1};
  v.type = VoxelType::kFloat32;
  const float values[6] = {0.f, 1.5f, 2.f, 2.5f, -1.f, 2.f};
  v.data.resize(sizeof(values));
  std::memcpy(v.data.data(), values, sizeof(values));
  auto by_label = selectVoxels(v, {{2.0, 1.5}, std::nullopt});
  REQUIRE(by_label.isOk());
  REQUIRE(by_label->inside == std::vector<uint8_t>{0, 1, 1, 0, 0, 1});
  auto by_threshold = selectVoxels(v, {{}, 2.0});
  REQUIRE(by_threshold.isOk());
  REQUIRE(by_threshold->inside == std::vector<uint8_t>{0, 0, 1, 1, 0, 1});

  LabelVolume u = test::labelVolumeFromMask(maskWith({2, 2, 2}, {{1, 1, 1}}), 255, 10);
  auto t = selectVoxels(u, {{}, 128.0});
  REQUIRE(t.isOk());
  REQUIRE(test::countInside(*t) == 1);
  auto r = meshLabelVolume(u, {{255}, std::nullopt}, {});
  REQUIRE(r.isOk());
  REQUIRE(r->mesh.tetCount() == 6);

  SECTION("empty and ambiguous selections are rejected") {
    REQUIRE(selectVoxels(u, {}).status().code() == StatusCode::kInvalidArgument);
    REQUIRE(selectVoxels(u, {{255}, 1.0}).status().code() == StatusCode::kInvalidArgument);
    auto none = selectVoxels(u, {{}, 256.0});
    REQUIRE_FALSE(none.isOk());
    REQUIRE(none.status().message().find("threshold >= 256") != std::string::npos);
  }
  SECTION("volume data of the wrong size is rejected") {
    u.data.pop_back();
    REQUIRE(selectVoxels(u, {{255}, std::nullopt}).status().code() ==
            StatusCode::kInvalidArgument);
  }
}

TEST_CASE("voxel_mesher: empty inputs and bad factors are errors", "[voxel_mesher]") {
  LabelVolume empty;
  auto s = selectVoxels(empty, {{1}, std::nullopt});
  REQUIRE_FALSE(s.isOk());
  REQUIRE(s.status().code() == StatusCode::kInvalidArgument);
  REQUIRE(s.status().message().find("empty") != std::string::npos);

  VoxelMask nothing = emptyMask({3, 3, 3});
  auto r = meshVoxels(nothing, {});
  REQUIRE_FALSE(r.isOk());
  REQUIRE(r.status().code() == StatusCode::kInvalidArgument);
  REQUIRE(r.status().message().find("no voxel") != std::string::npos);

  REQUIRE(meshVoxels(VoxelMask{}, {}).status().code() == StatusCode::kInvalidArgument);

  VoxelMask one = maskWith({4, 4, 4}, {{1, 1, 1}});
  VoxelMesherOptions options;
  options.downsample = {2, 0, 1};
  r = meshVoxels(one, options);
  REQUIRE_FALSE(r.isOk());
  REQUIRE(r.status().code() == StatusCode::kInvalidArgument);
  REQUIRE(r.status().message().find("factor y = 0") != std::string::npos);
  REQUIRE(downsampleMajority(one, {-1, 1, 1}).status().code() == StatusCode::kInvalidArgument);

  // Downsampling that leaves nothing says so.
  options.downsample = {2, 2, 2};
  r = meshVoxels(one, options);
  REQUIRE_FALSE(r.isOk());
  REQUIRE(r.status().message().find("after downsampling") != std::string::npos);

  // A mask whose array does not match its dims.
  VoxelMask bad = one;
  bad.inside.resize(10);
  REQUIRE(meshVoxels(bad, {}).status().code() == StatusCode::kInvalidArgument);
  bad = one;
  bad.spacing[1] = 0;
  REQUIRE(meshVoxels(bad, {}).status().code() == StatusCode::kInvalidArgument);
}

TEST_CASE("voxel_mesher: the liver CT at 12 x 12 x 5 and 4 x 4 x 5", "[voxel_mesher][data]") {
  const std::string path = test::fetchedDataPath("liver.inr.gz");
  if (path.empty()) {
    WARN("data/liver.inr.gz not fetched (scripts/setup): skipped");
    return;
  }
  auto volume = io::readLabelVolume(path);
  REQUIRE(volume.isOk());
  // The error for a label that is not there lists the liver's labels.
  auto wrong = meshLabelVolume(*volume, {{200}, std::nullopt}, {});
  REQUIRE_FALSE(wrong.isOk());
  INFO(wrong.status().message());
  REQUIRE(wrong.status().message().find("255 (") != std::string::npos);
  REQUIRE(wrong.status().message().find("127 (") != std::string::npos);

  VoxelMesherOptions options;
  options.largest_component = true;
  options.downsample = {12, 12, 5};
  auto coarse = meshLabelVolume(*volume, {{255}, std::nullopt}, options);
  REQUIRE(coarse.isOk());
  REQUIRE(coarse->stats.input_voxels > 3000000);
  REQUIRE(coarse->stats.layers == 22);
  REQUIRE(coarse->mesh.tetCount() == Approx(26000).epsilon(0.05));
  requireGoodVoxelMesh(*coarse);

  options.downsample = {4, 4, 5};
  auto medium = meshLabelVolume(*volume, {{255}, std::nullopt}, options);
  REQUIRE(medium.isOk());
  REQUIRE(medium->stats.layers == 22);
  REQUIRE(medium->mesh.tetCount() == Approx(237000).epsilon(0.05));
  test::requireValidTetMesh(medium->mesh);
  REQUIRE(countCriticalVertices(medium->mask) == 0);
}
