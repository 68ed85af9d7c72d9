// JSON form of the tet mesh checker's report (meshReportToJson), written with nlohmann_json.
// Problem lists become {"count": N, "first": [...]}; edge lists give vertex pairs [a, b].
// Non-finite numbers (a boundary volume over NaN coordinates) are written as null.
#include "tetlod/io/report_json.h"

#include <cmath>
#include <nlohmann/json.hpp>

namespace tetlod::io {

namespace {

using nlohmann::json;

json problemList(const lod::ProblemList& list, bool edges = false) {
  json first = json::array();
  for (uint64_t element : list.first) {
    if (edges) {
      const auto ends = lod::edgeKeyVertices(element);
      first.push_back(json::array({ends[0], ends[1]}));
    } else {
      first.push_back(element);
    }
  }
  return json{{"count", list.count}, {"first", first}};
}

json number(double v) {
  return std::isfinite(v) ? json(v) : json(nullptr);
}

json vec3(const std::array<double, 3>& v) {
  return json::array({number(v[0]), number(v[1]), number(v[2])});
}

}  // namespace

std::string meshReportToJson(const lod::MeshReport& r, int indent) {
  json problems = json::array();
  for (const std::string& p : r.problems()) problems.push_back(p);

  json planes = json::array();
  for (double z : r.layers.planes) planes.push_back(number(z));

  json doc;
  doc["valid"] = r.valid();
  doc["problems"] = problems;
  doc["vertices"] = r.vertices;
  doc["tets"] = r.tets;
  doc["validity"] = {
      {"size_mismatch", r.size_mismatch},
      {"too_large", r.too_large},
      {"non_finite_vertices", problemList(r.non_finite_vertices)},
      {"out_of_range_tets", problemList(r.out_of_range_tets)},
      {"repeated_index_tets", problemList(r.repeated_index_tets)},
      {"inverted_tets", problemList(r.inverted_tets)},
      {"degenerate_tets", problemList(r.degenerate_tets)},
      {"unreferenced_vertices", problemList(r.unreferenced_vertices)},
      {"overshared_faces", problemList(r.overshared_faces)},
  };
  doc["boundary"] = {
      {"faces", r.boundary_faces},
      {"edges", r.boundary_edges},
      {"vertices", r.boundary_vertices},
      {"closed", r.closed},
      {"edge_manifold", r.edge_manifold},
      {"vertex_manifold", r.vertex_manifold},
      {"oriented", r.oriented},
      {"non_manifold_edges", problemList(r.non_manifold_edges, true)},
      {"non_manifold_vertices", problemList(r.non_manifold_vertices)},
      {"misoriented_edges", problemList(r.misoriented_edges, true)},
  };
  doc["topology"] = {
      {"components", r.components},
      {"boundary_components", r.boundary_components},
      {"shell_genus", r.shell_genus},
      {"genus", r.genus},
  };
  doc["layers"] = {
      {"layered", r.layers.layered},
      {"why_not", r.layers.why_not},
      {"plane_count", r.layers.planes.size()},
      {"planes", planes},
      {"tets_per_layer", r.layers.tets_per_layer},
      {"t0", r.layers.t0},
      {"t1", r.layers.t1},
      {"t2", r.layers.t2},
      {"not_spanning_adjacent", problemList(r.layers.not_spanning_adjacent)},
  };
  doc["metrics"] = {
      {"bbox_min", vec3(r.bbox_min)},
      {"bbox_max", vec3(r.bbox_max)},
      {"tet_volume", number(r.tet_volume)},
      {"boundary_volume", number(r.boundary_volume)},
      {"dihedral_min_deg", number(r.dihedral_min)},
      {"dihedral_p5_deg", number(r.dihedral_p5)},
      {"dihedral_median_deg", number(r.dihedral_median)},
      {"dihedral_max_deg", number(r.dihedral_max)},
      {"radius_ratio_min", number(r.radius_ratio_min)},
      {"radius_ratio_median", number(r.radius_ratio_median)},
  };
  // Strings come from our own messages, but replace rather than throw on invalid UTF-8.
  return doc.dump(indent < 0 ? -1 : indent, ' ', false, json::error_handler_t::replace);
}

}  // namespace tetlod::io
