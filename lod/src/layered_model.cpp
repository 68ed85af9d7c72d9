// Layered model analysis (analyzeLayeredModel): the input structure of Hong, Yan, Shi 2000,
// section 2 (layered tetrahedra, Fig. 3), the counts T_i and N0 of eq. 1-2, and the border /
// internal classification that starts section 3.
//
// Method:
// - Untrusted input is checked first (sizes, index range, repeated indices, finite coordinates).
// - The z values of the vertices used by tets are chain-clustered with clusterPlanes, the same
//   clustering checkTetMesh uses, so both agree on what is layered. A tet is good when its
//   vertices lie on exactly two adjacent clusters, neither wider than the tolerance. The mesh is
//   layered exactly when every tet is good (and every unused vertex lies on a plane).
// - Diagnosis of the first bad tet: a vertex moved off its plane forms a cluster of its own that
//   splits a layer, so the tets of that layer span "non-adjacent" planes although the vertex is
//   the culprit. A cluster is therefore taken as a real plane unless it is wider than the
//   tolerance or removing it would make more tets good (two-plane tets spanning its two
//   neighbours) than it keeps good (tets using it). Vertices on clusters that are not planes are
//   reported as "on no plane"; plane indices in messages count the real planes only. This only
//   shapes the message: in a layered mesh every cluster is a real plane.
// - Border tets: a tet is a border tet when one of its faces is a boundary face (used by one tet
//   only), found by extractBoundary.
#include "tetlod/lod/layered_model.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

