// Shared-plane agreement by vertex insertion and flips (plane_flips.h).
#include "plane_flips.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <deque>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "slab_quality.h"
#include "tetlod/lod/predicates.h"

namespace tetlod::lod::detail {

namespace {

using XYKey = uint64_t;
using Segment = std::pair<XYKey, XYKey>;  // (smaller, larger) xy keys

XYKey xyKey(float x, float y) { return uint64_t(coordinateBits(x)) << 32 | coordinateBits(y); }

Segment segment(XYKey a, XYKey b) { return a < b ? Segment{a, b} : Segment{b, a}; }

uint64_t edgeKey(uint32_t a, uint32_t b) {
  if (a > b) std::swap(a, b);
  return uint64_t(a) << 32 | b;
}

/// One side of the shared plane: a slab, its vertices on the plane, and an index of its tets
/// touching the plane in an edge or a face.
class Side {
 public:
  Side(SlabMesh& slab, bool top)
      : slab_(slab),
        plane_(uint32_t(top ? slab.top_plane : slab.bottom_plane)),
        z_(top ? slab.z_top : slab.z_bottom) {
    alive_.assign(slab.tetCount(), 1);
    original_tets_ = slab.tetCount();
    for (uint32_t v = 0; v < slab.vertexCount(); ++v)
      if (onPlane(v)) vertex_at_.emplace(keyOf(v), v);
    for (uint32_t t = 0; t < slab.tetCount(); ++t) index(t);
  }

  bool onPlane(uint32_t v) const { return slab_.vertex_plane[v] == plane_; }
  XYKey keyOf(uint32_t v) const {
    return xyKey(slab_.positions[3 * size_t(v)], slab_.positions[3 * size_t(v) + 1]);
  }
  std::array<double, 2> xy(uint32_t v) const {
    return {double(slab_.positions[3 * size_t(v)]), double(slab_.positions[3 * size_t(v) + 1])};
  }
  std::array<double, 3> xyz(uint32_t v) const {
    return {double(slab_.positions[3 * size_t(v)]), double(slab_.positions[3 * size_t(v) + 1]),
            double(slab_.positions[3 * size_t(v) + 2])};
  }
  std::array<uint32_t, 4> tet(uint32_t t) const {
    const uint32_t* p = &slab_.tets[4 * size_t(t)];
    return {p[0], p[1], p[2], p[3]};
  }
  bool positive(const std::array<uint32_t, 4>& t) const {
    const auto a = xyz(t[0]), b = xyz(t[1]), c = xyz(t[2]), d = xyz(t[3]);
    return orient3d(a.data(), b.data(), c.data(), d.data()) > 0;
  }
  int orient(uint32_t a, uint32_t b, uint32_t c) const {
    const auto pa = xy(a), pb = xy(b), pc = xy(c);
    return orient2d(pa.data(), pb.data(), pc.data());
  }
  int orientPoint(uint32_t a, uint32_t b, const std::array<double, 2>& p) const {
    const auto pa = xy(a), pb = xy(b);
    return orient2d(pa.data(), pb.data(), p.data());
  }
  /// Lexicographic (x, y) order: the perturbation's priority.
  bool lexLess(uint32_t a, uint32_t b) const {
    const float* p = &slab_.positions[3 * size_t(a)];
    const float* q = &slab_.positions[3 * size_t(b)];
    return p[0] < q[0] || (p[0] == q[0] && p[1] < q[1]);
  }
  uint32_t vertexAt(XYKey key) const {
    auto it = vertex_at_.find(key);
    return it == vertex_at_.end() ? UINT32_MAX : it->second;
  }

  /// Alive tets having edge (a, b), a and b on the plane.
  std::vector<uint32_t> star(uint32_t a, uint32_t b) const {
    std::vector<uint32_t> out;
    star(a, b, &out);
    return out;
  }
  void star(uint32_t a, uint32_t b, std::vector<uint32_t>* out) const {
    out->clear();
    const std::vector<uint32_t>* tets = edgeTets(a, b);
    if (tets) out->assign(tets->begin(), tets->end());
  }
  /// Whether an alive tet has edge (a, b).
  bool hasEdge(uint32_t a, uint32_t b) const {
    const std::vector<uint32_t>* tets = edgeTets(a, b);
    return tets && !tets->empty();
  }
  /// The alive tets with a face on the plane containing edge (a, b), and their third vertices.
  void planeFaces(uint32_t a, uint32_t b, std::vector<uint32_t>* tets,
                  std::vector<uint32_t>* thirds) const {
    tets->clear();
    thirds->clear();
    const std::vector<uint32_t>* around = edgeTets(a, b);
    if (!around) return;
    for (uint32_t t : *around) {
      uint32_t third = UINT32_MAX;
      int on = 0;
      for (uint32_t v : tet(t))
        if (onPlane(v)) {
          ++on;
          if (v != a && v != b) third = v;
        }
      if (on == 3) {
        tets->push_back(t);
        thirds->push_back(third);
      }
    }
  }
  /// Every alive plane face (three vertices, counter-clockwise), from the tets in `candidates`.
  bool planeFace(uint32_t t, std::array<uint32_t, 3>* face) const {
    if (!alive_[t]) return false;
    int n = 0;
    for (uint32_t v : tet(t))
      if (onPlane(v)) {
        if (n == 3) return false;
        (*face)[size_t(n++)] = v;
      }
    if (n != 3) return false;
    if (orient((*face)[0], (*face)[1], (*face)[2]) < 0) std::swap((*face)[1], (*face)[2]);
    return true;
  }
  const std::vector<uint32_t>& faceTets() const { return face_tets_; }

