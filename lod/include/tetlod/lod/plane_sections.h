// Plane sections of a layered model: for an input plane p, the cross-sections R_p^- (the faces
// on plane p of the tets of layer p-1) and R_p^+ (the faces on plane p of the tets of layer p),
// their contours (outer boundaries and holes, with nesting), and the combined arrangement
// R_p^- ∪ R_p^+ whose one-sided triangles are the boundary caps on the plane. This is step 1 of
// lod/LAYERED_SIMPLIFIER_PLAN.md: the plane data every slab of the layered simplifier (Hong, Yan,
// Shi 2000, sections 3.2-3.5) must honour on its bottom and top kept planes.
//
// Slab convention: for a slab between kept planes a < b, its bottom cross-section is R_a^+ (the
// `above` region of plane a) and its top cross-section is R_b^- (the `below` region of plane b,
// faces of layer b-1).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "tetlod/lod/layered_model.h"
#include "tetlod/lod/mesh_check.h"
#include "tetlod/lod/status.h"
#include "tetlod/lod/tet_mesh.h"

namespace tetlod::lod {

/// "No tet" in ArrangementTriangle's tet fields.
inline constexpr uint32_t kNoSectionTet = UINT32_MAX;

/// One triangle of a cross-section: a face of `tet` lying on the plane, counter-clockwise seen
/// from +z (normal +z), whatever side of the plane the tet is on.
struct SectionTriangle {
  std::array<uint32_t, 3> v;
  uint32_t tet;  ///< the tet it is a face of
  uint8_t face;  ///< the local face of that tet: the face opposite local vertex `face`
};

/// One closed contour of a cross-section: a simple polygon of the region's boundary edges (edges
/// used by exactly one triangle of the region), the region on its left.
struct ContourLoop {
  /// Vertex indices in order; the last connects back to the first. Starts at the loop's lowest
  /// vertex index. No vertex repeats; at least 3 vertices.
  std::vector<uint32_t> vertices;
  /// false: an outer boundary, counter-clockwise seen from +z; true: a hole, clockwise.
  bool hole = false;
  /// For a hole: the index (in SectionRegion::loops) of the smallest outer loop enclosing it,
  /// i.e. the boundary of the region component the hole is cut from. -1 for outer loops.
  int32_t parent = -1;
  /// Shoelace area of the polygon on (x, y), mm^2: > 0 for outer loops, < 0 for holes.
  double signed_area = 0;
};

/// A cross-section (R_p^- or R_p^+) and its contours.
struct SectionRegion {
  /// The faces on the plane, in increasing tet order, each counter-clockwise seen from +z.
  std::vector<SectionTriangle> triangles;
  /// The contours, sorted by (first vertex, second vertex). Every boundary edge of the region is
  /// in exactly one loop. Pinches (a vertex where the region touches itself: 4 or more boundary
  /// edges meet) are resolved deterministically: arriving at a vertex the trace takes the
  /// outgoing boundary edge making the sharpest left turn (the first one met turning clockwise
  /// from the reversed incoming edge, so the traced loop follows one wedge of the region);
  /// a traced closed walk that still visits a vertex twice (a region whose outer boundary and a
  /// hole touch) is then cut there into simple loops. The sum of signed_area over the loops is
  /// the region's area.
  std::vector<ContourLoop> loops;
  double area = 0;  ///< sum of the triangles' (x, y) areas, mm^2

  size_t outerCount() const;  ///< loops that are outer boundaries
  size_t holeCount() const;   ///< loops that are holes
};

/// Bits of ArrangementTriangle::sides.
enum SectionSide : uint8_t {
  kSectionBelow = 1,  ///< in R_p^- (a face of a tet of layer p-1)
  kSectionAbove = 2,  ///< in R_p^+ (a face of a tet of layer p)
};

/// One triangle of R_p^- ∪ R_p^+. In both: an interior face of the mesh; in one only: a boundary
/// cap (facing up when only below, down when only above).
struct ArrangementTriangle {
  std::array<uint32_t, 3> v;           ///< counter-clockwise seen from +z
  uint8_t sides = 0;                   ///< kSectionBelow | kSectionAbove
  uint32_t tet_below = kNoSectionTet;  ///< its tet in layer p-1, or kNoSectionTet
  uint32_t tet_above = kNoSectionTet;  ///< its tet in layer p, or kNoSectionTet
};

/// Everything on one input plane.
struct PlaneSection {
  size_t plane = 0;     ///< the input plane index p
  double z = 0;         ///< LayeredModel::planes[p]
  SectionRegion below;  ///< R_p^-: faces of layer p-1 (empty for p = 0)
  SectionRegion above;  ///< R_p^+: faces of layer p (empty for the top plane)
  /// R_p^- ∪ R_p^+, each face once, sorted by its sorted vertex triple.
  std::vector<ArrangementTriangle> arrangement;
  /// The arrangement's one-sided triangles as outward boundary faces, in order of (tet, face),
  /// with the vertex order extractBoundary gives: exactly the boundary faces of the mesh whose
  /// three vertices lie on plane p.
  std::vector<BoundaryFace> caps;
};

/// The sections of the input planes `planes` (e.g. LayerGrouping::kept_planes) in one pass over
/// the tets (O(N0), plus sorting the faces on each plane), in the order of `planes`.
///
/// Preconditions: `model` is analyzeLayeredModel(mesh) and `mesh` has not changed since.
/// Checked (kInvalidArgument): the model's per-vertex and per-tet arrays match the mesh's sizes,
/// `planes` is strictly increasing and every entry is a plane of the model (< planes.size()).
/// kOutOfRange: a tet index >= vertexCount(). kInvalidMesh, naming the plane, the face and the
/// tets: a face on the plane shared by two tets of the same layer (not conforming), a face that
/// is clockwise or degenerate seen from +z (an inverted or flat tet), an edge used by more than
/// two faces of a region or of the arrangement, or by two faces lying on the same side of it
/// (overlapping faces: inconsistent orientation, or layers p-1 and p triangulating the plane
/// differently), or a hole that no outer loop encloses. Overlaps of faces that share no edge are
/// not detected (checkTetMesh's boundary checks catch them for a whole mesh).
StatusOr<std::vector<PlaneSection>> planeSections(const TetMesh& mesh, const LayeredModel& model,
                                                  const std::vector<size_t>& planes);

/// planeSections for the single plane `plane`.
StatusOr<PlaneSection> planeSection(const TetMesh& mesh, const LayeredModel& model, size_t plane);

}  // namespace tetlod::lod
