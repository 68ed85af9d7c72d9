// Plane sections (planeSections): the cross-sections R_p^- and R_p^+ of a layered model on its
// input planes, their contours with nesting, and the arrangement R_p^- ∪ R_p^+ with its boundary
// caps (step 1 of lod/LAYERED_SIMPLIFIER_PLAN.md; Hong, Yan, Shi 2000, sections 3.2-3.5 work on
// these plane data).
//
// Method:
// - One pass over the tets: a T0 tet of layer i has one face on plane i+1 (opposite its lower
//   vertex) and adds it to R_{i+1}^-; a T1 tet of layer i has one face on plane i (opposite its
//   upper vertex) and adds it to R_i^+. T2 tets have no face on a plane. Only requested planes
//   collect faces. Faces are turned counter-clockwise seen from +z using the tet's outward face
//   order (a top face's outward normal is +z, a bottom face's is -z) and then checked with the
//   exact orient2d on the vertices' (x, y): a clockwise face means an inverted tet.
// - Per region: faces sorted by their sorted vertex triple find faces shared by two tets of the
//   layer; directed half-edges sorted by undirected edge find edges used by three or more faces
//   or twice in the same direction (two faces on the same side of an edge overlap). Edges used
//   once are the boundary, each directed with the region on its left.
// - Contours: boundary edges are followed from the smallest unused (from, to) edge. Where several
//   boundary edges leave a vertex (a pinch), the trace takes the one met first turning clockwise
//   from the reversed incoming edge (the sharpest left turn), compared exactly with orient2d by
//   half-plane then cross sign; this follows one wedge of the region. A closed walk that still
//   visits a vertex twice (outer boundary touching a hole) is cut at the repeated vertex with a
//   stack, so every loop is simple. The orientation of a loop is the exact orient2d at its
//   lexicographically smallest vertex (x, y): counter-clockwise loops are outer boundaries,
//   clockwise ones holes. A hole's parent is the smallest-area outer loop that contains it,
//   tested with an exact winding-number point-in-polygon (orient2d) on a hole vertex not on the
//   outer loop (or an edge midpoint, in doubled coordinates, when all its vertices are on it).
// - Arrangement: the two regions merged by sorted vertex triple; its edges are checked like a
//   region's, so layers p-1 and p that triangulate the plane differently are reported. Its
//   one-sided faces are the caps, rebuilt from (tet, face) in extractBoundary's vertex order.
#include "tetlod/lod/plane_sections.h"

#include <algorithm>
#include <cstdio>
#include <string>

#include "tetlod/lod/predicates.h"

