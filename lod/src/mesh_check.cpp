// The tet mesh checker (checkTetMesh), boundary extraction (extractBoundary), plane clustering
// (clusterPlanes) and the report text.
//
// Method:
// - Validity per tet: index range, repeated indices, finite coordinates, and orientation with the
//   exact orient3d predicate (inverted < 0, degenerate == 0).
// - Face matching without hash maps: faces are bucketed by their smallest vertex with a counting
//   sort (one uint32 face id = 4 * tet + local face per face), then each small bucket is sorted by
//   the remaining two vertices packed in one uint64. Runs of length 1 are boundary faces, 2 are
//   interior faces, 3 or more are over-shared. Tets are joined through shared faces with a
//   union-find to count components.
// - Boundary surface: half-edges sorted by packed undirected edge keys give, per edge, its use
//   count and direction balance (closed / edge-manifold / oriented). A boundary vertex is
//   manifold when its link (the edges opposite it in its boundary triangles) is one cycle.
//   Shells are unions of boundary faces through edges; genus per shell from the Euler
//   characteristic V - E + F = 2 - 2g.
// - Self-intersections: boundary faces in a sparse uniform grid (sorted (cell, face) entries,
//   cell ~ mean face extent); each pair of faces whose boxes meet is tested once with exact
//   orient3d / orient2d segment-triangle tests; faces sharing a vertex or an edge are tested for
//   a common point beyond it.
// - Layers (paper section 2): z values clustered with a chain tolerance; each tet must have its
//   vertices on two adjacent planes; T0 = 3 upper + 1 lower, T1 = 1 upper + 3 lower, T2 = 2 + 2.
#include "tetlod/lod/mesh_check.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <memory>
#include <numeric>
#include <optional>
#include <sstream>
#include <thread>

#include "mesh_quality.h"
#include "tetlod/lod/predicates.h"

namespace tetlod::lod {

namespace {

/// Outward faces of a positively oriented tet: face f is opposite local vertex f.
constexpr int kFaceLocal[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
constexpr size_t kMaxTets = size_t(1) << 30;  // face ids 4 * tet + f fit in uint32

/// Union-find over dense indices with path halving; roots are the smallest index of a set.
class DisjointSets {
 public:
  explicit DisjointSets(size_t n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), 0u); }
  uint32_t find(uint32_t x) {
    while (parent_[x] != x) {
      parent_[x] = parent_[parent_[x]];
      x = parent_[x];
    }
    return x;
  }
  void unite(uint32_t a, uint32_t b) {
    a = find(a);
    b = find(b);
    if (a == b) return;
    if (a < b) std::swap(a, b);
    parent_[a] = b;
  }

