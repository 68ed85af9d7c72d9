// Internal: the half-edge collapse engine of the slab surface simplification
// (surface_simplification.h; Hong, Yan, Shi 2000, section 3.2: removing a vertex and
// re-triangulating its hole is the collapse v -> u of an edge uv, done here on the tets).
//
// A collapse v -> u renames v to u in every tet of star(v), deletes the tets containing the edge
// and moves nothing. It is accepted only when
//  1. the link condition holds on the mesh closed by a virtual vertex joined to every boundary
//     face (Lk(u) ∩ Lk(v) = Lk(uv) for vertices, edges and triangles), so the mesh stays a
//     combinatorial 3-manifold with boundary;
//  2. every renamed tet is positively oriented (exact orient3d on the double coordinates) and
//     its 4 vertices are not on one plane;
//  3. the boundary faces on the kept planes change only as the PlaneFaceRule allows (and,
//     removing intermediate vertices, no ridge is left on a kept plane: an edge there whose
//     boundary faces are all lateral);
//  4. no renamed boundary triangle intersects another boundary triangle (exact tests with
//     orient3d / orient2d; triangles that share vertices may only meet in the shared part),
//     with the boundary triangles kept in a uniform grid updated on every collapse.
// Vertex -> tet incidence lists are updated locally (dead tets are dropped lazily), so a
// collapse costs O(|star(u)| + |star(v)|) plus the grid cells its new boundary faces cover.
#pragma once

#include <array>
#include <cassert>
#include <cstddef>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "face_table.h"
#include "tetlod/lod/slab_mesh.h"
#include "tetlod/lod/status.h"

namespace tetlod::lod::detail {

/// Why a collapse was refused (kNone: done).
enum class CollapseRefusal : uint8_t {
  kNone = 0,
  kNotEdge,       ///< u and v are not joined by an edge
  kLink,          ///< link condition
  kOrientation,   ///< a renamed tet would be flat, inverted, or have 4 vertices on one plane
  kPlaneFace,     ///< a boundary face on a kept plane would appear, vanish or flip
  kIntersection,  ///< a renamed boundary face would intersect another boundary face
  kDeadEnd,       ///< an intermediate neighbour would be left with neighbours on one kept plane
                  ///< only (a cone hanging from that plane: no collapse could remove it)
};

/// Why carving a vertex's star was refused (kNone: done).
enum class CarveRefusal : uint8_t {
  kNone = 0,
  kInterior,      ///< the vertex is not on the boundary (carving would open a cavity)
  kDisconnects,   ///< the star's faces shared with the rest are not one disk (the star is a
                  ///< separate part, a bridge between parts, or wraps a tunnel)
  kManifold,      ///< a neighbour's boundary would not be one disk (pinched vertex or edge)
  kIntersection,  ///< a new boundary face would intersect another boundary face
  kPlaneFace,     ///< a face on a kept plane would vanish (not allowed by the caller)
  kPlaneRegion,   ///< the part would keep no face on a kept plane it had faces on
};

/// What a carve removed.
struct CarveResult {
  size_t tets = 0;                   ///< tets of the star
  double bottom_area = 0, top_area = 0;  ///< (x, y) area of the kept-plane faces removed (mm^2)
  std::vector<uint32_t> vanished;    ///< vertices left without tets
};

/// What may happen to the boundary faces lying on the slab's two kept planes.
enum class PlaneFaceRule : uint8_t {
  /// No boundary face may appear on or vanish from a kept plane (removing intermediate vertices).
  kKeepKeptPlaneFaces,
  /// u and v lie on the same kept plane P: faces on P may be renamed (the region changes by at
  /// most the triangle between v and its neighbours), each renamed face keeping its strict 2D
  /// orientation (clockwise seen from +z on the bottom plane, counter-clockwise on the top).
  kInPlane,
};

/// A Garland-Heckbert quadric: error(x) = x^T A x + 2 b.x + c, A symmetric.
struct Quadric {
  double a00 = 0, a01 = 0, a02 = 0, a11 = 0, a12 = 0, a22 = 0, b0 = 0, b1 = 0, b2 = 0, c = 0;
  /// Adds w * (n.x + d)^2.
  void addPlane(const double n[3], double d, double w);
  void add(const Quadric& q);
  double error(const double p[3]) const;
};

/// One outward boundary triangle (counter-clockwise seen from outside).
using Tri = std::array<uint32_t, 3>;

class TetCollapser {
 public:
  /// Copies the slab's tets, builds the vertex -> tet lists and the face adjacency.
  /// kInvalidArgument for a slab whose arrays disagree, an index out of range or repeated in a
  /// tet, a non-finite coordinate, a vertex plane outside [bottom_plane, top_plane], or a face
  /// shared by more than two tets.
  Status build(const SlabMesh& slab);
  /// Whether build() and prepare() keep the per-vertex boundary quadrics (80 bytes per vertex)
  /// that quadricError reads; on by default. Set before build().
  void setQuadrics(bool on) { quadrics_ = on; }