  void kill(uint32_t t) {
    alive_[t] = 0;
    touch(t);
  }
  bool alive(uint32_t t) const { return alive_[t] != 0; }
  size_t tetSlots() const { return alive_.size(); }
  uint32_t add(const std::array<uint32_t, 4>& t) {
    const auto id = static_cast<uint32_t>(slab_.tetCount());
    slab_.tets.insert(slab_.tets.end(), t.begin(), t.end());
    alive_.push_back(1);
    index(id);
    touch(id);
    return id;
  }
  uint32_t addVertex(float x, float y) {
    const uint32_t v = slab_.addVertex({x, y, z_}, plane_, kNoInputVertex, 0);
    vertex_at_.emplace(keyOf(v), v);
    return v;
  }
  /// Drops dead tets: the untouched tets keep their order, new ones follow.
  void finish() {
    std::vector<uint32_t> kept;
    kept.reserve(slab_.tets.size());
    for (uint32_t t = 0; t < alive_.size(); ++t)
      if (alive_[t]) {
        const auto q = tet(t);
        kept.insert(kept.end(), q.begin(), q.end());
      }
    slab_.tets = std::move(kept);
  }
  bool changed() const { return alive_.size() != original_tets_; }


  /// Every plane edge (a < b by xy order), sorted by their xy keys.
  std::vector<std::pair<uint32_t, uint32_t>> planeEdges() const {
    std::vector<std::pair<uint32_t, uint32_t>> edges;
    for (const auto& [key, tets] : edge_tets_) {
      bool any = false;
      for (uint32_t t : tets) any = any || alive_[t];
      if (any) edges.emplace_back(uint32_t(key >> 32), uint32_t(key & 0xffffffffu));
    }
    std::sort(edges.begin(), edges.end(), [&](const auto& p, const auto& q) {
      return segment(keyOf(p.first), keyOf(p.second)) < segment(keyOf(q.first), keyOf(q.second));
    });
    return edges;
  }

  SlabMesh& slab() { return slab_; }

  /// A flip of plane edge (a, b) failed and no tet around a or b has changed since: the star
  /// is the same, so the flip would fail again.
  bool knownUnflippable(uint32_t a, uint32_t b) const {
    auto it = unflippable_.find(edgeKey(a, b));
    return it != unflippable_.end() && it->second >= touched(a) && it->second >= touched(b);
  }
  void noteUnflippable(uint32_t a, uint32_t b) { unflippable_[edgeKey(a, b)] = clock_; }

 private:
  uint64_t touched(uint32_t v) const { return v < touched_.size() ? touched_[v] : 0; }
  void touch(uint32_t t) {
    ++clock_;
    for (uint32_t v : tet(t)) {
      if (v >= touched_.size()) touched_.resize(size_t(v) + 1, 0);
      touched_[v] = clock_;
    }
  }

  /// The alive tets of edge (a, b) in the order they were made; null when it never had one. The
  /// dead ones are dropped from the index here, as they are met.
  const std::vector<uint32_t>* edgeTets(uint32_t a, uint32_t b) const {
    auto it = edge_tets_.find(edgeKey(a, b));
    if (it == edge_tets_.end()) return nullptr;
    std::vector<uint32_t>& tets = it->second;
    tets.erase(std::remove_if(tets.begin(), tets.end(), [&](uint32_t t) { return !alive_[t]; }),
               tets.end());
    return &tets;
  }

  void index(uint32_t t) {
    uint32_t on[4];
    int n = 0;
    for (uint32_t v : tet(t))
      if (onPlane(v)) on[n++] = v;
    for (int i = 0; i < n; ++i)
      for (int j = i + 1; j < n; ++j) edge_tets_[edgeKey(on[i], on[j])].push_back(t);
    if (n == 3) face_tets_.push_back(t);
  }

  SlabMesh& slab_;
  uint32_t plane_;
  float z_;
  size_t original_tets_ = 0;
  std::vector<uint8_t> alive_;
  std::unordered_map<XYKey, uint32_t> vertex_at_;
  mutable std::unordered_map<uint64_t, std::vector<uint32_t>> edge_tets_;
  std::vector<uint32_t> face_tets_;  // every tet ever made with a face on the plane
  // Change clock: bumped by every tet killed or added; touched_[v] is its value when a tet at v
  // last changed, unflippable_ its value when an edge's flip last failed.
  uint64_t clock_ = 0;
  std::vector<uint64_t> touched_;
  std::unordered_map<uint64_t, uint64_t> unflippable_;
};

/// Point location over a side's plane faces: a uniform bucket grid over (x, y), rebuilt lazily
/// (new faces are appended to the buckets they overlap).
class FaceGrid {
 public:
  FaceGrid(const Side& side, double x0, double y0, double x1, double y1, size_t faces)
      : side_(side), x0_(x0), y0_(y0) {
    const double w = std::max(x1 - x0, 1e-30), h = std::max(y1 - y0, 1e-30);
    const double cells = std::max<double>(1.0, double(faces));
    cell_ = std::sqrt(w * h / cells) * 1.5;
    if (!(cell_ > 0) || !std::isfinite(cell_)) cell_ = std::max(w, h);
    nx_ = std::clamp<long>(long(w / cell_) + 1, 1, 4096);
    ny_ = std::clamp<long>(long(h / cell_) + 1, 1, 4096);
    cell_ = std::max(w / double(nx_), h / double(ny_)) * (1 + 1e-9);
    buckets_.resize(size_t(nx_ * ny_));
  }
  void sync() {
    const auto& tets = side_.faceTets();
    for (; synced_ < tets.size(); ++synced_) {
      std::array<uint32_t, 3> f;
      if (!side_.planeFace(tets[synced_], &f)) continue;
      double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
      for (uint32_t v : f) {
        const auto p = side_.xy(v);
        for (int k = 0; k < 2; ++k) lo[k] = std::min(lo[k], p[size_t(k)]), hi[k] = std::max(hi[k], p[size_t(k)]);
      }
      forCells(lo, hi, [&](size_t c) { buckets_[c].push_back(tets[synced_]); });
    }
  }
  /// Alive face tets whose bucket overlaps the box, each once, in increasing id.
  std::vector<uint32_t> query(const double lo[2], const double hi[2]) {
    sync();
    std::vector<uint32_t> out;
    forCells(lo, hi, [&](size_t c) {
      for (uint32_t t : buckets_[c]) out.push_back(t);
    });
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
  }

