// Surface simplification of a slab (Hong, Yan, Shi 2000, section 3.2, Fig. 4-5) as half-edge
// collapses on the slab's tets (tet_collapse.h): the intermediate-plane vertices are collapsed
// into neighbours until every vertex lies on the slab's two kept planes; the same engine thins
// the contours on the kept planes and coarsens the plane regions (fallback of hole filling).
#include "tetlod/lod/surface_simplification.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <queue>
#include <sstream>
#include <tuple>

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
  return "slab " + std::to_string(slab.slab_index) + " (planes " +
         std::to_string(slab.bottom_plane) + " .. " + std::to_string(slab.top_plane) + ")";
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
  out->dropped_tets += s.dropped_tets;
  out->contour_removed += s.contour_removed;
  out->contour_kept += s.contour_kept;
  out->interior_removed += s.interior_removed;
  out->rejected_link += s.rejected_link;
  out->rejected_orientation += s.rejected_orientation;
  out->rejected_plane_face += s.rejected_plane_face;
  out->rejected_intersection += s.rejected_intersection;
  out->rejected_dead_end += s.rejected_dead_end;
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

/// One way of ordering the collapses; removeIntermediateVertices tries them in turn.
struct Strategy {
  bool reverse = false;        ///< visit vertices in decreasing index within a plane rank
  bool vertical_first = true;  ///< passes of vertical collapses only before general ones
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

  uint32_t rank(uint32_t v) const {
    const uint32_t p = engine_.plane(v);
    return uint32_t(std::min(p - slab_.bottom_plane, slab_.top_plane - p));
  }

  /// Tries the collapses of v in order of preference; true when one was done. `sharp_only`:
  /// only along v's sharp edges; `vertical_only`: only into a vertex with the same (x, y).
  bool remove(uint32_t v, bool sharp_only, bool vertical_only, Reasons* reasons) {
    engine_.neighbours(v, neighbours_);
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
    }
    return false;
  }

  /// Removes every intermediate vertex, or returns kUnreachable naming the first one left
  /// (`left` receives how many are left).
  Status run(const Strategy& strategy, const std::vector<uint32_t>& first,
             std::vector<uint32_t>& left_vertices) {
    std::vector<uint32_t> pending;
    for (uint32_t v = 0; v < engine_.vertexCount(); ++v) {
      const uint32_t p = engine_.plane(v);
      if (p > slab_.bottom_plane && p < slab_.top_plane && engine_.used(v)) pending.push_back(v);
    }
    if (strategy.reverse) std::reverse(pending.begin(), pending.end());
    // Nearest to a kept plane first, so that the next ranks find kept-plane neighbours.
    std::stable_sort(pending.begin(), pending.end(),
                     [&](uint32_t a, uint32_t b) { return rank(a) < rank(b); });
    // Vertices a previous attempt got stuck on go first, while their stars are still regular.
    std::stable_partition(pending.begin(), pending.end(), [&](uint32_t v) {
      return std::binary_search(first.begin(), first.end(), v);
    });
    // Vertical collapses first: on Kuhn columns they never invert a tet (every tet keeps one
    // vertical edge, and moving a vertex along z keeps the volume or grows it), so the general
    // collapses are left for the staircase parts where no vertical one applies.
    // Sharp features: a vertex on two sharp edges moves along one of them and a sharp corner or
    // sharp edge end waits, until no pass makes progress; then one relaxed pass lets a waiting
    // vertex go, and strict passes resume.
    bool vertical = strategy.vertical_first, relaxed = false;
    std::vector<uint32_t> next;
    while (!pending.empty()) {
      bool progress = false;
      next.clear();
      for (uint32_t v : pending) {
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
        vertical = strategy.vertical_first;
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
      break;
    }
    left_vertices = pending;
    const size_t left = pending.size();
    if (pending.empty()) return Status::ok();
    // Nothing works: report the first vertex left and why its collapses are refused.
    const uint32_t v = pending.front();
    Reasons reasons;
    SurfaceSimplificationStats ignored;
    std::swap(ignored, stats_);
    remove(v, false, false, &reasons);  // fails again: it only collects the reasons
    std::swap(ignored, stats_);
    engine_.neighbours(v, neighbours_);
    return Status(StatusCode::kUnreachable,
                  slabName(slab_) + ": cannot remove intermediate " + vertexName(slab_, v) +
                      " (" + (engine_.isBoundary(v) ? "boundary" : "interior") + ", " +
                      std::to_string(neighbours_.size()) + " neighbours, " +
                      std::to_string(engine_.sharpNeighbours(v).size()) +
                      " sharp edges): " + reasons.text() + "; " + std::to_string(left) +
                      " intermediate vertices left");
  }

 private:
  const SlabMesh& slab_;
  TetCollapser& engine_;
  SurfaceSimplificationStats& stats_;
  double tolerance_ = 1e-12;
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

/// The contour neighbours of a kept-plane vertex v: the x with one boundary face v-x on v's
/// plane and one off it.
void contourNeighbours(TetCollapser& engine, uint32_t v, std::vector<Tri>& faces,
                       std::vector<std::pair<uint32_t, int>>& scratch, std::vector<uint32_t>& out) {
  out.clear();
  engine.boundaryFaces(v, faces);
  scratch.clear();
  const uint32_t p = engine.plane(v);
  for (const Tri& f : faces) {
    const bool on = engine.plane(f[0]) == p && engine.plane(f[1]) == p && engine.plane(f[2]) == p;
    for (uint32_t x : f)
      if (x != v) scratch.push_back({x, on ? 1 : 2});
  }
  std::sort(scratch.begin(), scratch.end());
  for (size_t i = 0; i < scratch.size();) {
    size_t j = i;
    int mask = 0;
    while (j < scratch.size() && scratch[j].first == scratch[i].first) mask |= scratch[j++].second;
    if (mask == 3) out.push_back(scratch[i].first);
    i = j;
  }
}

}  // namespace

