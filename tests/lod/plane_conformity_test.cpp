// Tests of plane conformity (lod/src/plane_conformity.cpp, plane_overlay.cpp): slabs meshed
// independently (one voxel layer each, on different grids, mirrored, rotated, far from the
// origin) are made to carry the same triangles on their shared planes and assembled into one
// valid layered level.
#include "tetlod/lod/plane_conformity.h"

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <set>
#include <vector>

#include "../../lod/src/plane_flips.h"
#include "../../lod/src/plane_overlay.h"
#include "liver_fixture.h"
#include "mesh_asserts.h"
#include "random_volumes.h"
#include "tetlod/lod/layered_model.h"
#include "tetlod/lod/mesh_check.h"
#include "tetlod/lod/predicates.h"
#include "tetlod/lod/voxel_mesher.h"

using namespace tetlod;
using namespace tetlod::lod;

namespace {

/// How one voxel layer is placed in the plane.
struct LayerPlacement {
  double spacing = 1.0;             ///< voxel size in x and y
  std::array<double, 2> corner{0, 0};  ///< position of the grid corner of voxel (0, 0)
  bool mirror = false;              ///< mesh the x-mirrored mask, then mirror back (other diagonals)
  double rotation = 0;              ///< radians about `pivot`, applied last
  std::array<double, 2> pivot{0, 0};
  bool make_manifold = true;        ///< voxel mesher's manifold repair on this layer alone
};

/// A footprint (dims {nx, ny, 1}) as a voxel mask.
VoxelMask footprint(const std::vector<std::string>& rows) {
  VoxelMask mask = test::emptyMask({int64_t(rows[0].size()), int64_t(rows.size()), 1});
  for (size_t y = 0; y < rows.size(); ++y)
    for (size_t x = 0; x < rows[y].size(); ++x)
      if (rows[y][x] == '#') mask.inside[mask.index(int64_t(x), int64_t(y), 0)] = 1;
  return mask;
}

/// One z slice of a seeded random volume as a footprint (the first non-empty from the middle).
VoxelMask randomFootprint(uint64_t seed, test::Dims dims) {
  const VoxelMask volume = test::randomVolume(seed, dims);
  VoxelMask mask = test::emptyMask({volume.dims[0], volume.dims[1], 1});
  for (int64_t d = 0; d < volume.dims[2]; ++d) {
    const int64_t k = (volume.dims[2] / 2 + d) % volume.dims[2];
    size_t count = 0;
    for (int64_t y = 0; y < volume.dims[1]; ++y)
      for (int64_t x = 0; x < volume.dims[0]; ++x) {
        mask.inside[mask.index(x, y, 0)] = volume.inside[volume.index(x, y, k)];
        count += mask.inside[mask.index(x, y, 0)];
      }
    if (count > 0) return mask;
  }
  mask.inside[0] = 1;
  return mask;
}

/// The footprint as the voxel mesher's manifold repair leaves it (2D well-composed).
VoxelMask repaired(const VoxelMask& mask) {
  auto result = meshVoxels(mask, VoxelMesherOptions{});
  REQUIRE(result.isOk());
  return result->mask;
}

/// Each voxel split into 2 x 2 (same region, half the spacing).
VoxelMask upsampled(const VoxelMask& mask) {
  VoxelMask out = test::emptyMask({2 * mask.dims[0], 2 * mask.dims[1], 1});
  for (int64_t y = 0; y < out.dims[1]; ++y)
    for (int64_t x = 0; x < out.dims[0]; ++x)
      out.inside[out.index(x, y, 0)] = mask.inside[mask.index(x / 2, y / 2, 0)];
  return out;
}

/// A one-layer slab between planes `bottom_plane` (z_bottom) and bottom_plane + 1 (z_top).
SlabMesh layerSlab(const VoxelMask& footprint_mask, const LayerPlacement& place,
                   size_t bottom_plane, float z_bottom, float z_top) {
  VoxelMask mask = footprint_mask;
  const int64_t nx = mask.dims[0];
  if (place.mirror)
    for (int64_t y = 0; y < mask.dims[1]; ++y)
      for (int64_t x = 0; x < nx; ++x)
        mask.inside[mask.index(x, y, 0)] = footprint_mask.inside[footprint_mask.index(nx - 1 - x, y, 0)];
  // Corners at index * spacing exactly; the mirror maps corner i to nx - i.
  mask.spacing = {1.0, 1.0, 1.0};
  mask.origin = {0.5, 0.5, 0.5};
  VoxelMesherOptions options;
  options.make_manifold = place.make_manifold;
  options.fill_cavities = false;
  auto result = meshVoxels(mask, options);
  REQUIRE(result.isOk());
  const TetMesh& mesh = result->mesh;
  SlabMesh slab;
  slab.bottom_plane = bottom_plane;
  slab.top_plane = bottom_plane + 1;
  slab.z_bottom = z_bottom;
  slab.z_top = z_top;
  const double c = std::cos(place.rotation), s = std::sin(place.rotation);
  for (size_t v = 0; v < mesh.vertexCount(); ++v) {
    double ix = mesh.positions[3 * v], iy = mesh.positions[3 * v + 1];
    if (place.mirror) ix = double(nx) - ix;
    double x = place.corner[0] + ix * place.spacing, y = place.corner[1] + iy * place.spacing;
    if (place.rotation != 0) {
      const double dx = x - place.pivot[0], dy = y - place.pivot[1];
      x = place.pivot[0] + c * dx - s * dy;
      y = place.pivot[1] + s * dx + c * dy;
    }
    const bool top = mesh.positions[3 * v + 2] > 0.5f;
    slab.addVertex({float(x), float(y), top ? z_top : z_bottom},
                   uint32_t(top ? slab.top_plane : slab.bottom_plane), uint32_t(v));
  }
  slab.tets = mesh.tets;
  if (place.mirror)
    for (size_t t = 0; t < slab.tetCount(); ++t) std::swap(slab.tets[4 * t], slab.tets[4 * t + 1]);
  return slab;
}

double slabVolume(const SlabMesh& slab) {
  double sum = 0;
  for (size_t t = 0; t < slab.tetCount(); ++t) {
    std::array<double, 3> p[4];
    for (int k = 0; k < 4; ++k)
      for (int i = 0; i < 3; ++i) p[k][i] = slab.positions[3 * slab.tets[4 * t + k] + i];
    const double a[3] = {p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]};
    const double b[3] = {p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]};
    const double d[3] = {p[3][0] - p[0][0], p[3][1] - p[0][1], p[3][2] - p[0][2]};
    sum += (a[0] * (b[1] * d[2] - b[2] * d[1]) - a[1] * (b[0] * d[2] - b[2] * d[0]) +
            a[2] * (b[0] * d[1] - b[1] * d[0])) / 6.0;
  }
  return sum;
}

