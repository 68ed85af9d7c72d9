// Repair of pinched vertices on a shared kept plane: see pinch_repair.h.
#include "pinch_repair.h"

#include <algorithm>
#include <array>
#include <map>
#include <optional>

#include "tetlod/lod/mesh_check.h"
#include "tetlod/lod/plane_conformity.h"
#include "tetlod/lod/predicates.h"

namespace tetlod::lod::detail {
namespace {

using Face = std::array<uint32_t, 3>;

Face sorted(Face f) {
  std::sort(f.begin(), f.end());
  return f;
}

std::array<double, 3> at(const SlabMesh& s, uint32_t v) {
  return {double(s.positions[3 * v]), double(s.positions[3 * v + 1]),
          double(s.positions[3 * v + 2])};
}

int orient(const SlabMesh& s, uint32_t a, uint32_t b, uint32_t c, uint32_t d) {
  const auto pa = at(s, a), pb = at(s, b), pc = at(s, c), pd = at(s, d);
  return orient3d(pa.data(), pb.data(), pc.data(), pd.data());
}

// The vertex of `s` on the plane z = `z` at (x, y) of `p` (exact float keys).
std::optional<uint32_t> findVertex(const SlabMesh& s, float z, float x, float y) {
  for (uint32_t v = 0; v < s.vertexCount(); ++v)
    if (s.positions[3 * v + 2] == z && coordinateBits(s.positions[3 * v]) == coordinateBits(x) &&
        coordinateBits(s.positions[3 * v + 1]) == coordinateBits(y))
      return v;
  return std::nullopt;
}

// The faces through `v` used by one tet of `s` (its boundary star), each with the opposite
// vertex of that tet.
std::map<Face, uint32_t> boundaryStar(const SlabMesh& s, uint32_t v) {
  std::map<Face, std::pair<int, uint32_t>> uses;
  for (size_t t = 0; t < s.tetCount(); ++t) {
    const uint32_t* q = &s.tets[4 * t];
    if (q[0] != v && q[1] != v && q[2] != v && q[3] != v) continue;
    for (int k = 0; k < 4; ++k) {
      const Face f = sorted({q[(k + 1) % 4], q[(k + 2) % 4], q[(k + 3) % 4]});
      if (f[0] != v && f[1] != v && f[2] != v) continue;
      auto& u = uses[f];
      ++u.first;
      u.second = q[k];
    }
  }
  std::map<Face, uint32_t> out;
  for (const auto& [f, u] : uses)
    if (u.first == 1) out.emplace(f, u.second);
  return out;
}

bool onPlane(const SlabMesh& s, const Face& f, float z) {
  return s.positions[3 * f[0] + 2] == z && s.positions[3 * f[1] + 2] == z &&
         s.positions[3 * f[2] + 2] == z;
}

uint32_t third(const Face& f, uint32_t a, uint32_t b) {
  for (uint32_t x : f)
    if (x != a && x != b) return x;
  return a;
}

bool slabValid(const SlabMesh& s) {
  CheckOptions check;
  check.quality = false;
  const MeshReport r = checkTetMesh(toTetMesh(s), check);
  return r.valid() && r.layers.layered && r.layers.planes.size() == 2;
}

// Tries to fill the notch (v, x, y) of `s` (plane z); true when tets were added. With
// `validate`, a fill is kept only when the slab still passes the checker; without, only the
// local tests (positive tets, each on the far side of the faces it takes over) are made and
// the caller checks the slab. The walk along s's walls takes at most `max_walk` faces.
bool fillNotch(SlabMesh& s, float z, uint32_t v, uint32_t x, uint32_t y, size_t* added,
               bool validate = true, int max_walk = 4) {
  const std::map<Face, uint32_t> star = boundaryStar(s, v);
  if (star.count(sorted({v, x, y}))) return false;
  // Walks s's lateral boundary around v from edge v-x; the polygon x, p_1 .. p_k, y.
  for (int start = 0; start < 2; ++start) {
    std::vector<uint32_t> polygon{x};
    Face previous{0, 0, 0};
    uint32_t current = x;
    int seen = 0;
    bool ok = false;
    for (int step = 0; step < max_walk; ++step) {
      std::optional<Face> next;
      int index = 0;
      for (const auto& [f, apex] : star) {
        (void)apex;
        if (f == previous || std::find(f.begin(), f.end(), current) == f.end()) continue;
        if (step == 0 && index++ != start) continue;
        next = f;
        break;
      }
      if (!next || onPlane(s, *next, z)) break;
      const uint32_t p = third(*next, v, current);
      previous = *next;
      current = p;
      ++seen;
      if (p == y) {
        ok = true;
        break;
      }
      polygon.push_back(p);
    }
    if (!ok || seen < 1) continue;
    polygon.push_back(y);
    const size_t n = polygon.size();
    for (size_t pivot = 0; pivot < n; ++pivot) {
      std::vector<std::array<uint32_t, 4>> fan;
      bool good = true;
      for (size_t i = 1; i + 1 < n && good; ++i) {
        std::array<uint32_t, 4> t{v, polygon[pivot], polygon[(pivot + i) % n],
                                  polygon[(pivot + i + 1) % n]};
        const int o = orient(s, t[0], t[1], t[2], t[3]);
        if (o == 0) good = false;
        if (o < 0) std::swap(t[2], t[3]);
        fan.push_back(t);
      }
      if (!good) continue;
      // Every face a new tet shares with s or with another new tet: apexes on opposite sides.
      std::map<Face, uint32_t> mine;
      for (const auto& t : fan)
        for (int k = 0; k < 4 && good; ++k) {
          const Face f = sorted({t[(k + 1) % 4], t[(k + 2) % 4], t[(k + 3) % 4]});
          std::optional<uint32_t> other;
          if (auto it = star.find(f); it != star.end()) other = it->second;
          if (auto it = mine.find(f); it != mine.end()) {
            if (other) good = false;  // three tets on one face
            other = it->second;
          }
          if (other) {
            const int a = orient(s, f[0], f[1], f[2], t[k]);
            const int b = orient(s, f[0], f[1], f[2], *other);
            if (a == 0 || b == 0 || a == b) good = false;
          }
          mine.emplace(f, t[k]);
        }
      if (!good) continue;
      const size_t before = s.tets.size();
      for (const auto& t : fan) s.tets.insert(s.tets.end(), t.begin(), t.end());
      if (!validate || slabValid(s)) {
        *added += fan.size();
        return true;
      }
      s.tets.resize(before);
    }
  }
  return false;
}

// The vertices of `s` on the plane z = `z`, by their exact (x, y).
std::map<std::pair<uint32_t, uint32_t>, uint32_t> planeVertices(const SlabMesh& s, float z) {
  std::map<std::pair<uint32_t, uint32_t>, uint32_t> out;
  for (uint32_t v = 0; v < s.vertexCount(); ++v)
    if (s.positions[3 * v + 2] == z)
      out.emplace(std::make_pair(coordinateBits(s.positions[3 * v]),
                                 coordinateBits(s.positions[3 * v + 1])),
                  v);
  return out;
}

// The faces of `s` with three vertices on the plane z = `z` (its cap there), sorted.
std::vector<Face> capFaces(const SlabMesh& s, float z) {
  std::vector<Face> out;
  for (size_t t = 0; t < s.tetCount(); ++t) {
    const uint32_t* q = &s.tets[4 * t];
    for (int k = 0; k < 4; ++k) {
      const Face f = sorted({q[(k + 1) % 4], q[(k + 2) % 4], q[(k + 3) % 4]});
      if (onPlane(s, f, z)) out.push_back(f);
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

double planarArea(const SlabMesh& s, const Face& f) {
  const auto a = at(s, f[0]), b = at(s, f[1]), c = at(s, f[2]);
  return 0.5 * std::abs((b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]));
}

// Fills, in `s`, the triangles of `o`'s cap on z that `s` lacks; returns the fills made.
size_t fillNotchesOf(SlabMesh& s, const SlabMesh& o, float z, PinchRepairStats* stats,
                     bool validate) {
  size_t fills = 0;
  const std::vector<Face> other = capFaces(o, z);
  // No fill adds a vertex, so the plane's vertices stay; the cap grows by each filled triangle.
  const auto mine = planeVertices(s, z);
  std::vector<Face> have = capFaces(s, z);
  for (bool progress = true; progress;) {
    progress = false;
    for (const Face& f : other) {
      std::array<uint32_t, 3> w{};
      bool all = true;
      for (int k = 0; k < 3; ++k) {
        const auto it = mine.find({coordinateBits(o.positions[3 * f[size_t(k)]]),
                                   coordinateBits(o.positions[3 * f[size_t(k)] + 1])});
        if (it == mine.end()) {
          all = false;
          break;
        }
        w[size_t(k)] = it->second;
      }
      if (!all) continue;
      const Face g = sorted(w);
      if (std::binary_search(have.begin(), have.end(), g)) continue;
      size_t added = 0;
      for (int k = 0; k < 3 && !added; ++k)
        if (fillNotch(s, z, w[size_t(k)], w[size_t(k + 1) % 3], w[size_t(k + 2) % 3], &added,
                      validate)) {
          ++fills;
          if (stats) {
            ++stats->notches_filled;
            stats->notch_tets += added;
            stats->notch_area_mm2 += planarArea(s, g);
          }
        }
      if (added) {
        progress = true;  // the walls changed: the triangles refused so far get another pass
        have.insert(std::upper_bound(have.begin(), have.end(), g), g);
      }
    }
  }
  return fills;
}

// The problems of the level made of slabs [first, last] that fills can cause: non-manifold
// boundary edges and vertices, and intersecting boundary faces.
size_t levelProblems(const std::vector<SlabMesh>& slabs, size_t first, size_t last,
                     int32_t label) {
  CheckOptions check;
  check.quality = false;
  const std::vector<SlabMesh> part(slabs.begin() + long(first), slabs.begin() + long(last) + 1);
  const MeshReport r = checkTetMesh(assembleLevel(part, label), check);
  return r.non_manifold_vertices.count + r.non_manifold_edges.count + r.intersecting_faces.count;
}

// Fills one notch at the pinched vertex (x, y) of the plane z shared by `lower` and `upper`:
// a cap triangle of one slab at the vertex that the other lacks, in the upper slab first, and
// the small fills first (walls of at most four faces, then six). True when a fill was made.
bool fillOnePinchNotch(SlabMesh& lower, SlabMesh& upper, float z, float x, float y,
                       PinchRepairStats* stats) {
  for (const int max_walk : {4, 6}) {
    for (int side = 0; side < 2; ++side) {
      SlabMesh& s = side == 0 ? upper : lower;
      const SlabMesh& o = side == 0 ? lower : upper;
      const auto vs = findVertex(s, z, x, y);
      const auto vo = findVertex(o, z, x, y);
      if (!vs || !vo) continue;
      // The other side's cap triangles at v, in s's vertices.
      for (const auto& [f, apex] : boundaryStar(o, *vo)) {
        (void)apex;
        if (!onPlane(o, f, z)) continue;
        std::array<uint32_t, 2> ends{};
        int m = 0;
        for (uint32_t w : f)
          if (w != *vo) ends[size_t(m++)] = w;
        const auto a = findVertex(s, z, o.positions[3 * ends[0]], o.positions[3 * ends[0] + 1]);
        const auto b = findVertex(s, z, o.positions[3 * ends[1]], o.positions[3 * ends[1] + 1]);
        if (!a || !b) continue;
        size_t added = 0;
        if (fillNotch(s, z, *vs, *a, *b, &added, true, max_walk)) {
          if (stats) stats->tets_added += added;
          return true;
        }
      }
    }
  }
  return false;
}

}  // namespace

void fillPlaneNotches(std::vector<SlabMesh>& slabs, int32_t label, PinchRepairStats* stats) {
  for (size_t i = 0; i + 1 < slabs.size(); ++i) {
    SlabMesh& lower = slabs[i];
    SlabMesh& upper = slabs[i + 1];
    if (lower.tetCount() == 0 || upper.tetCount() == 0 || lower.top_plane != upper.bottom_plane)
      continue;
    // The fills change the two slabs only; the level around them is the slabs next to them too
    // (a filled tet's edge on the far plane meets the next slab's cap).
    const size_t first = i > 0 ? i - 1 : 0, last = std::min(slabs.size() - 1, i + 2);
    const SlabMesh lower_was = lower, upper_was = upper;
    std::optional<size_t> problems_before;
    // All fills at once, then one check; when that fails, fill by fill with the slab checked
    // after each (slow: the checker runs once per fill).
    for (const bool validate : {false, true}) {
      PinchRepairStats local;
      size_t fills = fillNotchesOf(upper, lower, lower.z_top, &local, validate);
      fills += fillNotchesOf(lower, upper, lower.z_top, &local, validate);
      if (fills == 0) break;
      bool ok = validate || (slabValid(lower) && slabValid(upper));
      if (ok) {
        // Kept only when the level has no more problems there than before.
        if (!problems_before) {
          std::vector<SlabMesh> was(slabs.begin() + long(first), slabs.begin() + long(last) + 1);
          was[i - first] = lower_was;
          was[i + 1 - first] = upper_was;
          problems_before = levelProblems(was, 0, was.size() - 1, label);
        }
        ok = levelProblems(slabs, first, last, label) <= *problems_before;
      }
      if (ok) {
        if (stats) {
          stats->notches_filled += local.notches_filled;
          stats->notch_tets += local.notch_tets;
          stats->notch_area_mm2 += local.notch_area_mm2;
        }
        break;
      }
      lower = lower_was;
      upper = upper_was;
      if (validate && stats) ++stats->notch_fills_undone;
    }
  }
}

size_t repairPlanePinches(std::vector<SlabMesh>& slabs, int32_t label, size_t max_vertices,
                          PinchRepairStats* stats) {
  CheckOptions quick;
  quick.quality = false;
  quick.self_intersections = false;
  quick.max_listed = max_vertices;
  // Each round fills at most one notch per pinched vertex; a vertex whose caps overlap in a
  // wider fan can need a fill from each side (the first fill leaves it pinched), so the level
  // is checked again after a round that filled, up to kRounds rounds.
  constexpr int kRounds = 4;
  size_t first_pinched = 0, remaining = 0;
  for (int round = 0; round <= kRounds; ++round) {
    const TetMesh level = assembleLevel(slabs, label);
    const MeshReport report = checkTetMesh(level, quick);
    size_t pinched = 0, fills = 0;
    for (uint64_t u : report.non_manifold_vertices.first) {
      const float x = level.positions[3 * u], y = level.positions[3 * u + 1],
                  z = level.positions[3 * u + 2];
      for (size_t i = 0; i + 1 < slabs.size(); ++i) {
        SlabMesh& lower = slabs[i];
        SlabMesh& upper = slabs[i + 1];
        if (lower.tetCount() == 0 || upper.tetCount() == 0 ||
            lower.top_plane != upper.bottom_plane || lower.z_top != z)
          continue;
        ++pinched;
        if (round < kRounds && fillOnePinchNotch(lower, upper, z, x, y, stats)) ++fills;
        break;
      }
    }
    if (round == 0) {
      first_pinched = pinched;
      if (stats) stats->pinched += pinched;
    }
    remaining = pinched;
    if (pinched == 0 || fills == 0) break;
  }
  const size_t repaired = first_pinched > remaining ? first_pinched - remaining : 0;
  if (stats) stats->repaired += repaired;
  return repaired;
}

}  // namespace tetlod::lod::detail
