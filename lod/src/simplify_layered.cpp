// The layered simplifier's driver (simplifyLayered): Hong, Yan, Shi 2000, section 3, with the
// budget search, slab splitting, conformity and checks described in simplify_layered.h.
#include "tetlod/lod/simplify_layered.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <tuple>
#include <unordered_map>
#include <utility>

#include "packed_slab.h"
#include "parallel.h"
#include "pinch_repair.h"
#include "plane_flips.h"
#include "release_memory.h"
#include "slab_quality.h"
#include "tetlod/lod/hex_core.h"
#include "tetlod/lod/layer_grouping.h"
#include "tetlod/lod/layered_model.h"
#include "tetlod/lod/plane_choice.h"
#include "tetlod/lod/plane_sections.h"
#include "tetlod/lod/slab_mesh.h"
#include "tetlod/lod/surface_distance.h"

namespace tetlod::lod {

namespace {

double nowSeconds() {
  using Clock = std::chrono::steady_clock;
  return std::chrono::duration<double>(Clock::now().time_since_epoch()).count();
}

// Splits a span of wall time into steps: lap(into) adds the time since the last lap (or since
// the start) to `into`.
class Laps {
 public:
  void lap(double& into) {
    const double now = nowSeconds();
    into += now - last_;
    last_ = now;
  }

 private:
  double last_ = nowSeconds();
};

std::string fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

void addStats(SurfaceSimplificationStats& sum, const SurfaceSimplificationStats& s) {
  sum.intermediate_vertices += s.intermediate_vertices;
  sum.intermediate_removed += s.intermediate_removed;
  sum.sharp_edges += s.sharp_edges;
  sum.dropped_parts += s.dropped_parts;
  sum.dropped_tets += s.dropped_tets;
  sum.contour_removed += s.contour_removed;
  sum.contour_kept += s.contour_kept;
  sum.interior_removed += s.interior_removed;
  sum.rejected_link += s.rejected_link;
  sum.rejected_orientation += s.rejected_orientation;
  sum.rejected_plane_face += s.rejected_plane_face;
  sum.rejected_intersection += s.rejected_intersection;
  sum.rejected_dead_end += s.rejected_dead_end;
  sum.rejected_quality += s.rejected_quality;
  sum.carved_stars += s.carved_stars;
  sum.unblock_edges += s.unblock_edges;
  sum.unblocked += s.unblocked;
  sum.carved_tets += s.carved_tets;
  sum.carved_removed += s.carved_removed;
  sum.carved_bottom_area += s.carved_bottom_area;
  sum.carved_top_area += s.carved_top_area;
  sum.filled_tets += s.filled_tets;
  sum.rejected_carve += s.rejected_carve;
  sum.retries += s.retries;
  addSectionSlabStats(sum.sections, s.sections);
  sum.seconds += s.seconds;
}

void addStats(ContourThinningStats& sum, const ContourThinningStats& s) {
  sum.vertices_before += s.vertices_before;
  sum.vertices_after += s.vertices_after;
  sum.removed += s.removed;
  sum.kept_junction += s.kept_junction;
  sum.kept_pinch += s.kept_pinch;
  sum.kept_sharp += s.kept_sharp;
  sum.kept_degenerate += s.kept_degenerate;
  sum.kept_error += s.kept_error;
  sum.kept_intersect += s.kept_intersect;
  sum.max_error_mm = std::max(sum.max_error_mm, s.max_error_mm);
}

void addStats(HoleFillingStats& sum, const HoleFillingStats& s) {
  sum.components += s.components;
  sum.components_filled += s.components_filled;
  sum.core_cells += s.core_cells;
  sum.degenerate_cores += s.degenerate_cores;
  sum.rings += s.rings;
  sum.units += s.units;
  sum.pentahedra += s.pentahedra;
  sum.exception_t1 += s.exception_t1;
  sum.exception_t0 += s.exception_t0;
  sum.core_tets += s.core_tets;
  sum.ring_tets += s.ring_tets;
  sum.arris_paths += s.arris_paths;
  sum.wall_notches += s.wall_notches;
  sum.core_cells_cleared += s.core_cells_cleared;
  sum.core_cells_pinched += s.core_cells_pinched;
  sum.core_pieces_dropped += s.core_pieces_dropped;
  sum.bridged_cores += s.bridged_cores;
  sum.bridged_pieces += s.bridged_pieces;
  sum.relaxed_rings += s.relaxed_rings;
  sum.moved_start_rings += s.moved_start_rings;
  sum.flips += s.flips;
  sum.split_advances += s.split_advances;
  sum.pockets += s.pockets;
  sum.pocket_tets += s.pocket_tets;
  for (const auto& [reason, count] : s.fallbacks) {
    auto it = std::find_if(sum.fallbacks.begin(), sum.fallbacks.end(),
                           [&](const auto& f) { return f.first == reason; });
    if (it == sum.fallbacks.end())
      sum.fallbacks.emplace_back(reason, count);
    else
      it->second += count;
  }
}

// The checker's options for a whole level: every check, on options.threads.
CheckOptions levelCheck(const LayeredSimplifyOptions& options) {
  CheckOptions check;
  check.threads = options.threads;
  return check;
}

// With options.check_steps: kInternal naming the step when `slab` is not a valid two-plane mesh.
// `index`: the slab's position in its level (SlabMesh::slab_index unless given).
Status checkSlab(const SlabMesh& slab, const LayeredSimplifyOptions& options, const char* step,
                 size_t index = SIZE_MAX) {
  if (!options.check_steps) return Status();
  CheckOptions check;
  check.quality = false;
  const MeshReport report = checkTetMesh(toTetMesh(slab), check);
  std::string why;
  if (!report.valid()) why = report.problems().empty() ? "invalid" : report.problems().front();
  else if (!report.layers.layered || report.layers.planes.size() != 2) why = "not on two planes";
  if (why.empty()) return Status();
  return Status(StatusCode::kInternal, std::string("after ") + step + ", slab " +
                                           std::to_string(index == SIZE_MAX ? slab.slab_index
                                                                            : index) +
                                           " (planes " +
                                           std::to_string(slab.bottom_plane) + " .. " +
                                           std::to_string(slab.top_plane) + "): " + why);
}

// With options.check_steps: checkSlab on a packed slab.
Status checkPacked(const detail::PackedSlab& packed, const LayeredSimplifyOptions& options,
                   const char* step, size_t index) {
  if (!options.check_steps) return Status();
  auto slab = packed.unpack();
  if (!slab) return slab.status();
  return checkSlab(*slab, options, step, index);
}

/// The input-independent part of the pipeline: slabs whose intermediate vertices are removed.
struct LayeredSlabs {
  /// Bottom-up, non-empty; shared with the layering cache and the other variants' slab lists,
  /// and packed (packed_slab.h): a build unpacks each slab it works on.
  std::vector<std::shared_ptr<const detail::PackedSlab>> slabs;
  std::vector<size_t> slab_tets;     ///< input tets of each slab
  std::vector<size_t> kept_planes;   ///< bottom planes of the slabs, then the last top plane
  SurfaceSimplificationStats stats;  ///< of removeIntermediateVertices
  size_t splits = 0;
  size_t shifts = 0;  ///< slabs layered after their top plane was moved
};

// The input layers [first, end) as one slab, with their tets.
LayerSlab layersBetween(const LayeredModel& model, size_t first, size_t end) {
  LayerSlab slab;
  slab.first_layer = first;
  slab.layer_count = end - first;
  for (size_t l = first; l < end; ++l) slab.input_tets += model.tets_per_layer[l];
  return slab;
}

// One slab's layering: its input layers extracted and their intermediate vertices removed.
struct LayeredOne {
  Status status;  ///< removeIntermediateVertices's
  SurfaceSimplificationStats stats;
  std::shared_ptr<const detail::PackedSlab> slab;  ///< the layered slab when status is ok, else null
};

// The snap of a mesh's coordinates to an exact lattice (see latticeSnap): per axis, the bits of
// each coordinate value mapped to its value on the lattice (empty: the axis is left as it is).
// One-to-one, so it is undone exactly from the map alone.
struct LatticeSnap {
  double unit = 0;  ///< the coarser unit of the x and y axes snapped (0 when neither was)
  std::array<std::unordered_map<uint32_t, float>, 3> to;
  /// The entries that were -0 before the snap (the keys do not tell -0 from +0).
  std::vector<size_t> negative_zeros;
};
LatticeSnap latticeSnap(const TetMesh& mesh);
/// Snaps `positions` (recording the -0 entries in `snap`), or with `undo` puts back what that
/// snap changed, bit for bit.
void applyLatticeSnap(LatticeSnap& snap, std::vector<float>& positions, bool undo);

// What every build of one simplifyLayered call reads of its input, made once: the input's check,
// the mesh the pipeline works on (the input on exact lattice coordinates when it has them), its
// label, layer model and the original's boundary surface (the levels are measured against the
// original).
struct PreparedInput {
  MeshReport report;           ///< checkTetMesh of the original (no quality)
  double lattice_unit = 0;     ///< 0: the pipeline works on the original as given
  /// The input on lattice coordinates: a copy of its positions and tets (no labels), unless the
  /// caller handed the input over (then snapped in place).
  TetMesh snapped;
  /// The snap of an input snapped in place (LayeringCache undoes it).
  LatticeSnap in_place_snap;
  TetMesh* in_place = nullptr;
  int32_t label = 0;
  LayeredModel model;
  TriangleMesh original_surface;  ///< boundarySurface(original)

  /// The mesh the pipeline works on, given the original passed to prepareInput.
  const TetMesh& work(const TetMesh& original) const {
    return lattice_unit > 0 && in_place == nullptr ? snapped : original;
  }
};

// `in_place`: the caller's mesh (the same as `original`) may be snapped in place.
StatusOr<PreparedInput> prepareInput(const TetMesh& original, TetMesh* in_place, unsigned threads) {
  PreparedInput prep;
  CheckOptions quick;
  quick.quality = false;
  quick.threads = threads;
  prep.report = checkTetMesh(original, quick);
  if (!prep.report.valid()) {
    const auto problems = prep.report.problems();
    return Status(StatusCode::kInvalidMesh,
                  "the input mesh is not valid: " + (problems.empty() ? std::string("?")
                                                                      : problems.front()));
  }
  if (!original.tet_labels.empty()) {
    prep.label = original.tet_labels.front();
    for (size_t t = 0; t < original.tet_labels.size(); ++t)
      if (original.tet_labels[t] != prep.label)
        return Status(StatusCode::kInvalidArgument,
                      "the layered method simplifies one label at a time; tet 0 has label " +
                          std::to_string(prep.label) + " and tet " + std::to_string(t) +
                          " label " + std::to_string(original.tet_labels[t]) +
                          " (select one label when meshing)");
  }
  prep.original_surface = boundarySurface(original);
  // The pipeline works on exact lattice coordinates when the input has them (voxel meshes);
  // the level is compared with the original.
  LatticeSnap snap = latticeSnap(original);
  prep.lattice_unit = snap.unit;
  if (prep.lattice_unit > 0) {
    if (in_place != nullptr) {
      // Snapped in place, not copied: the map undoes it (12 bytes a vertex less).
      applyLatticeSnap(snap, in_place->positions, false);
      prep.in_place_snap = std::move(snap);
      prep.in_place = in_place;
      if (!checkTetMesh(*in_place, quick).valid()) {
        applyLatticeSnap(prep.in_place_snap, in_place->positions, true);
        prep.in_place = nullptr;
        prep.lattice_unit = 0;
      }
    } else {
      prep.snapped.positions = original.positions;
      applyLatticeSnap(snap, prep.snapped.positions, false);
      prep.snapped.tets = original.tets;
      if (!checkTetMesh(prep.snapped, quick).valid()) {
        prep.snapped = TetMesh();
        prep.lattice_unit = 0;
      }
    }
  }
  // The planes and layers only: the pipeline classifies the border of each slab it fills, not
  // the input's (its boundary is prep.original_surface).
  LayeredModelOptions planes_only;
  planes_only.border = false;
  auto model = analyzeLayeredModel(prep.work(original), planes_only);
  if (!model) {
    if (prep.in_place != nullptr)
      applyLatticeSnap(prep.in_place_snap, prep.in_place->positions, true);
    return model.status();
  }
  prep.model = std::move(*model);
  return prep;
}

// "layers a .. b" for the trace.
std::string layersName(const LayerSlab& slab) {
  return "layers " + std::to_string(slab.first_layer) + " .. " +
         std::to_string(slab.first_layer + slab.layer_count);
}

// The slabs a build filled (contours thinned, core and rings filled, the interior coarsened
// where a ring fell back), kept for the later builds of the same call. A filled slab depends on
// its layered slab, the keep lists of its two planes (the thinning at the attempt's tolerance;
// a plane's section does not depend on the other planes kept), the core grid (the scale), its
// share of the target and the call's options, and on nothing else: a build that meets the same
// layered slab at the same scale, tolerance and share takes the filled slab back, byte for byte.
// (The search comes back to scales on the lattice, the carved triangles' search starts at the
// chosen scale and tolerance, and plane choices share slabs.) Held packed, at most kMaxBytes;
// the oldest go first.
class SlabFills {
 public:
  struct Key {
    const detail::PackedSlab* slab;
    double scale, tolerance, share;
    bool operator<(const Key& o) const {
      return std::tie(slab, scale, tolerance, share) <
             std::tie(o.slab, o.scale, o.tolerance, o.share);
    }
  };
  struct Filled {
    std::shared_ptr<const detail::PackedSlab> layered;  // the key's slab, kept alive with it
    detail::PackedSlab filled;
    SurfaceSimplificationStats surface;
    HoleFillingStats fill;
  };
  static constexpr size_t kMaxBytes = size_t(64) << 20;

  const Filled* find(const Key& key) const {
    auto it = fills_.find(key);
    return it == fills_.end() ? nullptr : &it->second;
  }
  void keep(const Key& key, Filled filled) {
    const size_t bytes = filled.filled.packedBytes();
    if (bytes > kMaxBytes || fills_.count(key)) return;
    while (bytes_ + bytes > kMaxBytes && !order_.empty()) {
      auto it = fills_.find(order_.front());
      bytes_ -= it->second.filled.packedBytes();
      fills_.erase(it);
      order_.pop_front();
    }
    bytes_ += bytes;
    order_.push_back(key);
    fills_.emplace(key, std::move(filled));
  }

 private:
  std::map<Key, Filled> fills_;
  std::deque<Key> order_;  // insertion order
  size_t bytes_ = 0;
};

// The layerings of one input by their input layers. A layering depends only on the layers (and
// the layering options, fixed for one simplifyLayered call), and the plane variants, the other
// objective's planes and the refined choices of one call ask for the same slabs again and
// again; stuck slabs, split and moved, are the most expensive of them.
class LayeringCache {
 public:
  /// `in_place`: the caller handed its input over; prepareInput may snap it in place, and it is
  /// restored when the cache goes.
  /// `threads`: the option of that name, for the input's check.
  explicit LayeringCache(TetMesh* in_place, unsigned threads)
      : in_place_(in_place), threads_(threads) {}
  ~LayeringCache() {
    if (prepared_ && *prepared_ && (*prepared_)->in_place != nullptr)
      applyLatticeSnap((*prepared_)->in_place_snap, (*prepared_)->in_place->positions, true);
  }
  LayeringCache(const LayeringCache&) = delete;
  LayeringCache& operator=(const LayeringCache&) = delete;

