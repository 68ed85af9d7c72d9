// Conformity of independently built slabs on their shared kept planes, and level assembly
// (plane_conformity.h; design step 4 of the layered simplifier, see design/PAPER_NOTES.md).
//
// Per shared plane: each side's triangles, edges and vertices on the plane are collected (side 0
// = the top of the slab below, side 1 = the bottom of the slab above), vertices with the same
// float (x, y) identified, and the two triangulations overlaid (plane_overlay.h: exact splitting
// at crossings and points on edges, one CDT, labels by flood fill). Then each slab is refined
// once with the overlays of both its planes:
//   - a tet with a face on a plane: the cones from its opposite vertex over the CDT triangles
//     tiling that face;
//   - a tet with an edge on each plane (T2): every pair (piece of the bottom edge, piece of the
//     top edge); the convex hull of two segments is tiled by the joins of their pieces;
//   - a tet touching a plane at one vertex only keeps that vertex.
// Neighbouring tets of a slab that share an edge on a plane use the same pieces of it, so the
// refined slab stays conforming, and both slabs carry the same overlay triangles where their
// regions meet. Every new tet is checked with the exact orient3d.
#include "tetlod/lod/plane_conformity.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <unordered_map>

#include "packed_slab.h"
#include "plane_flips.h"
#include "plane_overlay.h"
#include "tetlod/lod/predicates.h"

namespace tetlod::lod {

namespace {

constexpr uint32_t kNoPoint = UINT32_MAX;

std::string planeName(size_t plane, float z) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "plane %zu (z = %.9g)", plane, double(z));
  return buffer;
}

std::string at3(const std::array<float, 3>& p) {
  char buffer[96];
  std::snprintf(buffer, sizeof buffer, "(%.9g, %.9g, %.9g)", double(p[0]), double(p[1]),
                double(p[2]));
  return buffer;
}

/// What one slab has on one of its planes, in its own vertex indices.
struct PlaneSide {
  size_t plane = 0;
  float z = 0;
  std::vector<uint32_t> vertex_point;         ///< slab vertex -> overlay point, or kNoPoint
  std::vector<std::array<uint32_t, 2>> edges; ///< (lo, hi) slab vertices, sorted
  std::vector<std::array<uint32_t, 3>> faces; ///< sorted slab vertex triples, sorted
  /// Tets with only an edge on the plane: (lo, hi) of that edge and the opposite edge's two
  /// vertices (on the other plane).
  std::vector<std::array<uint32_t, 4>> joins;
};

struct SharedPlane {
  size_t lower = 0;  ///< index of the slab below; the slab above is lower + 1
  PlaneSide sides[2];
  detail::PlaneOverlay overlay;
};

Status checkSlab(const SlabMesh& slab, size_t index) {
  const std::string name = "slab " + std::to_string(index);
  const size_t n = slab.vertexCount();
  if (slab.positions.size() != 3 * n || slab.input_vertex.size() != n ||
      slab.vertex_plane.size() != n || slab.vertex_flags.size() != n || slab.tets.size() % 4 != 0)
    return Status(StatusCode::kInvalidArgument,
                  name + ": per-vertex arrays or the tet array have inconsistent sizes");
  if (slab.bottom_plane >= slab.top_plane)
    return Status(StatusCode::kInvalidArgument, name + ": bottom plane " +
                                                    std::to_string(slab.bottom_plane) +
                                                    " is not below top plane " +
                                                    std::to_string(slab.top_plane));
  for (size_t v = 0; v < n; ++v) {
    if (slab.vertex_plane[v] != slab.bottom_plane && slab.vertex_plane[v] != slab.top_plane)
      return Status(StatusCode::kInvalidArgument,
                    name + ": vertex " + std::to_string(v) + " lies on plane " +
                        std::to_string(slab.vertex_plane[v]) + ", not on the slab's planes " +
                        std::to_string(slab.bottom_plane) + " and " +
                        std::to_string(slab.top_plane));
    for (int k = 0; k < 3; ++k)
      if (!std::isfinite(slab.positions[3 * v + size_t(k)]))
        return Status(StatusCode::kNonFinite,
                      name + ": vertex " + std::to_string(v) + " has a non-finite coordinate");
  }
  for (size_t t = 0; t < slab.tetCount(); ++t) {
    size_t bottom = 0;
    for (int k = 0; k < 4; ++k) {
      const uint32_t v = slab.tets[4 * t + size_t(k)];
      if (v >= n)
        return Status(StatusCode::kOutOfRange,
                      name + ": tet " + std::to_string(t) + " uses vertex " + std::to_string(v) +
                          " of " + std::to_string(n));
      if (slab.vertex_plane[v] == slab.bottom_plane) ++bottom;
    }
    if (bottom == 0 || bottom == 4)
      return Status(StatusCode::kInvalidArgument,
                    name + ": tet " + std::to_string(t) + " does not span the slab's two planes");
  }
  return Status::ok();
}