  /// The tet across face f (opposite local vertex f) of tet t at build time, or kNoTet.
  /// Valid between build() and prepare().
  static constexpr uint32_t kNoTet = UINT32_MAX;
  uint32_t initialNeighbor(size_t t, int f) const { return adjacency_[4 * t + f]; }
  /// Removes tet t (before prepare(): drops whole parts; after it only inside flips).
  void killTet(uint32_t t);

  /// Sets up the boundary: faces, grid, per-vertex quadrics and sharp edges (boundary edges whose
  /// interior dihedral angle, 180 = flat, is below sharp_angle_deg; 0 turns it off).
  /// kInvalidArgument when a boundary edge is not shared by exactly two boundary faces.
  Status prepare(double sharp_angle_deg);

  size_t vertexCount() const { return plane_.size(); }
  size_t tetCount() const { return alive_tets_; }
  size_t sharpEdgeCount() const { return sharp_edge_count_; }
  uint32_t plane(uint32_t v) const { return plane_[v]; }
  const double* pos(uint32_t v) const { return &pos_[3 * size_t(v)]; }
  bool isBoundary(uint32_t v) const { return boundary_[v] != 0; }
  /// The alive tets of v (compacts its list).
  const std::vector<uint32_t>& star(uint32_t v);
  bool used(uint32_t v) { return !star(v).empty(); }
  const uint32_t* tet(uint32_t t) const { return &tets_[4 * size_t(t)]; }
  /// One more than the largest tet id so far (ids of removed tets are not reused).
  size_t tetSlots() const { return tets_.size() / 4; }
  /// The vertices joined to v by an edge, increasing.
  void neighbours(uint32_t v, std::vector<uint32_t>& out);
  /// The outward boundary faces containing v (empty for an interior vertex).
  void boundaryFaces(uint32_t v, std::vector<Tri>& out);
  /// The contour neighbours of a kept-plane vertex v, increasing: the x joined to v by a boundary
  /// edge with one boundary face on v's plane and one off it (two for a plain contour vertex,
  /// none off the contours).
  void contourNeighbours(uint32_t v, std::vector<uint32_t>& out);
  /// Collapsing contour vertex v into its contour neighbour u, w being v's other contour
  /// neighbour, would leave a ridge on the plane (edge u-w with two lateral faces and no plane
  /// face): u-w is already a contour edge, so the region is one triangle wide there. The slab
  /// stays valid, but its plane region pinches, and a level with a region across the plane
  /// would not be manifold there; contour thinning and coarsening refuse such moves.
  bool leavesRidge(uint32_t u, uint32_t w);
  /// v has boundary faces and all of them lie on v's plane (a vertex inside a kept-plane region).
  bool insidePlaneRegion(uint32_t v);
  /// The vertices joined to v by a sharp edge.
  const std::vector<uint32_t>& sharpNeighbours(uint32_t v) const {
    static const std::vector<uint32_t> kNone;
    auto it = sharp_.find(v);
    return it == sharp_.end() ? kNone : it->second;
  }
  /// The accumulated boundary quadric of v evaluated at u's position.
  double quadricError(uint32_t v, uint32_t u) const {
    assert(quadrics_);
    return quadric_[v].error(pos(u));
  }

  /// Tests the collapse v -> u and performs it when every rule holds. When the only obstacle is
  /// renamed tets of zero volume whose link face is coplanar with u and shares an edge with a
  /// link face containing u (grid-parallel edges make this common), the planar quad is first
  /// re-triangulated by a 2-2 (boundary) or 4-4 (interior) flip, which changes no geometry; the
  /// flips stay done even when the collapse is then refused.
  CollapseRefusal collapse(uint32_t v, uint32_t u, PlaneFaceRule rule);
  /// The verdict of collapse(v, u, rule) without changing anything: no flips are tried (a
  /// collapse that needs them is refused with kOrientation) and nothing is committed. For
  /// collapses that must be taken on two slabs at once (a vertex of a shared plane).
  CollapseRefusal tryCollapse(uint32_t v, uint32_t u, PlaneFaceRule rule);
  /// collapse() without the geometry-free flips (which would change a kept plane's
  /// triangulation on this slab only).
  CollapseRefusal collapseWithoutFlips(uint32_t v, uint32_t u, PlaneFaceRule rule);