  /// The input prepared (prepareInput), on the first call; its error on every call when it
  /// cannot be. `original` must be the same mesh on every call.
  StatusOr<const PreparedInput*> prepared(const TetMesh& original) {
    if (!prepared_) prepared_.emplace(prepareInput(original, in_place_, threads_));
    if (!*prepared_) return prepared_->status();
    return &**prepared_;
  }

  /// The slab extracted and layered as options.layering says (once per slab: later calls get
  /// the first outcome).
  StatusOr<LayeredOne> get(const TetMesh& input, const LayeredModel& model, const LayerSlab& slab,
                           const LayeredSimplifyOptions& options) {
    const auto key = std::make_pair(slab.first_layer, slab.layer_count);
    if (auto it = done_.find(key); it != done_.end()) {
      LayeredOne hit = it->second;
      hit.stats.seconds = 0;  // not spent again
      return hit;
    }
    const double t0 = nowSeconds();
    size_t slab_tets = 0;  // as extractSlab counts them (by tetLayer)
    for (size_t l = slab.first_layer;
         l < slab.first_layer + slab.layer_count && l < model.tets_per_layer.size(); ++l)
      slab_tets += model.tets_per_layer[l];
    LayeredOne one;
    // A slab of one layer has no intermediate vertex: its input tets are already layered.
    const bool sections = options.layering != SlabLayering::kCollapsesOnly && slab.layer_count > 1;
    const bool sections_first =
        sections && (options.layering == SlabLayering::kSections ||
                     (options.sections_first_tets > 0 && slab_tets > options.sections_first_tets));
    // The largest input slab: its tets and the bytes its arrays take extracted whole (a slab
    // built from its sections first is extracted without the tets off its kept planes).
    auto noteSize = [&](size_t vertices, size_t tets) {
      if (tets <= largest_tets_) return;
      largest_tets_ = tets;
      largest_bytes_ = vertices * (3 * sizeof(float) + 2 * sizeof(uint32_t) + sizeof(uint8_t)) +
                       4 * tets * sizeof(uint32_t);
    };
    StatusOr<SlabMesh> extracted = SlabMesh{};
    bool from_sections = false;
    if (sections_first) {
      auto thin = extractSlabSections(input, model, slab, 0);
      if (!thin) return thin.status();
      noteSize(thin->slab.vertexCount(), thin->tets);
      auto built = buildSlabFromSections(*thin, options.sections, &one.stats.sections);
      if (!built && options.trace)
        options.trace(layersName(slab) + ": " + built.status().message() + "; collapses instead");
      if (built) {
        extracted = std::move(*built);
        from_sections = true;
      } else if (built.status().code() != StatusCode::kUnreachable) {
        return built.status();
      }
    }
    if (!from_sections) {
      extracted = extractSlab(input, model, slab, 0);
      if (!extracted) return extracted.status();
      noteSize(extracted->vertexCount(), extracted->tetCount());
    }
    // The collapses leave a slab they cannot layer unspecified: the sections then need the input
    // slab, kept here (a copy of the slab, not a second scan of the whole input).
    std::optional<SlabMesh> input_slab;
    if (!from_sections && sections && !sections_first) input_slab = *extracted;
    if (!from_sections) {
      SurfaceSimplificationOptions collapse = options.surface;
      if (sections && options.layering == SlabLayering::kCollapses)
        collapse.visiting_orders =
            std::min(collapse.visiting_orders, extracted->tetCount() > options.large_slab_tets
                                                   ? 1
                                                   : options.collapse_orders_before_sections);
      const SectionSlabStats built_stats = one.stats.sections;
      one.status = removeIntermediateVertices(*extracted, collapse, &one.stats);
      one.stats.sections = built_stats;
    }
    if (one.status.code() == StatusCode::kUnreachable && sections && !sections_first) {
      // Stuck collapses: the slab built from its two sections instead, from the input slab.
      SurfaceSimplificationStats kept;  // the collapses' work is not in the slab, their time is
      kept.seconds = one.stats.seconds;
      auto built = buildSlabFromSections(*input_slab, options.sections, &kept.sections);
      if (options.trace)
        options.trace(layersName(slab) +
                      (built ? ": built from its two sections (the collapses got stuck)"
                             : ": " + built.status().message()));
      if (built) {
        *extracted = std::move(*built);
        one.status = Status::ok();
        one.stats = kept;
      } else if (built.status().code() != StatusCode::kUnreachable) {
        return built.status();
      }
    }
    const double spent = nowSeconds() - t0;
    seconds_ += spent;
    ++slabs_;
    if (!one.status.isOk()) {
      ++failed_;
      failed_seconds_ += spent;
    }
    // Kept only when layered: a slab that failed is split or moved, never used (and is the
    // extraction's full input tets).
    if (one.status.isOk()) {
      auto packed = detail::PackedSlab::pack(*extracted);
      if (!packed) return packed.status();
      one.slab = std::make_shared<const detail::PackedSlab>(std::move(*packed));
    }
    return done_.emplace(key, std::move(one)).first->second;
  }
  /// Wall time spent extracting and layering slabs (each once).
  double seconds() const { return seconds_; }
  /// The slabs extracted and layered (each once); of them, those that could not be layered,
  /// and the wall time they took.
  size_t slabs() const { return slabs_; }
  size_t failed() const { return failed_; }
  double failedSeconds() const { return failed_seconds_; }
  /// The input slab of the most tets extracted, and the bytes of its arrays.
  size_t largestSlabTets() const { return largest_tets_; }
  size_t largestSlabBytes() const { return largest_bytes_; }

  /// The outcome of a level built on slabs with these kept planes, its budget search started
  /// at `start_scale` and `start_ratio` (PlaneHints); null when there is none. The level depends
  /// on nothing else, so a plane variant whose slabs come out as an earlier one's gets that
  /// level again.
  const StatusOr<LayeredLevel>* level(const std::vector<size_t>& planes, double start_scale,
                                      double start_ratio) const {
    auto it = levels_.find({planes, {start_scale, start_ratio}});
    return it == levels_.end() ? nullptr : &it->second;
  }
  void keepLevel(const std::vector<size_t>& planes, double start_scale, double start_ratio,
                 const StatusOr<LayeredLevel>& level) {
    levels_.emplace(LevelKey{planes, {start_scale, start_ratio}}, level);
  }
  /// The levels kept (each built once).
  size_t levelsBuilt() const { return levels_.size(); }
  /// The sections of the input planes `planes` (planeSections, of the prepared input and its
  /// model), each plane's computed once per call: a plane's section does not depend on the
  /// other planes asked for. Without their faces: the search reads the contours and the areas
  /// only, and the faces (a copy of the input's plane triangles) are the largest part.
  StatusOr<std::vector<PlaneSection>> sections(const TetMesh& input, const LayeredModel& model,
                                               const std::vector<size_t>& planes) {
    std::vector<size_t> missing;
    for (size_t p : planes)
      if (!sections_.count(p)) missing.push_back(p);
    // A few planes a pass over the input: all of them at once held every plane's faces and
    // arrangement before they were dropped (the 2 x 2 x 2 liver's peak, 28 MiB for 20 planes).
    constexpr size_t kPlanesPerPass = 4;
    for (size_t first = 0; first < missing.size(); first += kPlanesPerPass) {
      const std::vector<size_t> some(
          missing.begin() + long(first),
          missing.begin() + long(std::min(missing.size(), first + kPlanesPerPass)));
      auto computed = planeSections(input, model, some);
      if (!computed) return computed.status();
      for (PlaneSection& section : *computed) {
        for (SectionRegion* region : {&section.below, &section.above})
          std::vector<SectionTriangle>().swap(region->triangles);
        std::vector<ArrangementTriangle>().swap(section.arrangement);
        std::vector<BoundaryFace>().swap(section.caps);
        const size_t plane = section.plane;
        sections_.emplace(plane, std::move(section));
      }
    }
    std::vector<PlaneSection> out;
    out.reserve(planes.size());
    for (size_t p : planes) out.push_back(sections_.at(p));
    return out;
  }
  /// The filled slabs of the call's builds (SlabFills).
  SlabFills& fills() { return fills_; }