/// The faces, edges and vertices slab `slab` has on `plane`.
Status collectSide(const SlabMesh& slab, size_t index, bool top, PlaneSide& side) {
  side.plane = top ? slab.top_plane : slab.bottom_plane;
  side.z = top ? slab.z_top : slab.z_bottom;
  side.vertex_point.assign(slab.vertexCount(), kNoPoint);
  for (size_t t = 0; t < slab.tetCount(); ++t) {
    uint32_t on[4];
    int count = 0;
    for (int k = 0; k < 4; ++k) {
      const uint32_t v = slab.tets[4 * t + size_t(k)];
      if (slab.vertex_plane[v] == side.plane) on[count++] = v;
    }
    for (int i = 0; i < count; ++i)
      for (int j = i + 1; j < count; ++j)
        side.edges.push_back({std::min(on[i], on[j]), std::max(on[i], on[j])});
    if (count == 2) {
      std::array<uint32_t, 4> join{std::min(on[0], on[1]), std::max(on[0], on[1]), 0, 0};
      int other = 2;
      for (int k = 0; k < 4; ++k) {
        const uint32_t v = slab.tets[4 * t + size_t(k)];
        if (slab.vertex_plane[v] != side.plane) join[size_t(other++)] = v;
      }
      side.joins.push_back(join);
    }
    if (count == 3) {
      std::array<uint32_t, 3> f{on[0], on[1], on[2]};
      std::sort(f.begin(), f.end());
      side.faces.push_back(f);
    }
  }
  std::sort(side.edges.begin(), side.edges.end());
  side.edges.erase(std::unique(side.edges.begin(), side.edges.end()), side.edges.end());
  std::sort(side.faces.begin(), side.faces.end());
  const auto dup = std::adjacent_find(side.faces.begin(), side.faces.end());
  if (dup != side.faces.end())
    return Status(StatusCode::kInvalidArgument,
                  "slab " + std::to_string(index) + ": two tets have the face (" +
                      std::to_string((*dup)[0]) + ", " + std::to_string((*dup)[1]) + ", " +
                      std::to_string((*dup)[2]) + ") on " + planeName(side.plane, side.z));
  return Status::ok();
}