using Point2 = std::array<float, 2>;
using Tri2 = std::array<Point2, 3>;

/// The triangles a slab has on one of its planes, as sorted (x, y) triples.
std::vector<Tri2> planeTriangles(const SlabMesh& slab, bool top) {
  const uint32_t plane = uint32_t(top ? slab.top_plane : slab.bottom_plane);
  std::vector<Tri2> out;
  for (size_t t = 0; t < slab.tetCount(); ++t) {
    std::vector<Point2> on;
    for (int k = 0; k < 4; ++k) {
      const uint32_t v = slab.tets[4 * t + k];
      if (slab.vertex_plane[v] == plane) on.push_back({slab.positions[3 * v], slab.positions[3 * v + 1]});
    }
    if (on.size() != 3) continue;
    std::sort(on.begin(), on.end());
    out.push_back({on[0], on[1], on[2]});
  }
  std::sort(out.begin(), out.end());
  return out;
}

bool strictlyInside(const Tri2& t, const double q[2]) {
  double a[2] = {t[0][0], t[0][1]}, b[2] = {t[1][0], t[1][1]}, c[2] = {t[2][0], t[2][1]};
  if (orient2d(a, b, c) < 0) std::swap(b, c);
  return orient2d(a, b, q) > 0 && orient2d(b, c, q) > 0 && orient2d(c, a, q) > 0;
}

/// Number of triangles of `a` not in `b` whose centroid lies strictly inside a triangle of `b`
/// (0 when both are parts of one triangulation). `b` is binned in a uniform grid by bounding box.
size_t overlappingTriangles(const std::vector<Tri2>& a, const std::vector<Tri2>& b) {
  if (a.empty() || b.empty()) return 0;
  float lo[2] = {b[0][0][0], b[0][0][1]}, hi[2] = {lo[0], lo[1]};
  for (const Tri2& u : b)
    for (const Point2& p : u)
      for (int i = 0; i < 2; ++i) {
        lo[i] = std::min(lo[i], p[i]);
        hi[i] = std::max(hi[i], p[i]);
      }
  const int n = std::max(1, int(std::sqrt(double(b.size()))));
  auto cell = [&](double v, int i) {
    const int c = hi[i] > lo[i] ? int((v - lo[i]) / (hi[i] - lo[i]) * n) : 0;
    return std::clamp(c, 0, n - 1);
  };
  std::vector<std::vector<uint32_t>> bins(size_t(n) * size_t(n));
  for (size_t t = 0; t < b.size(); ++t) {
    const Tri2& u = b[t];
    const int x0 = cell(std::min({u[0][0], u[1][0], u[2][0]}), 0);
    const int x1 = cell(std::max({u[0][0], u[1][0], u[2][0]}), 0);
    const int y0 = cell(std::min({u[0][1], u[1][1], u[2][1]}), 1);
    const int y1 = cell(std::max({u[0][1], u[1][1], u[2][1]}), 1);
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) bins[size_t(y) * size_t(n) + size_t(x)].push_back(uint32_t(t));
  }
  size_t count = 0;
  for (const Tri2& t : a) {
    if (std::binary_search(b.begin(), b.end(), t)) continue;
    const double q[2] = {(double(t[0][0]) + t[1][0] + t[2][0]) / 3.0,
                         (double(t[0][1]) + t[1][1] + t[2][1]) / 3.0};
    if (q[0] < lo[0] || q[0] > hi[0] || q[1] < lo[1] || q[1] > hi[1]) continue;
    for (uint32_t u : bins[size_t(cell(q[1], 1)) * size_t(n) + size_t(cell(q[0], 0))])
      if (strictlyInside(b[u], q)) {
        ++count;
        break;
      }
  }
  return count;
}

struct Expectation {
  std::vector<double> planes;     ///< z of the level's planes
  bool same_regions = false;      ///< both sides of each shared plane cover the same region
};

