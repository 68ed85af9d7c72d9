// The surface voxelizer: voxel centres inside a closed triangle surface, by winding numbers
// counted along rays.
//
// Method: for every slice k and row j, a ray runs along +x through the voxel centres
// q = (y_j, z_k). A triangle is crossed when its projection to the yz-plane contains q; the
// containment test is exact (orient2d) with Simulation of Simplicity (Edelsbrunner and Muecke,
// ACM TOG 9(1), 1990) for ties: q is treated as q + (eps, eps^2) in (y, z), so a ray through a
// projected edge or vertex is counted by exactly one of the triangles around it, and a triangle
// seen edge-on (zero projected area) is never counted. A crossed triangle whose normal points to
// +x (positive orientation in yz) is left by the ray (-1), one pointing to -x is entered (+1);
// the winding number of a voxel centre is the sum over crossings with x_crossing < x_centre
// (the crossing's x from barycentric interpolation in double; a centre exactly on a crossing is
// thus counted before it, as if moved by -delta along x). Inside means winding number != 0.
//
// Before counting, the surface must be closed: every undirected edge used an even number of
// times. Components whose triangle orientations disagree are re-oriented (flood fill over edges
// with exactly two triangles), keeping the orientation of the larger area; a consistently
// oriented component keeps its orientation, so an inward-facing inner shell makes a cavity.
#include "tetlod/lod/surface_voxelizer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "tetlod/lod/predicates.h"