 private:
  template <class F>
  void forCells(const double lo[2], const double hi[2], F f) const {
    const long i0 = std::clamp<long>(long(std::floor((lo[0] - x0_) / cell_)), 0, nx_ - 1);
    const long i1 = std::clamp<long>(long(std::floor((hi[0] - x0_) / cell_)), 0, nx_ - 1);
    const long j0 = std::clamp<long>(long(std::floor((lo[1] - y0_) / cell_)), 0, ny_ - 1);
    const long j1 = std::clamp<long>(long(std::floor((hi[1] - y0_) / cell_)), 0, ny_ - 1);
    for (long j = j0; j <= j1; ++j)
      for (long i = i0; i <= i1; ++i) f(size_t(j * nx_ + i));
  }

  const Side& side_;
  double x0_, y0_, cell_ = 1;
  long nx_ = 1, ny_ = 1;
  std::vector<std::vector<uint32_t>> buckets_;
  size_t synced_ = 0;
};

/// The work on one side: insertion, constraint recovery, Delaunay flips.
class SideWork {
 public:
  SideWork(Side& side, FaceGrid& grid, std::set<Segment>& constraints, PlaneFlipStats& stats)
      : side_(side), grid_(grid), constraints_(constraints), stats_(stats) {}

  /// Inserts a vertex at (x, y) if it lies in a plane face or inside a plane edge; nothing when
  /// it is outside the side's region or already a vertex.
  Status insert(float x, float y) {
    if (side_.vertexAt(xyKey(x, y)) != UINT32_MAX) return Status::ok();
    const std::array<double, 2> p{double(x), double(y)};
    const double box[2] = {p[0], p[1]};
    for (uint32_t t : grid_.query(box, box)) {
      std::array<uint32_t, 3> f;
      if (!side_.planeFace(t, &f)) continue;
      int o[3], zeros = 0;
      bool outside = false;
      for (int k = 0; k < 3; ++k) {
        o[k] = side_.orientPoint(f[size_t(k)], f[size_t((k + 1) % 3)], p);
        if (o[k] < 0) outside = true;
        if (o[k] == 0) ++zeros;
      }
      if (outside) continue;
      if (zeros >= 2) return Status::ok();  // a vertex (different bits, same point: -0 only)
      if (zeros == 0) return splitFace(t, x, y);
      for (int k = 0; k < 3; ++k)
        if (o[k] == 0) return splitEdge(f[size_t(k)], f[size_t((k + 1) % 3)], x, y);
    }
    return Status::ok();
  }

  enum class Recovery { kPresent, kOutside, kRecovered, kLeft };

  /// Makes the segment between the vertices at ku and kv edges of the side (split where it runs
  /// through a vertex) when it runs through the side's region. `constrain`: the pieces of a
  /// split segment become constraints.
  Recovery recover(XYKey ku, XYKey kv, bool constrain, int depth = 0) {
    const uint32_t u = side_.vertexAt(ku), v = side_.vertexAt(kv);
    if (u == UINT32_MAX || v == UINT32_MAX || u == v) return Recovery::kOutside;
    if (side_.hasEdge(u, v)) return Recovery::kPresent;
    const auto pu = side_.xy(u), pv = side_.xy(v);
    const double lo[2] = {std::min(pu[0], pv[0]), std::min(pu[1], pv[1])};
    const double hi[2] = {std::max(pu[0], pv[0]), std::max(pu[1], pv[1])};
    std::vector<std::pair<uint32_t, uint32_t>> crossing;
    for (uint32_t t : grid_.query(lo, hi)) {
      std::array<uint32_t, 3> f;
      if (!side_.planeFace(t, &f)) continue;
      for (int k = 0; k < 3; ++k) {
        const uint32_t w = f[size_t(k)];
        if (w != u && w != v && side_.orient(u, v, w) == 0 && strictlyBetween(u, v, w)) {
          // The segment passes through a vertex: recover both halves.
          if (depth >= 64) return Recovery::kLeft;
          const XYKey kw = side_.keyOf(w);
          if (constrain) {
            constraints_.insert(segment(ku, kw));
            constraints_.insert(segment(kw, kv));
          }
          const Recovery first = recover(ku, kw, constrain, depth + 1);
          const Recovery second = recover(kw, kv, constrain, depth + 1);
          if (first == Recovery::kLeft || second == Recovery::kLeft) return Recovery::kLeft;
          if (first == Recovery::kRecovered || second == Recovery::kRecovered)
            return Recovery::kRecovered;
          return first == Recovery::kOutside || second == Recovery::kOutside ? Recovery::kOutside
                                                                             : Recovery::kPresent;
        }
        const uint32_t x = f[size_t(k)], y = f[size_t((k + 1) % 3)];
        if (crosses(u, v, x, y)) crossing.emplace_back(std::min(x, y), std::max(x, y));
      }
    }
    std::sort(crossing.begin(), crossing.end());
    crossing.erase(std::unique(crossing.begin(), crossing.end()), crossing.end());
    if (crossing.empty()) return Recovery::kOutside;
    std::vector<uint32_t> tets, thirds;
    for (const auto& [x, y] : crossing) {
      side_.planeFaces(x, y, &tets, &thirds);
      if (tets.size() != 2) return Recovery::kOutside;  // the segment leaves the region
    }
    std::deque<std::pair<uint32_t, uint32_t>> queue(crossing.begin(), crossing.end());
    size_t stuck = 0, rounds = 0;
    const size_t max_rounds = 32 * (crossing.size() + 8);
    while (!queue.empty()) {
      if (stuck > 2 * queue.size() + 4 || ++rounds > max_rounds) return Recovery::kLeft;
      const auto [x, y] = queue.front();
      queue.pop_front();
      side_.planeFaces(x, y, &tets, &thirds);
      if (tets.size() != 2) continue;  // gone (flipped away already)
      const uint32_t b = thirds[0], e = thirds[1];
      if (!convex(x, y, b, e) || !flip(x, y)) {
        queue.emplace_back(x, y);
        ++stuck;
        continue;
      }
      stuck = 0;
      if (crosses(u, v, b, e)) queue.emplace_back(std::min(b, e), std::max(b, e));
    }
    return side_.hasEdge(u, v) ? Recovery::kRecovered : Recovery::kLeft;
  }

