// Layer grouping (groupLayers): equations 1-2 of Hong, Yan, Shi 2000, section 3.
//
// Eq. 1: L_S * T_S = (1 - r) * N0 (the paper writes r, but its Table 1 keeps (1 - r) * N0 tets).
// Eq. 2: L_T / L_S = (N0 / L_T) / T_S.
// Together, with M = L_T / L_S: M^2 = N0 / (L_S * T_S) = 1 / (1 - r), so M = (1 - r)^(-1/2).
// M is rounded to the nearest integer (at least 1) and L_S = ceil(L_T / M); for L_T = 23 this
// gives Table 1's layer counts 23, 12, 8, 6, 3 at r = 50, 75, 90, 95, 99 %.
#include "tetlod/lod/layer_grouping.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace tetlod::lod {

namespace {

/// The shortest of %.15g / %.17g that reads back as `rate` (so 0.9 shows as 0.9).
std::string formatRate(double rate) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.15g", rate);
  if (std::isfinite(rate) && std::strtod(buf, nullptr) != rate)
    std::snprintf(buf, sizeof buf, "%.17g", rate);
  return buf;
}

}  // namespace

size_t layersPerSlab(double rate) {
  assert(rate >= 0 && rate < 1);
  // 1 - rate >= 2^-53 for any double rate < 1, so m <= 2^26.5: no overflow below.
  const double m = std::round(1.0 / std::sqrt(1.0 - rate));
  return m < 1 ? size_t(1) : size_t(m);
}

StatusOr<LayerGrouping> groupLayers(double rate, const std::vector<size_t>& tets_per_layer) {
  if (!(rate >= 0 && rate < 1))
    return Status(
        StatusCode::kInvalidArgument,
        "reduction rate " + formatRate(rate) + " is not in [0, 1) (0.9 keeps 10 % of the tets)");
  if (tets_per_layer.empty())
    return Status(StatusCode::kInvalidArgument,
                  "layer count L_T = 0: a layered model needs at least one layer");

  LayerGrouping g;
  g.rate = rate;
  g.input_layers = tets_per_layer.size();
  g.input_tets = 0;
  for (size_t t : tets_per_layer) g.input_tets += t;
  g.layers_per_slab = layersPerSlab(rate);
  const size_t m = g.layers_per_slab;
  const size_t lt = g.input_layers;
  g.slabs = lt / m + (lt % m != 0 ? 1 : 0);
  g.target_tets = (1.0 - rate) * double(g.input_tets);
  g.tets_per_slab = g.target_tets / double(g.slabs);

  g.kept_planes.reserve(g.slabs + 1);
  g.slab_list.reserve(g.slabs);
  for (size_t s = 0; s < g.slabs; ++s) {
    LayerSlab slab;
    slab.first_layer = s * m;
    slab.layer_count = std::min(m, lt - slab.first_layer);
    for (size_t i = 0; i < slab.layer_count; ++i)
      slab.input_tets += tets_per_layer[slab.first_layer + i];
    g.kept_planes.push_back(slab.first_layer);
    g.slab_list.push_back(slab);
  }
  g.kept_planes.push_back(lt);
  return g;
}

StatusOr<LayerGrouping> regroupLayers(const LayerGrouping& grouping,
                                      const std::vector<size_t>& kept_planes,
                                      const std::vector<size_t>& tets_per_layer) {
  bool ok = kept_planes.size() == grouping.slabs + 1 && kept_planes.front() == 0 &&
            kept_planes.back() == grouping.input_layers &&
            tets_per_layer.size() == grouping.input_layers;
  for (size_t i = 1; ok && i < kept_planes.size(); ++i) ok = kept_planes[i] > kept_planes[i - 1];
  if (!ok)
    return Status(StatusCode::kInvalidArgument,
                  "kept planes: not " + std::to_string(grouping.slabs + 1) +
                      " increasing planes from 0 to " + std::to_string(grouping.input_layers));
  LayerGrouping g = grouping;
  g.kept_planes = kept_planes;
  g.slab_list.clear();
  for (size_t s = 0; s + 1 < kept_planes.size(); ++s) {
    LayerSlab slab;
    slab.first_layer = kept_planes[s];
    slab.layer_count = kept_planes[s + 1] - kept_planes[s];
    for (size_t l = kept_planes[s]; l < kept_planes[s + 1]; ++l)
      slab.input_tets += tets_per_layer[l];
    g.slab_list.push_back(slab);
  }
  return g;
}

StatusOr<LayerGrouping> spreadLayers(const LayerGrouping& grouping, size_t slabs,
                                     const std::vector<size_t>& tets_per_layer) {
  const size_t lt = grouping.input_layers;
  if (slabs < 1 || slabs > lt || tets_per_layer.size() != lt)
    return Status(StatusCode::kInvalidArgument,
                  "spread layers: " + std::to_string(slabs) + " slabs of " + std::to_string(lt) +
                      " layers (" + std::to_string(tets_per_layer.size()) + " layer counts)");
  LayerGrouping g = grouping;
  g.slabs = slabs;
  g.tets_per_slab = g.target_tets / double(slabs);
  std::vector<size_t> planes(slabs + 1);
  // Round half up of i * L_T / slabs in integers; increasing because slabs <= L_T.
  for (size_t i = 0; i <= slabs; ++i) planes[i] = (2 * i * lt + slabs) / (2 * slabs);
  return regroupLayers(g, planes, tets_per_layer);
}

}  // namespace tetlod::lod