namespace tetlod::lod {

namespace {

/// Outward faces of a positively oriented tet: face f is opposite local vertex f (as in
/// mesh_check.cpp, so caps match extractBoundary exactly).
constexpr int kFaceLocal[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
constexpr uint32_t kNone = UINT32_MAX;

std::string fmt(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string faceText(const std::array<uint32_t, 3>& v) {
  return "(" + std::to_string(v[0]) + ", " + std::to_string(v[1]) + ", " + std::to_string(v[2]) +
         ")";
}

std::array<uint32_t, 3> sortedTriple(std::array<uint32_t, 3> v) {
  std::sort(v.begin(), v.end());
  return v;
}

/// A face's sorted vertex triple packed for fast sorting.
struct TripleKey {
  uint64_t ab;
  uint32_t c;
  bool operator<(const TripleKey& o) const { return ab != o.ab ? ab < o.ab : c < o.c; }
  bool operator==(const TripleKey& o) const { return ab == o.ab && c == o.c; }
  bool operator!=(const TripleKey& o) const { return !(*this == o); }
};

TripleKey tripleKey(const std::array<uint32_t, 3>& v) {
  const std::array<uint32_t, 3> s = sortedTriple(v);
  return {(uint64_t(s[0]) << 32) | s[1], s[2]};
}

/// (x, y) of the mesh's vertices as doubles (exact: float -> double).
class PlanePoints {
 public:
  explicit PlanePoints(const TetMesh& mesh) : positions_(mesh.positions.data()) {}
  void get(uint32_t v, double out[2]) const {
    out[0] = double(positions_[3 * size_t(v)]);
    out[1] = double(positions_[3 * size_t(v) + 1]);
  }
  int orient(uint32_t a, uint32_t b, uint32_t c) const {
    double pa[2], pb[2], pc[2];
    get(a, pa);
    get(b, pb);
    get(c, pc);
    return orient2d(pa, pb, pc);
  }
  /// Twice the signed area of (a, b, c), relative to a.
  double cross(uint32_t a, uint32_t b, uint32_t c) const {
    double pa[2], pb[2], pc[2];
    get(a, pa);
    get(b, pb);
    get(c, pc);
    return (pb[0] - pa[0]) * (pc[1] - pa[1]) - (pb[1] - pa[1]) * (pc[0] - pa[0]);
  }

 private:
  const float* positions_;
};

/// What the messages say about the plane and region being built.
struct RegionContext {
  size_t plane = 0;
  double z = 0;
  bool below = false;  ///< R_p^- (layer p-1) or R_p^+ (layer p)

  size_t layer() const { return below ? plane - 1 : plane; }
  std::string head() const {
    return "plane " + std::to_string(plane) + " (z = " + fmt(z) + "), " +
           (below ? "R^- (faces of layer " : "R^+ (faces of layer ") + std::to_string(layer()) +
           ")";
  }
};

struct DirectedEdge {
  uint32_t from;
  uint32_t to;
  bool operator<(const DirectedEdge& o) const { return from != o.from ? from < o.from : to < o.to; }
};

/// Checks that every edge of `tris` is used by at most two triangles, and by two only in opposite
/// directions; appends the edges used once (directed as in their triangle) to `boundary` when not
/// null. `who(i)` names triangle i in messages, `head` starts them.
template <typename Who>
Status checkEdges(const std::vector<std::array<uint32_t, 3>>& tris, const std::string& head,
                  const Who& who, std::vector<DirectedEdge>* boundary) {
  struct HalfEdge {
    uint64_t key;
    uint32_t from;
    uint32_t tri;
  };
  std::vector<HalfEdge> half;
  half.reserve(3 * tris.size());
  for (size_t i = 0; i < tris.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = tris[i][k], b = tris[i][(k + 1) % 3];
      half.push_back({edgeKey(a, b), a, uint32_t(i)});
    }
  std::sort(half.begin(), half.end(), [](const HalfEdge& x, const HalfEdge& y) {
    if (x.key != y.key) return x.key < y.key;
    if (x.from != y.from) return x.from < y.from;
    return x.tri < y.tri;
  });
  for (size_t i = 0; i < half.size();) {
    size_t j = i + 1;
    while (j < half.size() && half[j].key == half[i].key) ++j;
    const auto ends = edgeKeyVertices(half[i].key);
    const std::string edge =
        "edge (" + std::to_string(ends[0]) + ", " + std::to_string(ends[1]) + ")";
    if (j - i >= 3) {
      std::string list;
      for (size_t k = i; k < j && k < i + 6; ++k) list += (k > i ? ", " : "") + who(half[k].tri);
      if (j - i > 6) list += ", ...";
      return Status(StatusCode::kInvalidMesh, head + ": " + edge + " is used by " +
                                                  std::to_string(j - i) + " faces on the plane (" +
                                                  list + "); at most two faces may share an edge");
    }
    if (j - i == 2 && half[i].from == half[i + 1].from)
      return Status(StatusCode::kInvalidMesh,
                    head + ": " + edge + " has " + who(half[i].tri) + " and " +
                        who(half[i + 1].tri) +
                        " on the same side: the faces overlap (inconsistently oriented or not "
                        "matching)");
    if (j - i == 1 && boundary) {
      const auto& t = tris[half[i].tri];
      for (int k = 0; k < 3; ++k)
        if (t[k] == half[i].from) boundary->push_back({t[k], t[(k + 1) % 3]});
    }
    i = j;
  }
  return Status::ok();
}

/// Exact point-in-polygon with an "on the boundary" answer. The polygon's coordinates are
/// multiplied by `scale` (1 or 2, exact) before the test; q is given in scaled coordinates.
enum class Where { kOutside, kInside, kOn };

Where pointInLoop(const PlanePoints& pts, const std::vector<uint32_t>& loop, const double q[2],
                  double scale) {
  int winding = 0;
  const size_t n = loop.size();
  for (size_t i = 0; i < n; ++i) {
    double a[2], b[2];
    pts.get(loop[i], a);
    pts.get(loop[(i + 1) % n], b);
    a[0] *= scale;
    a[1] *= scale;
    b[0] *= scale;
    b[1] *= scale;
    const int o = orient2d(a, b, q);
    if (o == 0 && std::min(a[0], b[0]) <= q[0] && q[0] <= std::max(a[0], b[0]) &&
        std::min(a[1], b[1]) <= q[1] && q[1] <= std::max(a[1], b[1]))
      return Where::kOn;
    if (a[1] <= q[1]) {
      if (b[1] > q[1] && o > 0) ++winding;
    } else if (b[1] <= q[1] && o < 0) {
      --winding;
    }
  }
  return winding != 0 ? Where::kInside : Where::kOutside;
}

/// True when the hole loop `hole` lies inside the outer loop `outer` (loops do not cross).
bool holeInside(const PlanePoints& pts, const std::vector<uint32_t>& hole,
                const std::vector<uint32_t>& outer) {
  for (uint32_t v : hole) {
    double q[2];
    pts.get(v, q);
    const Where w = pointInLoop(pts, outer, q, 1.0);
    if (w != Where::kOn) return w == Where::kInside;
  }
  // Every vertex of the hole is on the outer loop: test edge midpoints, doubled.
  for (size_t i = 0; i < hole.size(); ++i) {
    double a[2], b[2];
    pts.get(hole[i], a);
    pts.get(hole[(i + 1) % hole.size()], b);
    const double q[2] = {a[0] + b[0], a[1] + b[1]};
    const Where w = pointInLoop(pts, outer, q, 2.0);
    if (w != Where::kOn) return w == Where::kInside;
  }
  return false;
}

struct Box {
  double lo[2];
  double hi[2];
};

Box loopBox(const PlanePoints& pts, const std::vector<uint32_t>& loop) {
  Box box;
  for (size_t i = 0; i < loop.size(); ++i) {
    double p[2];
    pts.get(loop[i], p);
    for (int c = 0; c < 2; ++c) {
      if (i == 0 || p[c] < box.lo[c]) box.lo[c] = p[c];
      if (i == 0 || p[c] > box.hi[c]) box.hi[c] = p[c];
    }
  }
  return box;
}

/// Among the outgoing boundary edges [lo, hi) of v, the one making the sharpest left turn after
/// arriving from u: the first met turning clockwise from direction v -> u.
size_t sharpestLeft(const PlanePoints& pts, const std::vector<DirectedEdge>& edges, size_t lo,
                    size_t hi, uint32_t u, uint32_t v) {
  // Half-planes clockwise from b = u - v: rank 0 = (0, pi), 1 = exactly pi, 2 = (pi, 2 pi).
  auto rank = [&](uint32_t w) {
    const int s = pts.orient(v, u, w);
    return s < 0 ? 0 : (s == 0 ? 1 : 2);
  };
  size_t best = lo;
  int best_rank = rank(edges[lo].to);
  for (size_t e = lo + 1; e < hi; ++e) {
    const int r = rank(edges[e].to);
    bool better = r < best_rank;
    if (r == best_rank) {
      const int s = r == 1 ? 0 : pts.orient(v, edges[best].to, edges[e].to);
      better = s < 0 || (s == 0 && edges[e].to < edges[best].to);
    }
    if (better) {
      best = e;
      best_rank = r;
    }
  }
  return best;
}

/// Scratch shared by the regions of one call: per vertex, its position on the trace stack.
struct Scratch {
  std::vector<uint32_t> stack_pos;
};

/// Turns a closed walk (edges walk[i] -> walk[i+1], last -> first) into simple loops.
void splitWalk(const std::vector<uint32_t>& walk, Scratch& scratch,
               std::vector<std::vector<uint32_t>>& loops) {
  std::vector<uint32_t> stack;
  for (uint32_t v : walk) {
    const uint32_t at = scratch.stack_pos[v];
    if (at == kNone) {
      scratch.stack_pos[v] = uint32_t(stack.size());
      stack.push_back(v);
      continue;
    }
    loops.emplace_back(stack.begin() + at, stack.end());
    for (size_t k = at + 1; k < stack.size(); ++k) scratch.stack_pos[stack[k]] = kNone;
    stack.resize(size_t(at) + 1);
  }
  for (uint32_t v : stack) scratch.stack_pos[v] = kNone;
  loops.push_back(std::move(stack));
}

/// Validates a region's faces and builds its contours and areas.
Status buildRegion(const TetMesh& mesh, const RegionContext& ctx, SectionRegion& region,
                   Scratch& scratch) {
  const PlanePoints pts(mesh);
  const std::string head = ctx.head();
  auto tetText = [&](uint32_t t) { return "tet " + std::to_string(t); };

  // Orientation of each face seen from +z.
  region.area = 0;
  for (const SectionTriangle& tri : region.triangles) {
    const int o = pts.orient(tri.v[0], tri.v[1], tri.v[2]);
    if (o <= 0)
      return Status(StatusCode::kInvalidMesh,
                    head + ": the face " + faceText(tri.v) + " of " + tetText(tri.tet) +
                        (o < 0 ? " is clockwise seen from +z: the tet is inverted"
                               : " has collinear vertices in (x, y): the tet is flat"));
    region.area += 0.5 * pts.cross(tri.v[0], tri.v[1], tri.v[2]);
  }

  // Faces shared by two tets of the layer.
  {
    std::vector<std::pair<TripleKey, uint32_t>> keys;
    keys.reserve(region.triangles.size());
    for (size_t i = 0; i < region.triangles.size(); ++i)
      keys.push_back({tripleKey(region.triangles[i].v), uint32_t(i)});
    std::sort(keys.begin(), keys.end(), [](const auto& x, const auto& y) {
      return x.first != y.first ? x.first < y.first : x.second < y.second;
    });
    for (size_t i = 1; i < keys.size(); ++i)
      if (keys[i].first == keys[i - 1].first) {
        const SectionTriangle& a = region.triangles[keys[i - 1].second];
        const SectionTriangle& b = region.triangles[keys[i].second];
        return Status(StatusCode::kInvalidMesh,
                      head + ": the face " + faceText(sortedTriple(a.v)) + " belongs to " +
                          tetText(a.tet) + " and " + tetText(b.tet) + ", both of layer " +
                          std::to_string(ctx.layer()) + ": the mesh is not conforming");
      }
  }

  // Edges, and the boundary edges directed with the region on their left.
  std::vector<std::array<uint32_t, 3>> tris;
  tris.reserve(region.triangles.size());
  for (const SectionTriangle& t : region.triangles) tris.push_back(t.v);
  std::vector<DirectedEdge> edges;
  TETLOD_RETURN_IF_ERROR(checkEdges(
      tris, head, [&](uint32_t i) { return "the face of " + tetText(region.triangles[i].tet); },
      &edges));
  std::sort(edges.begin(), edges.end());

  // Trace closed walks, then cut them into simple loops.
  std::vector<std::vector<uint32_t>> raw_loops;
  std::vector<uint8_t> used(edges.size(), 0);
  std::vector<uint32_t> walk;
  auto outgoing = [&](uint32_t v) {
    const auto lo = std::lower_bound(edges.begin(), edges.end(), DirectedEdge{v, 0});
    const auto hi = std::lower_bound(lo, edges.end(), DirectedEdge{v, UINT32_MAX});
    return std::pair<size_t, size_t>(size_t(lo - edges.begin()), size_t(hi - edges.begin()));
  };
  for (size_t start = 0; start < edges.size(); ++start) {
    if (used[start]) continue;
    walk.clear();
    size_t e = start;
    while (true) {
      used[e] = 1;
      walk.push_back(edges[e].from);
      const uint32_t u = edges[e].from, v = edges[e].to;
      const auto [lo, hi] = outgoing(v);
      if (lo == hi)
        return Status(StatusCode::kInvalidMesh, head + ": the contour ends at vertex " +
                                                    std::to_string(v) +
                                                    " (no boundary edge leaves it)");
      const size_t next = hi - lo == 1 ? lo : sharpestLeft(pts, edges, lo, hi, u, v);
      if (next == start) break;
      if (used[next])
        return Status(StatusCode::kInvalidMesh,
                      head + ": the contour reaches the boundary edge (" + std::to_string(v) +
                          ", " + std::to_string(edges[next].to) +
                          ") twice: the faces around vertex " + std::to_string(v) + " overlap");
      e = next;
    }
    splitWalk(walk, scratch, raw_loops);
  }

  // Orientation, area and canonical start of each loop.
  region.loops.clear();
  region.loops.reserve(raw_loops.size());
  for (std::vector<uint32_t>& raw : raw_loops) {
    const size_t n = raw.size();
    if (n < 3)
      return Status(StatusCode::kInvalidMesh, head + ": a contour loop through vertex " +
                                                  std::to_string(raw[0]) + " has only " +
                                                  std::to_string(n) + " vertices");
    size_t lowest = 0, leftmost = 0;
    double best[2];
    pts.get(raw[0], best);
    for (size_t i = 1; i < n; ++i) {
      if (raw[i] < raw[lowest]) lowest = i;
      double p[2];
      pts.get(raw[i], p);
      if (p[0] < best[0] ||
          (p[0] == best[0] && (p[1] < best[1] || (p[1] == best[1] && raw[i] < raw[leftmost])))) {
        leftmost = i;
        best[0] = p[0];
        best[1] = p[1];
      }
    }
    const int o = pts.orient(raw[(leftmost + n - 1) % n], raw[leftmost], raw[(leftmost + 1) % n]);
    if (o == 0)
      return Status(StatusCode::kInvalidMesh, head + ": the contour loop through vertex " +
                                                  std::to_string(raw[leftmost]) +
                                                  " is degenerate there (collinear edges)");
    ContourLoop loop;
    loop.hole = o < 0;
    std::rotate(raw.begin(), raw.begin() + long(lowest), raw.end());
    double twice = 0;
    for (size_t i = 1; i + 1 < n; ++i) twice += pts.cross(raw[0], raw[i], raw[i + 1]);
    loop.signed_area = 0.5 * twice;
    loop.vertices = std::move(raw);
    region.loops.push_back(std::move(loop));
  }
  std::sort(region.loops.begin(), region.loops.end(),
            [](const ContourLoop& a, const ContourLoop& b) {
              if (a.vertices[0] != b.vertices[0]) return a.vertices[0] < b.vertices[0];
              return a.vertices[1] < b.vertices[1];
            });

  // Nesting: each hole in the smallest outer loop enclosing it.
  std::vector<size_t> outers;
  std::vector<Box> boxes(region.loops.size());
  for (size_t i = 0; i < region.loops.size(); ++i) {
    boxes[i] = loopBox(pts, region.loops[i].vertices);
    if (!region.loops[i].hole) outers.push_back(i);
  }
  for (size_t h = 0; h < region.loops.size(); ++h) {
    ContourLoop& hole = region.loops[h];
    if (!hole.hole) continue;
    const Box& hb = boxes[h];
    int32_t parent = -1;
    for (size_t o : outers) {
      const Box& ob = boxes[o];
      if (hb.lo[0] < ob.lo[0] || hb.lo[1] < ob.lo[1] || hb.hi[0] > ob.hi[0] || hb.hi[1] > ob.hi[1])
        continue;
      if (parent >= 0 && region.loops[o].signed_area >= region.loops[size_t(parent)].signed_area)
        continue;
      if (holeInside(pts, hole.vertices, region.loops[o].vertices)) parent = int32_t(o);
    }
    if (parent < 0)
      return Status(StatusCode::kInvalidMesh, head + ": the hole contour through vertex " +
                                                  std::to_string(hole.vertices[0]) +
                                                  " lies in no outer contour");
    hole.parent = parent;
  }
  return Status::ok();
}

/// Merges the two regions into the arrangement, checks its edges and collects the caps.
Status buildArrangement(const TetMesh& mesh, PlaneSection& section) {
  struct Entry {
    TripleKey key;
    uint8_t side;
    uint32_t index;
  };
  std::vector<Entry> entries;
  entries.reserve(section.below.triangles.size() + section.above.triangles.size());
  for (size_t i = 0; i < section.below.triangles.size(); ++i)
    entries.push_back({tripleKey(section.below.triangles[i].v), kSectionBelow, uint32_t(i)});
  for (size_t i = 0; i < section.above.triangles.size(); ++i)
    entries.push_back({tripleKey(section.above.triangles[i].v), kSectionAbove, uint32_t(i)});
  std::sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) {
    return a.key != b.key ? a.key < b.key : a.side < b.side;
  });
  section.arrangement.clear();
  for (const Entry& e : entries) {
    const SectionTriangle& tri = e.side == kSectionBelow ? section.below.triangles[e.index]
                                                         : section.above.triangles[e.index];
    if (section.arrangement.empty() || tripleKey(section.arrangement.back().v) != e.key) {
      ArrangementTriangle a;
      a.v = tri.v;
      section.arrangement.push_back(a);
    }
    ArrangementTriangle& a = section.arrangement.back();
    a.sides |= e.side;
    (e.side == kSectionBelow ? a.tet_below : a.tet_above) = tri.tet;
  }

  std::vector<std::array<uint32_t, 3>> tris;
  tris.reserve(section.arrangement.size());
  for (const ArrangementTriangle& a : section.arrangement) tris.push_back(a.v);
  // (Only a plane with faces on both sides can fail here: a region alone was checked already.)
  const std::string head = "plane " + std::to_string(section.plane) + " (z = " + fmt(section.z) +
                           "), the faces of layers " +
                           std::to_string(section.plane == 0 ? 0 : section.plane - 1) + " and " +
                           std::to_string(section.plane) + " on it";
  auto who = [&](uint32_t i) {
    const ArrangementTriangle& a = section.arrangement[i];
    std::string s = "the face " + faceText(a.v) + " of";
    if (a.tet_below != kNoSectionTet)
      s += " tet " + std::to_string(a.tet_below) + " (layer " + std::to_string(section.plane - 1) +
           ")";
    if (a.tet_above != kNoSectionTet)
      s += std::string(a.tet_below != kNoSectionTet ? " and" : "") + " tet " +
           std::to_string(a.tet_above) + " (layer " + std::to_string(section.plane) + ")";
    return s;
  };
  TETLOD_RETURN_IF_ERROR(checkEdges(tris, head, who, nullptr));

  // Caps: one-sided faces, outward, as extractBoundary lists them.
  section.caps.clear();
  auto addCap = [&](const SectionTriangle& tri) {
    BoundaryFace face;
    const uint32_t* tv = &mesh.tets[4 * size_t(tri.tet)];
    for (int k = 0; k < 3; ++k) face.v[k] = tv[kFaceLocal[tri.face][k]];
    face.tet = tri.tet;
    face.face = tri.face;
    section.caps.push_back(face);
  };
  auto triOf = [&](const Entry& e) -> const SectionTriangle& {
    return e.side == kSectionBelow ? section.below.triangles[e.index]
                                   : section.above.triangles[e.index];
  };
  for (size_t i = 0; i < entries.size(); ++i) {
    const bool shared = (i > 0 && entries[i - 1].key == entries[i].key) ||
                        (i + 1 < entries.size() && entries[i + 1].key == entries[i].key);
    if (!shared) addCap(triOf(entries[i]));
  }
  std::sort(section.caps.begin(), section.caps.end(),
            [](const BoundaryFace& x, const BoundaryFace& y) {
              return x.tet != y.tet ? x.tet < y.tet : x.face < y.face;
            });
  return Status::ok();
}

}  // namespace

size_t SectionRegion::outerCount() const {
  return size_t(
      std::count_if(loops.begin(), loops.end(), [](const ContourLoop& l) { return !l.hole; }));
}

size_t SectionRegion::holeCount() const {
  return loops.size() - outerCount();
}

StatusOr<std::vector<PlaneSection>> planeSections(const TetMesh& mesh, const LayeredModel& model,
                                                  const std::vector<size_t>& planes) {
  const size_t tet_count = mesh.tetCount();
  const size_t vertex_count = mesh.vertexCount();
  const size_t plane_count = model.planes.size();
  if (model.input_tets != tet_count || model.vertex_plane.size() != vertex_count ||
      mesh.tets.size() != 4 * tet_count || mesh.positions.size() != 3 * vertex_count ||
      vertex_count > size_t(UINT32_MAX) || tet_count >= size_t(UINT32_MAX))
    return Status(StatusCode::kInvalidArgument,
                  "the layered model (" + std::to_string(model.input_tets) + " tets, " +
                      std::to_string(model.vertex_plane.size()) +
                      " vertices) does not describe this mesh (" + std::to_string(tet_count) +
                      " tets, " + std::to_string(vertex_count) +
                      " vertices): analyse the mesh with analyzeLayeredModel first");
  for (size_t i = 0; i < planes.size(); ++i) {
    if (planes[i] >= plane_count)
      return Status(StatusCode::kInvalidArgument,
                    "plane " + std::to_string(planes[i]) + " (entry " + std::to_string(i) +
                        ") is not a plane of the model, which has " +
                        (plane_count == 0 ? std::string("no planes")
                                          : "planes 0 to " + std::to_string(plane_count - 1)));
    if (i > 0 && planes[i] <= planes[i - 1])
      return Status(StatusCode::kInvalidArgument,
                    "the planes must be strictly increasing, but entry " + std::to_string(i) +
                        " is " + std::to_string(planes[i]) + " after " +
                        std::to_string(planes[i - 1]));
  }

  std::vector<PlaneSection> sections(planes.size());
  std::vector<int32_t> slot(plane_count, -1);
  for (size_t i = 0; i < planes.size(); ++i) {
    slot[planes[i]] = int32_t(i);
    sections[i].plane = planes[i];
    sections[i].z = model.planes[planes[i]];
  }

  // One pass: each T0 tet gives its top face, each T1 tet its bottom face.
  for (size_t t = 0; t < tet_count; ++t) {
    const uint32_t* tv = &mesh.tets[4 * t];
    for (int k = 0; k < 4; ++k)
      if (tv[k] >= vertex_count)
        return Status(StatusCode::kOutOfRange, "tet " + std::to_string(t) + " uses vertex " +
                                                   std::to_string(tv[k]) + " but the mesh has " +
                                                   std::to_string(vertex_count) + " vertices");
    const LayeredTetType type = model.tetType(mesh, t);
    if (type == LayeredTetType::kT2) continue;
    const size_t layer = model.tetLayer(mesh, t);
    if (layer + 1 >= plane_count)
      return Status(StatusCode::kInvalidArgument,
                    "the layered model puts tet " + std::to_string(t) + " in layer " +
                        std::to_string(layer) + " of " + std::to_string(plane_count) +
                        " planes: it does not describe this mesh");
    const bool top_face = type == LayeredTetType::kT0;  // the face on plane layer + 1
    const size_t on_plane = top_face ? layer + 1 : layer;
    const size_t off_plane = top_face ? layer : layer + 1;
    if (slot[on_plane] < 0) continue;
    int odd = -1, on_count = 0;
    for (int k = 0; k < 4; ++k) {
      const size_t vp = model.vertex_plane[tv[k]];
      if (vp == on_plane)
        ++on_count;
      else if (vp == off_plane)
        odd = k;
    }
    if (on_count != 3 || odd < 0)
      return Status(StatusCode::kInvalidArgument,
                    "the layered model calls tet " + std::to_string(t) + " a " +
                        (top_face ? "T0" : "T1") + " tet of layer " + std::to_string(layer) +
                        " but its vertices' planes disagree: it does not describe this mesh");
    SectionTriangle tri;
    const int* local = kFaceLocal[odd];
    if (top_face) {
      tri.v = {tv[local[0]], tv[local[1]], tv[local[2]]};  // outward = +z
    } else {
      tri.v = {tv[local[0]], tv[local[2]], tv[local[1]]};  // outward = -z: reversed
    }
    tri.tet = uint32_t(t);
    tri.face = uint8_t(odd);
    PlaneSection& section = sections[size_t(slot[on_plane])];
    (top_face ? section.below : section.above).triangles.push_back(tri);
  }

  Scratch scratch;
  scratch.stack_pos.assign(vertex_count, kNone);
  for (PlaneSection& section : sections) {
    RegionContext ctx;
    ctx.plane = section.plane;
    ctx.z = section.z;
    ctx.below = true;
    TETLOD_RETURN_IF_ERROR(buildRegion(mesh, ctx, section.below, scratch));
    ctx.below = false;
    TETLOD_RETURN_IF_ERROR(buildRegion(mesh, ctx, section.above, scratch));
    TETLOD_RETURN_IF_ERROR(buildArrangement(mesh, section));
  }
  return sections;
}

StatusOr<PlaneSection> planeSection(const TetMesh& mesh, const LayeredModel& model, size_t plane) {
  auto sections = planeSections(mesh, model, {plane});
  if (!sections.isOk()) return sections.status();
  return std::move(sections->front());
}

}  // namespace tetlod::lod
