// Contour thinning on a kept plane (thinPlaneContours): greedy in-plane vertex removal on the
// contour graph of both regions of a plane section, with an error bound, fixed junctions,
// pinches and sharp corners, and exact (orient2d) checks that no removal makes two contour
// segments cross or touch or sweeps a segment over a contour vertex (step 2 of
// lod/LAYERED_SIMPLIFIER_PLAN.md).
//
// Method:
// - Local vertex ids are the distinct contour vertices in increasing mesh index, so every
//   tie-break "by vertex index" is a tie-break by local id.
// - The contour graph is the union of the undirected loop edges of both regions. Each current
//   edge remembers the original vertices it replaces (its chain), so the error of a removal
//   a-v-b -> a-b is the largest distance of chain(a-v), v and chain(v-b) to the segment a-b.
// - Sharp corners are found once on the original loops: the turning angle at loop index i is
//   180 degrees minus the angle between the directions to the first loop vertices behind and
//   ahead whose arc length is > feature scale (at most (n-1)/2 steps away on each side). Near a
//   corner its neighbours turn too, so only the peaks count: a vertex is sharp when its turning
//   is above the limit, no smaller than that of any vertex within the feature scale along the
//   loop, and its own two edges are not collinear.
// - A uniform grid over the plane's contour bounding box holds the current edges (by bounding
//   box; removed edges are flagged, not erased) and the vertices, so each removal is tested only
//   against the segments and vertices near it.
// - Greedy passes: every removable vertex goes into a heap by (error, id); a popped entry with
//   an outdated stamp is skipped; the geometric tests run on pop; after a removal the two
//   neighbours are re-evaluated. Passes repeat while one removes something (a rejection for
//   intersection may be lifted by a later removal). The reasons the remaining vertices stay are
//   evaluated once at the end for the stats.
#include "tetlod/lod/contour_thinning.h"

#include <algorithm>
#include <cmath>
#include <queue>
#include <string>
#include <tuple>
#include <unordered_map>

#include "plane_geometry.h"
#include "tetlod/lod/predicates.h"

namespace tetlod::lod {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr uint32_t kNone = UINT32_MAX;

struct Pt {
  double x = 0, y = 0;
};

int orient(const Pt& a, const Pt& b, const Pt& c) {
  const double pa[2] = {a.x, a.y}, pb[2] = {b.x, b.y}, pc[2] = {c.x, c.y};
  return orient2d(pa, pb, pc);
}

/// p collinear with a-b (checked by the caller) and within the closed segment.
bool withinCollinear(const Pt& a, const Pt& b, const Pt& p) {
  return std::min(a.x, b.x) <= p.x && p.x <= std::max(a.x, b.x) && std::min(a.y, b.y) <= p.y &&
         p.y <= std::max(a.y, b.y);
}

/// Closed segments a-b and c-d share a point.
bool segmentsMeet(const Pt& a, const Pt& b, const Pt& c, const Pt& d) {
  const int o1 = orient(a, b, c), o2 = orient(a, b, d);
  const int o3 = orient(c, d, a), o4 = orient(c, d, b);
  if (o1 * o2 < 0 && o3 * o4 < 0) return true;
  if (o1 == 0 && withinCollinear(a, b, c)) return true;
  if (o2 == 0 && withinCollinear(a, b, d)) return true;
  if (o3 == 0 && withinCollinear(c, d, a)) return true;
  if (o4 == 0 && withinCollinear(c, d, b)) return true;
  return false;
}

/// Distance of p to the closed segment a-b; exactly 0 for a point of the segment.
double segmentDistance(const Pt& a, const Pt& b, const Pt& p) {
  const double pa[2] = {a.x, a.y}, pb[2] = {b.x, b.y}, pp[2] = {p.x, p.y};
  return detail::segmentDistance2d(pa, pb, pp);
}

enum class Verdict { kOk, kJunction, kPinch, kSharp, kDegenerate, kError, kIntersect };

struct Edge {
  uint32_t a, b;
  bool alive = true;
  std::vector<uint32_t> chain;  ///< original vertices (local ids) this edge replaces
};

uint64_t localKey(uint32_t a, uint32_t b) {
  if (a > b) std::swap(a, b);
  return (uint64_t(a) << 32) | b;
}

class Thinner {
 public:
  Thinner(const PlaneSection& section, const TetMesh& mesh, const ContourThinningOptions& options)
      : section_(section), mesh_(mesh), options_(options) {}

