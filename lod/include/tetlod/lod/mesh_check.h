// The tet mesh checker: everything a finite-element code or a collision system needs to trust a
// mesh, counted, with the first offending elements listed; plus its metrics (volumes, bounding
// box, dihedral angles, radius ratio) and the layer structure the paper's method requires.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "tetlod/lod/tet_mesh.h"

namespace tetlod::lod {

/// One outward boundary triangle: vertices counter-clockwise seen from outside, and the tet and
/// local face (the face opposite local vertex `face`, 0..3) it came from.
struct BoundaryFace {
  std::array<uint32_t, 3> v;
  uint32_t tet;
  uint8_t face;
};

/// Faces of the mesh used by exactly one tet, oriented outward, in order of (tet, face).
/// Faces used by three or more tets are not boundary faces and are not returned.
/// Precondition: indices in range (see checkTetMesh for untrusted meshes).
std::vector<BoundaryFace> extractBoundary(const TetMesh& mesh);

struct CheckOptions {
  /// Vertices whose z differ by at most this (mm) lie on the same plane. Negative: use 1e-6 of
  /// the bounding-box diagonal.
  double plane_tolerance = -1.0;
  /// How many offending elements to list per problem.
  size_t max_listed = 8;
  /// Compute dihedral angles and radius ratios (O(tets), but the slowest part).
  bool quality = true;
  /// Test the boundary surface for self-intersections (exact; candidate pairs from a uniform
  /// grid, O(boundary faces)). A mesh of positive tets can still overlap itself, or have two
  /// shells touching, when its boundary intersects itself.
  bool self_intersections = true;
  /// Threads for a mesh of more than 200 000 tets or used vertices: 0, one per hardware thread
  /// (at most 8). The report does not depend on it.
  unsigned threads = 0;
};

/// A count of problems and the first few elements (tet, vertex or face indices) showing them.
/// Edge lists (non_manifold_edges, misoriented_edges) hold edge keys: (a << 32) | b with a < b
/// the two vertex indices (see edgeKey / edgeKeyVertices).
struct ProblemList {
  size_t count = 0;
  std::vector<uint64_t> first;
  void add(uint64_t element, size_t max_listed) {
    ++count;
    if (first.size() < max_listed) first.push_back(element);
  }
};

/// Planes z = const found in a set of z values by chain clustering (the slice planes of the
/// paper's layered models, section 2).
struct PlaneClusters {
  std::vector<double> planes;  ///< mean z of each cluster, increasing
  std::vector<double> lows;    ///< smallest z of each cluster
  std::vector<double> highs;   ///< largest z of each cluster
  /// Index of the cluster holding `z`, a value that was clustered (for any other z: the last
  /// cluster whose low is <= z, 0 below the first). Precondition: planes not empty.
  size_t clusterOf(double z) const;
};

/// Sorts `zs` and starts a new cluster wherever two consecutive values differ by more than
/// `tolerance` (mm). A cluster wider than the tolerance (highs - lows > tolerance) is a chain of
/// close values, not one plane: callers decide whether that is acceptable (checkTetMesh: not
/// layered). Precondition: finite values, tolerance >= 0.
PlaneClusters clusterPlanes(std::vector<double> zs, double tolerance);

/// The layer structure of a mesh whose vertices lie on planes z = const (paper section 2).
struct LayerReport {
  bool layered = false;        ///< every vertex on a plane, every tet spans two adjacent planes
  std::vector<double> planes;  ///< distinct z values, increasing
  std::vector<size_t> tets_per_layer;  ///< T_i: tets between planes i and i+1
  size_t t0 = 0;                       ///< tets with 3 vertices on the upper plane, 1 on the lower
  size_t t1 = 0;                       ///< 1 upper, 3 lower
  size_t t2 = 0;                       ///< 2 and 2
  ProblemList not_spanning_adjacent;   ///< tets whose vertices are not on two adjacent planes
  std::string why_not;  ///< one sentence naming the first tet that breaks the structure
};

/// The dihedral angles (degrees) MeshReport::tets_below counts tets under.
constexpr std::array<double, 3> kSliverDegrees{1.0, 5.0, 10.0};

struct MeshReport {
  size_t vertices = 0;
  size_t tets = 0;