  /// Plane edge (a, c) lies between two plane faces whose quad is strictly convex; their third
  /// vertices in *b, *e.
  bool flippable(uint32_t a, uint32_t c, uint32_t* b, uint32_t* e) {
    std::vector<uint32_t> tets, thirds;
    side_.planeFaces(a, c, &tets, &thirds);
    if (tets.size() != 2) return false;
    *b = thirds[0];
    *e = thirds[1];
    return convex(a, c, *b, *e);
  }

  /// Lawson flips to the constrained Delaunay triangulation (perturbed, see plane_flips.h).
  void delaunay() {
    std::vector<std::pair<uint32_t, uint32_t>> stack;
    const auto edges = side_.planeEdges();
    for (auto it = edges.rbegin(); it != edges.rend(); ++it) stack.push_back(*it);
    std::vector<uint32_t> tets, thirds;
    size_t budget = 64 * (edges.size() + 16);
    while (!stack.empty() && budget-- > 0) {
      const auto [a, c] = stack.back();
      stack.pop_back();
      if (constraints_.count(segment(side_.keyOf(a), side_.keyOf(c)))) continue;
      side_.planeFaces(a, c, &tets, &thirds);
      if (tets.size() != 2) continue;
      const uint32_t b = thirds[0], e = thirds[1];
      if (!convex(a, c, b, e) || !wantsFlip(a, c, b, e)) continue;
      if (!flip(a, c)) {
        ++stats_.flips_refused;
        continue;
      }
      const std::pair<uint32_t, uint32_t> around[4] = {{a, b}, {b, c}, {c, e}, {e, a}};
      for (const auto& edge : around) stack.push_back(edge);
    }
  }

 private:
  bool strictlyBetween(uint32_t u, uint32_t v, uint32_t w) const {
    const auto pu = side_.xy(u), pv = side_.xy(v), pw = side_.xy(w);
    const int axis = std::abs(pv[0] - pu[0]) >= std::abs(pv[1] - pu[1]) ? 0 : 1;
    const double lo = std::min(pu[size_t(axis)], pv[size_t(axis)]);
    const double hi = std::max(pu[size_t(axis)], pv[size_t(axis)]);
    return pw[size_t(axis)] > lo && pw[size_t(axis)] < hi;
  }
  /// Segments (u, v) and (x, y) cross at one point inside both.
  bool crosses(uint32_t u, uint32_t v, uint32_t x, uint32_t y) const {
    if (x == u || x == v || y == u || y == v) return false;
    const int a = side_.orient(u, v, x), b = side_.orient(u, v, y);
    const int c = side_.orient(x, y, u), d = side_.orient(x, y, v);
    return a * b < 0 && c * d < 0;
  }
  /// The quad a, b, c, e (diagonal a-c, b and e on either side) is strictly convex.
  bool convex(uint32_t a, uint32_t c, uint32_t b, uint32_t e) const {
    return side_.orient(b, e, a) * side_.orient(b, e, c) < 0;
  }
  bool wantsFlip(uint32_t a, uint32_t c, uint32_t b, uint32_t e) const {
    uint32_t p = a, q = b, r = c;
    if (side_.orient(p, q, r) < 0) std::swap(q, r);
    const auto pp = side_.xy(p), pq = side_.xy(q), pr = side_.xy(r), pe = side_.xy(e);
    const int in = incircle(pp.data(), pq.data(), pr.data(), pe.data());
    if (in != 0) return in > 0;
    // Cocircular: the Delaunay diagonal of the perturbed points runs through the first point.
    uint32_t first = a;
    for (uint32_t w : {b, c, e})
      if (side_.lexLess(w, first)) first = w;
    return first == b || first == e;
  }

  Status splitFace(uint32_t t, float x, float y) {
    const auto old = side_.tet(t);
    std::vector<std::array<uint32_t, 4>> pieces;
    const uint32_t v = side_.addVertex(x, y);
    for (int k = 0; k < 4; ++k) {
      if (!side_.onPlane(old[size_t(k)])) continue;
      auto piece = old;
      piece[size_t(k)] = v;
      if (!side_.positive(piece))
        return Status(StatusCode::kInternal, "splitting a plane face makes a non-positive tet");
      pieces.push_back(piece);
    }
    side_.kill(t);
    for (const auto& piece : pieces) side_.add(piece);
    ++stats_.inserted_in_faces;
    return Status::ok();
  }