namespace tetlod::lod {

namespace {

constexpr double kMaxVoxels = 2147483648.0;  // 2^31

struct EdgeUse {
  uint32_t a, b;      // a < b
  uint32_t triangle;
  bool forward;       // the triangle runs a -> b
};

/// Sign of orient2d(p, q, r + (eps, eps^2)) for infinitesimal eps: never 0 unless p == q.
int perturbedOrient(const double p[2], const double q[2], const double r[2]) {
  const int o = orient2d(p, q, r);
  if (o != 0) return o;
  // d det / d r.y = p.z - q.z, d det / d r.z = q.y - p.y (index 0 is y, 1 is z).
  if (p[1] != q[1]) return p[1] > q[1] ? 1 : -1;
  if (q[0] != p[0]) return q[0] > p[0] ? 1 : -1;
  return 0;
}

/// perturbedOrient evaluated with the edge's end points in a canonical order, so that the two
/// triangles sharing an edge get exactly opposite answers.
int edgeSide(const double p[2], const double q[2], const double r[2]) {
  const bool p_first = p[0] < q[0] || (p[0] == q[0] && p[1] < q[1]);
  return p_first ? perturbedOrient(p, q, r) : -perturbedOrient(q, p, r);
}

/// A triangle as the ray test needs it.
struct Projected {
  double yz[3][2];
  double x[3];
  double ymin, ymax, zmin, zmax;
  int orientation;  // exact sign of the yz-projection's area (0: seen edge-on)
};

std::string edgeName(uint32_t a, uint32_t b) {
  return "(" + std::to_string(a) + ", " + std::to_string(b) + ")";
}

/// Checks that the surface is closed and makes the orientation of each component consistent.
/// `flip` receives one flag per triangle (true: use it reversed).
Status closeAndOrient(const TriangleMesh& surface, std::vector<uint8_t>* flip) {
  const size_t nt = surface.triangleCount();
  std::vector<EdgeUse> edges;
  edges.reserve(3 * nt);
  for (size_t t = 0; t < nt; ++t) {
    for (int k = 0; k < 3; ++k) {
      uint32_t u = surface.triangles[3 * t + size_t(k)];
      uint32_t v = surface.triangles[3 * t + size_t((k + 1) % 3)];
      if (u == v) continue;  // a collapsed edge bounds nothing
      edges.push_back({std::min(u, v), std::max(u, v), uint32_t(t), u < v});
    }
  }
  std::sort(edges.begin(), edges.end(), [](const EdgeUse& l, const EdgeUse& r) {
    if (l.a != r.a) return l.a < r.a;
    if (l.b != r.b) return l.b < r.b;
    return l.triangle < r.triangle;
  });
  bool consistent = true;
  for (size_t i = 0; i < edges.size();) {
    size_t j = i;
    int balance = 0;
    while (j < edges.size() && edges[j].a == edges[i].a && edges[j].b == edges[i].b) {
      balance += edges[j].forward ? 1 : -1;
      ++j;
    }
    if ((j - i) % 2 != 0) {
      return Status(StatusCode::kInvalidMesh,
                    "surface is not closed: edge " + edgeName(edges[i].a, edges[i].b) +
                        " is used by " + std::to_string(j - i) + " triangle(s) (first: triangle " +
                        std::to_string(edges[i].triangle) + "), expected an even number");
    }
    if (balance != 0) consistent = false;
    i = j;
  }
  flip->assign(nt, 0);
  if (consistent) return Status::ok();

  // Flood fill over manifold edges: neighbours that run their shared edge the same way disagree.
  std::vector<std::vector<std::pair<uint32_t, uint8_t>>> adjacency(nt);
  for (size_t i = 0; i < edges.size();) {
    size_t j = i;
    while (j < edges.size() && edges[j].a == edges[i].a && edges[j].b == edges[i].b) ++j;
    if (j - i == 2 && edges[i].triangle != edges[i + 1].triangle) {
      uint8_t differ = edges[i].forward == edges[i + 1].forward ? 1 : 0;
      adjacency[edges[i].triangle].push_back({edges[i + 1].triangle, differ});
      adjacency[edges[i + 1].triangle].push_back({edges[i].triangle, differ});
    }
    i = j;
  }
  auto area = [&](size_t t) {
    const float* p[3];
    for (int k = 0; k < 3; ++k) p[k] = &surface.positions[3 * size_t(surface.triangles[3 * t + size_t(k)])];
    double u[3], v[3];
    for (int c = 0; c < 3; ++c) {
      u[c] = double(p[1][c]) - p[0][c];
      v[c] = double(p[2][c]) - p[0][c];
    }
    double n0 = u[1] * v[2] - u[2] * v[1], n1 = u[2] * v[0] - u[0] * v[2],
           n2 = u[0] * v[1] - u[1] * v[0];
    return std::sqrt(n0 * n0 + n1 * n1 + n2 * n2);
  };
  std::vector<uint8_t> visited(nt, 0);
  std::vector<uint32_t> component, stack;
  for (size_t seed = 0; seed < nt; ++seed) {
    if (visited[seed]) continue;
    component.clear();
    stack.assign(1, uint32_t(seed));
    visited[seed] = 1;
    while (!stack.empty()) {
      uint32_t t = stack.back();
      stack.pop_back();
      component.push_back(t);
      for (auto [n, differ] : adjacency[t]) {
        uint8_t want = uint8_t((*flip)[t] ^ differ);
        if (!visited[n]) {
          visited[n] = 1;
          (*flip)[n] = want;
          stack.push_back(n);
        } else if ((*flip)[n] != want) {
          return Status(StatusCode::kInvalidMesh,
                        "surface is not orientable: the component of triangle " +
                            std::to_string(seed) + " cannot be oriented consistently (triangles " +
                            std::to_string(t) + " and " + std::to_string(n) + ")");
        }
      }
    }
    double kept = 0, flipped = 0;
    for (uint32_t t : component) ((*flip)[t] ? flipped : kept) += area(t);
    if (flipped > kept) {
      for (uint32_t t : component) (*flip)[t] ^= 1;
    }
  }
  // Non-manifold edges join components that were oriented separately: check they pair up.
  for (size_t i = 0; i < edges.size();) {
    size_t j = i;
    int balance = 0;
    while (j < edges.size() && edges[j].a == edges[i].a && edges[j].b == edges[i].b) {
      balance += (edges[j].forward != bool((*flip)[edges[j].triangle])) ? 1 : -1;
      ++j;
    }
    if (balance != 0) {
      return Status(StatusCode::kInvalidMesh,
                    "surface orientation cannot be made consistent at non-manifold edge " +
                        edgeName(edges[i].a, edges[i].b) + " (used by " + std::to_string(j - i) +
                        " triangles)");
    }
    i = j;
  }
  return Status::ok();
}

}  // namespace

StatusOr<VoxelMask> voxelizeSurface(const TriangleMesh& surface,
                                    const SurfaceVoxelizerOptions& options) {
  const double vs = options.voxel_size, ss = options.slice_spacing;
  if (!(std::isfinite(vs) && vs > 0) || !(std::isfinite(ss) && ss > 0)) {
    return Status(StatusCode::kInvalidArgument,
                  "voxelizeSurface: voxel_size (" + std::to_string(vs) + ") and slice_spacing (" +
                      std::to_string(ss) + ") must be finite and > 0");
  }
  if (surface.positions.size() % 3 != 0 || surface.triangles.size() % 3 != 0) {
    return Status(StatusCode::kInvalidArgument,
                  "voxelizeSurface: positions and triangles must hold multiples of 3 values");
  }
  const size_t nv = surface.vertexCount(), nt = surface.triangleCount();
  for (size_t i = 0; i < surface.positions.size(); ++i) {
    if (!std::isfinite(surface.positions[i])) {
      return Status(StatusCode::kNonFinite, "voxelizeSurface: vertex " + std::to_string(i / 3) +
                                                " has a non-finite coordinate");
    }
  }
  for (size_t i = 0; i < surface.triangles.size(); ++i) {
    if (surface.triangles[i] >= nv) {
      return Status(StatusCode::kOutOfRange,
                    "voxelizeSurface: triangle " + std::to_string(i / 3) + " uses vertex " +
                        std::to_string(surface.triangles[i]) + ", expected an index below " +
                        std::to_string(nv));
    }
  }
  if (nt == 0) {
    return Status(StatusCode::kInvalidMesh, "voxelizeSurface: the surface has no triangles and "
                                            "encloses nothing");
  }
  std::vector<uint8_t> flip;
  {
    Status closed = closeAndOrient(surface, &flip);
    if (!closed) return closed.withContext("voxelizeSurface");
  }

  // Grid: the bounding box of the referenced vertices plus one empty voxel on every side.
  double lo[3], hi[3];
  for (int c = 0; c < 3; ++c) {
    lo[c] = std::numeric_limits<double>::infinity();
    hi[c] = -lo[c];
  }
  for (uint32_t v : surface.triangles) {
    for (int c = 0; c < 3; ++c) {
      const double x = surface.positions[3 * size_t(v) + size_t(c)];
      lo[c] = std::min(lo[c], x);
      hi[c] = std::max(hi[c], x);
    }
  }
  VoxelMask mask;
  const double step[3] = {vs, vs, ss};
  double total = 1;
  for (int c = 0; c < 3; ++c) {
    const double cells = std::ceil((hi[c] - lo[c]) / step[c]) + 3;
    if (!(cells <= kMaxVoxels)) {
      return Status(StatusCode::kInvalidArgument,
                    "voxelizeSurface: the grid would need " + std::to_string(cells) +
                        " voxels along axis " + std::to_string(c) + ", more than 2^31");
    }
    mask.dims[size_t(c)] = int64_t(cells);
    mask.spacing[size_t(c)] = step[c];
    mask.origin[size_t(c)] = lo[c] - step[c];
    total *= cells;
  }
  if (total > kMaxVoxels) {
    return Status(StatusCode::kInvalidArgument,
                  "voxelizeSurface: the grid " + std::to_string(mask.dims[0]) + " x " +
                      std::to_string(mask.dims[1]) + " x " + std::to_string(mask.dims[2]) +
                      " has more than 2^31 voxels; use a larger voxel size or slice spacing");
  }
  const int64_t nx = mask.dims[0], ny = mask.dims[1], nz = mask.dims[2];
  mask.inside.assign(mask.voxelCount(), 0);

  // Project the triangles, reversed where the orientation fix asks for it.
  std::vector<Projected> tris(nt);
  for (size_t t = 0; t < nt; ++t) {
    Projected& p = tris[t];
    uint32_t idx[3] = {surface.triangles[3 * t], surface.triangles[3 * t + 1],
                       surface.triangles[3 * t + 2]};
    if (flip[t]) std::swap(idx[1], idx[2]);
    for (int k = 0; k < 3; ++k) {
      const float* q = &surface.positions[3 * size_t(idx[k])];
      p.x[k] = q[0];
      p.yz[k][0] = q[1];
      p.yz[k][1] = q[2];
    }
    p.ymin = std::min({p.yz[0][0], p.yz[1][0], p.yz[2][0]});
    p.ymax = std::max({p.yz[0][0], p.yz[1][0], p.yz[2][0]});
    p.zmin = std::min({p.yz[0][1], p.yz[1][1], p.yz[2][1]});
    p.zmax = std::max({p.yz[0][1], p.yz[1][1], p.yz[2][1]});
    p.orientation = orient2d(p.yz[0], p.yz[1], p.yz[2]);
  }

  // Bin triangles by the slices their z-extent spans (floor/ceil: the exact test decides).
  auto span = [](double a, double b, double origin, double h, int64_t n, int64_t* first,
                 int64_t* last) {
    double f = std::floor((a - origin) / h), l = std::ceil((b - origin) / h);
    *first = int64_t(std::max(0.0, f));
    *last = int64_t(std::min(double(n - 1), l));
    return *first <= *last;
  };
  std::vector<int64_t> slice_start(size_t(nz) + 1, 0);
  for (const Projected& p : tris) {
    int64_t k0, k1;
    if (p.orientation != 0 && span(p.zmin, p.zmax, mask.origin[2], ss, nz, &k0, &k1)) {
      for (int64_t k = k0; k <= k1; ++k) ++slice_start[size_t(k) + 1];
    }
  }
  for (int64_t k = 0; k < nz; ++k) slice_start[size_t(k) + 1] += slice_start[size_t(k)];
  std::vector<uint32_t> slice_tris(static_cast<size_t>(slice_start[size_t(nz)]));
  {
    std::vector<int64_t> fill(slice_start.begin(), slice_start.end() - 1);
    for (size_t t = 0; t < nt; ++t) {
      int64_t k0, k1;
      const Projected& p = tris[t];
      if (p.orientation != 0 && span(p.zmin, p.zmax, mask.origin[2], ss, nz, &k0, &k1)) {
        for (int64_t k = k0; k <= k1; ++k) slice_tris[size_t(fill[size_t(k)]++)] = uint32_t(t);
      }
    }
  }

  struct Crossing {
    double x;
    int weight;
  };
  std::vector<int64_t> row_start(size_t(ny) + 1);
  std::vector<uint32_t> row_tris;
  std::vector<Crossing> crossings;
  size_t inside_count = 0;
  for (int64_t k = 0; k < nz; ++k) {
    const double zk = mask.origin[2] + double(k) * ss;
    const uint32_t* first = slice_tris.data() + slice_start[size_t(k)];
    const uint32_t* last = slice_tris.data() + slice_start[size_t(k) + 1];
    if (first == last) continue;
    std::fill(row_start.begin(), row_start.end(), 0);
    for (const uint32_t* t = first; t != last; ++t) {
      int64_t j0, j1;
      if (span(tris[*t].ymin, tris[*t].ymax, mask.origin[1], vs, ny, &j0, &j1)) {
        for (int64_t j = j0; j <= j1; ++j) ++row_start[size_t(j) + 1];
      }
    }
    for (int64_t j = 0; j < ny; ++j) row_start[size_t(j) + 1] += row_start[size_t(j)];
    row_tris.resize(size_t(row_start[size_t(ny)]));
    {
      std::vector<int64_t> fill(row_start.begin(), row_start.end() - 1);
      for (const uint32_t* t = first; t != last; ++t) {
        int64_t j0, j1;
        if (span(tris[*t].ymin, tris[*t].ymax, mask.origin[1], vs, ny, &j0, &j1)) {
          for (int64_t j = j0; j <= j1; ++j) row_tris[size_t(fill[size_t(j)]++)] = *t;
        }
      }
    }
    for (int64_t j = 0; j < ny; ++j) {
      const double q[2] = {mask.origin[1] + double(j) * vs, zk};
      crossings.clear();
      for (int64_t r = row_start[size_t(j)]; r < row_start[size_t(j) + 1]; ++r) {
        const Projected& p = tris[row_tris[size_t(r)]];
        if (q[0] < p.ymin || q[0] > p.ymax || q[1] < p.zmin || q[1] > p.zmax) continue;
        const int s = p.orientation;
        if (edgeSide(p.yz[0], p.yz[1], q) != s || edgeSide(p.yz[1], p.yz[2], q) != s ||
            edgeSide(p.yz[2], p.yz[0], q) != s) {
          continue;
        }
        // x of the crossing: x0 + (u (x1 - x0) + v (x2 - x0)) / D, dividing last so that faces
        // of constant x (and small integer geometry) give their x exactly.
        const double by = p.yz[1][0] - p.yz[0][0], bz = p.yz[1][1] - p.yz[0][1];
        const double cy = p.yz[2][0] - p.yz[0][0], cz = p.yz[2][1] - p.yz[0][1];
        const double qy = q[0] - p.yz[0][0], qz = q[1] - p.yz[0][1];
        const double d = by * cz - bz * cy;
        const double u = qy * cz - qz * cy, v = by * qz - bz * qy;
        const double xmin = std::min({p.x[0], p.x[1], p.x[2]});
        const double xmax = std::max({p.x[0], p.x[1], p.x[2]});
        double x = p.x[0] + (u * (p.x[1] - p.x[0]) + v * (p.x[2] - p.x[0])) / d;
        if (!std::isfinite(x)) x = (p.x[0] + p.x[1] + p.x[2]) / 3;
        x = std::min(xmax, std::max(xmin, x));
        crossings.push_back({x, -s});
      }
      if (crossings.empty()) continue;
      std::sort(crossings.begin(), crossings.end(),
                [](const Crossing& a, const Crossing& b) { return a.x < b.x; });
      uint8_t* row = mask.inside.data() + mask.index(0, j, k);
      int winding = 0;
      size_t c = 0;
      for (int64_t i = 0; i < nx; ++i) {
        const double xi = mask.origin[0] + double(i) * vs;
        while (c < crossings.size() && crossings[c].x < xi) winding += crossings[c++].weight;
        if (c == crossings.size() && winding == 0) break;
        if (winding != 0) {
          row[i] = 1;
          ++inside_count;
        }
      }
    }
  }
  if (inside_count == 0) {
    return Status(StatusCode::kInvalidMesh,
                  "voxelizeSurface: the surface encloses no voxel centre (it encloses nothing, "
                  "or nothing at voxel size " + std::to_string(vs) + " and slice spacing " +
                      std::to_string(ss) + ")");
  }
  return mask;
}

}  // namespace tetlod::lod
