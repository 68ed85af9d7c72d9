// Kept-plane choice: which L_S + 1 of the input planes a level keeps. The paper keeps every M-th
// plane (layer_grouping.h). Where the cross-sections change fast (the end of a part, a lobe that
// starts) a uniform choice skips the planes the shape turns on, and the lateral surface ruled
// between the kept contours misses them by up to a slab's height. chooseKeptPlanes keeps the
// same number of planes but places them where the estimated boundary distance of the worst slab
// is smallest (beyond the paper; lod/LAYERED_SIMPLIFIER_PLAN.md, "Kept-plane choice").
//
// The estimate: every plane's two cross-sections R_p^- and R_p^+ (plane_sections.h) are
// rasterised on one grid over the model's (x, y) bounding box, with their signed distance
// fields. A slab between kept planes a < b replaces the skipped planes a < k < b by the surface
// interpolated between its bottom section R_a^+ and top section R_b^- (the zero set of
// F = (1 - t) sd(R_a^+) + t sd(R_b^-), t = (z_k - z_a) / (z_b - z_a)). Its error on plane k is the
// larger of
// - the distance from the input's boundary on plane k (the contours of R_k^- and R_k^+ and the
//   caps between them) to that surface, |F| / |grad F| to first order, and
// - the in-plane distance from the surface's trace on plane k to the input's boundary there;
// the slab's error is the largest over its skipped planes. A dynamic program then picks the
// planes minimising the largest slab error, then the sum of the slab errors.
#pragma once

#include <cstddef>
#include <vector>

#include "tetlod/lod/layered_model.h"
#include "tetlod/lod/status.h"
#include "tetlod/lod/tet_mesh.h"

namespace tetlod::lod {

/// What the dynamic program minimises over the slabs' estimated errors (ties by the other).
enum class PlaneObjective {
  kWorstSlab,  ///< the largest (the Hausdorff distance is a maximum)
  kSlabSum,    ///< the sum
};

struct PlaneChoiceOptions {
  PlaneObjective objective = PlaneObjective::kWorstSlab;
  /// Cells of the raster along the longer side of the (x, y) bounding box.
  size_t raster_cells = 160;
  /// Most input layers one slab may cover; 0: any number.
  size_t max_span = 0;
  /// Threads for the slab error table; 0: one per hardware thread. The result does not
  /// depend on it.
  unsigned threads = 0;
};

/// The choice and its estimates.
struct PlaneChoice {
  /// Kept input planes, increasing: 0, ..., L_T; (slabs + 1) entries.
  std::vector<size_t> kept_planes;
  double estimate_mm = 0;          ///< estimated error of the worst slab of this choice (mm)
  double uniform_estimate_mm = 0;  ///< the same for the uniform choice it was compared with
  double cell_mm = 0;              ///< the raster's cell size
};

/// The estimated boundary error (mm) of a slab between input planes a < b of `mesh` (see the file
/// comment), for every pair: errors[a][b - a - 1] for b - a <= span. Exposed for tests.
struct SlabErrorTable {
  size_t planes = 0;  ///< L_T + 1
  size_t span = 0;    ///< most layers per slab tabulated
  std::vector<double> errors;  ///< row a: span entries, b = a + 1 .. a + span (0 past L_T)
  double cell_mm = 0;
  double error(size_t a, size_t b) const { return errors[a * span + (b - a - 1)]; }
};

/// Tabulates the slab errors of `mesh` (analysed as `model`) for slabs of up to `span` layers.
/// kInvalidArgument when the model does not match the mesh or span is 0; the status of
/// planeSections when the sections cannot be built.
StatusOr<SlabErrorTable> slabErrorTable(const TetMesh& mesh, const LayeredModel& model,
                                        size_t span, const PlaneChoiceOptions& options = {});

/// The table chooseKeptPlanes(mesh, ...) chooses from: slabs of up to options.max_span layers
/// (0: any), and at least the spans of `uniform`'s slabs.
StatusOr<SlabErrorTable> choiceTable(const TetMesh& mesh, const LayeredModel& model,
                                     const std::vector<size_t>& uniform,
                                     const PlaneChoiceOptions& options = {});

/// The kept planes for `slabs` slabs (1 <= slabs <= L_T) that minimise the largest estimated slab
/// error, then their sum (or the other way round: options.objective); `uniform` (the paper's planes, the same count) is returned when it is
/// as good. Deterministic. kInvalidArgument for a slab count out of range, a `uniform` that is
/// not slabs + 1 increasing planes from 0 to L_T, or no choice within options.max_span.
StatusOr<PlaneChoice> chooseKeptPlanes(const TetMesh& mesh, const LayeredModel& model,
                                       size_t slabs, const std::vector<size_t>& uniform,
                                       const PlaneChoiceOptions& options = {});

/// chooseKeptPlanes on a tabulated error table.
StatusOr<PlaneChoice> chooseKeptPlanes(const SlabErrorTable& table, size_t slabs,
                                       const std::vector<size_t>& uniform,
                                       PlaneObjective objective = PlaneObjective::kWorstSlab);

}  // namespace tetlod::lod