  StatusOr<ThinnedPlane> run();

 private:
  Status collect();
  void findSharp(double scale);
  void buildGrid();
  uint32_t cellX(double x) const;
  uint32_t cellY(double y) const;
  void insertEdge(uint32_t e);
  uint32_t addEdge(uint32_t a, uint32_t b, std::vector<uint32_t> chain);
  Verdict evaluate(uint32_t v, bool geometry, double* error);
  bool crossesAny(uint32_t a, uint32_t b, uint32_t skip1, uint32_t skip2);
  bool sweepsVertex(uint32_t a, uint32_t v, uint32_t b);
  void remove(uint32_t v, double error);

  const PlaneSection& section_;
  const TetMesh& mesh_;
  const ContourThinningOptions& options_;
  double tolerance_ = 0;

  std::vector<const ContourLoop*> loops_;  // below loops, then above loops
  std::vector<uint8_t> loop_region_;
  std::vector<size_t> loop_size_;
  std::vector<uint32_t> vertices_;  // local id -> mesh vertex
  std::vector<Pt> pos_;
  std::vector<std::array<uint32_t, 2>> vertex_loops_;  // per region: a loop holding it or kNone
  std::vector<uint8_t> pinch_, sharp_, alive_;
  std::vector<std::vector<uint32_t>> nbr_;  // current neighbours
  std::vector<Edge> edges_;
  std::unordered_map<uint64_t, uint32_t> edge_of_;  // alive edges by local key

  double min_x_ = 0, min_y_ = 0, cell_ = 1;
  uint32_t nx_ = 1, ny_ = 1;
  std::vector<std::vector<uint32_t>> edge_cells_, vertex_cells_;
  std::vector<uint32_t> edge_seen_;
  uint32_t seen_stamp_ = 0;

  ContourThinningStats stats_;
};

Status Thinner::collect() {
  for (const ContourLoop& l : section_.below.loops) {
    loops_.push_back(&l);
    loop_region_.push_back(0);
  }
  for (const ContourLoop& l : section_.above.loops) {
    loops_.push_back(&l);
    loop_region_.push_back(1);
  }
  const size_t nv = mesh_.vertexCount();
  for (size_t l = 0; l < loops_.size(); ++l) {
    const auto& lv = loops_[l]->vertices;
    const char* region = loop_region_[l] == 0 ? "below" : "above";
    const size_t index = loop_region_[l] == 0 ? l : l - section_.below.loops.size();
    if (lv.size() < 3)
      return Status(StatusCode::kInvalidArgument,
                    "contour thinning: plane " + std::to_string(section_.plane) + ", " + region +
                        " loop " + std::to_string(index) + " has " + std::to_string(lv.size()) +
                        " vertices, expected at least 3");
    for (uint32_t v : lv) {
      if (size_t(v) >= nv)
        return Status(StatusCode::kInvalidArgument,
                      "contour thinning: plane " + std::to_string(section_.plane) + ", " +
                          region + " loop " + std::to_string(index) + ": vertex " +
                          std::to_string(v) + " is not < the mesh's " + std::to_string(nv) +
                          " vertices");
      vertices_.push_back(v);
    }
    loop_size_.push_back(lv.size());
  }
  std::sort(vertices_.begin(), vertices_.end());
  vertices_.erase(std::unique(vertices_.begin(), vertices_.end()), vertices_.end());
  const size_t n = vertices_.size();
  pos_.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const size_t v = vertices_[i];
    pos_[i] = {double(mesh_.positions[3 * v]), double(mesh_.positions[3 * v + 1])};
    if (!std::isfinite(pos_[i].x) || !std::isfinite(pos_[i].y))
      return Status(StatusCode::kInvalidArgument,
                    "contour thinning: plane " + std::to_string(section_.plane) +
                        ": contour vertex " + std::to_string(v) + " has a non-finite position");
  }
  vertex_loops_.assign(n, {kNone, kNone});
  pinch_.assign(n, 0);
  sharp_.assign(n, 0);
  alive_.assign(n, 1);
  nbr_.assign(n, {});
  auto local = [&](uint32_t v) {
    return uint32_t(std::lower_bound(vertices_.begin(), vertices_.end(), v) - vertices_.begin());
  };
  for (size_t l = 0; l < loops_.size(); ++l) {
    const auto& lv = loops_[l]->vertices;
    for (size_t i = 0; i < lv.size(); ++i) {
      const uint32_t a = local(lv[i]), b = local(lv[(i + 1) % lv.size()]);
      uint32_t& owner = vertex_loops_[a][loop_region_[l]];
      if (owner != kNone && owner != uint32_t(l)) pinch_[a] = 1;
      if (owner == kNone) owner = uint32_t(l);
      if (a == b) pinch_[a] = 1;  // a repeated vertex: keep it, it is not a simple chain
      else if (edge_of_.find(localKey(a, b)) == edge_of_.end()) addEdge(a, b, {});
    }
  }
  return Status::ok();
}

