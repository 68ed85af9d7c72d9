// Internal: the quality pass of a simplified slab (the layered simplifier's last step).
//
// The slab's tets span its two kept planes and the triangles on those planes are fixed (they are
// shared with the neighbouring slab or are the level's boundary). Every face with three vertices
// on one plane is therefore a boundary face of the slab, and every interior face and interior
// edge joins the two planes: flipping them changes neither plane nor the lateral boundary. The
// pass removes the worst tets by the two elementary flips (Klingner and Shewchuk's simplest
// operations, here without vertex moves or insertions):
//  - 2-3: an interior face xyz with apexes d and e becomes the three tets around the new edge de;
//  - 3-2: an interior edge ab with exactly three tets around it (link cde) becomes the two tets
//    acde and bcde;
//  - edge removal (Shewchuk 2002): an interior edge ab with 4 to 7 tets around it goes, and the
//    polygon of its ring is triangulated for the best smallest angle (a dynamic program over
//    the sub-polygons), each triangle joined to a and to b.
// A flip is taken only when every new tet is positively oriented (exact orient3d, the test that
// the new edge crosses the old face, or the old edge the new face) and the smallest dihedral
// angle of the new tets exceeds that of the old ones. Deterministic: the worst tet first, ties
// by index.
#pragma once

#include <algorithm>
#include <cstddef>

#include "tetlod/lod/slab_mesh.h"
#include "tetlod/lod/status.h"

namespace tetlod::lod::detail {

struct SlabQualityStats {
  size_t flips23 = 0;
  size_t flips32 = 0;
  size_t edge_removals = 0;  ///< edges with 4 or more tets around them removed
  size_t removal_old_tets = 0, removal_new_tets = 0;  ///< tets those replaced, and made
  double min_dihedral_before = 180;  ///< degrees, over the slab's tets
  double min_dihedral_after = 180;

  /// Adds another call's statistics (sums; minima of the angles).
  void add(const SlabQualityStats& o) {
    flips23 += o.flips23;
    flips32 += o.flips32;
    edge_removals += o.edge_removals;
    removal_old_tets += o.removal_old_tets;
    removal_new_tets += o.removal_new_tets;
    min_dihedral_before = std::min(min_dihedral_before, o.min_dihedral_before);
    min_dihedral_after = std::min(min_dihedral_after, o.min_dihedral_after);
  }
};

/// Flips interior faces and edges of `slab` while a tet with a dihedral angle below
/// `target_deg` can be improved (at most `max_passes` sweeps over the bad tets). The slab keeps
/// its vertices, its boundary triangles and the SlabMesh invariants. kInvalidArgument for a slab
/// whose tets do not form a conforming mesh (a face in more than two tets) or a non-positive tet.
Status improveSlabQuality(SlabMesh& slab, double target_deg, int max_passes,
                          SlabQualityStats* stats);

/// The smallest dihedral angle of the tet abcd in degrees (0 for a flat one).
double minDihedralDeg(const double a[3], const double b[3], const double c[3], const double d[3]);

}  // namespace tetlod::lod::detail