/// Builds the overlay of the shared plane between slabs `lower` and `lower + 1`.
Status overlayShared(const std::vector<SlabMesh>& slabs, SharedPlane& shared) {
  const SlabMesh* owner[2] = {&slabs[shared.lower], &slabs[shared.lower + 1]};
  TETLOD_RETURN_IF_ERROR(collectSide(*owner[0], shared.lower, true, shared.sides[0]));
  TETLOD_RETURN_IF_ERROR(collectSide(*owner[1], shared.lower + 1, false, shared.sides[1]));
  detail::PlaneOverlayInput input;
  input.plane_name = planeName(shared.sides[0].plane, shared.sides[0].z);
  // Points: side 0's plane vertices in index order, then side 1's not identified with one.
  std::unordered_map<uint64_t, uint32_t> point_of_key;  // lookups only: never iterated
  std::vector<uint8_t> point_side;
  for (int s = 0; s < 2; ++s) {
    const SlabMesh& slab = *owner[s];
    PlaneSide& side = shared.sides[s];
    std::vector<uint8_t> used(slab.vertexCount(), 0);
    for (size_t t = 0; t < slab.tetCount(); ++t)
      for (int k = 0; k < 4; ++k) {
        const uint32_t v = slab.tets[4 * t + size_t(k)];
        if (slab.vertex_plane[v] == side.plane) used[v] = 1;
      }
    for (size_t v = 0; v < slab.vertexCount(); ++v) {
      if (!used[v]) continue;
      const std::array<float, 2> p{slab.positions[3 * v], slab.positions[3 * v + 1]};
      const uint64_t key = (uint64_t(coordinateBits(p[0])) << 32) | coordinateBits(p[1]);
      auto [it, inserted] = point_of_key.emplace(key, static_cast<uint32_t>(input.points.size()));
      if (inserted) {
        input.points.push_back(p);
        point_side.push_back(static_cast<uint8_t>(s));
      } else if (point_side[it->second] == s) {
        return Status(StatusCode::kInvalidArgument,
                      "slab " + std::to_string(shared.lower + size_t(s)) +
                          ": two vertices at the same (x, y) " + at3(slab.position(v)) + " on " +
                          input.plane_name);
      }
      side.vertex_point[v] = it->second;
    }
    for (const auto& e : side.edges)
      input.sides[s].edges.push_back({side.vertex_point[e[0]], side.vertex_point[e[1]]});
    for (const auto& j : side.joins) {
      const std::array<uint32_t, 2> key{j[0], j[1]};
      detail::PlaneOverlayJoin join;
      join.edge = static_cast<uint32_t>(
          std::lower_bound(side.edges.begin(), side.edges.end(), key) - side.edges.begin());
      join.c = {slab.positions[3 * size_t(j[2])], slab.positions[3 * size_t(j[2]) + 1]};
      join.d = {slab.positions[3 * size_t(j[3])], slab.positions[3 * size_t(j[3]) + 1]};
      input.sides[s].joins.push_back(join);
    }
    for (const auto& f : side.faces) {
      std::array<uint32_t, 3> pf{side.vertex_point[f[0]], side.vertex_point[f[1]],
                                 side.vertex_point[f[2]]};
      const double a[2] = {input.points[pf[0]][0], input.points[pf[0]][1]};
      const double b[2] = {input.points[pf[1]][0], input.points[pf[1]][1]};
      const double c[2] = {input.points[pf[2]][0], input.points[pf[2]][1]};
      const int o = orient2d(a, b, c);
      if (o == 0)
        return Status(StatusCode::kInvalidArgument,
                      "slab " + std::to_string(shared.lower + size_t(s)) +
                          ": a face on " + input.plane_name + " at " +
                          at3(slab.position(f[0])) + " is degenerate in (x, y)");
      if (o < 0) std::swap(pf[1], pf[2]);
      input.sides[s].faces.push_back(pf);
    }
  }
  StatusOr<detail::PlaneOverlay> overlay = detail::overlayPlaneTriangulations(input);
  if (!overlay.isOk()) return overlay.status();
  shared.overlay = std::move(overlay).value();
  return Status::ok();
}

/// How slab vertices map to the overlay points of one of its planes (creating the new ones).
struct PlaneRefinement {
  const PlaneSide* side = nullptr;
  const detail::PlaneOverlay* overlay = nullptr;
  int side_index = 0;
  std::vector<uint32_t> local_of_point;

