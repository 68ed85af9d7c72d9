// Internal: the metric half of checkTetMesh (volumes, dihedral angles, radius ratios).
#pragma once

#include <cstdint>
#include <vector>

#include "tetlod/lod/mesh_check.h"

namespace tetlod::lod::detail {

/// Fills report.tet_volume and, when `quality`, the dihedral angle and radius ratio statistics,
/// over the tets with usable[t] != 0 (indices in range, distinct, coordinates finite).
/// `max_threads`: as CheckOptions::threads.
void computeTetMetrics(const TetMesh& mesh, const std::vector<uint8_t>& usable, bool quality,
                       unsigned max_threads, MeshReport& report);

/// Volume enclosed by outward triangles (divergence theorem), computed relative to `origin` to
/// limit cancellation. Precondition: indices in range.
double enclosedVolume(const TetMesh& mesh, const std::vector<BoundaryFace>& faces,
                      const double origin[3]);

}  // namespace tetlod::lod::detail