uint32_t Thinner::addEdge(uint32_t a, uint32_t b, std::vector<uint32_t> chain) {
  const uint32_t e = uint32_t(edges_.size());
  edges_.push_back({a, b, true, std::move(chain)});
  edge_of_[localKey(a, b)] = e;
  nbr_[a].push_back(b);
  nbr_[b].push_back(a);
  return e;
}

void Thinner::findSharp(double scale) {
  const double limit = options_.sharp_angle_deg;
  if (!(limit < 180.0)) return;
  std::vector<uint32_t> ids;
  std::vector<double> turning;
  for (const ContourLoop* loop : loops_) {
    const auto& lv = loop->vertices;
    const size_t n = lv.size();
    ids.resize(n);
    for (size_t i = 0; i < n; ++i)
      ids[i] = uint32_t(std::lower_bound(vertices_.begin(), vertices_.end(), lv[i]) -
                        vertices_.begin());
    const size_t max_steps = std::max<size_t>(1, (n - 1) / 2);
    turning.assign(n, 0.0);
    for (size_t i = 0; i < n; ++i) {
      const Pt& p = pos_[ids[i]];
      Pt ends[2];
      for (int side = 0; side < 2; ++side) {
        double arc = 0;
        size_t cur = i;
        for (size_t step = 0; step < max_steps; ++step) {
          const size_t next = side == 0 ? (cur + n - 1) % n : (cur + 1) % n;
          arc += std::hypot(pos_[ids[next]].x - pos_[ids[cur]].x,
                            pos_[ids[next]].y - pos_[ids[cur]].y);
          cur = next;
          if (arc > scale) break;
        }
        ends[side] = pos_[ids[cur]];
      }
      const double ux = ends[0].x - p.x, uy = ends[0].y - p.y;
      const double wx = ends[1].x - p.x, wy = ends[1].y - p.y;
      const double angle = std::atan2(std::fabs(ux * wy - uy * wx), ux * wx + uy * wy);
      turning[i] = 180.0 - angle * 180.0 / kPi;
    }
    // A corner is where the turning peaks: above the limit, no smaller than at any vertex within
    // the feature scale on either side, and a real bend at the vertex itself.
    for (size_t i = 0; i < n; ++i) {
      if (!(turning[i] > limit)) continue;
      if (orient(pos_[ids[(i + n - 1) % n]], pos_[ids[i]], pos_[ids[(i + 1) % n]]) == 0) continue;
      bool peak = true;
      for (int side = 0; side < 2 && peak; ++side) {
        double arc = 0;
        size_t cur = i;
        for (size_t step = 0; step < max_steps; ++step) {
          const size_t next = side == 0 ? (cur + n - 1) % n : (cur + 1) % n;
          arc += std::hypot(pos_[ids[next]].x - pos_[ids[cur]].x,
                            pos_[ids[next]].y - pos_[ids[cur]].y);
          cur = next;
          if (arc > scale) break;
          if (turning[cur] > turning[i]) {
            peak = false;
            break;
          }
        }
      }
      if (peak) sharp_[ids[i]] = 1;
    }
  }
}

