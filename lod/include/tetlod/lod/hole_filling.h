// The hexahedral core and hole filling of one simplified slab (Hong, Yan, Shi 2000, sections
// 3.3-3.5, Fig. 6-10, equations 4-5): the slab's interior is replaced by the C-hexahedra of the
// global core grid (6 tets each, hex_core.h), and the hole between the simplified lateral surface
// and the core's wall is filled with T0/T1/T2 tets. The lateral surface is walked
// counter-clockwise in triangle-set units (a run of T0-triangles closed by one T1-triangle, or
// the reverse); each unit is matched to the nearest unused arris M_0i M_1i of the wall by
// equations 4-5 (d(M, B) = max over the unit's triangle planes p of (p^T v)^2, a^2+b^2+c^2 = 1;
// d(arris, B) = max of its two ends), searching on from the previous match; the unit's tets
// follow Fig. 8, the gap between consecutive matched arrises is filled by pentahedra (Fig. 7),
// and the triangles left between the last and the first unit by the two exception cases of
// Fig. 9-10. With no C-hexahedron the core is one arris (section 3.5).
//
// Guarantees beyond the paper: a ring is filled only when the result is valid: every tet
// positively oriented (exact orient3d), the new plane triangles a triangulation of the ring (no
// overlap), the core inside the simplified slab with a clearance. A slab component where the
// method does not apply (branching between the planes, several core walls in one ring, a
// contour the single arris cannot see) or where a tet would be invalid keeps its simplified
// tets, and the reason is counted: the caller coarsens it by the fallback.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "tetlod/lod/hex_core.h"
#include "tetlod/lod/slab_mesh.h"
#include "tetlod/lod/status.h"