namespace tetlod::lod {

namespace {

constexpr size_t kMaxTets = (size_t(1) << 30) - 1;  // extractBoundary packs 4 * tet + face
constexpr uint32_t kNoCluster = UINT32_MAX;

std::string fmt(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

/// Per tet: its lowest and highest cluster and how many distinct clusters its vertices use.
struct TetSpan {
  uint32_t lo = 0;
  uint32_t hi = 0;
  uint8_t distinct = 0;
};

/// Writes the message naming why tet `t` is not a layered tet.
std::string describeBadTet(const TetMesh& mesh, size_t t, const std::vector<uint32_t>& cluster_of,
                           const TetSpan& span, const PlaneClusters& clusters,
                           const std::vector<uint8_t>& wide,
                           const std::vector<uint32_t>& plane_index, double tolerance) {
  const uint32_t* tv = &mesh.tets[4 * t];
  auto zOf = [&](uint32_t v) { return double(mesh.positions[3 * size_t(v) + 2]); };
  std::string head = "tet " + std::to_string(t) + " (vertices ";
  for (int k = 0; k < 4; ++k) head += (k ? ", " : "") + std::to_string(tv[k]);
  head += " at z = ";
  for (int k = 0; k < 4; ++k) head += (k ? ", " : "") + fmt(zOf(tv[k]));
  head += ")";

  // A vertex on a cluster that is not a plane.
  for (int k = 0; k < 4; ++k) {
    const uint32_t c = cluster_of[tv[k]];
    if (plane_index[c] != kNoCluster) continue;
    const double z = zOf(tv[k]);
    std::string why =
        head + ": vertex " + std::to_string(tv[k]) + " at z = " + fmt(z) + " is on no plane";
    if (wide[c]) {
      why += ": the z values from " + fmt(clusters.lows[c]) + " to " + fmt(clusters.highs[c]) +
             " chain within the tolerance " + fmt(tolerance) + " but span more than it";
      return why;
    }
    // The nearest real planes below and above.
    size_t below = kNoCluster, above = kNoCluster;
    for (size_t p = 0; p < clusters.planes.size(); ++p) {
      if (plane_index[p] == kNoCluster) continue;
      if (clusters.planes[p] < z) below = p;
      if (clusters.planes[p] > z && above == kNoCluster) above = p;
    }
    auto plane = [&](size_t p) {
      return "plane " + std::to_string(plane_index[p]) + " at z = " + fmt(clusters.planes[p]);
    };
    if (below != kNoCluster && above != kNoCluster)
      why += " (it lies between " + plane(below) + " and " + plane(above) + ")";
    else if (below != kNoCluster)
      why += " (it lies above the top " + plane(below) + ")";
    else if (above != kNoCluster)
      why += " (it lies below the bottom " + plane(above) + ")";
    return why;
  }
  const uint32_t lo = plane_index[span.lo], hi = plane_index[span.hi];
  const std::string zlo = fmt(clusters.planes[span.lo]), zhi = fmt(clusters.planes[span.hi]);
  if (span.distinct == 1)
    return head + " has all four vertices on plane " + std::to_string(lo) + " (z = " + zlo +
           "): a layered tet spans two adjacent planes";
  if (span.distinct >= 3) {
    std::string list;
    for (int k = 0; k < 4; ++k)
      list += (k ? ", " : "") + std::to_string(plane_index[cluster_of[tv[k]]]);
    return head + " spans planes " + std::to_string(lo) + " to " + std::to_string(hi) +
           " (z = " + zlo + " to " + zhi + "; its vertices are on planes " + list +
           "): a layered tet spans two adjacent planes";
  }
  return head + " has its vertices on planes " + std::to_string(lo) + " and " + std::to_string(hi) +
         " (z = " + zlo + " and " + zhi + "), which are not adjacent";
}

}  // namespace

StatusOr<LayeredModel> analyzeLayeredModel(const TetMesh& mesh,
                                           const LayeredModelOptions& options) {
  // Untrusted input: sizes, indices, coordinates.
  if (mesh.positions.size() % 3 != 0)
    return Status(StatusCode::kInvalidMesh,
                  "the mesh has " + std::to_string(mesh.positions.size()) +
                      " coordinates, not a multiple of 3 (x, y, z per vertex)");
  if (mesh.tets.size() % 4 != 0)
    return Status(StatusCode::kInvalidMesh, "the mesh has " + std::to_string(mesh.tets.size()) +
                                                " tet indices, not a multiple of 4");
  const size_t vertex_count = mesh.vertexCount();
  const size_t tet_count = mesh.tetCount();
  if (tet_count > kMaxTets)
    return Status(StatusCode::kOutOfRange, "the mesh has " + std::to_string(tet_count) +
                                               " tets; at most " + std::to_string(kMaxTets) +
                                               " are supported");
  if (vertex_count > size_t(UINT32_MAX))
    return Status(StatusCode::kOutOfRange, "the mesh has " + std::to_string(vertex_count) +
                                               " vertices; at most 2^32 - 1 are supported");
  for (size_t t = 0; t < tet_count; ++t) {
    const uint32_t* tv = &mesh.tets[4 * t];
    for (int k = 0; k < 4; ++k) {
      if (tv[k] >= vertex_count)
        return Status(StatusCode::kOutOfRange, "tet " + std::to_string(t) + " uses vertex " +
                                                   std::to_string(tv[k]) + " but the mesh has " +
                                                   std::to_string(vertex_count) + " vertices");
    }
    for (int a = 0; a < 4; ++a)
      for (int b = a + 1; b < 4; ++b)
        if (tv[a] == tv[b])
          return Status(StatusCode::kInvalidMesh, "tet " + std::to_string(t) + " uses vertex " +
                                                      std::to_string(tv[a]) + " twice");
  }
  double lo_corner[3] = {0, 0, 0}, hi_corner[3] = {0, 0, 0};
  for (size_t v = 0; v < vertex_count; ++v) {
    const float* p = &mesh.positions[3 * v];
    for (int c = 0; c < 3; ++c) {
      if (!std::isfinite(p[c]))
        return Status(StatusCode::kNonFinite, "vertex " + std::to_string(v) +
                                                  " has a non-finite coordinate (" + fmt(p[0]) +
                                                  ", " + fmt(p[1]) + ", " + fmt(p[2]) + ")");
      if (v == 0 || p[c] < lo_corner[c]) lo_corner[c] = p[c];
      if (v == 0 || p[c] > hi_corner[c]) hi_corner[c] = p[c];
    }
  }
  if (std::isnan(options.plane_tolerance))
    return Status(StatusCode::kInvalidArgument, "plane tolerance is NaN");
  if (tet_count == 0)
    return Status(StatusCode::kNotLayered, "the mesh has no tets: a layered model needs one");

  const double dx = hi_corner[0] - lo_corner[0], dy = hi_corner[1] - lo_corner[1],
               dz = hi_corner[2] - lo_corner[2];
  const double tolerance = options.plane_tolerance >= 0
                               ? options.plane_tolerance
                               : 1e-6 * std::sqrt(dx * dx + dy * dy + dz * dz);

  // Planes: chain clusters of the z values of used vertices.
  std::vector<uint8_t> referenced(vertex_count, 0);
  for (uint32_t v : mesh.tets) referenced[v] = 1;
  std::vector<double> zs;
  for (size_t v = 0; v < vertex_count; ++v)
    if (referenced[v]) zs.push_back(mesh.positions[3 * v + 2]);
  const PlaneClusters clusters = clusterPlanes(std::move(zs), tolerance);
  const size_t cluster_count = clusters.planes.size();
  std::vector<uint8_t> wide(cluster_count, 0);
  for (size_t c = 0; c < cluster_count; ++c)
    wide[c] = clusters.highs[c] - clusters.lows[c] > tolerance;
  std::vector<uint32_t> cluster_of(vertex_count, kNoCluster);
  for (size_t v = 0; v < vertex_count; ++v)
    if (referenced[v]) cluster_of[v] = uint32_t(clusters.clusterOf(mesh.positions[3 * v + 2]));

  // Spans of the tets (computed where needed, not stored: 12 bytes a tet); good tets lie on
  // two adjacent clusters that are planes.
  auto spanOf = [&](size_t t) {
    const uint32_t* tv = &mesh.tets[4 * t];
    uint32_t c[4];
    for (int k = 0; k < 4; ++k) c[k] = cluster_of[tv[k]];
    std::sort(c, c + 4);
    TetSpan s;
    s.lo = c[0];
    s.hi = c[3];
    s.distinct = uint8_t(1 + (c[1] != c[0]) + (c[2] != c[1]) + (c[3] != c[2]));
    return s;
  };
  size_t first_bad = tet_count;
  for (size_t t = 0; t < tet_count && first_bad == tet_count; ++t) {
    const TetSpan s = spanOf(t);
    const bool good = s.distinct == 2 && s.hi == s.lo + 1 && !wide[s.lo] && !wide[s.hi];
    if (!good) first_bad = t;
  }

  if (first_bad < tet_count) {
    // Which clusters are real planes (see the file comment), then name the first bad tet.
    std::vector<size_t> keeps(cluster_count, 0), would_fix(cluster_count, 0);
    for (size_t t = 0; t < tet_count; ++t) {
      const TetSpan s = spanOf(t);
      if (s.distinct != 2 || wide[s.lo] || wide[s.hi]) continue;
      if (s.hi == s.lo + 1) {
        ++keeps[s.lo];
        ++keeps[s.hi];
      } else if (s.hi == s.lo + 2) {
        ++would_fix[s.lo + 1];
      }
    }
    std::vector<uint32_t> plane_index(cluster_count, kNoCluster);
    uint32_t next = 0;
    for (size_t c = 0; c < cluster_count; ++c)
      if (!wide[c] && would_fix[c] <= keeps[c]) plane_index[c] = next++;
    // The first tet that is bad with respect to the real planes. One exists: a tet bad on the
    // clusters uses a cluster that is not a plane, or is bad on the planes as well, and every
    // cluster holds vertices of some tet.
    for (size_t t = 0; t < tet_count; ++t) {
      const uint32_t* tv = &mesh.tets[4 * t];
      bool on_planes = true;
      for (int k = 0; k < 4; ++k)
        on_planes = on_planes && plane_index[cluster_of[tv[k]]] != kNoCluster;
      const TetSpan s = spanOf(t);
      if (!on_planes || s.distinct != 2 || plane_index[s.hi] != plane_index[s.lo] + 1) {
        first_bad = t;
        break;
      }
    }
    return Status(
        StatusCode::kNotLayered,
        "not a layered model: " + describeBadTet(mesh, first_bad, cluster_of, spanOf(first_bad),
                                                 clusters, wide, plane_index, tolerance));
  }

  LayeredModel model;
  model.planes = clusters.planes;
  model.plane_tolerance = tolerance;
  model.vertex_plane = std::move(cluster_of);
  // Unused vertices must lie on a plane too: within the tolerance of a cluster's z range.
  for (size_t v = 0; v < vertex_count; ++v) {
    if (referenced[v]) continue;
    const double z = mesh.positions[3 * v + 2];
    const size_t c = clusters.clusterOf(z);
    for (size_t candidate = c; candidate <= c + 1 && candidate < cluster_count; ++candidate) {
      if (z >= clusters.lows[candidate] - tolerance && z <= clusters.highs[candidate] + tolerance) {
        model.vertex_plane[v] = uint32_t(candidate);
        break;
      }
    }
    if (model.vertex_plane[v] == kNoCluster)
      return Status(StatusCode::kNotLayered, "not a layered model: vertex " + std::to_string(v) +
                                                 " (used by no tet) at z = " + fmt(z) +
                                                 " is on no plane");
  }

  const size_t layer_count = cluster_count - 1;  // >= 1: a good tet spans two clusters
  if (layer_count > kMaxLayers)
    return Status(StatusCode::kOutOfRange, "the mesh has " + std::to_string(layer_count) +
                                               " layers; at most " + std::to_string(kMaxLayers) +
                                               " are supported");
  model.tets_per_layer.assign(layer_count, 0);
  model.border_tets_per_layer.assign(layer_count, 0);
  for (size_t t = 0; t < tet_count; ++t) {
    const uint32_t* tv = &mesh.tets[4 * t];
    // Its span's low cluster (cluster_of is now vertex_plane).
    const uint32_t layer = std::min(std::min(model.vertex_plane[tv[0]], model.vertex_plane[tv[1]]),
                                    std::min(model.vertex_plane[tv[2]], model.vertex_plane[tv[3]]));
    int upper = 0;
    for (int k = 0; k < 4; ++k) upper += model.vertex_plane[tv[k]] == layer + 1;
    ++model.tets_per_layer[layer];
    if (upper == 3)
      ++model.t0;
    else if (upper == 1)
      ++model.t1;
    else
      ++model.t2;
  }
  model.input_tets = tet_count;

  // Border tets (paper section 3): at least one face on the boundary surface.
  if (!options.border) return model;
  model.boundary = extractBoundary(mesh);
  model.border_faces.assign(tet_count, 0);
  for (const BoundaryFace& f : model.boundary) model.border_faces[f.tet] |= uint8_t(1u << f.face);
  for (size_t t = 0; t < tet_count; ++t) {
    if (model.border_faces[t] == 0) continue;
    ++model.border_tets;
    ++model.border_tets_per_layer[model.tetLayer(mesh, t)];
  }
  return model;
}

}  // namespace tetlod::lod