/// Runs conformSlabs on a copy of `slabs` and checks everything the result must satisfy.
PlaneConformityStats requireConformed(const std::vector<SlabMesh>& slabs, const Expectation& expect) {
  std::vector<SlabMesh> out = slabs;
  PlaneConformityStats stats;
  const Status status = conformSlabs(out, &stats);
  INFO(status.toString());
  REQUIRE(status.isOk());
  // Deterministic: the same result a second time.
  std::vector<SlabMesh> again = slabs;
  REQUIRE(conformSlabs(again).isOk());
  for (size_t i = 0; i < slabs.size(); ++i) {
    REQUIRE(again[i].positions == out[i].positions);
    REQUIRE(again[i].tets == out[i].tets);
  }
  // The level is valid and layered on the expected planes.
  const TetMesh level = assembleLevel(out, 7);
  test::requireValidTetMesh(level);
  const MeshReport report = checkTetMesh(level);
  REQUIRE(report.layers.layered);
  REQUIRE(report.layers.planes.size() == expect.planes.size());
  for (size_t p = 0; p < expect.planes.size(); ++p)
    REQUIRE(report.layers.planes[p] == Approx(expect.planes[p]).margin(1e-6));
  REQUIRE(level.tet_labels == std::vector<int32_t>(level.tetCount(), 7));
  // Counts.
  size_t before_tets = 0, after_tets = 0;
  for (size_t i = 0; i < slabs.size(); ++i) {
    before_tets += slabs[i].tetCount();
    after_tets += out[i].tetCount();
  }
  REQUIRE(stats.tets_before == before_tets);
  REQUIRE(stats.tets_after == after_tets);
  REQUIRE(level.tetCount() == after_tets);
  REQUIRE(assembleLevel(slabs, 7).vertexCount() + stats.steiner_vertices == level.vertexCount());
  for (size_t i = 0; i < slabs.size(); ++i) {
    // Each slab keeps its volume, its invariants, and its own validity.
    // Rounding a crossing point to float moves the region's boundary by up to half a float
    // step: far from the origin that is more than 1e-6 of the volume.
    const double v0 = slabVolume(slabs[i]), v1 = slabVolume(out[i]);
    double max_coord = 0;
    for (float c : slabs[i].positions) max_coord = std::max(max_coord, double(std::abs(c)));
    const double moved = double(out[i].vertexCount() - slabs[i].vertexCount()) * max_coord *
                         std::ldexp(1.0, -24) * double(slabs[i].z_top - slabs[i].z_bottom);
    REQUIRE(std::abs(v1 - v0) <= 1e-6 * std::abs(v0) + moved);
    if (checkTetMesh(toTetMesh(slabs[i])).valid()) test::requireValidTetMesh(toTetMesh(out[i]));
    for (size_t v = 0; v < out[i].vertexCount(); ++v) {
      const bool top = out[i].vertex_plane[v] == out[i].top_plane;
      REQUIRE((top || out[i].vertex_plane[v] == out[i].bottom_plane));
      REQUIRE(out[i].positions[3 * v + 2] == (top ? out[i].z_top : out[i].z_bottom));
      if (v >= slabs[i].vertexCount()) {
        REQUIRE(out[i].input_vertex[v] == kNoInputVertex);
        REQUIRE(out[i].vertex_flags[v] == 0);
      } else {
        REQUIRE(out[i].input_vertex[v] == slabs[i].input_vertex[v]);
      }
    }
  }
  // Both sides of every shared plane carry the same triangles where they meet.
  for (size_t i = 0; i + 1 < out.size(); ++i) {
    if (out[i].top_plane != out[i + 1].bottom_plane) continue;
    const auto below = planeTriangles(out[i], true), above = planeTriangles(out[i + 1], false);
    if (expect.same_regions) {
      REQUIRE(below == above);
    } else {
      REQUIRE(overlappingTriangles(below, above) == 0);
      REQUIRE(overlappingTriangles(above, below) == 0);
    }
  }
  // Conforming again is a no-op.
  std::vector<SlabMesh> twice = out;
  PlaneConformityStats stats2;
  REQUIRE(conformSlabs(twice, &stats2).isOk());
  REQUIRE(stats2.planes_changed == 0);
  for (size_t i = 0; i < out.size(); ++i) REQUIRE(twice[i].tets == out[i].tets);
  return stats;
}

void printStats(const char* name, const PlaneConformityStats& s) {
  std::printf("plane conformity %-28s planes %zu changed %zu crossings %zu on-edge %zu "
              "rounding %zu steiner %zu tets %zu -> %zu (%.1f ms)\n",
              name, s.planes, s.planes_changed, s.crossings, s.points_on_edges,
              s.rounding_repairs, s.steiner_vertices, s.tets_before, s.tets_after,
              1e3 * s.seconds);
}

const std::vector<std::string> kShapeA = {
    "..######..",  //
    ".########.",  //
    "###....###",  //
    "###....###",  //
    "##########",  //
    "##########",  //
    "..##..##..",  //
    "..##..##..",  //
};

const std::vector<std::string> kShapeB = {
    "...#######....",  //
    "..#########...",  //
    ".####...#####.",  //
    "####.....#####",  //
    "####.....#####",  //
    "##############",  //
    ".############.",  //
    "..##########..",  //
    "...###..###...",  //
};

}  // namespace

TEST_CASE("plane conformity: slabs of one voxel mesh already agree and are left unchanged") {
  const VoxelMask volume = test::randomBlobs(11, {12, 11, 4});
  auto meshed = meshVoxels(volume, VoxelMesherOptions{});
  REQUIRE(meshed.isOk());
  auto model = analyzeLayeredModel(meshed->mesh);
  REQUIRE(model.isOk());
  std::vector<SlabMesh> slabs;
  for (size_t layer = 0; layer < model->layerCount(); ++layer) {
    LayerSlab slab_range;
    slab_range.first_layer = layer;
    slab_range.layer_count = 1;
    auto slab = extractSlab(meshed->mesh, *model, slab_range, layer);
    REQUIRE(slab.isOk());
    slabs.push_back(std::move(slab).value());
  }
  REQUIRE(slabs.size() >= 2);
  std::vector<SlabMesh> out = slabs;
  PlaneConformityStats stats;
  REQUIRE(conformSlabs(out, &stats).isOk());
  CHECK(stats.planes == slabs.size() - 1);
  CHECK(stats.planes_changed == 0);
  CHECK(stats.crossings == 0);
  CHECK(stats.points_on_edges == 0);
  CHECK(stats.steiner_vertices == 0);
  CHECK(stats.tets_after == stats.tets_before);
  for (size_t i = 0; i < slabs.size(); ++i) {
    REQUIRE(out[i].positions == slabs[i].positions);
    REQUIRE(out[i].tets == slabs[i].tets);
  }
  const TetMesh level = assembleLevel(out, 1);
  test::requireValidTetMesh(level);
  CHECK(level.tetCount() == meshed->mesh.tetCount());
  CHECK(level.vertexCount() == meshed->mesh.vertexCount());
  Expectation expect;
  expect.planes = model->planes;
  requireConformed(slabs, expect);
}

TEST_CASE("plane conformity: mirrored Kuhn split on the same footprint, every cell's diagonals cross") {
  const VoxelMask shape = repaired(footprint(kShapeA));
  size_t cells = 0;
  for (uint8_t v : shape.inside) cells += v;
  LayerPlacement mirrored;
  mirrored.mirror = true;
  const std::vector<SlabMesh> slabs = {layerSlab(shape, LayerPlacement{}, 0, 0.0f, 1.0f),
                                       layerSlab(shape, mirrored, 1, 1.0f, 2.0f)};
  Expectation expect;
  expect.planes = std::vector<double>{0.0, 1.0, 2.0};
  expect.same_regions = true;
  const PlaneConformityStats stats = requireConformed(slabs, expect);
  printStats("mirrored diagonals", stats);
  CHECK(stats.planes == 1);
  // The two sides agree after one 2-2 flip per cell (the mirrored side takes the Kuhn diagonal,
  // which the symbolic perturbation prefers on a cocircular square): no overlay, no new vertex.
  CHECK(stats.flips == cells);
  CHECK(stats.inserted_vertices == 0);
  CHECK(stats.planes_changed == 0);
  CHECK(stats.crossings == 0);
  CHECK(stats.steiner_vertices == 0);
  CHECK(stats.tets_after == stats.tets_before);
}