  Status splitEdge(uint32_t a, uint32_t b, float x, float y) {
    const auto tets = side_.star(a, b);
    const uint32_t v = side_.addVertex(x, y);
    std::vector<std::array<uint32_t, 4>> pieces;
    for (uint32_t t : tets) {
      const auto old = side_.tet(t);
      for (uint32_t end : {a, b}) {
        auto piece = old;
        for (auto& w : piece)
          if (w == end) w = v;
        if (!side_.positive(piece))
          return Status(StatusCode::kInternal, "splitting a plane edge makes a non-positive tet");
        pieces.push_back(piece);
      }
    }
    for (uint32_t t : tets) side_.kill(t);
    for (const auto& piece : pieces) side_.add(piece);
    const XYKey ka = side_.keyOf(a), kb = side_.keyOf(b), kv = side_.keyOf(v);
    if (constraints_.count(segment(ka, kb))) {
      constraints_.insert(segment(ka, kv));
      constraints_.insert(segment(kv, kb));
    }
    ++stats_.inserted_on_edges;
    return Status::ok();
  }

  /// Sorted faces with their orientation sums (a face shared by two tets cancels).
  using Oriented = std::vector<std::pair<std::array<uint32_t, 3>, int>>;

  /// Adds the outward faces of positive tet q to `faces` (+1 / -1 by the parity of the face's
  /// vertex order against its sorted order), unmerged: boundaryOffPlane sums them.
  static void addFaces(const std::array<uint32_t, 4>& q, Oriented& faces) {
    forFaces(q, [&](const std::array<uint32_t, 3>& f, int sign) { faces.push_back({f, sign}); });
  }
  /// Calls visit(sorted face, sign) for each outward face of tet q.
  template <typename Visit>
  static void forFaces(const std::array<uint32_t, 4>& q, Visit&& visit) {
    const std::array<uint32_t, 3> out[4] = {
        {q[1], q[2], q[3]}, {q[0], q[3], q[2]}, {q[0], q[1], q[3]}, {q[0], q[2], q[1]}};
    for (auto f : out) {
      int sign = 1;
      if (f[0] > f[1]) std::swap(f[0], f[1]), sign = -sign;
      if (f[1] > f[2]) std::swap(f[1], f[2]), sign = -sign;
      if (f[0] > f[1]) std::swap(f[0], f[1]), sign = -sign;
      visit(f, sign);
    }
  }
  /// A signed sum of hashes of `q`'s outward faces off the plane (faces shared by two tets of a
  /// set cancel in the set's sum). Two sets with the same boundary off the plane have the same
  /// sum, so a different sum rejects a candidate exactly; an equal one is confirmed by
  /// boundaryOffPlane.
  uint64_t faceHash(const std::array<uint32_t, 4>& q) const {
    uint64_t sum = 0;
    forFaces(q, [&](const std::array<uint32_t, 3>& f, int sign) {
      if (side_.onPlane(f[0]) && side_.onPlane(f[1]) && side_.onPlane(f[2])) return;
      // splitmix64 of the three ids.
      uint64_t h = (uint64_t(f[0]) << 32 | f[1]) ^ (uint64_t(f[2]) * 0x9E3779B97F4A7C15ull);
      h += 0x9E3779B97F4A7C15ull;
      h = (h ^ (h >> 30)) * 0xBF58476D1CE4E5B9ull;
      h = (h ^ (h >> 27)) * 0x94D049BB133111EBull;
      h ^= h >> 31;
      sum += sign > 0 ? h : 0 - h;
    });
    return sum;
  }

  /// The boundary of `faces` off the plane (faces on the plane are the ones a flip changes):
  /// the faces whose sums are not zero, in sorted order.
  void boundaryOffPlane(Oriented& faces, Oriented& out) const {
    std::sort(faces.begin(), faces.end());
    out.clear();
    for (size_t i = 0; i < faces.size();) {
      int sum = 0;
      size_t j = i;
      for (; j < faces.size() && faces[j].first == faces[i].first; ++j) sum += faces[j].second;
      const auto& f = faces[i].first;
      if (sum != 0 && !(side_.onPlane(f[0]) && side_.onPlane(f[1]) && side_.onPlane(f[2])))
        out.push_back({f, sum});
      i = j;
    }
  }

  /// Flips plane edge (a, c) between plane faces (a, c, b) and (a, c, e) when the edge's star
  /// has a positive tiling with edge (b, e). The star's link is a path b, r_1 .. r_m, e with every
  /// r_i on the other plane. Candidates: a "sheet" from (b, e) to the path, fanned from b up to
  /// r_j and from e after it, splits the star into the cones from a and from c over it; the two
  /// halves may use different sheets j_a, j_c, with the T2 tets (b, e, r_i, r_i+1) between them.
  /// The first candidate (in j_a, j_c order) whose tets are all positive and whose boundary off
  /// the plane is the star's is taken: that makes it a tiling of the star.
  bool flip(uint32_t a, uint32_t c) {
    if (side_.knownUnflippable(a, c)) return false;
    std::vector<uint32_t> star;
    std::vector<std::array<uint32_t, 4>> first;
    if (!tilings(a, c, &star, [&](const std::vector<std::array<uint32_t, 4>>& made) {
          first = made;
          return true;
        })) {
      side_.noteUnflippable(a, c);
      return false;
    }
    apply(star, first);
    return true;
  }

