// Seeded random label volumes for property tests (see random_volumes.h).
#include "random_volumes.h"

#include <algorithm>
#include <cmath>

namespace tetlod::test {

uint64_t Rng::next() {
  uint64_t z = (state_ += 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

double Rng::uniform() { return double(next() >> 11) * (1.0 / 9007199254740992.0); }

int64_t Rng::range(int64_t lo, int64_t hi) {
  return lo + int64_t(next() % uint64_t(hi - lo + 1));
}

lod::VoxelMask emptyMask(Dims dims, std::array<double, 3> spacing, std::array<double, 3> origin) {
  lod::VoxelMask mask;
  mask.dims = dims;
  mask.spacing = spacing;
  mask.origin = origin;
  mask.inside.assign(mask.voxelCount(), 0);
  return mask;
}

size_t countInside(const lod::VoxelMask& mask) {
  size_t n = 0;
  for (uint8_t x : mask.inside) n += x != 0;
  return n;
}

namespace {

void setVoxel(lod::VoxelMask& m, int64_t i, int64_t j, int64_t k, uint8_t value) {
  if (i < 0 || j < 0 || k < 0 || i >= m.dims[0] || j >= m.dims[1] || k >= m.dims[2]) return;
  m.inside[m.index(i, j, k)] = value;
}

// Sets every voxel whose centre lies in the axis-aligned ellipsoid (centre c, radii r).
void paintEllipsoid(lod::VoxelMask& m, const double c[3], const double r[3], uint8_t value) {
  for (int64_t k = int64_t(std::floor(c[2] - r[2])); k <= int64_t(std::ceil(c[2] + r[2])); ++k) {
    for (int64_t j = int64_t(std::floor(c[1] - r[1])); j <= int64_t(std::ceil(c[1] + r[1])); ++j) {
      for (int64_t i = int64_t(std::floor(c[0] - r[0])); i <= int64_t(std::ceil(c[0] + r[0]));
           ++i) {
        const double dx = (double(i) - c[0]) / r[0], dy = (double(j) - c[1]) / r[1],
                     dz = (double(k) - c[2]) / r[2];
        if (dx * dx + dy * dy + dz * dz <= 1.0) setVoxel(m, i, j, k, value);
      }
    }
  }
}

void paintBox(lod::VoxelMask& m, const int64_t lo[3], const int64_t hi[3], uint8_t value) {
  for (int64_t k = lo[2]; k <= hi[2]; ++k) {
    for (int64_t j = lo[1]; j <= hi[1]; ++j) {
      for (int64_t i = lo[0]; i <= hi[0]; ++i) setVoxel(m, i, j, k, value);
    }
  }
}

double randomCoord(Rng& rng, int64_t extent) { return rng.uniform() * double(extent - 1); }

}  // namespace

lod::VoxelMask randomBlobs(uint64_t seed, Dims dims) {
  Rng rng(seed);
  lod::VoxelMask m = emptyMask(dims, {0.8, 0.7, 1.5}, {-3.0, 2.0, 10.0});
  const int blobs = int(rng.range(1, 4));
  for (int b = 0; b < blobs; ++b) {
    double c[3], r[3];
    for (int a = 0; a < 3; ++a) {
      c[a] = randomCoord(rng, dims[a]);
      r[a] = 1.0 + rng.uniform() * 0.45 * double(dims[a]);
    }
    paintEllipsoid(m, c, r, 1);
  }
  const int holes = int(rng.range(0, 4));
  for (int h = 0; h < holes; ++h) {
    double c[3], r[3];
    for (int a = 0; a < 3; ++a) {
      c[a] = randomCoord(rng, dims[a]);
      r[a] = 0.6 + rng.uniform() * 2.0;
    }
    paintEllipsoid(m, c, r, 0);
  }
  const int tunnels = int(rng.range(0, 2));
  for (int t = 0; t < tunnels; ++t) {
    const int axis = int(rng.range(0, 2));
    int64_t lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      if (a == axis) {
        lo[a] = 0;
        hi[a] = dims[a] - 1;
      } else {
        lo[a] = rng.range(0, dims[a] - 1);
        hi[a] = lo[a] + rng.range(0, 1);
      }
    }
    paintBox(m, lo, hi, 0);
  }
  return m;
}

lod::VoxelMask randomBranches(uint64_t seed, Dims dims) {
  Rng rng(seed);
  lod::VoxelMask m = emptyMask(dims, {1.0, 1.0, 2.0});
  const int walks = int(rng.range(1, 5));
  for (int w = 0; w < walks; ++w) {
    int64_t p[3];
    for (int a = 0; a < 3; ++a) p[a] = rng.range(0, dims[a] - 1);
    const int radius = int(rng.range(0, 1));
    const int steps = int(rng.range(5, 40));
    for (int s = 0; s < steps; ++s) {
      if (radius == 0) {
        setVoxel(m, p[0], p[1], p[2], 1);
      } else {
        const int64_t lo[3] = {p[0] - 1, p[1] - 1, p[2] - 1}, hi[3] = {p[0] + 1, p[1] + 1, p[2] + 1};
        paintBox(m, lo, hi, 1);
      }
      // Steps along one axis or diagonally (diagonal steps of thin walks touch only at edges).
      for (int a = 0; a < 3; ++a) {
        if (rng.chance(0.5)) p[a] = std::clamp<int64_t>(p[a] + rng.range(-1, 1), 0, dims[a] - 1);
      }
      if (rng.chance(0.1)) {  // branch: jump back to an earlier point is emulated by a new walk
        for (int a = 0; a < 3; ++a) {
          p[a] = std::clamp<int64_t>(p[a] + rng.range(-2, 2), 0, dims[a] - 1);
        }
      }
    }
  }
  return m;
}

lod::VoxelMask randomNoise(uint64_t seed, Dims dims, double density) {
  Rng rng(seed);
  lod::VoxelMask m = emptyMask(dims, {0.5, 0.5, 1.0});
  for (uint8_t& x : m.inside) x = rng.chance(density) ? 1 : 0;
  return m;
}

lod::VoxelMask randomShells(uint64_t seed, Dims dims) {
  Rng rng(seed);
  lod::VoxelMask m = emptyMask(dims, {1.0, 1.0, 1.0});
  const int shells = int(rng.range(1, 3));
  for (int s = 0; s < shells; ++s) {
    int64_t lo[3], hi[3];
    const int64_t wall = rng.range(1, 2);
    for (int a = 0; a < 3; ++a) {
      const int64_t size = rng.range(2 * wall + 1, std::max<int64_t>(2 * wall + 1, dims[a] / 2));
      lo[a] = rng.range(0, std::max<int64_t>(0, dims[a] - size));
      hi[a] = lo[a] + size - 1;
    }
    paintBox(m, lo, hi, 1);
    const int64_t in_lo[3] = {lo[0] + wall, lo[1] + wall, lo[2] + wall};
    const int64_t in_hi[3] = {hi[0] - wall, hi[1] - wall, hi[2] - wall};
    paintBox(m, in_lo, in_hi, 0);
    // A floating island inside the cavity, separated from the wall by at least one voxel.
    if (rng.chance(0.5) && in_hi[0] - in_lo[0] >= 2 && in_hi[1] - in_lo[1] >= 2 &&
        in_hi[2] - in_lo[2] >= 2) {
      setVoxel(m, (in_lo[0] + in_hi[0]) / 2, (in_lo[1] + in_hi[1]) / 2, (in_lo[2] + in_hi[2]) / 2,
               1);
    }
  }
  return m;
}

lod::VoxelMask randomThinAndDiagonal(uint64_t seed, Dims dims) {
  Rng rng(seed);
  lod::VoxelMask m = emptyMask(dims, {0.6, 0.6, 1.2});
  const int parts = int(rng.range(1, 6));
  for (int part = 0; part < parts; ++part) {
    int64_t p[3];
    for (int a = 0; a < 3; ++a) p[a] = rng.range(0, dims[a] - 1);
    switch (rng.range(0, 3)) {
      case 0: {  // one-voxel-thin plate
        const int axis = int(rng.range(0, 2));
        int64_t lo[3], hi[3];
        for (int a = 0; a < 3; ++a) {
          lo[a] = a == axis ? p[a] : std::max<int64_t>(0, p[a] - rng.range(0, 3));
          hi[a] = a == axis ? p[a] : p[a] + rng.range(0, 3);
        }
        paintBox(m, lo, hi, 1);
        break;
      }
      case 1: {  // one-voxel-thin line
        const int axis = int(rng.range(0, 2));
        int64_t lo[3] = {p[0], p[1], p[2]}, hi[3] = {p[0], p[1], p[2]};
        hi[axis] += rng.range(1, 6);
        paintBox(m, lo, hi, 1);
        break;
      }
      case 2: {  // edge contact: (0,0,0) and (1,1,0) in some axis pair
        const int a = int(rng.range(0, 2)), b = (a + 1) % 3;
        int64_t q[3] = {p[0], p[1], p[2]};
        setVoxel(m, q[0], q[1], q[2], 1);
        q[a] += 1;
        q[b] += 1;
        setVoxel(m, q[0], q[1], q[2], 1);
        break;
      }
      default:  // corner contact
        setVoxel(m, p[0], p[1], p[2], 1);
        setVoxel(m, p[0] + 1, p[1] + 1, p[2] + 1, 1);
        break;
    }
  }
  return m;
}

lod::VoxelMask randomVolume(uint64_t seed, Dims dims, std::string* kind_name) {
  Rng rng(seed * 7919 + 13);
  if (dims[0] == 0 && dims[1] == 0 && dims[2] == 0) {
    dims = {rng.range(3, 14), rng.range(3, 14), rng.range(2, 10)};
  }
  const char* names[] = {"blobs", "branches", "noise", "shells", "thin+diagonal"};
  const int kind = int(seed % 5);
  if (kind_name) *kind_name = names[kind];
  switch (kind) {
    case 0: return randomBlobs(seed, dims);
    case 1: return randomBranches(seed, dims);
    case 2: return randomNoise(seed, dims, 0.15 + 0.5 * rng.uniform());
    case 3: return randomShells(seed, dims);
    default: return randomThinAndDiagonal(seed, dims);
  }
}

lod::LabelVolume labelVolumeFromMask(const lod::VoxelMask& mask, uint8_t label,
                                     uint8_t background) {
  lod::LabelVolume volume;
  volume.dims = mask.dims;
  volume.spacing = mask.spacing;
  volume.origin = mask.origin;
  volume.type = lod::VoxelType::kUInt8;
  volume.data.resize(mask.inside.size());
  for (size_t i = 0; i < mask.inside.size(); ++i) {
    volume.data[i] = mask.inside[i] ? label : background;
  }
  return volume;
}

}  // namespace tetlod::test