TEST_CASE("plane conformity: nested grids (spacing 1 and 0.5) give points on edges and collinear "
          "overlaps, no crossing") {
  const VoxelMask shape = repaired(footprint(kShapeB));
  LayerPlacement fine;
  fine.spacing = 0.5;
  const std::vector<SlabMesh> slabs = {layerSlab(shape, LayerPlacement{}, 0, 0.0f, 1.0f),
                                       layerSlab(upsampled(shape), fine, 1, 1.0f, 1.5f)};
  Expectation expect;
  expect.planes = std::vector<double>{0.0, 1.0, 1.5};
  expect.same_regions = true;
  const PlaneConformityStats stats = requireConformed(slabs, expect);
  printStats("nested grids", stats);
  // The flips insert the fine vertices into the coarse side and flip it to the fine side's
  // triangles; the overlay has nothing left to do.
  CHECK(stats.inserted_vertices > 0);
  CHECK(stats.planes_changed == 0);
  CHECK(stats.crossings == 0);
  CHECK(stats.steiner_vertices == 0);
  // The coarse side gets every fine vertex; the fine side's triangles are already the overlay.
  std::vector<SlabMesh> out = slabs;
  REQUIRE(conformSlabs(out).isOk());
  CHECK(out[1].tets == slabs[1].tets);
  CHECK(out[0].tetCount() > slabs[0].tetCount());
}

TEST_CASE("plane conformity: different grids (spacing 1 and 0.7, offset) cross everywhere") {
  LayerPlacement offset;
  offset.spacing = 0.7;
  offset.corner = {0.31, 0.17};
  const std::vector<SlabMesh> slabs = {
      layerSlab(footprint(kShapeA), LayerPlacement{}, 0, 0.0f, 1.0f),
      layerSlab(footprint(kShapeB), offset, 1, 1.0f, 1.7f)};
  Expectation expect;
  expect.planes = std::vector<double>{0.0, 1.0, double(1.7f)};
  const PlaneConformityStats stats = requireConformed(slabs, expect);
  printStats("grids 1 / 0.7 offset", stats);
  // Each side takes the other's vertices and flips towards the common constrained Delaunay
  // triangulation; the overlay then splits what no flip could reach.
  CHECK(stats.inserted_vertices > 100);
  CHECK(stats.flips > 100);
  CHECK(stats.planes_changed <= 1);
  CHECK(stats.tets_after > stats.tets_before);
}

TEST_CASE("plane conformity: three stacked slabs, the middle one refined on both planes") {
  LayerPlacement middle;
  middle.spacing = 0.7;
  middle.corner = {0.31, 0.17};
  LayerPlacement upper;
  upper.spacing = 1.1;
  upper.corner = {-0.23, 0.41};
  upper.rotation = 0.21;
  upper.pivot = {5, 4};
  const std::vector<SlabMesh> slabs = {
      layerSlab(footprint(kShapeA), LayerPlacement{}, 0, 0.0f, 1.0f),
      layerSlab(footprint(kShapeB), middle, 1, 1.0f, 1.7f),
      layerSlab(footprint(kShapeA), upper, 2, 1.7f, 2.5f)};
  Expectation expect;
  expect.planes = std::vector<double>{0.0, 1.0, double(1.7f), 2.5};
  const PlaneConformityStats stats = requireConformed(slabs, expect);
  printStats("three slabs", stats);
  CHECK(stats.planes == 2);
  CHECK(stats.planes_changed == 2);
  // Some T2 tet of the middle slab was split along both its bottom and its top edge: a piece
  // has a new vertex on each plane.
  std::vector<SlabMesh> out = slabs;
  REQUIRE(conformSlabs(out).isOk());
  const SlabMesh& m = out[1];
  const size_t old_vertices = slabs[1].vertexCount();
  size_t both = 0;
  for (size_t t = 0; t < m.tetCount(); ++t) {
    bool new_bottom = false, new_top = false;
    size_t bottom = 0;
    for (int k = 0; k < 4; ++k) {
      const uint32_t v = m.tets[4 * t + k];
      const bool on_bottom = m.vertex_plane[v] == m.bottom_plane;
      bottom += on_bottom;
      if (v >= old_vertices) (on_bottom ? new_bottom : new_top) = true;
    }
    if (bottom == 2 && new_bottom && new_top) ++both;
  }
  CHECK(both > 0);
}

TEST_CASE("plane conformity: random footprints on rotated grids, several seeds") {
  for (uint64_t seed = 1; seed <= 8; ++seed) {
    INFO("seed " << seed);
    LayerPlacement upper;
    upper.spacing = 0.6 + 0.1 * double(seed % 4);
    upper.corner = {0.13 * double(seed % 3), -0.29};
    upper.rotation = 0.05 + 0.17 * double(seed);
    upper.pivot = {6, 6};
    const std::vector<SlabMesh> slabs = {
        layerSlab(randomFootprint(seed, {12, 12, 5}), LayerPlacement{}, 3, 2.0f, 3.0f),
        layerSlab(randomFootprint(seed + 1000, {14, 14, 5}), upper, 4, 3.0f, 3.25f)};
    Expectation expect;
    expect.planes = std::vector<double>{2.0, 3.0, 3.25};
    const PlaneConformityStats stats = requireConformed(slabs, expect);
    if (seed == 1) printStats("random rotated (seed 1)", stats);
  }
}

