// Layered model analysis: checks that a tet mesh is the paper's layered tetrahedral model
// (Hong, Yan, Shi 2000, section 2 and Fig. 3: every vertex on one of the planes z = const, every
// tet with its 4 vertices on two adjacent planes) and returns its planes, layers, tet types
// T0/T1/T2, the counts T_i and N0 of eq. 1-2, and the border / internal classification of
// section 3.1.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "tetlod/lod/mesh_check.h"
#include "tetlod/lod/status.h"
#include "tetlod/lod/tet_mesh.h"

namespace tetlod::lod {

/// The type of a layered tet by how many of its vertices lie on the upper / lower plane of its
/// layer (paper Fig. 5 names the matching surface triangles T0 and T1).
enum class LayeredTetType : uint8_t {
  kT0 = 0,  ///< 3 vertices on the upper plane, 1 on the lower
  kT1 = 1,  ///< 1 on the upper plane, 3 on the lower
  kT2 = 2,  ///< 2 and 2
};

struct LayeredModelOptions {
  /// Vertices whose z differ by at most this (mm) lie on the same plane (z values are chained:
  /// see clusterPlanes; a chain wider than the tolerance is not a plane). Negative: 1e-6 of the
  /// bounding-box diagonal, like CheckOptions::plane_tolerance. NaN: kInvalidArgument.
  double plane_tolerance = -1.0;
  /// The boundary faces and the border / internal classification (`boundary`, `border_faces`,
  /// `border_tets`, `border_tets_per_layer`). False: those are left empty (zero), for a caller
  /// that needs the planes and layers only (the layered simplifier's input model: 1 byte a tet
  /// and 8 a boundary face less); classifyCoreCells then refuses the model.
  bool border = true;
};

/// Most layers (planes - 1) of a layered model.
constexpr size_t kMaxLayers = 65535;

/// The layer structure of a layered tet mesh. Indices refer to the analysed mesh, which must stay
/// unchanged for them to keep their meaning (nothing here points into it).
struct LayeredModel {
  /// z_0 < z_1 < ... < z_LT: the mean z of the vertices on each plane (mm). L_T + 1 entries.
  std::vector<double> planes;
  double plane_tolerance = 0;  ///< the tolerance used (mm)
  /// Per vertex: the index of its plane. Vertices used by no tet get the plane they lie on too.
  std::vector<uint32_t> vertex_plane;
  /// Per tet: its layer i, between planes i and i + 1 (the paper's Tetra(i+1) of a slab). 16
  /// bits: a model has at most kMaxLayers layers.
  std::vector<size_t> tets_per_layer;    ///< T_i, L_T entries (0 for a layer no tet spans)
  size_t input_tets = 0;                 ///< N0 = sum of T_i = tetCount()
  size_t t0 = 0;                         ///< tets of type T0
  size_t t1 = 0;                         ///< tets of type T1
  size_t t2 = 0;                         ///< tets of type T2
  /// Per tet: bit f (1 << f) set when its face f (opposite local vertex f, as in BoundaryFace) is
  /// on the model's boundary surface. A tet is a border tet when this is nonzero, internal
  /// otherwise (paper section 3, Fig. 3).
  std::vector<uint8_t> border_faces;
  /// The boundary faces, outward (extractBoundary), in order of (tet, face).
  std::vector<BoundaryFace> boundary;
  size_t border_tets = 0;                     ///< tets with at least one boundary face
  std::vector<size_t> border_tets_per_layer;  ///< border tets in each layer, L_T entries

  /// L_T: the number of layers.
  size_t layerCount() const { return tets_per_layer.size(); }
  /// True when tet t has a face on the boundary. Precondition: t < tet count, and the model was
  /// analysed with its border (LayeredModelOptions::border).
  bool isBorder(size_t t) const { return border_faces[t] != 0; }
  /// The layer of tet t of the analysed mesh: the lower plane of its span. (Computed from
  /// vertex_plane and the mesh's tets: nothing is stored per tet for it.)
  uint32_t tetLayer(const TetMesh& mesh, size_t t) const {
    const uint32_t* q = &mesh.tets[4 * t];
    return std::min(std::min(vertex_plane[q[0]], vertex_plane[q[1]]),
                    std::min(vertex_plane[q[2]], vertex_plane[q[3]]));
  }
  /// T0 / T1 / T2 of tet t of the analysed mesh (by its vertices on its layer's upper plane).
  LayeredTetType tetType(const TetMesh& mesh, size_t t) const {
    const uint32_t layer = tetLayer(mesh, t);
    const uint32_t* q = &mesh.tets[4 * t];
    int upper = 0;
    for (int k = 0; k < 4; ++k) upper += vertex_plane[q[k]] == layer + 1;
    return upper == 3   ? LayeredTetType::kT0
           : upper == 1 ? LayeredTetType::kT1
                        : LayeredTetType::kT2;
  }
};

/// Analyses `mesh` as a layered model. The mesh may come from an untrusted file: nothing is read
/// out of bounds and nothing asserts. In this order:
/// - kInvalidMesh: positions not a multiple of 3 or tets not of 4 entries; kOutOfRange: more
///   than 2^30 - 1 tets or 2^32 - 1 vertices, or a tet index >= vertexCount(); kInvalidMesh: a
///   tet with a repeated index; kNonFinite: a NaN or infinite coordinate;
///   kInvalidArgument: a NaN tolerance. Each message names the first offending element.
/// - kOutOfRange (once the planes are found): more than kMaxLayers layers.
/// - kNotLayered: no tets, or the first tet (by index) that breaks the structure, named with its
///   vertices' z values and why (all four on one plane, spanning non-adjacent planes, or a
///   vertex on no plane); or a vertex used by no tet that is on no plane.
/// Orientation and conformity are not checked here (checkTetMesh does that); faces shared by
/// three or more tets are not boundary faces (see extractBoundary).
StatusOr<LayeredModel> analyzeLayeredModel(const TetMesh& mesh,
                                           const LayeredModelOptions& options = {});

}  // namespace tetlod::lod
