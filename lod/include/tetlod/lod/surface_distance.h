// Distances between the boundary surfaces of two meshes: the fidelity numbers of a level report
// (two-sided Hausdorff distance, mean distance) and the volume difference.
//
// The one-sided distance from A to B is max over points a of A of min over B of |a - b|. It is
// evaluated on a dense sample of A (every vertex, points along every edge and inside every
// triangle at a spacing of at most `sample_spacing`) against the exact closest point on B's
// triangles (found through a uniform grid), so it is a lower bound that converges to the true
// value as the spacing shrinks; the default spacing keeps it within 0.1 % of the bounding-box
// diagonal of A.
#pragma once

#include <cstddef>

#include "tetlod/lod/tet_mesh.h"

namespace tetlod::lod {

/// Options of the surface distance.
struct SurfaceDistanceOptions {
  /// Largest distance between neighbouring samples on a triangle (mm). Non-positive: 0.1 % of the
  /// larger bounding-box diagonal of the two surfaces.
  double sample_spacing = -1.0;
  /// Upper bound on the samples per surface; the spacing grows to respect it.
  size_t max_samples = size_t(1) << 23;
};

/// Distances between two surfaces (mm).
struct SurfaceDistance {
  double a_to_b = 0;      ///< max over samples of A of the distance to B
  double b_to_a = 0;      ///< max over samples of B of the distance to A
  double hausdorff = 0;   ///< max(a_to_b, b_to_a)
  double mean_a_to_b = 0; ///< area-weighted mean over A's samples
  double mean_b_to_a = 0;
  double diagonal = 0;    ///< bounding-box diagonal of A (mm), the reference for percentages
  size_t samples_a = 0;
  size_t samples_b = 0;
  double spacing = 0;     ///< the sample spacing used (mm)
};

/// Two-sided distance between triangle surfaces. Either surface empty: all distances infinite.
SurfaceDistance surfaceDistance(const TriangleMesh& a, const TriangleMesh& b,
                                const SurfaceDistanceOptions& options = {});

/// The boundary surface of a tet mesh (extractBoundary) as a TriangleMesh with only the vertices
/// it uses.
TriangleMesh boundarySurface(const TetMesh& mesh);

/// surfaceDistance between the boundary surfaces of two tet meshes.
SurfaceDistance boundaryDistance(const TetMesh& a, const TetMesh& b,
                                 const SurfaceDistanceOptions& options = {});

}  // namespace tetlod::lod