TEST_CASE("plane conformity: far from the origin, rounded crossing points are split again") {
  // At x ~ 1000 a float step is 6e-5 mm: rounded crossings land off their edges and cause new
  // crossings and points on edges, which the later rounds split too.
  size_t repairs = 0;
  for (uint64_t seed = 1; seed <= 4; ++seed) {
    INFO("seed " << seed);
    LayerPlacement lower;
    lower.corner = {1000.0, 2000.0};
    LayerPlacement upper;
    upper.spacing = 0.7;
    upper.corner = {1000.31, 2000.17};
    upper.rotation = 0.37 * double(seed);
    upper.pivot = {1006, 2006};
    const std::vector<SlabMesh> slabs = {
        layerSlab(randomFootprint(seed + 50, {12, 12, 5}), lower, 0, 0.0f, 1.0f),
        layerSlab(randomFootprint(seed + 60, {16, 16, 5}), upper, 1, 1.0f, 2.0f)};
    Expectation expect;
    expect.planes = std::vector<double>{0.0, 1.0, 2.0};
    const PlaneConformityStats stats = requireConformed(slabs, expect);
    repairs += stats.rounding_repairs;
    if (seed == 1) printStats("far from origin (seed 1)", stats);
  }
  std::printf("plane conformity far from origin: %zu rounding repairs over 4 seeds\n", repairs);
}

TEST_CASE("plane conformity: slabs that share no plane are not touched") {
  LayerPlacement offset;
  offset.spacing = 0.7;
  offset.corner = {0.31, 0.17};
  std::vector<SlabMesh> slabs = {layerSlab(footprint(kShapeA), LayerPlacement{}, 0, 0.0f, 1.0f),
                                 layerSlab(footprint(kShapeB), offset, 2, 2.0f, 3.0f)};
  const std::vector<SlabMesh> before = slabs;
  PlaneConformityStats stats;
  REQUIRE(conformSlabs(slabs, &stats).isOk());
  CHECK(stats.planes == 0);
  for (size_t i = 0; i < slabs.size(); ++i) CHECK(slabs[i].tets == before[i].tets);
  const TetMesh level = assembleLevel(slabs, 2);
  CHECK(level.vertexCount() == before[0].vertexCount() + before[1].vertexCount());
  test::requireValidTetMesh(level);
}

TEST_CASE("plane conformity: invalid slabs are reported, not crashed on") {
  const SlabMesh good = layerSlab(footprint(kShapeA), LayerPlacement{}, 0, 0.0f, 1.0f);
  LayerPlacement mirrored;
  mirrored.mirror = true;
  const SlabMesh upper = layerSlab(footprint(kShapeA), mirrored, 1, 1.0f, 2.0f);
  {
    std::vector<SlabMesh> slabs = {good, upper};
    slabs[1].vertex_plane[0] = 7;
    const Status status = conformSlabs(slabs);
    CHECK(status.code() == StatusCode::kInvalidArgument);
    CHECK(status.message().find("plane 7") != std::string::npos);
  }
  {
    std::vector<SlabMesh> slabs = {good, upper};
    slabs[0].tets[5] = 1u << 30;
    CHECK(conformSlabs(slabs).code() == StatusCode::kOutOfRange);
  }
  {
    std::vector<SlabMesh> slabs = {good, upper};
    slabs[0].input_vertex.pop_back();
    CHECK(conformSlabs(slabs).code() == StatusCode::kInvalidArgument);
  }
  {
    // A second top vertex at the (x, y) of another one.
    std::vector<SlabMesh> slabs = {good, upper};
    uint32_t a = UINT32_MAX, b = UINT32_MAX;
    for (size_t t = 0; t < slabs[0].tetCount() && b == UINT32_MAX; ++t)
      for (int k = 0; k < 4; ++k) {
        const uint32_t v = slabs[0].tets[4 * t + k];
        if (slabs[0].vertex_plane[v] != 1) continue;
        if (a == UINT32_MAX) a = v;
        else if (v != a && b == UINT32_MAX) b = v;
      }
    REQUIRE(b != UINT32_MAX);
    slabs[0].positions[3 * b] = slabs[0].positions[3 * a];
    slabs[0].positions[3 * b + 1] = slabs[0].positions[3 * a + 1];
    const Status status = conformSlabs(slabs);
    CHECK(status.code() == StatusCode::kInvalidArgument);
    CHECK(status.message().find("same (x, y)") != std::string::npos);
  }
  {
    std::vector<SlabMesh> slabs = {good, upper};
    slabs[1].positions[0] = std::nanf("");
    CHECK(conformSlabs(slabs).code() == StatusCode::kNonFinite);
  }
}

namespace {

// Two random footprints `far` mm from the origin, the upper one on a finer grid rotated by an
// angle that depends on the seed.
std::vector<SlabMesh> farLayerSlabs(uint64_t seed, double far) {
  LayerPlacement lower;
  lower.corner = {far, far};
  LayerPlacement upper;
  upper.spacing = 0.7;
  upper.corner = {far + 0.31, far + 0.17};
  upper.rotation = 0.37 * double(seed);
  upper.pivot = {far + 6, far + 6};
  return {layerSlab(randomFootprint(seed + 50, {12, 12, 5}), lower, 0, 0.0f, 1.0f),
          layerSlab(randomFootprint(seed + 60, {16, 16, 5}), upper, 1, 1.0f, 2.0f)};
}

// Every slab of `slabs` as in `before`, every array of it (a failed conformity's promise).
void requireSameSlabs(const std::vector<SlabMesh>& slabs, const std::vector<SlabMesh>& before) {
  REQUIRE(slabs.size() == before.size());
  for (size_t i = 0; i < slabs.size(); ++i) {
    CHECK(slabs[i].tets == before[i].tets);
    CHECK(slabs[i].positions == before[i].positions);
    CHECK(slabs[i].input_vertex == before[i].input_vertex);
    CHECK(slabs[i].vertex_plane == before[i].vertex_plane);
    CHECK(slabs[i].vertex_flags == before[i].vertex_flags);
    CHECK(slabs[i].top_plane == before[i].top_plane);
    CHECK(slabs[i].bottom_plane == before[i].bottom_plane);
  }
}

}  // namespace

