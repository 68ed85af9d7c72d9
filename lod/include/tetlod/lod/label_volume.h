// LabelVolume: a segmented (or intensity) image on a regular grid.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace tetlod::lod {

/// Storage type of the voxels, as read from the file (no conversion on load).
enum class VoxelType { kUInt8, kInt8, kUInt16, kInt16, kUInt32, kInt32, kFloat32, kFloat64 };

/// Size in bytes of one voxel of `type`.
size_t voxelTypeSize(VoxelType type);
/// "uint8", "int16", ...
const char* voxelTypeName(VoxelType type);

/// A 3D image. Voxel (i, j, k) is stored at index i + dims[0] * (j + dims[1] * k), so k is the
/// slice index: slices are the planes z = origin[2] + k * spacing[2].
///
/// Geometry: the centre of voxel (i, j, k) is at origin + (i*sx, j*sy, k*sz) in the volume's own
/// axis frame, in millimetres. `direction` holds the file's direction cosines (columns are the
/// i, j, k axes in scanner space); tetlod meshes in the axis frame and keeps slices as z planes,
/// so `direction` is informational. spacing is always positive: readers that see a negative
/// step flip that axis in memory so that the data stays in increasing-coordinate order.
struct LabelVolume {
  std::array<int64_t, 3> dims{0, 0, 0};
  std::array<double, 3> spacing{1.0, 1.0, 1.0};
  std::array<double, 3> origin{0.0, 0.0, 0.0};
  std::array<double, 9> direction{1, 0, 0, 0, 1, 0, 0, 0, 1};  ///< row-major 3x3
  VoxelType type = VoxelType::kUInt8;
  /// dims[0]*dims[1]*dims[2]*voxelTypeSize(type) bytes, native (little-endian) byte order.
  std::vector<uint8_t> data;

  size_t voxelCount() const { return size_t(dims[0]) * size_t(dims[1]) * size_t(dims[2]); }
  size_t index(int64_t i, int64_t j, int64_t k) const {
    return size_t(i + dims[0] * (j + dims[1] * k));
  }
  /// Value of voxel `idx` converted to double. Precondition: idx < voxelCount().
  double value(size_t idx) const;
};

/// A binary mask on the same grid as a LabelVolume (1 = inside the model).
struct VoxelMask {
  std::array<int64_t, 3> dims{0, 0, 0};
  std::array<double, 3> spacing{1.0, 1.0, 1.0};
  std::array<double, 3> origin{0.0, 0.0, 0.0};
  std::vector<uint8_t> inside;  ///< 0 or 1 per voxel, same indexing as LabelVolume

  size_t voxelCount() const { return size_t(dims[0]) * size_t(dims[1]) * size_t(dims[2]); }
  size_t index(int64_t i, int64_t j, int64_t k) const {
    return size_t(i + dims[0] * (j + dims[1] * k));
  }
};

}  // namespace tetlod::lod
