// Surface simplification of a slab (Hong, Yan, Shi 2000, section 3.2, Fig. 4-5) as half-edge
// collapses on the slab's tets (tet_collapse.h): the intermediate-plane vertices are collapsed
// into neighbours until every vertex lies on the slab's two kept planes; the same engine thins
// the contours on the kept planes and coarsens the plane regions (fallback of hole filling).
#include "tetlod/lod/surface_simplification.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <map>
#include <numeric>
#include <queue>
#include <sstream>
#include <tuple>

#include "slab_quality.h"
#include "tet_collapse.h"
#include "tetlod/lod/predicates.h"

namespace tetlod::lod {
namespace {

using detail::CollapseRefusal;
using detail::PlaneFaceRule;
using detail::TetCollapser;
using detail::Tri;

double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

std::string number(double x) {
  std::ostringstream out;
  out.precision(8);
  out << x;
  return out.str();
}

std::string slabName(const SlabMesh& slab) {
  return "the slab of planes " + std::to_string(slab.bottom_plane) + " .. " +
         std::to_string(slab.top_plane);
}

std::string vertexName(const SlabMesh& slab, uint32_t v) {
  const auto p = slab.position(v);
  std::string s = "vertex " + std::to_string(v);
  if (slab.input_vertex[v] != kNoInputVertex)
    s += " (input vertex " + std::to_string(slab.input_vertex[v]) + ")";
  s += " at (" + number(p[0]) + ", " + number(p[1]) + ", " + number(p[2]) + ") on plane " +
       std::to_string(slab.vertex_plane[v]);
  return s;
}

/// Refusals seen while trying to remove one vertex (for the error message).
struct Reasons {
  size_t tried = 0, link = 0, orientation = 0, plane_face = 0, intersection = 0, dead_end = 0,
         not_edge = 0;
  std::string text() const {
    return std::to_string(tried) + " collapses tried: " + std::to_string(link) +
           " refused by the link condition, " + std::to_string(orientation) +
           " by a flat or inverted tet, " + std::to_string(plane_face) +
           " by a change of the faces on a kept plane, " + std::to_string(intersection) +
           " by a self-intersection of the boundary, " + std::to_string(dead_end) +
           " because a neighbour would be left hanging from one kept plane";
  }
};

/// Why carving a star was refused, for the error message.
std::string carveRefusalText(detail::CarveRefusal r) {
  switch (r) {
    case detail::CarveRefusal::kNone:
      return "not carved: the slab reached its bound on carved plane area";
    case detail::CarveRefusal::kInterior: return "not carved: an interior vertex";
    case detail::CarveRefusal::kDisconnects:
      return "not carved: its star does not meet the rest of the part in one disk";
    case detail::CarveRefusal::kManifold:
      return "not carved: a neighbour's boundary would be pinched";
    case detail::CarveRefusal::kIntersection:
      return "not carved: the new boundary would intersect itself";
    case detail::CarveRefusal::kPlaneFace: return "not carved: a kept-plane face would vanish";
    case detail::CarveRefusal::kPlaneRegion:
      return "not carved: its part would lose its last faces on a kept plane";
  }
  return "";
}

void count(CollapseRefusal r, SurfaceSimplificationStats& stats, Reasons* reasons) {
  if (reasons) ++reasons->tried;
  switch (r) {
    case CollapseRefusal::kNone: break;
    case CollapseRefusal::kNotEdge:
      if (reasons) ++reasons->not_edge;
      break;
    case CollapseRefusal::kLink:
      ++stats.rejected_link;
      if (reasons) ++reasons->link;
      break;
    case CollapseRefusal::kOrientation:
      ++stats.rejected_orientation;
      if (reasons) ++reasons->orientation;
      break;
    case CollapseRefusal::kPlaneFace:
      ++stats.rejected_plane_face;
      if (reasons) ++reasons->plane_face;
      break;
    case CollapseRefusal::kIntersection:
      ++stats.rejected_intersection;
      if (reasons) ++reasons->intersection;
      break;
    case CollapseRefusal::kDeadEnd:
      ++stats.rejected_dead_end;
      if (reasons) ++reasons->dead_end;
      break;
  }
}

void addStats(SurfaceSimplificationStats* out, const SurfaceSimplificationStats& s) {
  if (!out) return;
  out->intermediate_vertices += s.intermediate_vertices;
  out->intermediate_removed += s.intermediate_removed;
  out->sharp_edges += s.sharp_edges;
  out->dropped_parts += s.dropped_parts;
  if (s.stuck_plane != 0) {
    out->stuck_plane = s.stuck_plane;
    out->stuck_planes = s.stuck_planes;
  }
  out->dropped_tets += s.dropped_tets;
  out->contour_removed += s.contour_removed;
  out->contour_kept += s.contour_kept;
  out->interior_removed += s.interior_removed;
  out->rejected_link += s.rejected_link;
  out->rejected_orientation += s.rejected_orientation;
  out->rejected_plane_face += s.rejected_plane_face;
  out->rejected_intersection += s.rejected_intersection;
  out->rejected_dead_end += s.rejected_dead_end;
  out->rejected_quality += s.rejected_quality;
  out->carved_stars += s.carved_stars;
  out->unblock_edges += s.unblock_edges;
  out->unblocked += s.unblocked;
  out->carved_tets += s.carved_tets;
  out->carved_removed += s.carved_removed;
  out->carved_bottom_area += s.carved_bottom_area;
  out->carved_top_area += s.carved_top_area;
  out->filled_tets += s.filled_tets;
  out->rejected_carve += s.rejected_carve;
  out->retries += s.retries;
  addSectionSlabStats(out->sections, s.sections);
  out->seconds += s.seconds;
}

uint32_t findRoot(std::vector<uint32_t>& parent, uint32_t x) {
  while (parent[x] != x) {
    parent[x] = parent[parent[x]];
    x = parent[x];
  }
  return x;
}

/// Contour loops of a set of faces on one plane: E - V + C of its boundary-edge graph (edges
/// used by one face of the set), which counts a pinched figure-8 as two loops.
size_t regionLoops(const std::vector<Tri>& faces) {
  std::vector<uint64_t> keys;
  keys.reserve(3 * faces.size());
  for (const Tri& f : faces)
    for (int k = 0; k < 3; ++k) keys.push_back(edgeKey(f[k], f[(k + 1) % 3]));
  std::sort(keys.begin(), keys.end());
  std::vector<uint64_t> boundary;
  for (size_t i = 0; i < keys.size();) {
    size_t j = i + 1;
    while (j < keys.size() && keys[j] == keys[i]) ++j;
    if (j - i == 1) boundary.push_back(keys[i]);
    i = j;
  }
  std::vector<uint32_t> verts;
  for (uint64_t k : boundary) {
    verts.push_back(uint32_t(k >> 32));
    verts.push_back(uint32_t(k));
  }
  std::sort(verts.begin(), verts.end());
  verts.erase(std::unique(verts.begin(), verts.end()), verts.end());
  std::vector<uint32_t> parent(verts.size());
  std::iota(parent.begin(), parent.end(), 0u);
  size_t comps = verts.size();
  auto idx = [&](uint32_t v) {
    return uint32_t(std::lower_bound(verts.begin(), verts.end(), v) - verts.begin());
  };
  for (uint64_t k : boundary) {
    const uint32_t a = findRoot(parent, idx(uint32_t(k >> 32)));
    const uint32_t b = findRoot(parent, idx(uint32_t(k)));
    if (a != b) {
      parent[std::max(a, b)] = std::min(a, b);
      --comps;
    }
  }
  return boundary.size() - verts.size() + comps;
}

/// Drops the parts of the slab that touch one kept plane only, in one contour loop; an error
/// for a part that touches neither plane or its only plane in several loops.
Status dropOneSidedParts(const SlabMesh& slab, TetCollapser& engine,
                         SurfaceSimplificationStats& stats) {
  const size_t tc = slab.tetCount();
  std::vector<uint32_t> parent(tc);
  std::iota(parent.begin(), parent.end(), 0u);
  for (size_t t = 0; t < tc; ++t)
    for (int f = 0; f < 4; ++f) {
      const uint32_t nb = engine.initialNeighbor(t, f);
      if (nb == TetCollapser::kNoTet) continue;
      const uint32_t a = findRoot(parent, uint32_t(t)), b = findRoot(parent, nb);
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
  // Parts numbered by their first tet.
  std::vector<uint32_t> part(tc);
  std::vector<uint32_t> first_tet;
  std::vector<uint32_t> root_part(tc, UINT32_MAX);
  for (size_t t = 0; t < tc; ++t) {
    const uint32_t r = findRoot(parent, uint32_t(t));
    if (root_part[r] == UINT32_MAX) {
      root_part[r] = uint32_t(first_tet.size());
      first_tet.push_back(uint32_t(t));
    }
    part[t] = root_part[r];
  }
  const size_t parts = first_tet.size();
  std::vector<std::vector<Tri>> bottom(parts), top(parts);
  std::vector<size_t> size(parts, 0);
  constexpr int kFace[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
  for (size_t t = 0; t < tc; ++t) {
    ++size[part[t]];
    const uint32_t* q = &slab.tets[4 * t];
    for (int f = 0; f < 4; ++f) {
      if (engine.initialNeighbor(t, f) != TetCollapser::kNoTet) continue;
      const Tri tri{q[kFace[f][0]], q[kFace[f][1]], q[kFace[f][2]]};
      const uint32_t p = slab.vertex_plane[tri[0]];
      if (slab.vertex_plane[tri[1]] != p || slab.vertex_plane[tri[2]] != p) continue;
      if (p == slab.bottom_plane) bottom[part[t]].push_back(tri);
      if (p == slab.top_plane) top[part[t]].push_back(tri);
    }
  }
  for (size_t c = 0; c < parts; ++c) {
    const bool b = !bottom[c].empty(), t = !top[c].empty();
    if (b && t) continue;
    const uint32_t v0 = slab.tets[4 * size_t(first_tet[c])];
    const std::string what = slabName(slab) + ": a part of " + std::to_string(size[c]) +
                             " tets (first tet " + std::to_string(first_tet[c]) + ", " +
                             vertexName(slab, v0) + ")";
    if (!b && !t)
      return Status(StatusCode::kUnreachable,
                    what + " touches neither kept plane: it cannot be layered between them");
    const size_t loops = regionLoops(b ? bottom[c] : top[c]);
    if (loops != 1)
      return Status(StatusCode::kUnreachable,
                    what + " touches only its " + (b ? "bottom" : "top") + " plane, in " +
                        std::to_string(loops) +
                        " contour loops: dropping it would change the model's topology");
    ++stats.dropped_parts;
    stats.dropped_tets += size[c];
    for (size_t x = 0; x < tc; ++x)
      if (part[x] == c) engine.killTet(uint32_t(x));
  }
  return Status::ok();
}

/// The kept planes' z made exact (z_bottom / z_top) on the written-back slab; kUnreachable if
/// that would flatten or invert a tet (only possible for inputs whose planes are not flat).
Status snapPlanes(SlabMesh& slab) {
  bool changed = false;
  for (size_t v = 0; v < slab.vertexCount(); ++v) {
    float& z = slab.positions[3 * v + 2];
    const float want = slab.vertex_plane[v] == slab.bottom_plane ? slab.z_bottom : slab.z_top;
    if (z != want) {
      z = want;
      changed = true;
    }
  }
  if (!changed) return Status::ok();
  for (size_t t = 0; t < slab.tetCount(); ++t) {
    double p[4][3];
    for (int k = 0; k < 4; ++k)
      for (int j = 0; j < 3; ++j) p[k][j] = slab.positions[3 * size_t(slab.tets[4 * t + k]) + j];
    if (orient3d(p[0], p[1], p[2], p[3]) <= 0)
      return Status(StatusCode::kUnreachable,
                    slabName(slab) + ": the kept planes are not flat; snapping them to z = " +
                        number(slab.z_bottom) + " / " + number(slab.z_top) + " flattens tet " +
                        std::to_string(t));
  }
  return Status::ok();
}

/// Carving may remove at most this fraction of a slab's plane region area (bottom + top): beyond
/// it the slab is kUnreachable and the caller splits it, rather than losing the model's shape.
constexpr double kMaxCarvedAreaFraction = 0.1;
/// Fallback rounds (stagnations) one attempt may take, and stuck vertices the least-area carve
/// search looks at, so a hopeless slab costs bounded time.
constexpr size_t kMaxFallbackRounds = 64;
constexpr size_t kMaxAreaSearch = 32;
/// Interior edges one stuck vertex may lose to flips per fallback round, and the 2-3 flips one
/// edge removal may take.
constexpr int kMaxUnblockEdges = 24;
constexpr int kMaxEdgeFlips = 8;

/// (x, y) area of the slab's faces on its two kept planes (every such face is a boundary face).
double regionArea(const SlabMesh& slab) {
  static constexpr int kFace[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
  double area = 0;
  for (size_t t = 0; t < slab.tetCount(); ++t) {
    const uint32_t* q = &slab.tets[4 * t];
    for (const auto& f : kFace) {
      const uint32_t a = q[f[0]], b = q[f[1]], c = q[f[2]];
      const uint32_t p = slab.vertex_plane[a];
      if (slab.vertex_plane[b] != p || slab.vertex_plane[c] != p) continue;
      if (p != slab.bottom_plane && p != slab.top_plane) continue;
      const auto pa = slab.position(a), pb = slab.position(b), pc = slab.position(c);
      area += 0.5 * std::abs((double(pb[0]) - pa[0]) * (double(pc[1]) - pa[1]) -
                             (double(pc[0]) - pa[0]) * (double(pb[1]) - pa[1]));
    }
  }
  return area;
}

struct Candidate {
  uint32_t tier;  ///< 0: u on a kept plane, 1: u nearer to one than v, 2: no progress
  uint64_t error_bucket;
  uint32_t rank;
  uint32_t not_vertical;
  double dist2;
  uint32_t u;
  bool operator<(const Candidate& o) const {
    return std::tie(tier, error_bucket, rank, not_vertical, dist2, u) <
           std::tie(o.tier, o.error_bucket, o.rank, o.not_vertical, o.dist2, o.u);
  }
};

class IntermediateRemover {
 public:
  IntermediateRemover(const SlabMesh& slab, TetCollapser& engine,
                      SurfaceSimplificationStats& stats)
      : slab_(slab), engine_(engine), stats_(stats) {
    // Quadric errors are area x squared distance: bucket them at 1e-6 of a layer's h^4 so that
    // numerically equal errors (coplanar faces) tie and the plane preference decides.
    const size_t layers = slab.top_plane - slab.bottom_plane;
    const double h = std::abs(double(slab.z_top) - double(slab.z_bottom)) / double(layers);
    tolerance_ = h > 0 ? 1e-6 * h * h * h * h : 1e-12;
  }

  /// The order of the intermediate vertices: 0 and 1 nearest a kept plane first (1 visits the
  /// vertices of a rank in reverse), 2 from the bottom plane up, 3 from the top plane down.
  uint32_t rank(uint32_t v) const {
    const uint32_t p = engine_.plane(v);
    if (order_ == 2) return uint32_t(p - slab_.bottom_plane);
    if (order_ == 3) return uint32_t(slab_.top_plane - p);
    return uint32_t(std::min(p - slab_.bottom_plane, slab_.top_plane - p));
  }

  /// Tries the collapses of v in order of preference; true when one was done. `sharp_only`:
  /// only along v's sharp edges; `vertical_only`: only into a vertex with the same (x, y).
  bool remove(uint32_t v, bool sharp_only, bool vertical_only, Reasons* reasons) {
    // Every rule of a collapse v -> u but the intersection test reads only the stars of v and
    // of its neighbours (the link and dead-end rules), which change only with their stamps. So
    // a call that failed without a refusal by intersection fails again, the same way, as long
    // as neither v nor a neighbour has changed since it started: it is skipped then (its
    // refusals are not counted again). Calls that collect reasons always run.
    engine_.neighbours(v, neighbours_);
    uint64_t& tried = memo(v).tried[(sharp_only ? 2 : 0) + (vertical_only ? 1 : 0)];
    if (reasons == nullptr && tried != 0 && unchangedSince(v, neighbours_, tried - 1))
      return false;
    const uint64_t start = engine_.stamp();
    bool geometric = false;  // a refusal by the intersection test
    candidates_.clear();
    const bool boundary = engine_.isBoundary(v);
    const double* pv = engine_.pos(v);
    const std::vector<uint32_t>& sharp = engine_.sharpNeighbours(v);
    const uint32_t rank_v = rank(v);
    for (uint32_t u : neighbours_) {
      if (sharp_only && std::find(sharp.begin(), sharp.end(), u) == sharp.end()) continue;
      const double* pu = engine_.pos(u);
      Candidate c;
      c.not_vertical = (pu[0] == pv[0] && pu[1] == pv[1]) ? 0 : 1;
      if (vertical_only && c.not_vertical) continue;
      if (boundary) {
        const double e = engine_.quadricError(v, u) / tolerance_;
        c.error_bucket = e < 1e18 ? uint64_t(e) : uint64_t(1e18);
      } else {
        c.error_bucket = 0;
      }
      c.rank = rank(u);
      c.tier = c.rank == 0 ? 0 : c.rank < rank_v ? 1 : 2;
      const double dx = pu[0] - pv[0], dy = pu[1] - pv[1], dz = pu[2] - pv[2];
      c.dist2 = dx * dx + dy * dy + dz * dz;
      c.u = u;
      candidates_.push_back(c);
    }
    std::sort(candidates_.begin(), candidates_.end());
    for (const Candidate& c : candidates_) {
      const CollapseRefusal r = engine_.collapse(v, c.u, PlaneFaceRule::kKeepKeptPlaneFaces);
      count(r, stats_, reasons);
      if (r == CollapseRefusal::kNone) return true;
      geometric = geometric || r == CollapseRefusal::kIntersection;
    }
    // (The flips a refused collapse leaves done are changes of v: the next call runs.)
    tried = geometric ? 0 : start + 1;
    return false;
  }

  /// Removes every intermediate vertex, or returns kUnreachable naming the first one left.
  /// `reverse`: visit the vertices of one rank in decreasing index.
  Status run(int order) {
    order_ = order;
    const bool reverse = order == 1;
    std::vector<uint32_t> pending;
    for (uint32_t v = 0; v < engine_.vertexCount(); ++v) {
      const uint32_t p = engine_.plane(v);
      if (p > slab_.bottom_plane && p < slab_.top_plane && engine_.used(v)) pending.push_back(v);
    }
    if (reverse) std::reverse(pending.begin(), pending.end());
    // Nearest to a kept plane first, so that the next ranks find kept-plane neighbours.
    std::stable_sort(pending.begin(), pending.end(),
                     [&](uint32_t a, uint32_t b) { return rank(a) < rank(b); });
    // Vertical collapses first: on Kuhn columns they never invert a tet (every tet keeps one
    // vertical edge, and moving a vertex along z keeps the volume or grows it), so the general
    // collapses are left for the staircase parts where no vertical one applies.
    // Sharp features: a vertex on two sharp edges moves along one of them and a sharp corner or
    // sharp edge end waits, until no pass makes progress; then one relaxed pass lets a waiting
    // vertex go, and strict passes resume. When even the relaxed pass is stuck, the fallbacks
    // (carving, filling) change the mesh next to a stuck vertex and the passes start again.
    bool vertical = true, relaxed = false;
    std::vector<uint32_t> next;
    while (!pending.empty()) {
      bool progress = false;
      next.clear();
      for (uint32_t v : pending) {
        if (!engine_.used(v)) continue;  // vanished with a carved star (counted there)
        const size_t sharp = engine_.sharpNeighbours(v).size();
        if (!relaxed && (sharp == 1 || sharp >= 3)) {
          next.push_back(v);
          continue;
        }
        if (remove(v, !relaxed && sharp == 2, vertical, nullptr)) {
          ++stats_.intermediate_removed;
          progress = true;
          if (relaxed && sharp != 0) relaxed = false;
        } else {
          next.push_back(v);
        }
      }
      pending.swap(next);
      if (pending.empty()) break;
      if (progress) {
        vertical = true;
        relaxed = false;
        continue;
      }
      if (vertical) {
        vertical = false;
        continue;
      }
      if (!relaxed) {
        relaxed = true;
        continue;
      }
      if (fallback(pending)) {
        pending.erase(std::remove_if(pending.begin(), pending.end(),
                                     [&](uint32_t v) { return !engine_.used(v); }),
                      pending.end());
        vertical = true;
        relaxed = false;
        continue;
      }
      break;
    }
    const size_t left = pending.size();
    if (pending.empty()) return Status::ok();
    std::map<uint32_t, size_t> stuck;  // plane -> vertices left on it
    for (uint32_t v : pending) ++stuck[engine_.plane(v)];
    const double middle = 0.5 * double(slab_.bottom_plane + slab_.top_plane);
    size_t best = 0, best_n = 0;
    for (const auto& [plane, n] : stuck)
      if (n > best_n ||
          (n == best_n && std::abs(double(plane) - middle) < std::abs(double(best) - middle))) {
        best = plane;
        best_n = n;
      }
    stats_.stuck_plane = best;
    stats_.stuck_planes.clear();
    for (const auto& entry : stuck) stats_.stuck_planes.push_back(entry.first);
    // Nothing works: report the first vertex left and why its collapses are refused.
    const uint32_t v = pending.front();
    Reasons reasons;
    SurfaceSimplificationStats ignored;
    std::swap(ignored, stats_);
    remove(v, false, false, &reasons);  // fails again: it only collects the reasons
    std::swap(ignored, stats_);
    engine_.neighbours(v, neighbours_);
    const detail::CarveRefusal refusal = engine_.carve(v, true, nullptr, false);
    // A carve that would be valid was not taken: the slab ran out of fallback rounds, or the
    // carve would pass the bound on carved plane area.
    const std::string carve =
        refusal == detail::CarveRefusal::kNone && rounds_exhausted_
            ? "not carved: the slab used its " + std::to_string(kMaxFallbackRounds) +
                  " fallback rounds"
            : carveRefusalText(refusal);
    return Status(StatusCode::kUnreachable,
                  slabName(slab_) + ": cannot remove intermediate " + vertexName(slab_, v) +
                      " (" + (engine_.isBoundary(v) ? "boundary" : "interior") + ", " +
                      std::to_string(neighbours_.size()) + " neighbours, " +
                      std::to_string(engine_.sharpNeighbours(v).size()) +
                      " sharp edges): " + reasons.text() + (carve.empty() ? "" : "; ") + carve +
                      "; " + std::to_string(left) +
                      " intermediate vertices left");
  }

  /// The tets of star(v) that block the collapse v -> u: renamed, they would be flat or
  /// inverted (exact orient3d).
  void blockers(uint32_t v, uint32_t u, std::vector<uint32_t>& out) {
    out.clear();
    for (uint32_t t : engine_.star(v)) {
      const uint32_t* q = engine_.tet(t);
      if (q[0] == u || q[1] == u || q[2] == u || q[3] == u) continue;
      const double* p[4];
      for (int k = 0; k < 4; ++k) p[k] = engine_.pos(q[k] == v ? u : q[k]);
      if (orient3d(p[0], p[1], p[2], p[3]) <= 0) out.push_back(t);
    }
  }

  /// (x, y) area of the kept-plane faces of a set of tets (the plane area carving it removes).
  double planeArea(const std::vector<uint32_t>& tets) const {
    static constexpr int kFace[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
    double area = 0;
    for (uint32_t t : tets) {
      const uint32_t* q = engine_.tet(t);
      for (const auto& f : kFace) {
        const uint32_t a = q[f[0]], b = q[f[1]], c = q[f[2]];
        const uint32_t p = engine_.plane(a);
        if (engine_.plane(b) != p || engine_.plane(c) != p) continue;
        if (p != slab_.bottom_plane && p != slab_.top_plane) continue;
        const double *pa = engine_.pos(a), *pb = engine_.pos(b), *pc = engine_.pos(c);
        area += 0.5 * std::abs((pb[0] - pa[0]) * (pc[1] - pa[1]) - (pc[0] - pa[0]) * (pb[1] - pa[1]));
      }
    }
    return area;
  }

  void countCarve(const detail::CarveResult& carved) {
    ++stats_.carved_stars;
    stats_.carved_tets += carved.tets;
    stats_.carved_bottom_area += carved.bottom_area;
    stats_.carved_top_area += carved.top_area;
    for (uint32_t w : carved.vanished) {
      const uint32_t p = engine_.plane(w);
      if (p > slab_.bottom_plane && p < slab_.top_plane) {
        ++stats_.carved_removed;
        ++stats_.intermediate_removed;
      }
    }
  }

  /// One carving candidate: a set of tets next to stuck vertex v (its star, or the tets that
  /// block its collapse into u, which is then tried at once).
  struct CarveOption {
    double area;
    size_t size;
    uint32_t v, u;  ///< u == v: the whole star
    std::vector<uint32_t> tets;
  };

  /// The carving candidates of v: its star, then the blockers of each neighbour, fewest first.
  /// They depend on v's star only (and on which of its tets were filled, a change of v too):
  /// kept from the last call while v has not changed.
  void carveOptions(uint32_t v, std::vector<CarveOption>& out) {
    Memo& m = memo(v);
    if (m.options_at != 0 && engine_.changedAt(v) <= m.options_at - 1) {
      out = m.options;
      return;
    }
    m.options_at = engine_.stamp() + 1;
    computeCarveOptions(v, m.options);
    out = m.options;
  }
  void computeCarveOptions(uint32_t v, std::vector<CarveOption>& out) {
    out.clear();
    if (!engine_.isBoundary(v)) return;
    auto filled = [&](const std::vector<uint32_t>& tets) {
      for (uint32_t t : tets)
        if (std::find(filled_.begin(), filled_.end(), t) != filled_.end()) return true;
      return false;
    };
    if (!filled(engine_.star(v))) out.push_back({0, 0, v, v, engine_.star(v)});
    engine_.neighbours(v, neighbours_);
    const std::vector<uint32_t> nb = neighbours_;
    std::vector<uint32_t> b;
    for (uint32_t u : nb) {
      blockers(v, u, b);
      if (!b.empty() && !filled(b)) out.push_back({0, 0, v, u, b});
    }
    if (out.empty()) return;
    for (CarveOption& o : out) {
      o.area = planeArea(o.tets);
      o.size = o.tets.size();
    }
    const bool star_first = out.front().u == v;
    std::stable_sort(out.begin() + (star_first ? 1 : 0), out.end(),
                     [](const CarveOption& x, const CarveOption& y) {
      return std::tie(x.area, x.size, x.u) < std::tie(y.area, y.size, y.u);
    });
  }

  /// Carves one option; for a blocker set, tries the collapse it unblocks.
  bool applyCarve(const CarveOption& o, bool allow_plane_faces,
                  detail::CarveRefusal* refusal = nullptr) {
    detail::CarveResult carved;
    const detail::CarveRefusal r = engine_.carveTets(o.tets, allow_plane_faces, &carved);
    if (refusal) *refusal = r;
    if (r != detail::CarveRefusal::kNone) {
      ++stats_.rejected_carve;
      return false;
    }
    countCarve(carved);
    if (o.u != o.v && engine_.used(o.v)) {
      const CollapseRefusal c = engine_.collapse(o.v, o.u, PlaneFaceRule::kKeepKeptPlaneFaces);
      count(c, stats_, nullptr);
      if (c == CollapseRefusal::kNone) ++stats_.intermediate_removed;
    }
    return true;
  }

  /// No collapse of any vertex in `pending` is valid. Carves, keeping the kept-plane faces: for
  /// each stuck boundary vertex its whole star, else the tets blocking its collapse into a
  /// neighbour (then the collapse), retrying its collapses first once something changed. If
  /// none is valid, the one carve that removes the least kept-plane area; then filling next to a
  /// stuck vertex. True when the mesh changed.
  bool fallback(const std::vector<uint32_t>& pending) {
    // Bounded work: a slab needing more rounds is left to the caller (kUnreachable: it splits
    // the slab), and the least-area search looks at the first vertices left only.
    if (++fallback_rounds_ > kMaxFallbackRounds) {
      rounds_exhausted_ = true;
      return false;
    }
    // Flips first: they change no geometry.
    bool unblocked = false;
    for (uint32_t v : pending)
      if (engine_.used(v) && !engine_.isBoundary(v) && unblockByFlips(v)) unblocked = true;
    if (unblocked) return true;
    std::vector<CarveOption> options;
    // The options of the first vertices, kept for the least-area search below: when no carve
    // of the first loop was taken, the mesh is as it was and they are the same.
    std::vector<CarveOption> all;
    size_t looked = 0;
    bool changed = false;
    for (uint32_t v : pending) {
      if (!engine_.used(v)) continue;
      if (changed && remove(v, false, false, nullptr)) {
        ++stats_.intermediate_removed;
        continue;
      }
      carveOptions(v, options);
      // The carves that keep the kept-plane faces: their tets lie in star(v), and every rule
      // but the intersection test and the part's plane faces reads only the stars of v and its
      // neighbours. Skipped, like remove(), while they were refused for such reasons and
      // nothing around v has changed.
      uint64_t& refused = memo(v).carves_refused;
      if (refused == 0 || !unchangedSince(v, refused - 1)) {
        const uint64_t start = engine_.stamp();
        bool local = true;  // every refusal read only the stars around v
        for (const CarveOption& o : options) {
          if (o.area != 0) continue;
          detail::CarveRefusal r = detail::CarveRefusal::kNone;
          if (applyCarve(o, false, &r)) {
            changed = true;
            break;
          }
          local = local && r != detail::CarveRefusal::kIntersection &&
                  r != detail::CarveRefusal::kPlaneRegion;
        }
        refused = !changed && local ? start + 1 : 0;
      }
      if (!changed && ++looked <= kMaxAreaSearch)
        for (CarveOption& o : options)
          if (o.area > 0) all.push_back(std::move(o));
    }
    if (changed) return true;
    std::stable_sort(all.begin(), all.end(), [](const CarveOption& x, const CarveOption& y) {
      return std::tie(x.area, x.size) < std::tie(y.area, y.size);
    });
    for (const CarveOption& o : all) {
      const double carved = stats_.carved_bottom_area + stats_.carved_top_area;
      if (carved + o.area > kMaxCarvedAreaFraction * region_area_) break;  // sorted by area
      if (applyCarve(o, true)) return true;
    }
    // Filling adds a tet, so it is bounded: at most one fill per vertex left at the first
    // stagnation (plus a few), and a filled tet is never carved again.
    if (fills_left_ == SIZE_MAX) fills_left_ = pending.size() + 8;
    if (fills_left_ > 0)
      for (uint32_t v : pending) {
        if (!engine_.used(v)) continue;
        const uint32_t t = engine_.fill(v);
        if (t != TetCollapser::kNoTet) {
          filled_.push_back(t);
          --fills_left_;
          ++stats_.filled_tets;
          return true;
        }
      }
    // Last: flips around the stuck boundary vertices (they change no geometry, but they
    // reshape the stars the carving and filling above work on, so they come after them).
    for (uint32_t v : pending)
      if (engine_.used(v) && engine_.isBoundary(v) && unblockByFlips(v)) return true;
    return false;
  }

  /// Removes interior edges of stuck vertex v by flips (TetCollapser::removeInteriorEdge),
  /// those with the fewest tets around first, retrying v's collapses after each. True when v
  /// was removed.
  bool unblockByFlips(uint32_t v) {
    std::vector<std::pair<size_t, uint32_t>> edges;
    std::vector<uint32_t> ring_tets, ring;
    for (int round = 0; round < kMaxUnblockEdges; ++round) {
      engine_.neighbours(v, neighbours_);
      edges.clear();
      for (uint32_t w : neighbours_)
        if (engine_.edgeRing(v, w, ring_tets, ring)) edges.push_back({ring.size(), w});
      std::sort(edges.begin(), edges.end());
      bool flipped = false;
      for (const auto& [size, w] : edges)
        if (engine_.removeInteriorEdge(v, w, kMaxEdgeFlips)) {
          flipped = true;
          break;
        }
      if (!flipped) return false;
      ++stats_.unblock_edges;
      if (remove(v, false, false, nullptr)) {
        ++stats_.unblocked;
        ++stats_.intermediate_removed;
        return true;
      }
    }
    return false;
  }

  /// The area of the slab's plane regions at the start (bottom + top), which bounds carving.
  void setRegionArea(double area) { region_area_ = area; }

 private:
  /// What the last calls for one vertex found, to skip calls that would find it again. Each
  /// stamp is 1 + TetCollapser::stamp() when that call started (0: none kept).
  struct Memo {
    /// remove() that failed, by variant: 2 * sharp_only + vertical_only.
    std::array<uint64_t, 4> tried{};
    uint64_t options_at = 0;  ///< carveOptions, with its result
    std::vector<CarveOption> options;
    uint64_t carves_refused = 0;  ///< the star-local carves of fallback(), all refused
  };
  Memo& memo(uint32_t v) {
    if (memo_.size() != engine_.vertexCount()) memo_.resize(engine_.vertexCount());
    return memo_[v];
  }
  /// Neither v nor a neighbour changed after stamp `since`.
  bool unchangedSince(uint32_t v, uint64_t since) {
    if (engine_.changedAt(v) > since) return false;
    engine_.neighbours(v, around_);
    return unchangedSince(v, around_, since);
  }
  /// The same with v's neighbours given.
  bool unchangedSince(uint32_t v, const std::vector<uint32_t>& neighbours, uint64_t since) const {
    if (engine_.changedAt(v) > since) return false;
    for (uint32_t w : neighbours)
      if (engine_.changedAt(w) > since) return false;
    return true;
  }

  const SlabMesh& slab_;
  TetCollapser& engine_;
  SurfaceSimplificationStats& stats_;
  double tolerance_ = 1e-12;
  size_t fills_left_ = SIZE_MAX;
  size_t fallback_rounds_ = 0;
  bool rounds_exhausted_ = false;  ///< fallback() refused: kMaxFallbackRounds were taken
  double region_area_ = 0;
  int order_ = 0;
  std::vector<uint32_t> filled_;  ///< tets added by filling (never carved)
  std::vector<Memo> memo_;
  std::vector<uint32_t> around_;
  std::vector<uint32_t> neighbours_;
  std::vector<Candidate> candidates_;
};

/// Checks that every used vertex of a simplified slab lies on one of its two planes.
Status requireTwoPlanes(const SlabMesh& slab, const char* what) {
  for (size_t v = 0; v < slab.vertexCount(); ++v)
    if (slab.vertex_plane[v] != slab.bottom_plane && slab.vertex_plane[v] != slab.top_plane)
      return Status(StatusCode::kInvalidArgument,
                    std::string(what) + ": " + slabName(slab) + " still has intermediate " +
                        vertexName(slab, uint32_t(v)) + " (run removeIntermediateVertices first)");
  return Status::ok();
}

}  // namespace

Status removeIntermediateVertices(SlabMesh& slab, const SurfaceSimplificationOptions& options,
                                  SurfaceSimplificationStats* stats) {
  const double start = now();
  SurfaceSimplificationStats local;
  if (!(options.sharp_angle_deg >= 0) || !std::isfinite(options.sharp_angle_deg))
    return Status(StatusCode::kInvalidArgument,
                  "sharp_angle_deg must be finite and >= 0, got " + number(options.sharp_angle_deg));
  // Greedy collapses can paint themselves into a corner that even the fallbacks cannot leave;
  // then a second attempt starts again from the input, visiting the vertices in the reverse
  // order. Refusals of a failed attempt were real work and are summed; the rest is the last one.
  const double region_area = regionArea(slab);
  Status status;
  if (options.visiting_orders < 1 || options.visiting_orders > 4)
    return Status(StatusCode::kInvalidArgument,
                  "visiting_orders must be 1 .. 4, got " + std::to_string(options.visiting_orders));
  for (int attempt = 0; attempt < options.visiting_orders; ++attempt) {
    SurfaceSimplificationStats one;
    TetCollapser engine;
    Status built = engine.build(slab);
    if (!built) return built.withContext(slabName(slab));
    for (uint32_t v = 0; v < engine.vertexCount(); ++v) {
      const uint32_t p = engine.plane(v);
      if (p > slab.bottom_plane && p < slab.top_plane && engine.used(v)) ++one.intermediate_vertices;
    }
    status = dropOneSidedParts(slab, engine, one);
    if (status) status = engine.prepare(options.sharp_angle_deg).withContext(slabName(slab));
    if (!status) {  // not a matter of collapse order
      local = one;
      break;
    }
    one.sharp_edges = engine.sharpEdgeCount();
    engine.setRefuseDeadEnds(true);
    IntermediateRemover remover(slab, engine, one);
    remover.setRegionArea(region_area);
    status = remover.run(attempt);
    one.rejected_link += local.rejected_link;
    one.rejected_orientation += local.rejected_orientation;
    one.rejected_plane_face += local.rejected_plane_face;
    one.rejected_intersection += local.rejected_intersection;
    one.rejected_dead_end += local.rejected_dead_end;
    one.rejected_carve += local.rejected_carve;
    one.retries = local.retries + (attempt > 0 ? 1 : 0);
    local = one;
    if (status) {
      engine.writeBack(slab);
      status = snapPlanes(slab);
      break;
    }
  }
  local.seconds = now() - start;
  addStats(stats, local);
  return status;
}

Status thinSlabContours(SlabMesh& slab, const std::vector<uint32_t>& keep_bottom,
                        const std::vector<uint32_t>& keep_top, SurfaceSimplificationStats* stats) {
  const double start = now();
  SurfaceSimplificationStats local;
  TETLOD_RETURN_IF_ERROR(requireTwoPlanes(slab, "thinSlabContours"));
  TetCollapser engine;
  TETLOD_RETURN_IF_ERROR(engine.build(slab).withContext(slabName(slab)));
  TETLOD_RETURN_IF_ERROR(engine.prepare(0).withContext(slabName(slab)));
  std::vector<uint32_t> kb = keep_bottom, kt = keep_top;
  std::sort(kb.begin(), kb.end());
  std::sort(kt.begin(), kt.end());
  std::vector<uint32_t> nb;
  // Candidates: contour vertices not kept by the thinning and not locked, by their in-plane
  // distance to the segment joining their contour neighbours (smallest first).
  std::vector<std::pair<double, uint32_t>> order;
  for (uint32_t v = 0; v < engine.vertexCount(); ++v) {
    if (!engine.used(v)) continue;
    const std::vector<uint32_t>& keep = engine.plane(v) == slab.bottom_plane ? kb : kt;
    const uint32_t input = slab.input_vertex[v];
    if (input != kNoInputVertex && std::binary_search(keep.begin(), keep.end(), input)) continue;
    engine.contourNeighbours(v, nb);
    if (nb.empty()) continue;
    if ((slab.vertex_flags[v] & (kSlabVertexLocked | kSlabVertexCore)) || nb.size() != 2) {
      ++local.contour_kept;  // locked, a pinch or a meeting of contours: never removed
      continue;
    }
    const double *a = engine.pos(nb[0]), *b = engine.pos(nb[1]), *p = engine.pos(v);
    const double dx = b[0] - a[0], dy = b[1] - a[1];
    const double len = std::hypot(dx, dy);
    const double d = len > 0 ? std::abs(dx * (p[1] - a[1]) - dy * (p[0] - a[0])) / len
                             : std::hypot(p[0] - a[0], p[1] - a[1]);
    order.push_back({d, v});
  }
  std::sort(order.begin(), order.end());
  std::vector<uint32_t> pending;
  for (const auto& o : order) pending.push_back(o.second);
  std::vector<uint32_t> next;
  bool progress = true;
  while (progress && !pending.empty()) {
    progress = false;
    next.clear();
    for (uint32_t v : pending) {
      engine.contourNeighbours(v, nb);
      bool done = false;
      if (nb.size() == 2) {
        const double e0 = engine.quadricError(v, nb[0]), e1 = engine.quadricError(v, nb[1]);
        const uint32_t first = e1 < e0 ? nb[1] : nb[0], second = e1 < e0 ? nb[0] : nb[1];
        for (uint32_t u : {first, second}) {
          if (engine.leavesRidge(u, u == first ? second : first)) continue;
          const CollapseRefusal r = engine.collapse(v, u, PlaneFaceRule::kInPlane);
          count(r, local, nullptr);
          if (r == CollapseRefusal::kNone) {
            done = true;
            break;
          }
        }
      }
      if (done) {
        ++local.contour_removed;
        progress = true;
      } else {
        next.push_back(v);
      }
    }
    pending.swap(next);
  }
  local.contour_kept += pending.size();
  engine.writeBack(slab);
  local.seconds = now() - start;
  addStats(stats, local);
  return Status::ok();
}

Status coarsenSlabInterior(SlabMesh& slab, size_t target_tets, SurfaceSimplificationStats* stats) {
  constexpr double kFloorDeg = 5.0;
  const double start = now();
  SurfaceSimplificationStats local;
  TETLOD_RETURN_IF_ERROR(requireTwoPlanes(slab, "coarsenSlabInterior"));
  TetCollapser engine;
  TETLOD_RETURN_IF_ERROR(engine.build(slab).withContext(slabName(slab)));
  TETLOD_RETURN_IF_ERROR(engine.prepare(0).withContext(slabName(slab)));
  const size_t n = engine.vertexCount();
  // Eligible: unflagged plane vertices off every contour (all their boundary faces on their
  // plane). That stays true while only such vertices are collapsed in the plane.
  std::vector<uint8_t> eligible(n, 0);
  std::vector<Tri> faces;
  std::vector<uint32_t> nb;
  for (uint32_t v = 0; v < n; ++v) {
    if (!engine.used(v) || slab.vertex_flags[v] != 0) continue;
    engine.contourNeighbours(v, nb);
    if (!nb.empty()) continue;
    engine.boundaryFaces(v, faces);
    if (!faces.empty()) eligible[v] = 1;
  }
  using Entry = std::tuple<double, uint32_t, uint32_t>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> heap;
  auto length2 = [&](uint32_t a, uint32_t b) {
    const double *p = engine.pos(a), *q = engine.pos(b);
    return (p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]);
  };
  auto pushEdges = [&](uint32_t v) {
    engine.neighbours(v, nb);
    for (uint32_t w : nb) {
      if (engine.plane(w) != engine.plane(v)) continue;
      if (eligible[v]) heap.push({length2(v, w), v, w});
      if (eligible[w]) heap.push({length2(v, w), w, v});
    }
  };
  bool changed = true;
  while (engine.tetCount() > target_tets && changed) {
    changed = false;
    for (uint32_t v = 0; v < n; ++v)
      if (eligible[v] && engine.used(v)) {
        engine.neighbours(v, nb);
        for (uint32_t w : nb)
          if (engine.plane(w) == engine.plane(v)) heap.push({length2(v, w), v, w});
      }
    while (!heap.empty() && engine.tetCount() > target_tets) {
      const auto [len, v, u] = heap.top();
      heap.pop();
      (void)len;
      if (!engine.used(v) || !engine.used(u)) continue;
      // Quality: no tet of the result below min(the star's worst now, kFloorDeg), so that the
      // coarsening does not make slivers the quality pass cannot remove.
      {
        auto onEdge = [&](const uint32_t* q) {  // the tet vanishes
          return q[0] == u || q[1] == u || q[2] == u || q[3] == u;
        };
        bool edge = false;
        for (uint32_t t : engine.star(v)) edge = edge || onEdge(engine.tet(t));
        if (!edge) continue;  // a stale entry: (v, u) is no longer an edge
        double before = 180;
        for (uint32_t t : engine.star(v)) {
          const uint32_t* q = engine.tet(t);
          before = std::min(before, detail::minDihedralDeg(engine.pos(q[0]), engine.pos(q[1]),
                                                           engine.pos(q[2]), engine.pos(q[3])));
        }
        // Refused at the first tet of the result below the bar.
        const double bar = std::min(before, kFloorDeg);
        bool worse = false;
        for (uint32_t t : engine.star(v)) {
          const uint32_t* q = engine.tet(t);
          if (onEdge(q)) continue;
          const double* p[4];
          for (int k = 0; k < 4; ++k) p[k] = engine.pos(q[k] == v ? u : q[k]);
          if (detail::minDihedralDeg(p[0], p[1], p[2], p[3]) < bar) {
            worse = true;
            break;
          }
        }
        if (worse) {
          ++local.rejected_quality;
          continue;
        }
      }
      const CollapseRefusal r = engine.collapse(v, u, PlaneFaceRule::kInPlane);
      if (r == CollapseRefusal::kNotEdge) continue;
      count(r, local, nullptr);
      if (r != CollapseRefusal::kNone) continue;
      ++local.interior_removed;
      changed = true;
      pushEdges(u);
    }
    while (!heap.empty()) heap.pop();
  }
  engine.writeBack(slab);
  local.seconds = now() - start;
  addStats(stats, local);
  return Status::ok();
}

}  // namespace tetlod::lod
