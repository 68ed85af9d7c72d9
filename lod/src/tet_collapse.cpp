// The half-edge collapse engine of the slab surface simplification (see tet_collapse.h).
#include "tet_collapse.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "tetlod/lod/predicates.h"

namespace tetlod::lod::detail {
namespace {

/// Rounds of geometry-free flips one collapse may do before it is refused.
constexpr int kMaxFlipRounds = 4;
/// A collapse leaving more flat tets than this is refused without trying flips (a hub vertex
/// would otherwise flip its fans back and forth for every candidate).
constexpr size_t kMaxFlatTets = 8;

/// Local vertices of the face opposite local vertex f, outward for a positive tet.
constexpr int kFace[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};

inline uint64_t pairKey(uint32_t a, uint32_t b) {
  return a < b ? (uint64_t(a) << 32) | b : (uint64_t(b) << 32) | a;
}

inline bool hasVertex(const uint32_t* t, uint32_t v) {
  return t[0] == v || t[1] == v || t[2] == v || t[3] == v;
}

inline bool triHas(const Tri& f, uint32_t v) { return f[0] == v || f[1] == v || f[2] == v; }

Tri sortedTri(Tri f) {
  std::sort(f.begin(), f.end());
  return f;
}

// ---- exact triangle intersection ------------------------------------------------------------

/// The axis to drop so that the projection of the non-degenerate triangle (a, b, c) is
/// non-degenerate (exact).
int dropAxis(const double* a, const double* b, const double* c) {
  for (int k : {2, 0, 1}) {
    const int i = (k + 1) % 3, j = (k + 2) % 3;
    const double pa[2] = {a[i], a[j]}, pb[2] = {b[i], b[j]}, pc[2] = {c[i], c[j]};
    if (orient2d(pa, pb, pc) != 0) return k;
  }
  return 2;
}

struct P2 {
  double v[2];
};

P2 project(const double* p, int k) { return {{p[(k + 1) % 3], p[(k + 2) % 3]}}; }

bool onSegment2(const P2& a, const P2& b, const P2& p) {  // p collinear with a, b
  return std::min(a.v[0], b.v[0]) <= p.v[0] && p.v[0] <= std::max(a.v[0], b.v[0]) &&
         std::min(a.v[1], b.v[1]) <= p.v[1] && p.v[1] <= std::max(a.v[1], b.v[1]);
}

bool segmentsIntersect2(const P2& p, const P2& q, const P2& a, const P2& b) {
  const int d1 = orient2d(a.v, b.v, p.v), d2 = orient2d(a.v, b.v, q.v);
  const int d3 = orient2d(p.v, q.v, a.v), d4 = orient2d(p.v, q.v, b.v);
  if (d1 * d2 < 0 && d3 * d4 < 0) return true;
  if (d1 == 0 && onSegment2(a, b, p)) return true;
  if (d2 == 0 && onSegment2(a, b, q)) return true;
  if (d3 == 0 && onSegment2(p, q, a)) return true;
  if (d4 == 0 && onSegment2(p, q, b)) return true;
  return false;
}

bool inTriangle2(const P2& a, const P2& b, const P2& c, const P2& p) {  // closed
  const int s = orient2d(a.v, b.v, c.v);
  return orient2d(a.v, b.v, p.v) * s >= 0 && orient2d(b.v, c.v, p.v) * s >= 0 &&
         orient2d(c.v, a.v, p.v) * s >= 0;
}

/// Closed segment pq against the closed non-degenerate triangle abc.
bool segmentTriangle(const double* p, const double* q, const double* a, const double* b,
                     const double* c) {
  const int o1 = orient3d(a, b, c, p), o2 = orient3d(a, b, c, q);
  if (o1 == 0 && o2 == 0) {
    const int k = dropAxis(a, b, c);
    const P2 pp = project(p, k), pq = project(q, k), pa = project(a, k), pb = project(b, k),
             pc = project(c, k);
    return inTriangle2(pa, pb, pc, pp) || inTriangle2(pa, pb, pc, pq) ||
           segmentsIntersect2(pp, pq, pa, pb) || segmentsIntersect2(pp, pq, pb, pc) ||
           segmentsIntersect2(pp, pq, pc, pa);
  }
  if (o1 == o2) return false;
  if (o1 * o2 > 0) return false;
  const int s1 = orient3d(p, q, a, b), s2 = orient3d(p, q, b, c), s3 = orient3d(p, q, c, a);
  const bool pos = s1 > 0 || s2 > 0 || s3 > 0, neg = s1 < 0 || s2 < 0 || s3 < 0;
  return !(pos && neg);
}

}  // namespace

bool trianglesIntersect(const double* pos, const Tri& a, const Tri& b) {
  auto P = [&](uint32_t v) { return pos + 3 * size_t(v); };
  int shared = 0;
  bool a_shared[3] = {false, false, false}, b_shared[3] = {false, false, false};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (a[i] == b[j]) {
        a_shared[i] = b_shared[j] = true;
        ++shared;
      }
  if (shared >= 3) return true;
  if (shared == 0) {
    for (int i = 0; i < 3; ++i) {
      if (segmentTriangle(P(a[i]), P(a[(i + 1) % 3]), P(b[0]), P(b[1]), P(b[2]))) return true;
      if (segmentTriangle(P(b[i]), P(b[(i + 1) % 3]), P(a[0]), P(a[1]), P(a[2]))) return true;
    }
    return false;
  }
  uint32_t ao[2], bo[2];
  int na = 0, nb = 0;
  for (int i = 0; i < 3; ++i) {
    if (!a_shared[i]) ao[na++] = a[i];
    if (!b_shared[i]) bo[nb++] = b[i];
  }
  if (shared == 1) {
    // The intersection is convex and holds the shared vertex s; it holds more exactly when the
    // edge of one triangle opposite s meets the other triangle.
    return segmentTriangle(P(ao[0]), P(ao[1]), P(b[0]), P(b[1]), P(b[2])) ||
           segmentTriangle(P(bo[0]), P(bo[1]), P(a[0]), P(a[1]), P(a[2]));
  }
  // One shared edge pq: they overlap only when coplanar with both others on one side of pq.
  uint32_t pq[2];
  int np = 0;
  for (int i = 0; i < 3; ++i)
    if (a_shared[i]) pq[np++] = a[i];
  const double *p = P(pq[0]), *q = P(pq[1]), *x = P(ao[0]), *y = P(bo[0]);
  if (orient3d(p, q, x, y) != 0) return false;
  const int k = dropAxis(p, q, x);
  const P2 pp = project(p, k), pqq = project(q, k), px = project(x, k), py = project(y, k);
  return orient2d(pp.v, pqq.v, px.v) * orient2d(pp.v, pqq.v, py.v) > 0;
}

// ---- quadric --------------------------------------------------------------------------------

void Quadric::addPlane(const double n[3], double d, double w) {
  a00 += w * n[0] * n[0];
  a01 += w * n[0] * n[1];
  a02 += w * n[0] * n[2];
  a11 += w * n[1] * n[1];
  a12 += w * n[1] * n[2];
  a22 += w * n[2] * n[2];
  b0 += w * d * n[0];
  b1 += w * d * n[1];
  b2 += w * d * n[2];
  c += w * d * d;
}

void Quadric::add(const Quadric& q) {
  a00 += q.a00, a01 += q.a01, a02 += q.a02, a11 += q.a11, a12 += q.a12, a22 += q.a22;
  b0 += q.b0, b1 += q.b1, b2 += q.b2, c += q.c;
}

double Quadric::error(const double p[3]) const {
  const double x = p[0], y = p[1], z = p[2];
  const double e = a00 * x * x + 2 * a01 * x * y + 2 * a02 * x * z + a11 * y * y +
                   2 * a12 * y * z + a22 * z * z + 2 * (b0 * x + b1 * y + b2 * z) + c;
  return e > 0 ? e : 0;
}

// ---- setup ----------------------------------------------------------------------------------

Status TetCollapser::build(const SlabMesh& slab) {
  const size_t n = slab.vertexCount();
  if (slab.positions.size() != 3 * n || slab.input_vertex.size() != n ||
      slab.vertex_plane.size() != n || slab.vertex_flags.size() != n || slab.tets.size() % 4)
    return Status(StatusCode::kInvalidArgument,
                  "slab arrays disagree: " + std::to_string(slab.positions.size()) +
                      " coordinates, " + std::to_string(slab.input_vertex.size()) +
                      " input indices, " + std::to_string(slab.vertex_plane.size()) +
                      " planes, " + std::to_string(slab.vertex_flags.size()) + " flags, " +
                      std::to_string(slab.tets.size()) + " tet indices");
  if (slab.bottom_plane >= slab.top_plane)
    return Status(StatusCode::kInvalidArgument,
                  "slab bottom plane " + std::to_string(slab.bottom_plane) +
                      " is not below its top plane " + std::to_string(slab.top_plane));
  if (n >= UINT32_MAX || slab.tetCount() >= UINT32_MAX / 4)
    return Status(StatusCode::kInvalidArgument, "slab too large");
  bottom_plane_ = slab.bottom_plane;
  top_plane_ = slab.top_plane;
  pos_.resize(3 * n);
  plane_ = slab.vertex_plane;
  for (size_t i = 0; i < 3 * n; ++i) {
    pos_[i] = slab.positions[i];
    if (!std::isfinite(pos_[i]))
      return Status(StatusCode::kInvalidArgument,
                    "slab vertex " + std::to_string(i / 3) + " has a non-finite coordinate");
  }
  for (size_t v = 0; v < n; ++v)
    if (plane_[v] < bottom_plane_ || plane_[v] > top_plane_)
      return Status(StatusCode::kInvalidArgument,
                    "slab vertex " + std::to_string(v) + " lies on plane " +
                        std::to_string(plane_[v]) + ", outside the slab's planes " +
                        std::to_string(bottom_plane_) + " .. " + std::to_string(top_plane_));
  tets_ = slab.tets;
  const size_t tc = tets_.size() / 4;
  for (size_t t = 0; t < tc; ++t) {
    const uint32_t* q = &tets_[4 * t];
    for (int k = 0; k < 4; ++k) {
      if (q[k] >= n)
        return Status(StatusCode::kInvalidArgument,
                      "slab tet " + std::to_string(t) + " has vertex index " +
                          std::to_string(q[k]) + " >= " + std::to_string(n));
      for (int j = 0; j < k; ++j)
        if (q[j] == q[k])
          return Status(StatusCode::kInvalidArgument,
                        "slab tet " + std::to_string(t) + " repeats vertex " +
                            std::to_string(q[k]));
    }
  }
  tet_alive_.assign(tc, 1);
  alive_tets_ = tc;
  // Vertex -> tet lists.
  std::vector<uint32_t> count(n, 0);
  for (uint32_t i : tets_) ++count[i];
  vertex_tets_.assign(n, {});
  changed_at_.assign(n, 0);
  change_stamp_ = 0;
  orientation_refusals_.clear();  // made by the first tryCollapse (most engines never try)
  for (size_t v = 0; v < n; ++v) vertex_tets_[v].reserve(count[v]);
  for (size_t t = 0; t < tc; ++t)
    for (int k = 0; k < 4; ++k) vertex_tets_[tets_[4 * t + k]].push_back(uint32_t(t));
  // Face adjacency: faces bucketed by their smallest vertex, then sorted in each bucket.
  struct FaceRec {
    uint32_t b, c, tf;
  };
  std::vector<uint32_t> offset(n + 1, 0);
  auto faceOf = [&](size_t t, int f, uint32_t out[3]) {
    const uint32_t* q = &tets_[4 * t];
    out[0] = q[kFace[f][0]], out[1] = q[kFace[f][1]], out[2] = q[kFace[f][2]];
    std::sort(out, out + 3);
  };
  uint32_t fv[3];
  for (size_t t = 0; t < tc; ++t)
    for (int f = 0; f < 4; ++f) {
      faceOf(t, f, fv);
      ++offset[fv[0] + 1];
    }
  for (size_t v = 0; v < n; ++v) offset[v + 1] += offset[v];
  std::vector<FaceRec> recs(4 * tc);
  std::vector<uint32_t> fill(offset.begin(), offset.end() - 1);
  for (size_t t = 0; t < tc; ++t)
    for (int f = 0; f < 4; ++f) {
      faceOf(t, f, fv);
      recs[fill[fv[0]]++] = {fv[1], fv[2], uint32_t(4 * t + f)};
    }
  adjacency_.assign(4 * tc, kNoTet);
  for (size_t v = 0; v < n; ++v) {
    auto first = recs.begin() + offset[v], last = recs.begin() + offset[v + 1];
    std::sort(first, last, [](const FaceRec& x, const FaceRec& y) {
      return x.b != y.b ? x.b < y.b : x.c != y.c ? x.c < y.c : x.tf < y.tf;
    });
    for (auto it = first; it != last;) {
      auto run = it + 1;
      while (run != last && run->b == it->b && run->c == it->c) ++run;
      if (run - it > 2)
        return Status(StatusCode::kInvalidArgument,
                      "slab face (" + std::to_string(v) + ", " + std::to_string(it->b) + ", " +
                          std::to_string(it->c) + ") is shared by " +
                          std::to_string(run - it) + " tets");
      if (run - it == 2) {
        adjacency_[it->tf] = (it + 1)->tf / 4;
        adjacency_[(it + 1)->tf] = it->tf / 4;
      }
      it = run;
    }
  }
  mark_v_.assign(n, 0);
  mark_uv_.assign(n, 0);
  stamp_ = 0;
  boundary_.assign(n, 0);
  quadric_.assign(quadrics_ ? n : 0, Quadric{});
  sharp_.clear();
  return Status::ok();
}

void TetCollapser::killTet(uint32_t t) {
  if (!tet_alive_[t]) return;
  touchTet(t);
  tet_alive_[t] = 0;
  --alive_tets_;
}

Status TetCollapser::prepare(double sharp_angle_deg) {
  const size_t n = vertexCount();
  const size_t tc = tets_.size() / 4;
  std::vector<Tri> bfaces;
  for (size_t t = 0; t < tc; ++t) {
    if (!tet_alive_[t]) continue;
    const uint32_t* q = &tets_[4 * t];
    for (int f = 0; f < 4; ++f) {
      const uint32_t nb = adjacency_[4 * t + f];
      if (nb != kNoTet && tet_alive_[nb]) continue;
      bfaces.push_back({q[kFace[f][0]], q[kFace[f][1]], q[kFace[f][2]]});
    }
  }
  adjacency_.clear();
  adjacency_.shrink_to_fit();
  double edge_sum = 0;
  for (const Tri& f : bfaces) {
    const double *a = pos(f[0]), *b = pos(f[1]), *c = pos(f[2]);
    const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const double w[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    double nn[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2],
                    u[0] * w[1] - u[1] * w[0]};
    const double len = std::sqrt(nn[0] * nn[0] + nn[1] * nn[1] + nn[2] * nn[2]);
    edge_sum += std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    for (uint32_t v : f) boundary_[v] = 1;
    if (len <= 0) continue;
    for (double& x : nn) x /= len;
    const double d = -(nn[0] * a[0] + nn[1] * a[1] + nn[2] * a[2]);
    if (quadrics_)
      for (uint32_t v : f) quadric_[v].addPlane(nn, d, 0.5 * len);
  }
  // Grid over the bounding box of the used vertices.
  double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  bool any = false;
  for (size_t v = 0; v < n; ++v) {
    if (vertex_tets_[v].empty()) continue;
    for (int k = 0; k < 3; ++k) {
      const double x = pos_[3 * v + k];
      if (!any || x < lo[k]) lo[k] = x;
      if (!any || x > hi[k]) hi[k] = x;
    }
    any = true;
  }
  double cell = bfaces.empty() ? 1.0 : 2.0 * edge_sum / double(bfaces.size());
  if (!(cell > 0)) cell = 1.0;
  const double cap = std::max<double>(1024.0, 2.0 * double(bfaces.size()));
  for (;;) {
    double total = 1;
    for (int k = 0; k < 3; ++k) total *= std::floor((hi[k] - lo[k]) / cell) + 1;
    if (total <= cap) break;
    cell *= 1.26;
  }
  for (int k = 0; k < 3; ++k) {
    grid_origin_[k] = lo[k];
    grid_dims_[k] = int(std::floor((hi[k] - lo[k]) / cell)) + 1;
  }
  inv_cell_ = 1.0 / cell;
  cells_.assign(size_t(grid_dims_[0]) * grid_dims_[1] * grid_dims_[2], {});
  faces_.clear();
  face_alive_.clear();
  face_stamp_.clear();
  face_index_.reset(bfaces.size());
  // Collapses add faces as they remove others (the ids are not reused): a quarter more room.
  const size_t room = bfaces.size() + bfaces.size() / 4;
  faces_.reserve(room);
  face_alive_.reserve(room);
  face_stamp_.reserve(room);
  for (const Tri& f : bfaces) gridAdd(f);
  // Boundary edges: each must be shared by exactly two boundary faces; sharp ones recorded.
  struct HalfEdge {
    uint64_t key;
    uint32_t face;
  };
  std::vector<HalfEdge> half;
  half.reserve(3 * bfaces.size());
  for (uint32_t i = 0; i < bfaces.size(); ++i)
    for (int k = 0; k < 3; ++k) half.push_back({pairKey(bfaces[i][k], bfaces[i][(k + 1) % 3]), i});
  std::sort(half.begin(), half.end(), [](const HalfEdge& x, const HalfEdge& y) {
    return x.key != y.key ? x.key < y.key : x.face < y.face;
  });
  sharp_edge_count_ = 0;
  const double pi = std::acos(-1.0);
  for (size_t i = 0; i < half.size();) {
    size_t j = i + 1;
    while (j < half.size() && half[j].key == half[i].key) ++j;
    if (j - i != 2) {
      const uint32_t a = uint32_t(half[i].key >> 32), b = uint32_t(half[i].key);
      return Status(StatusCode::kInvalidArgument,
                    "slab boundary edge (" + std::to_string(a) + ", " + std::to_string(b) +
                        ") is used by " + std::to_string(j - i) +
                        " boundary faces (not a manifold boundary)");
    }
    if (sharp_angle_deg > 0) {
      const uint32_t a = uint32_t(half[i].key >> 32), b = uint32_t(half[i].key);
      const Tri& f1 = bfaces[half[i].face];
      const Tri& f2 = bfaces[half[i + 1].face];
      auto normal = [&](const Tri& f, double out[3]) {
        const double *p = pos(f[0]), *q = pos(f[1]), *r = pos(f[2]);
        const double u[3] = {q[0] - p[0], q[1] - p[1], q[2] - p[2]};
        const double w[3] = {r[0] - p[0], r[1] - p[1], r[2] - p[2]};
        out[0] = u[1] * w[2] - u[2] * w[1];
        out[1] = u[2] * w[0] - u[0] * w[2];
        out[2] = u[0] * w[1] - u[1] * w[0];
        const double len = std::sqrt(out[0] * out[0] + out[1] * out[1] + out[2] * out[2]);
        if (len > 0)
          for (int k = 0; k < 3; ++k) out[k] /= len;
      };
      double n1[3], n2[3];
      normal(f1, n1);
      normal(f2, n2);
      uint32_t c2 = f2[0];
      for (uint32_t x : f2)
        if (x != a && x != b) c2 = x;
      const double* pa = pos(a);
      const double* pc = pos(c2);
      const double side =
          n1[0] * (pc[0] - pa[0]) + n1[1] * (pc[1] - pa[1]) + n1[2] * (pc[2] - pa[2]);
      const double dot = std::max(-1.0, std::min(1.0, n1[0] * n2[0] + n1[1] * n2[1] + n1[2] * n2[2]));
      const double phi = std::acos(dot) * 180.0 / pi;
      const double interior = side < 0 ? 180.0 - phi : 180.0 + phi;
      if (interior < sharp_angle_deg) {
        sharp_[a].push_back(b);
        sharp_[b].push_back(a);
        ++sharp_edge_count_;
      }
    }
    i = j;
  }
  return Status::ok();
}

// ---- queries --------------------------------------------------------------------------------

const std::vector<uint32_t>& TetCollapser::star(uint32_t v) {
  std::vector<uint32_t>& list = vertex_tets_[v];
  size_t w = 0;
  for (size_t i = 0; i < list.size(); ++i)
    if (tet_alive_[list[i]]) list[w++] = list[i];
  list.resize(w);
  return list;
}

void TetCollapser::neighbours(uint32_t v, std::vector<uint32_t>& out) {
  out.clear();
  for (uint32_t t : star(v))
    for (int k = 0; k < 4; ++k)
      if (tets_[4 * size_t(t) + k] != v) out.push_back(tets_[4 * size_t(t) + k]);
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
}

void TetCollapser::contourNeighbours(uint32_t v, std::vector<uint32_t>& out) {
  out.clear();
  boundaryFaces(v, contour_faces_);
  contour_scratch_.clear();
  const uint32_t p = plane_[v];
  for (const Tri& f : contour_faces_) {
    const bool on = plane_[f[0]] == p && plane_[f[1]] == p && plane_[f[2]] == p;
    for (uint32_t x : f)
      if (x != v) contour_scratch_.push_back({x, on ? 1 : 2});
  }
  std::sort(contour_scratch_.begin(), contour_scratch_.end());
  for (size_t i = 0; i < contour_scratch_.size();) {
    size_t j = i;
    int mask = 0;
    while (j < contour_scratch_.size() && contour_scratch_[j].first == contour_scratch_[i].first)
      mask |= contour_scratch_[j++].second;
    if (mask == 3) out.push_back(contour_scratch_[i].first);
    i = j;
  }
}

bool TetCollapser::leavesRidge(uint32_t u, uint32_t w) {
  contourNeighbours(u, ridge_scratch_);
  return std::find(ridge_scratch_.begin(), ridge_scratch_.end(), w) != ridge_scratch_.end();
}

bool TetCollapser::leavesRidgeAt(uint32_t w, const std::vector<Tri>& changed,
                                 const std::vector<Tri>& after) const {
  if (plane_[w] != bottom_plane_ && plane_[w] != top_plane_) return false;
  for (const Tri& f : changed) {
    if (!triHas(f, w)) continue;
    for (uint32_t x : f) {
      if (x == w || plane_[x] != plane_[w]) continue;
      bool plane_face = false;
      for (const Tri& g : after)
        if (triHas(g, x)) plane_face = plane_face || onKeptPlane(g);
      if (!plane_face) return true;
    }
  }
  return false;
}

bool TetCollapser::insidePlaneRegion(uint32_t v) {
  // boundaryFaces' count of the star's faces, without its sorted list: the first boundary face
  // off v's plane decides.
  if (!boundary_[v]) return false;
  countStarFaces(v);
  const uint32_t p = plane_[v];
  bool any = false;
  for (size_t i = 0; i < face_scratch_.size(); ++i) {
    if (face_counts_[i] != 1) continue;
    const Tri& f = face_scratch_[i].second;
    if (plane_[f[0]] != p || plane_[f[1]] != p || plane_[f[2]] != p) return false;
    any = true;
  }
  return any;
}

void TetCollapser::countStarFaces(uint32_t v) {
  face_scratch_.clear();
  for (uint32_t t : star(v)) {
    const uint32_t* q = &tets_[4 * size_t(t)];
    for (int f = 0; f < 4; ++f) {
      if (q[f] == v) continue;
      const Tri tri{q[kFace[f][0]], q[kFace[f][1]], q[kFace[f][2]]};
      uint32_t o[2];
      int no = 0;
      for (uint32_t x : tri)
        if (x != v) o[no++] = x;
      face_scratch_.push_back({pairKey(o[0], o[1]), tri});
    }
  }
  // A face is on the boundary when its key (its two vertices other than v) occurs once: the
  // keys counted in a small open-addressing table (face_counts_ of a key's first face).
  const size_t n = face_scratch_.size();
  int bits = 4;
  while ((size_t(1) << bits) < 2 * n) ++bits;
  constexpr uint32_t kEmpty = UINT32_MAX;
  face_slots_.assign(size_t(1) << bits, kEmpty);
  face_counts_.assign(n, 0);
  const size_t mask = (size_t(1) << bits) - 1;
  for (uint32_t i = 0; i < n; ++i) {
    const uint64_t key = face_scratch_[i].first;
    size_t h = size_t((key * 0x9E3779B97F4A7C15ull) >> (64 - bits));
    while (face_slots_[h] != kEmpty && face_scratch_[face_slots_[h]].first != key)
      h = (h + 1) & mask;
    if (face_slots_[h] == kEmpty) face_slots_[h] = i;
    ++face_counts_[face_slots_[h]];
  }
}

void TetCollapser::boundaryFaces(uint32_t v, std::vector<Tri>& out) {
  out.clear();
  if (!boundary_[v]) return;
  countStarFaces(v);
  // The single ones, sorted by key.
  const size_t n = face_scratch_.size();
  face_single_.clear();
  for (uint32_t i = 0; i < n; ++i)
    if (face_counts_[i] == 1) face_single_.push_back(i);
  std::sort(face_single_.begin(), face_single_.end(), [&](uint32_t a, uint32_t b) {
    return face_scratch_[a].first < face_scratch_[b].first;
  });
  for (uint32_t i : face_single_) out.push_back(face_scratch_[i].second);
}

// ---- grid -----------------------------------------------------------------------------------

void TetCollapser::cellRange(const Tri& face, int lo[3], int hi[3]) const {
  for (int k = 0; k < 3; ++k) {
    double mn = pos(face[0])[k], mx = mn;
    for (int i = 1; i < 3; ++i) {
      mn = std::min(mn, pos(face[i])[k]);
      mx = std::max(mx, pos(face[i])[k]);
    }
    lo[k] = std::max(0, std::min(grid_dims_[k] - 1, int(std::floor((mn - grid_origin_[k]) * inv_cell_))));
    hi[k] = std::max(0, std::min(grid_dims_[k] - 1, int(std::floor((mx - grid_origin_[k]) * inv_cell_))));
  }
}

uint32_t TetCollapser::gridAdd(const Tri& face) {
  const auto id = uint32_t(faces_.size());
  faces_.push_back(face);
  face_alive_.push_back(1);
  face_stamp_.push_back(0);
  face_index_.put(sortedTri(face), id, faces_);
  int lo[3], hi[3];
  cellRange(face, lo, hi);
  for (int z = lo[2]; z <= hi[2]; ++z)
    for (int y = lo[1]; y <= hi[1]; ++y)
      for (int x = lo[0]; x <= hi[0]; ++x)
        cells_[(size_t(z) * grid_dims_[1] + y) * grid_dims_[0] + x].push_back(id);
  return id;
}

void TetCollapser::gridRemove(uint32_t id) {
  face_alive_[id] = 0;
  const Tri key = sortedTri(faces_[id]);
  if (face_index_.find(key, faces_) == id) face_index_.erase(key, faces_);
  int lo[3], hi[3];
  cellRange(faces_[id], lo, hi);
  for (int z = lo[2]; z <= hi[2]; ++z)
    for (int y = lo[1]; y <= hi[1]; ++y)
      for (int x = lo[0]; x <= hi[0]; ++x) {
        std::vector<uint32_t>& c = cells_[(size_t(z) * grid_dims_[1] + y) * grid_dims_[0] + x];
        for (size_t i = 0; i < c.size(); ++i)
          if (c[i] == id) {
            c[i] = c.back();
            c.pop_back();
            break;
          }
      }
}

uint32_t TetCollapser::gridFind(const Tri& face) {
  return face_index_.find(sortedTri(face), faces_);
}

bool TetCollapser::boundaryIntersects(const Tri& face, const std::vector<uint32_t>& skip_ids) {
  if (++face_stamp_value_ == 0) {
    std::fill(face_stamp_.begin(), face_stamp_.end(), 0);
    face_stamp_value_ = 1;
  }
  double bmin[3], bmax[3];
  for (int k = 0; k < 3; ++k) {
    bmin[k] = bmax[k] = pos(face[0])[k];
    for (int i = 1; i < 3; ++i) {
      bmin[k] = std::min(bmin[k], pos(face[i])[k]);
      bmax[k] = std::max(bmax[k], pos(face[i])[k]);
    }
  }
  int lo[3], hi[3];
  cellRange(face, lo, hi);
  for (int z = lo[2]; z <= hi[2]; ++z)
    for (int y = lo[1]; y <= hi[1]; ++y)
      for (int x = lo[0]; x <= hi[0]; ++x)
        for (uint32_t id : cells_[(size_t(z) * grid_dims_[1] + y) * grid_dims_[0] + x]) {
          if (face_stamp_[id] == face_stamp_value_) continue;
          face_stamp_[id] = face_stamp_value_;
          if (!face_alive_[id]) continue;
          if (std::find(skip_ids.begin(), skip_ids.end(), id) != skip_ids.end()) continue;
          const Tri& g = faces_[id];
          bool apart = false;
          for (int k = 0; k < 3 && !apart; ++k) {
            const double a = pos(g[0])[k], b = pos(g[1])[k], c = pos(g[2])[k];
            if (std::max(a, std::max(b, c)) < bmin[k] || std::min(a, std::min(b, c)) > bmax[k])
              apart = true;
          }
          if (apart) continue;
          if (trianglesIntersect(pos_.data(), face, g)) return true;
        }
  return false;
}

// ---- the collapse ---------------------------------------------------------------------------

uint32_t TetCollapser::addTet(uint32_t a, uint32_t b, uint32_t c, uint32_t d) {
  if (orient3d(pos(a), pos(b), pos(c), pos(d)) < 0) std::swap(c, d);
  const auto t = uint32_t(tets_.size() / 4);
  tets_.push_back(a);
  tets_.push_back(b);
  tets_.push_back(c);
  tets_.push_back(d);
  tet_alive_.push_back(1);
  ++alive_tets_;
  for (uint32_t x : {a, b, c, d}) vertex_tets_[x].push_back(t);
  touchTet(t);
  return t;
}

bool TetCollapser::hasEdge(uint32_t a, uint32_t b) {
  for (uint32_t t : star(a))
    if (hasVertex(tet(t), b)) return true;
  return false;
}

bool TetCollapser::edgeRing(uint32_t a, uint32_t b, std::vector<uint32_t>& ring_tets,
                            std::vector<uint32_t>& ring) {
  ring_tets.clear();
  ring.clear();
  std::vector<std::array<uint32_t, 3>> around;  // tet, its two other vertices
  for (uint32_t t : star(a)) {
    const uint32_t* q = tet(t);
    if (!hasVertex(q, b)) continue;
    std::array<uint32_t, 3> e{t, 0, 0};
    int n = 1;
    for (int k = 0; k < 4; ++k)
      if (q[k] != a && q[k] != b) e[size_t(n++)] = q[k];
    around.push_back(e);
  }
  if (around.size() < 3) return false;
  // Walk the ring: each other vertex must be in exactly two of the tets.
  std::vector<uint8_t> used(around.size(), 0);
  ring_tets.push_back(around[0][0]);
  used[0] = 1;
  ring.push_back(around[0][1]);
  uint32_t next = around[0][2];
  while (ring.size() < around.size()) {
    ring.push_back(next);
    size_t found = SIZE_MAX;
    for (size_t i = 0; i < around.size(); ++i)
      if (!used[i] && (around[i][1] == next || around[i][2] == next)) {
        if (found != SIZE_MAX) return false;  // three tets meet at one face: not a ring
        found = i;
      }
    if (found == SIZE_MAX) return false;  // open: a boundary edge
    used[found] = 1;
    ring_tets.push_back(around[found][0]);
    next = around[found][1] == next ? around[found][2] : around[found][1];
  }
  return next == ring.front();
}

bool TetCollapser::removeInteriorEdge(uint32_t a, uint32_t b, int max_flips) {
  std::vector<uint32_t> ring_tets, ring;
  for (int flips = 0;; ) {
    if (!edgeRing(a, b, ring_tets, ring)) return false;
    const size_t k = ring.size();
    if (k == 3) {
      const uint32_t p = ring[0], q = ring[1], r = ring[2];
      const double oa = orient3d(pos(p), pos(q), pos(r), pos(a));
      const double ob = orient3d(pos(p), pos(q), pos(r), pos(b));
      if (oa == 0 || ob == 0 || (oa > 0) == (ob > 0)) return false;
      // Face pqr must be new: no tet outside the ring holds it.
      for (uint32_t t : star(p)) {
        const uint32_t* x = tet(t);
        if (hasVertex(x, q) && hasVertex(x, r)) return false;
      }
      for (uint32_t t : ring_tets) killTet(t);
      addTet(p, q, r, a);
      addTet(p, q, r, b);
      ++flips_;
      return true;
    }
    if (flips >= max_flips) return false;
    // A 2-3 flip of face (a, b, ring[i]) between the tets (a, b, ring[i-1], ring[i]) and
    // (a, b, ring[i], ring[i+1]) takes ring[i] out of the ring: the new edge ring[i-1]-ring[i+1]
    // must cross the face inside.
    bool done = false;
    for (size_t i = 0; i < k && !done; ++i) {
      const uint32_t x = ring[i], y = ring[(i + k - 1) % k], z = ring[(i + 1) % k];
      const uint32_t t1 = ring_tets[(i + k - 1) % k], t2 = ring_tets[i];
      const double o1 = orient3d(pos(y), pos(z), pos(a), pos(b));
      const double o2 = orient3d(pos(y), pos(z), pos(b), pos(x));
      const double o3 = orient3d(pos(y), pos(z), pos(x), pos(a));
      if (o1 == 0 || o2 == 0 || o3 == 0) continue;
      if ((o1 > 0) != (o2 > 0) || (o2 > 0) != (o3 > 0)) continue;
      if (hasEdge(y, z)) continue;
      killTet(t1);
      killTet(t2);
      addTet(y, z, a, b);
      addTet(y, z, b, x);
      addTet(y, z, x, a);
      ++flips_;
      ++flips;
      done = true;
    }
    if (!done) return false;
  }
}

bool TetCollapser::flipQuad(uint32_t v, uint32_t u, uint32_t t1) {
  // t1 = (v, a, b, c) with u coplanar with its link face abc; find t2 = (v, u, x, y), {x, y} in
  // {a, b, c}, and flip the diagonal xy of the planar quad (u, x, c', y) to uc'.
  uint32_t abc[3];
  int n = 0;
  for (int k = 0; k < 4; ++k)
    if (tet(t1)[k] != v) abc[n++] = tet(t1)[k];
  uint32_t t2 = kNoTet, x = 0, y = 0, c = 0;
  for (uint32_t t : star(v)) {
    const uint32_t* q = tet(t);
    if (!hasVertex(q, u)) continue;
    uint32_t o[2];
    int no = 0;
    for (int k = 0; k < 4; ++k)
      if (q[k] != v && q[k] != u) o[no++] = q[k];
    int in = 0, missing = -1;
    for (int i = 0; i < 3; ++i) {
      if (abc[i] == o[0] || abc[i] == o[1])
        ++in;
      else
        missing = i;
    }
    if (in == 2) {
      t2 = t, x = o[0], y = o[1], c = abc[missing];
      break;
    }
  }
  if (t2 == kNoTet) return false;
  const double *pv = pos(v), *pu = pos(u), *px = pos(x), *py = pos(y), *pc = pos(c);
  // Strictly convex quad: u, c on opposite sides of xy, and x, y on opposite sides of uc.
  if (orient3d(px, py, pv, pu) * orient3d(px, py, pv, pc) >= 0) return false;
  if (orient3d(pu, pc, pv, px) * orient3d(pu, pc, pv, py) >= 0) return false;
  // The new edge uc must not exist.
  for (uint32_t t : star(u))
    if (hasVertex(tet(t), c)) return false;
  // The tets across the two quad faces.
  auto across = [&](uint32_t p, uint32_t q, uint32_t r, uint32_t self) {
    for (uint32_t t : star(p)) {
      if (t == self) continue;
      const uint32_t* s = tet(t);
      if (hasVertex(s, q) && hasVertex(s, r)) return t;
    }
    return kNoTet;
  };
  const uint32_t w1 = across(x, y, c, t1), w2 = across(u, x, y, t2);
  uint32_t w = kNoTet;
  if ((w1 == kNoTet) != (w2 == kNoTet)) return false;
  if (w1 != kNoTet) {
    auto apex = [&](uint32_t t, uint32_t p, uint32_t q, uint32_t r) {
      for (int k = 0; k < 4; ++k) {
        const uint32_t a = tet(t)[k];
        if (a != p && a != q && a != r) return a;
      }
      return kNoTet;
    };
    w = apex(w1, x, y, c);
    if (w != apex(w2, u, x, y) || w == v) return false;
  }
  // Do it.
  const Tri f1 = {x, y, c}, f2 = {u, x, y};
  if (w == kNoTet) {
    const uint32_t id1 = gridFind(f1), id2 = gridFind(f2);
    if (id1 == UINT32_MAX || id2 == UINT32_MAX) return false;
    killTet(t1);
    killTet(t2);
    gridRemove(id1);
    gridRemove(id2);
    for (uint32_t e : {x, y}) {
      const uint32_t t = addTet(v, u, c, e);
      const uint32_t* q = tet(t);
      for (int f = 0; f < 4; ++f)
        if (q[f] == v) gridAdd({q[kFace[f][0]], q[kFace[f][1]], q[kFace[f][2]]});
    }
  } else {
    killTet(t1);
    killTet(t2);
    killTet(w1);
    killTet(w2);
    for (uint32_t apex : {v, w})
      for (uint32_t e : {x, y}) addTet(apex, u, c, e);
  }
  ++flips_;
  return true;
}

CollapseRefusal TetCollapser::collapse(uint32_t v, uint32_t u, PlaneFaceRule rule) {
  return collapseOnce(v, u, rule, 0);
}

CollapseRefusal TetCollapser::tryCollapse(uint32_t v, uint32_t u, PlaneFaceRule rule) {
  const uint64_t key = uint64_t(v) << 32 | u;
  OrientationRefusal* slot = nullptr;
  if (orientation_refusals_.empty()) {
    size_t slots = 256;  // about one per vertex, a power of two, at most 32 768
    while (slots < changed_at_.size() && slots < (size_t(1) << 15)) slots *= 2;
    orientation_refusals_.assign(slots, OrientationRefusal{});
  }
  if (v < changed_at_.size()) {
    const uint64_t h = key * 0x9E3779B97F4A7C15ull;
    slot = &orientation_refusals_[size_t(h >> 40) & (orientation_refusals_.size() - 1)];
    if (slot->key == key && slot->stamp == changed_at_[v] + 1) return CollapseRefusal::kOrientation;
  }
  allow_flips_ = false;
  dry_run_ = true;
  const CollapseRefusal r = collapseOnce(v, u, rule, 0);
  allow_flips_ = true;
  dry_run_ = false;
  if (slot && r == CollapseRefusal::kOrientation) *slot = {key, changed_at_[v] + 1};
  return r;
}

CollapseRefusal TetCollapser::collapseWithoutFlips(uint32_t v, uint32_t u, PlaneFaceRule rule) {
  allow_flips_ = false;
  const CollapseRefusal r = collapseOnce(v, u, rule, 0);
  allow_flips_ = true;
  return r;
}

CollapseRefusal TetCollapser::collapseOnce(uint32_t v, uint32_t u, PlaneFaceRule rule,
                                           int depth) {
  if (u == v) return CollapseRefusal::kNotEdge;
  const std::vector<uint32_t>& sv = star(v);
  s_uv_.clear();
  s_v_.clear();
  for (uint32_t t : sv) (hasVertex(tet(t), u) ? s_uv_ : s_v_).push_back(t);
  if (s_uv_.empty()) return CollapseRefusal::kNotEdge;

  // 2. Orientation and layering of the renamed tets.
  zero_tets_.clear();
  for (uint32_t t : s_v_) {
    uint32_t q[4];
    for (int k = 0; k < 4; ++k) q[k] = tet(t)[k] == v ? u : tet(t)[k];
    const bool one_plane = plane_[q[0]] == plane_[q[1]] && plane_[q[0]] == plane_[q[2]] &&
                           plane_[q[0]] == plane_[q[3]];
    // Four equal z make the determinant exactly zero (its z column vanishes): no exact stage.
    const double z = pos(q[0])[2];
    const int o = (pos(q[1])[2] == z && pos(q[2])[2] == z && pos(q[3])[2] == z)
                      ? 0
                      : orient3d(pos(q[0]), pos(q[1]), pos(q[2]), pos(q[3]));
    if (o < 0 || (one_plane && o != 0)) return CollapseRefusal::kOrientation;
    if (o == 0) zero_tets_.push_back(t);
  }
  if (!zero_tets_.empty()) {
    // Flat renamed tets whose link face is coplanar with u (a fan on a kept plane, or a planar
    // quad of grid-parallel faces): geometry-free flips make u a vertex of their faces. Flips
    // reach one ring further per round, so a face k edges from u needs k rounds.
    if (!allow_flips_ || depth >= kMaxFlipRounds || zero_tets_.size() > kMaxFlatTets)
      return CollapseRefusal::kOrientation;
    const std::vector<uint32_t> zero = zero_tets_;
    bool flipped = false;
    for (uint32_t t : zero)
      if (tet_alive_[t] && flipQuad(v, u, t)) flipped = true;
    if (!flipped) return CollapseRefusal::kOrientation;
    return collapseOnce(v, u, rule, depth + 1);
  }

  // 1. Link condition on the closed mesh. Vertices first.
  if (++stamp_ == 0) {
    std::fill(mark_v_.begin(), mark_v_.end(), 0);
    std::fill(mark_uv_.begin(), mark_uv_.end(), 0);
    stamp_ = 1;
  }
  for (uint32_t t : sv)
    for (int k = 0; k < 4; ++k) mark_v_[tet(t)[k]] = stamp_;
  for (uint32_t t : s_uv_)
    for (int k = 0; k < 4; ++k) mark_uv_[tet(t)[k]] = stamp_;
  const std::vector<uint32_t>& su = star(u);
  for (uint32_t t : su) {
    const uint32_t* q = tet(t);
    if (hasVertex(q, v)) continue;
    for (int k = 0; k < 4; ++k)
      if (q[k] != u && mark_v_[q[k]] == stamp_ && mark_uv_[q[k]] != stamp_)
        return CollapseRefusal::kLink;
  }
  const bool vb = boundary_[v] != 0, ub = boundary_[u] != 0;
  if (vb)
    boundaryFaces(v, faces_v_);
  else
    faces_v_.clear();
  const bool both = vb && ub;
  if (both) {
    bool uv_boundary = false;
    for (const Tri& f : faces_v_) uv_boundary = uv_boundary || triHas(f, u);
    if (!uv_boundary) return CollapseRefusal::kLink;  // the virtual vertex is a common neighbour
  }
  auto common = [&](uint32_t x) { return mark_uv_[x] == stamp_ && x != u && x != v; };
  // Edges: xy in Lk(u) and Lk(v) must be in Lk(uv).
  edges_v_.clear();
  for (uint32_t t : s_v_) {
    uint32_t o[3];
    int no = 0;
    for (int k = 0; k < 4; ++k)
      if (tet(t)[k] != v) o[no++] = tet(t)[k];
    for (int i = 0; i < 3; ++i)
      if (common(o[i]) && common(o[(i + 1) % 3])) edges_v_.push_back(pairKey(o[i], o[(i + 1) % 3]));
  }
  if (!edges_v_.empty()) {
    std::sort(edges_v_.begin(), edges_v_.end());
    edges_v_.erase(std::unique(edges_v_.begin(), edges_v_.end()), edges_v_.end());
    edges_uv_.clear();
    for (uint32_t t : s_uv_) {
      uint32_t o[2];
      int no = 0;
      for (int k = 0; k < 4; ++k)
        if (tet(t)[k] != v && tet(t)[k] != u) o[no++] = tet(t)[k];
      edges_uv_.push_back(pairKey(o[0], o[1]));
    }
    std::sort(edges_uv_.begin(), edges_uv_.end());
    for (uint32_t t : su) {
      const uint32_t* q = tet(t);
      if (hasVertex(q, v)) continue;
      uint32_t o[3];
      int no = 0;
      for (int k = 0; k < 4; ++k)
        if (q[k] != u) o[no++] = q[k];
      for (int i = 0; i < 3; ++i) {
        if (!common(o[i]) || !common(o[(i + 1) % 3])) continue;
        const uint64_t key = pairKey(o[i], o[(i + 1) % 3]);
        if (std::binary_search(edges_v_.begin(), edges_v_.end(), key) &&
            !std::binary_search(edges_uv_.begin(), edges_uv_.end(), key))
          return CollapseRefusal::kLink;
      }
      // Triangles: the face opposite u must not also be a face opposite v (duplicate tet).
      if (common(o[0]) && common(o[1]) && common(o[2]))
        for (uint32_t t2 : s_v_) {
          const uint32_t* r = tet(t2);
          if (hasVertex(r, o[0]) && hasVertex(r, o[1]) && hasVertex(r, o[2]))
            return CollapseRefusal::kLink;
        }
    }
  }
  if (both) {
    boundaryFaces(u, faces_u_);
    bedges_u_.clear();
    for (const Tri& f : faces_u_)
      for (uint32_t x : f)
        if (x != u) bedges_u_.push_back(x);
    std::sort(bedges_u_.begin(), bedges_u_.end());
    bedges_u_.erase(std::unique(bedges_u_.begin(), bedges_u_.end()), bedges_u_.end());
    for (const Tri& f : faces_v_) {
      const bool has_u = triHas(f, u);
      for (uint32_t x : f) {
        if (x == v || x == u || !common(x)) continue;
        // Virtual edges: ux and vx both boundary edges need the boundary face uvx.
        if (std::binary_search(bedges_u_.begin(), bedges_u_.end(), x)) {
          bool found = false;
          for (const Tri& g : faces_v_) found = found || (triHas(g, u) && triHas(g, x));
          if (!found) return CollapseRefusal::kLink;
        }
      }
      if (has_u) continue;
      // Virtual triangles: boundary faces vxy and uxy both present.
      uint32_t o[2];
      int no = 0;
      for (uint32_t x : f)
        if (x != v) o[no++] = x;
      if (!common(o[0]) || !common(o[1])) continue;
      for (const Tri& g : faces_u_)
        if (triHas(g, o[0]) && triHas(g, o[1])) return CollapseRefusal::kLink;
    }
  }

  // 3 and 4: the boundary.
  new_faces_.clear();
  vanish_ids_.clear();
  if (vb) {
    const uint32_t pv = plane_[v];
    const int expected = pv == bottom_plane_ ? -1 : 1;
    for (const Tri& f : faces_v_) {
      if (triHas(f, u)) {
        if (rule == PlaneFaceRule::kKeepKeptPlaneFaces && onKeptPlane(f)) return CollapseRefusal::kPlaneFace;
        continue;
      }
      Tri g = f;
      for (uint32_t& x : g)
        if (x == v) x = u;
      if (rule == PlaneFaceRule::kKeepKeptPlaneFaces) {
        if (onKeptPlane(f) || onKeptPlane(g)) return CollapseRefusal::kPlaneFace;
      } else if (onKeptPlane(g) || onKeptPlane(f)) {
        if (!(plane_[g[0]] == pv && plane_[g[1]] == pv && plane_[g[2]] == pv) ||
            !(plane_[f[0]] == pv && plane_[f[1]] == pv && plane_[f[2]] == pv))
          return CollapseRefusal::kPlaneFace;
        const double a[2] = {pos(g[0])[0], pos(g[0])[1]}, b[2] = {pos(g[1])[0], pos(g[1])[1]},
                     c[2] = {pos(g[2])[0], pos(g[2])[1]};
        if (orient2d(a, b, c) != expected) return CollapseRefusal::kPlaneFace;
      }
      new_faces_.push_back(g);
    }
    // Removing intermediate vertices must not leave a ridge on a kept plane: a boundary edge
    // u-x on the plane whose boundary faces are all lateral (the slab would touch the plane
    // along that edge, and the level would not be manifold where the next slab covers it).
    if (rule == PlaneFaceRule::kKeepKeptPlaneFaces &&
        (plane_[u] == bottom_plane_ || plane_[u] == top_plane_)) {
      boundaryFaces(u, ridge_faces_);  // u's faces after: those without v, and the renamed ones
      ridge_faces_.erase(std::remove_if(ridge_faces_.begin(), ridge_faces_.end(),
                                        [&](const Tri& h) { return triHas(h, v); }),
                         ridge_faces_.end());
      for (const Tri& g : new_faces_)
        if (triHas(g, u)) ridge_faces_.push_back(g);
      if (leavesRidgeAt(u, new_faces_, ridge_faces_)) return CollapseRefusal::kPlaneFace;
    }
    for (const Tri& f : faces_v_) {
      const uint32_t id = gridFind(f);
      if (id != UINT32_MAX) vanish_ids_.push_back(id);
    }
    // A vertex inside a flat cap collapsed in its plane: every new face lies on the plane and
    // is positively oriented (checked above), so they tile the same polygon as the old ones
    // (the link of v: with one orientation the fan covers each point of it once) and meet the
    // rest of the boundary where the old faces did. Only the new faces among themselves need
    // checking; the search of the whole boundary is skipped (it dominated the in-plane
    // coarsening of large caps, each face tested against every cap face of its cells).
    bool flat_cap = rule == PlaneFaceRule::kInPlane && plane_[u] == pv;
    for (const Tri& f : faces_v_)
      flat_cap = flat_cap && plane_[f[0]] == pv && plane_[f[1]] == pv && plane_[f[2]] == pv;
    for (size_t i = 0; i < new_faces_.size(); ++i) {
      if (!flat_cap && boundaryIntersects(new_faces_[i], vanish_ids_))
        return CollapseRefusal::kIntersection;
      for (size_t j = 0; j < i; ++j)
        if (trianglesIntersect(pos_.data(), new_faces_[i], new_faces_[j]))
          return CollapseRefusal::kIntersection;
    }
  }

  // Look-ahead: no intermediate neighbour may end up hanging from one kept plane.
  if (refuse_dead_ends_) {
    dead_check_.clear();
    for (uint32_t t : star(v))
      for (int k = 0; k < 4; ++k) {
        const uint32_t w = tet(t)[k];
        if (w != v && w != u && plane_[w] > bottom_plane_ && plane_[w] < top_plane_)
          dead_check_.push_back(w);
      }
    std::sort(dead_check_.begin(), dead_check_.end());
    dead_check_.erase(std::unique(dead_check_.begin(), dead_check_.end()), dead_check_.end());
    for (uint32_t w : dead_check_) {
      bool bottom = false, top = false, mid = false;
      for (uint32_t t : star(w)) {
        const uint32_t* q = tet(t);
        if (hasVertex(q, u) && hasVertex(q, v)) continue;  // dies
        for (int k = 0; k < 4; ++k) {
          const uint32_t x = q[k] == v ? u : q[k];
          if (x == w) continue;
          const uint32_t p = plane_[x];
          if (p == bottom_plane_)
            bottom = true;
          else if (p == top_plane_)
            top = true;
          else
            mid = true;
        }
        if (mid) break;
      }
      if (!mid && bottom != top) return CollapseRefusal::kDeadEnd;
    }
  }

  if (dry_run_) return CollapseRefusal::kNone;
  // Commit.
  for (uint32_t t : s_uv_) {
    touchTet(t);
    tet_alive_[t] = 0;
    --alive_tets_;
  }
  std::vector<uint32_t>& ulist = vertex_tets_[u];
  for (uint32_t t : s_v_) {
    touchTet(t);  // v and the tet's other vertices; u below
    for (int k = 0; k < 4; ++k)
      if (tets_[4 * size_t(t) + k] == v) tets_[4 * size_t(t) + k] = u;
    changed_at_[u] = change_stamp_;
    ulist.push_back(t);
  }
  vertex_tets_[v].clear();
  if (vb) {
    for (uint32_t id : vanish_ids_) gridRemove(id);
    for (const Tri& g : new_faces_) gridAdd(g);
    boundary_[u] = 1;
    if (quadrics_) quadric_[u].add(quadric_[v]);
  }
  boundary_[v] = 0;
  if (std::vector<uint32_t>* sharp_v = sharpOf(v); sharp_v != nullptr && !sharp_v->empty()) {
    // (The map's other entries may be made below; its nodes, and so sharp_v, stay put.)
    for (uint32_t x : *sharp_v) {
      std::vector<uint32_t>& sx = sharp_[x];
      sx.erase(std::remove(sx.begin(), sx.end(), v), sx.end());
      if (x == u) continue;
      if (std::find(sx.begin(), sx.end(), u) == sx.end()) sx.push_back(u);
      std::vector<uint32_t>& su_sharp = sharp_[u];
      if (std::find(su_sharp.begin(), su_sharp.end(), x) == su_sharp.end()) su_sharp.push_back(x);
    }
    sharp_v->clear();
  }
  return CollapseRefusal::kNone;
}

// ---- carving --------------------------------------------------------------------------------

bool TetCollapser::boundaryIsOneDisk(uint32_t w, const std::vector<Tri>& faces) {
  // Each face (w, a, b) gives the link edge a -> b; one disk <=> these edges form one cycle.
  if (faces.empty()) return false;
  cycle_.clear();
  for (const Tri& f : faces) {
    int k = 0;
    while (k < 3 && f[k] != w) ++k;
    if (k == 3) return false;
    cycle_.push_back({f[(k + 1) % 3], f[(k + 2) % 3]});
  }
  std::sort(cycle_.begin(), cycle_.end());
  for (size_t i = 1; i < cycle_.size(); ++i)
    if (cycle_[i].first == cycle_[i - 1].first) return false;  // a starts two link edges
  auto next = [&](uint32_t a) {
    auto it = std::lower_bound(cycle_.begin(), cycle_.end(), std::make_pair(a, uint32_t(0)));
    return it != cycle_.end() && it->first == a ? it->second : UINT32_MAX;
  };
  const uint32_t start = cycle_.front().first;
  uint32_t a = start;
  for (size_t steps = 0; steps < cycle_.size(); ++steps) {
    a = next(a);
    if (a == UINT32_MAX) return false;
    if (a == start) return steps + 1 == cycle_.size();
  }
  return false;
}

bool TetCollapser::keepsPlaneFace(const std::vector<uint32_t>& from, uint32_t plane,
                                  const std::vector<Tri>& removed) {
  // Breadth-first over the vertices joined by alive tets outside carve_star_ (the part is
  // vertex-manifold, so this is its tet component) until a vertex with a boundary face on
  // `plane` that is not in `removed` turns up.
  std::vector<uint32_t> queue;
  std::vector<uint8_t>& seen = carve_seen_;
  seen.assign(vertexCount(), 0);
  for (uint32_t x : from)
    if (!seen[x]) {
      seen[x] = 1;
      queue.push_back(x);
    }
  std::vector<Tri> faces;
  // Bounded: a part whose remaining plane faces are farther than this is refused (safe).
  constexpr size_t kMaxVisited = 4096;
  for (size_t i = 0; i < queue.size() && i < kMaxVisited; ++i) {
    const uint32_t x = queue[i];
    if (plane_[x] == plane && boundary_[x]) {
      boundaryFaces(x, faces);
      for (const Tri& f : faces) {
        if (plane_[f[0]] != plane || plane_[f[1]] != plane || plane_[f[2]] != plane) continue;
        const Tri key = sortedTri(f);
        bool gone = false;
        for (const Tri& r : removed) gone = gone || sortedTri(r) == key;
        if (!gone) return true;
      }
    }
    for (uint32_t t : star(x)) {
      if (std::binary_search(carve_star_.begin(), carve_star_.end(), t)) continue;
      for (int k = 0; k < 4; ++k) {
        const uint32_t y = tet(t)[k];
        if (!seen[y]) {
          seen[y] = 1;
          queue.push_back(y);
        }
      }
    }
  }
  return false;
}

CarveRefusal TetCollapser::carve(uint32_t v, bool allow_plane_faces, CarveResult* result,
                                 bool commit) {
  if (!boundary_[v] || star(v).empty()) return CarveRefusal::kInterior;
  const std::vector<uint32_t> tets = star(v);
  return carveTets(tets, allow_plane_faces, result, commit);
}

namespace {

/// True when `faces` is one disk: connected through shared edges, Euler characteristic 1.
bool isOneDisk(const std::vector<Tri>& faces) {
  if (faces.empty()) return false;
  std::vector<std::pair<uint64_t, uint32_t>> by_edge;
  std::vector<uint32_t> verts;
  by_edge.reserve(3 * faces.size());
  for (uint32_t i = 0; i < faces.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      by_edge.push_back({pairKey(faces[i][k], faces[i][(k + 1) % 3]), i});
      verts.push_back(faces[i][k]);
    }
  std::sort(verts.begin(), verts.end());
  const long nv = long(std::unique(verts.begin(), verts.end()) - verts.begin());
  std::sort(by_edge.begin(), by_edge.end());
  long ne = 0;
  std::vector<uint32_t> parent(faces.size());
  for (uint32_t i = 0; i < parent.size(); ++i) parent[i] = i;
  auto root = [&](uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  size_t comps = faces.size();
  for (size_t i = 0; i < by_edge.size(); ++i) {
    if (i == 0 || by_edge[i].first != by_edge[i - 1].first) {
      ++ne;
      continue;
    }
    const uint32_t a = root(by_edge[i].second), b = root(by_edge[i - 1].second);
    if (a != b) {
      parent[std::max(a, b)] = std::min(a, b);
      --comps;
    }
  }
  return comps == 1 && nv - ne + long(faces.size()) == 1;
}

}  // namespace

namespace {
/// Fans of triangles around w: the triangles (all containing w) grouped by shared edges at w.
size_t fansAround(uint32_t w, const std::vector<std::array<uint32_t, 3>>& faces) {
  const size_t n = faces.size();
  std::vector<size_t> parent(n);
  for (size_t i = 0; i < n; ++i) parent[i] = i;
  auto find = [&](size_t i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  for (size_t i = 0; i < n; ++i)
    for (size_t j = i + 1; j < n; ++j)
      for (uint32_t a : faces[i])
        if (a != w && (faces[j][0] == a || faces[j][1] == a || faces[j][2] == a))
          parent[find(i)] = find(j);
  size_t fans = 0;
  for (size_t i = 0; i < n; ++i) fans += find(i) == i ? 1 : 0;
  return fans;
}
}  // namespace

CarveRefusal TetCollapser::carveTets(const std::vector<uint32_t>& tets, bool allow_plane_faces,
                                     CarveResult* result, bool commit) {
  if (tets.empty()) return CarveRefusal::kDisconnects;
  carve_star_ = tets;
  std::sort(carve_star_.begin(), carve_star_.end());
  carve_star_.erase(std::unique(carve_star_.begin(), carve_star_.end()), carve_star_.end());
  auto inSet = [&](uint32_t t) {
    return std::binary_search(carve_star_.begin(), carve_star_.end(), t);
  };
  // Each face of the set: a boundary face (it vanishes), shared inside the set, or shared with
  // a tet outside (it becomes a boundary face, reversed).
  vanish_ids_.clear();
  carve_removed_.clear();
  carve_new_.clear();
  carve_verts_.clear();
  double bottom_area = 0, top_area = 0;
  bool lost_bottom = false, lost_top = false;
  for (uint32_t t : carve_star_) {
    if (!tet_alive_[t]) return CarveRefusal::kDisconnects;
    const uint32_t* q = tet(t);
    for (int k = 0; k < 4; ++k) carve_verts_.push_back(q[k]);
    for (int f = 0; f < 4; ++f) {
      const Tri face{q[kFace[f][0]], q[kFace[f][1]], q[kFace[f][2]]};
      const uint32_t id = gridFind(face);
      if (id != UINT32_MAX) {
        if (onKeptPlane(face)) {
          if (!allow_plane_faces) return CarveRefusal::kPlaneFace;
          const double *a = pos(face[0]), *b = pos(face[1]), *c = pos(face[2]);
          const double area =
              0.5 * std::abs((b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]));
          if (plane_[face[0]] == bottom_plane_) {
            bottom_area += area;
            lost_bottom = true;
          } else {
            top_area += area;
            lost_top = true;
          }
        }
        vanish_ids_.push_back(id);
        carve_removed_.push_back(face);
        continue;
      }
      uint32_t other = kNoTet;
      for (uint32_t s : star(face[0]))
        if (s != t && hasVertex(tet(s), face[1]) && hasVertex(tet(s), face[2])) {
          other = s;
          break;
        }
      if (other == kNoTet) return CarveRefusal::kManifold;  // inconsistent: not in the grid
      if (!inSet(other)) carve_new_.push_back({face[0], face[2], face[1]});
    }
  }
  // The set meets the boundary in one disk and the rest of the part in one disk: removing it
  // is a homeomorphism (no part appears or vanishes, no tunnel opens or closes).
  if (carve_removed_.empty()) return CarveRefusal::kInterior;
  if (!isOneDisk(carve_new_) || !isOneDisk(carve_removed_)) return CarveRefusal::kDisconnects;
  std::sort(carve_verts_.begin(), carve_verts_.end());
  carve_verts_.erase(std::unique(carve_verts_.begin(), carve_verts_.end()), carve_verts_.end());
  // Every vertex of the set: left without tets, or with a boundary that is one disk.
  std::vector<uint32_t> vanished, kept;
  auto removed = [&](const Tri& f) {  // a boundary face the carve takes away
    const Tri key = sortedTri(f);
    for (const Tri& r : carve_removed_)
      if (sortedTri(r) == key) return true;
    return false;
  };
  for (uint32_t w : carve_verts_) {
    size_t remaining = 0;
    for (uint32_t t : star(w)) remaining += inSet(t) ? 0 : 1;
    if (remaining == 0) {
      if ((plane_[w] == bottom_plane_ || plane_[w] == top_plane_) && !allow_plane_faces)
        return CarveRefusal::kPlaneFace;
      vanished.push_back(w);
      continue;
    }
    kept.push_back(w);
    vertex_faces_.clear();
    if (boundary_[w]) {
      boundaryFaces(w, faces_u_);
      for (const Tri& f : faces_u_)
        if (!removed(f)) vertex_faces_.push_back(f);
    }
    for (const Tri& f : carve_new_)
      if (triHas(f, w)) vertex_faces_.push_back(f);
    if (!boundaryIsOneDisk(w, vertex_faces_)) return CarveRefusal::kManifold;
    // No ridge on a kept plane: an edge w-x there whose boundary faces are all lateral.
    if (leavesRidgeAt(w, carve_new_, vertex_faces_)) return CarveRefusal::kManifold;
    // The slab's region on a kept plane must not become pinched at w (its faces around w
    // falling into more fans than before): alone the slab stays manifold, but the slab on the
    // other side of the plane would then meet this one in a pinched boundary.
    if (boundary_[w] && (plane_[w] == bottom_plane_ || plane_[w] == top_plane_)) {
      std::vector<Tri> before, after;
      for (const Tri& f : faces_u_) {
        if (!onKeptPlane(f) || plane_[f[0]] != plane_[w]) continue;
        before.push_back(f);
        if (!removed(f)) after.push_back(f);
      }
      if (after.size() < before.size() && fansAround(w, after) > fansAround(w, before))
        return CarveRefusal::kManifold;
    }
  }
  // No new face may meet another boundary face outside their shared vertices and edges.
  for (const Tri& f : carve_new_)
    if (boundaryIntersects(f, vanish_ids_)) return CarveRefusal::kIntersection;
  // The part keeps a face on each kept plane it loses faces on.
  if (lost_bottom && !keepsPlaneFace(kept, uint32_t(bottom_plane_), carve_removed_))
    return CarveRefusal::kPlaneRegion;
  if (lost_top && !keepsPlaneFace(kept, uint32_t(top_plane_), carve_removed_))
    return CarveRefusal::kPlaneRegion;
  if (!commit) return CarveRefusal::kNone;
  for (uint32_t t : carve_star_) killTet(t);
  for (uint32_t id : vanish_ids_) gridRemove(id);
  for (const Tri& f : carve_new_) {
    gridAdd(f);
    const double *a = pos(f[0]), *b = pos(f[1]), *c = pos(f[2]);
    const double e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const double e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                   e1[0] * e2[1] - e1[1] * e2[0]};
    const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (uint32_t x : f) boundary_[x] = 1;
    if (len <= 0) continue;
    for (double& x : n) x /= len;
    const double d = -(n[0] * a[0] + n[1] * a[1] + n[2] * a[2]);
    if (quadrics_)
      for (uint32_t x : f) quadric_[x].addPlane(n, d, 0.5 * len);
  }
  for (uint32_t w : vanished) {
    vertex_tets_[w].clear();
    boundary_[w] = 0;
    if (std::vector<uint32_t>* sharp_w = sharpOf(w)) {
      for (uint32_t x : *sharp_w) {
        std::vector<uint32_t>& sx = sharp_[x];
        sx.erase(std::remove(sx.begin(), sx.end(), w), sx.end());
      }
      sharp_w->clear();
    }
  }
  if (result) {
    result->tets = carve_star_.size();
    result->bottom_area = bottom_area;
    result->top_area = top_area;
    result->vanished = std::move(vanished);
  }
  return CarveRefusal::kNone;
}

// ---- filling --------------------------------------------------------------------------------

uint32_t TetCollapser::tryFillTet(const Tri& face, uint32_t w) {
  // The tet (f0, f1, f2, w) is positive when w lies strictly outside the face.
  const uint32_t q[4] = {face[0], face[1], face[2], w};
  if (orient3d(pos(q[0]), pos(q[1]), pos(q[2]), pos(q[3])) <= 0) return kNoTet;
  if (plane_[q[0]] == plane_[q[1]] && plane_[q[0]] == plane_[q[2]] && plane_[q[0]] == plane_[q[3]])
    return kNoTet;
  vanish_ids_.clear();
  carve_removed_.clear();
  carve_new_.clear();
  const uint32_t base = gridFind(face);
  if (base == UINT32_MAX) return kNoTet;
  vanish_ids_.push_back(base);
  carve_removed_.push_back(face);
  for (int f = 0; f < 3; ++f) {  // the faces opposite f0, f1, f2 (outward from the new tet)
    const Tri g{q[kFace[f][0]], q[kFace[f][1]], q[kFace[f][2]]};
    if (onKeptPlane(g)) return kNoTet;  // the region on a kept plane would change
    const uint32_t id = gridFind(g);
    if (id != UINT32_MAX) {
      // Glued to a boundary face, which must face the new tet (opposite orientation).
      const Tri& h = faces_[id];
      bool opposite = false;
      for (int r = 0; r < 3; ++r)
        opposite = opposite || (h[r] == g[0] && h[(r + 1) % 3] == g[2] && h[(r + 2) % 3] == g[1]);
      if (!opposite) return kNoTet;
      vanish_ids_.push_back(id);
      carve_removed_.push_back(h);
      continue;
    }
    for (uint32_t t : star(g[0]))  // an inner face: it would be shared by three tets
      if (hasVertex(tet(t), g[1]) && hasVertex(tet(t), g[2])) return kNoTet;
    carve_new_.push_back(g);
  }
  if (carve_new_.empty()) return kNoTet;  // closing a cavity changes the boundary's topology
  // The boundary at each vertex of the tet stays one disk (or the vertex becomes interior).
  for (uint32_t x : q) {
    if (!boundary_[x]) return kNoTet;
    boundaryFaces(x, faces_u_);
    vertex_faces_.clear();
    for (const Tri& f : faces_u_) {
      const Tri key = sortedTri(f);
      bool gone = false;
      for (const Tri& r : carve_removed_) gone = gone || sortedTri(r) == key;
      if (!gone) vertex_faces_.push_back(f);
    }
    for (const Tri& f : carve_new_)
      if (triHas(f, x)) vertex_faces_.push_back(f);
    if (!vertex_faces_.empty() && !boundaryIsOneDisk(x, vertex_faces_)) return kNoTet;
  }
  // The new faces intersect no other boundary face, and no boundary vertex lies in the tet
  // (which, with the first test, keeps the new tet off every existing one).
  for (const Tri& f : carve_new_)
    if (boundaryIntersects(f, vanish_ids_)) return kNoTet;
  {
    const double *p0 = pos(q[0]), *p1 = pos(q[1]), *p2 = pos(q[2]), *p3 = pos(q[3]);
    const Tri box{q[0], q[1], q[3]};
    int lo[3], hi[3];
    cellRange(box, lo, hi);
    int lo2[3], hi2[3];
    cellRange(Tri{q[1], q[2], q[3]}, lo2, hi2);
    for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], lo2[k]), hi[k] = std::max(hi[k], hi2[k]);
    for (int z = lo[2]; z <= hi[2]; ++z)
      for (int y = lo[1]; y <= hi[1]; ++y)
        for (int x = lo[0]; x <= hi[0]; ++x)
          for (uint32_t id : cells_[(size_t(z) * grid_dims_[1] + y) * grid_dims_[0] + x]) {
            if (!face_alive_[id]) continue;
            for (uint32_t a : faces_[id]) {
              if (a == q[0] || a == q[1] || a == q[2] || a == q[3]) continue;
              const double* pa = pos(a);
              if (orient3d(p1, p2, p3, pa) <= 0 && orient3d(p0, p3, p2, pa) <= 0 &&
                  orient3d(p0, p1, p3, pa) <= 0 && orient3d(p0, p2, p1, pa) <= 0)
                return kNoTet;
            }
          }
  }
  // Commit.
  const uint32_t added = addTet(q[0], q[1], q[2], q[3]);
  for (uint32_t id : vanish_ids_) gridRemove(id);
  for (const Tri& f : carve_new_) gridAdd(f);
  for (uint32_t x : q) {
    bool any = false;
    for (const Tri& f : carve_new_) any = any || triHas(f, x);
    if (!any) {
      boundaryFaces(x, faces_u_);
      any = !faces_u_.empty();
    }
    boundary_[x] = any ? 1 : 0;
  }
  return added;
}