 private:
  std::vector<uint32_t> parent_;
};

/// The three vertices of local face f of tet t, outward order.
inline std::array<uint32_t, 3> faceVertices(const uint32_t* tets, uint32_t face_id) {
  const uint32_t* tv = tets + 4 * size_t(face_id >> 2);
  const int* local = kFaceLocal[face_id & 3];
  return {tv[local[0]], tv[local[1]], tv[local[2]]};
}

struct FaceMatchResult {
  std::vector<uint32_t> boundary_ids;  ///< face ids used by exactly one tet, increasing
  size_t overshared_faces = 0;
  std::vector<uint64_t> overshared_tets;  ///< first tets using over-shared faces
  size_t components = 0;
};

/// Matches faces of the tets with usable[t] (all tets when usable is null). Every index of a
/// usable tet must be < vertex_count.
FaceMatchResult matchFaces(const uint32_t* tets, size_t tet_count, const uint8_t* usable,
                           size_t vertex_count, bool want_components, size_t max_listed) {
  FaceMatchResult result;
  auto isUsable = [&](size_t t) { return usable == nullptr || usable[t] != 0; };

  // Face ids bucketed by smallest vertex (a counting sort; face counts fit in uint32 since
  // tets < 2^30). The vertices go in chunks of consecutive ranges holding at most
  // chunk_faces faces each (or one vertex's), and each chunk takes one pass over the tets, so
  // the ids in memory are a chunk's (an eighth of the faces, at least 2^20), not the mesh's
  // 16 bytes per tet. The buckets are read in increasing vertex order either way, so the result
  // does not depend on the chunks.
  //
  // The smallest vertex of each face of tet t (face f leaves out local vertex f).
  auto faceMins = [&](size_t t, uint32_t m[4]) {
    const uint32_t* tv = tets + 4 * t;
    const uint32_t m01 = std::min(tv[0], tv[1]), m23 = std::min(tv[2], tv[3]);
    m[0] = std::min(tv[1], m23);
    m[1] = std::min(tv[0], m23);
    m[2] = std::min(m01, tv[3]);
    m[3] = std::min(m01, tv[2]);
  };
  std::vector<uint32_t> counts(vertex_count, 0);
  size_t total_faces = 0;
  for (size_t t = 0; t < tet_count; ++t) {
    if (!isUsable(t)) continue;
    uint32_t m[4];
    faceMins(t, m);
    for (uint32_t f = 0; f < 4; ++f) ++counts[m[f]];
    total_faces += 4;
  }
  const size_t chunk_faces = std::max(size_t(1) << 20, (total_faces + 7) / 8);

  std::optional<DisjointSets> sets;
  if (want_components) sets.emplace(tet_count);
  std::vector<std::pair<uint64_t, uint32_t>> bucket;
  // Per chunk: bucket v is [offsets[v - first], offsets[v - first + 1]).
  std::vector<uint32_t> offsets;
  std::vector<uint32_t> cursor;
  std::unique_ptr<uint32_t[]> ids;
  size_t ids_capacity = 0;
  for (size_t first = 0; first < vertex_count;) {
    size_t last = first, faces = 0;  // the chunk is vertices [first, last)
    while (last < vertex_count && (last == first || faces + counts[last] <= chunk_faces))
      faces += counts[last++];
    offsets.assign(last - first + 1, 0);
    for (size_t v = first; v < last; ++v) offsets[v - first + 1] = offsets[v - first] + counts[v];
    if (faces > ids_capacity) {
      // Not value-initialised: every slot is written by the fill below.
      ids.reset(new uint32_t[faces]);
      ids_capacity = faces;
    }
    cursor.assign(offsets.begin(), offsets.end() - 1);
    for (size_t t = 0; t < tet_count; ++t) {
      if (!isUsable(t)) continue;
      uint32_t m[4];
      faceMins(t, m);
      for (uint32_t f = 0; f < 4; ++f)
        if (m[f] >= first && m[f] < last) ids[cursor[m[f] - first]++] = uint32_t(4 * t + f);
    }
    for (size_t v = first; v < last; ++v) {
      const size_t begin = offsets[v - first], end = offsets[v - first + 1];
      if (begin == end) continue;
      bucket.clear();
      for (size_t i = begin; i < end; ++i) {
        std::array<uint32_t, 3> f = faceVertices(tets, ids[i]);
        std::sort(f.begin(), f.end());
        bucket.emplace_back((uint64_t(f[1]) << 32) | f[2], ids[i]);
      }
      std::sort(bucket.begin(), bucket.end());
      for (size_t i = 0; i < bucket.size();) {
        size_t j = i + 1;
        while (j < bucket.size() && bucket[j].first == bucket[i].first) ++j;
        const size_t run = j - i;
        if (run == 1) {
          result.boundary_ids.push_back(bucket[i].second);
        } else {
          if (sets)
            for (size_t k = i + 1; k < j; ++k)
              sets->unite(bucket[i].second >> 2, bucket[k].second >> 2);
          if (run > 2) {
            ++result.overshared_faces;
            for (size_t k = i; k < j && result.overshared_tets.size() < max_listed; ++k) {
              const uint64_t tet = bucket[k].second >> 2;
              if (std::find(result.overshared_tets.begin(), result.overshared_tets.end(), tet) ==
                  result.overshared_tets.end())
                result.overshared_tets.push_back(tet);
            }
          }
        }
        i = j;
      }
    }
    first = last;
  }
  std::sort(result.boundary_ids.begin(), result.boundary_ids.end());
  if (sets) {
    for (size_t t = 0; t < tet_count; ++t)
      if (isUsable(t) && sets->find(uint32_t(t)) == t) ++result.components;
  }
  return result;
}

std::vector<BoundaryFace> boundaryFromIds(const uint32_t* tets, const std::vector<uint32_t>& ids) {
  std::vector<BoundaryFace> faces;
  faces.reserve(ids.size());
  for (uint32_t id : ids) {
    BoundaryFace face;
    face.v = faceVertices(tets, id);
    face.tet = id >> 2;
    face.face = uint8_t(id & 3);
    faces.push_back(face);
  }
  return faces;
}

/// Closedness, manifoldness, orientation, shells and genus of the boundary surface.
void analyseBoundary(const std::vector<BoundaryFace>& faces, size_t vertex_count, size_t max_listed,
                     MeshReport& r) {
  r.boundary_faces = faces.size();
  struct HalfEdge {
    uint64_t key;
    uint32_t face;
    uint32_t forward;  // 1 when the face walks from the smaller vertex to the larger
    bool operator<(const HalfEdge& o) const { return key != o.key ? key < o.key : face < o.face; }
  };
  std::vector<HalfEdge> half_edges;
  half_edges.reserve(3 * faces.size());
  for (size_t f = 0; f < faces.size(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = faces[f].v[k], b = faces[f].v[(k + 1) % 3];
      half_edges.push_back({edgeKey(a, b), uint32_t(f), a < b ? 1u : 0u});
    }
  }
  std::sort(half_edges.begin(), half_edges.end());

  DisjointSets shells(faces.size());
  bool closed = !faces.empty(), edge_manifold = true, oriented = true;
  std::vector<uint32_t> edge_first_face;  // one face per edge, for shell assignment
  for (size_t i = 0; i < half_edges.size();) {
    size_t j = i + 1;
    size_t forward = half_edges[i].forward;
    while (j < half_edges.size() && half_edges[j].key == half_edges[i].key) {
      forward += half_edges[j].forward;
      shells.unite(half_edges[i].face, half_edges[j].face);
      ++j;
    }
    const size_t uses = j - i;
    edge_first_face.push_back(half_edges[i].face);
    if (uses % 2 != 0) closed = false;
    if (uses != 2) {
      edge_manifold = false;
      r.non_manifold_edges.add(half_edges[i].key, max_listed);
    }
    if (2 * forward != uses) {
      oriented = false;
      r.misoriented_edges.add(half_edges[i].key, max_listed);
    }
    i = j;
  }
  r.boundary_edges = edge_first_face.size();
  r.closed = closed;
  r.edge_manifold = edge_manifold;
  r.oriented = oriented && !faces.empty();

  // Shell numbering in order of first face.
  std::vector<uint32_t> shell_of(faces.size());
  std::vector<int64_t> shell_v, shell_e, shell_f;
  {
    std::vector<uint32_t> index_of_root(faces.size(), UINT32_MAX);
    for (size_t f = 0; f < faces.size(); ++f) {
      const uint32_t root = shells.find(uint32_t(f));
      if (index_of_root[root] == UINT32_MAX) {
        index_of_root[root] = uint32_t(shell_f.size());
        shell_v.push_back(0);
        shell_e.push_back(0);
        shell_f.push_back(0);
      }
      shell_of[f] = index_of_root[root];
      ++shell_f[shell_of[f]];
    }
  }
  for (uint32_t f : edge_first_face) ++shell_e[shell_of[f]];

  // Vertex -> incident boundary faces (CSR), then the link test per vertex.
  std::vector<uint32_t> vstart(vertex_count + 1, 0);
  for (const BoundaryFace& f : faces)
    for (uint32_t v : f.v) ++vstart[v + 1];
  for (size_t v = 0; v < vertex_count; ++v) vstart[v + 1] += vstart[v];
  std::vector<uint32_t> incident(vstart[vertex_count]);
  {
    std::vector<uint32_t> cursor(vstart.begin(), vstart.end() - 1);
    for (size_t f = 0; f < faces.size(); ++f)
      for (uint32_t v : faces[f].v) incident[cursor[v]++] = uint32_t(f);
  }
  bool vertex_manifold = true;
  std::vector<uint32_t> link_vertices, degree, local_parent, vertex_shells;
  std::vector<std::array<uint32_t, 2>> link_edges;
  for (size_t v = 0; v < vertex_count; ++v) {
    const uint32_t begin = vstart[v], end = vstart[v + 1];
    if (begin == end) continue;
    ++r.boundary_vertices;
    link_edges.clear();
    link_vertices.clear();
    vertex_shells.clear();
    for (uint32_t i = begin; i < end; ++i) {
      const auto& tri = faces[incident[i]].v;
      const int k = tri[0] == v ? 0 : (tri[1] == v ? 1 : 2);
      link_edges.push_back({tri[(k + 1) % 3], tri[(k + 2) % 3]});
      link_vertices.push_back(tri[(k + 1) % 3]);
      link_vertices.push_back(tri[(k + 2) % 3]);
      vertex_shells.push_back(shell_of[incident[i]]);
    }
    std::sort(vertex_shells.begin(), vertex_shells.end());
    vertex_shells.erase(std::unique(vertex_shells.begin(), vertex_shells.end()),
                        vertex_shells.end());
    for (uint32_t s : vertex_shells) ++shell_v[s];

    std::sort(link_vertices.begin(), link_vertices.end());
    link_vertices.erase(std::unique(link_vertices.begin(), link_vertices.end()),
                        link_vertices.end());
    const size_t m = link_vertices.size();
    degree.assign(m, 0);
    local_parent.resize(m);
    std::iota(local_parent.begin(), local_parent.end(), 0u);
    auto findLocal = [&](uint32_t x) {
      while (local_parent[x] != x) x = local_parent[x] = local_parent[local_parent[x]];
      return x;
    };
    size_t pieces = m;
    for (const auto& e : link_edges) {
      const auto a = uint32_t(std::lower_bound(link_vertices.begin(), link_vertices.end(), e[0]) -
                              link_vertices.begin());
      const auto b = uint32_t(std::lower_bound(link_vertices.begin(), link_vertices.end(), e[1]) -
                              link_vertices.begin());
      ++degree[a];
      ++degree[b];
      const uint32_t ra = findLocal(a), rb = findLocal(b);
      if (ra != rb) {
        local_parent[ra] = rb;
        --pieces;
      }
    }
    bool one_cycle = pieces == 1 && link_edges.size() == m;
    for (uint32_t d : degree) one_cycle = one_cycle && d == 2;
    if (!one_cycle) {
      vertex_manifold = false;
      r.non_manifold_vertices.add(v, max_listed);
    }
  }
  r.vertex_manifold = vertex_manifold && !faces.empty();

  r.boundary_components = shell_f.size();
  r.shell_genus.clear();
  r.genus = 0;
  for (size_t s = 0; s < shell_f.size(); ++s) {
    const int64_t chi = shell_v[s] - shell_e[s] + shell_f[s];
    const int64_t g = (2 - chi) / 2;
    r.shell_genus.push_back(g);
    r.genus += g;
  }
}

std::string formatDouble(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

/// Chain-clusters z values of used vertices into planes and classifies every usable tet.
void analyseLayers(const TetMesh& mesh, const std::vector<uint8_t>& referenced,
                   const std::vector<uint8_t>& finite, const std::vector<uint8_t>& usable,
                   bool all_tets_usable, double tolerance, size_t max_listed, LayerReport& out) {
  out = LayerReport{};
  const size_t vertex_count = mesh.vertexCount();
  std::vector<double> zs;
  for (size_t v = 0; v < vertex_count; ++v)
    if (referenced[v] && finite[v]) zs.push_back(mesh.positions[3 * v + 2]);
  PlaneClusters clusters = clusterPlanes(std::move(zs), tolerance);
  out.planes = clusters.planes;
  std::string why_not;
  for (size_t p = 0; p < clusters.lows.size() && why_not.empty(); ++p) {
    if (clusters.highs[p] - clusters.lows[p] > tolerance)
      why_not = "vertex z values from " + formatDouble(clusters.lows[p]) + " to " +
                formatDouble(clusters.highs[p]) + " are chained within the tolerance " +
                formatDouble(tolerance) + " but do not lie on one plane";
  }
  // Plane index per used vertex (other vertices are never looked up: usable tets use them).
  std::vector<uint32_t> plane_of(vertex_count, 0);
  for (size_t v = 0; v < vertex_count; ++v) {
    if (!referenced[v] || !finite[v]) continue;
    const double z = mesh.positions[3 * v + 2];
    plane_of[v] = uint32_t(clusters.clusterOf(z));
  }
  out.tets_per_layer.assign(out.planes.size() > 1 ? out.planes.size() - 1 : 0, 0);
  size_t classified = 0;
  for (size_t t = 0; t < mesh.tetCount(); ++t) {
    if (!usable[t]) continue;
    const uint32_t* tv = &mesh.tets[4 * t];
    size_t plane[4];
    for (int k = 0; k < 4; ++k) plane[k] = plane_of[tv[k]];
    const size_t lo = std::min({plane[0], plane[1], plane[2], plane[3]});
    const size_t hi = std::max({plane[0], plane[1], plane[2], plane[3]});
    if (hi != lo + 1) {
      out.not_spanning_adjacent.add(t, max_listed);
      if (out.not_spanning_adjacent.count == 1 && why_not.empty()) {
        std::string list, zlist;
        for (int k = 0; k < 4; ++k) {
          list += (k ? ", " : "") + std::to_string(plane[k]);
          zlist += (k ? ", " : "") + formatDouble(out.planes[plane[k]]);
        }
        why_not = "tet " + std::to_string(t) + " has its vertices on planes " + list +
                  " (z = " + zlist + ")" +
                  (hi == lo ? ": all on one plane" : ": not two adjacent planes");
      }
      continue;
    }
    ++classified;
    ++out.tets_per_layer[lo];
    int upper = 0;
    for (int k = 0; k < 4; ++k) upper += plane[k] == hi;
    if (upper == 3)
      ++out.t0;
    else if (upper == 1)
      ++out.t1;
    else
      ++out.t2;
  }
  if (why_not.empty() && !all_tets_usable)
    why_not = "some tets have out-of-range or repeated indices or non-finite coordinates";
  if (why_not.empty() && classified == 0) why_not = "the mesh has no tets";
  out.layered = why_not.empty();
  out.why_not = why_not;
}

std::string listFirst(const ProblemList& list, bool edges) {
  std::string s;
  for (size_t i = 0; i < list.first.size(); ++i) {
    if (i) s += ", ";
    if (edges) {
      const auto e = edgeKeyVertices(list.first[i]);
      s += std::to_string(e[0]) + "-" + std::to_string(e[1]);
    } else {
      s += std::to_string(list.first[i]);
    }
  }
  if (list.count > list.first.size()) s += ", ...";
  return s;
}

void addProblem(std::vector<std::string>& out, const ProblemList& list, const char* singular,
                const char* plural, const char* what_listed, bool edges = false) {
  if (list.count == 0) return;
  std::string line = std::to_string(list.count) + " " + (list.count == 1 ? singular : plural);
  if (!list.first.empty())
    line += std::string(" (first") + what_listed + listFirst(list, edges) + ")";
  out.push_back(line);
}

// ---- Boundary self-intersections --------------------------------------------------------------
// Two closed triangles meet exactly when an edge of one meets the other (their intersection is
// convex, and its extreme points lie on the boundary of one of them), so every test reduces to
// exact segment/triangle tests: orient3d for the side of the plane and the side of the edges,
// orient2d in a coordinate projection (exact: coplanar points keep their orientation signs in
// any projection where the triangle stays non-degenerate) when everything is coplanar. Faces
// that share vertices are tested for a common point other than the shared vertex or edge.

using Pt = const double*;

// Exact predicates with an exact shortcut for the axis-aligned configurations of voxel and
// layered meshes (four points on a plane x_k = const, three on a line x_k = const in the
// projection): there the floating-point filter cannot certify the zero and the adaptive
// predicates would fall through to their slow exact stage on almost every neighbour pair.
inline int orient3dAxis(Pt a, Pt b, Pt c, Pt d) {
  for (int k = 0; k < 3; ++k)
    if (a[k] == b[k] && a[k] == c[k] && a[k] == d[k]) return 0;
  return orient3d(a, b, c, d);
}
inline int orient2dAxis(const double a[2], const double b[2], const double c[2]) {
  if ((a[0] == b[0] && a[0] == c[0]) || (a[1] == b[1] && a[1] == c[1])) return 0;
  return orient2d(a, b, c);
}

/// The coordinate axis to drop so that (a, b, c) stays non-degenerate; -1 when collinear.
int projectionAxis(Pt a, Pt b, Pt c) {
  for (int drop = 2; drop >= 0; --drop) {
    const int i = (drop + 1) % 3, j = (drop + 2) % 3;
    const double pa[2] = {a[i], a[j]}, pb[2] = {b[i], b[j]}, pc[2] = {c[i], c[j]};
    if (orient2dAxis(pa, pb, pc) != 0) return drop;
  }
  return -1;
}

inline void project(Pt p, int drop, double out[2]) {
  out[0] = p[(drop + 1) % 3];
  out[1] = p[(drop + 2) % 3];
}

/// p on the closed segment [a, b], given that the three are collinear.
inline bool onCollinearSegment2(const double p[2], const double a[2], const double b[2]) {
  return std::min(a[0], b[0]) <= p[0] && p[0] <= std::max(a[0], b[0]) &&
         std::min(a[1], b[1]) <= p[1] && p[1] <= std::max(a[1], b[1]);
}

/// Closed segments [p, q] and [a, b] in the plane meet.
bool segmentsMeet2(const double p[2], const double q[2], const double a[2], const double b[2]) {
  const int o1 = orient2dAxis(p, q, a), o2 = orient2dAxis(p, q, b);
  const int o3 = orient2dAxis(a, b, p), o4 = orient2dAxis(a, b, q);
  if (o1 * o2 < 0 && o3 * o4 < 0) return true;
  return (o1 == 0 && onCollinearSegment2(a, p, q)) || (o2 == 0 && onCollinearSegment2(b, p, q)) ||
         (o3 == 0 && onCollinearSegment2(p, a, b)) || (o4 == 0 && onCollinearSegment2(q, a, b));
}

/// p in the closed triangle (a, b, c) of orientation sign s != 0.
inline bool inTriangle2(const double p[2], const double a[2], const double b[2],
                        const double c[2], int s) {
  return orient2dAxis(a, b, p) * s >= 0 && orient2dAxis(b, c, p) * s >= 0 && orient2dAxis(c, a, p) * s >= 0;
}

/// The drop axis of a triangle (projectionAxis) and the sign of its projected orientation.
struct Projection {
  int drop;
  int sign;
};

Projection triangleProjection(Pt a, Pt b, Pt c) {
  const int drop = projectionAxis(a, b, c);
  if (drop < 0) return {-1, 0};
  double a2[2], b2[2], c2[2];
  project(a, drop, a2);
  project(b, drop, b2);
  project(c, drop, c2);
  return {drop, orient2dAxis(a2, b2, c2)};
}

/// Closed segment [p, q] meets the closed triangle (a, b, c), all coplanar; `proj` is the
/// triangle's projection (the same for any cyclic rotation of a, b, c).
bool segmentMeetsTriangleCoplanar(Pt p, Pt q, Pt a, Pt b, Pt c, Projection proj) {
  const int drop = proj.drop;
  double p2[2], q2[2], a2[2], b2[2], c2[2];
  project(p, drop, p2);
  project(q, drop, q2);
  project(a, drop, a2);
  project(b, drop, b2);
  project(c, drop, c2);
  const int s = proj.sign;
  return inTriangle2(p2, a2, b2, c2, s) || inTriangle2(q2, a2, b2, c2, s) ||
         segmentsMeet2(p2, q2, a2, b2) || segmentsMeet2(p2, q2, b2, c2) ||
         segmentsMeet2(p2, q2, c2, a2);
}

/// Closed segment [p, q] meets the closed non-degenerate triangle (a, b, c); op and oq are
/// orient3d(a, b, c, p) and orient3d(a, b, c, q).
bool segmentMeetsTriangle(Pt p, Pt q, int op, int oq, Pt a, Pt b, Pt c, Projection proj) {
  if (op == oq && op != 0) return false;  // strictly on one side of the plane
  if (op == 0 && oq == 0) return segmentMeetsTriangleCoplanar(p, q, a, b, c, proj);
  // The segment meets the plane in one point; it is in the closed triangle when the line pq
  // passes on the same side (or through) all three edges.
  const int s1 = orient3dAxis(p, q, a, b), s2 = orient3dAxis(p, q, b, c), s3 = orient3dAxis(p, q, c, a);
  const bool positive = s1 > 0 || s2 > 0 || s3 > 0, negative = s1 < 0 || s2 < 0 || s3 < 0;
  return !(positive && negative);
}

/// Point x (coplanar with the non-degenerate triangle (v, c, d)) lies in the closed angle of
/// that triangle at v, other than at v itself; `proj` is the triangle's projection.
bool inAngleCoplanar(Pt x, Pt v, Pt c, Pt d, Projection proj) {
  const int drop = proj.drop;
  double x2[2], v2[2], c2[2], d2[2];
  project(x, drop, x2);
  project(v, drop, v2);
  project(c, drop, c2);
  project(d, drop, d2);
  if (x2[0] == v2[0] && x2[1] == v2[1]) return false;
  const int s = proj.sign;
  return orient2dAxis(v2, c2, x2) * s >= 0 && orient2dAxis(v2, x2, d2) * s >= 0;
}

/// Closed coplanar triangles meet: no edge line of either has the other strictly outside (the
/// separating axis theorem in the plane: disjoint convex polygons are strictly separated by
/// the line of one of their edges). `proj` is pi's projection (valid for pj too: same plane).
bool coplanarTrianglesMeet(const double pi[3][3], Projection proj, const double pj[3][3]) {
  double a[3][2], b[3][2];
  for (int k = 0; k < 3; ++k) {
    project(pi[k], proj.drop, a[k]);
    project(pj[k], proj.drop, b[k]);
  }
  const int sb = orient2dAxis(b[0], b[1], b[2]);
  if (sb == 0) return false;  // degenerate in this projection: cannot happen when coplanar
  for (int side = 0; side < 2; ++side) {
    const double(*t)[2] = side == 0 ? a : b;
    const double(*o)[2] = side == 0 ? b : a;
    const int s = side == 0 ? proj.sign : sb;
    for (int k = 0; k < 3; ++k) {
      const double* p = t[k];
      const double* q = t[(k + 1) % 3];
      if (orient2dAxis(p, q, o[0]) * s < 0 && orient2dAxis(p, q, o[1]) * s < 0 &&
          orient2dAxis(p, q, o[2]) * s < 0)
        return false;
    }
  }
  return true;
}

/// Boundary triangles with vertex ids ti, tj, points pi, pj (3 x 3 doubles) and projections
/// share a point other than their common vertices (common vertex or edge). Degenerate
/// triangles: false.
bool boundaryFacesIntersect(const std::array<uint32_t, 3>& ti, const double pi[3][3],
                            Projection proj_i, const std::array<uint32_t, 3>& tj,
                            const double pj[3][3], Projection proj_j) {
  if (proj_i.drop < 0 || proj_j.drop < 0) return false;
  int shared = 0, si = -1, sj = -1;  // si, sj: local index of one common vertex in each
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b)
      if (ti[a] == tj[b]) {
        ++shared;
        si = a;
        sj = b;
      }
  if (shared == 0) {
    int oi[3], oj[3];  // sides of each triangle's vertices to the other's plane
    for (int k = 0; k < 3; ++k) oi[k] = orient3dAxis(pj[0], pj[1], pj[2], pi[k]);
    if (oi[0] == oi[1] && oi[1] == oi[2] && oi[0] != 0) return false;
    for (int k = 0; k < 3; ++k) oj[k] = orient3dAxis(pi[0], pi[1], pi[2], pj[k]);
    if (oj[0] == oj[1] && oj[1] == oj[2] && oj[0] != 0) return false;
    if (oi[0] == 0 && oi[1] == 0 && oi[2] == 0) return coplanarTrianglesMeet(pi, proj_i, pj);
    for (int k = 0; k < 3; ++k) {
      const int l = (k + 1) % 3;
      if (segmentMeetsTriangle(pi[k], pi[l], oi[k], oi[l], pj[0], pj[1], pj[2], proj_j))
        return true;
      if (segmentMeetsTriangle(pj[k], pj[l], oj[k], oj[l], pi[0], pi[1], pi[2], proj_i))
        return true;
    }
    return false;
  }
  if (shared == 2) {
    // A common edge (u, w): the planes of two non-coplanar triangles meet only in its line, so
    // they meet beyond the edge only when coplanar with the far vertices on the same side.
    int ai = 0, aj = 0;  // the vertices not on the common edge
    for (int k = 0; k < 3; ++k) {
      if (ti[k] != tj[0] && ti[k] != tj[1] && ti[k] != tj[2]) ai = k;
      if (tj[k] != ti[0] && tj[k] != ti[1] && tj[k] != ti[2]) aj = k;
    }
    const double* u = pi[(ai + 1) % 3];
    const double* w = pi[(ai + 2) % 3];
    if (orient3dAxis(u, w, pi[ai], pj[aj]) != 0) return false;
    double u2[2], w2[2], a2[2], b2[2];
    project(u, proj_i.drop, u2);
    project(w, proj_i.drop, w2);
    project(pi[ai], proj_i.drop, a2);
    project(pj[aj], proj_i.drop, b2);
    return orient2dAxis(u2, w2, a2) * orient2dAxis(u2, w2, b2) > 0;
  }
  if (shared == 3) return false;  // the same face twice is an over-shared face, not this
  // One common vertex v: triangles (v, a, b) and (v, c, d). Their intersection is convex and
  // holds v, so it holds another point exactly when the far edge of one meets the other, or an
  // edge at v of one runs into the other (its far vertex coplanar and inside the other's angle
  // at v).
  const double* v = pi[si];
  const double* a = pi[(si + 1) % 3];
  const double* b = pi[(si + 2) % 3];
  const double* c = pj[(sj + 1) % 3];
  const double* d = pj[(sj + 2) % 3];
  const int oa = orient3dAxis(v, c, d, a), ob = orient3dAxis(v, c, d, b);
  const int oc = orient3dAxis(v, a, b, c), od = orient3dAxis(v, a, b, d);
  if (oa == 0 && ob == 0)  // coplanar: only the angles at v can overlap
    return inAngleCoplanar(a, v, c, d, proj_j) || inAngleCoplanar(b, v, c, d, proj_j) ||
           inAngleCoplanar(c, v, a, b, proj_i) || inAngleCoplanar(d, v, a, b, proj_i);
  if ((oa == 0 && inAngleCoplanar(a, v, c, d, proj_j)) ||
      (ob == 0 && inAngleCoplanar(b, v, c, d, proj_j)) ||
      (oc == 0 && inAngleCoplanar(c, v, a, b, proj_i)) ||
      (od == 0 && inAngleCoplanar(d, v, a, b, proj_i)))
    return true;
  return segmentMeetsTriangle(a, b, oa, ob, v, c, d, proj_j) ||
         segmentMeetsTriangle(c, d, oc, od, v, a, b, proj_i);
}

/// Intersecting pairs of boundary faces (pair keys, increasing), from a sparse uniform grid: each
/// face is entered in every cell its bounding box meets, and a pair is tested once, in the cell
/// holding the lower corner of the intersection of the two boxes. Faces with a non-finite
/// vertex are skipped.
std::vector<uint64_t> intersectingBoundaryPairs(const TetMesh& mesh,
                                                const std::vector<BoundaryFace>& faces,
                                                const std::vector<uint8_t>& finite,
                                                unsigned max_threads) {
  const size_t nf = faces.size();
  std::vector<uint64_t> pairs;
  if (nf < 2) return pairs;
  // Float boxes are exact: the coordinates are floats.
  std::vector<float> box(6 * nf);
  std::vector<uint32_t> used;
  used.reserve(nf);
  float lo_all[3] = {0, 0, 0}, hi_all[3] = {0, 0, 0};
  double mean_extent = 0;
  for (size_t f = 0; f < nf; ++f) {
    const auto& v = faces[f].v;
    if (!finite[v[0]] || !finite[v[1]] || !finite[v[2]]) continue;
    float extent = 0;
    for (int k = 0; k < 3; ++k) {
      const float a = mesh.positions[3 * size_t(v[0]) + k], b = mesh.positions[3 * size_t(v[1]) + k],
                  c = mesh.positions[3 * size_t(v[2]) + k];
      box[6 * f + k] = std::min({a, b, c});
      box[6 * f + 3 + k] = std::max({a, b, c});
      extent = std::max(extent, box[6 * f + 3 + k] - box[6 * f + k]);
      if (used.empty() || box[6 * f + k] < lo_all[k]) lo_all[k] = box[6 * f + k];
      if (used.empty() || box[6 * f + 3 + k] > hi_all[k]) hi_all[k] = box[6 * f + 3 + k];
    }
    mean_extent += extent;
    used.push_back(uint32_t(f));
  }
  if (used.size() < 2) return pairs;
  mean_extent /= double(used.size());

  // Sparse grid: (cell key, face) entries sorted by cell, one entry per cell a face's box
  // meets, each one 64-bit word (cell << 32 | face). Cell size: the mean face extent, grown only
  // while the entries would exceed ~8 per face (faces much larger than the mean) or the cells
  // 2^32. (The pairs found do not depend on the cell size: each pair is tested exactly, once.)
  double extent[3];
  for (int k = 0; k < 3; ++k) extent[k] = double(hi_all[k]) - double(lo_all[k]);
  double h = mean_extent > 0 ? mean_extent : std::max({extent[0], extent[1], extent[2], 1.0});
  int64_t n[3];
  auto cellCoord = [&](float x, int k) {
    const double c = std::floor((double(x) - double(lo_all[k])) / h);
    return c <= 0 ? int64_t(0) : (c >= double(n[k] - 1) ? n[k] - 1 : int64_t(c));
  };
  double entry_count = 0;
  for (;;) {
    double cells = 1;
    for (int k = 0; k < 3; ++k) {
      n[k] = int64_t(std::max(1.0, std::ceil(extent[k] / h)));
      cells *= double(n[k]);
    }
    double& entries = entry_count;
    entries = 0;
    if (cells < 4294967296.0) {
      for (uint32_t f : used) {
        double c = 1;
        for (int k = 0; k < 3; ++k)
          c *= double(cellCoord(box[6 * size_t(f) + 3 + k], k) - cellCoord(box[6 * size_t(f) + k], k) + 1);
        entries += c;
      }
      if (entries <= 8.0 * double(used.size()) + 1e6) break;
    }
    h *= 1.5;
  }
  auto key = [&](int64_t x, int64_t y, int64_t z) { return uint64_t((z * n[1] + y) * n[0] + x); };
  std::vector<uint64_t> entries;
  entries.reserve(size_t(entry_count));  // counted above: no doubling (a slab's largest buffer)
  std::vector<std::array<uint32_t, 3>> low_cell(nf);
  for (uint32_t f : used) {
    int64_t lo[3], hi[3];
    for (int k = 0; k < 3; ++k) {
      lo[k] = cellCoord(box[6 * size_t(f) + k], k);
      hi[k] = cellCoord(box[6 * size_t(f) + 3 + k], k);
      low_cell[f][k] = uint32_t(lo[k]);
    }
    for (int64_t z = lo[2]; z <= hi[2]; ++z)
      for (int64_t y = lo[1]; y <= hi[1]; ++y)
        for (int64_t x = lo[0]; x <= hi[0]; ++x) entries.push_back(key(x, y, z) << 32 | f);
  }
  std::sort(entries.begin(), entries.end());

  auto load = [&](uint32_t f, double p[3][3]) {
    for (int k = 0; k < 3; ++k)
      for (int c = 0; c < 3; ++c) p[k][c] = mesh.positions[3 * size_t(faces[f].v[k]) + c];
  };
  std::vector<Projection> projection(nf, Projection{-1, 0});
  for (uint32_t f : used) {
    double p[3][3];
    load(f, p);
    projection[f] = triangleProjection(p[0], p[1], p[2]);
  }
  // Pairs within each run of one cell; a pair is tested only in the cell of the lower corner of
  // the intersection of the two boxes (cellCoord is monotone: the max of the two low cells).
  auto scanRuns = [&](size_t begin, size_t end, std::vector<uint64_t>& out) {
    double pi[3][3], pj[3][3];
    for (size_t run = begin; run < end;) {
      size_t run_end = run + 1;
      while (run_end < end && entries[run_end] >> 32 == entries[run] >> 32) ++run_end;
      const uint64_t cell = entries[run] >> 32;
      const int64_t cx = int64_t(cell % uint64_t(n[0])),
                    cy = int64_t((cell / uint64_t(n[0])) % uint64_t(n[1])),
                    cz = int64_t(cell / (uint64_t(n[0]) * uint64_t(n[1])));
      for (size_t i = run; i < run_end; ++i) {
        const uint32_t fi = uint32_t(entries[i]);
        const float* bi = &box[6 * size_t(fi)];
        bool loaded = false;
        for (size_t j = i + 1; j < run_end; ++j) {
          const uint32_t fj = uint32_t(entries[j]);
          const float* bj = &box[6 * size_t(fj)];
          if (bi[0] > bj[3] || bj[0] > bi[3] || bi[1] > bj[4] || bj[1] > bi[4] ||
              bi[2] > bj[5] || bj[2] > bi[5])
            continue;
          if (std::max(low_cell[fi][0], low_cell[fj][0]) != cx ||
              std::max(low_cell[fi][1], low_cell[fj][1]) != cy ||
              std::max(low_cell[fi][2], low_cell[fj][2]) != cz)
            continue;
          if (projection[fi].drop < 0 || projection[fj].drop < 0) continue;
          if (!loaded) {
            load(fi, pi);
            loaded = true;
          }
          load(fj, pj);
          if (boundaryFacesIntersect(faces[fi].v, pi, projection[fi], faces[fj].v, pj,
                                     projection[fj]))
            out.push_back(edgeKey(fi, fj));
        }
      }
      run = run_end;
    }
  };
  unsigned threads = 1;
  if (used.size() > 200000)
    threads =
        std::clamp(max_threads == 0 ? std::thread::hardware_concurrency() : max_threads, 1u, 8u);
  if (threads == 1) {
    scanRuns(0, entries.size(), pairs);
  } else {
    // Split at run boundaries.
    std::vector<size_t> cuts{0};
    for (unsigned k = 1; k < threads; ++k) {
      size_t c = std::max(cuts.back(), entries.size() * k / threads);
      while (c > 0 && c < entries.size() && entries[c] >> 32 == entries[c - 1] >> 32) ++c;
      cuts.push_back(c);
    }
    cuts.push_back(entries.size());
    std::vector<std::vector<uint64_t>> parts(threads);
    std::vector<std::thread> pool;
    for (unsigned k = 0; k < threads; ++k)
      pool.emplace_back([&, k] { scanRuns(cuts[k], cuts[k + 1], parts[k]); });
    for (std::thread& t : pool) t.join();
    for (const auto& part : parts) pairs.insert(pairs.end(), part.begin(), part.end());
  }
  std::sort(pairs.begin(), pairs.end());
  return pairs;
}

}  // namespace

