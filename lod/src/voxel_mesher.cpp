// The voxel mesher (see voxel_mesher.h): selection, block-majority downsampling, repairs
// (voxel_repair.h), then the layered tet mesh.
//
// Meshing follows the paper's input model (Hong, Yan, Shi 2000, section 2 and Fig. 2): every
// kept voxel is a hexahedron between slice planes k and k+1, split here into the 6 tets of the
// Kuhn (Freudenthal) subdivision around the diagonal (0,0,0)-(1,1,1). The split is the same in
// every voxel, so two neighbours cut their shared face along the same diagonal and the mesh is
// conforming. Each tet has its 4 vertices on the two planes of its voxel: 2 tets of type T0
// (3 upper, 1 lower), 2 of T1 and 2 of T2.
//
// Memory: two passes over the mask. The first counts kept voxels and distinct corners plane by
// plane, so the output arrays are reserved exactly; the second numbers the corners of plane
// k+1 in a (dims[0]+1) x (dims[1]+1) id plane while the voxels of slice k are emitted, keeping
// only the id planes k and k+1 alive. No hash map, no per-vertex index of the whole grid.
#include "tetlod/lod/voxel_mesher.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <cstdint>
#include <cstring>
#include <limits>
#include <map>
#include <sstream>

#include "tetlod/lod/voxel_repair.h"
#include "cube_split.h"

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace tetlod::lod {

namespace {

using detail::formatNumber;

// Dimensions positive and their product equal to `size`, without overflow.
Status checkGrid(const std::array<int64_t, 3>& dims, size_t size, size_t bytes_per_voxel,
                 const char* what) {
  if (dims[0] <= 0 || dims[1] <= 0 || dims[2] <= 0) {
    return Status(StatusCode::kInvalidArgument,
                  std::string(what) + " is empty: dimensions " + std::to_string(dims[0]) + " x " +
                      std::to_string(dims[1]) + " x " + std::to_string(dims[2]));
  }
  size_t count = 1;
  for (int64_t d : dims) {
    if (size_t(d) > std::numeric_limits<size_t>::max() / count) {
      return Status(StatusCode::kInvalidArgument, std::string(what) + " dimensions overflow");
    }
    count *= size_t(d);
  }
  if (count > std::numeric_limits<size_t>::max() / bytes_per_voxel ||
      count * bytes_per_voxel != size) {
    return Status(StatusCode::kInvalidArgument,
                  std::string(what) + " holds " + std::to_string(size) + " bytes, expected " +
                      std::to_string(count) + " voxels of " + std::to_string(bytes_per_voxel) +
                      " byte(s)");
  }
  return Status::ok();
}

// Calls f(index, value) for every voxel, converting to double once per voxel.
template <typename F>
void forEachValue(const LabelVolume& volume, F&& f) {
  const size_t n = volume.voxelCount();
  auto run = [&](auto tag) {
    using T = decltype(tag);
    const uint8_t* p = volume.data.data();
    for (size_t i = 0; i < n; ++i) {
      T x;
      std::memcpy(&x, p + i * sizeof(T), sizeof(T));
      f(i, double(x));
    }
  };
  switch (volume.type) {
    case VoxelType::kUInt8: run(uint8_t{}); break;
    case VoxelType::kInt8: run(int8_t{}); break;
    case VoxelType::kUInt16: run(uint16_t{}); break;
    case VoxelType::kInt16: run(int16_t{}); break;
    case VoxelType::kUInt32: run(uint32_t{}); break;
    case VoxelType::kInt32: run(int32_t{}); break;
    case VoxelType::kFloat32: run(float{}); break;
    case VoxelType::kFloat64: run(double{}); break;
  }
}

// "labels present: 0 (1200 voxels), 255 (31 voxels)", at most kMaxListed values, smallest first.
std::string describeValuesPresent(const LabelVolume& volume) {
  constexpr size_t kMaxListed = 20;
  std::map<double, size_t> counts;
  bool more = false;
  if (volume.type == VoxelType::kUInt8) {
    std::array<size_t, 256> histogram{};
    for (uint8_t x : volume.data) ++histogram[x];
    for (int x = 0; x < 256; ++x) {
      if (!histogram[x]) continue;
      if (counts.size() == kMaxListed) {
        more = true;
        break;
      }
      counts[double(x)] = histogram[x];
    }
  } else {
    forEachValue(volume, [&](size_t, double x) {
      if (std::isnan(x)) return;
      auto it = counts.find(x);
      if (it != counts.end()) {
        ++it->second;
      } else if (counts.size() < kMaxListed) {
        counts[x] = 1;
      } else {
        more = true;
      }
    });
  }
  std::string text = "labels present: ";
  bool first = true;
  for (const auto& [value, count] : counts) {
    if (!first) text += ", ";
    first = false;
    text += formatNumber(value) + " (" + std::to_string(count) + " voxels)";
  }
  if (counts.empty()) text += "none";
  if (more) text += ", and more (only the first " + std::to_string(kMaxListed) + " listed)";
  return text;
}

std::string describeSelection(const VoxelSelection& selection) {
  if (!selection.labels.empty()) {
    std::string text = selection.labels.size() == 1 ? "label " : "labels ";
    for (size_t i = 0; i < selection.labels.size(); ++i) {
      if (i) text += ", ";
      text += formatNumber(selection.labels[i]);
    }
    return text;
  }
  return "threshold >= " + formatNumber(*selection.threshold);
}

// Voxels with a nonzero value.
size_t countInside(const std::vector<uint8_t>& inside) {
  size_t count = 0;
  for (uint8_t x : inside) count += x != 0;
  return count;
}

// Corners of plane `k` (0..nz) used by a kept voxel of slice k-1 or k: used[b * (nx+1) + a].
// `either` is scratch of nx*ny. Returns the number of used corners.
size_t planeCorners(const VoxelMask& m, int64_t k, std::vector<uint8_t>& either,
                    std::vector<uint8_t>& used) {
  const int64_t nx = m.dims[0], ny = m.dims[1], nz = m.dims[2];
  const size_t slice = size_t(nx) * size_t(ny);
  const uint8_t* below = k > 0 ? m.inside.data() + size_t(k - 1) * slice : nullptr;
  const uint8_t* above = k < nz ? m.inside.data() + size_t(k) * slice : nullptr;
  for (size_t s = 0; s < slice; ++s) {
    either[s] = uint8_t((below ? below[s] : 0) | (above ? above[s] : 0));
  }
  size_t count = 0;
  const size_t cx = size_t(nx) + 1;
  for (int64_t b = 0; b <= ny; ++b) {
    const uint8_t* ra = b > 0 ? either.data() + size_t(b - 1) * size_t(nx) : nullptr;
    const uint8_t* rb = b < ny ? either.data() + size_t(b) * size_t(nx) : nullptr;
    uint8_t* out = used.data() + size_t(b) * cx;
    uint8_t prev = 0;
    for (int64_t a = 0; a <= nx; ++a) {
      uint8_t cur = 0;
      if (a < nx) cur = uint8_t((ra ? ra[a] : 0) | (rb ? rb[a] : 0));
      out[a] = uint8_t(prev | cur);
      count += out[a];
      prev = cur;
    }
  }
  return count;
}

using detail::kCubeTets;

// Asks the kernel to back the untouched output buffer with transparent huge pages. Where a page
// fault is expensive (virtual machines: ~10-30 us per 4 KiB fault measured on the benchmark
// host), first-touch faults otherwise dominate the meshing time of a large mesh. Only advice:
// failure or a kernel without THP changes nothing but speed.
template <typename T>
void adviseHugePages(std::vector<T>& buffer) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr uintptr_t kHuge = uintptr_t(2) << 20;
  const uintptr_t begin = reinterpret_cast<uintptr_t>(buffer.data());
  const uintptr_t end = begin + buffer.capacity() * sizeof(T);
  const uintptr_t first = (begin + kHuge - 1) & ~(kHuge - 1), last = end & ~(kHuge - 1);
  if (last > first) madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
#else
  (void)buffer;
#endif
}

// Meshes every voxel of `m` (values 0/1). Fails only when the vertex count exceeds uint32.
Status buildMesh(const VoxelMask& m, TetMesh& mesh, size_t& layers) {
  const int64_t nx = m.dims[0], ny = m.dims[1], nz = m.dims[2];
  const size_t slice = size_t(nx) * size_t(ny);
  const size_t plane = (size_t(nx) + 1) * (size_t(ny) + 1);
  std::vector<uint8_t> either(slice), used(plane);

  // Pass 1: exact sizes.
  size_t voxels = 0, corners = 0;
  layers = 0;
  for (int64_t k = 0; k < nz; ++k) {
    const uint8_t* s = m.inside.data() + size_t(k) * slice;
    size_t in_slice = 0;
    for (size_t x = 0; x < slice; ++x) in_slice += s[x];
    voxels += in_slice;
    layers += in_slice > 0;
  }
  for (int64_t k = 0; k <= nz; ++k) corners += planeCorners(m, k, either, used);
  if (corners > size_t(std::numeric_limits<uint32_t>::max())) {
    return Status(StatusCode::kOutOfRange,
                  "the mesh would have " + std::to_string(corners) +
                      " vertices, more than 2^32 - 1 (downsample the volume)");
  }
  mesh.positions.clear();
  mesh.tets.clear();
  mesh.tet_labels.clear();
  mesh.positions.reserve(3 * corners);
  mesh.tets.reserve(24 * voxels);
  adviseHugePages(mesh.positions);
  adviseHugePages(mesh.tets);

  // Pass 2: number corners plane by plane, emit the voxels of slice k between id planes.
  std::vector<uint32_t> lower(plane, 0), upper(plane, 0);
  uint32_t next_id = 0;
  const size_t cx = size_t(nx) + 1;
  auto numberPlane = [&](int64_t k, std::vector<uint32_t>& ids) {
    planeCorners(m, k, either, used);
    const float z = float(m.origin[2] + (double(k) - 0.5) * m.spacing[2]);
    for (int64_t b = 0; b <= ny; ++b) {
      const float y = float(m.origin[1] + (double(b) - 0.5) * m.spacing[1]);
      const uint8_t* u = used.data() + size_t(b) * cx;
      uint32_t* id = ids.data() + size_t(b) * cx;
      for (int64_t a = 0; a <= nx; ++a) {
        if (!u[a]) continue;
        id[a] = next_id++;
        const float xyz[3] = {float(m.origin[0] + (double(a) - 0.5) * m.spacing[0]), y, z};
        mesh.positions.insert(mesh.positions.end(), xyz, xyz + 3);
      }
    }
  };
  numberPlane(0, lower);
  for (int64_t k = 0; k < nz; ++k) {
    numberPlane(k + 1, upper);
    const uint8_t* s = m.inside.data() + size_t(k) * slice;
    for (int64_t j = 0; j < ny; ++j) {
      const uint8_t* row = s + size_t(j) * size_t(nx);
      const uint32_t* lo0 = lower.data() + size_t(j) * cx;
      const uint32_t* lo1 = lo0 + cx;
      const uint32_t* up0 = upper.data() + size_t(j) * cx;
      const uint32_t* up1 = up0 + cx;
      for (int64_t i = 0; i < nx; ++i) {
        if (!row[i]) continue;
        const uint32_t c[8] = {lo0[i], lo0[i + 1], lo1[i], lo1[i + 1],
                               up0[i], up0[i + 1], up1[i], up1[i + 1]};
        uint32_t out[24];
        for (int t = 0; t < 6; ++t) {
          for (int v = 0; v < 4; ++v) out[4 * t + v] = c[kCubeTets[t][v]];
        }
        mesh.tets.insert(mesh.tets.end(), out, out + 24);
      }
    }
    std::swap(lower, upper);
  }
  return Status::ok();
}

}  // namespace

