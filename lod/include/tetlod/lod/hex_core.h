// The hexahedral core of a slab (Hong, Yan, Shi 2000, section 3.3, and the degenerate core of
// section 3.5): one global xy grid of columns for every slab of a level, the A/B/C
// classification of each column box of a slab (A: meets no tet of the slab, B: meets a border
// tet, C: meets only internal tets and therefore lies inside the model), the C-hexahedra split
// into 6 positive tets by the same Kuhn (Freudenthal) rule as the voxel mesher, and the core's
// outer wall as closed loops of grid points: the vertical arrises M_0i M_1i the hole filler of
// section 3.4 walks. With no C-hexahedron the core degrades to one arris inside the slab.
//
// Guarantees beyond the paper (see design/PAPER_NOTES.md and lod/LAYERED_SIMPLIFIER_PLAN.md,
// step 3):
// - One grid for all slabs, one split rule: C-hexahedra of neighbouring columns and of
//   neighbouring slabs cut every shared square along the same diagonal, (0,0)-(1,1).
// - The classification is exact (separating-axis test evaluated with exact predicates on the
//   float coordinates) or, as an option, conservative toward B (bounding boxes).
// - The kept C-cells form a manifold solid: cells that would pinch the core (two cells meeting
//   only along a vertical edge, or across slabs only at an edge or a corner) are dropped by a
//   deterministic rule, and counted.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "tetlod/lod/layer_grouping.h"
#include "tetlod/lod/layered_model.h"
#include "tetlod/lod/status.h"
#include "tetlod/lod/tet_mesh.h"

namespace tetlod::lod {

/// Most cells a CoreGrid may have (guards the budget search against a tiny h).
constexpr size_t kMaxCoreGridCells = size_t(1) << 26;

/// The global xy grid of core columns shared by every slab of one level.
///
/// Anchoring (deterministic): grid point (0, 0) is the minimum corner (x_min, y_min) of the
/// bounding box it was made for, and nx = max(1, ceil((x_max - x_min) / h)) cells of width h
/// run in +x (likewise y), so the grid covers the box and overhangs it at +x / +y only. Grid
/// point (i, j) is (xs[i], ys[j]): x0 + i * h rounded once to float, the value every output
/// vertex carries, so columns of all slabs (and every later step) share bit-identical
/// coordinates.
struct CoreGrid {
  double x0 = 0;  ///< x of grid point column 0 (mm)
  double y0 = 0;  ///< y of grid point row 0 (mm)
  double h = 0;   ///< cell width in x and y (mm)
  size_t nx = 0;  ///< cells along x
  size_t ny = 0;  ///< cells along y
  std::vector<float> xs;  ///< nx + 1 grid x coordinates, strictly increasing
  std::vector<float> ys;  ///< ny + 1 grid y coordinates, strictly increasing

  size_t cellCount() const { return nx * ny; }
  size_t pointCount() const { return (nx + 1) * (ny + 1); }
  /// Index of cell (i, j), i < nx, j < ny: j * nx + i.
  size_t cellIndex(size_t i, size_t j) const { return j * nx + i; }
  /// Index of grid point (i, j), i <= nx, j <= ny: j * (nx + 1) + i.
  size_t pointIndex(size_t i, size_t j) const { return j * (nx + 1) + i; }
};

/// The grid of spacing `h` anchored at (bbox_min[0], bbox_min[1]) covering the xy box
/// [bbox_min, bbox_max]. kInvalidArgument, naming the value, when h is not positive and finite,
/// a bound is not finite or bbox_max < bbox_min, the grid would exceed kMaxCoreGridCells cells,
/// or h is too small for neighbouring grid coordinates to differ as floats.
StatusOr<CoreGrid> makeCoreGrid(const std::array<double, 2>& bbox_min,
                                const std::array<double, 2>& bbox_max, double h);

/// makeCoreGrid over the xy bounding box of every vertex of `mesh` (kInvalidArgument when the
/// mesh has no vertex or a non-finite coordinate).
StatusOr<CoreGrid> makeCoreGrid(const TetMesh& mesh, double h);

/// The class of one column box [cell] x [z_lo, z_hi] of a slab (paper section 3.3).
enum class CoreCell : uint8_t {
  kA = 0,  ///< meets no tet of the slab
  kB = 1,  ///< meets at least one border tet of the slab
  kC = 2,  ///< meets tets of the slab, none of them a border tet: the box lies inside the model
};

/// How "the column box meets a tet" is decided.
enum class CoreOverlapTest : uint8_t {
  /// Closed box against closed tet, separating-axis theorem with exact orient2d / orient3d on the
  /// stored coordinates: touching counts as meeting. Exact.
  kExact = 0,
  /// Closed xy bounding boxes for border tets (conservative toward B), and C only when the box's
  /// centre lies in a tet of the slab (exact point-in-tet), else A. Faster, more B-cells.
  kBoundingBox = 1,
};

struct HexCoreOptions {
  CoreOverlapTest overlap = CoreOverlapTest::kExact;
  /// buildHexCores only: drop cells so that the union of the cores of all slabs is a manifold
  /// solid too (not only each slab's core). When false each slab is made manifold on its own.
  bool manifold_union = true;
  /// Degenerate core: candidate arris positions per axis over the slab's xy bounding box
  /// (clamped to 1..256).
  int arris_samples = 16;
};

/// One closed wall loop of a core: core point indices k (arris k = vertices 2k, 2k + 1 of
/// HexCore::mesh), every grid point of the wall in order, first point not repeated.
/// Outer walls run counter-clockwise seen from +z (the core on the left), walls of holes in the
/// core clockwise (the core still on the left). Starts at its lowest grid point index.
struct CoreLoop {
  std::vector<uint32_t> points;
  bool hole = false;     ///< clockwise: the wall of a hole in the core
  double area = 0;       ///< signed area enclosed (mm^2, shoelace on the float coordinates)
};

/// The hexahedral core of one slab.
struct HexCore {
  size_t first_layer = 0;   ///< input layers [first_layer, first_layer + layer_count)
  size_t layer_count = 0;
  size_t bottom_plane = 0;  ///< input plane index of the bottom (= first_layer)
  size_t top_plane = 0;     ///< input plane index of the top (= first_layer + layer_count)
  float z_bottom = 0;       ///< float(model.planes[bottom_plane]): z of the bottom core vertices
  float z_top = 0;          ///< float(model.planes[top_plane])
  /// z range of the column boxes that were classified: the smallest and largest z of the slab's
  /// tet vertices (contains z_bottom and z_top; equal to them for voxel meshes).
  double z_lo = 0;
  double z_hi = 0;
  size_t slab_tets = 0;     ///< tets of the slab's layers

