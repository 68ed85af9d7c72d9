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
      {"self_intersections_checked", r.self_intersections_checked},
      {"intersecting_faces", problemList(r.intersecting_faces, true)},  // boundary face pairs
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
      {"tets_below_1_deg", r.tets_below[0]},
      {"tets_below_5_deg", r.tets_below[1]},
      {"tets_below_10_deg", r.tets_below[2]},
      {"radius_ratio_min", number(r.radius_ratio_min)},
      {"radius_ratio_median", number(r.radius_ratio_median)},
  };
  // Strings come from our own messages, but replace rather than throw on invalid UTF-8.
  return doc.dump(indent < 0 ? -1 : indent, ' ', false, json::error_handler_t::replace);
}

std::string levelReportToJson(const lod::LevelReport& r, int indent) {
  json fallbacks = json::array();
  for (const auto& f : r.fallbacks) fallbacks.push_back({{"what", f.what}, {"count", f.count}});
  json fill_fallbacks = json::array();
  for (const auto& [reason, count] : r.fill.fallbacks)
    fill_fallbacks.push_back({{"reason", reason}, {"count", count}});
  json doc;
  doc["rate"] = number(r.rate);
  doc["input"] = {{"vertices", r.input_vertices},
                  {"tets", r.input_tets},
                  {"layers", r.input_layers},
                  {"volume_mm3", number(r.input_volume)}};
  doc["level"] = {{"layers", r.layers},
                  {"paper_layers", r.paper_layers},
                  {"layers_per_slab", r.layers_per_slab},
                  {"kept_planes", r.kept_planes},
                  {"adaptive_planes", r.adaptive_planes},
                  {"plane_objective",
                   r.plane_objective == lod::PlaneObjective::kSlabSum ? "slab_sum" : "worst_slab"},
                  {"plane_estimate_mm", number(r.plane_estimate_mm)},
                  {"uniform_plane_estimate_mm", number(r.uniform_plane_estimate_mm)},
                  {"plane_rebuilds", r.plane_rebuilds},
                  {"levels_built", r.levels_built},
                  {"extra_slabs", r.extra_slabs},
                  {"extra_slabs_tried", r.extra_slabs_tried},
                  {"search_reduced", r.search_reduced},
                  {"planes_refined", r.planes_refined},
                  {"vertices", r.vertices},
                  {"tets", r.tets},
                  {"target_tets", number(r.target_tets)},
                  {"achieved_rate", number(r.achieved_rate)},
                  {"valid", r.valid}};
  doc["fidelity"] = {{"volume_mm3", number(r.volume)},
                     {"volume_error", number(r.volume_error)},
                     {"hausdorff_mm", number(r.hausdorff_mm)},
                     {"hausdorff_percent_of_diagonal", number(r.hausdorff_percent)},
                     {"input_to_level_mm", number(r.distance.a_to_b)},
                     {"level_to_input_mm", number(r.distance.b_to_a)},
                     {"mean_input_to_level_mm", number(r.distance.mean_a_to_b)},
                     {"mean_level_to_input_mm", number(r.distance.mean_b_to_a)},
                     {"input_farthest_at", {number(r.distance.a_to_b_at[0]),
                                            number(r.distance.a_to_b_at[1]),
                                            number(r.distance.a_to_b_at[2])}},
                     {"level_farthest_at", {number(r.distance.b_to_a_at[0]),
                                            number(r.distance.b_to_a_at[1]),
                                            number(r.distance.b_to_a_at[2])}},
                     {"sample_spacing_mm", number(r.distance.spacing)}};
  doc["quality"] = {{"dihedral_min_deg", number(r.dihedral_min)},
                    {"dihedral_median_deg", number(r.dihedral_median)},
                    {"tets_below_1_deg", r.tets_below[0]},
                    {"tets_below_5_deg", r.tets_below[1]},
                    {"tets_below_10_deg", r.tets_below[2]}};
  doc["boundary_fitting"] = {{"fitted", r.boundary_fitted},
                             {"movable_vertices", r.fitting.movable_vertices},
                             {"vertices_moved", r.fitting.vertices_moved},
                             {"moves", r.fitting.moves},
                             {"sweeps", r.fitting.sweeps},
                             {"rejected_inverted", r.fitting.rejected_inverted},
                             {"rejected_quality", r.fitting.rejected_quality},
                             {"rejected_intersection", r.fitting.rejected_intersection},
                             {"hausdorff_before_mm", number(r.hausdorff_before_fit_mm)},
                             {"seconds", number(r.fit_seconds)}};
  doc["sliver_smoothing"] = {{"smoothed", r.slivers_smoothed},
                             {"target_deg", number(r.slivers.target_deg)},
                             {"slivers_before", r.slivers.slivers_before},
                             {"slivers_after", r.slivers.slivers_after},
                             {"passes", r.slivers.passes},
                             {"tries", r.slivers.tries},
                             {"moves", r.slivers.moves},
                             {"vertices_moved", r.slivers.vertices_moved},
                             {"min_before_deg", number(r.slivers.min_before_deg)},
                             {"min_after_deg", number(r.slivers.min_after_deg)}};
  doc["method"] = {{"core_spacing_mm", number(r.scale)},
                   {"thinning_tolerance_mm", number(r.tolerance)},
                   {"search_steps", r.search_steps},
                   {"slab_splits", r.slab_splits},
                   {"layered_slabs", r.layered_slabs},
                   {"unlayered_slabs", r.unlayered_slabs},
                   {"largest_slab_tets", r.largest_slab_tets},
                   {"largest_slab_bytes", r.largest_slab_bytes},
                   {"section_slabs", r.surface.sections.slabs},
                   {"plane_shifts", r.plane_shifts}};
  doc["surface_simplification"] = {
      {"intermediate_vertices", r.surface.intermediate_vertices},
      {"intermediate_removed", r.surface.intermediate_removed},
      {"sharp_edges", r.surface.sharp_edges},
      {"dropped_parts", r.surface.dropped_parts},
      {"dropped_tets", r.surface.dropped_tets},
      {"contour_removed", r.surface.contour_removed},
      {"contour_kept", r.surface.contour_kept},
      {"interior_removed", r.surface.interior_removed},
      {"rejected_link", r.surface.rejected_link},
      {"rejected_orientation", r.surface.rejected_orientation},
      {"rejected_plane_face", r.surface.rejected_plane_face},
      {"rejected_intersection", r.surface.rejected_intersection},
      {"unblock_edges", r.surface.unblock_edges},
      {"unblocked", r.surface.unblocked},
      {"carved_stars", r.surface.carved_stars},
      {"carved_tets", r.surface.carved_tets},
      {"carved_area_mm2", number(r.surface.carved_bottom_area + r.surface.carved_top_area)},
      {"filled_tets", r.surface.filled_tets},
      {"retries", r.surface.retries}};
  {
    const lod::SectionSlabStats& sec = r.surface.sections;
    doc["section_slabs"] = {{"layering", r.layering == lod::SlabLayering::kCollapses ? "collapses"
                                         : r.layering == lod::SlabLayering::kSections
                                             ? "sections"
                                             : "collapses-only"},
                            {"slabs", sec.slabs},
                            {"triangles", sec.triangles},
                            {"flips", sec.flips},
                            {"lost_triangles", sec.lost_triangles},
                            {"lost_area_mm2", number(sec.lost_area)},
                            {"gained_triangles", sec.gained_triangles},
                            {"gained_area_mm2", number(sec.gained_area)},
                            {"dropped_parts", sec.dropped_parts},
                            {"ears", sec.ears},
                            {"seconds", number(sec.seconds)}};
  }
  doc["contour_thinning"] = {{"vertices_before", r.thinning.vertices_before},
                             {"vertices_after", r.thinning.vertices_after},
                             {"kept_junction", r.thinning.kept_junction},
                             {"kept_pinch", r.thinning.kept_pinch},
                             {"kept_sharp", r.thinning.kept_sharp},
                             {"kept_degenerate", r.thinning.kept_degenerate},
                             {"kept_error", r.thinning.kept_error},
                             {"kept_intersect", r.thinning.kept_intersect},
                             {"max_error_mm", number(r.thinning.max_error_mm)}};
  doc["hole_filling"] = {{"components", r.fill.components},
                         {"components_filled", r.fill.components_filled},
                         {"core_cells", r.fill.core_cells},
                         {"degenerate_cores", r.fill.degenerate_cores},
                         {"rings", r.fill.rings},
                         {"units", r.fill.units},
                         {"pentahedra", r.fill.pentahedra},
                         {"exception_t1", r.fill.exception_t1},
                         {"exception_t0", r.fill.exception_t0},
                         {"core_tets", r.fill.core_tets},
                         {"ring_tets", r.fill.ring_tets},
                         {"arris_paths", r.fill.arris_paths},
                         {"wall_notches", r.fill.wall_notches},
                         {"relaxed_rings", r.fill.relaxed_rings},
                         {"moved_start_rings", r.fill.moved_start_rings},
                         {"bridged_cores", r.fill.bridged_cores},
                         {"bridged_pieces", r.fill.bridged_pieces},
                         {"flips", r.fill.flips},
                         {"split_advances", r.fill.split_advances},
                         {"pockets", r.fill.pockets},
                         {"pocket_tets", r.fill.pocket_tets},
                         {"fallbacks", fill_fallbacks}};
  doc["conformity"] = {{"planes", r.conformity.planes},
                       {"inserted_vertices", r.conformity.inserted_vertices},
                       {"flips", r.conformity.flips},
                       {"flips_refused", r.conformity.flips_refused},
                       {"constraints_recovered", r.conformity.constraints_recovered},
                       {"constraints_left", r.conformity.constraints_left},
                       {"planes_overlay_only", r.conformity.planes_overlay_only},
                       {"planes_changed", r.conformity.planes_changed},
                       {"crossings", r.conformity.crossings},
                       {"points_on_edges", r.conformity.points_on_edges},
                       {"steiner_vertices", r.conformity.steiner_vertices},
                       {"tets_before", r.conformity.tets_before},
                       {"tets_after", r.conformity.tets_after}};
  doc["coarsening"] = {{"removed_shared", r.coarsening.removed_shared},
                       {"removed_single", r.coarsening.removed_single},
                       {"removed_contour", r.coarsening.removed_contour},
                       {"refused", r.coarsening.refused},
                       {"tets_before", r.coarsening.tets_before},
                       {"tets_after", r.coarsening.tets_after},
                       {"goal", r.coarsening_goal},
                       {"rounds", r.coarsening_rounds}};
  doc["sliver_collapses"] = {{"removed_shared", r.sliver_collapses.removed_shared},
                             {"removed_single", r.sliver_collapses.removed_single},
                             {"tets_before", r.sliver_collapses.tets_before},
                             {"tets_after", r.sliver_collapses.tets_after},
                             {"rounds", r.sliver_rounds}};
  doc["plane_refinement"] = {{"edges_split", r.refinement.edges_split},
                             {"refused_quality", r.refinement.refused_quality},
                             {"refused_midpoint", r.refinement.refused_midpoint},
                             {"rounds", r.refinement.rounds},
                             {"tets_before", r.refinement.tets_before},
                             {"tets_after", r.refinement.tets_after}};
  const lod::BuildTimes& b = r.build_times;
  doc["time"] = {{"seconds", number(r.seconds)},
                 {"build_seconds", number(r.build_seconds)},
                 {"layering_seconds", number(r.layering_seconds)},
                 {"unlayered_seconds", number(r.unlayered_seconds)},
                 {"build_steps",
                  {{"thinning", number(b.thinning)},
                   {"slabs", number(b.slabs)},
                   {"slab_contours_summed", number(b.slab_contours)},
                   {"slab_fill_summed", number(b.slab_fill)},
                   {"slab_fallback_summed", number(b.slab_fallback)},
                   {"conformity", number(b.conformity)},
                   {"repair", number(b.repair)},
                   {"coarsening", number(b.coarsening)},
                   {"quality", number(b.quality)}}},
                 {"fit_seconds", number(r.fit_seconds)},
                 {"smooth_seconds", number(r.smooth_seconds)}};
  doc["fallbacks"] = fallbacks;
  return doc.dump(indent < 0 ? -1 : indent, ' ', false, json::error_handler_t::replace);
}

}  // namespace tetlod::io