StatusOr<VoxelMask> selectVoxels(const LabelVolume& volume, const VoxelSelection& selection) {
  TETLOD_RETURN_IF_ERROR(
      checkGrid(volume.dims, volume.data.size(), voxelTypeSize(volume.type), "the volume"));
  if (selection.labels.empty() && !selection.threshold) {
    return Status(StatusCode::kInvalidArgument,
                  "empty voxel selection: give one or more labels or a threshold");
  }
  if (!selection.labels.empty() && selection.threshold) {
    return Status(StatusCode::kInvalidArgument,
                  "ambiguous voxel selection: give labels or a threshold, not both");
  }
  if (selection.threshold && std::isnan(*selection.threshold)) {
    return Status(StatusCode::kInvalidArgument, "the selection threshold is NaN");
  }
  VoxelMask mask;
  mask.dims = volume.dims;
  mask.spacing = volume.spacing;
  mask.origin = volume.origin;
  const size_t n = volume.voxelCount();
  mask.inside.assign(n, 0);
  size_t selected = 0;
  if (volume.type == VoxelType::kUInt8) {
    std::array<uint8_t, 256> take{};
    for (int x = 0; x < 256; ++x) {
      if (selection.threshold) {
        take[x] = double(x) >= *selection.threshold;
      } else {
        take[x] = std::find(selection.labels.begin(), selection.labels.end(), double(x)) !=
                  selection.labels.end();
      }
    }
    const uint8_t* p = volume.data.data();
    for (size_t i = 0; i < n; ++i) {
      mask.inside[i] = take[p[i]];
      selected += mask.inside[i];
    }
  } else {
    forEachValue(volume, [&](size_t i, double x) {
      bool take = selection.threshold
                      ? x >= *selection.threshold
                      : std::find(selection.labels.begin(), selection.labels.end(), x) !=
                            selection.labels.end();
      mask.inside[i] = take;
      selected += take;
    });
  }
  if (selected == 0) {
    return Status(StatusCode::kInvalidArgument, describeSelection(selection) +
                                                    " selects no voxel; " +
                                                    describeValuesPresent(volume));
  }
  return mask;
}