Status removeIntermediateVertices(SlabMesh& slab, const SurfaceSimplificationOptions& options,
                                  SurfaceSimplificationStats* stats) {
  const double start = now();
  SurfaceSimplificationStats local;
  if (!(options.sharp_angle_deg >= 0) || !std::isfinite(options.sharp_angle_deg))
    return Status(StatusCode::kInvalidArgument,
                  "sharp_angle_deg must be finite and >= 0, got " + number(options.sharp_angle_deg));
  // Greedy collapses can paint themselves into a corner (a last vertex whose every collapse
  // inverts a tet); each attempt starts again from the input slab with the vertices earlier
  // attempts got stuck on moved to the front, alternating the visiting order; the first
  // success wins.
  constexpr int kAttempts = 3;
  Status status;
  size_t best_left = SIZE_MAX;
  std::vector<uint32_t> first, left_vertices;
  for (int a = 0; a < kAttempts; ++a) {
    Strategy strategy;
    strategy.reverse = (a % 2) == 1;
    strategy.vertical_first = a != kAttempts - 1;
    SurfaceSimplificationStats attempt;
    TetCollapser engine;
    Status built = engine.build(slab);
    if (!built) return built.withContext(slabName(slab));
    for (uint32_t v = 0; v < engine.vertexCount(); ++v) {
      const uint32_t p = engine.plane(v);
      if (p > slab.bottom_plane && p < slab.top_plane && engine.used(v))
        ++attempt.intermediate_vertices;
    }
    Status s = dropOneSidedParts(slab, engine, attempt);
    if (s) s = engine.prepare(options.sharp_angle_deg).withContext(slabName(slab));
    if (!s) {  // not a matter of collapse order
      status = s;
      local = attempt;
      break;
    }
    attempt.sharp_edges = engine.sharpEdgeCount();
    engine.setRefuseDeadEnds(true);
    IntermediateRemover remover(slab, engine, attempt);
    s = remover.run(strategy, first, left_vertices);
    const size_t left = left_vertices.size();
    // Refusals of failed attempts were real work: they are summed; the rest is the last attempt.
    attempt.rejected_link += local.rejected_link;
    attempt.rejected_orientation += local.rejected_orientation;
    attempt.rejected_plane_face += local.rejected_plane_face;
    attempt.rejected_intersection += local.rejected_intersection;
    attempt.rejected_dead_end += local.rejected_dead_end;
    local = attempt;
    if (s) {
      engine.writeBack(slab);
      status = snapPlanes(slab);
      break;
    }
    if (left < best_left) {
      best_left = left;
      status = s;
    }
    first.insert(first.end(), left_vertices.begin(), left_vertices.end());
    std::sort(first.begin(), first.end());
    first.erase(std::unique(first.begin(), first.end()), first.end());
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
  std::vector<Tri> faces;
  std::vector<std::pair<uint32_t, int>> scratch;
  std::vector<uint32_t> nb;
  // Candidates: contour vertices not kept by the thinning and not locked, by their in-plane
  // distance to the segment joining their contour neighbours (smallest first).
  std::vector<std::pair<double, uint32_t>> order;
  for (uint32_t v = 0; v < engine.vertexCount(); ++v) {
    if (!engine.used(v)) continue;
    const std::vector<uint32_t>& keep = engine.plane(v) == slab.bottom_plane ? kb : kt;
    const uint32_t input = slab.input_vertex[v];
    if (input != kNoInputVertex && std::binary_search(keep.begin(), keep.end(), input)) continue;
    contourNeighbours(engine, v, faces, scratch, nb);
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
      contourNeighbours(engine, v, faces, scratch, nb);
      bool done = false;
      if (nb.size() == 2) {
        const double e0 = engine.quadricError(v, nb[0]), e1 = engine.quadricError(v, nb[1]);
        const uint32_t first = e1 < e0 ? nb[1] : nb[0], second = e1 < e0 ? nb[0] : nb[1];
        for (uint32_t u : {first, second}) {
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
  std::vector<std::pair<uint32_t, int>> scratch;
  std::vector<uint32_t> nb;
  for (uint32_t v = 0; v < n; ++v) {
    if (!engine.used(v) || slab.vertex_flags[v] != 0) continue;
    contourNeighbours(engine, v, faces, scratch, nb);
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
