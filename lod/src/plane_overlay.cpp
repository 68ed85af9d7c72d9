// Overlay of two triangulations of one plane (plane_overlay.h).
//
// Every round builds the current sub-segments (consecutive points of every edge's polyline,
// shared sub-segments once), bins them and the points in a uniform grid, and finds with exact
// orient2d signs every point strictly inside a sub-segment and every proper crossing of two
// sub-segments (a pair is tested in the one cell holding the lower-left corner of the
// intersection of their bounding boxes, so each pair once). Collinear overlaps need no test of
// their own: two distinct collinear overlapping segments always have an endpoint strictly inside
// the other, and once split there their common parts are the same sub-segment. Split points are
// sorted along each sub-segment once, in its canonical direction, so every edge sharing it gets
// the same pieces. Points near segments are split one per segment and round; crossings, once
// no point is on or near a segment, all in the same round (each checked against the piece of
// its segment between the round's split points next to it). The rounds stop when nothing is
// found.
#include "plane_overlay.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <unordered_map>
#include <utility>

#include "tetlod/lod/plane_triangulation.h"
#include "tetlod/lod/slab_mesh.h"
#include "tetlod/lod/predicates.h"

namespace tetlod::lod::detail {

namespace {

/// Rounds of detection before the splitting is declared non-convergent. Rounding of a crossing
/// point creates new events only near that point, and they vanish after one or two rounds; a
/// near point is split one per segment and round.
constexpr size_t kMaxRounds = 64;

/// Points closer to a segment than this many float steps (at the plane's largest coordinate)
/// are taken as points on it.
constexpr double kNearSteps = 4;

constexpr int32_t kUnset = -2;
constexpr int32_t kNoFace = -1;

uint64_t pointKey(const std::array<float, 2>& p) {
  return (static_cast<uint64_t>(coordinateBits(p[0])) << 32) | coordinateBits(p[1]);
}

uint64_t undirectedKey(uint32_t a, uint32_t b) {
  return a < b ? (static_cast<uint64_t>(a) << 32) | b : (static_cast<uint64_t>(b) << 32) | a;
}

uint64_t directedKey(uint32_t a, uint32_t b) { return (static_cast<uint64_t>(a) << 32) | b; }

uint32_t keyFirst(uint64_t key) { return static_cast<uint32_t>(key >> 32); }
uint32_t keySecond(uint64_t key) { return static_cast<uint32_t>(key & 0xffffffffu); }

std::string at(const std::array<double, 2>& p) {
  char buffer[96];
  std::snprintf(buffer, sizeof buffer, "(%.9g, %.9g)", p[0], p[1]);
  return buffer;
}

/// A uniform grid over the points' bounding box; cell indices are monotone in x and y, so a
/// point inside a segment's bounding box lies in one of the cells that box covers.
struct Grid {
  double min_x = 0, min_y = 0, inv_w = 0, inv_h = 0;
  int64_t nx = 1, ny = 1;

