// Voxel-set repairs the voxel mesher runs before meshing: well-composed repair (critical 2x2x2
// blocks filled, after Latecki's well-composed sets), face-connected components (largest kept),
// and enclosed cavities (background not face-connected to the outside, filled or kept).
//
// Every function works in place on a VoxelMask whose values are 0 or 1 and whose `inside` has
// exactly voxelCount() entries (asserted). Voxels outside the grid count as background, as if
// the grid were padded by one empty voxel on every side.
#pragma once

#include <cstddef>
#include <cstdint>

#include "tetlod/lod/label_volume.h"

namespace tetlod::lod {

/// Bit pattern of the 8 voxels around a grid vertex: bit dx + 2*dy + 4*dz is voxel
/// (a - 1 + dx, b - 1 + dy, c - 1 + dz) of vertex (a, b, c). True when the inside voxels, or
/// the outside ones, are not face-connected within the 2x2x2 block (an empty set is connected).
bool isCriticalPattern(uint8_t pattern);

/// Number of critical grid vertices of `mask` (vertices (a, b, c), 0 <= a <= dims[0], ...).
/// Zero means the set is well-composed: its boundary is a closed 2-manifold.
size_t countCriticalVertices(const VoxelMask& mask);

struct WellComposedStats {
  size_t blocks_filled = 0;  ///< critical 2x2x2 blocks filled
  size_t voxels_added = 0;   ///< voxels set from 0 to 1
};

/// Fills critical 2x2x2 blocks (their voxels inside the grid) until no critical vertex remains.
/// Only adds voxels. A worklist holds the vertices still to check: after a fill only the 26
/// vertices whose blocks share a voxel with the filled block are checked again. Terminates
/// because every fill adds at least one voxel.
WellComposedStats makeWellComposed(VoxelMask& mask);

struct ComponentStats {
  size_t components = 0;      ///< face-connected (6-connected) components found
  size_t removed = 0;         ///< components removed
  size_t voxels_removed = 0;  ///< voxels of the removed components
};

/// Counts the face-connected components and, when `keep_largest`, clears every component but the
/// largest (by voxel count; ties: the one whose first voxel in index order comes first).
/// If the set is well-composed it stays so: all inside voxels of a 2x2x2 block belong to one
/// component, so every block loses all its inside voxels or none.
ComponentStats keepLargestComponent(VoxelMask& mask, bool keep_largest);

struct CavityStats {
  size_t cavities = 0;      ///< background components not face-connected to the outside
  size_t cavity_voxels = 0; ///< voxels in them
};

/// Finds the enclosed cavities and, when `fill`, sets their voxels to 1. Filling keeps a
/// well-composed set well-composed (the background voxels of a block, with the padding, are
/// face-connected, so they belong to one background component: all filled or none).
CavityStats fillCavities(VoxelMask& mask, bool fill);

}  // namespace tetlod::lod
