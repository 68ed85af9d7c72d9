// Internal: helpers shared by the NIfTI, INRIA and MetaImage readers and writers
// (nifti_io.cpp, inr_io.cpp, metaimage_io.cpp), implemented in volume_io.cpp.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "io_util.h"
#include "tetlod/lod/label_volume.h"

namespace tetlod::io::detail {

/// Deflate cannot compress better than about 1032:1; a gzip stream announcing more is corrupt.
constexpr uint64_t kMaxDeflateRatio = 1040;

/// Given the first bytes of a (decompressed) volume file and the name to use in messages,
/// returns the total size in bytes the header announces (header + data), or the header error.
using AnnouncedSizeFn =
    std::function<StatusOr<uint64_t>(const std::vector<uint8_t>& prefix, const std::string& name)>;

/// Bytes of a volume file that may be gzip-compressed (detected by content). For gzip it first
/// inflates only `probe_size` bytes, asks `announced` how large the whole file should be, checks
/// that the compressed size can plausibly hold that much, and inflates the whole stream with a
/// cap slightly above the announced size, so hostile dims never cause a large allocation.
/// `*name` is set to the name to use in messages about the decompressed content ("path" or
/// "path (inflated)").
StatusOr<std::vector<uint8_t>> readVolumeBytes(const std::string& path, size_t probe_size,
                                               const AnnouncedSizeFn& announced,
                                               std::string* name);

/// "name: byte N (field)": where a header field is, for messages.
std::string headerField(const std::string& name, size_t offset, std::string_view field);
/// kTruncated "where: file ends after <file_size> bytes, expected <data_bytes> bytes of voxel
/// data<from> (X x Y x Z type)"; `from` says where the data should start (" from byte 256"),
/// or is empty.
Status voxelDataTruncated(const std::string& where, size_t file_size, uint64_t data_bytes,
                          const std::string& from, const std::array<int64_t, 3>& dims,
                          lod::VoxelType type);
/// Writes a whole volume file atomically, gzip-compressed when `path` ends in ".gz".
Status writeVolumeFile(const std::string& path, const std::vector<uint8_t>& bytes);

/// Number of data bytes of a dims[0] x dims[1] x dims[2] volume of `type`; kParseError naming
/// `where` when a dim is < 1, kOutOfRange when the count overflows 64 bits.
StatusOr<uint64_t> voxelDataBytes(const std::array<int64_t, 3>& dims, lod::VoxelType type,
                                  const std::string& where);
/// Reverses the byte order of every `elem_size`-byte element of `data`.
void byteSwapVoxels(std::vector<uint8_t>* data, size_t elem_size);
/// kParseError naming `where` unless every spacing is finite and > 0.
Status checkSpacing(const std::array<double, 3>& spacing, const std::string& where);
/// kNonFinite naming `path` and the first NaN / infinite voxel (index and i, j, k) of a float
/// volume; ok for integer volumes.
Status checkFiniteVoxels(const std::string& path, const lod::LabelVolume& volume);
/// Sets origin and direction from a voxel-to-scanner affine (columns 0..2 = steps of i, j, k,
/// column 3 = centre of voxel 0), flipping in memory every axis whose step points mostly towards
/// decreasing coordinates (see volume_io.h). spacing is left as set by the caller.
/// kParseError / kNonFinite naming `where` for a zero or non-finite column.
Status applyVoxelToWorld(const double affine[3][4], const std::string& where,
                         lod::LabelVolume* volume);
/// Reverses the data along `axis` (0, 1 or 2) in memory.
void flipAxis(lod::LabelVolume* volume, int axis);
/// kInvalidArgument naming `path` when `volume` breaks the writers' preconditions (dims >= 1,
/// data size, finite positive spacing, finite origin and direction).
Status checkWritableVolume(const std::string& path, const lod::LabelVolume& volume);

}  // namespace tetlod::io::detail
