// Constrained Delaunay triangulation of a planar straight-line graph (plane_triangulation.h).
//
// 1. Delaunay phase: points sorted lexicographically; the first non-collinear triple starts a
//    fan, then each point (lexicographically larger than every inserted one, hence strictly
//    outside their hull) is joined to the hull edges it sees, found by walking the hull from the
//    previous point. Each new edge facing the old hull is legalized by Lawson flips (flip only
//    when incircle > 0), and a final pass checks every edge once more.
// 2. Constraint phase (Anglada 1997): the triangles a segment crosses are found by walking from
//    its first endpoint; a crossed constraint or a point on the segment is an error. The cavity
//    is retriangulated as two pseudo-polygons, each by picking the apex with no chain vertex
//    strictly inside its circle (first in chain order on ties) and recursing.
// 3. Domain: regions of triangles connected across non-loop edges; a region is inside when its
//    triangles lie to the left of the loop edges bounding it.
#include "tetlod/lod/plane_triangulation.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <utility>

#include "tetlod/lod/predicates.h"

namespace tetlod::lod {

namespace {

constexpr int32_t kNone = -1;

struct Tri {
  uint32_t v[3];
  int32_t n[3];  ///< n[i]: the triangle across the edge opposite v[i], or kNone on the hull
};

uint64_t directedKey(uint32_t a, uint32_t b) {
  return (static_cast<uint64_t>(a) << 32) | b;
}
uint64_t edgeKey(uint32_t a, uint32_t b) {
  return a < b ? directedKey(a, b) : directedKey(b, a);
}

struct Constraint {
  uint32_t a, b;
  std::string name;
};

std::string coordinates(const std::array<double, 2>& p) {
  char text[64];
  std::snprintf(text, sizeof text, "(%.17g, %.17g)", p[0], p[1]);
  return text;
}

std::string pointName(uint32_t i, const std::array<double, 2>& p) {
  return "point " + std::to_string(i) + " " + coordinates(p);
}

class Cdt {
 public:
  explicit Cdt(const std::vector<std::array<double, 2>>& points)
      : p_(points),
        next_(points.size(), 0),
        prev_(points.size(), 0),
        hullTri_(points.size(), kNone),
        vtri_(points.size(), kNone) {}

  Status buildDelaunay(const std::vector<uint32_t>& order);
  Status insertConstraint(const std::vector<Constraint>& constraints, uint32_t ci);
  void indexVertices();
  const std::vector<Tri>& triangles() const { return t_; }
  bool isConstraint(uint32_t a, uint32_t b) const { return constraintOf_.count(edgeKey(a, b)) > 0; }

  size_t flips = 0;
  size_t inserted = 0;

 private:
  const double* P(uint32_t i) const { return p_[i].data(); }
  static int slotOf(const Tri& t, uint32_t x, uint32_t y) {  // edge x->y is opposite v[slot]
    for (int i = 0; i < 3; ++i) {
      if (t.v[(i + 1) % 3] == x && t.v[(i + 2) % 3] == y) return i;
    }
    return -1;
  }
  static int indexOf(const Tri& t, uint32_t v) {
    for (int i = 0; i < 3; ++i) {
      if (t.v[i] == v) return i;
    }
    return -1;
  }
  void replaceNeighbor(int32_t w, int32_t from, int32_t to) {
    for (int32_t& n : t_[w].n) {
      if (n == from) n = to;
    }
  }
  void flip(int32_t t, int i);
  void legalize();
  void link(const std::vector<int32_t>& tris, const std::unordered_map<uint64_t, int32_t>* outer);
  bool sameDirection(uint32_t a, uint32_t b, uint32_t v) const;  // v - a along b - a (collinear)
  void triangulatePseudo(uint32_t a, uint32_t b, const std::vector<uint32_t>& chain,
                         std::vector<std::array<uint32_t, 3>>& out) const;

