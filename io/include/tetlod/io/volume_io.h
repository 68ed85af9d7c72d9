// Label volume readers and writers: NIfTI-1 (.nii, .nii.gz), INRIA (.inr, .inr.gz) and
// MetaImage (.mhd with .raw or .zraw data, or .mha with the data inline).
//
// Geometry convention shared by every reader and writer: `origin` is the position of the centre
// of voxel (0, 0, 0) and `direction` (row-major, columns = unit steps of i, j, k) rotates the
// axis frame into scanner space, as ITK and MetaImage define them: voxel (i, j, k) lies at
// origin + direction * (i*sx, j*sy, k*sz). Readers flip every axis whose step points mostly
// towards decreasing scanner coordinates (the data is reversed along it in memory), so spacing is
// positive, the direction matrix has a positive dominant entry in every column and the origin is
// the voxel with the lowest coordinates. For the usual axis-aligned files direction is then the
// identity and the formula reduces to the one in LabelVolume.
#pragma once

#include <string>

#include "tetlod/lod/label_volume.h"
#include "tetlod/lod/status.h"

namespace tetlod::io {

/// Reads a label volume, choosing the format by extension (gzip detected by content).
/// Every failure names the file and the byte offset or header field at fault. Float volumes
/// holding NaN or infinite voxels are rejected with kNonFinite naming the first such voxel.
StatusOr<lod::LabelVolume> readLabelVolume(const std::string& path);

/// NIfTI-1 single file. Supports uint8, int8, int16, uint16, int32, uint32, float32, float64,
/// either byte order. Spacing from pixdim[1..3] (absolute values); origin from the sform when
/// sform_code > 0, else the qform when qform_code > 0, else 0. Axes with a negative step in the
/// chosen transform are flipped in memory (see LabelVolume). scl_slope/scl_inter are not applied
/// (labels are raw values). Analyze-style .hdr/.img pairs (magic "ni1") are rejected as
/// kUnsupported.
StatusOr<lod::LabelVolume> readNifti(const std::string& path);
/// INRIA image: 256-byte-multiple text header (XDIM, YDIM, ZDIM, VDIM=1, TYPE, PIXSIZE, VX, VY,
/// VZ, optional CPU=decm|alpha|pc|sun|sgi|hp for byte order, optional TX/TY/TZ origin), then data.
StatusOr<lod::LabelVolume> readInr(const std::string& path);
/// MetaImage: key = value header (NDims = 3, DimSize, ElementType, ElementSpacing, Offset,
/// TransformMatrix, BinaryDataByteOrderMSB, CompressedData, ElementDataFile).
StatusOr<lod::LabelVolume> readMetaImage(const std::string& path);

/// Writes a volume; the format follows the extension (.nii, .nii.gz, .inr, .inr.gz, .mhd, .mha).
/// Atomic: on failure no file is left at `path` (an .mhd's .raw/.zraw is written first, also
/// atomically). Used by tests and by `tetlod` to save masks.
Status writeLabelVolume(const std::string& path, const lod::LabelVolume& volume);

/// NIfTI-1 single file (gzip-compressed when `path` ends in .gz), vox_offset 352, with the sform
/// and the qform both set (code 1, scanner) from origin, spacing and direction. An improper
/// direction (determinant < 0) is stored with qfac = -1. Precondition of every writer: dims >= 1,
/// data.size() == voxelCount() * voxelTypeSize(type); otherwise kInvalidArgument.
Status writeNifti(const std::string& path, const lod::LabelVolume& volume);
/// INRIA image (gzip-compressed when `path` ends in .gz), CPU=decm, TX/TY/TZ = origin.
/// The format has no direction matrix: `direction` is not stored.
Status writeInr(const std::string& path, const lod::LabelVolume& volume);
/// MetaImage. For .mhd the data goes to a sibling file named after the header (stem + .raw, or
/// stem + .zraw when `compressed`), written before the header; for .mha it follows the header
/// (ElementDataFile = LOCAL). `compressed` stores the data as one zlib stream.
Status writeMetaImage(const std::string& path, const lod::LabelVolume& volume,
                      bool compressed = false);

}  // namespace tetlod::io