size_t PlaneClusters::clusterOf(double z) const {
  assert(!lows.empty());
  const size_t above = size_t(std::upper_bound(lows.begin(), lows.end(), z) - lows.begin());
  return above == 0 ? 0 : above - 1;
}

PlaneClusters clusterPlanes(std::vector<double> zs, double tolerance) {
  PlaneClusters out;
  std::sort(zs.begin(), zs.end());
  double sum = 0;
  size_t count = 0;
  for (size_t i = 0; i < zs.size(); ++i) {
    if (i == 0 || zs[i] - zs[i - 1] > tolerance) {
      if (i > 0) out.planes.push_back(sum / double(count));
      out.lows.push_back(zs[i]);
      out.highs.push_back(zs[i]);
      sum = 0;
      count = 0;
    }
    out.highs.back() = zs[i];
    sum += zs[i];
    ++count;
  }
  if (count > 0) out.planes.push_back(sum / double(count));
  return out;
}

std::vector<BoundaryFace> extractBoundary(const TetMesh& mesh) {
  const size_t tet_count = mesh.tetCount();
  assert(tet_count < kMaxTets);
  const FaceMatchResult match =
      matchFaces(mesh.tets.data(), tet_count, nullptr, mesh.vertexCount(), false, 0);
  return boundaryFromIds(mesh.tets.data(), match.boundary_ids);
}