  /// The pieces of the plane edge (a, b) from a to b, in slab vertex indices.
  std::vector<uint32_t> pieces(uint32_t a, uint32_t b) const {
    const std::array<uint32_t, 2> key{std::min(a, b), std::max(a, b)};
    const auto it = std::lower_bound(side->edges.begin(), side->edges.end(), key);
    const auto& line = overlay->edge_pieces[side_index][size_t(it - side->edges.begin())];
    std::vector<uint32_t> out;
    out.reserve(line.size());
    for (uint32_t p : line) out.push_back(local_of_point[p]);
    if (a != key[0]) std::reverse(out.begin(), out.end());
    return out;
  }
  /// The overlay triangles (counter-clockwise, slab vertex indices) tiling the face (a, b, c),
  /// or nothing when the face is its own only triangle.
  std::vector<std::array<uint32_t, 3>> triangles(uint32_t a, uint32_t b, uint32_t c) const {
    std::array<uint32_t, 3> key{a, b, c};
    std::sort(key.begin(), key.end());
    const auto it = std::lower_bound(side->faces.begin(), side->faces.end(), key);
    const auto& list = overlay->face_triangles[side_index][size_t(it - side->faces.begin())];
    std::vector<std::array<uint32_t, 3>> out;
    for (const auto& t : list)
      out.push_back({local_of_point[t[0]], local_of_point[t[1]], local_of_point[t[2]]});
    if (out.size() == 1) {
      std::array<uint32_t, 3> sorted = out[0];
      std::sort(sorted.begin(), sorted.end());
      if (sorted == key) out.clear();
    }
    return out;
  }
};

PlaneRefinement prepareRefinement(SlabMesh& slab, const SharedPlane& shared, int side_index,
                                  size_t* new_vertices) {
  PlaneRefinement r;
  r.side = &shared.sides[side_index];
  r.overlay = &shared.overlay;
  r.side_index = side_index;
  const size_t points = shared.overlay.points.size();
  r.local_of_point.assign(points, kNoPoint);
  for (size_t v = 0; v < r.side->vertex_point.size(); ++v)
    if (r.side->vertex_point[v] != kNoPoint) r.local_of_point[r.side->vertex_point[v]] = uint32_t(v);
  std::vector<uint8_t> used(points, 0);
  for (const auto& line : shared.overlay.edge_pieces[side_index])
    for (uint32_t p : line) used[p] = 1;
  for (const auto& list : shared.overlay.face_triangles[side_index])
    for (const auto& t : list)
      for (uint32_t p : t) used[p] = 1;
  for (size_t p = 0; p < points; ++p) {
    if (!used[p] || r.local_of_point[p] != kNoPoint) continue;
    const auto& xy = shared.overlay.points[p];
    r.local_of_point[p] =
        slab.addVertex({xy[0], xy[1], r.side->z}, static_cast<uint32_t>(r.side->plane));
    ++*new_vertices;
  }
  return r;
}

int orientTet(const SlabMesh& slab, const uint32_t v[4]) {
  double p[4][3];
  for (int k = 0; k < 4; ++k)
    for (int c = 0; c < 3; ++c) p[k][c] = slab.positions[3 * size_t(v[k]) + size_t(c)];
  return orient3d(p[0], p[1], p[2], p[3]);
}

