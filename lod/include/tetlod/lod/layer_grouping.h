// Layer grouping: from a reduction rate, how many input layers each simplified slab covers, which
// input planes are kept, and the tet budgets of the paper's equations 1-2 (Hong, Yan, Shi 2000,
// section 3; see design/PAPER_NOTES.md, "Rates, layers and budgets").
#pragma once

#include <cstddef>
#include <vector>

#include "tetlod/lod/status.h"

namespace tetlod::lod {

/// One simplified slab: the contiguous input layers [first_layer, first_layer + layer_count),
/// i.e. the input planes first_layer .. first_layer + layer_count (the paper's Layer0 .. LayerM).
struct LayerSlab {
  size_t first_layer = 0;  ///< index of its lowest input layer (= its bottom input plane)
  size_t layer_count = 0;  ///< input layers it covers: M, or fewer for the top slab
  size_t input_tets = 0;   ///< sum of T_i over the covered layers
};

/// How a layered model of L_T input layers is grouped into L_S slabs for a reduction rate r.
///
/// Grouping rule (deterministic): slabs are cut bottom-up, every M-th input plane is kept, and
/// the top plane L_T is always kept; so every slab covers exactly M input layers except the top
/// one, which covers the remaining L_T - (L_S - 1) * M layers (1 .. M). Keeping the planes at
/// multiples of M (rather than spreading the remainder over all slabs) makes the kept planes of
/// two rates with M2 = k * M1 nested.
struct LayerGrouping {
  double rate = 0;          ///< r: the reduction; the simplified model keeps (1 - r) * N0 tets
  size_t input_layers = 0;  ///< L_T: layers of the input (planes 0 .. L_T)
  size_t input_tets = 0;    ///< N0 = sum of T_i
  /// M = max(1, round((1 - r)^(-1/2))), halves rounded up: input layers per slab (eq. 1-2 with
  /// M = L_T / L_S). May exceed L_T; then one slab holds every layer.
  size_t layers_per_slab = 1;
  size_t slabs = 0;          ///< L_S = ceil(L_T / M): layers of the simplified model
  double target_tets = 0;    ///< (1 - r) * N0: tets the simplified model should keep (eq. 1)
  double tets_per_slab = 0;  ///< T_S = (1 - r) * N0 / L_S: average budget per slab (eq. 1-2)
  /// Input plane indices kept as planes of the simplified model, increasing: 0, M, 2M, ...,
  /// and L_T; L_S + 1 entries. Slab s lies between kept_planes[s] and kept_planes[s + 1].
  std::vector<size_t> kept_planes;
  /// The L_S slabs bottom-up; they cover every input layer exactly once.
  std::vector<LayerSlab> slab_list;
};

/// The paper's M for a reduction rate: max(1, round((1 - r)^(-1/2))).
/// Precondition: 0 <= rate < 1 (groupLayers checks untrusted rates).
size_t layersPerSlab(double rate);

/// Groups the input layers, whose tet counts are `tets_per_layer` (T_i, layer i between input
/// planes i and i + 1; L_T = its size), for the reduction `rate`.
/// kInvalidArgument, naming the value, when rate is NaN or outside [0, 1), or L_T is 0.
StatusOr<LayerGrouping> groupLayers(double rate, const std::vector<size_t>& tets_per_layer);

/// `grouping` with other kept planes (the same rate, budget and counts otherwise): slab s lies
/// between kept_planes[s] and kept_planes[s + 1]. kInvalidArgument unless kept_planes holds
/// grouping.slabs + 1 strictly increasing planes from 0 to L_T.
StatusOr<LayerGrouping> regroupLayers(const LayerGrouping& grouping,
                                      const std::vector<size_t>& kept_planes,
                                      const std::vector<size_t>& tets_per_layer);

/// `grouping` on `slabs` slabs instead of L_S (the same rate, M and budget): the kept planes
/// spread evenly, plane i = round(i * L_T / slabs), so slab sizes differ by at most one layer.
/// Beyond the paper: more planes than L_S + 1 (LayeredSimplifyOptions::extra_slabs).
/// kInvalidArgument unless 1 <= slabs <= L_T and tets_per_layer has L_T entries.
StatusOr<LayerGrouping> spreadLayers(const LayerGrouping& grouping, size_t slabs,
                                     const std::vector<size_t>& tets_per_layer);

}  // namespace tetlod::lod