namespace tetlod::lod {

/// One triangle of a slab's simplified lateral surface (paper Fig. 5).
struct LateralTriangle {
  std::array<uint32_t, 3> v;  ///< slab vertex indices, oriented outward (as a boundary face)
  /// T0-triangle: its base side (two vertices) lies on Layer0 (the bottom plane) and its apex on
  /// LayerM; otherwise a T1-triangle (base on LayerM, apex on Layer0).
  bool t0 = true;
};

/// A closed band of lateral triangles between one bottom contour loop and one top contour loop
/// (consecutive triangles share a lateral edge joining the two planes), walked with the solid on
/// the left seen from +z: counter-clockwise around an outer band (the paper's walk), clockwise
/// around a hole band. So the ring between a band and its core wall always lies on the band's
/// left and on the wall's right (CoreLoop runs with the core on the left), and one sweep serves
/// both. In this direction a T0-triangle (a, b, apex) advances the bottom contour from a to b and
/// a T1-triangle (a, b, apex) advances the top contour from b to a.
struct LateralBand {
  std::vector<LateralTriangle> triangles;
  /// V_00, V_01, ...: the bottom vertices in band order, starting with the bottom end of the
  /// lateral edge before triangles[0]; one per T0-triangle.
  std::vector<uint32_t> bottom_loop;
  /// V_10, V_11, ...: the top vertices likewise, starting with the top end of that edge; one per
  /// T1-triangle.
  std::vector<uint32_t> top_loop;
  bool hole = false;  ///< the band bounds a hole of the slab (the solid is outside it)
};

/// A triangle-set unit B_k (section 3.4 step 1-2): consecutive triangles of a band.
struct TriangleSetUnit {
  size_t first = 0;   ///< index of its first triangle in LateralBand::triangles
  size_t count = 0;   ///< its triangles, first .. first + count - 1 (cyclically)
  bool t0_run = true; ///< a run of T0-triangles closed by one T1-triangle (else the reverse)
};

/// The lateral bands of a simplified slab (boundary faces not on its planes), one per closed
/// loop pair. kUnreachable when the lateral surface is not a disjoint union of such bands
/// (branching between the planes, a loop on one plane only).
StatusOr<std::vector<LateralBand>> lateralBands(const SlabMesh& slab);

/// The triangle-set units of `band`, starting at its first T0-triangle that follows a
/// T1-triangle; the triangles after the last full unit are returned in `rest` (Fig. 9). From
/// that start the rest is always T1-triangles (Fig. 9a: the triangle before the start is a T1).
/// No unit (and every triangle in `rest`) when the band has no T0-triangle after a T1-triangle.
std::vector<TriangleSetUnit> triangleSetUnits(const LateralBand& band,
                                              std::vector<size_t>* rest = nullptr);

/// The units from an arbitrary triangle `start` < triangles.size() on, as the paper's "we start
/// with an arbitrary T0-triangle": the rest may then be T0-triangles too (Fig. 9b).
std::vector<TriangleSetUnit> triangleSetUnitsFrom(const LateralBand& band, size_t start,
                                                  std::vector<size_t>* rest = nullptr);

/// Equation 5: max over the unit's triangles of the squared distance from point `m` to the
/// triangle's plane.
double pointUnitDistance(const SlabMesh& slab, const LateralBand& band,
                         const TriangleSetUnit& unit, const double m[3]);

/// Equation 4: max of pointUnitDistance over the two ends of the arris.
double arrisUnitDistance(const SlabMesh& slab, const LateralBand& band,
                         const TriangleSetUnit& unit, const double m0[3], const double m1[3]);

/// Which grid cells may become core cells (before the clearance, pinch and piece rules).
enum class CoreCellRule : uint8_t {
  /// The paper's C-hexahedra: classifyCoreCells against the slab as a one-layer model whose
  /// border tets are those with a lateral face. Depends on the slab's interior triangulation: a
  /// slab coned from its contours has no C-cell at all.
  kPaperC = 0,
  /// Every cell whose centre lies in a tet of the slab and whose box does not meet the lateral
  /// surface (exact; such a box lies inside the slab). Independent of the interior tets.
  kClearOfLateralSurface = 1,
};

/// Options of the core and hole filling.
struct HoleFillingOptions {
  HexCoreOptions core;  ///< classification of the column boxes against the simplified slab
  CoreCellRule cell_rule = CoreCellRule::kPaperC;
  /// Core cells whose box, grown by this fraction of the grid spacing, meets the simplified
  /// slab's lateral surface are not used, so that the ring between surface and core is not
  /// thinner than that.
  double core_clearance = 0.25;
  /// Before a ring is swept, fill the notches of its core wall (concave corners of the core
  /// whose triangle is clear of the lateral surface) with prisms of 3 tets, so that the wall
  /// runs along straight chords a coarse contour can see. The core's C-cells are unchanged;
  /// the prism tets are counted in core_tets.
  bool fill_wall_notches = true;
};

/// What the core and hole filling did (summed over slabs for the level report).
struct HoleFillingStats {
  size_t components = 0;           ///< connected parts of the simplified slabs seen
  size_t components_filled = 0;    ///< replaced by core + hole filling
  size_t core_cells = 0;           ///< C-hexahedra used
  size_t degenerate_cores = 0;     ///< components filled around a single arris (or a path)
  /// Degenerate cores that needed a path of several arrises (a wall of no area walked there
  /// and back) because no single arris filled the ring; counted in degenerate_cores too.
  size_t arris_paths = 0;
  size_t rings = 0;                ///< rings filled
  size_t units = 0;                ///< triangle-set units matched to arrises
  size_t pentahedra = 0;           ///< pentahedra (3 tets each) between matched arrises
  size_t exception_t1 = 0;         ///< rings closed by Fig. 9a/10a: T1-triangles left
  size_t exception_t0 = 0;         ///< rings closed by Fig. 9b/10b: T0-triangles left
  size_t core_tets = 0;             ///< 6 per C-cell, plus 3 per wall notch filled
  size_t ring_tets = 0;
  size_t wall_notches = 0;         ///< notches of core walls filled by a prism (3 tets)
  size_t core_cells_cleared = 0;   ///< C-cells unused: their grown box meets the lateral surface
  size_t core_cells_pinched = 0;   ///< C-cells dropped so that every core wall is a simple loop
  size_t core_pieces_dropped = 0;  ///< smaller core pieces of a component, left to its ring
  /// Components whose largest core piece's ring could not be swept, filled with their pieces
  /// joined by corridors of arrises into one wall (fillSlab), and the pieces so joined.
  size_t bridged_cores = 0;
  size_t bridged_pieces = 0;
  /// Rings whose sweep needed more room than the matched arrises (windows widened: see
  /// fillSlab).
  size_t relaxed_rings = 0;
  /// Rings swept with the front starting at another unit along the band, after no order of
  /// moves worked from the first (a start inside a notch; counted in relaxed_rings too).
  size_t moved_start_rings = 0;
  size_t flips = 0;                ///< T2-tets switching the sweep front's diagonal
  size_t split_advances = 0;       ///< front advances made across the other diagonal (2 tets)
  /// Pocket moves of the ring sweeps (ring_fill.h): ears / notches of the contour cut off by
  /// their own tets before the front passes them (counted in ring_tets too).
  size_t pockets = 0;
  size_t pocket_tets = 0;
  /// Components kept for the fallback, by reason (short phrases such as "branching between the
  /// planes", "inverted tet in ring fill"), with counts.
  std::vector<std::pair<std::string, size_t>> fallbacks;
};

/// Sections 3.3-3.5 on a simplified slab (removeIntermediateVertices and thinSlabContours done):
/// each connected component that the method applies to is replaced by its core tets (vertices
/// flagged kSlabVertexCore, input_vertex kNoInputVertex) and its ring tets; the others keep
/// their tets. Unused vertices are dropped. The plane vertices of a filled component are then
/// only contour and core vertices, so the fallback (coarsenSlabInterior, which moves neither)
/// leaves it alone. The result satisfies the SlabMesh invariants. Errors: kInvalidArgument when
/// `slab` breaks them (a bug in the caller).
///
/// Per component (see hole_filling.cpp for the whole argument): core cells (options.cell_rule,
/// clearance, pinch rule, the largest 4-connected piece only); one ring per band, the outer
/// band with the piece's outer wall, each hole band with the hole wall around it; no core cell:
/// one arris that sees every contour edge. Units are matched to arrises by eq. 4 (ties: the
/// nearer arris in xy), unit 0 over the whole wall, unit k over a window after unit k - 1's
/// arris; with more units than arrises consecutive units may share one. The sweep first makes
/// each unit's moves at its arris (the paper's Fig. 8 / pentahedra when those tets are
/// positive), then widens the windows and shifts the start arris (relaxed_rings), then starts
/// the front at other units along the band (moved_start_rings). When the ring around the
/// largest core piece cannot be swept and the component has other pieces, they are joined to
/// it by corridors of arrises into one wall (bridged_cores); only then the degenerate core.
/// Tets are emitted per component in order: core cells (cell index order, voxel mesher's Kuhn
/// order), wall notch prisms, rings (outer first); stats are added to `stats`.
StatusOr<SlabMesh> fillSlab(const SlabMesh& slab, const CoreGrid& grid,
                            const HoleFillingOptions& options = {},
                            HoleFillingStats* stats = nullptr);

}  // namespace tetlod::lod