MeshReport checkTetMesh(const TetMesh& mesh, const CheckOptions& options) {
  MeshReport r;
  const size_t vertex_count = mesh.vertexCount();
  const size_t tet_count = mesh.tetCount();
  const size_t listed = options.max_listed;
  r.vertices = vertex_count;
  r.tets = tet_count;
  r.size_mismatch = mesh.positions.size() % 3 != 0 || mesh.tets.size() % 4 != 0 ||
                    (!mesh.tet_labels.empty() && mesh.tet_labels.size() != tet_count);
  if (tet_count >= kMaxTets || vertex_count > size_t(UINT32_MAX)) {
    r.too_large = true;
    return r;
  }

  // Vertices: finiteness and bounding box.
  std::vector<uint8_t> finite(vertex_count, 1);
  bool any_finite = false;
  for (size_t v = 0; v < vertex_count; ++v) {
    const float* p = &mesh.positions[3 * v];
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) {
      finite[v] = 0;
      r.non_finite_vertices.add(v, listed);
      continue;
    }
    for (int k = 0; k < 3; ++k) {
      if (!any_finite || p[k] < r.bbox_min[k]) r.bbox_min[k] = p[k];
      if (!any_finite || p[k] > r.bbox_max[k]) r.bbox_max[k] = p[k];
    }
    any_finite = true;
  }

  // Tets: index range, repeated indices, orientation. topo = usable for face matching,
  // geom = also finite (usable for orientation, metrics and layers).
  std::vector<uint8_t> referenced(vertex_count, 0), topo(tet_count, 0), geom(tet_count, 0);
  for (size_t t = 0; t < tet_count; ++t) {
    const uint32_t* tv = &mesh.tets[4 * t];
    bool in_range = true;
    for (int k = 0; k < 4; ++k) {
      if (tv[k] >= vertex_count)
        in_range = false;
      else
        referenced[tv[k]] = 1;
    }
    if (!in_range) {
      r.out_of_range_tets.add(t, listed);
      continue;
    }
    if (tv[0] == tv[1] || tv[0] == tv[2] || tv[0] == tv[3] || tv[1] == tv[2] || tv[1] == tv[3] ||
        tv[2] == tv[3]) {
      r.repeated_index_tets.add(t, listed);
      continue;
    }
    topo[t] = 1;
    if (!(finite[tv[0]] && finite[tv[1]] && finite[tv[2]] && finite[tv[3]])) continue;
    geom[t] = 1;
    double p[4][3];
    for (int k = 0; k < 4; ++k)
      for (int c = 0; c < 3; ++c) p[k][c] = mesh.positions[3 * size_t(tv[k]) + c];
    const int sign = orient3d(p[0], p[1], p[2], p[3]);
    if (sign < 0) r.inverted_tets.add(t, listed);
    if (sign == 0) r.degenerate_tets.add(t, listed);
  }
  for (size_t v = 0; v < vertex_count; ++v)
    if (!referenced[v]) r.unreferenced_vertices.add(v, listed);

  // Faces, components, boundary surface.
  std::vector<BoundaryFace> boundary;
  {
    FaceMatchResult match =
        matchFaces(mesh.tets.data(), tet_count, topo.data(), vertex_count, true, listed);
    r.overshared_faces.count = match.overshared_faces;
    r.overshared_faces.first = std::move(match.overshared_tets);
    r.components = match.components;
    boundary = boundaryFromIds(mesh.tets.data(), match.boundary_ids);
  }
  analyseBoundary(boundary, vertex_count, listed, r);
  if (options.self_intersections) {
    r.self_intersections_checked = true;
    for (uint64_t pair : intersectingBoundaryPairs(mesh, boundary, finite, options.threads))
      r.intersecting_faces.add(pair, listed);
  }

  // Layers.
  const double dx = r.bbox_max[0] - r.bbox_min[0], dy = r.bbox_max[1] - r.bbox_min[1],
               dz = r.bbox_max[2] - r.bbox_min[2];
  const double diagonal = std::sqrt(dx * dx + dy * dy + dz * dz);
  const double tolerance = options.plane_tolerance >= 0 ? options.plane_tolerance : 1e-6 * diagonal;
  const bool all_geom = std::all_of(geom.begin(), geom.end(), [](uint8_t g) { return g != 0; });
  analyseLayers(mesh, referenced, finite, geom, all_geom, tolerance, listed, r.layers);

  // Metrics. The enclosed volume needs finite boundary vertices.
  detail::computeTetMetrics(mesh, geom, options.quality, options.threads, r);
  bool boundary_finite = true;
  for (const BoundaryFace& f : boundary)
    boundary_finite = boundary_finite && finite[f.v[0]] && finite[f.v[1]] && finite[f.v[2]];
  const double centre[3] = {0.5 * (r.bbox_min[0] + r.bbox_max[0]),
                            0.5 * (r.bbox_min[1] + r.bbox_max[1]),
                            0.5 * (r.bbox_min[2] + r.bbox_max[2])};
  r.boundary_volume =
      boundary_finite ? detail::enclosedVolume(mesh, boundary, centre) : std::nan("");
  return r;
}