void Thinner::buildGrid() {
  double max_x = pos_[0].x, max_y = pos_[0].y;
  min_x_ = pos_[0].x;
  min_y_ = pos_[0].y;
  for (const Pt& p : pos_) {
    min_x_ = std::min(min_x_, p.x);
    min_y_ = std::min(min_y_, p.y);
    max_x = std::max(max_x, p.x);
    max_y = std::max(max_y, p.y);
  }
  double total = 0;
  for (const Edge& e : edges_)
    total += std::hypot(pos_[e.a].x - pos_[e.b].x, pos_[e.a].y - pos_[e.b].y);
  const double extent = std::max(max_x - min_x_, max_y - min_y_);
  cell_ = std::max(2.0 * total / double(std::max<size_t>(1, edges_.size())), extent * 1e-6);
  if (!(cell_ > 0)) cell_ = 1;
  const double cells_limit = 4.0 * double(edges_.size()) + 16.0;
  for (;;) {
    const double cx = std::floor((max_x - min_x_) / cell_) + 1;
    const double cy = std::floor((max_y - min_y_) / cell_) + 1;
    if (cx * cy <= cells_limit) {
      nx_ = uint32_t(cx);
      ny_ = uint32_t(cy);
      break;
    }
    cell_ *= 2;
  }
  edge_cells_.assign(size_t(nx_) * ny_, {});
  vertex_cells_.assign(size_t(nx_) * ny_, {});
  for (uint32_t e = 0; e < edges_.size(); ++e) insertEdge(e);
  for (uint32_t v = 0; v < pos_.size(); ++v)
    vertex_cells_[size_t(cellX(pos_[v].x)) + size_t(nx_) * cellY(pos_[v].y)].push_back(v);
}

uint32_t Thinner::cellX(double x) const {
  const double c = std::floor((x - min_x_) / cell_);
  return c <= 0 ? 0 : c >= double(nx_ - 1) ? nx_ - 1 : uint32_t(c);
}

uint32_t Thinner::cellY(double y) const {
  const double c = std::floor((y - min_y_) / cell_);
  return c <= 0 ? 0 : c >= double(ny_ - 1) ? ny_ - 1 : uint32_t(c);
}

void Thinner::insertEdge(uint32_t e) {
  const Pt& a = pos_[edges_[e].a];
  const Pt& b = pos_[edges_[e].b];
  const uint32_t x0 = cellX(std::min(a.x, b.x)), x1 = cellX(std::max(a.x, b.x));
  const uint32_t y0 = cellY(std::min(a.y, b.y)), y1 = cellY(std::max(a.y, b.y));
  for (uint32_t y = y0; y <= y1; ++y)
    for (uint32_t x = x0; x <= x1; ++x) edge_cells_[size_t(x) + size_t(nx_) * y].push_back(e);
}

bool Thinner::crossesAny(uint32_t a, uint32_t b, uint32_t skip1, uint32_t skip2) {
  if (++seen_stamp_ == 0) {
    std::fill(edge_seen_.begin(), edge_seen_.end(), 0);
    seen_stamp_ = 1;
  }
  edge_seen_.resize(edges_.size(), 0);
  const Pt& pa = pos_[a];
  const Pt& pb = pos_[b];
  const uint32_t x0 = cellX(std::min(pa.x, pb.x)), x1 = cellX(std::max(pa.x, pb.x));
  const uint32_t y0 = cellY(std::min(pa.y, pb.y)), y1 = cellY(std::max(pa.y, pb.y));
  for (uint32_t y = y0; y <= y1; ++y)
    for (uint32_t x = x0; x <= x1; ++x)
      for (uint32_t e : edge_cells_[size_t(x) + size_t(nx_) * y]) {
        if (edge_seen_[e] == seen_stamp_) continue;
        edge_seen_[e] = seen_stamp_;
        const Edge& edge = edges_[e];
        if (!edge.alive || e == skip1 || e == skip2) continue;
        const uint32_t c = edge.a, d = edge.b;
        const Pt& pc = pos_[c];
        const Pt& pd = pos_[d];
        if (c == a || c == b || d == a || d == b) {
          // One shared end point: only a collinear overlap touches.
          const uint32_t shared = (c == a || c == b) ? c : d;
          const uint32_t other = shared == c ? d : c;
          const uint32_t mine = shared == a ? b : a;
          const Pt& ps = pos_[shared];
          const Pt& po = pos_[other];
          const Pt& pm = pos_[mine];
          if (orient(ps, pm, po) == 0 &&
              (withinCollinear(ps, pm, po) || withinCollinear(ps, po, pm)))
            return true;
          continue;
        }
        if (segmentsMeet(pa, pb, pc, pd)) return true;
      }
  return false;
}