  /// Per cell (CoreGrid::cellIndex): its class.
  std::vector<CoreCell> cells;
  /// Per cell: 1 when the cell is a C-hexahedron kept in the core, else 0.
  std::vector<uint8_t> kept;
  size_t a_cells = 0;
  size_t b_cells = 0;
  size_t c_cells = 0;        ///< classified C (kept + dropped)
  size_t dropped_cells = 0;  ///< C-cells dropped so that the core is manifold
  size_t keptCells() const { return c_cells - dropped_cells; }

  /// Grid point index (CoreGrid::pointIndex) of core point k, increasing. Core vertex 2k is that
  /// point at z_bottom, 2k + 1 at z_top (the arris M_0k M_1k).
  std::vector<uint32_t> points;
  /// The core: those vertices and 6 positive tets per kept cell (cells in index order, tets in
  /// the voxel mesher's Kuhn order); tet_labels empty. Empty when no cell is kept.
  TetMesh mesh;
  /// The wall loops (empty when no cell is kept), in order of their first point.
  std::vector<CoreLoop> loops;

  /// No kept cell although the slab has tets: the core is the single arris
  /// (arris_point, z_bottom) - (arris_point, z_top) (paper section 3.5).
  bool degenerate = false;
  /// Degenerate core: the arris position. Chosen as the candidate (a regular sample of the
  /// slab's xy bounding box, cell centres of arris_samples^2 cells, scanned row by row) whose
  /// vertical segment between the slab's planes has its midpoint in a tet of the slab and stays
  /// farthest (xy distance) from the slab's boundary faces other than the caps on its bottom and
  /// top planes; ties: the first candidate. Such a segment lies inside the model. When no
  /// candidate qualifies: the xy centroid of the slab's largest tet (ties: lowest index).
  std::array<float, 2> arris_point{0, 0};
  /// Degenerate core: that xy distance (mm); 0 when the fallback was used.
  double arris_clearance = 0;
};

/// The column classification of the slab of input layers [first_layer, first_layer +
/// layer_count) only (cells, z range, A/B/C counts, `kept` marking every C-cell: nothing
/// dropped, no core). Preconditions: `model` is
/// analyzeLayeredModel(mesh) and the mesh is conforming (checkTetMesh valid: the argument that
/// C-boxes lie inside, in hex_core.cpp, needs the model's boundary to be exactly its boundary
/// faces). The argument is exact when the planes are flat (every vertex of a plane at the same
/// float z, as from the voxel mesher); with vertices spread within the plane tolerance it holds
/// up to that tolerance in z. Cost: O(slab tets * cells each tet's xy bounding box meets + cells).
/// kInvalidArgument when the slab is empty or outside the model's layers or `model` does not
/// match `mesh`.
StatusOr<HexCore> classifyCoreCells(const TetMesh& mesh, const LayeredModel& model,
                                    const CoreGrid& grid, const LayerSlab& slab,
                                    const HexCoreOptions& options = {});

/// The core of one slab: classification, pinching C-cells dropped (cells that meet only along
/// a vertical edge: at each such grid point, scanned in index order and repeated until none is
/// left, the one of its kept cells with the fewest kept side neighbours is dropped, ties: the
/// higher cell index), tets, loops, or the degenerate arris.
/// checkTetMesh(core.mesh) is valid (closed, manifold) whenever a cell is kept.
/// Errors as classifyCoreCells.
StatusOr<HexCore> buildHexCore(const TetMesh& mesh, const LayeredModel& model,
                               const CoreGrid& grid, const LayerSlab& slab,
                               const HexCoreOptions& options = {});

/// The cores of every slab of `grouping` (bottom-up), on one grid. With
/// options.manifold_union the dropping rule above runs on the 3D set of kept cells of all slabs
/// (vertices of the column lattice on every kept plane, cells of the slabs below and above), so
/// that the union of all cores, vertices identified by (grid point, kept plane), is a conforming
/// manifold solid as well (neighbours counted over the 6 face neighbours; ties: the higher
/// (slab, cell) index). Errors as classifyCoreCells, plus kInvalidArgument when the
/// grouping's layers differ from the model's.
StatusOr<std::vector<HexCore>> buildHexCores(const TetMesh& mesh, const LayeredModel& model,
                                             const CoreGrid& grid, const LayerGrouping& grouping,
                                             const HexCoreOptions& options = {});

/// Exact closed overlap of the axis-aligned box [lo, hi] with the tet p[0..3] (any
/// orientation; a flat tet is tested against its faces' planes where they exist, erring toward
/// overlap). Separating-axis theorem with orient2d / orient3d on the given doubles, so the box
/// corners and tet vertices are used exactly. Precondition: lo <= hi componentwise.
bool boxMeetsTet(const double lo[3], const double hi[3], const double p[4][3]);

}  // namespace tetlod::lod