/// Replaces the tets of `slab` touching its refined planes by their pieces.
Status refineSlab(SlabMesh& slab, size_t index, const SharedPlane* below,
                  const SharedPlane* above, size_t* failed_plane) {
  if (below == nullptr && above == nullptr) return Status::ok();
  if (below != nullptr && !below->overlay.changed) below = nullptr;
  if (above != nullptr && !above->overlay.changed) above = nullptr;
  if (below == nullptr && above == nullptr) return Status::ok();
  size_t new_vertices = 0;
  PlaneRefinement bottom, top;
  if (below != nullptr) bottom = prepareRefinement(slab, *below, 1, &new_vertices);
  if (above != nullptr) top = prepareRefinement(slab, *above, 0, &new_vertices);

  std::vector<uint32_t> out;
  out.reserve(slab.tets.size());
  auto emit = [&](const uint32_t v[4], size_t t, size_t plane) -> Status {
    if (orientTet(slab, v) <= 0) {
      *failed_plane = plane;
      std::array<float, 3> c{0, 0, 0};
      for (int k = 0; k < 4; ++k)
        for (int i = 0; i < 3; ++i) c[size_t(i)] += 0.25f * slab.positions[3 * size_t(v[k]) + size_t(i)];
      return Status(StatusCode::kInternal,
                    "slab " + std::to_string(index) + ": refining tet " + std::to_string(t) +
                        " on " +
                        planeName(plane, plane == slab.top_plane ? slab.z_top : slab.z_bottom) +
                        " gives a non-positive tet at " + at3(c));
    }
    out.insert(out.end(), v, v + 4);
    return Status::ok();
  };
  for (size_t t = 0; t < slab.tetCount(); ++t) {
    const uint32_t* v = &slab.tets[4 * t];
    int bottom_slots[4], top_slots[4];
    int nb = 0, nt = 0;
    for (int k = 0; k < 4; ++k) {
      if (slab.vertex_plane[v[k]] == slab.bottom_plane)
        bottom_slots[nb++] = k;
      else
        top_slots[nt++] = k;
    }
    if (nb == 3 || nt == 3) {
      const bool face_on_top = nt == 3;
      const PlaneRefinement& r = face_on_top ? top : bottom;
      const int* slots = face_on_top ? top_slots : bottom_slots;
      const uint32_t apex = v[face_on_top ? bottom_slots[0] : top_slots[0]];
      if (r.side == nullptr) {
        out.insert(out.end(), v, v + 4);
        continue;
      }
      const auto tris = r.triangles(v[slots[0]], v[slots[1]], v[slots[2]]);
      if (tris.empty()) {
        out.insert(out.end(), v, v + 4);
        continue;
      }
      const size_t plane = face_on_top ? slab.top_plane : slab.bottom_plane;
      for (const auto& tri : tris) {
        // Counter-clockwise in (x, y): the apex must be on the +z side of the first order.
        const uint32_t cone[4] = {tri[0], face_on_top ? tri[2] : tri[1],
                                  face_on_top ? tri[1] : tri[2], apex};
        TETLOD_RETURN_IF_ERROR(emit(cone, t, plane));
      }
      continue;
    }
    // An edge on each plane: the joins of their pieces, each piece in the slots of its edge.
    const std::vector<uint32_t> bp =
        bottom.side != nullptr ? bottom.pieces(v[bottom_slots[0]], v[bottom_slots[1]])
                               : std::vector<uint32_t>{v[bottom_slots[0]], v[bottom_slots[1]]};
    const std::vector<uint32_t> tp =
        top.side != nullptr ? top.pieces(v[top_slots[0]], v[top_slots[1]])
                            : std::vector<uint32_t>{v[top_slots[0]], v[top_slots[1]]};
    if (bp.size() == 2 && tp.size() == 2) {
      out.insert(out.end(), v, v + 4);
      continue;
    }
    const size_t plane = bp.size() > 2 ? slab.bottom_plane : slab.top_plane;
    for (size_t i = 0; i + 1 < bp.size(); ++i)
      for (size_t j = 0; j + 1 < tp.size(); ++j) {
        uint32_t w[4] = {v[0], v[1], v[2], v[3]};
        w[bottom_slots[0]] = bp[i];
        w[bottom_slots[1]] = bp[i + 1];
        w[top_slots[0]] = tp[j];
        w[top_slots[1]] = tp[j + 1];
        TETLOD_RETURN_IF_ERROR(emit(w, t, plane));
      }
  }
  slab.tets = std::move(out);
  return Status::ok();
}

}  // namespace