StatusOr<VoxelMask> downsampleMajority(const VoxelMask& mask, std::array<int, 3> factors) {
  TETLOD_RETURN_IF_ERROR(checkGrid(mask.dims, mask.inside.size(), 1, "the mask"));
  for (int axis = 0; axis < 3; ++axis) {
    if (factors[axis] < 1) {
      return Status(StatusCode::kInvalidArgument,
                    "downsampling factor " + std::string(1, "xyz"[axis]) + " = " +
                        std::to_string(factors[axis]) + ", expected >= 1");
    }
  }
  const int64_t nx = mask.dims[0], ny = mask.dims[1], nz = mask.dims[2];
  const int64_t fx = factors[0], fy = factors[1], fz = factors[2];
  VoxelMask out;
  out.dims = {(nx + fx - 1) / fx, (ny + fy - 1) / fy, (nz + fz - 1) / fz};
  for (int axis = 0; axis < 3; ++axis) {
    out.spacing[axis] = mask.spacing[axis] * factors[axis];
    out.origin[axis] = mask.origin[axis] + 0.5 * (factors[axis] - 1) * mask.spacing[axis];
  }
  const int64_t ox = out.dims[0], oy = out.dims[1], oz = out.dims[2];
  out.inside.assign(size_t(ox) * size_t(oy) * size_t(oz), 0);
  std::vector<uint64_t> counts(size_t(ox) * size_t(oy));
  for (int64_t K = 0; K < oz; ++K) {
    std::fill(counts.begin(), counts.end(), 0);
    const int64_t k_end = std::min(nz, (K + 1) * fz);
    for (int64_t k = K * fz; k < k_end; ++k) {
      for (int64_t j = 0; j < ny; ++j) {
        const uint8_t* row = mask.inside.data() + mask.index(0, j, k);
        uint64_t* acc = counts.data() + size_t(j / fy) * size_t(ox);
        for (int64_t I = 0; I < ox; ++I) {
          const int64_t i_end = std::min(nx, (I + 1) * fx);
          uint64_t c = 0;
          for (int64_t i = I * fx; i < i_end; ++i) c += row[i] != 0;
          acc[I] += c;
        }
      }
    }
    const uint64_t wz = uint64_t(k_end - K * fz);
    for (int64_t J = 0; J < oy; ++J) {
      const uint64_t wy = uint64_t(std::min(ny, (J + 1) * fy) - J * fy);
      for (int64_t I = 0; I < ox; ++I) {
        const uint64_t wx = uint64_t(std::min(nx, (I + 1) * fx) - I * fx);
        const uint64_t covered = wx * wy * wz;
        out.inside[out.index(I, J, K)] = 2 * counts[size_t(J * ox + I)] > covered;
      }
    }
  }
  return out;
}