 public:
  /// The positive tilings of the star of plane edge (a, c) that flip it (see flip()), each
  /// passed to `visit` in (j_a, j_c) order until it returns true; false when there is none or
  /// the star is not a flippable one. `star` receives the star's tets.
  template <typename Visit>
  bool tilings(uint32_t a, uint32_t c, std::vector<uint32_t>* star_out, Visit&& visit) {
    side_.planeFaces(a, c, &tets_, &thirds_);
    if (tets_.size() != 2) return false;
    const uint32_t b = thirds_[0], e = thirds_[1];
    side_.star(a, c, star_out);
    const std::vector<uint32_t>& star = *star_out;
    // The link path from b to e: each star tet's two other vertices joined, both ways, in the
    // star's order (a vertex's neighbours are visited in that order).
    link_.clear();
    old_faces_.clear();
    for (uint32_t t : star) {
      const auto q = side_.tet(t);
      uint32_t other[2], n = 0;
      for (uint32_t v : q)
        if (v != a && v != c) other[n++ % 2] = v;
      if (n != 2) return false;
      link_.emplace_back(other[0], other[1]);
      link_.emplace_back(other[1], other[0]);
      addFaces(q, old_faces_);
    }
    path_.assign(1, b);
    for (uint32_t prev = UINT32_MAX, at = b; at != e;) {
      uint32_t step = UINT32_MAX;
      size_t next = 0;
      for (const auto& [from, to] : link_)
        if (from == at) {
          ++next;
          if (to != prev) step = to;
        }
      if (step == UINT32_MAX || path_.size() > star.size() + 1) return false;
      if (next > 2 || (at == b && next != 1)) return false;
      prev = at;
      at = step;
      path_.push_back(at);
    }
    const std::vector<uint32_t>& path = path_;
    if (path.size() != star.size() + 1) return false;
    const size_t m = path.size() - 2;  // r_1 .. r_m = path[1 .. m]
    for (size_t i = 1; i <= m; ++i)
      if (side_.onPlane(path[i])) return false;
    boundaryOffPlane(old_faces_, old_boundary_);
    uint64_t old_hash = 0;
    for (uint32_t t : star) old_hash += faceHash(side_.tet(t));

    // The sheet through r_j has m triangles: (b, r_i, r_i+1) for i < j, (b, r_j, e), then
    // (r_i, r_i+1, e) for i >= j.
    auto sheetTriangle = [&](size_t j, size_t k) -> std::array<uint32_t, 3> {
      const size_t i = k + 1;  // k = 0 .. m - 1
      if (i < j) return {b, path[i], path[i + 1]};
      if (i == j) return {b, path[j], e};
      return {path[i - 1], path[i], e};
    };
    // A tet made positive (swapping its first two vertices when it is not); false when neither
    // order is.
    auto orient = [&](std::array<uint32_t, 4>& q) {
      if (side_.positive(q)) return true;
      std::swap(q[0], q[1]);
      return side_.positive(q);
    };
    // The cones from a and from c over each sheet, and the T2 tets between sheets, oriented
    // once (a candidate is the cone of a over sheet ja, that of c over sheet jc and the T2 tets
    // between them; it is positive when its three parts are). Cone j's tets: [j * m, j * m + m).
    cone_a_.resize((m + 1) * m);
    cone_c_.resize((m + 1) * m);
    cone_ok_.assign(2 * (m + 1), 0);  // [j]: a's, [m + 1 + j]: c's
    hashes_.assign(3 * (m + 1), 0);   // [j]: a's, [m + 1 + j]: c's, [2 (m + 1) + i]: between
    for (size_t j = 1; j <= m; ++j) {
      bool ok_a = true, ok_c = true;
      for (size_t k = 0; k < m; ++k) {
        const auto f = sheetTriangle(j, k);
        std::array<uint32_t, 4> qa{f[0], f[1], f[2], a}, qc{f[0], f[1], f[2], c};
        ok_a = ok_a && orient(qa);
        ok_c = ok_c && orient(qc);
        cone_a_[j * m + k] = qa;
        cone_c_[j * m + k] = qc;
      }
      cone_ok_[j] = ok_a;
      cone_ok_[m + 1 + j] = ok_c;
      if (ok_a)
        for (size_t k = 0; k < m; ++k) hashes_[j] += faceHash(cone_a_[j * m + k]);
      if (ok_c)
        for (size_t k = 0; k < m; ++k) hashes_[m + 1 + j] += faceHash(cone_c_[j * m + k]);
    }
    between_.resize(m + 1);
    between_ok_.assign(m + 1, 0);
    for (size_t i = 1; i < m; ++i) {
      between_[i] = {b, e, path[i], path[i + 1]};
      between_ok_[i] = orient(between_[i]);
      if (between_ok_[i]) hashes_[2 * (m + 1) + i] = faceHash(between_[i]);
    }
    bool any = false;
    for (size_t ja = 1; ja <= m; ++ja) {
      if (!cone_ok_[ja]) continue;
      for (size_t jc = 1; jc <= m; ++jc) {
        if (!cone_ok_[m + 1 + jc]) continue;
        bool ok = true;
        uint64_t hash = hashes_[ja] + hashes_[m + 1 + jc];
        for (size_t i = std::min(ja, jc); i < std::max(ja, jc) && ok; ++i) {
          ok = between_ok_[i];
          hash += hashes_[2 * (m + 1) + i];
        }
        if (!ok || hash != old_hash) continue;
        made_.assign(cone_a_.begin() + ptrdiff_t(ja * m), cone_a_.begin() + ptrdiff_t(ja * m + m));
        made_.insert(made_.end(), cone_c_.begin() + ptrdiff_t(jc * m),
                     cone_c_.begin() + ptrdiff_t(jc * m + m));
        for (size_t i = std::min(ja, jc); i < std::max(ja, jc); ++i) made_.push_back(between_[i]);
        new_faces_.clear();
        for (const auto& q : made_) addFaces(q, new_faces_);
        boundaryOffPlane(new_faces_, new_boundary_);
        if (new_boundary_ != old_boundary_) continue;
        any = true;
        if (visit(made_)) return true;
      }
    }
    return any;
  }

  /// Replaces the star's tets by `made` (a tiling from tilings()).
  void apply(const std::vector<uint32_t>& star, const std::vector<std::array<uint32_t, 4>>& made) {
    for (uint32_t t : star) side_.kill(t);
    for (const auto& q : made) side_.add(q);
    ++stats_.flips;
  }