// The exact overlay and refinement of every shared plane (see the file comment), on `slabs`.
// On error `*failed` is the plane. The outcome is that of overlaying every plane in order and
// then refining every slab in order (the first overlay that fails is the error, else the first
// refinement that fails), but a plane's overlay is made when its lower slab is refined and
// dropped after its upper one: two planes' overlays are held at a time, not every plane's.
Status overlayAndRefine(std::vector<SlabMesh>& slabs, PlaneConformityStats& local,
                        size_t* failed) {
  const size_t n = slabs.size();
  local.steiner_vertices = 0;
  // The overlay of the plane between slabs i and i + 1, with its statistics taken.
  auto overlayAbove = [&](size_t i, std::unique_ptr<SharedPlane>* out) -> Status {
    out->reset();
    if (i + 1 >= n || slabs[i].top_plane != slabs[i + 1].bottom_plane) return Status::ok();
    auto plane = std::make_unique<SharedPlane>();
    plane->lower = i;
    Status overlaid = overlayShared(slabs, *plane);
    if (!overlaid.isOk()) {
      *failed = slabs[i].top_plane;
      return overlaid;
    }
    ++local.planes;
    if (plane->overlay.changed) ++local.planes_changed;
    local.crossings += plane->overlay.crossings;
    local.points_on_edges += plane->overlay.points_on_edges;
    local.rounding_repairs += plane->overlay.rounding_repairs + plane->overlay.rounding_choices;
    // Steiner points: overlay points beyond the identified input points of both sides.
    size_t input_points = 0;
    std::vector<uint8_t> seen(plane->overlay.points.size(), 0);
    for (int s = 0; s < 2; ++s)
      for (uint32_t p : plane->sides[s].vertex_point)
        if (p != kNoPoint && !seen[p]) {
          seen[p] = 1;
          ++input_points;
        }
    local.steiner_vertices += plane->overlay.points.size() - input_points;
    *out = std::move(plane);
    return Status::ok();
  };
  // Refined into copies, so that an error leaves every slab as it was (and the later overlays
  // read the slabs as given).
  std::vector<SlabMesh> refined(n);
  std::vector<uint8_t> touched(n, 0);
  Status refine_error;
  size_t refine_failed = SIZE_MAX;
  std::unique_ptr<SharedPlane> below, above;
  for (size_t i = 0; i < n; ++i) {
    below = std::move(above);
    TETLOD_RETURN_IF_ERROR(overlayAbove(i, &above));
    if (!refine_error.isOk()) continue;  // only the overlays' outcome is still open
    const bool changes = (below != nullptr && below->overlay.changed) ||
                         (above != nullptr && above->overlay.changed);
    if (!changes) continue;
    refined[i] = slabs[i];
    touched[i] = 1;
    size_t failed_plane = SIZE_MAX;
    Status done = refineSlab(refined[i], i, below.get(), above.get(), &failed_plane);
    if (!done.isOk()) {
      refine_error = done;
      refine_failed = failed_plane;
      refined.clear();
    }
  }
  if (!refine_error.isOk()) {
    *failed = refine_failed;
    return refine_error;
  }
  for (size_t i = 0; i < n; ++i)
    if (touched[i]) slabs[i] = std::move(refined[i]);
  for (const SlabMesh& slab : slabs) local.tets_after += slab.tetCount();
  return Status::ok();
}