bool MeshReport::valid() const {
  return problems().empty();
}

std::vector<std::string> MeshReport::problems() const {
  std::vector<std::string> out;
  if (too_large) out.push_back("mesh too large to check (more than 2^30 tets or 2^32 vertices)");
  if (size_mismatch)
    out.push_back(
        "array sizes inconsistent (positions not a multiple of 3, tet indices not a "
        "multiple of 4, or labels not one per tet)");
  if (tets == 0 && !too_large) out.push_back("mesh has no tets");
  addProblem(out, non_finite_vertices, "vertex with a non-finite coordinate",
             "vertices with non-finite coordinates", " vertices: ");
  addProblem(out, out_of_range_tets, "tet with an out-of-range index",
             "tets with out-of-range indices", ": ");
  addProblem(out, repeated_index_tets, "tet with a repeated index", "tets with repeated indices",
             ": ");
  addProblem(out, inverted_tets, "inverted tet", "inverted tets", ": ");
  addProblem(out, degenerate_tets, "degenerate (zero-volume) tet", "degenerate (zero-volume) tets",
             ": ");
  addProblem(out, unreferenced_vertices, "unreferenced vertex", "unreferenced vertices", ": ");
  addProblem(out, overshared_faces, "face shared by more than two tets",
             "faces shared by more than two tets", " tets: ");
  if (tets > 0 && !too_large) {
    if (boundary_faces == 0)
      out.push_back("no boundary surface");
    else if (!closed)
      out.push_back("boundary surface is not closed");
    addProblem(out, non_manifold_edges, "non-manifold boundary edge", "non-manifold boundary edges",
               " edges: ", true);
    if (!edge_manifold && non_manifold_edges.count == 0 && boundary_faces > 0)
      out.push_back("boundary surface is not edge-manifold");
    addProblem(out, non_manifold_vertices, "non-manifold boundary vertex",
               "non-manifold boundary vertices", " vertices: ");
    addProblem(out, misoriented_edges, "misoriented boundary edge", "misoriented boundary edges",
               " edges: ", true);
    addProblem(out, intersecting_faces, "pair of boundary faces intersects",
               "pairs of boundary faces intersect", ": ", true);
  }
  return out;
}

