// Label volume readers and writers: NIfTI-1 (.nii, .nii.gz), INRIA (.inr, .inr.gz) and
// MetaImage (.mhd with .raw or .zraw data, or .mha with the data inline).
#pragma once

#include <string>

#include "tetlod/lod/label_volume.h"
#include "tetlod/lod/status.h"

namespace tetlod::io {

/// Reads a label volume, choosing the format by extension (gzip detected by content).
/// Every failure names the file and the byte offset or header field at fault.
StatusOr<lod::LabelVolume> readLabelVolume(const std::string& path);

/// NIfTI-1 single file. Supports uint8, int8, int16, uint16, int32, uint32, float32, float64,
/// either byte order. Spacing from pixdim[1..3] (absolute values); origin from the sform when
/// sform_code > 0, else the qform when qform_code > 0, else 0. Axes with a negative step in the
/// chosen transform are flipped in memory (see LabelVolume). scl_slope/scl_inter are not applied
/// (labels are raw values).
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

}  // namespace tetlod::io