 private:
  Side& side_;
  FaceGrid& grid_;
  std::set<Segment>& constraints_;
  PlaneFlipStats& stats_;
  // tilings()'s scratch (no visit calls back into it).
  std::vector<uint32_t> tets_, thirds_, path_;
  std::vector<std::pair<uint32_t, uint32_t>> link_;
  Oriented old_faces_, new_faces_, old_boundary_, new_boundary_;
  std::vector<std::array<uint32_t, 4>> cone_a_, cone_c_, between_, made_;
  std::vector<uint8_t> cone_ok_, between_ok_;
  std::vector<uint64_t> hashes_;
};

}  // namespace

Status flipSharedPlane(SlabMesh& below, SlabMesh& above, PlaneFlipStats* stats) {
  PlaneFlipStats local;
  Side sides[2] = {Side(below, /*top=*/true), Side(above, /*top=*/false)};
  // Each side's plane-face vertices (as float xy and input id) and its region's boundary edges.
  struct Point {
    float x, y;
  };
  std::vector<Point> points[2];
  std::set<Segment> constraints;
  double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
  size_t faces[2] = {0, 0};
  for (int s = 0; s < 2; ++s) {
    Side& side = sides[s];
    std::set<XYKey> seen;
    std::map<Segment, int> edge_uses;
    for (uint32_t t : side.faceTets()) {
      std::array<uint32_t, 3> f;
      if (!side.planeFace(t, &f)) continue;
      ++faces[s];
      for (int k = 0; k < 3; ++k) {
        const uint32_t v = f[size_t(k)];
        ++edge_uses[segment(side.keyOf(v), side.keyOf(f[size_t((k + 1) % 3)]))];
        if (!seen.insert(side.keyOf(v)).second) continue;
        const float* p = &side.slab().positions[3 * size_t(v)];
        points[s].push_back({p[0], p[1]});
        for (int a = 0; a < 2; ++a)
          lo[a] = std::min(lo[a], double(p[a])), hi[a] = std::max(hi[a], double(p[a]));
      }
    }
    for (const auto& [seg, uses] : edge_uses)
      if (uses == 1) constraints.insert(seg);
    std::sort(points[s].begin(), points[s].end(), [](const Point& p, const Point& q) {
      return p.x < q.x || (p.x == q.x && p.y < q.y);
    });
  }
  if (faces[0] == 0 || faces[1] == 0) {
    if (stats) *stats = local;
    return Status::ok();
  }
  const std::set<Segment> contour = constraints;
  FaceGrid grids[2] = {FaceGrid(sides[0], lo[0], lo[1], hi[0], hi[1], faces[0]),
                       FaceGrid(sides[1], lo[0], lo[1], hi[0], hi[1], faces[1])};
  // Sides that already agree are left alone (so that conforming twice changes nothing): every
  // face of one side that the other lacks lies outside the other's region.
  bool agree = true;
  for (int s = 0; s < 2 && agree; ++s) {
    std::set<std::array<XYKey, 3>> theirs;
    for (uint32_t t : sides[1 - s].faceTets()) {
      std::array<uint32_t, 3> f;
      if (!sides[1 - s].planeFace(t, &f)) continue;
      std::array<XYKey, 3> k{sides[1 - s].keyOf(f[0]), sides[1 - s].keyOf(f[1]),
                             sides[1 - s].keyOf(f[2])};
      std::sort(k.begin(), k.end());
      theirs.insert(k);
    }
    for (uint32_t t : sides[s].faceTets()) {
      std::array<uint32_t, 3> f;
      if (!sides[s].planeFace(t, &f)) continue;
      std::array<XYKey, 3> k{sides[s].keyOf(f[0]), sides[s].keyOf(f[1]), sides[s].keyOf(f[2])};
      std::sort(k.begin(), k.end());
      if (theirs.count(k)) continue;
      // Its centroid inside a face of the other side: they differ there.
      std::array<double, 2> c{0, 0};
      for (uint32_t v : f) {
        const auto p = sides[s].xy(v);
        c[0] += p[0] / 3, c[1] += p[1] / 3;
      }
      const double box[2] = {c[0], c[1]};
      for (uint32_t u : grids[1 - s].query(box, box)) {
        std::array<uint32_t, 3> g;
        if (!sides[1 - s].planeFace(u, &g)) continue;
        bool inside = true;
        for (int j = 0; j < 3; ++j)
          if (sides[1 - s].orientPoint(g[size_t(j)], g[size_t((j + 1) % 3)], c) <= 0)
            inside = false;
        if (inside) {
          agree = false;
          break;
        }
      }
      if (!agree) break;
    }
  }
  if (agree) {
    if (stats) *stats = local;
    return Status::ok();
  }
  SideWork work[2] = {SideWork(sides[0], grids[0], constraints, local),
                      SideWork(sides[1], grids[1], constraints, local)};
  for (int s = 0; s < 2; ++s)
    for (const Point& p : points[1 - s]) TETLOD_RETURN_IF_ERROR(work[s].insert(p.x, p.y));
  // Where the two sides already share an edge, it stays: the flips below only change what
  // differs (each flip adds tets), and both sides see the same set of shared edges, so they
  // still head for the same constrained triangulation where they differ.
  {
    std::set<Segment> edges[2];
    for (int s = 0; s < 2; ++s)
      for (uint32_t t : sides[s].faceTets()) {
        std::array<uint32_t, 3> f;
        if (!sides[s].planeFace(t, &f)) continue;
        for (int k = 0; k < 3; ++k)
          edges[s].insert(segment(sides[s].keyOf(f[size_t(k)]), sides[s].keyOf(f[size_t((k + 1) % 3)])));
      }
    for (const Segment& e : edges[0])
      if (edges[1].count(e)) constraints.insert(e);
  }
  for (int s = 0; s < 2; ++s) {
    for (const Segment& seg : contour) {
      const auto r = work[s].recover(seg.first, seg.second, /*constrain=*/true);
      if (r == SideWork::Recovery::kRecovered) ++local.constraints_recovered;
      if (r == SideWork::Recovery::kLeft) ++local.constraints_left;
    }
    work[s].delaunay();
  }
  // Where a side could not take a Delaunay flip, the other side may take the opposite one:
  // each side recovers the other's plane edges (inside its region), twice round.
  for (int round = 0; round < 2; ++round) {
    for (int s = 0; s < 2; ++s) {
      const auto edges = sides[1 - s].planeEdges();
      for (const auto& [a, b] : edges) {
        std::vector<uint32_t> tets, thirds;
        sides[1 - s].planeFaces(a, b, &tets, &thirds);
        if (tets.empty()) continue;  // an edge of a tet touching the plane along it only
        work[s].recover(sides[1 - s].keyOf(a), sides[1 - s].keyOf(b), /*constrain=*/false);
      }
    }
  }
  for (Side& side : sides)
    if (side.changed()) side.finish();
  if (stats) *stats = local;
  return Status::ok();
}

Status improvePlaneQuality(SlabMesh* below, SlabMesh* above, double target_deg,
                           PlaneQualityStats* stats) {
  if (!below && !above) return Status::ok();
  std::vector<std::unique_ptr<Side>> sides;
  if (below) sides.push_back(std::make_unique<Side>(*below, /*top=*/true));
  if (above) sides.push_back(std::make_unique<Side>(*above, /*top=*/false));
  PlaneFlipStats flip_stats;
  std::set<Segment> no_constraints;
  std::vector<std::unique_ptr<FaceGrid>> grids;
  std::vector<std::unique_ptr<SideWork>> work;
  auto quality = [](const Side& side, const std::array<uint32_t, 4>& q) {
    const auto a = side.xyz(q[0]), b = side.xyz(q[1]), c = side.xyz(q[2]), d = side.xyz(q[3]);
    return minDihedralDeg(a.data(), b.data(), c.data(), d.data());
  };
  // Candidates: the plane edges of the tets below the target, worst tet first.
  std::map<Segment, double> worst;
  for (auto& side : sides) {
    double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
    size_t faces = 0;
    for (uint32_t t = 0; t < side->tetSlots(); ++t) {
      if (!side->alive(t)) continue;
      const auto q = side->tet(t);
      uint32_t on[4], n = 0;
      for (uint32_t v : q)
        if (side->onPlane(v)) {
          on[n++] = v;
          const auto p = side->xy(v);
          for (int k = 0; k < 2; ++k) lo[k] = std::min(lo[k], p[size_t(k)]), hi[k] = std::max(hi[k], p[size_t(k)]);
        }
      if (n == 3) ++faces;
      if (n < 2) continue;
      const double qt = quality(*side, q);
      if (!(qt < target_deg)) continue;
      for (uint32_t i = 0; i < n; ++i)
        for (uint32_t j = i + 1; j < n; ++j) {
          const Segment seg = segment(side->keyOf(on[i]), side->keyOf(on[j]));
          auto [it, inserted] = worst.emplace(seg, qt);
          if (!inserted) it->second = std::min(it->second, qt);
        }
    }
    if (!(lo[0] <= hi[0])) lo[0] = lo[1] = hi[0] = hi[1] = 0;
    grids.push_back(std::make_unique<FaceGrid>(*side, lo[0], lo[1], hi[0], hi[1], faces));
    work.push_back(std::make_unique<SideWork>(*side, *grids.back(), no_constraints, flip_stats));
  }
  std::vector<std::pair<double, Segment>> order;
  for (const auto& [seg, q] : worst) order.push_back({q, seg});
  std::sort(order.begin(), order.end());
  PlaneQualityStats local;
  struct Plan {
    size_t side;
    std::vector<uint32_t> star;
    std::vector<std::array<uint32_t, 4>> made;
  };
  std::vector<Plan> plans;
  for (const auto& [q0, seg] : order) {
    (void)q0;
    ++local.candidates;
    plans.clear();
    bool ok = true, any = false;
    XYKey diagonal[2] = {0, 0};
    double before = 180, after = 180;
    for (size_t s = 0; s < sides.size() && ok; ++s) {
      Side& side = *sides[s];
      const uint32_t a = side.vertexAt(seg.first), c = side.vertexAt(seg.second);
      if (a == UINT32_MAX || c == UINT32_MAX || !side.hasEdge(a, c)) continue;
      uint32_t b, e;
      if (!work[s]->flippable(a, c, &b, &e)) {
        ok = false;  // a contour edge, or a reflex quad, on this side
        break;
      }
      const Segment diag = segment(side.keyOf(b), side.keyOf(e));
      if (any && (diag.first != diagonal[0] || diag.second != diagonal[1])) {
        ok = false;  // the two sides differ here (cannot happen on a conforming plane)
        break;
      }
      diagonal[0] = diag.first;
      diagonal[1] = diag.second;
      any = true;
      Plan plan{s, {}, {}};
      double best = -1;
      const bool found = work[s]->tilings(a, c, &plan.star, [&](const auto& made) {
        double m = 180;
        for (const auto& q : made) m = std::min(m, quality(side, q));
        if (m > best) {
          best = m;
          plan.made = made;
        }
        return false;
      });
      if (!found) {
        ok = false;
        break;
      }
      for (uint32_t t : plan.star) before = std::min(before, quality(side, side.tet(t)));
      after = std::min(after, best);
      plans.push_back(std::move(plan));
    }
    if (!ok || !any || !(after > before + 1e-6)) continue;
    for (const Plan& plan : plans) work[plan.side]->apply(plan.star, plan.made);
    ++local.flips;
  }
  for (auto& side : sides)
    if (side->changed()) side->finish();
  if (stats) {
    stats->flips += local.flips;
    stats->candidates += local.candidates;
  }
  return Status::ok();
}

}  // namespace tetlod::lod::detail