namespace {

std::string compactCounts(const std::vector<size_t>& counts, size_t max_shown) {
  std::string s;
  const size_t shown = std::min(counts.size(), max_shown);
  for (size_t i = 0; i < shown; ++i) s += (i ? " " : "") + std::to_string(counts[i]);
  if (counts.size() > shown) s += " ... (" + std::to_string(counts.size() - shown) + " more)";
  return s;
}

}  // namespace

std::string formatMeshReport(const MeshReport& r) {
  std::ostringstream out;
  auto row = [&](const std::string& name, const std::string& value) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "  %-24s", (name + ":").c_str());
    out << buf << value << "\n";
  };
  auto yes = [](bool b) { return std::string(b ? "yes" : "no"); };
  out << "Mesh\n";
  row("vertices", std::to_string(r.vertices));
  row("tets", std::to_string(r.tets));
  const std::vector<std::string> problems = r.problems();
  out << "Validity\n";
  row("verdict", problems.empty() ? "VALID"
                                  : "INVALID (" + std::to_string(problems.size()) +
                                        (problems.size() == 1 ? " problem)" : " problems)"));
  for (const std::string& p : problems) out << "    - " << p << "\n";
  out << "Boundary\n";
  row("faces", std::to_string(r.boundary_faces));
  row("edges", std::to_string(r.boundary_edges));
  row("vertices", std::to_string(r.boundary_vertices));
  row("closed", yes(r.closed));
  row("edge-manifold", yes(r.edge_manifold));
  row("vertex-manifold", yes(r.vertex_manifold));
  row("oriented", yes(r.oriented));
  row("self-intersections",
      !r.self_intersections_checked
          ? std::string("not checked")
          : r.intersecting_faces.count == 0
                ? std::string("none")
                : std::to_string(r.intersecting_faces.count) + " face pairs (first: " +
                      listFirst(r.intersecting_faces, true) + ")");
  out << "Topology\n";
  row("tet components", std::to_string(r.components));
  row("boundary shells", std::to_string(r.boundary_components));
  std::string genus = std::to_string(r.genus);
  if (r.shell_genus.size() > 1) {
    genus += " (per shell:";
    for (size_t i = 0; i < r.shell_genus.size() && i < 16; ++i)
      genus += " " + std::to_string(r.shell_genus[i]);
    if (r.shell_genus.size() > 16) genus += " ...";
    genus += ")";
  }
  row("genus", genus);
  out << "Layers\n";
  const LayerReport& l = r.layers;
  row("layered", l.layered ? "yes" : "no: " + l.why_not);
  row("planes", std::to_string(l.planes.size()) +
                    (l.planes.empty() ? ""
                                      : " (z " + formatDouble(l.planes.front()) + " .. " +
                                            formatDouble(l.planes.back()) + ")"));
  if (l.not_spanning_adjacent.count > 0)
    row("not adjacent-spanning", std::to_string(l.not_spanning_adjacent.count) + " tets (first: " +
                                     listFirst(l.not_spanning_adjacent, false) + ")");
  row("T0 / T1 / T2",
      std::to_string(l.t0) + " / " + std::to_string(l.t1) + " / " + std::to_string(l.t2));
  if (!l.tets_per_layer.empty()) row("tets per layer", compactCounts(l.tets_per_layer, 24));
  out << "Metrics\n";
  row("bounding box", "(" + formatDouble(r.bbox_min[0]) + ", " + formatDouble(r.bbox_min[1]) +
                          ", " + formatDouble(r.bbox_min[2]) + ") .. (" +
                          formatDouble(r.bbox_max[0]) + ", " + formatDouble(r.bbox_max[1]) + ", " +
                          formatDouble(r.bbox_max[2]) + ")");
  row("tet volume", formatDouble(r.tet_volume) + " mm^3");
  row("boundary volume", formatDouble(r.boundary_volume) + " mm^3");
  char buf[160];
  std::snprintf(buf, sizeof buf, "min %.2f  p5 %.2f  median %.2f  max %.2f", r.dihedral_min,
                r.dihedral_p5, r.dihedral_median, r.dihedral_max);
  row("dihedral angles (deg)", buf);
  std::snprintf(buf, sizeof buf, "%zu / %zu / %zu", r.tets_below[0], r.tets_below[1],
                r.tets_below[2]);
  row("tets < 1 / 5 / 10 deg", buf);
  std::snprintf(buf, sizeof buf, "min %.4f  median %.4f", r.radius_ratio_min,
                r.radius_ratio_median);
  row("radius ratio", buf);
  return out.str();
}

}  // namespace tetlod::lod