  // Validity: any nonzero count here makes the mesh invalid.
  ProblemList non_finite_vertices;  ///< NaN or infinite coordinate
  ProblemList out_of_range_tets;    ///< an index >= vertices
  ProblemList repeated_index_tets;  ///< two equal indices in one tet
  ProblemList inverted_tets;        ///< negative orientation (exact predicate)
  ProblemList degenerate_tets;      ///< zero volume (exact predicate)
  ProblemList unreferenced_vertices;
  ProblemList overshared_faces;       ///< faces shared by more than two tets (count of faces;
                                      ///< `first` lists tets using them)
  ProblemList non_manifold_edges;     ///< boundary edges not used by exactly two boundary faces
  ProblemList non_manifold_vertices;  ///< boundary vertices whose boundary star is not one disk
  ProblemList misoriented_edges;      ///< boundary edges not used equally often in each direction
  /// Pairs of boundary faces that share a point other than a common vertex or a common edge of
  /// both: two shells crossing or touching, a fold (faces on one edge, coplanar, same side), a
  /// face through another. `first` holds pair keys (i << 32) | j, i < j, of face indices in the
  /// order of extractBoundary (decode with edgeKeyVertices). Zero when not checked (see
  /// self_intersections_checked). Degenerate (collinear) faces are not tested: they belong to
  /// degenerate tets, reported above.
  ProblemList intersecting_faces;
  bool self_intersections_checked = false;  ///< CheckOptions::self_intersections was set
  bool size_mismatch = false;         ///< positions not a multiple of 3, tets not of 4, bad labels
  bool too_large = false;  ///< more than 2^30 tets or 2^32 vertices: topology was not checked

  // Boundary surface.
  size_t boundary_faces = 0;
  size_t boundary_edges = 0;
  size_t boundary_vertices = 0;
  bool closed = false;         ///< every boundary edge used by an even, nonzero number of faces
  bool edge_manifold = false;  ///< every boundary edge used by exactly two boundary faces
  bool vertex_manifold = false;
  bool oriented = false;  ///< each boundary edge used once in each direction

  // Topology.
  size_t components = 0;           ///< tet components connected through shared faces
  size_t boundary_components = 0;  ///< connected shells of the boundary surface
  /// Genus of each shell (from its Euler characteristic, valid for closed orientable shells).
  std::vector<int64_t> shell_genus;
  int64_t genus = 0;  ///< sum of shell genera

  LayerReport layers;

  // Metrics.
  std::array<double, 3> bbox_min{0, 0, 0};
  std::array<double, 3> bbox_max{0, 0, 0};
  double tet_volume = 0;       ///< sum of signed tet volumes (mm^3)
  double boundary_volume = 0;  ///< volume enclosed by the boundary (divergence theorem)
  double dihedral_min = 0;     ///< degrees
  double dihedral_p5 = 0;
  double dihedral_median = 0;
  double dihedral_max = 0;
  /// Tets whose smallest dihedral angle is below kSliverDegrees[k] (1, 5 and 10 degrees).
  std::array<size_t, 3> tets_below{0, 0, 0};
  double radius_ratio_min = 0;  ///< 3 * inradius / circumradius, 1 for a regular tet
  double radius_ratio_median = 0;

  /// No validity problem, and the boundary is closed, manifold and consistently oriented.
  bool valid() const;
  /// One-line reasons the mesh is invalid ("3 inverted tets (first: 12, 40, 77)"), empty if valid.
  std::vector<std::string> problems() const;
};

/// The key of the undirected edge (a, b) used in edge problem lists.
inline uint64_t edgeKey(uint32_t a, uint32_t b) {
  return a < b ? (uint64_t(a) << 32) | b : (uint64_t(b) << 32) | a;
}
/// The two vertices (smaller first) of an edge key.
inline std::array<uint32_t, 2> edgeKeyVertices(uint64_t key) {
  return {uint32_t(key >> 32), uint32_t(key & 0xffffffffu)};
}

/// Checks `mesh`, which may come from an untrusted file: never reads out of bounds, never asserts.
MeshReport checkTetMesh(const TetMesh& mesh, const CheckOptions& options = {});

/// The report as aligned human-readable text (what `tetlod check` prints).
std::string formatMeshReport(const MeshReport& report);

}  // namespace tetlod::lod