  /// Carving, the fallback for a boundary vertex no collapse can remove: deletes the tets of
  /// star(v) when the rest stays valid. The new boundary faces are the faces of the star
  /// opposite v that were shared with other tets; they must form one disk (so the carve is a
  /// homeomorphism: components and genus stay), every vertex of the star keeps a boundary that
  /// is one disk, no new face intersects another boundary face (exact), and a part keeps a face
  /// on each kept plane it touched. Faces on a kept plane that were boundary faces of the star
  /// vanish only with `allow_plane_faces` (their area is reported). No tet changes shape.
  /// `commit` false: only the verdict, nothing changes.
  CarveRefusal carve(uint32_t v, bool allow_plane_faces, CarveResult* result, bool commit = true);
  /// Carving of any set of alive tets, with the same rules: the set must meet the boundary in
  /// one disk and the other tets in one disk, so its removal is a homeomorphism.
  CarveRefusal carveTets(const std::vector<uint32_t>& tets, bool allow_plane_faces,
                         CarveResult* result, bool commit = true);

  /// Filling, the fallback when carving is refused: adds one tet (a, b, c, w) on the outward
  /// boundary face abc of v and a vertex w across the gap when it is positive, spans two planes,
  /// its other faces are boundary faces (glued) or new boundary faces that intersect nothing,
  /// and the boundary stays manifold. Tries the faces of v and the candidates w nearest first;
  /// the new tet, or kNoTet.
  uint32_t fill(uint32_t v);

  /// Removes the interior edge a-b by flips that change no boundary face and no geometry of the
  /// slab's union: 2-3 flips of the faces around the edge until three tets are left, then the
  /// 3-2 flip. Every new tet is strictly positive (exact orient3d) and no new edge or face
  /// exists already. At most `max_flips` flips; the ones done stay done when the edge cannot be
  /// removed. True when a-b is gone. Refused (false, nothing changed) for a boundary edge.
  bool removeInteriorEdge(uint32_t a, uint32_t b, int max_flips);
  /// The alive tets containing edge a-b, and the ring of their other vertices in order (ring[i],
  /// ring[i + 1] in ring_tets[i]); false when the ring is not closed (a boundary edge).
  bool edgeRing(uint32_t a, uint32_t b, std::vector<uint32_t>& ring_tets,
                std::vector<uint32_t>& ring);
  bool hasEdge(uint32_t a, uint32_t b);

  size_t flipCount() const { return flips_; }
  /// Change stamps, for callers that skip a test whose inputs have not changed: every change of
  /// a tet (removed, added, renamed, flipped) takes the next stamp and gives it to the tet's
  /// vertices. stamp() is the last one taken, changedAt(v) the last one given to v (0: none
  /// since build()). v's star, and with it its boundary faces, quadric and sharp edges, change
  /// only with a stamp of v.
  uint64_t stamp() const { return change_stamp_; }
  uint64_t changedAt(uint32_t v) const { return changed_at_[v]; }
  /// Refuse collapses that leave a vertex strictly between the kept planes whose neighbours all
  /// lie on one kept plane (removeIntermediateVertices turns this on).
  void setRefuseDeadEnds(bool on) { refuse_dead_ends_ = on; }

  /// Writes the alive tets (in their original order) and the vertices they use (in increasing
  /// index) back into `slab`, keeping its per-vertex arrays consistent.
  void writeBack(SlabMesh& slab);

 private:
  CollapseRefusal collapseOnce(uint32_t v, uint32_t u, PlaneFaceRule rule, int depth);
  /// The faces of v's star that contain v (three per tet) in face_scratch_,
  /// and in face_counts_[i] how many share face i's key, at the first of them (0 elsewhere).
  void countStarFaces(uint32_t v);
  /// All three vertices of f on the same kept plane (the slab's bottom or top).
  bool onKeptPlane(const Tri& f) const {
    const uint32_t p = plane_[f[0]];
    return (p == bottom_plane_ || p == top_plane_) && plane_[f[1]] == p && plane_[f[2]] == p;
  }
  /// A face of `changed` containing w has an edge w-x on w's kept plane with no face on the
  /// plane among `after` (w's boundary faces after the change): a ridge would be left.
  bool leavesRidgeAt(uint32_t w, const std::vector<Tri>& changed,
                     const std::vector<Tri>& after) const;
  bool allow_flips_ = true;  ///< collapseOnce may flip flat quads
  bool dry_run_ = false;     ///< collapseOnce stops before the commit
  bool flipQuad(uint32_t v, uint32_t u, uint32_t t1);
  bool boundaryIsOneDisk(uint32_t w, const std::vector<Tri>& faces);
  bool keepsPlaneFace(const std::vector<uint32_t>& from, uint32_t plane,
                      const std::vector<Tri>& removed);
  uint32_t tryFillTet(const Tri& face, uint32_t w);
  uint32_t addTet(uint32_t a, uint32_t b, uint32_t c, uint32_t d);
  bool boundaryIntersects(const Tri& face, const std::vector<uint32_t>& skip_ids);
  uint32_t gridFind(const Tri& face);
  uint32_t gridAdd(const Tri& face);
  void gridRemove(uint32_t id);
  void cellRange(const Tri& face, int lo[3], int hi[3]) const;

