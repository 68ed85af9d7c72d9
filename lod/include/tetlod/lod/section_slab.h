// A simplified slab built directly from its two kept-plane sections (our construction, for the
// slabs whose intermediate vertices the collapses of surface_simplification.h cannot remove).
//
// The paper's surface simplification (section 3.2, Fig. 4-5) ends with a lateral surface of
// T0/T1-triangles between the contours of the slab's bottom section A (on Layer0) and top
// section B (on LayerM). Where the two sections differ by a ring wider than the slab is thick
// (the bottom and top of an organ, fast changes of its outline), collapsing the ring's vertices
// one by one gets stuck. This step builds that surface and the slab's tets at once:
//
//  1. one plane triangulation T of A u B (constrained Delaunay, plane_triangulation.h) whose
//     points are the contour vertices of A and B and the vertices the two sections share, and
//     whose constraints are both contours; so every triangle lies in A n B, in A only, in B
//     only, or in neither;
//  2. a column over every triangle of A u B, between a floor and a ceiling that are linear on
//     the triangle: over A n B the whole slab height; over A only the ceiling falls from the top
//     plane on B's contour to the bottom plane on A's (the paper's lateral T0/T1-triangles);
//     over B only the floor rises likewise. Edges of T inside the ring that join two vertices
//     of the same contour are flipped where that lets a column reach both planes;
//  3. each column split into at most three tets by the order of its vertices, so that the
//     columns of neighbouring triangles split their common wall the same way (conforming), and
//     the tets a column's zero-height edges make flat are left out.
//
// Guarantees: every vertex on one of the two kept planes, every tet positive (exact orient3d),
// the slab's parts those of the input slab (two plane vertices are in one part of the result iff
// they are in one part of the input), the result passes checkTetMesh. Parts touching one kept
// plane only are dropped (lobe ends, as removeIntermediateVertices does), and counted. A triangle
// of the ring whose three vertices lie on one contour has a column of zero height (its area is
// lost from the plane region) or of full height (its area is added to the other plane's
// region); both are counted, and bounded by the options. Anything else is kUnreachable with the
// reason, and the caller keeps its other fallbacks (moving or splitting the slab).
#pragma once

#include <cstddef>

#include "tetlod/lod/slab_mesh.h"
#include "tetlod/lod/status.h"

namespace tetlod::lod {

/// Options of buildSlabFromSections.
struct SectionSlabOptions {
  /// (x, y) area the two kept-plane regions may lose or gain together, as a fraction of their
  /// area (bottom + top); beyond it the slab is kUnreachable.
  double max_area_change = 0.1;
};

/// What buildSlabFromSections did (summed over slabs for the level report).
struct SectionSlabStats {
  size_t slabs = 0;      ///< slabs built from their sections
  size_t triangles = 0;  ///< plane triangles given a column
  size_t flips = 0;      ///< ring edges flipped so that a column reaches both planes
  /// Ring triangles with all three vertices on one contour: left without a column (area lost
  /// from its plane's region) or given a full one (area added to the other plane's region).
  size_t lost_triangles = 0, gained_triangles = 0;
  double lost_area = 0, gained_area = 0;  ///< mm^2
  size_t dropped_parts = 0;               ///< parts touching one kept plane only, dropped
  /// Ring ears (two contour edges and a chord, no point on the other plane) closed by one tet
  /// with the third point of the triangle across the chord, instead of being lost.
  size_t ears = 0;
  double seconds = 0;
};

/// The simplified slab of `slab` (input tets, as extractSlab gives them, between its bottom and
/// top plane) built from its two plane sections as described above. Vertices on the kept planes
/// keep their input_vertex; vertices the columns need elsewhere (a point of one section inside
/// the other) are new (kNoInputVertex). The result satisfies the SlabMesh invariants of a
/// simplified slab. Errors (kUnreachable, naming the slab and the reason): the contours of the
/// two sections cross between vertices, a part of the slab touches neither plane, the result
/// would join or split parts, the regions would change by more than options.max_area_change, or
/// the result is not a valid mesh (two parts touching along an edge, say).
StatusOr<SlabMesh> buildSlabFromSections(const SlabMesh& slab,
                                         const SectionSlabOptions& options = {},
                                         SectionSlabStats* stats = nullptr);

/// The same slab built from what extractSlabSections gives (its plane faces and its parts, not
/// the rest of its tets): the same result, byte for byte, with a few times less memory held.
/// kInvalidArgument when the parts do not fit the slab (one per vertex, each the least vertex
/// of its part); otherwise the errors above.
StatusOr<SlabMesh> buildSlabFromSections(const SlabSections& sections,
                                         const SectionSlabOptions& options = {},
                                         SectionSlabStats* stats = nullptr);

/// Adds `add` to `sum` (the counts and times of several slabs).
void addSectionSlabStats(SectionSlabStats& sum, const SectionSlabStats& add);

}  // namespace tetlod::lod
