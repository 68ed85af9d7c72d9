#include "tetlod/lod/label_volume.h"

#include <cassert>

namespace tetlod::lod {

size_t voxelTypeSize(VoxelType type) {
  switch (type) {
    case VoxelType::kUInt8:
    case VoxelType::kInt8: return 1;
    case VoxelType::kUInt16:
    case VoxelType::kInt16: return 2;
    case VoxelType::kUInt32:
    case VoxelType::kInt32:
    case VoxelType::kFloat32: return 4;
    case VoxelType::kFloat64: return 8;
  }
  return 1;
}

const char* voxelTypeName(VoxelType type) {
  switch (type) {
    case VoxelType::kUInt8: return "uint8";
    case VoxelType::kInt8: return "int8";
    case VoxelType::kUInt16: return "uint16";
    case VoxelType::kInt16: return "int16";
    case VoxelType::kUInt32: return "uint32";
    case VoxelType::kInt32: return "int32";
    case VoxelType::kFloat32: return "float32";
    case VoxelType::kFloat64: return "float64";
  }
  return "unknown";
}

namespace {
template <typename T>
double load(const uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return double(v);
}
}  // namespace

double LabelVolume::value(size_t idx) const {
  assert(idx < voxelCount());
  const uint8_t* p = data.data() + idx * voxelTypeSize(type);
  switch (type) {
    case VoxelType::kUInt8: return *p;
    case VoxelType::kInt8: return double(int8_t(*p));
    case VoxelType::kUInt16: return load<uint16_t>(p);
    case VoxelType::kInt16: return load<int16_t>(p);
    case VoxelType::kUInt32: return load<uint32_t>(p);
    case VoxelType::kInt32: return load<int32_t>(p);
    case VoxelType::kFloat32: return load<float>(p);
    case VoxelType::kFloat64: return load<double>(p);
  }
  return 0.0;
}

}  // namespace tetlod::lod