  size_t bottom_plane_ = 0, top_plane_ = 0;
  std::vector<double> pos_;
  std::vector<uint32_t> plane_;
  std::vector<uint32_t> tets_;
  std::vector<uint8_t> tet_alive_;
  size_t alive_tets_ = 0;
  std::vector<std::vector<uint32_t>> vertex_tets_;
  std::vector<uint32_t> adjacency_;
  std::vector<uint8_t> boundary_;
  bool quadrics_ = true;
  std::vector<Quadric> quadric_;  ///< per vertex, or empty without quadrics_
  /// Per vertex with sharp edges: the other ends (most engines have none, so a map).
  std::unordered_map<uint32_t, std::vector<uint32_t>> sharp_;
  std::vector<uint32_t>* sharpOf(uint32_t v) {
    auto it = sharp_.find(v);
    return it == sharp_.end() ? nullptr : &it->second;
  }
  size_t sharp_edge_count_ = 0;
  size_t flips_ = 0;
  uint64_t change_stamp_ = 0;
  std::vector<uint64_t> changed_at_;
  /// Takes the next change stamp for tet t's vertices (before or after it changes).
  void touchTet(uint32_t t) {
    ++change_stamp_;
    for (int k = 0; k < 4; ++k) changed_at_[tets_[4 * size_t(t) + k]] = change_stamp_;
  }
  // tryCollapse's orientation refusals: (v << 32 | u) and v's change stamp + 1 then (0: an empty
  // slot). That test reads v's star, u and the fixed positions only, so until v's stamp moves
  // the answer stands. A small direct-mapped table, made on the first tryCollapse after build():
  // a slot taken by another pair only costs a test again.
  struct OrientationRefusal {
    uint64_t key = 0;
    uint64_t stamp = 0;
  };
  std::vector<OrientationRefusal> orientation_refusals_;
  bool refuse_dead_ends_ = false;
  std::vector<uint32_t> dead_check_;
  std::vector<uint32_t> zero_tets_;

  // Boundary face grid.
  std::vector<Tri> faces_;
  std::vector<uint8_t> face_alive_;
  std::vector<uint32_t> face_stamp_;
  uint32_t face_stamp_value_ = 0;
  std::vector<std::vector<uint32_t>> cells_;
  /// Alive boundary faces' ids by their sorted vertices (gridFind in O(1)); a slot holds an id
  /// only, its key read from faces_ (a slot of the face-to-tets table was 20 bytes, the
  /// largest part of the engines' face index).
  FaceIdTable face_index_;
  double grid_origin_[3] = {0, 0, 0};
  double inv_cell_ = 1;
  int grid_dims_[3] = {1, 1, 1};

  // Scratch buffers reused by every collapse.
  std::vector<uint32_t> mark_v_, mark_uv_;
  uint32_t stamp_ = 0;
  std::vector<uint32_t> s_uv_, s_v_;
  std::vector<uint64_t> edges_v_, edges_uv_;
  std::vector<Tri> faces_v_, faces_u_, new_faces_;
  std::vector<uint64_t> bedges_u_;
  std::vector<uint32_t> vanish_ids_;
  std::vector<std::pair<uint64_t, Tri>> face_scratch_;
  std::vector<uint32_t> face_slots_, face_single_;  // boundaryFaces' table and its result
  std::vector<uint8_t> face_counts_;
  std::vector<Tri> contour_faces_;
  std::vector<uint32_t> ridge_scratch_;
  std::vector<Tri> ridge_faces_;
  std::vector<std::pair<uint32_t, int>> contour_scratch_;
  std::vector<uint32_t> query_;
  std::vector<uint32_t> carve_star_, carve_verts_;
  std::vector<Tri> carve_new_, carve_removed_, vertex_faces_;
  std::vector<std::pair<uint32_t, uint32_t>> cycle_;
  std::vector<uint8_t> carve_seen_;
};

/// Exact intersection of two triangles given by vertex indices into `pos` (xyz doubles):
/// triangles that share k vertices intersect when they meet outside the shared vertex / edge
/// (k = 3: always). Precondition: both non-degenerate.
bool trianglesIntersect(const double* pos, const Tri& a, const Tri& b);

}  // namespace tetlod::lod::detail