Status conformSlabs(std::vector<SlabMesh>& input_slabs, PlaneConformityStats* stats) {
  const auto start = std::chrono::steady_clock::now();
  PlaneConformityStats local;
  if (stats != nullptr) stats->failed_plane = SIZE_MAX;
  for (size_t i = 0; i < input_slabs.size(); ++i) {
    TETLOD_RETURN_IF_ERROR(checkSlab(input_slabs[i], i));
    local.tets_before += input_slabs[i].tetCount();
  }
  // First the flips (no new coordinates), on copies so that an error leaves the slabs as they
  // were; the overlay then resolves what they could not. Where the flips or the overlay after
  // them fail on a plane (the flips' inserted vertices can leave thin faces that the overlay's
  // rounding cannot split), that plane is left to the overlay alone and the others are flipped
  // again, so one such plane does not cost the others their flips. If the overlay fails on a
  // plane that was not flipped, it is tried on the slabs as given.
  //
  // The planes are not independent in time: the flips of the pair of slabs (i, i + 1) read
  // slab i as the pair below left it. So a round repeats the last one's flips up to the first
  // pair whose plane joined `overlay_only`: those pairs are kept (their slabs and counts), and
  // the round starts there, from that slab as it was before its pair's flips.
  //
  // The slabs as given and each slab before its pair's flips are kept packed (a tenth of their
  // size; unpacking gives them back exactly): as SlabMesh copies they were two of the three
  // copies of the level the conformity held, the largest part of a large build's peak.
  const size_t n = input_slabs.size();
  std::vector<detail::PackedSlab> given(n), before_flips(n);
  for (size_t i = 0; i < n; ++i) {
    auto packed = detail::PackedSlab::pack(input_slabs[i]);
    if (!packed) return packed.status();
    given[i] = std::move(*packed);
  }
  std::vector<SlabMesh> slabs = std::move(input_slabs);
  input_slabs.clear();
  // Slab i as given (into `out`), and the slabs as given back into input_slabs (on an error).
  auto givenSlab = [&](size_t i, SlabMesh& out) -> Status {
    auto unpacked = given[i].unpack();
    if (!unpacked) return unpacked.status();
    out = std::move(*unpacked);
    return Status::ok();
  };
  auto restoreGiven = [&]() -> Status {
    input_slabs.assign(n, SlabMesh{});
    for (size_t i = 0; i < n; ++i) TETLOD_RETURN_IF_ERROR(givenSlab(i, input_slabs[i]));
    return Status::ok();
  };
  // An internal error (zlib) on the way: the slabs as given back, then the error.
  auto fail = [&](const Status& error) -> Status {
    slabs.clear();
    (void)restoreGiven();
    return error;
  };
  std::vector<detail::PlaneFlipStats> pair_flips(n);
  std::set<size_t> overlay_only;  // planes (input plane index) not flipped
  PlaneConformityStats flipped_stats;
  Status status;
  size_t failed = SIZE_MAX;
  size_t kept_pairs = 0;  // pairs [0, kept_pairs) as in the last round
  size_t last_done = 0;   // pairs the last round flipped (or passed over)
  for (size_t round = 0; round <= n; ++round) {
    if (kept_pairs == 0) {
      for (size_t k = 0; k < n && round > 0; ++k)
        if (Status s = givenSlab(k, slabs[k]); !s.isOk()) return fail(s);
    } else {
      // Slabs past the last round's pairs are as given; slab kept_pairs is then too when no
      // pair of the last round touched its top.
      if (kept_pairs < last_done) {
        auto unpacked = before_flips[kept_pairs].unpack();
        if (!unpacked) return fail(unpacked.status());
        slabs[kept_pairs] = std::move(*unpacked);
      }
      for (size_t k = kept_pairs + 1; k <= last_done; ++k)
        if (Status s = givenSlab(k, slabs[k]); !s.isOk()) return fail(s);
    }
    status = Status::ok();
    failed = SIZE_MAX;
    size_t pairs_done = kept_pairs;
    for (size_t i = kept_pairs; i + 1 < n && status.isOk(); ++i) {
      pairs_done = i + 1;
      auto packed = detail::PackedSlab::pack(slabs[i]);
      if (!packed) return fail(packed.status());
      before_flips[i] = std::move(*packed);
      pair_flips[i] = detail::PlaneFlipStats{};
      if (slabs[i].top_plane != slabs[i + 1].bottom_plane) continue;
      if (overlay_only.count(slabs[i].top_plane)) continue;
      status = detail::flipSharedPlane(slabs[i], slabs[i + 1], &pair_flips[i]);
      if (!status.isOk()) {
        status = status.withContext(planeName(slabs[i].top_plane, slabs[i].z_top));
        failed = slabs[i].top_plane;
      }
    }
    flipped_stats = local;
    for (size_t i = 0; i < pairs_done; ++i) {
      const detail::PlaneFlipStats& flips = pair_flips[i];
      flipped_stats.inserted_vertices += flips.inserted_in_faces + flips.inserted_on_edges;
      flipped_stats.flips += flips.flips;
      flipped_stats.flips_refused += flips.flips_refused;
      flipped_stats.constraints_recovered += flips.constraints_recovered;
      flipped_stats.constraints_left += flips.constraints_left;
    }
    if (status.isOk()) status = overlayAndRefine(slabs, flipped_stats, &failed);
    if (status.isOk() || failed == SIZE_MAX) break;
    // A refinement that fails is reported on one of its slab's planes; the fault may come from
    // the other one, so a plane that fails again takes its slabs' other planes with it.
    const std::set<size_t> was = overlay_only;
    if (!overlay_only.insert(failed).second) {
      bool more = false;
      for (const detail::PackedSlab& slab : given) {
        if (slab.topPlane() == failed)
          more = overlay_only.insert(slab.bottomPlane()).second || more;
        if (slab.bottomPlane() == failed)
          more = overlay_only.insert(slab.topPlane()).second || more;
      }
      if (!more) break;
    }
    last_done = pairs_done;
    kept_pairs = pairs_done;
    for (size_t i = 0; i < pairs_done; ++i) {
      const size_t plane = given[i].topPlane();
      if (overlay_only.count(plane) && !was.count(plane)) {
        kept_pairs = i;
        break;
      }
    }
  }
  if (status.isOk()) {
    local = flipped_stats;
    // Shared planes only (a slab's other plane taken along may be a cap of the level).
    for (size_t i = 0; i + 1 < n; ++i)
      if (given[i].topPlane() == given[i + 1].bottomPlane() &&
          overlay_only.count(given[i].topPlane()))
        ++local.planes_overlay_only;
  } else {
    slabs.clear();
    TETLOD_RETURN_IF_ERROR(restoreGiven());
    std::vector<SlabMesh> plain = input_slabs;
    size_t plain_failed = SIZE_MAX;
    if (!overlayAndRefine(plain, local, &plain_failed).isOk()) {
      if (stats != nullptr) stats->failed_plane = failed;
      return status;
    }
    local.planes_overlay_only = local.planes;
    slabs = std::move(plain);
  }
  input_slabs = std::move(slabs);
  local.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (stats != nullptr) *stats = local;
  return Status::ok();
}