namespace {

// meshVoxels for a borrowed mask (owned == nullptr: copied) or one the caller gave away
// (owned == &mask: reused as the working mask, or freed once downsampled).
StatusOr<VoxelMeshResult> meshVoxelsImpl(const VoxelMask& mask, VoxelMask* owned,
                                         const VoxelMesherOptions& options) {
  TETLOD_RETURN_IF_ERROR(checkGrid(mask.dims, mask.inside.size(), 1, "the mask"));
  for (int axis = 0; axis < 3; ++axis) {
    if (!(mask.spacing[axis] > 0) || !std::isfinite(mask.spacing[axis]) ||
        !std::isfinite(mask.origin[axis])) {
      return Status(StatusCode::kInvalidArgument,
                    "mask spacing must be positive and finite and its origin finite (axis " +
                        std::string(1, "xyz"[axis]) + ")");
    }
  }
  using Clock = std::chrono::steady_clock;
  const Clock::time_point start = Clock::now();
  VoxelMeshResult result;
  VoxelMeshStats& stats = result.stats;
  stats.input_voxels = countInside(mask.inside);
  if (stats.input_voxels == 0) {
    return Status(StatusCode::kInvalidArgument, "the mask selects no voxel: nothing to mesh");
  }
  if (options.downsample != std::array<int, 3>{1, 1, 1}) {
    StatusOr<VoxelMask> down = downsampleMajority(mask, options.downsample);
    if (!down) return down.status();
    result.mask = std::move(down).value();
    if (owned) *owned = VoxelMask();
  } else if (owned) {
    result.mask = std::move(*owned);
    for (uint8_t& x : result.mask.inside) x = x != 0;
  } else {
    result.mask.dims = mask.dims;
    result.mask.spacing = mask.spacing;
    result.mask.origin = mask.origin;
    result.mask.inside = mask.inside;
    for (uint8_t& x : result.mask.inside) x = x != 0;
  }
  VoxelMask& work = result.mask;
  stats.voxel_size = work.spacing;
  stats.downsampled_voxels = countInside(work.inside);
  if (stats.downsampled_voxels == 0) {
    return Status(StatusCode::kInvalidArgument,
                  "no voxel left after downsampling by " + std::to_string(options.downsample[0]) +
                      " x " + std::to_string(options.downsample[1]) + " x " +
                      std::to_string(options.downsample[2]) + " (the input had " +
                      std::to_string(stats.input_voxels) +
                      " voxels, none of the blocks is more than half inside)");
  }
  if (options.make_manifold) {
    const WellComposedStats repair = makeWellComposed(work);
    stats.critical_blocks_filled = repair.blocks_filled;
    stats.manifold_voxels_added = repair.voxels_added;
  }
  const ComponentStats components = keepLargestComponent(work, options.largest_component);
  stats.components_found = components.components;
  stats.components_removed = components.removed;
  stats.component_voxels_removed = components.voxels_removed;
  const CavityStats cavities = fillCavities(work, options.fill_cavities);
  if (options.fill_cavities) {
    stats.cavities_filled = cavities.cavities;
    stats.cavity_voxels_added = cavities.cavity_voxels;
  } else {
    stats.cavities_kept = cavities.cavities;
  }
  stats.kept_voxels = countInside(work.inside);
  const Clock::time_point meshing = Clock::now();
  const std::clock_t meshing_cpu = std::clock();
  stats.preprocess_seconds = std::chrono::duration<double>(meshing - start).count();
  TETLOD_RETURN_IF_ERROR(buildMesh(work, result.mesh, stats.layers));
  stats.meshing_seconds = std::chrono::duration<double>(Clock::now() - meshing).count();
  stats.meshing_cpu_seconds = double(std::clock() - meshing_cpu) / CLOCKS_PER_SEC;
  return result;
}

}  // namespace

StatusOr<VoxelMeshResult> meshVoxels(const VoxelMask& mask, const VoxelMesherOptions& options) {
  return meshVoxelsImpl(mask, nullptr, options);
}

StatusOr<VoxelMeshResult> meshVoxels(VoxelMask&& mask, const VoxelMesherOptions& options) {
  return meshVoxelsImpl(mask, &mask, options);
}

StatusOr<VoxelMeshResult> meshLabelVolume(const LabelVolume& volume,
                                          const VoxelSelection& selection,
                                          const VoxelMesherOptions& options) {
  StatusOr<VoxelMask> mask = selectVoxels(volume, selection);
  if (!mask) return mask.status();
  return meshVoxels(std::move(mask).value(), options);
}

}  // namespace tetlod::lod