uint32_t TetCollapser::fill(uint32_t v) {
  if (!boundary_[v]) return kNoTet;
  boundaryFaces(v, vertex_faces_);
  const std::vector<Tri> faces = vertex_faces_;
  // Candidates: the boundary vertices two surface steps from v, nearest to v first.
  std::vector<uint32_t> ring1, ring2;
  for (const Tri& f : faces)
    for (uint32_t x : f)
      if (x != v) ring1.push_back(x);
  std::sort(ring1.begin(), ring1.end());
  ring1.erase(std::unique(ring1.begin(), ring1.end()), ring1.end());
  for (uint32_t x : ring1) {
    boundaryFaces(x, faces_u_);
    for (const Tri& f : faces_u_)
      for (uint32_t y : f)
        if (y != v && !std::binary_search(ring1.begin(), ring1.end(), y)) ring2.push_back(y);
  }
  std::sort(ring2.begin(), ring2.end());
  ring2.erase(std::unique(ring2.begin(), ring2.end()), ring2.end());
  std::vector<uint32_t> cand = ring1;
  cand.insert(cand.end(), ring2.begin(), ring2.end());
  std::vector<std::pair<double, uint32_t>> order;
  const double* pv = pos(v);
  for (uint32_t w : cand) {
    const double* pw = pos(w);
    const double d = (pw[0] - pv[0]) * (pw[0] - pv[0]) + (pw[1] - pv[1]) * (pw[1] - pv[1]) +
                     (pw[2] - pv[2]) * (pw[2] - pv[2]);
    order.push_back({d, w});
  }
  std::sort(order.begin(), order.end());
  for (const auto& [d, w] : order) {
    (void)d;
    for (const Tri& f : faces) {
      if (triHas(f, w)) continue;
      const uint32_t t = tryFillTet(f, w);
      if (t != kNoTet) return t;
    }
  }
  return kNoTet;
}

void TetCollapser::writeBack(SlabMesh& slab) {
  const size_t n = vertexCount();
  std::vector<uint32_t> remap(n, UINT32_MAX);
  SlabMesh out = emptyLike(slab);
  for (size_t v = 0; v < n; ++v) {
    if (star(uint32_t(v)).empty()) continue;
    remap[v] = out.addVertex(slab.position(v), slab.vertex_plane[v], slab.input_vertex[v],
                             slab.vertex_flags[v]);
  }
  out.tets.reserve(4 * alive_tets_);
  for (size_t t = 0; t < tets_.size() / 4; ++t) {
    if (!tet_alive_[t]) continue;
    for (int k = 0; k < 4; ++k) out.tets.push_back(remap[tets_[4 * t + k]]);
  }
  slab = std::move(out);
}

}  // namespace tetlod::lod::detail