 private:
  std::map<std::pair<size_t, size_t>, LayeredOne> done_;
  double seconds_ = 0;
  size_t slabs_ = 0, failed_ = 0;
  double failed_seconds_ = 0;
  using LevelKey = std::pair<std::vector<size_t>, std::pair<double, double>>;
  std::map<LevelKey, StatusOr<LayeredLevel>> levels_;
  std::optional<StatusOr<PreparedInput>> prepared_;
  TetMesh* in_place_ = nullptr;
  unsigned threads_ = 0;
  size_t largest_tets_ = 0, largest_bytes_ = 0;
  SlabFills fills_;
  std::map<size_t, PlaneSection> sections_;  // by input plane, without their faces
};

// Stage 1: extract each slab and remove its intermediate vertices; a slab that cannot be
// layered between its planes is split in two (lower half first) and both halves retried.
StatusOr<LayeredSlabs> layerSlabs(const TetMesh& input, const LayeredModel& model,
                                  const LayerGrouping& grouping,
                                  const LayeredSimplifyOptions& options, LayeringCache& cache) {
  LayeredSlabs out;
  std::vector<LayerSlab> todo(grouping.slab_list.rbegin(), grouping.slab_list.rend());
  while (!todo.empty()) {
    LayerSlab slab = todo.back();
    todo.pop_back();
    if (slab.input_tets == 0) continue;
    auto layered = cache.get(input, model, slab, options);
    if (!layered) return layered.status();
    std::shared_ptr<const detail::PackedSlab> extracted = layered->slab;
    SurfaceSimplificationStats stats = layered->stats;
    Status status = layered->status;
    // A slab that cannot be layered may first try another top plane (the slab above, not built
    // yet, takes the difference), which keeps the number of slabs.
    const bool next_above =
        !todo.empty() && todo.back().first_layer == slab.first_layer + slab.layer_count;
    if (status.code() == StatusCode::kUnreachable && next_above && options.max_plane_shift > 0) {
      const size_t a = slab.first_layer, b = a + slab.layer_count;
      const size_t next_top = todo.back().first_layer + todo.back().layer_count;
      // The planes 1 .. max_plane_shift layers down and up, then the plane holding most of the
      // vertices left (they become kept-plane vertices).
      std::vector<long> tops;
      for (int d = 1; d <= options.max_plane_shift; ++d)
        for (int sign : {-1, 1}) tops.push_back(long(b) + sign * d);
      if (stats.stuck_plane > a && stats.stuck_plane < b) tops.push_back(long(stats.stuck_plane));
      for (const long moved : tops) {
        if (moved < long(a) + 1 || moved >= long(next_top) || moved == long(b)) continue;
        if (moved == long(a) + 1 && moved != long(stats.stuck_plane)) continue;
        const LayerSlab shifted = layersBetween(model, a, size_t(moved));
        auto other = cache.get(input, model, shifted, options);
        if (!other) return other.status();
        if (other->status.code() == StatusCode::kUnreachable) continue;
        if (options.trace)
          options.trace("moved the top plane of layers " + std::to_string(a) + " .. " +
                        std::to_string(b) + " to " + std::to_string(moved) + ": " +
                        status.message());
        ++out.shifts;
        todo.back() = layersBetween(model, size_t(moved), next_top);
        slab = shifted;
        extracted = other->slab;
        stats = other->stats;
        status = other->status;
        break;
      }
    }
    if (status.code() == StatusCode::kUnreachable && slab.layer_count > 1) {
      // At every plane holding vertices left, which become kept-plane vertices (one split per
      // plane, lowest first: cutting at one of them only would leave the others to fail the
      // same way in a slab layered again); else halved.
      const size_t top = slab.first_layer + slab.layer_count;
      std::vector<size_t> cuts;
      for (size_t p : stats.stuck_planes)
        if (p > slab.first_layer && p < top) cuts.push_back(p);
      if (cuts.empty()) cuts.push_back(slab.first_layer + slab.layer_count / 2);
      if (int(out.splits + cuts.size()) > options.max_slab_splits)
        return Status(StatusCode::kUnreachable,
                      "more than " + std::to_string(options.max_slab_splits) +
                          " slabs had to be split to be layered; last: " + status.message());
      out.splits += cuts.size();
      if (options.trace)
        options.trace("split layers " + std::to_string(slab.first_layer) + " .. " +
                      std::to_string(slab.first_layer + slab.layer_count) + ": " +
                      status.message());
      cuts.push_back(top);
      for (size_t k = cuts.size() - 1; k > 0; --k)
        todo.push_back(layersBetween(model, cuts[k - 1], cuts[k]));
      todo.push_back(layersBetween(model, slab.first_layer, cuts.front()));
      continue;
    }
    if (!status.isOk())
      return Status(status.code(), "slab of input layers " + std::to_string(slab.first_layer) +
                                       " .. " +
                                       std::to_string(slab.first_layer + slab.layer_count) +
                                       ": " + status.message());
    addStats(out.stats, stats);
    TETLOD_RETURN_IF_ERROR(
        checkPacked(*extracted, options, "removeIntermediateVertices", out.slabs.size()));
    out.slabs.push_back(std::move(extracted));
    out.slab_tets.push_back(slab.input_tets);
  }
  for (size_t i = 0; i < out.slabs.size(); ++i) {
    const size_t bottom = out.slabs[i]->bottomPlane();
    if (out.kept_planes.empty() || out.kept_planes.back() != bottom)
      out.kept_planes.push_back(bottom);
    out.kept_planes.push_back(out.slabs[i]->topPlane());
  }
  return out;
}

// The fallback for a kept plane where two slabs could not be made to conform: the two slabs
// are rebuilt as one (extracted again and layered between the outer planes), so the plane is no
// longer kept. kNotFound when the plane is not between two slabs; the layering's status when the
// merged slab cannot be layered.
Status dropKeptPlane(const TetMesh& input, const LayeredModel& model, size_t plane,
                     const LayeredSimplifyOptions& options, LayeringCache& cache,
                     LayeredSlabs& layered) {
  size_t i = 0;
  while (i + 1 < layered.slabs.size() &&
         !(layered.slabs[i]->topPlane() == plane && layered.slabs[i + 1]->bottomPlane() == plane))
    ++i;
  if (i + 1 >= layered.slabs.size())
    return Status(StatusCode::kInvalidArgument,
                  "plane " + std::to_string(plane) + " is not shared by two slabs");
  LayerSlab merged;
  merged.first_layer = layered.slabs[i]->bottomPlane();
  merged.layer_count = layered.slabs[i + 1]->topPlane() - layered.slabs[i]->bottomPlane();
  merged.input_tets = layered.slab_tets[i] + layered.slab_tets[i + 1];
  auto extracted = cache.get(input, model, merged, options);
  if (!extracted) return extracted.status();
  TETLOD_RETURN_IF_ERROR(extracted->status);
  TETLOD_RETURN_IF_ERROR(checkPacked(*extracted->slab, options, "removeIntermediateVertices", i));
  addStats(layered.stats, extracted->stats);
  layered.slabs[i] = extracted->slab;
  layered.slabs.erase(layered.slabs.begin() + std::ptrdiff_t(i) + 1);
  layered.slab_tets[i] = merged.input_tets;
  layered.slab_tets.erase(layered.slab_tets.begin() + std::ptrdiff_t(i) + 1);
  layered.kept_planes.erase(
      std::remove(layered.kept_planes.begin(), layered.kept_planes.end(), plane),
      layered.kept_planes.end());
  return Status::ok();
}

/// One evaluation of the pipeline at a length scale.
struct Attempt {
  double scale = 0;
  double tolerance = 0;
  TetMesh mesh;
  ContourThinningStats thinning;
  SurfaceSimplificationStats surface;  // thinning and fallback coarsening
  HoleFillingStats fill;
  PlaneConformityStats conformity;
  PlaneCoarseningStats coarsening;
  PlaneCoarseningStats sliver_collapses;
  PlaneRefinementStats refinement;
  int sliver_rounds = 0;
  // The level's slabs (mesh is their assembly), packed: an attempt is held while others are
  // built, and the sliver rounds on the chosen one are the only reader.
  std::vector<detail::PackedSlab> slabs;
  bool contours_movable = false;  // the coarsening could move contours (no pinch made it stop)
  detail::SlabQualityStats quality;
  detail::PlaneQualityStats plane_quality;
  detail::PinchRepairStats pinch;
  size_t coarsening_goal = 0;  // LevelReport::coarsening_goal, coarsening_rounds
  int coarsening_rounds = 0;
  double seconds = 0;
  BuildTimes times;
};

// The quality pass: flips of plane edges off the contours (on both slabs of a shared plane),
// then flips inside each slab; neither changes the boundary's geometry. Adds to the attempt's
// quality statistics.
Status qualityPass(std::vector<SlabMesh>& slabs, const LayeredSimplifyOptions& options,
                   Attempt& attempt) {
  if (options.quality_target_deg <= 0) return Status::ok();
  for (size_t i = 0; i < slabs.size(); ++i) {
    if (slabs[i].tetCount() == 0) continue;
    SlabMesh* below = i > 0 && slabs[i - 1].tetCount() > 0 &&
                              slabs[i - 1].top_plane == slabs[i].bottom_plane
                          ? &slabs[i - 1]
                          : nullptr;
    TETLOD_RETURN_IF_ERROR(detail::improvePlaneQuality(below, &slabs[i], options.quality_target_deg,
                                                       &attempt.plane_quality));
    const bool shared_top = i + 1 < slabs.size() && slabs[i + 1].tetCount() > 0 &&
                            slabs[i + 1].bottom_plane == slabs[i].top_plane;
    if (!shared_top)
      TETLOD_RETURN_IF_ERROR(detail::improvePlaneQuality(
          &slabs[i], nullptr, options.quality_target_deg, &attempt.plane_quality));
  }
  // The flips inside a slab keep its boundary triangles, so the slabs are independent: in
  // parallel, statistics (sums and minima) merged in slab order.
  std::vector<Status> status(slabs.size());
  std::vector<detail::SlabQualityStats> stats(slabs.size());
  detail::parallelFor(slabs.size(), options.threads, [&](size_t i) {
    SlabMesh& slab = slabs[i];
    if (slab.tetCount() == 0) return;
    status[i] = checkSlab(slab, options, "improvePlaneQuality");
    if (status[i])
      status[i] = detail::improveSlabQuality(slab, options.quality_target_deg, 8, &stats[i]);
    if (status[i]) status[i] = checkSlab(slab, options, "improveSlabQuality");
  });
  for (size_t i = 0; i < slabs.size(); ++i) {
    TETLOD_RETURN_IF_ERROR(status[i]);
    attempt.quality.add(stats[i]);
  }
  return Status::ok();
}

// The sliver rounds on the chosen level (sliver_collapse_deg): the vertices of slivers
// collapsed in their planes (inside the regions, and along the contours within
// `contour_tolerance_mm`), the tets that took given back by plane edge splits, then the quality
// pass again; up to three rounds, as each round's flips make collapses possible that were not
// before. Statistics into the attempt's sliver_collapses, refinement and sliver_rounds.
Status sliverRounds(std::vector<SlabMesh>& slabs, double contour_tolerance_mm,
                    const LayeredSimplifyOptions& options, Attempt& attempt) {
  PlaneCoarseningStats& collapsed = attempt.sliver_collapses;
  PlaneRefinementStats& refined = attempt.refinement;
  collapsed = PlaneCoarseningStats{};
  refined = PlaneRefinementStats{};
  attempt.sliver_rounds = 0;
  for (int round = 0; round < 3; ++round) {
    size_t before = 0;
    for (const SlabMesh& slab : slabs) before += slab.tetCount();
    PlaneCoarseningStats c;
    TETLOD_RETURN_IF_ERROR(
        collapsePlaneSlivers(slabs, options.sliver_collapse_deg, 0, &c, contour_tolerance_mm));
    if (round == 0) collapsed.tets_before = refined.tets_before = before;
    collapsed.removed_shared += c.removed_shared;
    collapsed.removed_single += c.removed_single;
    collapsed.removed_contour += c.removed_contour;
    collapsed.refused += c.refused;
    collapsed.tets_after = c.tets_after;
    if (c.tets_after >= before) break;
    // Back to the count before the first round (the flips of a round may add tets or take
    // them: the next round's splits make up for it).
    PlaneRefinementOptions refine;
    refine.target_tets = collapsed.tets_before;
    refine.min_dihedral_deg = options.refine_min_deg;
    PlaneRefinementStats r;
    TETLOD_RETURN_IF_ERROR(refinePlaneEdges(slabs, refine, &r));
    refined.edges_split += r.edges_split;
    refined.refused_quality += r.refused_quality;
    refined.refused_midpoint += r.refused_midpoint;
    refined.rounds += r.rounds;
    refined.tets_after = r.tets_after;
    ++attempt.sliver_rounds;
    TETLOD_RETURN_IF_ERROR(qualityPass(slabs, options, attempt));
  }
  return Status::ok();
}

// The budget's last step (buildLevel): from the conformed slabs, in-plane collapses down to
// `goal` tets, then the quality pass, into `slabs`. The attempt's coarsening and quality
// statistics are those of this call.
// Every slab packed (packed_slab.h), in order, into `out`.
Status packSlabs(const std::vector<SlabMesh>& slabs, std::vector<detail::PackedSlab>* out) {
  out->clear();
  out->reserve(slabs.size());
  for (const SlabMesh& slab : slabs) {
    auto packed = detail::PackedSlab::pack(slab);
    if (!packed) return packed.status();
    out->push_back(std::move(*packed));
  }
  return Status::ok();
}

// The slabs packSlabs packed, in order, into `out`.
Status unpackSlabs(const std::vector<detail::PackedSlab>& packed, std::vector<SlabMesh>* out) {
  out->clear();
  out->reserve(packed.size());
  for (const detail::PackedSlab& p : packed) {
    auto slab = p.unpack();
    if (!slab) return slab.status();
    out->push_back(std::move(*slab));
  }
  return Status::ok();
}

// An attempt held while others are built keeps its level as its packed slabs only: the mesh
// (their assembly) is let go (heldLevel) and assembled again when it is read (levelMesh). The
// tets of a held attempt are its slabs' (assembleLevel keeps every tet of every slab).
void heldLevel(Attempt& attempt) {
  if (!attempt.slabs.empty()) attempt.mesh = TetMesh();
}
size_t levelTets(const Attempt& attempt) {
  if (attempt.mesh.tetCount() > 0 || attempt.slabs.empty()) return attempt.mesh.tetCount();
  size_t tets = 0;
  for (const detail::PackedSlab& slab : attempt.slabs) tets += slab.tetCount();
  return tets;
}
Status levelMesh(Attempt& attempt, int32_t label) {
  if (attempt.mesh.tetCount() > 0 || levelTets(attempt) == 0) return Status::ok();
  std::vector<SlabMesh> slabs;
  TETLOD_RETURN_IF_ERROR(unpackSlabs(attempt.slabs, &slabs));
  attempt.mesh = assembleLevel(slabs, label);
  return Status::ok();
}

// `conformed`: the slabs before, packed; `slabs` holds them already when `fresh`.
Status coarsenAndImprove(std::vector<SlabMesh>& slabs,
                         const std::vector<detail::PackedSlab>& conformed, bool fresh, size_t goal,
                         int32_t label, const LayeredSimplifyOptions& options, Attempt& attempt,
                         Laps& laps) {
  attempt.quality = detail::SlabQualityStats{};
  attempt.plane_quality = detail::PlaneQualityStats{};
  PlaneCoarseningOptions coarsen;
  coarsen.target_tets = goal;
  coarsen.contour_tolerance_mm = options.contour_coarsening_ratio * attempt.tolerance;
  // First without the pinch rules (more moves); when the level then pinches on a plane, again
  // with them, and then with the contours kept. The statistics are the last mode's.
  CheckOptions quick;
  quick.quality = false;
  quick.self_intersections = false;
  quick.threads = options.threads;
  for (int mode = 0; mode < 3; ++mode) {
    if (mode > 0 || !fresh) TETLOD_RETURN_IF_ERROR(unpackSlabs(conformed, &slabs));
    attempt.coarsening = PlaneCoarseningStats{};
    coarsen.keep_regions_apart = mode > 0;
    if (mode == 2) coarsen.contour_tolerance_mm = 0;
    TETLOD_RETURN_IF_ERROR(coarsenLevelPlanes(slabs, coarsen, &attempt.coarsening));
    if (mode == 2 || coarsen.contour_tolerance_mm == 0) break;
    const MeshReport pinch = checkTetMesh(assembleLevel(slabs, label), quick);
    if (pinch.non_manifold_edges.first.empty() && pinch.non_manifold_vertices.first.empty())
      break;
  }
  attempt.contours_movable = coarsen.contour_tolerance_mm > 0;
  laps.lap(attempt.times.coarsening);
  TETLOD_RETURN_IF_ERROR(qualityPass(slabs, options, attempt));
  laps.lap(attempt.times.quality);
  return Status::ok();
}

StatusOr<Attempt> buildLevel(const TetMesh& input, const LayeredSlabs& layered,
                             const std::vector<PlaneSection>& sections, double scale,
                             const LayeredSimplifyOptions& options, double target_tets,
                             size_t input_tets, int32_t label, double tolerance_ratio,
                             size_t* failed_plane, bool fill_notches = false,
                             SlabFills* fills = nullptr) {
  const double t0 = nowSeconds();
  Laps laps;  // the steps' times, from the start (the thinning is the first)
  *failed_plane = SIZE_MAX;
  Attempt attempt;
  attempt.scale = scale;
  attempt.tolerance = tolerance_ratio * scale;

  // Contour thinning on every kept plane, both regions together.
  ContourThinningOptions thin;
  thin.tolerance_mm = attempt.tolerance;
  thin.sharp_angle_deg = options.sharp_corner_deg;
  thin.feature_scale_mm = options.feature_scale_ratio * attempt.tolerance;
  std::map<size_t, std::vector<uint32_t>> keep_below, keep_above;  // by plane index
  for (const PlaneSection& section : sections) {
    auto thinned = thinPlaneContours(section, input, thin);
    if (!thinned) return thinned.status();
    addStats(attempt.thinning, thinned->stats);
    auto& below = keep_below[section.plane];
    for (const ThinnedLoop& loop : thinned->below)
      below.insert(below.end(), loop.vertices.begin(), loop.vertices.end());
    auto& above = keep_above[section.plane];
    for (const ThinnedLoop& loop : thinned->above)
      above.insert(above.end(), loop.vertices.begin(), loop.vertices.end());
  }
  for (auto* keep : {&keep_below, &keep_above})
    for (auto& [plane, list] : *keep) std::sort(list.begin(), list.end());
  laps.lap(attempt.times.thinning);

  auto grid = makeCoreGrid(input, scale);
  if (!grid) return grid.status();

  // Each slab alone (independent, so in parallel; results and statistics kept per slab and
  // merged in slab order, so the level does not depend on the thread count).
  struct SlabWork {
    Status status;
    SlabMesh slab;
    SurfaceSimplificationStats surface;
    HoleFillingStats fill;
    double contours_s = 0, fill_s = 0, fallback_s = 0;
    const SlabFills::Filled* taken = nullptr;  // the filled slab of an earlier build
    std::optional<detail::PackedSlab> packed;  // this one's, for the later builds
  };
  const std::vector<uint32_t> none;
  auto keepOf = [&](const std::map<size_t, std::vector<uint32_t>>& keep, size_t plane)
      -> const std::vector<uint32_t>& {
    auto it = keep.find(plane);
    return it == keep.end() ? none : it->second;
  };
  std::vector<SlabWork> work(layered.slabs.size());
  std::vector<SlabFills::Key> keys(layered.slabs.size());
  for (size_t i = 0; i < layered.slabs.size(); ++i) {
    keys[i] = {layered.slabs[i].get(), scale, attempt.tolerance,
               target_tets * double(layered.slab_tets[i]) / double(input_tets)};
    if (fills != nullptr) work[i].taken = fills->find(keys[i]);
  }
  detail::parallelFor(layered.slabs.size(), options.threads, [&](size_t i) {
    SlabWork& w = work[i];
    if (w.taken != nullptr) {
      auto unpacked = w.taken->filled.unpack();
      if (!unpacked) {
        w.status = unpacked.status();
        return;
      }
      w.slab = std::move(*unpacked);
      w.slab.slab_index = i;
      w.surface = w.taken->surface;
      w.surface.seconds = 0;  // not spent again
      w.fill = w.taken->fill;
      return;
    }
    auto unpacked = layered.slabs[i]->unpack();
    if (!unpacked) {
      w.status = unpacked.status();
      return;
    }
    w.slab = std::move(*unpacked);
    w.slab.slab_index = i;
    SlabMesh& slab = w.slab;
    Laps slab_laps;
    w.status = thinSlabContours(slab, keepOf(keep_above, slab.bottom_plane),
                                keepOf(keep_below, slab.top_plane), &w.surface);
    if (w.status) w.status = checkSlab(slab, options, "thinSlabContours");
    slab_laps.lap(w.contours_s);
    if (!w.status || slab.tetCount() == 0) return;  // empty: every part was a lobe end
    auto filled = fillSlab(slab, *grid, options.fill, &w.fill);
    slab_laps.lap(w.fill_s);
    if (!filled) {
      w.status = filled.status();
      return;
    }
    w.status = checkSlab(*filled, options, "fillSlab");
    if (w.status && w.fill.components_filled < w.fill.components) {
      w.status = coarsenSlabInterior(
          *filled, static_cast<size_t>(std::max(1.0, std::floor(keys[i].share))), &w.surface);
      if (w.status) w.status = checkSlab(*filled, options, "coarsenSlabInterior");
    }
    slab_laps.lap(w.fallback_s);
    slab = std::move(*filled);
    if (w.status && fills != nullptr) {
      auto packed = detail::PackedSlab::pack(slab);
      if (!packed) {
        w.status = packed.status();
        return;
      }
      w.packed = std::move(*packed);
    }
  });
  if (fills != nullptr) {
    for (size_t i = 0; i < work.size(); ++i) {
      if (!work[i].status || !work[i].packed) continue;
      fills->keep(keys[i],
                  {layered.slabs[i], std::move(*work[i].packed), work[i].surface, work[i].fill});
    }
  }
  std::vector<SlabMesh> slabs;
  slabs.reserve(work.size());
  for (SlabWork& w : work) {
    TETLOD_RETURN_IF_ERROR(w.status);
    addStats(attempt.surface, w.surface);
    addStats(attempt.fill, w.fill);
    attempt.times.slab_contours += w.contours_s;
    attempt.times.slab_fill += w.fill_s;
    attempt.times.slab_fallback += w.fallback_s;
    slabs.push_back(std::move(w.slab));
  }
  laps.lap(attempt.times.slabs);
  const Status conformity = conformSlabs(slabs, &attempt.conformity);
  if (!conformity.isOk()) {
    *failed_plane = attempt.conformity.failed_plane;
    return conformity;
  }
  laps.lap(attempt.times.conformity);
  // Two caps of a shared plane meeting at a vertex only (a carved notch next to a notch of the
  // other side's section): one notch is filled (pinch_repair.h).
  if (fill_notches) detail::fillPlaneNotches(slabs, label, &attempt.pinch);
  detail::repairPlanePinches(slabs, label, 16, &attempt.pinch);
  laps.lap(attempt.times.repair);
  // The budget's last step: in-plane collapses inside the kept planes' regions (no boundary
  // geometry changes), then along the contours within the thinning tolerance, both sides of a
  // shared plane at once; then the quality pass, whose 3-2 flips and edge removals take tets
  // away too. When that leaves a level the coarsening brought to the target below the budget,
  // both run again from the conformed slabs with the coarsening stopped earlier, by the share
  // the quality pass took (so that the budget is met by this build, not by another scale).
  const size_t target = static_cast<size_t>(std::max(1.0, std::floor(target_tets)));
  const double lowest = target_tets * (1.0 - options.budget_tolerance);
  // The slabs before (repaired), packed: a tenth of their size while the coarsening works.
  std::vector<detail::PackedSlab> conformed;
  TETLOD_RETURN_IF_ERROR(packSlabs(slabs, &conformed));
  auto totalTets = [&] {
    size_t n = 0;
    for (const SlabMesh& slab : slabs) n += slab.tetCount();
    return n;
  };
  size_t goal = target;
  for (int round = 0;; ++round) {
    TETLOD_RETURN_IF_ERROR(
        coarsenAndImprove(slabs, conformed, round == 0, goal, label, options, attempt, laps));
    const size_t count = totalTets();
    attempt.coarsening_goal = goal;
    attempt.coarsening_rounds = round + 1;
    // Again only when the coarsening collapsed something and reached its goal, and the quality
    // pass then took the level below the budget.
    const PlaneCoarseningStats& c = attempt.coarsening;
    if (round == 2 || double(count) >= lowest || c.tets_after >= c.tets_before ||
        c.tets_after > goal || count == 0)
      break;
    goal = static_cast<size_t>(std::ceil(double(goal) * target_tets / double(count)));
  }
  attempt.mesh = assembleLevel(slabs, label);
  TETLOD_RETURN_IF_ERROR(packSlabs(slabs, &attempt.slabs));  // for the sliver rounds
  laps.lap(attempt.times.quality);
  attempt.seconds = nowSeconds() - t0;
  return attempt;
}

// Mean area of the kept planes' sections (both sides), for the first guess of the scale.
double meanSectionArea(const std::vector<PlaneSection>& sections) {
  double sum = 0;
  size_t n = 0;
  for (const PlaneSection& s : sections) {
    if (s.below.area > 0) sum += s.below.area, ++n;
    if (s.above.area > 0) sum += s.above.area, ++n;
  }
  return n ? sum / double(n) : 0.0;
}

// Exact lattice coordinates. A voxel mesh's coordinates along an axis are origin + k * spacing,
// each rounded to float on its own, so three points of one lattice line are almost never exactly
// collinear in float and every later exact predicate sees a sliver one float step thick where
// the lattice has a straight line. When an axis's distinct coordinates are such a progression
// (within 1e-3 of the spacing), they are replaced by v0' + k * g', with v0' and g' rounded to a
// power-of-two unit small enough that every value is an exact float; collinear lattice points
// are then exactly collinear. Moves are below ~1e-5 of the bounding box. `unit` is the coarser
// unit of the x and y axes snapped (0 when neither was).
LatticeSnap latticeSnap(const TetMesh& mesh) {
  LatticeSnap out;
  const size_t n = mesh.vertexCount();
  for (int axis = 0; axis < 3; ++axis) {
    std::vector<float> values(n);
    for (size_t v = 0; v < n; ++v) values[v] = mesh.positions[3 * v + size_t(axis)];
    std::sort(values.begin(), values.end());
    values.erase(std::unique(values.begin(), values.end()), values.end());
    if (values.size() < 3) continue;
    double gap = INFINITY, largest = 0;
    for (size_t i = 0; i + 1 < values.size(); ++i)
      gap = std::min(gap, double(values[i + 1]) - double(values[i]));
    for (float v : values) largest = std::max(largest, std::abs(double(v)));
    if (!(gap > 0) || !std::isfinite(largest)) continue;
    const double v0 = values.front();
    bool progression = true;
    for (float v : values) {
      const double k = std::round((double(v) - v0) / gap);
      if (std::abs(double(v) - (v0 + k * gap)) > 1e-3 * gap) progression = false;
    }
    if (!progression) continue;
    // Every value a multiple of 2^-e below 2^22 units: exact in float with room to spare.
    const int e = int(std::floor(std::log2(std::ldexp(1.0, 22) / (largest + 2 * gap))));
    const double step = std::ldexp(1.0, -e);
    const double g = std::round(gap / step) * step, o = std::round(v0 / step) * step;
    if (!(g > 0)) continue;
    std::unordered_map<uint32_t, float> to;
    to.reserve(values.size());
    bool small_moves = true;
    for (float v : values) {
      const double k = std::round((double(v) - v0) / gap);
      const double snapped = o + k * g;
      if (std::abs(snapped - double(v)) > 1e-3 * gap) small_moves = false;
      to[coordinateBits(v)] = float(snapped);
    }
    if (!small_moves) continue;
    out.to[size_t(axis)] = std::move(to);
    if (axis < 2) out.unit = std::max(out.unit, step);
  }
  return out;
}

void applyLatticeSnap(LatticeSnap& snap, std::vector<float>& positions, bool undo) {
  if (!undo) {
    snap.negative_zeros.clear();
    for (size_t i = 0; i < positions.size(); ++i)
      if (positions[i] == 0.0f && std::signbit(positions[i])) snap.negative_zeros.push_back(i);
  }
  for (size_t axis = 0; axis < 3; ++axis) {
    const auto& to = snap.to[axis];
    if (to.empty()) continue;
    std::unordered_map<uint32_t, float> back;
    if (undo) {
      back.reserve(to.size());
      for (const auto& [bits, value] : to) {
        float original;
        std::memcpy(&original, &bits, sizeof original);
        back.emplace(coordinateBits(value), original);
      }
    }
    const auto& map = undo ? back : to;
    for (size_t i = axis; i < positions.size(); i += 3) {
      auto it = map.find(coordinateBits(positions[i]));
      if (it != map.end()) positions[i] = it->second;
    }
  }
  if (undo)
    for (size_t i : snap.negative_zeros)
      if (positions[i] == 0.0f) positions[i] = -0.0f;
}

/// What simplifyOnPlanes shares with its caller across calls on one input: the slab error
/// table of the kept-plane choice (computed on the first call, possibly raised by measured
/// errors before the next) and the planes chosen on the last call (before any split).
struct PlaneHints {
  std::optional<SlabErrorTable> table;
  std::vector<double> plane_z;        ///< z of every input plane
  std::vector<size_t> chosen_planes;  ///< out: the last choice's kept planes
  size_t slabs = 0;                   ///< out: the slab count of the choice (L_S + extra_slabs)
  std::vector<size_t> uniform;        ///< out: every M-th plane (evenly spread with extra slabs)
  /// Slabs beyond the paper's L_S (LayeredSimplifyOptions::extra_slabs; adaptive planes only).
  size_t extra_slabs = 0;
  /// The core spacing the budget search starts from (0: from the sections' mean area); a
  /// level built again on other planes starts from the last level's spacing.
  double start_scale = 0;
  /// The contour tolerance ratio it starts from (0: LayeredSimplifyOptions::tolerance_ratio);
  /// a level built again on other planes starts from the last level's ratio (simplifyOnPlanes).
  double start_ratio = 0;
  /// out: the kept planes of the slabs the level was built on (after splits and moves).
  std::vector<size_t> layered_planes;
};

// The next search starts where `level` ended: its core spacing and contour tolerance ratio.
void startFrom(const LayeredLevel& level, PlaneHints& hints) {
  hints.start_scale = level.report.scale;
  hints.start_ratio = level.report.tolerance / level.report.scale;
}

/// The largest distance (mm) between the input's boundary surface `a` and the boundary of
/// `level` seen inside each slab [planes[k], planes[k + 1]] (z of the input planes `plane_z`): samples of either surface
/// at `spacing` against the other's closest points, a sample on a kept plane counting for both
/// slabs there.
std::vector<double> slabDistances(const TriangleMesh& a, const TetMesh& level,
                                  const std::vector<double>& plane_z,
                                  const std::vector<size_t>& planes, double spacing) {
  std::vector<double> out(planes.size() > 1 ? planes.size() - 1 : 0, 0.0);
  if (out.empty()) return out;
  const TriangleMesh b = boundarySurface(level);
  std::vector<double> z(planes.size());
  for (size_t k = 0; k < planes.size(); ++k) z[k] = plane_z[planes[k]];
  const double on_plane = 1e-6 * std::max(1.0, std::abs(z.back() - z.front()));
  for (int side = 0; side < 2; ++side) {
    SurfaceClosestPoint other(side == 0 ? b : a);
    if (other.empty()) continue;
    visitSurfaceSamples(side == 0 ? a : b, spacing, [&](const double* p) {
      const size_t k = size_t(std::upper_bound(z.begin(), z.end(), p[2]) - z.begin());
      // Slab k - 1 holds z in [z[k - 1], z[k]); clamp to the first and last slab.
      const size_t slab = std::min(out.size() - 1, k == 0 ? 0 : k - 1);
      const double d = other.distance(p);
      out[slab] = std::max(out[slab], d);
      if (slab > 0 && std::abs(p[2] - z[slab]) <= on_plane)
        out[slab - 1] = std::max(out[slab - 1], d);
      if (slab + 1 < out.size() && std::abs(p[2] - z[slab + 1]) <= on_plane)
        out[slab + 1] = std::max(out[slab + 1], d);
    });
  }
  return out;
}

// The reduced search's next core spacing after a valid level of `count` tets at `scale` that
// missed the budget: the count taken as c * s^-p, with p from the last valid level of the search
// (`last_scale`, `last_count`) where there is one (else 1.5, about what the liver's builds show),
// aimed at `target`. Unbracketed, a step of a factor 1.03 .. 1.6; between a scale with too many
// tets (`s_lo`, `c_lo`) and one with too few (`s_hi`, `c_hi`), the same model through those two,
// kept within the middle 70 % of the bracket (log scale), so that a count that is not monotone
// in the scale still closes it.
double modelScale(double scale, double count, double s_lo, double c_lo, double s_hi, double c_hi,
                  double last_scale, double last_count, double target) {
  if (s_lo > 0 && s_hi > 0) {
    if (!(c_lo > target && c_hi > 0 && c_hi < target)) return std::sqrt(s_lo * s_hi);
    const double t = std::clamp(std::log(c_lo / target) / std::log(c_lo / c_hi), 0.15, 0.85);
    return std::exp(std::log(s_lo) + t * (std::log(s_hi) - std::log(s_lo)));
  }
  double p = 1.5;
  if (last_scale > 0 && last_count > 0 && count > 0 &&
      std::abs(std::log(last_scale / scale)) > 1e-3) {
    const double q = std::log(count / last_count) / std::log(last_scale / scale);
    if (std::isfinite(q)) p = std::clamp(q, 0.5, 3.0);
  }
  double factor = count > 0 ? std::pow(count / target, 1.0 / p) : 1.0 / 1.6;
  // More tets than the target: coarser (factor > 1); fewer: finer.
  if (count > target)
    factor = std::clamp(factor, 1.03, 1.6);
  else
    factor = std::clamp(factor, 1.0 / 1.6, 1.0 / 1.03);
  return scale * factor;
}

StatusOr<LayeredLevel> simplifyOnPlanes(const TetMesh& original,
                                        const LayeredSimplifyOptions& options,
                                        LayeringCache& cache, PlaneHints* hints = nullptr) {
  const double t_start = nowSeconds();
  if (!(options.rate >= 0.0 && options.rate < 1.0))
    return Status(StatusCode::kInvalidArgument,
                  "rate " + fmt("%g", options.rate) + " is outside [0, 1)");
  if (!(options.budget_tolerance > 0.0 && options.budget_tolerance < 1.0))
    return Status(StatusCode::kInvalidArgument,
                  "budget tolerance " + fmt("%g", options.budget_tolerance) +
                      " is outside (0, 1)");
  if (!(options.tolerance_ratio > 0.0 && std::isfinite(options.tolerance_ratio)))
    return Status(StatusCode::kInvalidArgument, "tolerance ratio must be positive");
  if (!(options.contour_coarsening_ratio >= 0.0 && std::isfinite(options.contour_coarsening_ratio)))
    return Status(StatusCode::kInvalidArgument, "contour coarsening ratio must be >= 0");
  if (options.tolerance_refinements < 0 || options.refinement_steps < 1)
    return Status(StatusCode::kInvalidArgument,
                  "tolerance refinements must be >= 0 and refinement steps >= 1");
  if (options.max_repeated_failures < 1)
    return Status(StatusCode::kInvalidArgument, "max repeated failures must be >= 1");
  if (!(options.feature_scale_ratio > 0.0 && std::isfinite(options.feature_scale_ratio)))
    return Status(StatusCode::kInvalidArgument, "feature scale ratio must be positive");
  if (!std::isfinite(options.fixed_scale))
    return Status(StatusCode::kInvalidArgument, "fixed scale must be finite");

  // SearchEffort::kReduced (simplifyLayeredImpl resolved kAuto): the search starts at half the
  // tolerance ratio and refines it once at most (not below a quarter of the estimated slab
  // error), the scale steps follow a model of the count, and the carved triangles' search is
  // left out.
  const bool reduced = options.search == SearchEffort::kReduced;
  auto prepared = cache.prepared(original);
  if (!prepared) return prepared.status();
  const PreparedInput& prep = **prepared;
  const MeshReport& input_report = prep.report;
  const double lattice_unit = prep.lattice_unit;
  const TetMesh& input = prep.work(original);
  const int32_t label = prep.label;
  const LayeredModel* model = &prep.model;
  auto grouping = groupLayers(options.rate, model->tets_per_layer);
  if (!grouping) return grouping.status();
  const size_t paper_slabs = grouping->slabs;
  const size_t extra_slabs = hints && options.adaptive_planes ? hints->extra_slabs : 0;
  if (extra_slabs > 0) {
    auto spread = spreadLayers(*grouping, grouping->slabs + extra_slabs, model->tets_per_layer);
    if (!spread) return spread.status();
    *grouping = std::move(*spread);
  }
  std::optional<PlaneChoice> choice;
  if (options.adaptive_planes && grouping->slabs > 1 && grouping->slabs < grouping->input_layers) {
    PlaneChoiceOptions choice_options = options.plane_choice;
    if (choice_options.threads == 0) choice_options.threads = options.threads;
    PlaneHints local;
    PlaneHints& h = hints ? *hints : local;
    if (!h.table) {
      auto table = choiceTable(input, *model, grouping->kept_planes, choice_options);
      if (!table) return table.status();
      h.table = std::move(*table);
      h.plane_z = model->planes;
    }
    auto chosen = chooseKeptPlanes(*h.table, grouping->slabs, grouping->kept_planes,
                                   choice_options.objective);
    if (!chosen) return chosen.status();
    h.chosen_planes = chosen->kept_planes;
    h.slabs = grouping->slabs;
    h.uniform = grouping->kept_planes;
    auto regrouped = regroupLayers(*grouping, chosen->kept_planes, model->tets_per_layer);
    if (!regrouped) return regrouped.status();
    *grouping = std::move(*regrouped);
    choice = std::move(*chosen);
  }

  LayeredLevel level;
  LevelReport& report = level.report;
  report.rate = options.rate;
  report.input_vertices = input.vertexCount();
  report.input_tets = input.tetCount();
  report.input_layers = model->layerCount();
  report.layers_per_slab = grouping->layers_per_slab;
  report.paper_layers = paper_slabs;
  report.extra_slabs = extra_slabs;
  report.target_tets = grouping->target_tets;
  report.adaptive_planes = choice.has_value();
  report.plane_objective = options.plane_choice.objective;
  if (choice) {
    report.plane_estimate_mm = choice->estimate_mm;
    report.uniform_plane_estimate_mm = choice->uniform_estimate_mm;
  }
  report.input_volume = input_report.tet_volume;

  auto layered_or = layerSlabs(input, *model, *grouping, options, cache);
  if (!layered_or) return layered_or.status();
  LayeredSlabs* layered = &*layered_or;
  const double start_scale = hints ? hints->start_scale : 0;
  const double start_ratio = hints ? hints->start_ratio : 0;
  if (hints) hints->layered_planes = layered->kept_planes;
  if (const StatusOr<LayeredLevel>* done =
          cache.level(layered->kept_planes, start_scale, start_ratio)) {
    if (options.trace) options.trace("the same slabs as an earlier build: its level again");
    return *done;
  }
  size_t layered_tets = 0;
  for (const auto& slab : layered->slabs) layered_tets += slab->tetCount();
  if (layered_tets == 0)
    return Status(StatusCode::kUnreachable,
                  "rate " + fmt("%g", options.rate) + " needs " +
                      fmt("%.0f", grouping->target_tets) + " tets of the input's " +
                      std::to_string(input.tetCount()) + ", but on " +
                      std::to_string(grouping->slabs) + " slabs" +
                      (extra_slabs > 0 ? std::string()
                                       : " of " + std::to_string(grouping->layers_per_slab) +
                                             " layers") +
                      " every part of the input touches one kept plane of its slab only "
                      "and is dropped");
  report.slab_splits = layered->splits;
  report.plane_shifts = layered->shifts;
  report.kept_planes = layered->kept_planes;
  report.layers = layered->slabs.size();

  if (options.trace)
    options.trace("layering: " + std::to_string(layered->slabs.size()) + " slabs (" +
                  std::to_string(layered->splits) + " splits); intermediate vertices: " +
                  std::to_string(layered->stats.dropped_parts) + " lobe ends dropped, " +
                  std::to_string(layered->stats.carved_stars) + " stars carved, " +
                  std::to_string(layered->stats.filled_tets) + " concavities filled");
  auto sections = cache.sections(input, *model, layered->kept_planes);
  if (!sections) return sections.status();

  // Budget search on the length scale s.
  const double target = grouping->target_tets;
  const double lo_ok = target * (1.0 - options.budget_tolerance);
  const double hi_ok = target * (1.0 + options.budget_tolerance);
  double diag = 0;
  for (int a = 0; a < 3; ++a)
    diag += (input_report.bbox_max[a] - input_report.bbox_min[a]) *
            (input_report.bbox_max[a] - input_report.bbox_min[a]);
  diag = std::sqrt(diag);
  double scale = options.fixed_scale;
  if (scale <= 0 && start_scale > 0) scale = start_scale;
  if (scale <= 0) {
    const double per_slab = target / double(std::max<size_t>(1, layered->slabs.size()));
    const double area = meanSectionArea(*sections);
    scale = std::sqrt(std::max(area, 1e-12) / std::max(1.0, 0.1 * per_slab));
    scale = std::clamp(scale, diag * 1e-4, diag);
  }
  // One budget search on the scale at a fixed tolerance ratio. A valid level within the budget
  // ends it. An attempt that fails (a local step reports an internal inconsistency, or the
  // level is not valid) is retried at a slightly different scale; the level kept is always one
  // that passed checkTetMesh.
  size_t planes_dropped = 0;
  struct Search {
    std::optional<Attempt> best;  // closest count among valid levels
    std::optional<MeshReport> best_report;
    bool accepted = false;
    int steps = 0, failures = 0;
    int part_failures = 0;  // of the failures, valid levels that lost or split a part
    std::string first_failure;
    size_t planes_dropped = 0;
  };
  bool search_fills = false;  // the search runs without fillPlaneNotches (see below)
  auto search = [&](double ratio, double scale, int max_steps, LayeredSlabs& slabs) {
    Search out;
    double best_miss = INFINITY;
    double s_lo = 0, s_hi = 0;  // s_lo: too many tets; s_hi: too few
    double c_lo = 0, c_hi = 0;  // their counts
    double last_scale = 0, last_count = 0;  // the last valid level of this search
    int& steps = out.steps;
    int& failures = out.failures;
    std::string last_failure;
    int repeats = 0;
    double floor_scale = 0, floor_count = 0;  // the coarsest valid level above the budget
    double ceiling_scale = 0, ceiling_count = 0;  // the finest valid level below it
    while (steps < max_steps) {
      ++steps;
      size_t failed_plane = SIZE_MAX;
      // On the lattice, the core grid is too: its spacing a multiple of the lattice unit.
      if (lattice_unit > 0)
        scale = std::max(lattice_unit, std::round(scale / lattice_unit) * lattice_unit);
      auto attempt = buildLevel(input, slabs, *sections, scale, options, target, input.tetCount(),
                                label, ratio, &failed_plane, search_fills, &cache.fills());
      detail::releaseFreedMemory();
      if (!attempt && failed_plane != SIZE_MAX &&
          int(planes_dropped + out.planes_dropped) < options.max_plane_drops) {
        // The fallback: drop that kept plane (rebuild its two slabs as one) and try again at
        // the same scale. A dropped plane stays dropped for the rest of the search.
        LayeredSlabs merged = slabs;
        Status dropped = dropKeptPlane(input, *model, failed_plane, options, cache, merged);
        if (options.trace)
          options.trace("try " + std::to_string(steps) + ": core spacing " +
                        fmt("%.6g", scale) + " mm: " + attempt.status().message() +
                        (dropped.isOk() ? "; plane " + std::to_string(failed_plane) + " dropped"
                                        : "; the plane cannot be dropped: " + dropped.message()));
        if (dropped.isOk()) {
          slabs = std::move(merged);
          ++out.planes_dropped;
          --steps;
          // The best level so far was built on other slabs; keep it (it is valid).
          continue;
        }
      }
      std::string failure;
      bool empty_level = false;
      std::optional<MeshReport> checked;
      const size_t attempt_tets = attempt ? attempt->mesh.tetCount() : 0;
      if (!attempt) {
        failure = attempt.status().message();
      } else if (attempt->mesh.tetCount() == 0) {
        // Every part vanished (each too small for the rate): not a level of the input, and
        // a finer scale keeps more.
        ++out.part_failures;
        failure = "the level has no tets (every part of the input vanished)";
        empty_level = true;
        s_hi = scale;
        c_hi = 0;
      } else {
        const double count = double(attempt->mesh.tetCount());
        const double miss = std::abs(count - target) / target;
        const bool in_budget = count >= lo_ok && count <= hi_ok;
        if (in_budget || miss < best_miss || options.fixed_scale > 0) {
          checked = checkTetMesh(attempt->mesh, levelCheck(options));
          if (checked->valid() && (checked->components != input_report.components ||
                                   checked->boundary_components != input_report.boundary_components)) {
            // Valid, but not the input's parts (one vanished or split): not a level of it.
            ++out.part_failures;
            failure = "the level has " + std::to_string(checked->components) + " parts and " +
                      std::to_string(checked->boundary_components) + " boundary shells, the input " +
                      std::to_string(input_report.components) + " and " +
                      std::to_string(input_report.boundary_components);
            if (options.on_invalid_level) options.on_invalid_level(attempt->mesh, *checked);
          } else if (!checked->valid()) {
            const auto problems = checked->problems();
            failure = "the level is not valid: " +
                      (problems.empty() ? std::string("?") : problems.front());
            if (options.on_invalid_level) options.on_invalid_level(attempt->mesh, *checked);
            // Where: the first vertex named, so that a report can be followed to the spot.
            uint64_t where = UINT64_MAX;
            if (!checked->non_manifold_edges.first.empty())
              where = checked->non_manifold_edges.first.front() >> 32;
            else if (!checked->non_manifold_vertices.first.empty())
              where = checked->non_manifold_vertices.first.front();
            if (where < attempt->mesh.vertexCount()) {
              const auto p = attempt->mesh.position(size_t(where));
              failure += " at (" + fmt("%.6g", p[0]) + ", " + fmt("%.6g", p[1]) + ", " +
                         fmt("%.6g", p[2]) + ")";
            }
          }
        }
        if (failure.empty()) {
          if (checked && miss < best_miss) {
            best_miss = miss;
            out.best = std::move(*attempt);
            out.best_report = std::move(checked);
            heldLevel(*out.best);
          }
          if (in_budget || options.fixed_scale > 0) {
            out.accepted = true;
            break;
          }
          // A search ended by the count's plateau (below): where and why.
          auto traceStop = [&](double reference, const char* why) {
            if (options.trace)
              options.trace("try " + std::to_string(steps) + ": core spacing " +
                            fmt("%.6g", scale) + " mm: " + std::to_string(attempt_tets) +
                            " tets, as at " + fmt("%.6g", reference) + " mm: " + why);
          };
          if (count > hi_ok) {
            // A much coarser core that leaves the count where it was: the count is at its floor
            // for these slabs and this tolerance (the contours and rings hold the tets, not the
            // core), and coarser cores cannot reach the budget.
            // (The reduced search's steps are smaller: 10 % coarser is much coarser there.)
            if (floor_scale > 0 && scale >= (reduced ? 1.1 : 1.5) * floor_scale &&
                count >= 0.99 * floor_count) {
              traceStop(floor_scale, "the count's floor");
              break;
            }
            if (floor_scale == 0 || scale > floor_scale) {
              floor_scale = scale;
              floor_count = count;
            }
            s_lo = scale;
            c_lo = count;
          } else {
            // Likewise a much finer core that adds no tets (no core cell fits the parts): finer
            // ones only cost more. (Two steps of the search, as a core may start to fit.)
            // The reference is the coarsest level of the plateau (the count within 1 %).
            if (ceiling_scale > 0 && scale < ceiling_scale && count <= 1.01 * ceiling_count) {
              if (scale <= ceiling_scale / 2.5) {
                traceStop(ceiling_scale, "a finer core adds no tets");
                break;
              }
            } else if (ceiling_scale == 0 || scale < ceiling_scale) {
              ceiling_scale = scale;
              ceiling_count = count;
            }
            s_hi = scale;
            c_hi = count;
          }
        }
      }
      if (options.trace) {
        options.trace("try " + std::to_string(steps) + ": core spacing " + fmt("%.6g", scale) +
                      " mm: " +
                      (!failure.empty() ? "failed: " + failure
                                        : std::to_string(attempt_tets) + " tets (target " +
                                              fmt("%.0f", target) + ")"));
      }
      double next;
      if (!failure.empty()) {
        ++failures;
        if (out.first_failure.empty())
          out.first_failure = "core spacing " + fmt("%.6g", scale) + " mm: " + failure;
        // The same failure at several scales in a row does not depend on the scale (a part
        // lost in the layering, one defect of a plane): stepping aside again cannot help.
        // (An empty level is the exception: a finer scale keeps more.)
        repeats = failure == last_failure && !empty_level ? repeats + 1 : 0;
        last_failure = failure;
        if (repeats + 1 >= options.max_repeated_failures) break;
      } else {
        repeats = 0;
        last_failure.clear();
      }
      if (!failure.empty() && !empty_level) {
        // Step aside a little, alternating up and down.
        next = scale * (failures % 2 ? 1.0 + 0.013 * failures : 1.0 / (1.0 + 0.013 * failures));
      } else if (reduced && !empty_level) {
        next = modelScale(scale, double(attempt_tets), s_lo, c_lo, s_hi, c_hi, last_scale,
                          last_count, target);
      } else if (s_lo > 0 && s_hi > 0) {
        next = std::sqrt(s_lo * s_hi);
      } else if (s_lo > 0) {
        next = scale * 1.6;
      } else {
        next = scale / 1.6;
      }
      if (failure.empty() && !empty_level) {
        last_scale = scale;
        last_count = double(attempt_tets);
      }
      if (next > 4 * diag || next < diag * 1e-5) break;
      // Bracketed within 1 %: the count jumps there (a ring fills or falls back); the other
      // knob (the tolerance ratio) is the caller's next move.
      if ((failure.empty() || empty_level) && s_lo > 0 && s_hi > 0 && s_hi / s_lo < 1.01) break;
      scale = next;
    }
    return out;
  };
  const int max_steps = options.fixed_scale > 0 ? 4 : std::max(1, options.max_search_steps);
  // A level built again on other planes starts at the last level's scale and contour tolerance
  // ratio (the ratio one of the finer tolerances below reached, `rungs` of them). When that
  // meets the budget, the finer tolerances go on from there: the coarser ones were met by the
  // last level, on slabs that these mostly share. Otherwise the search starts over.
  // Reduced (and searching): the first search is at the first finer tolerance already (half the
  // ratio), as that is where the full search's first refinement takes it anyway, and a coarser
  // contour makes the two sides of a shared plane differ more (the liver at 2 x 2 x 2, 90 %:
  // 1.3 M conformity flips at ratio 0.5 against 0.15 M at 0.25, at about the same core).
  const double base_ratio =
      reduced && options.fixed_scale <= 0 ? 0.5 * options.tolerance_ratio : options.tolerance_ratio;
  double ratio = base_ratio;
  int rungs = 0;  // the finer tolerances passed over
  Search hinted;
  if (start_ratio > 0 && options.fixed_scale <= 0 && start_ratio < options.tolerance_ratio) {
    const double halvings = std::log2(options.tolerance_ratio / start_ratio);
    const int k = int(std::lround(halvings));
    if (k >= 1 && k <= options.tolerance_refinements && std::abs(halvings - k) < 1e-9) {
      const double hint = std::ldexp(options.tolerance_ratio, -k);  // exactly that rung
      LayeredSlabs slabs = *layered;
      hinted = search(hint, scale, options.refinement_steps, slabs);
      if (options.trace)
        options.trace("tolerance ratio " + fmt("%g", hint) + " (the last level's): " +
                      (hinted.accepted ? "within the budget" : "not within the budget"));
      if (hinted.accepted) {
        *layered = std::move(slabs);
        ratio = hint;
        rungs = k;
      }
    }
  }
  Search found =
      hinted.accepted ? std::move(hinted) : search(base_ratio, scale, max_steps, *layered);
  planes_dropped += found.planes_dropped;
  int steps = found.steps, failures = found.failures, part_failures = found.part_failures;
  if (rungs == 0) {  // a hinted search that missed: its tries count too
    steps += hinted.steps;
    failures += hinted.failures;
    part_failures += hinted.part_failures;
  }
  // The count is not monotone in the scale (a slab's ring may fill or fall back): when the
  // search ends between two counts on either side of the budget, the other knob, the contour
  // tolerance, is moved (finer: more tets at a scale; coarser: fewer), each with its own search.
  auto missOf = [&](const Search& x) {
    return x.best ? std::abs(double(levelTets(*x.best)) - target) : INFINITY;
  };
  for (double factor : {0.5, 2.0, 0.25}) {
    if (found.accepted || options.fixed_scale > 0) break;
    LayeredSlabs slabs = *layered;
    const double start = found.best ? found.best->scale : scale;
    Search other = search(base_ratio * factor, start, options.refinement_steps, slabs);
    steps += other.steps;
    failures += other.failures;
    part_failures += other.part_failures;
    if (options.trace)
      options.trace("tolerance ratio " + fmt("%g", base_ratio * factor) + ": " +
                    (other.accepted ? "within the budget" : "not within the budget"));
    if (!other.accepted && !(missOf(other) < missOf(found))) continue;
    if (found.first_failure.empty()) found.first_failure = other.first_failure;
    other.first_failure = found.first_failure;
    planes_dropped += other.planes_dropped;
    found = std::move(other);
    *layered = std::move(slabs);
    ratio = base_ratio * factor;
  }
  // Then a finer contour tolerance, while the budget is still met: the core's resolution does
  // not change the boundary, the tolerance does. Each search starts from the scale found (the
  // coarsening brings the extra tets down to the budget; the search moves to coarser cores when
  // it cannot).
  // Reduced: one at most (each is a search of its own), and none below a quarter of the
  // estimated worst slab error, which a finer contour cannot bring down.
  const double rung_floor = reduced ? 0.25 * report.plane_estimate_mm : 0.0;
  const int last_rung =
      reduced ? std::min(options.tolerance_refinements, rungs + 1) : options.tolerance_refinements;
  for (int k = rungs; k < last_rung && found.accepted && options.fixed_scale <= 0; ++k) {
    if (found.best->tolerance <= rung_floor) {
      if (options.trace)
        options.trace("contour tolerance " + fmt("%.4g", found.best->tolerance) +
                      " mm: within a quarter of the estimated worst slab error (" +
                      fmt("%.4g", report.plane_estimate_mm) + " mm), no finer one (reduced)");
      break;
    }
    ratio *= 0.5;
    LayeredSlabs slabs = *layered;
    Search finer = search(ratio, found.best->scale, options.refinement_steps, slabs);
    steps += finer.steps;
    failures += finer.failures;
    part_failures += finer.part_failures;
    if (!finer.accepted) break;
    if (finer.best->tolerance >= found.best->tolerance) continue;
    if (options.trace)
      options.trace("tolerance ratio " + fmt("%g", ratio) + ": contour tolerance " +
                    fmt("%.4g", finer.best->tolerance) + " mm (was " +
                    fmt("%.4g", found.best->tolerance) + ")");
    found.best = std::move(finer.best);
    found.best_report = std::move(finer.best_report);
    planes_dropped += finer.planes_dropped;
    *layered = std::move(slabs);
  }
  std::optional<Attempt>& best = found.best;
  std::optional<MeshReport>& best_report = found.best_report;
  const bool accepted = found.accepted;
  const std::string& first_failure = found.first_failure;
  report.search_steps = steps;
  if (!best) {
    // Every level built was valid but lost or split a part (a part too small for the rate):
    // the rate is out of reach, not a failure of ours.
    const bool only_parts = failures > 0 && part_failures == failures;
    if (only_parts)
      return Status(StatusCode::kUnreachable,
                    "rate " + fmt("%g", options.rate) + " needs " + fmt("%.0f", target) +
                        " tets of the input's " + std::to_string(input.tetCount()) +
                        ", but each of the " + std::to_string(steps) +
                        " levels built lost or split a part of the input (a part too small for "
                        "the rate); first at " + first_failure);
    return Status(failures ? StatusCode::kInternal : StatusCode::kUnreachable,
                  "rate " + fmt("%g", options.rate) + ": no valid level in " +
                      std::to_string(steps) + " tries" +
                      (first_failure.empty() ? std::string() : "; first failure at " + first_failure));
  }
  Attempt& chosen = *best;
  if (!accepted)
    return Status(StatusCode::kUnreachable,
                  "rate " + fmt("%g", options.rate) + " needs " + fmt("%.0f", target) +
                      " tets (within " + fmt("%g", 100 * options.budget_tolerance) +
                      " %) of the input's " + std::to_string(input.tetCount()) +
                      "; the closest valid level reached had " + std::to_string(levelTets(chosen)) +
                      " tets (core spacing " + fmt("%.4g", chosen.scale) + " mm, " +
                      std::to_string(steps) + " tries" +
                      (failures ? ", " + std::to_string(failures) + " failed: " + first_failure
                                : std::string()) +
                      ")");
  // The chosen level again with the carved triangles given back where the other slab covers
  // them (fillPlaneNotches); kept when it is valid, within the budget and closer. (The search
  // runs without: the fills move the count, and the count's jumps would steer the search.)
  SurfaceDistanceOptions distance;
  distance.sample_spacing = options.distance_spacing;
  distance.threads = options.threads;
  std::optional<SurfaceDistance> measured;
  if (options.fill_plane_notches && options.fixed_scale <= 0 && !reduced) {
    // A short search with the fills, from the chosen scale and tolerance.
    search_fills = true;
    LayeredSlabs slabs = *layered;
    Search filled = search(chosen.tolerance / chosen.scale, chosen.scale,
                           options.refinement_steps, slabs);
    search_fills = false;
    steps += filled.steps;
    report.search_steps = steps;
    if (filled.accepted && filled.best->pinch.notches_filled > 0) {
      TETLOD_RETURN_IF_ERROR(levelMesh(*filled.best, label));
      TETLOD_RETURN_IF_ERROR(levelMesh(chosen, label));
      const SurfaceDistance with =
          surfaceDistance(prep.original_surface, boundarySurface(filled.best->mesh), distance);
      const SurfaceDistance without =
          surfaceDistance(prep.original_surface, boundarySurface(chosen.mesh), distance);
      if (options.trace)
        options.trace("carved triangles given back: " +
                      std::to_string(filled.best->pinch.notches_filled) + ", " +
                      std::to_string(filled.best->mesh.tetCount()) + " tets, Hausdorff " +
                      fmt("%.4g", with.hausdorff) + " mm (without " +
                      fmt("%.4g", without.hausdorff) + " mm)");
      if (with.hausdorff < without.hausdorff) {
        chosen = std::move(*filled.best);
        best_report = std::move(filled.best_report);
        heldLevel(chosen);
        planes_dropped += filled.planes_dropped;
        *layered = std::move(slabs);
        measured = with;
      } else {
        measured = without;
      }
    } else if (options.trace) {
      options.trace("carved triangles given back: no level within the budget with them");
    }
  }
  // The sliver rounds on the chosen level (sliverRounds). The plane edge splits give back the
  // tets the collapses take, so the count the search found stays (within the flips' few); kept
  // when the level is still valid with the input's parts and within the budget.
  if (options.sliver_collapse_deg > 0 && !chosen.slabs.empty()) {
    std::vector<SlabMesh> slabs;
    TETLOD_RETURN_IF_ERROR(unpackSlabs(chosen.slabs, &slabs));
    heldLevel(chosen);  // assembled again below when the rounds are not kept
    Attempt rounds;
    const double contour_tolerance =
        chosen.contours_movable ? options.sliver_contour_ratio * chosen.tolerance : 0.0;
    TETLOD_RETURN_IF_ERROR(sliverRounds(slabs, contour_tolerance, options, rounds));
    detail::releaseFreedMemory();
    if (rounds.sliver_rounds > 0) {
      TetMesh improved = assembleLevel(slabs, label);
      MeshReport check = checkTetMesh(improved, levelCheck(options));
      const double count = double(improved.tetCount());
      const bool same_parts = check.components == input_report.components &&
                              check.boundary_components == input_report.boundary_components;
      // Within the budget; at a fixed scale (whose level may miss it), within 1 % of the count.
      const double was = double(levelTets(chosen));
      const bool on_budget = options.fixed_scale > 0 ? std::abs(count - was) <= 0.01 * was
                                                     : count >= lo_ok && count <= hi_ok;
      if (check.valid() && same_parts && on_budget) {
        if (options.trace)
          options.trace("sliver rounds: tets below 5 deg " +
                        std::to_string(best_report->tets_below[1]) + " -> " +
                        std::to_string(check.tets_below[1]) + ", min dihedral " +
                        fmt("%.3g", best_report->dihedral_min) + " -> " +
                        fmt("%.3g", check.dihedral_min) + " deg");
        chosen.mesh = std::move(improved);
        TETLOD_RETURN_IF_ERROR(packSlabs(slabs, &chosen.slabs));
        chosen.sliver_collapses = rounds.sliver_collapses;
        chosen.refinement = rounds.refinement;
        chosen.sliver_rounds = rounds.sliver_rounds;
        chosen.quality.flips23 += rounds.quality.flips23;
        chosen.quality.flips32 += rounds.quality.flips32;
        chosen.quality.edge_removals += rounds.quality.edge_removals;
        chosen.plane_quality.flips += rounds.plane_quality.flips;
        best_report = std::move(check);
        // Contour moves change the boundary: measure it again.
        if (rounds.sliver_collapses.removed_contour > 0) measured.reset();
      } else {
        std::string why;
        if (!check.valid()) {
          const auto problems = check.problems();
          why = "the level failed the checker (" +
                (problems.empty() ? std::string("?") : problems.front()) + ")";
        } else if (!same_parts) {
          why = "the level lost or split a part";
        } else {
          why = "the count went from " + std::to_string(size_t(was)) + " to " +
                std::to_string(size_t(count)) +
                (options.fixed_scale > 0 ? " (more than 1 %)" : " (out of the budget)");
        }
        report.fallbacks.push_back({"sliver rounds undone: " + why, 1});
      }
    }
  }
  TETLOD_RETURN_IF_ERROR(levelMesh(chosen, label));
  const MeshReport& level_report = *best_report;
  report.failed_attempts = size_t(failures);
  report.valid = true;
  report.vertices = chosen.mesh.vertexCount();
  report.tets = chosen.mesh.tetCount();
  report.achieved_rate = 1.0 - double(report.tets) / double(report.input_tets);
  report.volume = level_report.tet_volume;
  report.volume_error =
      report.input_volume > 0 ? (report.volume - report.input_volume) / report.input_volume : 0;
  report.distance = measured ? *measured
                             : surfaceDistance(prep.original_surface,
                                               boundarySurface(chosen.mesh), distance);
  report.hausdorff_mm = report.distance.hausdorff;
  report.hausdorff_percent = diag > 0 ? 100.0 * report.hausdorff_mm / diag : 0;
  report.dihedral_min = level_report.dihedral_min;
  report.dihedral_median = level_report.dihedral_median;
  report.tets_below = level_report.tets_below;
  report.scale = chosen.scale;
  report.tolerance = chosen.tolerance;
  report.build_seconds = chosen.seconds;
  report.build_times = chosen.times;
  report.surface = layered->stats;
  report.planes_dropped = planes_dropped;
  report.kept_planes = layered->kept_planes;
  report.layers = layered->slabs.size();
  addStats(report.surface, chosen.surface);
  report.thinning = chosen.thinning;
  report.fill = chosen.fill;
  report.conformity = chosen.conformity;
  report.coarsening = chosen.coarsening;
  report.coarsening_goal = chosen.coarsening_goal;
  report.coarsening_rounds = chosen.coarsening_rounds;
  report.sliver_collapses = chosen.sliver_collapses;
  report.refinement = chosen.refinement;
  report.sliver_rounds = chosen.sliver_rounds;
  report.quality_flips23 = chosen.quality.flips23;
  report.quality_flips32 = chosen.quality.flips32;
  report.quality_edge_removals = chosen.quality.edge_removals;
  report.quality_plane_flips = chosen.plane_quality.flips;
  report.quality_min_before = chosen.quality.min_dihedral_before;
  auto fallback = [&](const std::string& what, size_t n) {
    if (n) report.fallbacks.push_back({what, n});
  };
  fallback("kept plane moved: a slab could not be layered up to it (moved by at most " +
               std::to_string(options.max_plane_shift) + " layers)",
           report.plane_shifts);
  fallback("pinched shared-plane vertex: a notch of one slab's cap filled with " +
               std::to_string(chosen.pinch.tets_added) + " tets",
           chosen.pinch.repaired);
  fallback("carved kept-plane triangle given back: the other slab covers it (" +
               fmt("%.4g", chosen.pinch.notch_area_mm2) + " mm^2, " +
               std::to_string(chosen.pinch.notch_tets) + " tets)",
           chosen.pinch.notches_filled);
  fallback("slab split: its intermediate vertices could not all be removed (nor the slab built "
           "from its sections)",
           report.slab_splits);
  fallback("kept plane dropped: its two slabs could not be made to conform there (rebuilt as one)",
           report.planes_dropped);
  fallback("lobe end dropped: a slab part touching one kept plane only",
           report.surface.dropped_parts + report.surface.sections.dropped_parts);
  {
    const SectionSlabStats& sec = report.surface.sections;
    std::string why = "slab built from its two sections";
    if (options.layering != SlabLayering::kSections) {
      why += ": the collapses could not remove its intermediate vertices";
      if (options.sections_first_tets > 0)
        why += ", or it has more than " + std::to_string(options.sections_first_tets) +
               " input tets (sections first)";
    }
    fallback(why + " (" + fmt("%.4g", sec.lost_area) + " mm^2 of kept-plane region lost, " +
                 fmt("%.4g", sec.gained_area) + " mm^2 gained, in " +
                 std::to_string(sec.lost_triangles + sec.gained_triangles) + " ring triangles; " +
                 std::to_string(sec.ears) + " ring ears closed by a tet)",
             sec.slabs);
  }
  fallback("contour vertex kept: its collapse was refused", report.surface.contour_kept);
  fallback("stuck intermediate vertex: its star carved (" +
               fmt("%.4g", report.surface.carved_bottom_area + report.surface.carved_top_area) +
               " mm^2 of kept-plane region lost)",
           report.surface.carved_stars);
  fallback("stuck intermediate vertex: a concavity filled with a tet", report.surface.filled_tets);
  fallback("budget search attempt failed and was retried at another scale (first: " +
               first_failure + ")",
           report.failed_attempts);
  fallback(
      "ring swept from another start along its band: no order of moves worked from its "
      "first unit",
      report.fill.moved_start_rings);
  fallback(
      "core pieces joined by corridors of arrises: the largest piece's ring could not reach "
      "the component's other lobes (" +
          std::to_string(report.fill.bridged_pieces) + " pieces joined)",
      report.fill.bridged_cores);
  for (const auto& [reason, n] : report.fill.fallbacks)
    fallback("component kept for the fallback coarsening: " + reason, n);
  level.mesh = std::move(chosen.mesh);
  report.seconds = nowSeconds() - t_start;
  return level;
}

}  // namespace

namespace {

// The level on L_S + extra slabs (simplifyLayered): the variants of the planes in order, the
// plane choice refined from measurements. `shared` carries the slab error table (raised by the
// measurements) from one call to the next.
StatusOr<LayeredLevel> levelOnSlabCount(const TetMesh& input, const LayeredSimplifyOptions& options,
                                        size_t extra, LayeringCache& cache, PlaneHints& shared) {
  const double t_start = nowSeconds();
  // The first level within the budget of: the chosen planes (or every M-th plane), stuck slabs
  // split; then, when the budget is missed, the same with stuck slabs first trying a moved top
  // plane (the slab count stays, the planes move away from the choice); then every M-th plane,
  // split and moved. A slab that cannot be layered is split, and each split adds a slab.
  struct Variant {
    bool adaptive;
    int shift;
    const char* what;
  };
  std::vector<Variant> variants;
  const int shift = std::max(0, options.max_plane_shift);
  const char* base = options.adaptive_planes ? "the chosen planes" : "every M-th plane";
  variants.push_back({options.adaptive_planes, 0, base});
  if (shift > 0)
    variants.push_back({options.adaptive_planes, shift,
                        options.adaptive_planes ? "the chosen planes, moved where a slab could not be layered"
                                                : "every M-th plane, moved where a slab could not be layered"});
  // Extra slabs (adaptive planes only) have no every-M-th variants: M-th planes are L_S's.
  if (options.adaptive_planes && extra == 0) {
    variants.push_back({false, 0, "every M-th plane"});
    if (shift > 0)
      variants.push_back({false, shift, "every M-th plane, moved where a slab could not be layered"});
  }
  // The first variant's level is kept when it meets the budget; otherwise every other variant
  // is built and the one closest to the input (Hausdorff distance) among those meeting the
  // budget is kept.
  std::string missed, failed_variants;
  std::optional<Status> internal;   // the first variant that failed otherwise than kUnreachable
  bool first_failed_check = false;  // that variant was the first
  auto build = [&](const LayeredSimplifyOptions& o, PlaneHints& hints) {
    const double start_scale = hints.start_scale, start_ratio = hints.start_ratio;
    hints.layered_planes.clear();
    StatusOr<LayeredLevel> level = simplifyOnPlanes(input, o, cache, &hints);
    if (!hints.layered_planes.empty())
      cache.keepLevel(hints.layered_planes, start_scale, start_ratio, level);
    if (hints.table) {
      shared.table = hints.table;
      shared.plane_z = hints.plane_z;
    }
    return level;
  };
  std::optional<LayeredLevel> best;
  size_t best_variant = 0;
  for (size_t i = 0; i < variants.size(); ++i) {
    LayeredSimplifyOptions o = options;
    o.adaptive_planes = variants[i].adaptive;
    o.max_plane_shift = variants[i].shift;
    PlaneHints hints;
    hints.table = shared.table;
    hints.plane_z = shared.plane_z;
    hints.extra_slabs = extra;
    hints.start_scale = shared.start_scale;
    hints.start_ratio = shared.start_ratio;
    auto level = build(o, hints);
    if (level && i == 0) {
      if (!level->report.adaptive_planes) return level;
      std::vector<size_t> level_planes = hints.chosen_planes;
      // Few slabs: the planes of the other objective too, and the closer level.
      if (hints.slabs <= options.both_objectives_max_slabs) {
        LayeredSimplifyOptions other_options = o;
        other_options.plane_choice.objective =
            o.plane_choice.objective == PlaneObjective::kWorstSlab ? PlaneObjective::kSlabSum
                                                                   : PlaneObjective::kWorstSlab;
        startFrom(*level, hints);
        auto other = build(other_options, hints);
        if (options.trace && other)
          options.trace("planes of the other objective: " + std::to_string(other->report.tets) +
                        " tets, Hausdorff " + fmt("%.4g", other->report.hausdorff_mm) + " mm");
        if (other && other->report.hausdorff_mm < level->report.hausdorff_mm) {
          level = std::move(other);
          level_planes = hints.chosen_planes;
        }
      }
      // The estimate against the measurement: raise the chosen slabs' entries to the distances
      // measured in them, choose again, rebuild while a choice promises a closer level.
      std::vector<std::vector<size_t>> tried{level_planes};
      size_t rebuilds = 0;
      bool refined = false;
      SlabErrorTable& table = *hints.table;
      // 0.25 % of the diagonal, coarser when that would exceed ~2^17 samples a side.
      const SurfaceDistance& measure = level->report.distance;
      const double spacing = std::max(
          0.0025 * measure.diagonal,
          measure.spacing * std::sqrt(double(std::max(measure.samples_a, measure.samples_b)) /
                                      131072.0));
      // Each level built teaches the table its slabs' distances, the kept one or not.
      const LayeredLevel* last = &*level;
      std::vector<size_t> last_planes = level_planes;
      std::optional<LayeredLevel> farther;
      auto prepared = cache.prepared(input);  // made by the build above
      if (!prepared) return prepared.status();
      const TriangleMesh& input_surface = (*prepared)->original_surface;
      for (int r = 0; r < options.plane_refinements; ++r) {
        const std::vector<double> measured =
            slabDistances(input_surface, last->mesh, hints.plane_z, last_planes, spacing);
        for (size_t k = 0; k < measured.size(); ++k) {
          const size_t a = last_planes[k], b = last_planes[k + 1];
          if (b - a > table.span) continue;
          double& e = table.errors[a * table.span + (b - a - 1)];
          e = std::max(e, measured[k]);
        }
        if (options.trace) {
          std::string text = "measured slab distances:";
          for (size_t k = 0; k < measured.size(); ++k)
            text += " " + std::to_string(last_planes[k]) + ".." + std::to_string(last_planes[k + 1]) +
                    " " + fmt("%.2f", measured[k]) + " (est " +
                    fmt("%.2f", table.error(last_planes[k], last_planes[k + 1])) + ")";
          options.trace(text);
        }
        auto again = chooseKeptPlanes(table, hints.slabs, hints.uniform, o.plane_choice.objective);
        if (!again) break;
        if (std::find(tried.begin(), tried.end(), again->kept_planes) != tried.end()) break;
        if (!(again->estimate_mm < 0.99 * level->report.hausdorff_mm)) break;
        tried.push_back(again->kept_planes);
        ++rebuilds;
        startFrom(*level, hints);
        auto rebuilt = build(o, hints);
        if (options.trace)
          options.trace("planes chosen again with measured slab errors (estimate " +
                        fmt("%.4g", again->estimate_mm) + " mm): " +
                        (rebuilt ? std::to_string(rebuilt->report.tets) + " tets, Hausdorff " +
                                       fmt("%.4g", rebuilt->report.hausdorff_mm) + " mm"
                                 : rebuilt.status().message()));
        if (!rebuilt) {
          // The level in hand is valid; a rebuild that fails (no valid level on these planes)
          // leaves it, and the report says so.
          if (rebuilt.status().code() != StatusCode::kUnreachable)
            level->report.fallbacks.push_back(
                {"planes chosen again: the rebuild failed, the level before kept (" +
                     rebuilt.status().message() + ")",
                 1});
          break;
        }
        if (rebuilt->report.hausdorff_mm < level->report.hausdorff_mm) {
          level = std::move(rebuilt);
          level_planes = hints.chosen_planes;
          last = &*level;
          refined = true;
        } else {
          farther = std::move(*rebuilt);
          last = &*farther;
        }
        last_planes = hints.chosen_planes;
      }
      shared.table = hints.table;
      level->report.plane_rebuilds = rebuilds;
      level->report.planes_refined = refined;
      level->report.seconds = nowSeconds() - t_start;
      return level;
    }
    if (level) {
      if (options.trace)
        options.trace(std::string("on ") + variants[i].what + ": " +
                      std::to_string(level->report.tets) + " tets, Hausdorff " +
                      fmt("%.4g", level->report.hausdorff_mm) + " mm");
      if (!best || level->report.hausdorff_mm < best->report.hausdorff_mm) {
        best = std::move(*level);
        best_variant = i;
      }
      continue;
    }
    if (options.trace)
      options.trace(std::string("on ") + variants[i].what + ": " + level.status().message());
    // No valid level on these planes (kInternal: every level built failed the check) is not the
    // end: the other variants are built, and the first such failure is returned only when none
    // of them gives a level.
    if (level.status().code() != StatusCode::kUnreachable) {
      if (!internal) internal = level.status();
      if (i == 0) first_failed_check = true;
      failed_variants += std::string(failed_variants.empty() ? "" : "; ") + "on " +
                         variants[i].what + ": " + level.status().message();
      continue;
    }
    missed += std::string(missed.empty() ? "" : "; ") + "on " + variants[i].what + ": " +
              level.status().message();
  }
  if (!best) {
    // No level at all: out of reach when some variant says so (the failures named after it),
    // else the first failure.
    if (missed.empty()) return *internal;
    return Status(
        StatusCode::kUnreachable,
        missed + (failed_variants.empty() ? std::string() : "; no valid level " + failed_variants));
  }
  best->report.fallbacks.push_back(
      {std::string("planes: ") + (first_failed_check ? "no valid level" : "the budget was missed") +
           " on " + variants[0].what + "; built on " + variants[best_variant].what +
           " (the closest of the variants that met it)",
       1});
  if (!failed_variants.empty())
    best->report.fallbacks.push_back({"planes: no valid level " + failed_variants, 1});
  best->report.seconds = nowSeconds() - t_start;
  return std::move(*best);
}

}  // namespace

namespace {

// The volume and angles of a level whose vertices moved, from its check.
void takeMetrics(const MeshReport& check, LevelReport& report) {
  report.volume = check.tet_volume;
  report.volume_error =
      report.input_volume > 0 ? (report.volume - report.input_volume) / report.input_volume : 0;
  report.dihedral_min = check.dihedral_min;
  report.dihedral_median = check.dihedral_median;
  report.tets_below = check.tets_below;
}

// The boundary fitting of the returned level (fit_boundary): kept when the fitted level passes
// the checker and measures closer to the input.
void fitBoundary(const TetMesh& input, LayeredLevel& level, const LayeredSimplifyOptions& options) {
  LevelReport& report = level.report;
  // A level within 0.01 % of the diagonal (the boundary kept, up to rounding) has nothing to gain.
  if (!options.fit_boundary || !(report.hausdorff_percent > 0.01)) return;
  const double t0 = nowSeconds();
  // Fitted in place: only the positions change (and only when the fitting succeeds), so they
  // are what an undo needs (a copy of the level was a fifth of the fitting's peak).
  TetMesh& fitted = level.mesh;
  std::vector<float> before = fitted.positions;
  auto undo = [&] { fitted.positions = std::move(before); };
  BoundaryFittingStats stats;
  const Status status = fitLevelBoundary(input, fitted, options.fitting, &stats);
  report.fitting = stats;
  report.hausdorff_before_fit_mm = report.hausdorff_mm;
  auto done = [&](const std::string& outcome) {
    report.fit_seconds = nowSeconds() - t0;
    if (options.trace) options.trace("boundary fitting: " + outcome);
  };
  if (!status.ok()) {
    report.fallbacks.push_back({"boundary fitting not applied: " + status.message(), 1});
    return done(status.message());
  }
  if (stats.moves == 0) return done("no vertex moved");
  const MeshReport check = checkTetMesh(fitted, levelCheck(options));
  if (!check.valid()) {
    undo();
    report.fallbacks.push_back(
        {"boundary fitting undone: the fitted level failed the checker (" + check.problems().front() + ")",
         1});
    return done("the fitted level failed the checker");
  }
  SurfaceDistanceOptions distance;
  distance.sample_spacing = options.distance_spacing;
  distance.threads = options.threads;
  const SurfaceDistance measured = boundaryDistance(input, fitted, distance);
  // Closer by more than rounding (a level whose worst spot the moves cannot reach measures the
  // same up to the last digits).
  if (!(measured.hausdorff < report.hausdorff_mm * (1 - 1e-4))) {
    undo();
    report.fallbacks.push_back({"boundary fitting undone: the fitted level was not closer (" +
                                    fmt("%.4g", measured.hausdorff) + " mm)",
                                1});
    return done("not closer (" + fmt("%.4g", measured.hausdorff) + " mm)");
  }
  report.boundary_fitted = true;
  report.hausdorff_percent *= measured.hausdorff / report.hausdorff_mm;
  report.distance = measured;
  report.hausdorff_mm = measured.hausdorff;
  takeMetrics(check, report);
  done(std::to_string(stats.vertices_moved) + " vertices moved, Hausdorff " +
       fmt("%.4g", report.hausdorff_before_fit_mm) + " -> " + fmt("%.4g", report.hausdorff_mm) +
       " mm");
}

// The sliver smoothing of the returned level (smooth_slivers): kept when the level passes the
// checker. The boundary does not change, so the distances stay as measured.
void smoothSlivers(LayeredLevel& level, const LayeredSimplifyOptions& options) {
  LevelReport& report = level.report;
  if (!options.smooth_slivers) return;
  // In place, as the fitting: the positions are kept for an undo.
  TetMesh& smoothed = level.mesh;
  std::vector<float> before = smoothed.positions;
  SliverSmoothingStats stats;
  const Status status = smoothLevelSlivers(smoothed, options.slivers, &stats);
  report.slivers = stats;
  if (!status.ok()) {
    report.fallbacks.push_back({"sliver smoothing not applied: " + status.message(), 1});
    return;
  }
  if (stats.moves == 0) return;
  const MeshReport check = checkTetMesh(smoothed, levelCheck(options));
  if (!check.valid()) {
    smoothed.positions = std::move(before);
    report.fallbacks.push_back(
        {"sliver smoothing undone: the smoothed level failed the checker (" +
             check.problems().front() + ")",
         1});
    return;
  }
  report.slivers_smoothed = true;
  takeMetrics(check, report);
  if (options.trace)
    options.trace("sliver smoothing: " + std::to_string(stats.slivers_before) + " -> " +
                  std::to_string(stats.slivers_after) + " tets below " +
                  fmt("%g", options.slivers.target_deg) + " deg, min " +
                  fmt("%.3g", stats.min_before_deg) + " -> " + fmt("%.3g", stats.min_after_deg));
}

// Every level of simplifyLayered before its boundary fitting.
// `cache` holds every variant's slabs, by their input layers, and levels.
StatusOr<LayeredLevel> simplifyUnfitted(const TetMesh& input,
                                        const LayeredSimplifyOptions& options,
                                        LayeringCache& cache) {
  const double t_start = nowSeconds();
  PlaneHints shared;
  auto first = levelOnSlabCount(input, options, 0, cache, shared);
  if (!options.adaptive_planes || options.extra_slabs == 0) return first;
  // More slabs than the paper's, on planes chosen the same way: the closest level within the
  // budget is kept.
  auto prepared = cache.prepared(input);
  if (!prepared) return first;
  auto grouping = groupLayers(options.rate, (*prepared)->model.tets_per_layer);
  if (!grouping) return first;
  const size_t most = std::min(options.extra_slabs, grouping->input_layers - grouping->slabs);
  if (most == 0) return first;
  std::optional<LayeredLevel> best;
  // A slab count with no valid level (kInternal: every level built on it failed the check)
  // does not end the call while another count gives one; the report names such counts.
  std::string failed_counts;
  auto noteFailure = [&](size_t extra, const Status& status) {
    failed_counts += std::string(failed_counts.empty() ? "" : "; ") + "on " +
                     std::to_string(grouping->slabs + extra) + " slabs: " + status.message();
  };
  // Each slab count's search starts where the last count's level ended.
  if (first) startFrom(*first, shared);
  if (first) {
    best = std::move(*first);
  } else if (first.status().code() != StatusCode::kUnreachable) {
    noteFailure(0, first.status());
  }
  size_t tried = 0;
  for (size_t extra = 1; extra <= most; ++extra) {
    ++tried;
    auto level = levelOnSlabCount(input, options, extra, cache, shared);
    if (level) startFrom(*level, shared);
    if (options.trace)
      options.trace("on " + std::to_string(grouping->slabs + extra) + " slabs (L_S + " +
                    std::to_string(extra) + "): " +
                    (level ? std::to_string(level->report.tets) + " tets, Hausdorff " +
                                 fmt("%.4g", level->report.hausdorff_mm) + " mm"
                           : level.status().message()));
    if (!level) {
      if (level.status().code() != StatusCode::kUnreachable) noteFailure(extra, level.status());
      continue;
    }
    if (!best || level->report.hausdorff_mm < best->report.hausdorff_mm) best = std::move(*level);
  }
  if (!best) {
    // Out of reach on the paper's slab count: that is the answer (any count that failed the
    // check named after it); a failure there is returned as it is.
    if (first.status().code() != StatusCode::kUnreachable) return first.status();
    return Status(StatusCode::kUnreachable,
                  first.status().message() + "; and on " + std::to_string(grouping->slabs + 1) +
                      (most > 1 ? " .. " + std::to_string(grouping->slabs + most) : std::string()) +
                      " slabs (extra slabs) no level was reached either" +
                      (failed_counts.empty() ? std::string() : " (" + failed_counts + ")"));
  }
  if (!failed_counts.empty())
    best->report.fallbacks.push_back({"slab counts with no valid level: " + failed_counts, 1});
  best->report.extra_slabs_tried = tried;
  best->report.seconds = nowSeconds() - t_start;
  return std::move(*best);
}

}  // namespace

namespace {

// simplifyLayered; `in_place` is `input` when the caller handed it over.
StatusOr<LayeredLevel> simplifyLayeredImpl(const TetMesh& input, TetMesh* in_place,
                                           const LayeredSimplifyOptions& asked) {
  const double t_start = nowSeconds();
  const bool reduced =
      asked.search == SearchEffort::kReduced ||
      (asked.search == SearchEffort::kAuto && input.tetCount() > kReducedSearchTets);
  LayeredSimplifyOptions options = asked;
  options.search = reduced ? SearchEffort::kReduced : SearchEffort::kFull;
  if (reduced) {
    options.extra_slabs = 0;
    options.plane_refinements = 0;
  }
  double layering_seconds = 0, unlayered_seconds = 0;
  size_t layered_slabs = 0, unlayered_slabs = 0, levels_built = 0;
  size_t largest_slab_tets = 0, largest_slab_bytes = 0;
  // The cache (the search's layered slabs, levels and prepared input) is gone before the
  // fitting; an input snapped in place has its positions back by then.
  StatusOr<LayeredLevel> level = [&] {
    LayeringCache cache(in_place, options.threads);
    auto unfitted = simplifyUnfitted(input, options, cache);
    layering_seconds = cache.seconds();
    layered_slabs = cache.slabs();
    levels_built = cache.levelsBuilt();
    unlayered_slabs = cache.failed();
    unlayered_seconds = cache.failedSeconds();
    largest_slab_tets = cache.largestSlabTets();
    largest_slab_bytes = cache.largestSlabBytes();
    return unfitted;
  }();
  if (!level) return level;
  level->report.layering_seconds = layering_seconds;
  level->report.layered_slabs = layered_slabs;
  level->report.levels_built = levels_built;
  level->report.search_reduced = reduced;
  level->report.layering = options.layering;
  level->report.unlayered_slabs = unlayered_slabs;
  level->report.unlayered_seconds = unlayered_seconds;
  level->report.largest_slab_tets = largest_slab_tets;
  level->report.largest_slab_bytes = largest_slab_bytes;
  level->report.quality_min_after = level->report.dihedral_min;
  fitBoundary(input, *level, options);
  const double t_smooth = nowSeconds();
  smoothSlivers(*level, options);
  level->report.smooth_seconds = nowSeconds() - t_smooth;
  level->report.seconds = nowSeconds() - t_start;
  return level;
}

}  // namespace

StatusOr<LayeredLevel> simplifyLayered(const TetMesh& input, const LayeredSimplifyOptions& options) {
  return simplifyLayeredImpl(input, nullptr, options);
}

StatusOr<LayeredLevel> simplifyLayeredInPlace(TetMesh& input,
                                              const LayeredSimplifyOptions& options) {
  return simplifyLayeredImpl(input, &input, options);
}

std::string formatLevelReport(const LevelReport& r) {
  std::string out;
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "Rate        %g (M = %zu): %zu layers (paper %zu), %zu vertices, %zu tets; target "
                "%.0f, reached %.2f %%\n",
                r.rate, r.layers_per_slab, r.layers, r.paper_layers, r.vertices, r.tets,
                r.target_tets, 100.0 * r.achieved_rate);
  out += buf;
  {
    std::string planes;
    for (size_t p : r.kept_planes) planes += (planes.empty() ? "" : " ") + std::to_string(p);
    if (r.adaptive_planes)
      std::snprintf(buf, sizeof buf,
                    "Planes      %s (chosen for the smallest %s: estimated worst slab %.3g mm, "
                    "%s %.3g mm)\n",
                    planes.c_str(),
                    r.plane_objective == PlaneObjective::kSlabSum ? "sum of slab errors"
                                                                  : "worst slab error",
                    r.plane_estimate_mm,
                    r.extra_slabs > 0 ? "planes spread evenly" : "every M-th plane",
                    r.uniform_plane_estimate_mm);
    else
      std::snprintf(buf, sizeof buf, "Planes      %s\n", planes.c_str());
    out += buf;
    if (r.extra_slabs_tried > 0) {
      std::snprintf(buf, sizeof buf,
                    "            %zu + %zu slabs (the closest of L_S = %zu .. L_S + %zu within the "
                    "budget)\n",
                    r.paper_layers, r.extra_slabs, r.paper_layers, r.extra_slabs_tried);
      out += buf;
    }
    if (r.plane_rebuilds > 0) {
      std::snprintf(buf, sizeof buf,
                    "            chosen again with the slab errors measured on the levels built: "
                    "%zu rebuilt, %s\n",
                    r.plane_rebuilds,
                    r.planes_refined ? "a rebuilt level kept (closer)" : "the first level kept");
      out += buf;
    }
  }
  if (r.search_reduced) {
    std::snprintf(buf, sizeof buf,
                  "Search      reduced: the paper's slab count on the estimate's planes only, no "
                  "extra slab counts or rebuilds (%zu input tets; by default above %zu)\n",
                  r.input_tets, kReducedSearchTets);
    out += buf;
  }
  std::snprintf(buf, sizeof buf,
                "Fidelity    volume %.6g mm^3 (error %+.2f %%), Hausdorff %.4g mm = %.2f %% of the "
                "diagonal (input->level %.4g, level->input %.4g)\n",
                r.volume, 100.0 * r.volume_error, r.hausdorff_mm, r.hausdorff_percent,
                r.distance.a_to_b, r.distance.b_to_a);
  out += buf;
  {
    const bool input_side = r.distance.a_to_b >= r.distance.b_to_a;
    const auto& at = input_side ? r.distance.a_to_b_at : r.distance.b_to_a_at;
    std::snprintf(buf, sizeof buf, "            farthest at (%.4g, %.4g, %.4g), on the %s\n", at[0],
                  at[1], at[2], input_side ? "input" : "level");
    out += buf;
  }
  std::snprintf(buf, sizeof buf,
                "Quality     dihedral min %.2f, median %.2f deg; %zu / %zu / %zu tets below 1 / "
                "5 / 10 deg; valid: %s\n",
                r.dihedral_min, r.dihedral_median, r.tets_below[0], r.tets_below[1],
                r.tets_below[2], r.valid ? "yes" : "no");
  out += buf;
  std::snprintf(buf, sizeof buf,
                "Method      core spacing %.4g mm, thinning tolerance %.4g mm, %d tries; core "
                "cells %zu, rings %zu (%zu degenerate cores), units %zu, pentahedra %zu, "
                "exceptions %zu + %zu\n",
                r.scale, r.tolerance, r.search_steps, r.fill.core_cells, r.fill.rings,
                r.fill.degenerate_cores, r.fill.units, r.fill.pentahedra, r.fill.exception_t1,
                r.fill.exception_t0);
  out += buf;
  std::snprintf(buf, sizeof buf,
                "Conformity  %zu planes: %zu vertices shared, %zu flips (%zu refused, %zu contour "
                "edges left; %zu planes not flipped); overlay on %zu planes: %zu crossings, %zu "
                "Steiner vertices; tets %zu -> %zu\n",
                r.conformity.planes, r.conformity.inserted_vertices, r.conformity.flips,
                r.conformity.flips_refused, r.conformity.constraints_left,
                r.conformity.planes_overlay_only, r.conformity.planes_changed, r.conformity.crossings,
                r.conformity.steiner_vertices, r.conformity.tets_before, r.conformity.tets_after);
  out += buf;
  std::snprintf(buf, sizeof buf,
                "Coarsening  %zu shared-plane and %zu one-side vertices collapsed in their "
                "plane (%zu along a contour; %zu refused); tets %zu -> %zu (goal %zu)",
                r.coarsening.removed_shared, r.coarsening.removed_single,
                r.coarsening.removed_contour, r.coarsening.refused,
                r.coarsening.tets_before, r.coarsening.tets_after, r.coarsening_goal);
  out += buf;
  if (r.coarsening_rounds > 1) {
    std::snprintf(buf, sizeof buf,
                  "; run %d times: the quality pass took the level below the budget, so the "
                  "goal was raised",
                  r.coarsening_rounds);
    out += buf;
  }
  out += "\n";
  const size_t sliver_vertices = r.sliver_collapses.removed_shared + r.sliver_collapses.removed_single;
  if (sliver_vertices > 0) {
    std::snprintf(buf, sizeof buf,
                  "Slivers out %zu plane vertices of slivers collapsed and %zu plane edges split "
                  "to give their tets back, in %d rounds with the quality pass (tets %zu -> %zu)\n",
                  sliver_vertices, r.refinement.edges_split, r.sliver_rounds,
                  r.sliver_collapses.tets_before, r.refinement.tets_after);
    out += buf;
  }
  std::snprintf(buf, sizeof buf,
                "Quality pass %zu plane edge flips, %zu 2-3 and %zu 3-2 flips and %zu edge "
                "removals inside the slabs; min dihedral %.2f -> %.2f deg\n",
                r.quality_plane_flips, r.quality_flips23, r.quality_flips32,
                r.quality_edge_removals, r.quality_min_before, r.quality_min_after);
  out += buf;
  if (r.boundary_fitted)
    std::snprintf(buf, sizeof buf,
                  "Fitting     %zu of %zu boundary vertices moved in their planes (%zu moves, %d "
                  "sweeps, %.3f s): Hausdorff %.4g -> %.4g mm\n",
                  r.fitting.vertices_moved, r.fitting.movable_vertices, r.fitting.moves,
                  r.fitting.sweeps, r.fit_seconds, r.hausdorff_before_fit_mm, r.hausdorff_mm);
  else
    std::snprintf(buf, sizeof buf, "Fitting     none (%s)\n",
                  r.fit_seconds > 0 ? "not kept, see the fallbacks" : "off or nothing to fit");
  out += buf;
  if (r.slivers_smoothed)
    std::snprintf(buf, sizeof buf,
                  "Slivers     %zu -> %zu tets with a dihedral angle below %g deg (%zu moves of "
                  "%zu vertices off the boundary, in their planes, %zu passes); min %.2f -> "
                  "%.2f deg\n",
                  r.slivers.slivers_before, r.slivers.slivers_after, r.slivers.target_deg,
                  r.slivers.moves, r.slivers.vertices_moved, r.slivers.passes,
                  r.slivers.min_before_deg, r.slivers.min_after_deg);
  else
    std::snprintf(buf, sizeof buf, "Slivers     %zu tets below %g deg, none smoothed\n",
                  r.slivers.slivers_before, r.slivers.target_deg);
  out += buf;
  std::snprintf(buf, sizeof buf, "Time        %.3f s (final build %.3f s; %zu levels built)\n",
                r.seconds, r.build_seconds, r.levels_built);
  out += buf;
  const BuildTimes& b = r.build_times;
  std::snprintf(buf, sizeof buf,
                "Steps       layering %.2f s (all slabs of the search, once each: %zu slabs, "
                "%zu of them not layerable, %.2f s); final build: "
                "thinning %.2f, slabs %.2f (summed over them: contours %.2f, filling %.2f, "
                "fallback %.2f), conformity %.2f, repair %.2f, coarsening %.2f, quality %.2f s; "
                "fitting %.2f s, smoothing %.2f s\n",
                r.layering_seconds, r.layered_slabs, r.unlayered_slabs, r.unlayered_seconds,
                b.thinning, b.slabs, b.slab_contours, b.slab_fill,
                b.slab_fallback, b.conformity, b.repair, b.coarsening, b.quality, r.fit_seconds,
                r.smooth_seconds);
  out += buf;
  if (r.fallbacks.empty()) {
    out += "Fallbacks   none\n";
  } else {
    for (size_t i = 0; i < r.fallbacks.size(); ++i) {
      std::snprintf(buf, sizeof buf, "%s%zu x %s\n", i == 0 ? "Fallbacks   " : "            ",
                    r.fallbacks[i].count, r.fallbacks[i].what.c_str());
      out += buf;
    }
  }
  return out;
}

}  // namespace tetlod::lod