bool Thinner::sweepsVertex(uint32_t a, uint32_t v, uint32_t b) {
  const Pt& pa = pos_[a];
  const Pt& pv = pos_[v];
  const Pt& pb = pos_[b];
  const int o = orient(pa, pv, pb);
  if (o == 0) return false;  // flat triangle: its points are on a-v, v-b or a-b
  const double lo_x = std::min({pa.x, pv.x, pb.x}), hi_x = std::max({pa.x, pv.x, pb.x});
  const double lo_y = std::min({pa.y, pv.y, pb.y}), hi_y = std::max({pa.y, pv.y, pb.y});
  const uint32_t x0 = cellX(lo_x), x1 = cellX(hi_x), y0 = cellY(lo_y), y1 = cellY(hi_y);
  for (uint32_t y = y0; y <= y1; ++y)
    for (uint32_t x = x0; x <= x1; ++x)
      for (uint32_t w : vertex_cells_[size_t(x) + size_t(nx_) * y]) {
        if (!alive_[w] || w == a || w == v || w == b) continue;
        const Pt& p = pos_[w];
        if (p.x < lo_x || p.x > hi_x || p.y < lo_y || p.y > hi_y) continue;
        if (orient(pa, pv, p) * o >= 0 && orient(pv, pb, p) * o >= 0 &&
            orient(pb, pa, p) * o >= 0)
          return true;
      }
  return false;
}

Verdict Thinner::evaluate(uint32_t v, bool geometry, double* error) {
  if (nbr_[v].size() != 2) return Verdict::kJunction;
  if (pinch_[v]) return Verdict::kPinch;
  if (sharp_[v]) return Verdict::kSharp;
  const uint32_t a = nbr_[v][0], b = nbr_[v][1];
  for (uint32_t l : vertex_loops_[v])
    if (l != kNone && loop_size_[l] <= 3) return Verdict::kDegenerate;
  if (edge_of_.count(localKey(a, b))) return Verdict::kDegenerate;
  const Edge& ea = edges_[edge_of_.at(localKey(a, v))];
  const Edge& eb = edges_[edge_of_.at(localKey(v, b))];
  double err = segmentDistance(pos_[a], pos_[b], pos_[v]);
  for (uint32_t w : ea.chain) err = std::max(err, segmentDistance(pos_[a], pos_[b], pos_[w]));
  for (uint32_t w : eb.chain) err = std::max(err, segmentDistance(pos_[a], pos_[b], pos_[w]));
  *error = err;
  if (!(err <= tolerance_)) return Verdict::kError;
  if (!geometry) return Verdict::kOk;
  if (crossesAny(a, b, edge_of_.at(localKey(a, v)), edge_of_.at(localKey(v, b))) ||
      sweepsVertex(a, v, b))
    return Verdict::kIntersect;
  return Verdict::kOk;
}

void Thinner::remove(uint32_t v, double error) {
  const uint32_t a = nbr_[v][0], b = nbr_[v][1];
  const uint32_t ea = edge_of_.at(localKey(a, v)), eb = edge_of_.at(localKey(v, b));
  std::vector<uint32_t> chain = std::move(edges_[ea].chain);
  chain.push_back(v);
  chain.insert(chain.end(), edges_[eb].chain.begin(), edges_[eb].chain.end());
  edges_[eb].chain.clear();
  edges_[ea].alive = false;
  edges_[eb].alive = false;
  edge_of_.erase(localKey(a, v));
  edge_of_.erase(localKey(v, b));
  std::replace(nbr_[a].begin(), nbr_[a].end(), v, b);
  std::replace(nbr_[b].begin(), nbr_[b].end(), v, a);
  nbr_[v].clear();
  const uint32_t e = uint32_t(edges_.size());
  edges_.push_back({a, b, true, std::move(chain)});
  edge_of_[localKey(a, b)] = e;
  insertEdge(e);
  alive_[v] = 0;
  for (uint32_t l : vertex_loops_[v])
    if (l != kNone) --loop_size_[l];
  stats_.max_error_mm = std::max(stats_.max_error_mm, error);
}