  const std::vector<std::array<double, 2>>& p_;
  std::vector<Tri> t_;
  std::vector<uint32_t> next_, prev_;  ///< hull, counter-clockwise
  std::vector<int32_t> hullTri_;       ///< hullTri_[x]: the triangle holding hull edge x->next_[x]
  std::vector<int32_t> vtri_;          ///< a triangle holding each vertex (constraint phase)
  std::vector<std::pair<int32_t, int>> stack_;  ///< edges to legalize
  std::unordered_map<uint64_t, uint32_t> constraintOf_;
};

void Cdt::flip(int32_t t, int i) {
  const Tri T = t_[t];
  const int32_t u = T.n[i];
  const uint32_t p = T.v[i], q = T.v[(i + 1) % 3], r = T.v[(i + 2) % 3];
  const Tri U = t_[u];
  const int j = slotOf(U, r, q);
  const uint32_t s = U.v[j];
  const int32_t nPQ = T.n[(i + 2) % 3], nRP = T.n[(i + 1) % 3];
  const int32_t nQS = U.n[(j + 1) % 3], nSR = U.n[(j + 2) % 3];
  t_[t] = Tri{{p, q, s}, {nQS, u, nPQ}};
  t_[u] = Tri{{p, s, r}, {nSR, nRP, t}};
  if (nQS != kNone) replaceNeighbor(nQS, u, t); else hullTri_[q] = t;
  if (nRP != kNone) replaceNeighbor(nRP, t, u); else hullTri_[r] = u;
  if (nPQ == kNone) hullTri_[p] = t;
  if (nSR == kNone) hullTri_[s] = u;
  stack_.push_back({t, 0});
  stack_.push_back({t, 2});
  stack_.push_back({u, 0});
  stack_.push_back({u, 1});
  ++flips;
}

void Cdt::legalize() {
  while (!stack_.empty()) {
    const auto [t, i] = stack_.back();
    stack_.pop_back();
    const Tri& T = t_[t];
    const int32_t u = T.n[i];
    if (u == kNone) continue;
    const int j = slotOf(t_[u], T.v[(i + 2) % 3], T.v[(i + 1) % 3]);
    const uint32_t s = t_[u].v[j];
    if (incircle(P(T.v[0]), P(T.v[1]), P(T.v[2]), P(s)) > 0) flip(t, i);
  }
}

void Cdt::link(const std::vector<int32_t>& tris,
               const std::unordered_map<uint64_t, int32_t>* outer) {
  std::unordered_map<uint64_t, int32_t> own;
  for (int32_t t : tris) {
    for (int i = 0; i < 3; ++i) own[directedKey(t_[t].v[(i + 1) % 3], t_[t].v[(i + 2) % 3])] = t;
  }
  for (int32_t t : tris) {
    for (int i = 0; i < 3; ++i) {
      const uint32_t x = t_[t].v[(i + 1) % 3], y = t_[t].v[(i + 2) % 3];
      const auto it = own.find(directedKey(y, x));
      if (it != own.end()) {
        t_[t].n[i] = it->second;
        continue;
      }
      int32_t o = kNone;
      if (outer != nullptr) {
        const auto ot = outer->find(directedKey(x, y));
        assert(ot != outer->end());
        if (ot != outer->end()) o = ot->second;
      }
      t_[t].n[i] = o;
      if (o != kNone) {
        t_[o].n[slotOf(t_[o], y, x)] = t;
      } else {
        hullTri_[x] = t;
        if (outer == nullptr) {
          next_[x] = y;
          prev_[y] = x;
        }
      }
    }
  }
}

Status Cdt::buildDelaunay(const std::vector<uint32_t>& order) {
  const size_t n = order.size();
  size_t k = 2;
  while (k < n && orient2d(P(order[0]), P(order[1]), P(order[k])) == 0) ++k;
  if (k >= n) {
    return Status(StatusCode::kInvalidArgument,
                  "plane triangulation: fewer than 3 non-collinear points (" + std::to_string(n) +
                      " points, all on one line)");
  }
  const uint32_t apex = order[k];
  const bool ccw = orient2d(P(order[0]), P(order[1]), P(apex)) > 0;
  std::vector<int32_t> fan;
  for (size_t i = 0; i + 1 < k; ++i) {
    const uint32_t a = order[i], b = order[i + 1];
    fan.push_back(static_cast<int32_t>(t_.size()));
    t_.push_back(ccw ? Tri{{a, b, apex}, {kNone, kNone, kNone}}
                     : Tri{{b, a, apex}, {kNone, kNone, kNone}});
  }
  link(fan, nullptr);
  for (int32_t t : fan) {
    for (int i = 0; i < 3; ++i) stack_.push_back({t, i});
  }
  legalize();
  uint32_t last = apex;
  std::vector<uint32_t> chain;
  for (size_t m = k + 1; m < n; ++m) {
    const uint32_t p = order[m];
    uint32_t a = last;
    // The hull edges visible from p form one chain containing an edge at `last`.
    size_t guard = 0;
    while (orient2d(P(prev_[a]), P(a), P(p)) < 0 && guard++ < n) a = prev_[a];
    chain.assign(1, a);
    guard = 0;
    while (orient2d(P(chain.back()), P(next_[chain.back()]), P(p)) < 0 && guard++ < n) {
      chain.push_back(next_[chain.back()]);
    }
    if (chain.size() < 2 || guard > n) {
      return Status(StatusCode::kInternal,
                    "plane triangulation: no hull edge visible from " + pointName(p, p_[p]));
    }
    const int32_t first = static_cast<int32_t>(t_.size());
    const size_t edges = chain.size() - 1;
    for (size_t j = 0; j < edges; ++j) {
      const uint32_t x = chain[j], y = chain[j + 1];
      const int32_t tx = hullTri_[x];
      const int32_t id = first + static_cast<int32_t>(j);
      t_.push_back(Tri{{y, x, p},
                       {j == 0 ? kNone : id - 1, j + 1 == edges ? kNone : id + 1, tx}});
      t_[tx].n[slotOf(t_[tx], x, y)] = id;
      stack_.push_back({id, 2});
    }
    hullTri_[chain.front()] = first;
    hullTri_[p] = first + static_cast<int32_t>(edges) - 1;
    next_[chain.front()] = p;
    prev_[p] = chain.front();
    next_[p] = chain.back();
    prev_[chain.back()] = p;
    legalize();
    last = p;
  }
  for (int32_t t = 0; t < static_cast<int32_t>(t_.size()); ++t) {
    for (int i = 0; i < 3; ++i) stack_.push_back({t, i});
  }
  legalize();
  return Status::ok();
}

void Cdt::indexVertices() {
  for (int32_t t = 0; t < static_cast<int32_t>(t_.size()); ++t) {
    for (uint32_t v : t_[t].v) vtri_[v] = t;
  }
}

bool Cdt::sameDirection(uint32_t a, uint32_t b, uint32_t v) const {
  const int axis = p_[b][0] != p_[a][0] ? 0 : 1;
  return (p_[v][axis] > p_[a][axis]) == (p_[b][axis] > p_[a][axis]) &&
         p_[v][axis] != p_[a][axis];
}

void Cdt::triangulatePseudo(uint32_t a, uint32_t b, const std::vector<uint32_t>& chain,
                            std::vector<std::array<uint32_t, 3>>& out) const {
  struct Job {
    uint32_t a, b;
    size_t lo, hi;
  };
  std::vector<Job> jobs{{a, b, 0, chain.size()}};
  while (!jobs.empty()) {
    const Job job = jobs.back();
    jobs.pop_back();
    if (job.lo >= job.hi) continue;
    size_t c = job.lo;
    for (size_t k = job.lo + 1; k < job.hi; ++k) {
      if (incircle(P(job.a), P(job.b), P(chain[c]), P(chain[k])) > 0) c = k;
    }
    out.push_back({job.a, job.b, chain[c]});
    jobs.push_back({job.a, chain[c], job.lo, c});
    jobs.push_back({chain[c], job.b, c + 1, job.hi});
  }
}

Status Cdt::insertConstraint(const std::vector<Constraint>& constraints, uint32_t ci) {
  const Constraint& con = constraints[ci];
  const uint32_t a = con.a, b = con.b;
  const uint64_t key = edgeKey(a, b);
  if (constraintOf_.count(key) > 0) return Status::ok();
  auto onSegment = [&](uint32_t v) {
    return Status(StatusCode::kInvalidArgument, "plane triangulation: " + con.name +
                                                    " passes through " + pointName(v, p_[v]));
  };
  // Find the triangle at a whose opposite edge the segment crosses.
  int32_t start = kNone;
  bool exists = false;
  Status error;
  auto check = [&](int32_t t) {
    const Tri& T = t_[t];
    const int i = indexOf(T, a);
    const uint32_t v1 = T.v[(i + 1) % 3], v2 = T.v[(i + 2) % 3];
    if (v1 == b || v2 == b) {
      exists = true;
      return true;
    }
    const int o1 = orient2d(P(a), P(v1), P(b)), o2 = orient2d(P(a), P(v2), P(b));
    if (o1 == 0 && sameDirection(a, b, v1)) {
      error = onSegment(v1);
      return true;
    }
    if (o2 == 0 && sameDirection(a, b, v2)) {
      error = onSegment(v2);
      return true;
    }
    if (o1 > 0 && o2 < 0) {
      start = t;
      return true;
    }
    return false;
  };
  const int32_t t0 = vtri_[a];
  bool done = false;
  int32_t t = t0;
  size_t guard = 0;
  do {
    if (check(t)) {
      done = true;
      break;
    }
    t = t_[t].n[(indexOf(t_[t], a) + 1) % 3];  // counter-clockwise around a
  } while (t != kNone && t != t0 && ++guard < t_.size());
  if (!done && t == kNone) {
    t = t_[t0].n[(indexOf(t_[t0], a) + 2) % 3];  // clockwise from t0
    guard = 0;
    while (t != kNone && ++guard < t_.size()) {
      if (check(t)) {
        done = true;
        break;
      }
      t = t_[t].n[(indexOf(t_[t], a) + 2) % 3];
    }
  }
  if (!error.isOk()) return error;
  if (exists) {
    constraintOf_.emplace(key, ci);
    return Status::ok();
  }
  if (start == kNone) {
    return Status(StatusCode::kInternal,
                  "plane triangulation: no triangle at the start of " + con.name);
  }
  // Walk to b, collecting crossed triangles and the chains left and right of a->b.
  std::vector<int32_t> removed{start};
  const int ia = indexOf(t_[start], a);
  uint32_t r = t_[start].v[(ia + 1) % 3], l = t_[start].v[(ia + 2) % 3];
  std::vector<uint32_t> left{l}, right{r};
  int32_t cur = start;
  while (true) {
    const auto hit = constraintOf_.find(edgeKey(r, l));
    if (hit != constraintOf_.end()) {
      return Status(StatusCode::kInvalidArgument, "plane triangulation: " + con.name +
                                                      " crosses " +
                                                      constraints[hit->second].name);
    }
    const int32_t u = t_[cur].n[slotOf(t_[cur], r, l)];
    if (u == kNone) {
      return Status(StatusCode::kInternal, "plane triangulation: " + con.name + " leaves the hull");
    }
    const uint32_t w = t_[u].v[slotOf(t_[u], l, r)];
    removed.push_back(u);
    if (w == b) break;
    const int side = orient2d(P(a), P(b), P(w));
    if (side == 0) return onSegment(w);
    if (side > 0) {
      left.push_back(w);
      l = w;
    } else {
      right.push_back(w);
      r = w;
    }
    cur = u;
  }
  // The cavity's boundary edges (directed as in the removed triangles) and what lies beyond.
  std::unordered_set<int32_t> removedSet(removed.begin(), removed.end());
  std::unordered_map<uint64_t, int32_t> outer;
  for (int32_t d : removed) {
    for (int i = 0; i < 3; ++i) {
      const int32_t nb = t_[d].n[i];
      if (nb == kNone || removedSet.count(nb) == 0) {
        outer[directedKey(t_[d].v[(i + 1) % 3], t_[d].v[(i + 2) % 3])] = nb;
      }
    }
  }
  std::vector<std::array<uint32_t, 3>> fresh;
  triangulatePseudo(a, b, left, fresh);
  std::reverse(right.begin(), right.end());
  triangulatePseudo(b, a, right, fresh);
  if (fresh.size() != removed.size()) {
    return Status(StatusCode::kInternal,
                  "plane triangulation: cavity of " + con.name + " retriangulated with " +
                      std::to_string(fresh.size()) + " triangles instead of " +
                      std::to_string(removed.size()));
  }
  for (size_t k = 0; k < removed.size(); ++k) {
    t_[removed[k]] = Tri{{fresh[k][0], fresh[k][1], fresh[k][2]}, {kNone, kNone, kNone}};
  }
  link(removed, &outer);
  for (int32_t d : removed) {
    for (uint32_t v : t_[d].v) vtri_[v] = d;
  }
  constraintOf_.emplace(key, ci);
  ++inserted;
  return Status::ok();
}

}  // namespace

StatusOr<PlaneTriangulation> triangulatePlane(const PlaneTriangulationInput& input) {
  const auto& pts = input.points;
  const size_t n = pts.size();
  for (size_t i = 0; i < n; ++i) {
    if (!std::isfinite(pts[i][0]) || !std::isfinite(pts[i][1])) {
      return Status(StatusCode::kNonFinite,
                    "plane triangulation: point " + std::to_string(i) + " is not finite");
    }
  }
  if (n >= (size_t{1} << 31)) {
    return Status(StatusCode::kInvalidArgument, "plane triangulation: too many points");
  }
  if (n < 3) {
    return Status(StatusCode::kInvalidArgument, "plane triangulation: fewer than 3 points (" +
                                                    std::to_string(n) + ")");
  }
  std::vector<uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
    return pts[a][0] != pts[b][0] ? pts[a][0] < pts[b][0]
                                  : (pts[a][1] != pts[b][1] ? pts[a][1] < pts[b][1] : a < b);
  });
  for (size_t i = 1; i < n; ++i) {
    if (pts[order[i]] == pts[order[i - 1]]) {
      return Status(StatusCode::kInvalidArgument,
                    "plane triangulation: points " + std::to_string(order[i - 1]) + " and " +
                        std::to_string(order[i]) + " are equal " + coordinates(pts[order[i]]));
    }
  }
  // The constraints: segments, then loop edges.
  std::vector<Constraint> constraints;
  auto checkIndex = [&](uint32_t v, const std::string& what) {
    if (v >= n) {
      return Status(StatusCode::kOutOfRange, "plane triangulation: " + what + " uses point " +
                                                 std::to_string(v) + " of " + std::to_string(n));
    }
    return Status::ok();
  };
  for (size_t s = 0; s < input.segments.size(); ++s) {
    const uint32_t a = input.segments[s][0], b = input.segments[s][1];
    const std::string name = "segment " + std::to_string(s) + " (" + std::to_string(a) + "-" +
                             std::to_string(b) + ")";
    TETLOD_RETURN_IF_ERROR(checkIndex(a, name));
    TETLOD_RETURN_IF_ERROR(checkIndex(b, name));
    if (a == b) {
      return Status(StatusCode::kInvalidArgument, "plane triangulation: " + name + " is a point");
    }
    constraints.push_back({a, b, name});
  }
  std::unordered_set<uint64_t> loopEdges;  // directed
  for (size_t l = 0; l < input.loops.size(); ++l) {
    const auto& loop = input.loops[l];
    if (loop.size() < 3) {
      return Status(StatusCode::kInvalidArgument, "plane triangulation: loop " +
                                                      std::to_string(l) + " has " +
                                                      std::to_string(loop.size()) +
                                                      " vertices, expected at least 3");
    }
    for (size_t k = 0; k < loop.size(); ++k) {
      const uint32_t a = loop[k], b = loop[(k + 1) % loop.size()];
      const std::string name = "loop " + std::to_string(l) + " edge " + std::to_string(k) +
                               " (" + std::to_string(a) + "-" + std::to_string(b) + ")";
      TETLOD_RETURN_IF_ERROR(checkIndex(a, name));
      TETLOD_RETURN_IF_ERROR(checkIndex(b, name));
      if (a == b) {
        return Status(StatusCode::kInvalidArgument,
                      "plane triangulation: " + name + " repeats a vertex");
      }
      constraints.push_back({a, b, name});
      loopEdges.insert(directedKey(a, b));
    }
  }
  Cdt cdt(pts);
  TETLOD_RETURN_IF_ERROR(cdt.buildDelaunay(order));
  cdt.indexVertices();
  for (uint32_t c = 0; c < constraints.size(); ++c) {
    TETLOD_RETURN_IF_ERROR(cdt.insertConstraint(constraints, c));
  }
  const std::vector<Tri>& tris = cdt.triangles();
  std::vector<char> keep(tris.size(), 1);
  if (!input.loops.empty()) {
    // Regions across non-loop edges; each is inside when left of its bounding loop edges.
    std::vector<int32_t> region(tris.size(), -1);
    std::vector<int32_t> queue;
    for (size_t seed = 0; seed < tris.size(); ++seed) {
      if (region[seed] >= 0) continue;
      const int32_t id = static_cast<int32_t>(seed);
      region[seed] = id;
      queue.assign(1, id);
      int vote = 0;  // +1 inside, -1 outside
      std::string insideWhy, outsideWhy;
      for (size_t q = 0; q < queue.size(); ++q) {
        const Tri& T = tris[queue[q]];
        for (int i = 0; i < 3; ++i) {
          const uint32_t x = T.v[(i + 1) % 3], y = T.v[(i + 2) % 3];
          const bool fwd = loopEdges.count(directedKey(x, y)) > 0;
          const bool back = loopEdges.count(directedKey(y, x)) > 0;
          if (fwd || back) {
            const int v = fwd ? 1 : -1;
            const std::string why = std::to_string(x) + "-" + std::to_string(y);
            if (v > 0 && insideWhy.empty()) insideWhy = why;
            if (v < 0 && outsideWhy.empty()) outsideWhy = why;
            if (vote != 0 && vote != v) {
              return Status(StatusCode::kInvalidArgument,
                            "plane triangulation: domain loops disagree: one region lies left "
                            "of loop edge " + insideWhy + " and right of loop edge " +
                                outsideWhy + " (outer loops must be counter-clockwise, holes "
                                "clockwise)");
            }
            vote = v;
            continue;
          }
          const int32_t nb = T.n[i];
          if (nb != kNone && region[nb] < 0) {
            region[nb] = id;
            queue.push_back(nb);
          }
        }
      }
      for (int32_t t : queue) keep[t] = vote > 0 ? 1 : 0;
    }
  }
  PlaneTriangulation out;
  out.flips = cdt.flips;
  out.constraints_inserted = cdt.inserted;
  for (size_t t = 0; t < tris.size(); ++t) {
    if (!keep[t]) continue;
    std::array<uint32_t, 3> v{tris[t].v[0], tris[t].v[1], tris[t].v[2]};
    std::rotate(v.begin(), std::min_element(v.begin(), v.end()), v.end());
    out.triangles.push_back(v);
  }
  std::sort(out.triangles.begin(), out.triangles.end());
  return out;
}

}  // namespace tetlod::lod