TetMesh assembleLevel(const std::vector<SlabMesh>& slabs, int32_t label) {
  TetMesh mesh;
  std::map<std::array<uint32_t, 3>, uint32_t> vertex_of_key;  // (plane, x bits, y bits)
  size_t tet_count = 0;
  for (const SlabMesh& slab : slabs) tet_count += slab.tetCount();
  mesh.tets.reserve(4 * tet_count);
  for (const SlabMesh& slab : slabs) {
    const size_t n = slab.vertexCount();
    std::vector<uint8_t> used(n, 0);
    for (uint32_t v : slab.tets)
      if (v < n) used[v] = 1;
    std::vector<uint32_t> global(n, kNoPoint);
    for (size_t v = 0; v < n; ++v) {
      if (!used[v]) continue;
      const std::array<uint32_t, 3> key{slab.vertex_plane[v], coordinateBits(slab.positions[3 * v]),
                                        coordinateBits(slab.positions[3 * v + 1])};
      auto [it, inserted] =
          vertex_of_key.emplace(key, static_cast<uint32_t>(mesh.vertexCount()));
      if (inserted)
        mesh.positions.insert(mesh.positions.end(),
                              {slab.positions[3 * v], slab.positions[3 * v + 1],
                               slab.positions[3 * v + 2]});
      global[v] = it->second;
    }
    for (uint32_t v : slab.tets) mesh.tets.push_back(v < n ? global[v] : kNoPoint);
  }
  mesh.tet_labels.assign(mesh.tetCount(), label);
  return mesh;
}

}  // namespace tetlod::lod