TEST_CASE("plane conformity: 10 km from the origin, crossings are rounded to a float neighbour "
          "that keeps the faces simple") {
  size_t repairs = 0;
  for (uint64_t seed = 1; seed <= 6; ++seed) {
    INFO("seed " << seed);
    // A float step is 1e-3 mm here, 1/700 of the upper grid's cell.
    const std::vector<SlabMesh> slabs = farLayerSlabs(seed, 1e4);
    Expectation expect;
    expect.planes = std::vector<double>{0.0, 1.0, 2.0};
    repairs += requireConformed(slabs, expect).rounding_repairs;
  }
  std::printf("plane conformity 10 km from the origin: %zu crossings rounded to another float\n",
              repairs);
  CHECK(repairs > 0);
}

TEST_CASE("plane conformity: 100 km from the origin (cells of 90 float steps), valid or a clear "
          "internal error") {
  size_t ok = 0;
  for (uint64_t seed = 1; seed <= 6; ++seed) {
    INFO("seed " << seed);
    std::vector<SlabMesh> slabs = farLayerSlabs(seed, 1e5);
    const std::vector<SlabMesh> before = slabs;
    const Status status = conformSlabs(slabs);
    if (status.isOk()) {
      test::requireValidTetMesh(assembleLevel(slabs, 1));
      ++ok;
    } else {
      requireSameSlabs(slabs, before);
      CHECK(status.code() == StatusCode::kInternal);
      CHECK(status.message().find("plane 1 (z = 1)") != std::string::npos);
    }
  }
  std::printf("plane conformity 100 km from the origin: %zu of 6 seeds conform\n", ok);
}

TEST_CASE("plane conformity: a failed conformity gives every slab back as it was") {
  // 4 000 km from the origin a cell is a few float steps: the overlay's rounded crossings
  // cannot all be split, and the error must leave the slabs as given (they are kept packed
  // while the conformity works).
  size_t failures = 0;
  for (uint64_t seed = 1; seed <= 6; ++seed) {
    INFO("seed " << seed);
    std::vector<SlabMesh> slabs = farLayerSlabs(seed, 4e6);
    const std::vector<SlabMesh> before = slabs;
    PlaneConformityStats stats;
    const Status status = conformSlabs(slabs, &stats);
    if (status.isOk()) continue;
    ++failures;
    CHECK(stats.failed_plane == 1);
    requireSameSlabs(slabs, before);
  }
  CHECK(failures > 0);
}

TEST_CASE("plane conformity: an edge crossing 200 edges of the other side is split at all of "
          "them in one round") {
  // Side 0: one long, slightly slanted edge; side 1: 200 short vertical edges across it. Split
  // one crossing per segment and round, this needed 200 rounds (more than the limit of 64).
  detail::PlaneOverlayInput input;
  input.plane_name = "comb";
  input.points.push_back({0.0f, 0.0f});
  input.points.push_back({201.0f, 1.0f});
  input.sides[0].edges.push_back({0, 1});
  const int kTeeth = 200;
  for (int k = 1; k <= kTeeth; ++k) {
    input.points.push_back({float(k) + 0.25f, -3.0f});
    input.points.push_back({float(k) + 0.25f, 3.0f});
    input.sides[1].edges.push_back(
        {uint32_t(input.points.size() - 2), uint32_t(input.points.size() - 1)});
  }
  auto overlay = detail::overlayPlaneTriangulations(input);
  INFO(overlay.status().toString());
  REQUIRE(overlay.isOk());
  CHECK(overlay->crossings == size_t(kTeeth));
  CHECK(overlay->rounds <= 3);
  // The long edge passes through every crossing point, in order along x; every tooth through
  // its own one.
  const auto& line = overlay->edge_pieces[0][0];
  REQUIRE(line.size() == size_t(kTeeth) + 2);
  for (size_t k = 0; k + 1 < line.size(); ++k)
    CHECK(overlay->points[line[k]][0] < overlay->points[line[k + 1]][0]);
  for (int k = 0; k < kTeeth; ++k) {
    const auto& tooth = overlay->edge_pieces[1][size_t(k)];
    REQUIRE(tooth.size() == 3);
    CHECK(tooth[1] == line[size_t(k) + 1]);
    CHECK(overlay->points[tooth[1]][0] == float(k + 1) + 0.25f);
  }
}

