// Tests of voxelizeSurface: exact voxel sets for polytopes whose vertices and edges lie on the
// grid rows (compared with an exact, symbolically perturbed point-in-polytope test), curved
// surfaces compared voxel by voxel with a brute-force solid-angle winding number, orientation
// repair, cavities, and every way the input can be rejected.
#include "tetlod/lod/surface_voxelizer.h"

#include <catch2/catch.hpp>

#include <array>
#include <chrono>
#include <cmath>
#include <map>
#include <random>

using tetlod::StatusCode;
using tetlod::lod::SurfaceVoxelizerOptions;
using tetlod::lod::TriangleMesh;
using tetlod::lod::VoxelMask;
using tetlod::lod::voxelizeSurface;

namespace {

using Vec3 = std::array<double, 3>;

Vec3 vertex(const TriangleMesh& m, uint32_t v) {
  return {m.positions[3 * v], m.positions[3 * v + 1], m.positions[3 * v + 2]};
}
Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
double norm(const Vec3& a) { return std::sqrt(dot(a, a)); }

/// Orients every triangle so that its normal points away from `centre` (star-shaped surfaces).
void orientAwayFrom(TriangleMesh& m, const Vec3& centre) {
  for (size_t t = 0; t < m.triangleCount(); ++t) {
    uint32_t* tri = &m.triangles[3 * t];
    Vec3 a = vertex(m, tri[0]), b = vertex(m, tri[1]), c = vertex(m, tri[2]);
    Vec3 n = cross(sub(b, a), sub(c, a));
    Vec3 g = {(a[0] + b[0] + c[0]) / 3 - centre[0], (a[1] + b[1] + c[1]) / 3 - centre[1],
              (a[2] + b[2] + c[2]) / 3 - centre[2]};
    if (dot(n, g) < 0) std::swap(tri[1], tri[2]);
  }
}

/// Axis-aligned box [lo, hi]^3 whose faces are split into n x n squares (2 triangles each),
/// vertices shared between faces.
TriangleMesh latticeCube(double lo, double hi, int n) {
  TriangleMesh m;
  std::map<std::array<int, 3>, uint32_t> ids;
  auto id = [&](std::array<int, 3> g) {
    auto it = ids.find(g);
    if (it != ids.end()) return it->second;
    uint32_t v = uint32_t(m.vertexCount());
    for (int c = 0; c < 3; ++c) m.positions.push_back(float(lo + (hi - lo) * g[size_t(c)] / n));
    ids[g] = v;
    return v;
  };
  for (int axis = 0; axis < 3; ++axis) {
    for (int side = 0; side <= n; side += n) {
      int u = (axis + 1) % 3, w = (axis + 2) % 3;
      for (int i = 0; i < n; ++i) {
        for (int j = 0; j < n; ++j) {
          std::array<int, 3> g00{}, g10{}, g11{}, g01{};
          for (auto* g : {&g00, &g10, &g11, &g01}) (*g)[size_t(axis)] = side;
          g00[size_t(u)] = i, g00[size_t(w)] = j;
          g10[size_t(u)] = i + 1, g10[size_t(w)] = j;
          g11[size_t(u)] = i + 1, g11[size_t(w)] = j + 1;
          g01[size_t(u)] = i, g01[size_t(w)] = j + 1;
          uint32_t a = id(g00), b = id(g10), c = id(g11), d = id(g01);
          m.triangles.insert(m.triangles.end(), {a, b, c, a, c, d});
        }
      }
    }
  }
  double mid = (lo + hi) / 2;
  orientAwayFrom(m, {mid, mid, mid});
  return m;
}

TriangleMesh octahedron(double r, const Vec3& c) {
  TriangleMesh m;
  const double p[6][3] = {{r, 0, 0}, {-r, 0, 0}, {0, r, 0}, {0, -r, 0}, {0, 0, r}, {0, 0, -r}};
  for (auto& q : p) {
    for (int k = 0; k < 3; ++k) m.positions.push_back(float(q[k] + c[size_t(k)]));
  }
  for (uint32_t x : {0u, 1u}) {
    for (uint32_t y : {2u, 3u}) {
      for (uint32_t z : {4u, 5u}) m.triangles.insert(m.triangles.end(), {x, y, z});
    }
  }
  orientAwayFrom(m, c);
  return m;
}

/// Icosahedron subdivided `levels` times, projected to the sphere (centre c, radius r).
TriangleMesh icosphere(int levels, double r, const Vec3& c) {
  const double t = (1 + std::sqrt(5.0)) / 2;
  std::vector<Vec3> v = {{-1, t, 0}, {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
                         {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  std::vector<std::array<uint32_t, 3>> f = {
      {0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
      {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
      {3, 8, 9},  {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<uint32_t, uint32_t>, uint32_t> mid;
    auto midpoint = [&](uint32_t a, uint32_t b) {
      auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back({(v[a][0] + v[b][0]) / 2, (v[a][1] + v[b][1]) / 2, (v[a][2] + v[b][2]) / 2});
      return mid[key] = uint32_t(v.size() - 1);
    };
    std::vector<std::array<uint32_t, 3>> g;
    for (auto& tri : f) {
      uint32_t a = midpoint(tri[0], tri[1]), b = midpoint(tri[1], tri[2]),
               d = midpoint(tri[2], tri[0]);
      g.push_back({tri[0], a, d});
      g.push_back({tri[1], b, a});
      g.push_back({tri[2], d, b});
      g.push_back({a, b, d});
    }
    f = g;
  }
  TriangleMesh m;
  for (auto& p : v) {
    double s = r / norm(p);
    for (int k = 0; k < 3; ++k) m.positions.push_back(float(c[size_t(k)] + s * p[size_t(k)]));
  }
  for (auto& tri : f) m.triangles.insert(m.triangles.end(), tri.begin(), tri.end());
  orientAwayFrom(m, c);
  return m;
}

TriangleMesh torus(double major, double minor, int nu, int nv, const Vec3& c) {
  TriangleMesh m;
  const double pi = std::acos(-1.0);
  for (int i = 0; i < nu; ++i) {
    for (int j = 0; j < nv; ++j) {
      double u = 2 * pi * (i + 0.13) / nu, w = 2 * pi * (j + 0.29) / nv;
      double rr = major + minor * std::cos(w);
      m.positions.push_back(float(c[0] + rr * std::cos(u)));
      m.positions.push_back(float(c[1] + rr * std::sin(u)));
      m.positions.push_back(float(c[2] + minor * std::sin(w)));
    }
  }
  auto id = [&](int i, int j) { return uint32_t(((i + nu) % nu) * nv + (j + nv) % nv); };
  for (int i = 0; i < nu; ++i) {
    for (int j = 0; j < nv; ++j) {
      uint32_t a = id(i, j), b = id(i + 1, j), d = id(i + 1, j + 1), e = id(i, j + 1);
      m.triangles.insert(m.triangles.end(), {a, b, d, a, d, e});
    }
  }
  // Make the orientation outward: positive enclosed volume.
  double volume = 0;
  for (size_t t = 0; t < m.triangleCount(); ++t) {
    volume += dot(vertex(m, m.triangles[3 * t]),
                  cross(vertex(m, m.triangles[3 * t + 1]), vertex(m, m.triangles[3 * t + 2])));
  }
  if (volume < 0) {
    for (size_t t = 0; t < m.triangleCount(); ++t) std::swap(m.triangles[3 * t + 1], m.triangles[3 * t + 2]);
  }
  return m;
}

/// Appends `b` to `a` (separate vertices); reversed flips b's orientation.
void append(TriangleMesh& a, const TriangleMesh& b, bool reversed = false) {
  uint32_t base = uint32_t(a.vertexCount());
  a.positions.insert(a.positions.end(), b.positions.begin(), b.positions.end());
  for (size_t t = 0; t < b.triangleCount(); ++t) {
    uint32_t i = b.triangles[3 * t], j = b.triangles[3 * t + 1], k = b.triangles[3 * t + 2];
    if (reversed) std::swap(j, k);
    a.triangles.insert(a.triangles.end(), {base + i, base + j, base + k});
  }
}

Vec3 centre(const VoxelMask& m, int64_t i, int64_t j, int64_t k) {
  return {m.origin[0] + double(i) * m.spacing[0], m.origin[1] + double(j) * m.spacing[1],
          m.origin[2] + double(k) * m.spacing[2]};
}

/// Winding number of the surface around p: the sum of signed solid angles over 4 pi
/// (Van Oosterom and Strackee), independent of any ray.
double solidAngleWinding(const TriangleMesh& m, const Vec3& p) {
  double sum = 0;
  for (size_t t = 0; t < m.triangleCount(); ++t) {
    Vec3 a = sub(vertex(m, m.triangles[3 * t]), p), b = sub(vertex(m, m.triangles[3 * t + 1]), p),
         c = sub(vertex(m, m.triangles[3 * t + 2]), p);
    double la = norm(a), lb = norm(b), lc = norm(c);
    double num = dot(a, cross(b, c));
    double den = la * lb * lc + dot(a, b) * lc + dot(a, c) * lb + dot(b, c) * la;
    sum += 2 * std::atan2(num, den);
  }
  return sum / (4 * std::acos(-1.0));
}

/// Number of voxels whose inside flag differs from the solid-angle winding number test
/// (inside = |winding| >= 0.5); also counts the reference's inside voxels.
size_t compareWithSolidAngle(const TriangleMesh& m, const VoxelMask& mask, size_t* reference) {
  size_t wrong = 0;
  *reference = 0;
  for (int64_t k = 0; k < mask.dims[2]; ++k) {
    for (int64_t j = 0; j < mask.dims[1]; ++j) {
      for (int64_t i = 0; i < mask.dims[0]; ++i) {
        double w = solidAngleWinding(m, centre(mask, i, j, k));
        bool in = std::fabs(w) > 0.5;
        *reference += in;
        wrong += in != bool(mask.inside[mask.index(i, j, k)]);
      }
    }
  }
  return wrong;
}

/// Exact inside test for a convex polyhedron with small integer-valued (exactly representable)
/// geometry at the point p + (-delta, eps, eps^2), delta >> eps >> eps^2 > 0: the tie-break the
/// voxelizer documents. Every face plane g(p) = d - n.p must be strictly positive.
bool insideConvexPerturbed(const TriangleMesh& m, const Vec3& p) {
  for (size_t t = 0; t < m.triangleCount(); ++t) {
    Vec3 a = vertex(m, m.triangles[3 * t]), b = vertex(m, m.triangles[3 * t + 1]),
         c = vertex(m, m.triangles[3 * t + 2]);
    Vec3 n = cross(sub(b, a), sub(c, a));
    double g = dot(n, a) - dot(n, p);  // exact for the small integers used here
    // g(p') = g(p) + delta n.x - eps n.y - eps^2 n.z
    double terms[4] = {g, n[0], -n[1], -n[2]};
    int sign = 0;
    for (double v : terms) {
      if (v != 0) {
        sign = v > 0 ? 1 : -1;
        break;
      }
    }
    if (sign <= 0) return false;
  }
  return true;
}

size_t countInside(const VoxelMask& mask) {
  size_t n = 0;
  for (uint8_t v : mask.inside) n += v;
  return n;
}

void requireMatchesConvexReference(const TriangleMesh& m, const VoxelMask& mask) {
  size_t wrong = 0, reference = 0;
  for (int64_t k = 0; k < mask.dims[2]; ++k) {
    for (int64_t j = 0; j < mask.dims[1]; ++j) {
      for (int64_t i = 0; i < mask.dims[0]; ++i) {
        bool in = insideConvexPerturbed(m, centre(mask, i, j, k));
        reference += in;
        wrong += in != bool(mask.inside[mask.index(i, j, k)]);
      }
    }
  }
  CHECK(wrong == 0);
  CHECK(countInside(mask) == reference);
}

SurfaceVoxelizerOptions opts(double voxel, double slice) {
  SurfaceVoxelizerOptions o;
  o.voxel_size = voxel;
  o.slice_spacing = slice;
  return o;
}

}  // namespace

TEST_CASE("surface_voxelizer: axis-aligned cube gives the exact voxel count and grid") {
  TriangleMesh cube = latticeCube(0, 4, 1);
  auto mask = voxelizeSurface(cube, opts(1, 1));
  REQUIRE(mask.isOk());
  CHECK(mask->dims == std::array<int64_t, 3>{7, 7, 7});
  CHECK(mask->origin == std::array<double, 3>{-1, -1, -1});
  CHECK(mask->spacing == std::array<double, 3>{1, 1, 1});
  // Centres on the faces x = 0, y = 4, z = 4 are outside, on x = 4, y = 0, z = 0 inside.
  CHECK(countInside(*mask) == 64);
  CHECK(mask->inside[mask->index(5, 1, 1)] == 1);  // (4, 0, 0)
  CHECK(mask->inside[mask->index(1, 1, 1)] == 0);  // (0, 0, 0)
  requireMatchesConvexReference(cube, *mask);

  // Half-voxel offset: no centre on the surface at all.
  TriangleMesh shifted = latticeCube(0.5, 4.5, 1);
  auto mask2 = voxelizeSurface(shifted, opts(1, 1));
  REQUIRE(mask2.isOk());
  CHECK(countInside(*mask2) == 64);
  // The margin voxels are empty on every side.
  for (int64_t k = 0; k < mask2->dims[2]; ++k) {
    for (int64_t j = 0; j < mask2->dims[1]; ++j) {
      for (int64_t i = 0; i < mask2->dims[0]; ++i) {
        bool border = i == 0 || j == 0 || k == 0 || i == mask2->dims[0] - 1 ||
                      j == mask2->dims[1] - 1 || k == mask2->dims[2] - 1;
        if (border) CHECK(mask2->inside[mask2->index(i, j, k)] == 0);
      }
    }
  }
}

TEST_CASE("surface_voxelizer: slice spacing differs from the in-plane voxel size") {
  TriangleMesh cube = latticeCube(0, 4, 1);
  auto mask = voxelizeSurface(cube, opts(1, 0.5));
  REQUIRE(mask.isOk());
  CHECK(mask->dims[2] == 4 / 0.5 + 3);
  CHECK(mask->spacing[2] == 0.5);
  CHECK(countInside(*mask) == 4 * 4 * 8);
  requireMatchesConvexReference(cube, *mask);
}

TEST_CASE("surface_voxelizer: rows through lattice vertices and edges are counted exactly once") {
  SECTION("subdivided cube: every row hits face vertices and edges") {
    for (int n : {2, 4}) {
      TriangleMesh cube = latticeCube(0, 4, n);
      auto mask = voxelizeSurface(cube, opts(1, 1));
      REQUIRE(mask.isOk());
      CHECK(countInside(*mask) == 64);
      requireMatchesConvexReference(cube, *mask);
      // Half the voxel size: rows also run through the middle of every face square.
      auto fine = voxelizeSurface(cube, opts(0.5, 0.5));
      REQUIRE(fine.isOk());
      CHECK(countInside(*fine) == 512);
      requireMatchesConvexReference(cube, *fine);
    }
  }
  SECTION("octahedron: rows through its vertices and along its slanted edges") {
    for (double r : {2.0, 3.0, 5.0}) {
      TriangleMesh oct = octahedron(r, {0, 0, 0});
      for (double vs : {1.0, 0.5}) {
        auto mask = voxelizeSurface(oct, opts(vs, vs));
        REQUIRE(mask.isOk());
        requireMatchesConvexReference(oct, *mask);
      }
    }
    // |x|+|y|+|z| <= 3 holds 63 integer points, 25 of them strictly inside; of the 38 on the
    // boundary the perturbation p + (-delta, eps, eps^2) keeps exactly those with x > 0.
    TriangleMesh oct = octahedron(3, {0, 0, 0});
    auto mask = voxelizeSurface(oct, opts(1, 1));
    REQUIRE(mask.isOk());
    size_t boundary_with_positive_x = 0;
    for (int x = 1; x <= 3; ++x) boundary_with_positive_x += x == 3 ? 1 : 4 * (3 - x);
    CHECK(countInside(*mask) == 25 + boundary_with_positive_x);
  }
}

TEST_CASE("surface_voxelizer: icosphere matches a brute-force solid-angle winding number") {
  const Vec3 c = {0.137, -0.241, 0.319};
  TriangleMesh sphere = icosphere(2, 4.77, c);
  auto mask = voxelizeSurface(sphere, opts(0.61, 0.53));
  REQUIRE(mask.isOk());
  size_t reference = 0;
  CHECK(compareWithSolidAngle(sphere, *mask, &reference) == 0);
  CHECK(countInside(*mask) == reference);
  // Close to the ball volume (the polyhedron is slightly smaller than the sphere).
  const double ball = 4.0 / 3.0 * std::acos(-1.0) * std::pow(4.77, 3) / (0.61 * 0.61 * 0.53);
  CHECK(double(reference) > 0.8 * ball);
  CHECK(double(reference) < 1.05 * ball);
}

TEST_CASE("surface_voxelizer: inconsistent or inward orientation gives the same solid") {
  const Vec3 c = {0.137, -0.241, 0.319};
  TriangleMesh sphere = icosphere(2, 4.77, c);
  auto expected = voxelizeSurface(sphere, opts(0.61, 0.53));
  REQUIRE(expected.isOk());
  SECTION("a few triangles flipped") {
    TriangleMesh bad = sphere;
    std::mt19937 rng(7);
    for (int n = 0; n < 25; ++n) {
      size_t t = rng() % bad.triangleCount();
      std::swap(bad.triangles[3 * t + 1], bad.triangles[3 * t + 2]);
    }
    auto mask = voxelizeSurface(bad, opts(0.61, 0.53));
    REQUIRE(mask.isOk());
    CHECK(mask->inside == expected->inside);
  }
  SECTION("every triangle reversed (inward normals)") {
    TriangleMesh inward;
    append(inward, sphere, true);
    auto mask = voxelizeSurface(inward, opts(0.61, 0.53));
    REQUIRE(mask.isOk());
    CHECK(mask->inside == expected->inside);
  }
}

TEST_CASE("surface_voxelizer: torus keeps its hole") {
  const Vec3 c = {0.05, -0.07, 0.11};
  TriangleMesh ring = torus(4.0, 1.5, 32, 16, c);
  auto mask = voxelizeSurface(ring, opts(0.37, 0.41));
  REQUIRE(mask.isOk());
  size_t reference = 0;
  CHECK(compareWithSolidAngle(ring, *mask, &reference) == 0);
  CHECK(countInside(*mask) == reference);
  CHECK(reference > 0);
  // The voxel nearest the centre of the hole is empty; one in the tube is full.
  auto nearest = [&](const Vec3& p) {
    int64_t idx[3];
    for (int a = 0; a < 3; ++a) {
      idx[a] = int64_t(std::lround((p[size_t(a)] - mask->origin[size_t(a)]) / mask->spacing[size_t(a)]));
    }
    return mask->inside[mask->index(idx[0], idx[1], idx[2])];
  };
  CHECK(nearest(c) == 0);
  CHECK(nearest({c[0] + 4.0, c[1], c[2]}) == 1);
}

TEST_CASE("surface_voxelizer: nested spheres, cavity by orientation (nonzero winding rule)") {
  const Vec3 c = {0.137, -0.241, 0.319};
  TriangleMesh outer = icosphere(2, 5.9, c);
  TriangleMesh inner = icosphere(2, 2.7, {c[0] + 0.3, c[1], c[2]});
  auto outer_only = voxelizeSurface(outer, opts(0.61, 0.53));
  REQUIRE(outer_only.isOk());
  SECTION("inner shell facing inward: winding 0 inside it, a hollow solid") {
    TriangleMesh shell = outer;
    append(shell, inner, true);
    auto mask = voxelizeSurface(shell, opts(0.61, 0.53));
    REQUIRE(mask.isOk());
    size_t reference = 0;
    CHECK(compareWithSolidAngle(shell, *mask, &reference) == 0);
    CHECK(countInside(*mask) == reference);
    CHECK(countInside(*mask) < countInside(*outer_only));
    auto inner_only = voxelizeSurface(inner, opts(0.61, 0.53));
    REQUIRE(inner_only.isOk());
    CHECK(countInside(*mask) + countInside(*inner_only) > countInside(*outer_only) - 50);
  }
  SECTION("inner shell facing outward: winding 2 inside it counts as inside") {
    TriangleMesh both = outer;
    append(both, inner, false);
    auto mask = voxelizeSurface(both, opts(0.61, 0.53));
    REQUIRE(mask.isOk());
    CHECK(mask->inside == outer_only->inside);
  }
  SECTION("two overlapping spheres give their union") {
    TriangleMesh a = icosphere(2, 3.1, c);
    TriangleMesh b = icosphere(2, 2.9, {c[0] + 3.3, c[1] + 0.2, c[2]});
    append(a, b);
    auto mask = voxelizeSurface(a, opts(0.43, 0.47));
    REQUIRE(mask.isOk());
    size_t reference = 0;
    CHECK(compareWithSolidAngle(a, *mask, &reference) == 0);
  }
}

TEST_CASE("surface_voxelizer: rejects open, non-finite, out-of-range and empty input") {
  TriangleMesh cube = latticeCube(0, 4, 2);
  SECTION("open surface names an edge used once") {
    TriangleMesh open = cube;
    open.triangles.resize(open.triangles.size() - 3);
    auto mask = voxelizeSurface(open, opts(1, 1));
    REQUIRE_FALSE(mask.isOk());
    CHECK(mask.status().code() == StatusCode::kInvalidMesh);
    CHECK_THAT(mask.status().message(), Catch::Contains("not closed") && Catch::Contains("edge ("));
  }
  SECTION("NaN and Inf coordinates") {
    for (float bad : {std::nanf(""), std::numeric_limits<float>::infinity()}) {
      TriangleMesh m = cube;
      m.positions[4] = bad;
      auto mask = voxelizeSurface(m, opts(1, 1));
      REQUIRE_FALSE(mask.isOk());
      CHECK(mask.status().code() == StatusCode::kNonFinite);
      CHECK_THAT(mask.status().message(), Catch::Contains("vertex 1"));
    }
  }
  SECTION("index out of range") {
    TriangleMesh m = cube;
    m.triangles[7] = uint32_t(m.vertexCount());
    auto mask = voxelizeSurface(m, opts(1, 1));
    REQUIRE_FALSE(mask.isOk());
    CHECK(mask.status().code() == StatusCode::kOutOfRange);
    CHECK_THAT(mask.status().message(), Catch::Contains("triangle 2"));
  }
  SECTION("bad spacing") {
    for (auto o : {opts(0, 1), opts(1, 0), opts(-1, 1), opts(1, std::nan("")),
                   opts(std::numeric_limits<double>::infinity(), 1)}) {
      auto mask = voxelizeSurface(cube, o);
      REQUIRE_FALSE(mask.isOk());
      CHECK(mask.status().code() == StatusCode::kInvalidArgument);
    }
  }
  SECTION("grid over 2^31 voxels") {
    auto mask = voxelizeSurface(cube, opts(1e-3, 1e-3));
    REQUIRE_FALSE(mask.isOk());
    CHECK(mask.status().code() == StatusCode::kInvalidArgument);
    CHECK_THAT(mask.status().message(), Catch::Contains("2^31"));
  }
  SECTION("a surface that encloses nothing") {
    TriangleMesh twice;
    append(twice, cube, false);
    append(twice, latticeCube(0, 4, 2), true);  // same solid, opposite orientation: winding 0
    auto mask = voxelizeSurface(twice, opts(1, 1));
    REQUIRE_FALSE(mask.isOk());
    CHECK(mask.status().code() == StatusCode::kInvalidMesh);
    CHECK_THAT(mask.status().message(), Catch::Contains("encloses"));
    TriangleMesh empty;
    auto none = voxelizeSurface(empty, opts(1, 1));
    REQUIRE_FALSE(none.isOk());
    CHECK(none.status().code() == StatusCode::kInvalidMesh);
  }
  SECTION("a surface between voxel centres encloses none of them") {
    TriangleMesh tiny = latticeCube(0.1, 0.2, 1);
    auto mask = voxelizeSurface(tiny, opts(1, 1));
    REQUIRE_FALSE(mask.isOk());
    CHECK(mask.status().code() == StatusCode::kInvalidMesh);
  }
}

TEST_CASE("surface_voxelizer: 80k-triangle sphere at 256^3 [.perf]", "[.perf]") {
  TriangleMesh sphere = icosphere(6, 126.3, {0.21, 0.37, -0.11});
  auto start = std::chrono::steady_clock::now();
  auto mask = voxelizeSurface(sphere, opts(1, 1));
  double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  REQUIRE(mask.isOk());
  WARN("voxelized " << sphere.triangleCount() << " triangles into " << mask->dims[0] << "^3 in "
                    << seconds << " s");
  const double ball = 4.0 / 3.0 * std::acos(-1.0) * std::pow(126.3, 3);
  CHECK(std::fabs(double(countInside(*mask)) - ball) < 0.01 * ball);
}