  int64_t cellX(double x) const {
    const double c = std::floor((x - min_x) * inv_w);
    return c <= 0 ? 0 : (c >= double(nx - 1) ? nx - 1 : static_cast<int64_t>(c));
  }
  int64_t cellY(double y) const {
    const double c = std::floor((y - min_y) * inv_h);
    return c <= 0 ? 0 : (c >= double(ny - 1) ? ny - 1 : static_cast<int64_t>(c));
  }
  size_t cell(int64_t x, int64_t y) const { return static_cast<size_t>(y * nx + x); }
};

struct SegmentBox {
  double lo_x, lo_y, hi_x, hi_y;
};

/// Where two segments cross, computed in long double from the exact float inputs.
std::array<long double, 2> crossingPoint(const std::array<double, 2>& a,
                                         const std::array<double, 2>& b,
                                         const std::array<double, 2>& c,
                                         const std::array<double, 2>& d) {
  using L = long double;
  const L ux = L(b[0]) - L(a[0]), uy = L(b[1]) - L(a[1]);
  const L d1 = ux * (L(c[1]) - L(a[1])) - uy * (L(c[0]) - L(a[0]));
  const L d2 = ux * (L(d[1]) - L(a[1])) - uy * (L(d[0]) - L(a[0]));
  L t = d1 / (d1 - d2);
  if (!(t >= 0)) t = 0;
  if (t > 1) t = 1;
  return {L(c[0]) + t * (L(d[0]) - L(c[0])), L(c[1]) + t * (L(d[1]) - L(c[1]))};
}

/// How many float steps each way around the nearest float a crossing may be rounded to.
constexpr int kRoundingReach = 2;

/// The floats within kRoundingReach steps of the float nearest to x.
std::vector<float> floatsAround(long double x) {
  const float nearest = static_cast<float>(x);
  std::vector<float> out{nearest};
  float up = nearest, down = nearest;
  for (int k = 0; k < kRoundingReach; ++k) {
    up = std::nextafter(up, std::numeric_limits<float>::infinity());
    down = std::nextafter(down, -std::numeric_limits<float>::infinity());
    out.push_back(up);
    out.push_back(down);
  }
  return out;
}

/// The float points around an exact point (kRoundingReach steps each way in x and y), nearest
/// first (by distance, then coordinates).
std::vector<std::array<float, 2>> roundingCandidates(const std::array<long double, 2>& x) {
  const auto bx = floatsAround(x[0]), by = floatsAround(x[1]);
  std::vector<std::pair<long double, std::array<float, 2>>> list;
  for (float cx : bx)
    for (float cy : by) {
      const long double dx = static_cast<long double>(cx) - x[0];
      const long double dy = static_cast<long double>(cy) - x[1];
      list.push_back({dx * dx + dy * dy, {cx, cy}});
    }
  std::sort(list.begin(), list.end());
  std::vector<std::array<float, 2>> out;
  for (const auto& item : list)
    if (out.empty() || out.back() != item.second) out.push_back(item.second);
  return out;
}

struct Events {
  std::vector<std::pair<uint32_t, uint32_t>> on_segment;  ///< (segment, point)
  std::vector<std::pair<uint32_t, uint32_t>> near;        ///< (segment, point)
  std::vector<std::pair<uint32_t, uint32_t>> crossing;    ///< (segment, segment), first < second
};

/// Every point strictly inside a segment, every point off a segment by less than `tolerance`
/// whose projection lies strictly inside it (`near`), and every proper crossing of two segments.
Events findEvents(const std::vector<std::array<double, 2>>& pts,
                  const std::vector<uint64_t>& segments, double tolerance) {
  Events events;
  const size_t n_seg = segments.size();
  if (n_seg == 0) return events;
  Grid grid;
  double max_x = pts[0][0], max_y = pts[0][1];
  grid.min_x = pts[0][0];
  grid.min_y = pts[0][1];
  for (const auto& p : pts) {
    grid.min_x = std::min(grid.min_x, p[0]);
    grid.min_y = std::min(grid.min_y, p[1]);
    max_x = std::max(max_x, p[0]);
    max_y = std::max(max_y, p[1]);
  }
  const auto side = static_cast<int64_t>(
      std::min<double>(1024.0, std::max(1.0, std::ceil(std::sqrt(double(n_seg))))));
  grid.nx = grid.ny = side;
  if (max_x > grid.min_x) grid.inv_w = double(side) / (max_x - grid.min_x);
  if (max_y > grid.min_y) grid.inv_h = double(side) / (max_y - grid.min_y);
  const size_t cells = static_cast<size_t>(side * side);

  std::vector<SegmentBox> boxes(n_seg);
  std::vector<std::array<int64_t, 4>> ranges(n_seg);
  std::vector<uint32_t> seg_start(cells + 1, 0);
  for (size_t s = 0; s < n_seg; ++s) {
    const auto& a = pts[keyFirst(segments[s])];
    const auto& b = pts[keySecond(segments[s])];
    boxes[s] = {std::min(a[0], b[0]), std::min(a[1], b[1]), std::max(a[0], b[0]),
                std::max(a[1], b[1])};
    // Cells of the box grown by the tolerance (it holds the box, so crossings are found too).
    ranges[s] = {grid.cellX(boxes[s].lo_x - tolerance), grid.cellY(boxes[s].lo_y - tolerance),
                 grid.cellX(boxes[s].hi_x + tolerance), grid.cellY(boxes[s].hi_y + tolerance)};
    for (int64_t y = ranges[s][1]; y <= ranges[s][3]; ++y)
      for (int64_t x = ranges[s][0]; x <= ranges[s][2]; ++x) ++seg_start[grid.cell(x, y) + 1];
  }
  for (size_t c = 0; c < cells; ++c) seg_start[c + 1] += seg_start[c];
  std::vector<uint32_t> seg_cells(seg_start[cells]);
  {
    std::vector<uint32_t> fill(seg_start.begin(), seg_start.end() - 1);
    for (size_t s = 0; s < n_seg; ++s)
      for (int64_t y = ranges[s][1]; y <= ranges[s][3]; ++y)
        for (int64_t x = ranges[s][0]; x <= ranges[s][2]; ++x)
          seg_cells[fill[grid.cell(x, y)]++] = static_cast<uint32_t>(s);
  }
  std::vector<uint32_t> pt_start(cells + 1, 0);
  std::vector<size_t> pt_cell(pts.size());
  for (size_t p = 0; p < pts.size(); ++p) {
    pt_cell[p] = grid.cell(grid.cellX(pts[p][0]), grid.cellY(pts[p][1]));
    ++pt_start[pt_cell[p] + 1];
  }
  for (size_t c = 0; c < cells; ++c) pt_start[c + 1] += pt_start[c];
  std::vector<uint32_t> pt_cells(pts.size());
  {
    std::vector<uint32_t> fill(pt_start.begin(), pt_start.end() - 1);
    for (size_t p = 0; p < pts.size(); ++p) pt_cells[fill[pt_cell[p]]++] = static_cast<uint32_t>(p);
  }

  // Points strictly inside segments, and points near them.
  for (size_t s = 0; s < n_seg; ++s) {
    const uint32_t ia = keyFirst(segments[s]), ib = keySecond(segments[s]);
    const SegmentBox& box = boxes[s];
    const auto& a = pts[ia];
    const auto& b = pts[ib];
    const double ux = b[0] - a[0], uy = b[1] - a[1];
    const double length2 = ux * ux + uy * uy;
    for (int64_t y = ranges[s][1]; y <= ranges[s][3]; ++y)
      for (int64_t x = ranges[s][0]; x <= ranges[s][2]; ++x) {
        const size_t c = grid.cell(x, y);
        for (uint32_t k = pt_start[c]; k < pt_start[c + 1]; ++k) {
          const uint32_t q = pt_cells[k];
          if (q == ia || q == ib) continue;
          const auto& p = pts[q];
          if (p[0] < box.lo_x - tolerance || p[0] > box.hi_x + tolerance ||
              p[1] < box.lo_y - tolerance || p[1] > box.hi_y + tolerance)
            continue;
          const bool in_box =
              p[0] >= box.lo_x && p[0] <= box.hi_x && p[1] >= box.lo_y && p[1] <= box.hi_y;
          if (in_box && orient2d(a.data(), b.data(), p.data()) == 0) {
            events.on_segment.emplace_back(static_cast<uint32_t>(s), q);
            continue;
          }
          // Near: within the tolerance of the line, projecting strictly inside the segment (a
          // screening test in floating point; whether the split is taken is decided exactly).
          const double along = (p[0] - a[0]) * ux + (p[1] - a[1]) * uy;
          if (!(along > 0 && along < length2)) continue;
          const double off = (p[1] - a[1]) * ux - (p[0] - a[0]) * uy;
          if (off * off < tolerance * tolerance * length2)
            events.near.emplace_back(static_cast<uint32_t>(s), q);
        }
      }
  }
  // Proper crossings.
  for (size_t c = 0; c < cells; ++c) {
    for (uint32_t i = seg_start[c]; i < seg_start[c + 1]; ++i) {
      const uint32_t s = seg_cells[i];
      for (uint32_t j = i + 1; j < seg_start[c + 1]; ++j) {
        const uint32_t t = seg_cells[j];
        const SegmentBox &bs = boxes[s], &bt = boxes[t];
        const double lo_x = std::max(bs.lo_x, bt.lo_x), lo_y = std::max(bs.lo_y, bt.lo_y);
        if (lo_x > std::min(bs.hi_x, bt.hi_x) || lo_y > std::min(bs.hi_y, bt.hi_y)) continue;
        if (grid.cell(grid.cellX(lo_x), grid.cellY(lo_y)) != c) continue;
        const uint32_t a = keyFirst(segments[s]), b = keySecond(segments[s]);
        const uint32_t e = keyFirst(segments[t]), f = keySecond(segments[t]);
        if (a == e || a == f || b == e || b == f) continue;
        const int oe = orient2d(pts[a].data(), pts[b].data(), pts[e].data());
        const int of = orient2d(pts[a].data(), pts[b].data(), pts[f].data());
        if (oe * of >= 0) continue;
        const int oa = orient2d(pts[e].data(), pts[f].data(), pts[a].data());
        const int ob = orient2d(pts[e].data(), pts[f].data(), pts[b].data());
        if (oa * ob >= 0) continue;
        events.crossing.emplace_back(std::min(s, t), std::max(s, t));
      }
    }
  }
  std::sort(events.on_segment.begin(), events.on_segment.end());
  std::sort(events.near.begin(), events.near.end());
  std::sort(events.crossing.begin(), events.crossing.end());
  return events;
}

template <typename T>
int32_t findSorted(const std::vector<std::pair<uint64_t, T>>& sorted, uint64_t key) {
  auto it = std::lower_bound(sorted.begin(), sorted.end(), std::make_pair(key, T()));
  if (it == sorted.end() || it->first != key) return -1;
  return static_cast<int32_t>(it->second);
}

}  // namespace

StatusOr<PlaneOverlay> overlayPlaneTriangulations(const PlaneOverlayInput& input) {
  PlaneOverlay out;
  out.points = input.points;
  const size_t input_points = input.points.size();
  std::vector<std::array<double, 2>> pts(input_points);
  std::unordered_map<uint64_t, uint32_t> point_of_key;  // lookups only: never iterated
  point_of_key.reserve(2 * input_points + 16);
  for (size_t i = 0; i < input_points; ++i) {
    const auto& p = input.points[i];
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]))
      return Status(StatusCode::kNonFinite, input.plane_name + ": point " + std::to_string(i) +
                                                " has a non-finite coordinate");
    pts[i] = {double(p[0]), double(p[1])};
    auto [it, inserted] = point_of_key.emplace(pointKey(p), static_cast<uint32_t>(i));
    if (!inserted)
      return Status(StatusCode::kInvalidArgument,
                    input.plane_name + ": points " + std::to_string(it->second) + " and " +
                        std::to_string(i) + " have the same (x, y) " + at(pts[i]));
  }

  // One polyline per input edge of either side: lines [0, E0) side 0, [E0, E0 + E1) side 1.
  std::vector<std::vector<uint32_t>> lines;
  for (int s = 0; s < 2; ++s) {
    for (const auto& e : input.sides[s].edges) {
      if (e[0] >= input_points || e[1] >= input_points || e[0] == e[1])
        return Status(StatusCode::kInvalidArgument,
                      input.plane_name + ": bad edge (" + std::to_string(e[0]) + ", " +
                          std::to_string(e[1]) + ")");
      lines.push_back({e[0], e[1]});
    }
  }
  const size_t side0_lines = input.sides[0].edges.size();
  for (int s = 0; s < 2; ++s)
    for (const auto& f : input.sides[s].faces)
      for (uint32_t v : f)
        if (v >= input_points)
          return Status(StatusCode::kInvalidArgument,
                        input.plane_name + ": face index " + std::to_string(v) + " out of range");

  // Per side: directed edge -> face (faces are counter-clockwise).
  std::vector<std::pair<uint64_t, uint32_t>> face_of_edge[2];
  for (int s = 0; s < 2; ++s) {
    const auto& faces = input.sides[s].faces;
    for (size_t f = 0; f < faces.size(); ++f)
      for (int k = 0; k < 3; ++k)
        face_of_edge[s].emplace_back(directedKey(faces[f][k], faces[f][(k + 1) % 3]),
                                     static_cast<uint32_t>(f));
    std::sort(face_of_edge[s].begin(), face_of_edge[s].end());
  }
  // Per line: its input edge (u, v) and the third corners of the faces left and right of it.
  struct LineInfo {
    uint32_t u = 0, v = 0;
    int64_t left = -1, right = -1;          // third corners of the faces left and right
    int32_t left_face = -1, right_face = -1;
    int side = 0;
    std::vector<std::array<double, 4>> joins;  // (c.x, c.y, d.x, d.y) of the tets along it
  };
  std::vector<LineInfo> line_info;
  for (int s = 0; s < 2; ++s) {
    const auto& faces = input.sides[s].faces;
    for (const auto& e : input.sides[s].edges) {
      auto third = [&](int32_t f) -> int64_t {
        if (f < 0) return -1;
        for (uint32_t w : faces[size_t(f)])
          if (w != e[0] && w != e[1]) return w;
        return -1;
      };
      LineInfo info;
      info.u = e[0];
      info.v = e[1];
      info.side = s;
      info.left_face = findSorted(face_of_edge[s], directedKey(e[0], e[1]));
      info.right_face = findSorted(face_of_edge[s], directedKey(e[1], e[0]));
      info.left = third(info.left_face);
      info.right = third(info.right_face);
      line_info.push_back(info);
    }
    const size_t first_line = s == 0 ? 0 : side0_lines;
    for (const PlaneOverlayJoin& join : input.sides[s].joins) {
      if (join.edge >= input.sides[s].edges.size() || !std::isfinite(join.c[0]) ||
          !std::isfinite(join.c[1]) || !std::isfinite(join.d[0]) || !std::isfinite(join.d[1]))
        return Status(StatusCode::kInvalidArgument,
                      input.plane_name + ": bad join of edge " + std::to_string(join.edge));
      line_info[first_line + join.edge].joins.push_back(
          {double(join.c[0]), double(join.c[1]), double(join.d[0]), double(join.d[1])});
    }
  }

  // Per side, per face: its three lines (counter-clockwise) and whether each runs along it.
  std::vector<std::array<std::pair<uint32_t, bool>, 3>> face_lines[2];
  for (int s = 0; s < 2; ++s) {
    const size_t first_line = s == 0 ? 0 : side0_lines;
    std::vector<std::pair<uint64_t, uint32_t>> line_of_edge;
    for (size_t e = 0; e < input.sides[s].edges.size(); ++e)
      line_of_edge.emplace_back(undirectedKey(input.sides[s].edges[e][0], input.sides[s].edges[e][1]),
                                static_cast<uint32_t>(first_line + e));
    std::sort(line_of_edge.begin(), line_of_edge.end());
    for (const auto& f : input.sides[s].faces) {
      std::array<std::pair<uint32_t, bool>, 3> fl{};
      for (int k = 0; k < 3; ++k) {
        const int32_t l = findSorted(line_of_edge, undirectedKey(f[k], f[(k + 1) % 3]));
        if (l < 0)
          return Status(StatusCode::kInvalidArgument,
                        input.plane_name + ": an edge of a face of side " + std::to_string(s) +
                            " at " + at(pts[f[k]]) + " is not among the side's edges");
        fl[size_t(k)] = {uint32_t(l), line_info[size_t(l)].u == f[k]};
      }
      face_lines[s].push_back(fl);
    }
  }

  std::vector<uint64_t> segments;
  std::vector<std::pair<uint64_t, uint32_t>> segment_lines;  // (segment key, line), sorted
  auto collectSegments = [&]() {
    segments.clear();
    segment_lines.clear();
    for (size_t l = 0; l < lines.size(); ++l)
      for (size_t k = 0; k + 1 < lines[l].size(); ++k)
        segment_lines.emplace_back(undirectedKey(lines[l][k], lines[l][k + 1]),
                                   static_cast<uint32_t>(l));
    std::sort(segment_lines.begin(), segment_lines.end());
    for (const auto& item : segment_lines)
      if (segments.empty() || segments.back() != item.first) segments.push_back(item.first);
  };
  // A split point q of segment `seg` keeps every face next to it simple when q lies strictly
  // inside the faces' corners at both ends of each input edge the segment belongs to, and
  // strictly between the segment's endpoints along it; it keeps the joins of the tets along
  // those edges positive when both pieces have the segment's sign against each join's edge
  // (lifted to z = 0 and z = 1, the sign of cross(q - a, c - d) is an exact orient3d).
  // (ia, ib) is the piece of the segment being split: the whole segment, or the part of it
  // between two points it was already split at in this round.
  auto keepsFacesSimple = [&](size_t seg, uint32_t ia, uint32_t ib,
                              const std::array<double, 2>& q) {
    const auto& a = pts[ia];
    const auto& b = pts[ib];
    const double ux = b[0] - a[0], uy = b[1] - a[1];
    if ((q[0] - a[0]) * ux + (q[1] - a[1]) * uy <= 0) return false;
    if ((q[0] - b[0]) * ux + (q[1] - b[1]) * uy >= 0) return false;
    const double a3[3] = {a[0], a[1], 0}, b3[3] = {b[0], b[1], 0}, q3[3] = {q[0], q[1], 0};
    auto it = std::lower_bound(segment_lines.begin(), segment_lines.end(),
                               std::make_pair(segments[seg], uint32_t(0)));
    for (; it != segment_lines.end() && it->first == segments[seg]; ++it) {
      const LineInfo& info = line_info[it->second];
      const double* u = pts[info.u].data();
      const double* v = pts[info.v].data();
      if (info.left >= 0) {
        const double* w = pts[size_t(info.left)].data();
        if (orient2d(v, w, q.data()) <= 0 || orient2d(w, u, q.data()) <= 0) return false;
      }
      if (info.right >= 0) {
        const double* w = pts[size_t(info.right)].data();
        if (orient2d(u, w, q.data()) <= 0 || orient2d(w, v, q.data()) <= 0) return false;
      }
      for (const auto& join : info.joins) {
        const double c3[3] = {join[0], join[1], 1}, d3[3] = {join[2], join[3], 1};
        const int whole = orient3d(a3, b3, c3, d3);
        if (whole == 0 || orient3d(a3, q3, c3, d3) != whole || orient3d(q3, b3, c3, d3) != whole)
          return false;
      }
    }
    return true;
  };

  // Snapping tolerance: a few float steps at the largest coordinate.
  double tolerance = 0;
  for (const auto& p : input.points)
    for (float c : p) {
      const float m = std::fabs(c);
      tolerance = std::max(tolerance, double(std::nextafter(m, std::numeric_limits<float>::infinity())) - double(m));
    }
  tolerance *= kNearSteps;

  // Bending segment (a, b) of a line through q sweeps the triangle (a, b, q) into the face of the
  // line's side on q's side: the face stays a simple polygon when no other corner of its current
  // boundary lies in the closed triangle and no boundary edge meets (a, q) or (q, b) elsewhere.
  auto bendStaysInFace = [&](uint32_t line, uint32_t ia, uint32_t ib,
                             const std::array<double, 2>& q, bool into_outside) {
    const LineInfo& info = line_info[line];
    const auto& poly_line = lines[line];
    bool forward = true;
    for (size_t k = 0; k + 1 < poly_line.size(); ++k)
      if (poly_line[k] == ib && poly_line[k + 1] == ia) forward = false;
    const double* a = pts[ia].data();
    const double* b = pts[ib].data();
    const int o = orient2d(a, b, q.data());
    if (o == 0) return true;
    const bool left_of_line = (o > 0) == forward;
    const int32_t face = left_of_line ? info.left_face : info.right_face;
    for (uint32_t w : poly_line)
      if (pts[w] == q) return false;
    if (face < 0) return into_outside;
    std::vector<uint32_t> poly;
    for (const auto& [l, along] : face_lines[info.side][size_t(face)]) {
      const auto& pl = lines[l];
      if (along)
        poly.insert(poly.end(), pl.begin(), pl.end() - 1);
      else
        poly.insert(poly.end(), pl.rbegin(), pl.rend() - 1);
    }
    auto inClosedTriangle = [&](const double* w) {
      return o * orient2d(a, b, w) >= 0 && o * orient2d(b, q.data(), w) >= 0 &&
             o * orient2d(q.data(), a, w) >= 0;
    };
    // Closed intersection of segments (p0, p1) and (p2, p3).
    auto meet = [](const double* p0, const double* p1, const double* p2, const double* p3) {
      const int o0 = orient2d(p0, p1, p2), o1 = orient2d(p0, p1, p3);
      const int o2 = orient2d(p2, p3, p0), o3 = orient2d(p2, p3, p1);
      if (o0 * o1 > 0 || o2 * o3 > 0) return false;
      if (o0 != 0 || o1 != 0) return true;
      // Collinear: overlapping boxes.
      for (int c = 0; c < 2; ++c)
        if (std::max(p0[c], p1[c]) < std::min(p2[c], p3[c]) ||
            std::max(p2[c], p3[c]) < std::min(p0[c], p1[c]))
          return false;
      return true;
    };
    for (uint32_t w : poly) {
      if (w == ia || w == ib) continue;
      if (pts[w] == q || inClosedTriangle(pts[w].data())) return false;
    }
    for (size_t k = 0; k < poly.size(); ++k) {
      const uint32_t e = poly[k], f = poly[(k + 1) % poly.size()];
      if ((e == ia && f == ib) || (e == ib && f == ia)) continue;
      if (e != ia && f != ia && meet(pts[e].data(), pts[f].data(), a, q.data())) return false;
      if (e != ib && f != ib && meet(pts[e].data(), pts[f].data(), q.data(), b)) return false;
    }
    return true;
  };
  // `into_outside`: whether the bend may sweep outside a side's region (a crossing must be
  // split somewhere; a near point is only taken inside the faces).
  auto splitIsValid = [&](size_t seg, uint32_t ia, uint32_t ib, const std::array<double, 2>& q,
                          bool into_outside) {
    if (!keepsFacesSimple(seg, ia, ib, q)) return false;
    auto it = std::lower_bound(segment_lines.begin(), segment_lines.end(),
                               std::make_pair(segments[seg], uint32_t(0)));
    for (; it != segment_lines.end() && it->first == segments[seg]; ++it)
      if (!bendStaysInFace(it->second, ia, ib, q, into_outside)) return false;
    return true;
  };

  // Splits the piece (ia, ib) of segment `seg` at the points `along` (ordered from ia to ib) in
  // every line holding it, at once, so that later checks in the round see the bent lines.
  std::vector<uint8_t> dirty;  // per segment: split in this round
  auto applySplit = [&](size_t seg, uint32_t ia, uint32_t ib, const std::vector<uint32_t>& along) {
    auto it = std::lower_bound(segment_lines.begin(), segment_lines.end(),
                               std::make_pair(segments[seg], uint32_t(0)));
    for (; it != segment_lines.end() && it->first == segments[seg]; ++it) {
      auto& line = lines[it->second];
      for (size_t k = 0; k + 1 < line.size(); ++k) {
        if (line[k] == ia && line[k + 1] == ib) {
          line.insert(line.begin() + std::ptrdiff_t(k + 1), along.begin(), along.end());
          break;
        }
        if (line[k] == ib && line[k + 1] == ia) {
          line.insert(line.begin() + std::ptrdiff_t(k + 1), along.rbegin(), along.rend());
          break;
        }
      }
    }
    dirty[seg] = 1;
  };

  bool converged = false;
  std::array<double, 2> last_event{0, 0};
  for (size_t round = 0; round < kMaxRounds; ++round) {
    collectSegments();
    out.rounds = round + 1;
    const Events events = findEvents(pts, segments, tolerance);
    dirty.assign(segments.size(), 0);
    bool split_any = false, deferred = false;
    // Points exactly on segments: all at once (they bend nothing), ordered along each segment.
    for (size_t i = 0; i < events.on_segment.size();) {
      const uint32_t s = events.on_segment[i].first;
      std::vector<std::pair<double, uint32_t>> order;
      const auto& a = pts[keyFirst(segments[s])];
      const auto& b = pts[keySecond(segments[s])];
      const double ux = b[0] - a[0], uy = b[1] - a[1];
      for (; i < events.on_segment.size() && events.on_segment[i].first == s; ++i) {
        const uint32_t q = events.on_segment[i].second;
        order.emplace_back((pts[q][0] - a[0]) * ux + (pts[q][1] - a[1]) * uy, q);
        if (round > 0) ++out.rounding_repairs;
        if (q < input_points) ++out.points_on_edges;
        last_event = pts[q];
      }
      std::sort(order.begin(), order.end());
      std::vector<uint32_t> along;
      for (const auto& item : order) along.push_back(item.second);
      applySplit(s, keyFirst(segments[s]), keySecond(segments[s]), along);
      split_any = true;
    }
    // Then points near segments, one per segment and round, each checked against the lines
    // as bent so far.
    if (!split_any) {
      for (const auto& [s, q] : events.near) {
        if (dirty[s]) {
          deferred = true;
          continue;
        }
        const uint32_t a = keyFirst(segments[s]), b = keySecond(segments[s]);
        if (!splitIsValid(s, a, b, pts[q], false)) continue;
        applySplit(s, a, b, {q});
        ++out.near_points;
        last_event = pts[q];
        split_any = true;
      }
    }
    // Crossings wait until no point is on or near a segment: a crossing next to such a point
    // is usually one of the segments through it, and vanishes once they are split there. Every
    // crossing of a segment is split in the same round: its points are kept in order of the
    // exact crossing's place along the segment, and each is checked against the piece between
    // the points of this round next to it.
    if (!split_any) {
      std::vector<int32_t> slot(segments.size(), -1);
      std::vector<std::vector<std::pair<long double, uint32_t>>> placed;  // per slot, by place
      auto placedOn = [&](uint32_t seg) -> std::vector<std::pair<long double, uint32_t>>& {
        if (slot[seg] < 0) {
          slot[seg] = static_cast<int32_t>(placed.size());
          placed.emplace_back();
        }
        return placed[size_t(slot[seg])];
      };
      // The piece of `seg` around place `lambda`: the points of this round before and after it.
      auto pieceAround = [&](uint32_t seg, long double lambda) {
        std::array<uint32_t, 2> piece{keyFirst(segments[seg]), keySecond(segments[seg])};
        if (slot[seg] < 0) return piece;
        for (const auto& [place, point] : placed[size_t(slot[seg])]) {
          if (place < lambda) piece[0] = point;
          if (place >= lambda) {
            piece[1] = point;
            break;
          }
        }
        return piece;
      };
      auto placeAlong = [&](uint32_t seg, const std::array<long double, 2>& x) {
        using L = long double;
        const auto& a = pts[keyFirst(segments[seg])];
        const auto& b = pts[keySecond(segments[seg])];
        const L ux = L(b[0]) - L(a[0]), uy = L(b[1]) - L(a[1]);
        return ((x[0] - L(a[0])) * ux + (x[1] - L(a[1])) * uy) / (ux * ux + uy * uy);
      };
      for (const auto& [s, t] : events.crossing) {
        const uint32_t a = keyFirst(segments[s]), b = keySecond(segments[s]);
        const uint32_t c = keyFirst(segments[t]), d = keySecond(segments[t]);
        const std::array<long double, 2> exact = crossingPoint(pts[a], pts[b], pts[c], pts[d]);
        const long double place_s = placeAlong(s, exact), place_t = placeAlong(t, exact);
        const auto piece_s = pieceAround(s, place_s), piece_t = pieceAround(t, place_t);
        // The nearest float unless it would fold a face or a join next to either piece; then
        // the nearest float around it that does not (the later rounds repair the rest).
        const auto candidates = roundingCandidates(exact);
        std::array<float, 2> x = candidates[0];
        bool valid = false;
        for (const auto& candidate : candidates) {
          const std::array<double, 2> q{double(candidate[0]), double(candidate[1])};
          if (splitIsValid(s, piece_s[0], piece_s[1], q, true) &&
              splitIsValid(t, piece_t[0], piece_t[1], q, true)) {
            if (candidate != candidates[0]) ++out.rounding_choices;
            x = candidate;
            valid = true;
            break;
          }
        }
        // No float point fits between this round's points next to it: the crossing waits for
        // the next round, where those points are on the segments and may be snapped to.
        if (!valid && (slot[s] >= 0 || slot[t] >= 0)) {
          deferred = true;
          continue;
        }
        if (!std::isfinite(x[0]) || !std::isfinite(x[1]))
          return Status(StatusCode::kInternal,
                        input.plane_name + ": non-finite crossing point of the edges near " +
                            at(pts[a]));
        auto [it, inserted] = point_of_key.emplace(pointKey(x), static_cast<uint32_t>(pts.size()));
        const uint32_t p = it->second;
        if (inserted) {
          out.points.push_back(x);
          pts.push_back({double(x[0]), double(x[1])});
        }
        auto splitAt = [&](uint32_t seg, const std::array<uint32_t, 2>& piece, long double place) {
          if (p == piece[0] || p == piece[1]) return;
          auto& list = placedOn(seg);
          for (const auto& item : list)
            if (item.second == p) return;
          applySplit(seg, piece[0], piece[1], {p});
          list.insert(std::upper_bound(list.begin(), list.end(), std::make_pair(place, p)),
                      {place, p});
        };
        splitAt(s, piece_s, place_s);
        splitAt(t, piece_t, place_t);
        ++out.crossings;
        if (round > 0) ++out.rounding_repairs;
        last_event = pts[p];
        split_any = true;
      }
    }
    if (!split_any && !deferred) {
      converged = true;
      break;
    }
    out.changed = true;
    for (const auto& line : lines) {
      std::vector<uint32_t> sorted = line;
      std::sort(sorted.begin(), sorted.end());
      if (std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end())
        return Status(StatusCode::kInternal,
                      input.plane_name + ": an edge from " + at(pts[line.front()]) + " to " +
                          at(pts[line.back()]) + " would pass twice through one point");
    }
  }
  if (!converged)
    return Status(StatusCode::kInternal,
                  input.plane_name + ": splitting the edges did not converge after " +
                      std::to_string(kMaxRounds) + " rounds (last split near " + at(last_event) +
                      ")");

  for (int s = 0; s < 2; ++s) {
    const size_t first = s == 0 ? 0 : side0_lines;
    const size_t count = input.sides[s].edges.size();
    out.edge_pieces[s].assign(lines.begin() + first, lines.begin() + first + count);
    out.face_triangles[s].assign(input.sides[s].faces.size(), {});
  }
  if (input.sides[0].faces.empty() && input.sides[1].faces.empty()) return out;

  // One constrained Delaunay triangulation of every point, with every sub-segment.
  PlaneTriangulationInput cdt_input;
  cdt_input.points = pts;
  cdt_input.segments.reserve(segments.size());
  for (uint64_t key : segments) cdt_input.segments.push_back({keyFirst(key), keySecond(key)});
  StatusOr<PlaneTriangulation> cdt = triangulatePlane(cdt_input);
  if (!cdt.isOk())
    return Status(StatusCode::kInternal,
                  input.plane_name + ": the overlay could not be triangulated: " +
                      cdt.status().message());
  const auto& tris = cdt->triangles;
  std::vector<std::pair<uint64_t, uint32_t>> tri_of_edge;  // directed edge -> triangle
  tri_of_edge.reserve(3 * tris.size());
  for (size_t t = 0; t < tris.size(); ++t)
    for (int k = 0; k < 3; ++k)
      tri_of_edge.emplace_back(directedKey(tris[t][k], tris[t][(k + 1) % 3]),
                               static_cast<uint32_t>(t));
  std::sort(tri_of_edge.begin(), tri_of_edge.end());

  for (int s = 0; s < 2; ++s) {
    const PlaneOverlaySide& side = input.sides[s];
    std::vector<uint64_t> constraints;  // this side's sub-segments
    for (const auto& line : out.edge_pieces[s])
      for (size_t k = 0; k + 1 < line.size(); ++k)
        constraints.push_back(undirectedKey(line[k], line[k + 1]));
    std::sort(constraints.begin(), constraints.end());
    constraints.erase(std::unique(constraints.begin(), constraints.end()), constraints.end());

    std::vector<int32_t> label(tris.size(), kUnset);
    std::vector<uint32_t> queue;
    auto seed = [&](uint32_t p, uint32_t q, int32_t face) -> Status {
      const int32_t t = findSorted(tri_of_edge, directedKey(p, q));
      if (t < 0) {
        if (face >= 0)
          return Status(StatusCode::kInternal, input.plane_name + ": a face of side " +
                                                   std::to_string(s) + " along " + at(pts[p]) +
                                                   " - " + at(pts[q]) + " is outside the overlay");
        return Status::ok();
      }
      if (label[size_t(t)] == kUnset) {
        label[size_t(t)] = face;
        queue.push_back(static_cast<uint32_t>(t));
      } else if (label[size_t(t)] != face) {
        return Status(StatusCode::kInternal, input.plane_name + ": the overlay triangle at " +
                                                 at(pts[p]) + " - " + at(pts[q]) +
                                                 " lies in two faces of side " +
                                                 std::to_string(s));
      }
      return Status::ok();
    };
    for (size_t e = 0; e < side.edges.size(); ++e) {
      const uint32_t u = side.edges[e][0], v = side.edges[e][1];
      const int32_t left = findSorted(face_of_edge[s], directedKey(u, v));
      const int32_t right = findSorted(face_of_edge[s], directedKey(v, u));
      const auto& line = out.edge_pieces[s][e];
      for (size_t k = 0; k + 1 < line.size(); ++k) {
        TETLOD_RETURN_IF_ERROR(seed(line[k], line[k + 1], left < 0 ? kNoFace : left));
        TETLOD_RETURN_IF_ERROR(seed(line[k + 1], line[k], right < 0 ? kNoFace : right));
      }
    }
    for (size_t head = 0; head < queue.size(); ++head) {
      const uint32_t t = queue[head];
      for (int k = 0; k < 3; ++k) {
        const uint32_t p = tris[t][k], q = tris[t][(k + 1) % 3];
        if (std::binary_search(constraints.begin(), constraints.end(), undirectedKey(p, q)))
          continue;
        const int32_t n = findSorted(tri_of_edge, directedKey(q, p));
        if (n < 0) continue;
        if (label[size_t(n)] == kUnset) {
          label[size_t(n)] = label[t];
          queue.push_back(static_cast<uint32_t>(n));
        } else if (label[size_t(n)] != label[t]) {
          return Status(StatusCode::kInternal,
                        input.plane_name + ": faces of side " + std::to_string(s) +
                            " meet across a non-edge at " + at(pts[p]) + " - " + at(pts[q]));
        }
      }
    }
    auto& face_tris = out.face_triangles[s];
    for (size_t t = 0; t < tris.size(); ++t)
      if (label[t] >= 0) face_tris[size_t(label[t])].push_back(tris[t]);
    for (size_t f = 0; f < side.faces.size(); ++f) {
      const auto& list = face_tris[f];
      if (list.empty())
        return Status(StatusCode::kInternal, input.plane_name + ": face of side " +
                                                 std::to_string(s) + " at " +
                                                 at(pts[side.faces[f][0]]) +
                                                 " received no overlay triangle");
      if (list.size() != 1) {
        out.changed = true;
      } else {
        std::array<uint32_t, 3> a = list[0], b = side.faces[f];
        std::sort(a.begin(), a.end());
        std::sort(b.begin(), b.end());
        if (a != b) out.changed = true;
      }
    }
  }
  return out;
}

}  // namespace tetlod::lod::detail