TEST_CASE("plane conformity: overlay of a dense fan far from the origin splits until no "
          "crossing is left") {
  // Side 1: a fan of segments from one vertex, 0.5 to 1.4 float steps apart where side 0's segments
  // cross them, so the rounded crossing points land past the neighbouring rays and cause new
  // crossings and points on segments in later rounds.
  detail::PlaneOverlayInput input;
  input.plane_name = "fan";
  const float X = 1e5f, Y = 1e5f;
  input.points.push_back({X, Y - 1.0f});
  for (int k = 0; k < 24; ++k) {
    input.points.push_back({X - 0.2f + 0.016f * float(k), Y + 1.0f});
    input.sides[1].edges.push_back({0, uint32_t(input.points.size() - 1)});
  }
  for (int j = 0; j < 10; ++j) {
    input.points.push_back({X - 0.2f, Y - 0.5f + 0.1f * float(j)});
    input.points.push_back({X + 0.2f, Y - 0.49f + 0.1f * float(j)});
    input.sides[0].edges.push_back(
        {uint32_t(input.points.size() - 2), uint32_t(input.points.size() - 1)});
  }
  auto overlay = detail::overlayPlaneTriangulations(input);
  INFO(overlay.status().toString());
  REQUIRE(overlay.isOk());
  std::printf("plane conformity fan: %zu crossings, %zu near points, %zu later-round events, "
              "%zu rounded to another float, %zu rounds\n",
              overlay->crossings, overlay->near_points, overlay->rounding_repairs,
              overlay->rounding_choices, overlay->rounds);
  CHECK(overlay->crossings >= 200);
  // Every ray meets every segment at a point of both polylines: its crossing point, or another
  // one a float step from both that they are bent through.
  size_t pairs_met = 0;
  for (const auto& ray : overlay->edge_pieces[1])
    for (const auto& segment : overlay->edge_pieces[0]) {
      bool met = false;
      for (uint32_t v : ray)
        met = met || std::find(segment.begin(), segment.end(), v) != segment.end();
      pairs_met += met;
    }
  CHECK(pairs_met == 240);
  CHECK(overlay->rounds >= 2);
  // Every polyline runs between its edge's endpoints; the sub-segments meet only at endpoints.
  std::vector<std::array<uint32_t, 2>> subs;
  for (int s = 0; s < 2; ++s) {
    REQUIRE(overlay->edge_pieces[s].size() == input.sides[s].edges.size());
    for (size_t e = 0; e < input.sides[s].edges.size(); ++e) {
      const auto& line = overlay->edge_pieces[s][e];
      REQUIRE(line.front() == input.sides[s].edges[e][0]);
      REQUIRE(line.back() == input.sides[s].edges[e][1]);
      for (size_t k = 0; k + 1 < line.size(); ++k)
        subs.push_back({std::min(line[k], line[k + 1]), std::max(line[k], line[k + 1])});
    }
  }
  std::sort(subs.begin(), subs.end());
  subs.erase(std::unique(subs.begin(), subs.end()), subs.end());
  const auto& pts = overlay->points;
  auto P = [&](uint32_t i) { return std::array<double, 2>{pts[i][0], pts[i][1]}; };
  size_t bad = 0;
  for (size_t i = 0; i < subs.size(); ++i) {
    const auto a = P(subs[i][0]), b = P(subs[i][1]);
    for (uint32_t q = 0; q < pts.size(); ++q) {
      if (q == subs[i][0] || q == subs[i][1]) continue;
      const auto c = P(q);
      if (orient2d(a.data(), b.data(), c.data()) == 0 && c[0] >= std::min(a[0], b[0]) &&
          c[0] <= std::max(a[0], b[0]) && c[1] >= std::min(a[1], b[1]) &&
          c[1] <= std::max(a[1], b[1]))
        ++bad;
    }
    for (size_t j = i + 1; j < subs.size(); ++j) {
      const auto c = P(subs[j][0]), d = P(subs[j][1]);
      if (subs[j][0] == subs[i][0] || subs[j][0] == subs[i][1] || subs[j][1] == subs[i][0] ||
          subs[j][1] == subs[i][1])
        continue;
      if (orient2d(a.data(), b.data(), c.data()) * orient2d(a.data(), b.data(), d.data()) < 0 &&
          orient2d(c.data(), d.data(), a.data()) * orient2d(c.data(), d.data(), b.data()) < 0)
        ++bad;
    }
  }
  CHECK(bad == 0);
}

TEST_CASE("plane conformity: a vertex a float step off the other side's diagonal edge is "
          "snapped onto it, no crossing point is made next to it") {
  // The liver's failing planes: contour and core points lie on voxel diagonals, which floats
  // cannot represent exactly, so a vertex of one side sits a fraction of a float step off the
  // other side's diagonal edge while its own edges cross that edge. Crossing points rounded
  // next to the vertex gave pieces a float step long pointing anywhere (flat or inverted tets,
  // faces labelled twice). Side 0: the square (0,0)-(s,0)-(s,s)-(0,s) split by its diagonal.
  // Side 1: the same square, with a vertex p next to the diagonal's midpoint, fanned.
  const float sz = 7.40625f * 7.0f + 0.1234567f;
  detail::PlaneOverlayInput input;
  input.plane_name = "near";
  input.points = {{0, 0}, {sz, 0}, {sz, sz}, {0, sz}};
  // The float point nearest to the diagonal's midpoint that is not exactly on the diagonal.
  std::array<float, 2> p{0.5f * sz, 0.5f * sz};
  {
    const double a[2] = {0, 0}, c[2] = {double(sz), double(sz)};
    double q[2] = {double(p[0]), double(std::nextafter(p[1], 1e9f))};
    REQUIRE(orient2d(a, c, q) != 0);
    p[1] = float(q[1]);
  }
  input.points.push_back(p);  // 4
  input.sides[0].edges = {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {0, 2}};
  input.sides[0].faces = {{0, 1, 2}, {0, 2, 3}};
  input.sides[1].edges = {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {0, 4}, {1, 4}, {2, 4}, {3, 4}};
  input.sides[1].faces = {{0, 1, 4}, {1, 2, 4}, {2, 3, 4}, {3, 0, 4}};
  auto overlay = detail::overlayPlaneTriangulations(input);
  INFO(overlay.status().toString());
  REQUIRE(overlay.isOk());
  CHECK(overlay->near_points == 1);
  CHECK(overlay->crossings == 0);
  CHECK(overlay->points.size() == 5);  // no Steiner point
  REQUIRE(overlay->edge_pieces[0][4] == std::vector<uint32_t>{0, 4, 2});
  // Every face of either side is tiled by counter-clockwise triangles, the two sides' triangles
  // are the same set, and the areas add up to each face's own area.
  std::vector<std::array<uint32_t, 3>> all[2];
  for (int s = 0; s < 2; ++s) {
    for (const auto& list : overlay->face_triangles[s])
      for (auto t : list) {
        const double a[2] = {overlay->points[t[0]][0], overlay->points[t[0]][1]};
        const double b[2] = {overlay->points[t[1]][0], overlay->points[t[1]][1]};
        const double c[2] = {overlay->points[t[2]][0], overlay->points[t[2]][1]};
        CHECK(orient2d(a, b, c) > 0);
        std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());
        all[s].push_back(t);
      }
    std::sort(all[s].begin(), all[s].end());
  }
  CHECK(all[0] == all[1]);
  CHECK(all[0].size() == 4);
}