StatusOr<ThinnedPlane> Thinner::run() {
  const std::string where = "contour thinning: plane " + std::to_string(section_.plane) + ": ";
  if (!std::isfinite(options_.tolerance_mm) || options_.tolerance_mm < 0)
    return Status(StatusCode::kInvalidArgument,
                  where + "tolerance_mm must be finite and >= 0, got " +
                      std::to_string(options_.tolerance_mm));
  if (!std::isfinite(options_.sharp_angle_deg) || options_.sharp_angle_deg < 0)
    return Status(StatusCode::kInvalidArgument,
                  where + "sharp_angle_deg must be finite and >= 0, got " +
                      std::to_string(options_.sharp_angle_deg));
  if (!std::isfinite(options_.feature_scale_mm))
    return Status(StatusCode::kInvalidArgument, where + "feature_scale_mm must be finite");
  tolerance_ = options_.tolerance_mm;
  const double scale = options_.feature_scale_mm < 0 ? tolerance_ : options_.feature_scale_mm;

  Status st = collect();
  if (!st.isOk()) return st;
  ThinnedPlane out;
  out.plane = section_.plane;
  const size_t n = vertices_.size();
  stats_.vertices_before = n;
  if (n > 0) {
    findSharp(scale);
    buildGrid();
    std::vector<uint32_t> stamp(n, 0);
    using Entry = std::tuple<double, uint32_t, uint32_t>;  // error, vertex, stamp
    for (;;) {
      std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> heap;
      auto push = [&](uint32_t v) {
        ++stamp[v];
        double err = 0;
        if (alive_[v] && evaluate(v, false, &err) == Verdict::kOk) heap.emplace(err, v, stamp[v]);
      };
      for (uint32_t v = 0; v < n; ++v) push(v);
      size_t removed = 0;
      while (!heap.empty()) {
        const auto [err0, v, s] = heap.top();
        heap.pop();
        if (s != stamp[v] || !alive_[v]) continue;
        double err = err0;
        if (evaluate(v, true, &err) != Verdict::kOk) continue;
        const uint32_t a = nbr_[v][0], b = nbr_[v][1];
        remove(v, err);
        ++removed;
        push(a);
        push(b);
      }
      if (removed == 0) break;
    }
    for (uint32_t v = 0; v < n; ++v) {
      if (!alive_[v]) continue;
      ++stats_.vertices_after;
      double err = 0;
      switch (evaluate(v, true, &err)) {
        case Verdict::kJunction: ++stats_.kept_junction; break;
        case Verdict::kPinch: ++stats_.kept_pinch; break;
        case Verdict::kSharp: ++stats_.kept_sharp; break;
        case Verdict::kDegenerate: ++stats_.kept_degenerate; break;
        case Verdict::kError: ++stats_.kept_error; break;
        case Verdict::kIntersect:
        case Verdict::kOk: ++stats_.kept_intersect; break;
      }
    }
  }
  stats_.removed = stats_.vertices_before - stats_.vertices_after;
  for (size_t l = 0; l < loops_.size(); ++l) {
    ThinnedLoop t;
    t.hole = loops_[l]->hole;
    t.parent = loops_[l]->parent;
    for (uint32_t v : loops_[l]->vertices) {
      const uint32_t id = uint32_t(std::lower_bound(vertices_.begin(), vertices_.end(), v) -
                                   vertices_.begin());
      if (alive_[id]) t.vertices.push_back(v);
    }
    (loop_region_[l] == 0 ? out.below : out.above).push_back(std::move(t));
  }
  out.stats = stats_;
  return out;
}

}  // namespace

StatusOr<ThinnedPlane> thinPlaneContours(const PlaneSection& section, const TetMesh& mesh,
                                         const ContourThinningOptions& options) {
  Thinner thinner(section, mesh, options);
  return thinner.run();
}

}  // namespace tetlod::lod
