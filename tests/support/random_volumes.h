// Seeded random label volumes for property tests: blobs with holes and tunnels, branching
// tubes, several components, one-voxel-thin parts, enclosed cavities and voxels touching only
// along an edge or at a corner. The same seed gives the same volume on every platform (own
// SplitMix64 generator, no std:: distributions).
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "tetlod/lod/label_volume.h"

namespace tetlod::test {

/// SplitMix64: small, fast, platform-independent.
class Rng {
 public:
  explicit Rng(uint64_t seed) : state_(seed) {}
  uint64_t next();
  /// Uniform in [0, 1).
  double uniform();
  /// Uniform integer in [lo, hi] (lo <= hi).
  int64_t range(int64_t lo, int64_t hi);
  bool chance(double p) { return uniform() < p; }

 private:
  uint64_t state_;
};

using Dims = std::array<int64_t, 3>;

/// An all-empty mask with the given grid.
lod::VoxelMask emptyMask(Dims dims, std::array<double, 3> spacing = {1.0, 1.0, 1.0},
                         std::array<double, 3> origin = {0.0, 0.0, 0.0});

/// Number of voxels with a nonzero value.
size_t countInside(const lod::VoxelMask& mask);

/// Union of random ellipsoids, minus random ball holes (some enclosed: cavities) and straight
/// tunnels along the axes (genus).
lod::VoxelMask randomBlobs(uint64_t seed, Dims dims);

/// Random-walk tubes of radius 0 (one voxel thin, often only diagonally connected) or 1,
/// branching; several components.
lod::VoxelMask randomBranches(uint64_t seed, Dims dims);

/// Independent voxels with probability `density`: many edge and corner contacts.
lod::VoxelMask randomNoise(uint64_t seed, Dims dims, double density);

/// Hollow boxes (walls 1 or 2 voxels thick) with enclosed cavities, some with a small blob
/// floating inside the cavity; separate components.
lod::VoxelMask randomShells(uint64_t seed, Dims dims);

/// One-voxel-thin plates and lines plus pairs of voxels touching only along an edge or only at
/// a corner.
lod::VoxelMask randomThinAndDiagonal(uint64_t seed, Dims dims);

/// One of the generators above chosen by `seed` (kind = seed % 5), with random small dims when
/// `dims` is all zero. `kind_name` receives the generator's name when not null.
lod::VoxelMask randomVolume(uint64_t seed, Dims dims = {0, 0, 0}, std::string* kind_name = nullptr);

/// A uint8 label volume holding `label` where the mask is inside and `background` elsewhere,
/// on the mask's grid.
lod::LabelVolume labelVolumeFromMask(const lod::VoxelMask& mask, uint8_t label,
                                     uint8_t background = 0);

}  // namespace tetlod::test