TEST_CASE("plane conformity: a crossing on the edge of a sliver tet is rounded inside the "
          "sliver's strip") {
  // A tet with one edge on each plane, nearly parallel in (x, y) (a sliver of the voxel
  // diagonals): a point splitting its plane edge keeps both joins positive only inside a strip
  // about a float step wide. The overlay takes the joins as constraints on the rounding.
  detail::PlaneOverlayInput input;
  input.plane_name = "sliver";
  const float a0 = 66.3477097f, a1 = 110.785248f, b0 = 58.9414558f, b1 = 118.191505f;
  input.points = {{a0, a1}, {b0, b1}, {a0 - 3.0f, a1 + 0.5f}, {b0 + 3.0f, b1 - 0.2f}};
  input.sides[0].edges = {{0, 1}};
  detail::PlaneOverlayJoin join;
  join.edge = 0;
  // The opposite edge: parallel to (b - a) in reals, 7.4 further along x + y.
  join.c = {58.9414558f, 125.597755f};
  join.d = {66.3477097f, 118.191505f};
  input.sides[0].joins = {join};
  input.sides[1].edges = {{2, 3}};
  auto overlay = detail::overlayPlaneTriangulations(input);
  INFO(overlay.status().toString());
  REQUIRE(overlay.isOk());
  REQUIRE(overlay->crossings == 1);
  const auto& line = overlay->edge_pieces[0][0];
  REQUIRE(line.size() == 3);
  // Lifted to z = 0 (the plane) and z = 1 (the other plane), both joins have the whole tet's sign.
  auto lift = [&](uint32_t i, std::array<double, 3>& out) {
    out = {overlay->points[i][0], overlay->points[i][1], 0};
  };
  std::array<double, 3> a, q, b;
  lift(line[0], a);
  lift(line[1], q);
  lift(line[2], b);
  const double c[3] = {join.c[0], join.c[1], 1}, d[3] = {join.d[0], join.d[1], 1};
  const int whole = orient3d(a.data(), b.data(), c, d);
  REQUIRE(whole != 0);
  CHECK(orient3d(a.data(), q.data(), c, d) == whole);
  CHECK(orient3d(q.data(), b.data(), c, d) == whole);
}

TEST_CASE("plane conformity: liver layers, every other one rotated, conform into one level") {
  const VoxelMeshResult* liver = test::liverVoxelMesh({12, 12, 5});
  if (liver == nullptr) return;
  auto model = analyzeLayeredModel(liver->mesh);
  REQUIRE(model.isOk());
  double cx = 0, cy = 0;
  for (size_t v = 0; v < liver->mesh.vertexCount(); ++v) {
    cx += liver->mesh.positions[3 * v];
    cy += liver->mesh.positions[3 * v + 1];
  }
  cx /= double(liver->mesh.vertexCount());
  cy /= double(liver->mesh.vertexCount());
  // The 4 middle layers (the whole liver takes seconds per run under the sanitizers' build).
  std::vector<SlabMesh> slabs;
  const size_t first = model->layerCount() / 2 - 2;
  for (size_t layer = first; layer < first + 4; ++layer) {
    LayerSlab range;
    range.first_layer = layer;
    range.layer_count = 1;
    auto slab = extractSlab(liver->mesh, *model, range, layer);
    REQUIRE(slab.isOk());
    if (layer % 2 == 1) {
      // Rotating in (x, y) keeps every tet positive and the planes flat.
      const double c = std::cos(0.013), s = std::sin(0.013);
      for (size_t v = 0; v < slab->vertexCount(); ++v) {
        const double dx = slab->positions[3 * v] - cx, dy = slab->positions[3 * v + 1] - cy;
        slab->positions[3 * v] = float(cx + c * dx - s * dy);
        slab->positions[3 * v + 1] = float(cy + s * dx + c * dy);
      }
    }
    slabs.push_back(std::move(slab).value());
  }
  Expectation expect;
  expect.planes.assign(model->planes.begin() + long(first), model->planes.begin() + long(first) + 5);
  const PlaneConformityStats stats = requireConformed(slabs, expect);
  printStats("liver, odd layers rotated", stats);
  CHECK(stats.planes == 3);
  CHECK(stats.planes_changed == stats.planes);
}

TEST_CASE("plane quality flips: both sides flip alike, the level stays valid, the worst angle "
          "rises") {
  LayerPlacement offset;
  offset.spacing = 0.7;
  offset.corner = {0.31, 0.17};
  std::vector<SlabMesh> slabs = {layerSlab(footprint(kShapeA), LayerPlacement{}, 0, 0.0f, 1.0f),
                                 layerSlab(footprint(kShapeB), offset, 1, 1.0f, 1.7f)};
  REQUIRE(conformSlabs(slabs).isOk());
  const TetMesh before = assembleLevel(slabs, 1);
  test::requireValidTetMesh(before);
  const MeshReport a = checkTetMesh(before);
  detail::PlaneQualityStats stats;
  const double target = 30;
  REQUIRE(detail::improvePlaneQuality(nullptr, &slabs[0], target, &stats).isOk());
  REQUIRE(detail::improvePlaneQuality(&slabs[0], &slabs[1], target, &stats).isOk());
  REQUIRE(detail::improvePlaneQuality(&slabs[1], nullptr, target, &stats).isOk());
  const TetMesh after = assembleLevel(slabs, 1);
  // Conforming (an unmatched plane triangle would leave an inner boundary), closed, manifold.
  test::requireValidTetMesh(after);
  const MeshReport b = checkTetMesh(after);
  CHECK(stats.flips > 0);
  CHECK(stats.candidates >= stats.flips);
  CHECK(after.vertexCount() == before.vertexCount());
  CHECK(b.tet_volume == Approx(a.tet_volume).epsilon(1e-9));
  CHECK(b.boundary_faces == a.boundary_faces);
  CHECK(b.dihedral_min >= a.dihedral_min);
  CHECK(b.dihedral_p5 > a.dihedral_p5);
  std::printf("plane quality flips, grids 1 / 0.7: %zu of %zu candidate edges flipped, min "
              "dihedral %.2f -> %.2f, 5th percentile %.2f -> %.2f deg\n",
              stats.flips, stats.candidates, a.dihedral_min, b.dihedral_min, a.dihedral_p5,
              b.dihedral_p5);
  // Deterministic.
  std::vector<SlabMesh> again = {layerSlab(footprint(kShapeA), LayerPlacement{}, 0, 0.0f, 1.0f),
                                 layerSlab(footprint(kShapeB), offset, 1, 1.0f, 1.7f)};
  REQUIRE(conformSlabs(again).isOk());
  REQUIRE(detail::improvePlaneQuality(nullptr, &again[0], target, nullptr).isOk());
  REQUIRE(detail::improvePlaneQuality(&again[0], &again[1], target, nullptr).isOk());
  REQUIRE(detail::improvePlaneQuality(&again[1], nullptr, target, nullptr).isOk());
  CHECK(again[0].tets == slabs[0].tets);
  CHECK(again[1].tets == slabs[1].tets);
}
