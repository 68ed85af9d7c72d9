// Tests of tetlod/io/volume_io.h: dispatch by extension, round trips of every writer and voxel
// type, atomic writes, files written by VTK (tests/data/volumes), and the bundled real data.
#include "tetlod/io/volume_io.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <map>

#include "test_support.h"
#include "volume_test_helpers.h"

using namespace tetlod;
using namespace tetlod::test;
using namespace tetlod::test::volumes;

namespace {

/// Expected value of the VTK test volumes at (i, j, k), see make_volumes.py.
double vtkValue(int64_t i, int64_t j, int64_t k) { return double(i + 7 * j + 35 * k); }

void requireVtkPattern(const lod::LabelVolume& v, bool flipped_x) {
  REQUIRE(v.dims == std::array<int64_t, 3>{7, 5, 3});
  for (int64_t k = 0; k < 3; ++k) {
    for (int64_t j = 0; j < 5; ++j) {
      for (int64_t i = 0; i < 7; ++i) {
        INFO("voxel " << i << " " << j << " " << k);
        REQUIRE(v.value(v.index(i, j, k)) == vtkValue(flipped_x ? 6 - i : i, j, k));
      }
    }
  }
}

void requireVtkGeometry(const lod::LabelVolume& v, std::array<double, 3> origin) {
  CHECK(v.spacing[0] == Approx(0.5));
  CHECK(v.spacing[1] == Approx(0.75));
  CHECK(v.spacing[2] == Approx(1.25));
  for (size_t a = 0; a < 3; ++a) CHECK(v.origin[a] == Approx(origin[a]).margin(1e-9));
  const std::array<double, 9> identity{1, 0, 0, 0, 1, 0, 0, 0, 1};
  for (size_t a = 0; a < 9; ++a) CHECK(v.direction[a] == Approx(identity[a]).margin(1e-6));
}

size_t countValue(const lod::LabelVolume& v, double value) {
  size_t n = 0;
  for (size_t i = 0; i < v.voxelCount(); ++i) n += v.value(i) == value;
  return n;
}

}  // namespace

TEST_CASE("volume_io: unknown extension is unsupported and lists the supported ones") {
  const std::string path = scratchPath("labels.png");
  writeText(path, "not an image");
  auto got = io::readLabelVolume(path);
  REQUIRE_FALSE(got.isOk());
  CHECK(got.status().code() == StatusCode::kUnsupported);
  CHECK(mentions(got.status(), path));
  for (const char* ext : {".nii", ".nii.gz", ".inr", ".inr.gz", ".mhd", ".mha"}) {
    CHECK(mentions(got.status(), ext));
  }
  Status w = io::writeLabelVolume(scratchPath("out.png"), patternVolume(lod::VoxelType::kUInt8));
  CHECK(w.code() == StatusCode::kUnsupported);
  CHECK_FALSE(fileExists(scratchPath("out.png")));
}

TEST_CASE("volume_io: .hdr/.img pairs are reported as unsupported") {
  const std::string path = scratchPath("brain.hdr");
  writeText(path, "x");
  auto got = io::readLabelVolume(path);
  REQUIRE_FALSE(got.isOk());
  CHECK(got.status().code() == StatusCode::kUnsupported);
  CHECK(mentions(got.status(), ".hdr/.img"));
}

TEST_CASE("volume_io: every writer round-trips every voxel type exactly") {
  for (const char* ext : {".nii", ".nii.gz", ".inr", ".inr.gz", ".mhd", ".mha", ".NII"}) {
    for (lod::VoxelType type : allVoxelTypes()) {
      INFO(ext << " " << lod::voxelTypeName(type));
      const lod::LabelVolume v = patternVolume(type, {7, 5, 3});
      const std::string path = scratchPath(std::string("rt_") + lod::voxelTypeName(type) + ext);
      Status w = io::writeLabelVolume(path, v);
      INFO(w.toString());
      REQUIRE(w.isOk());
      auto got = io::readLabelVolume(path);
      INFO(got.status().toString());
      REQUIRE(got.isOk());
      requireSameVolume(*got, v);
    }
  }
}

TEST_CASE("volume_io: compressed MetaImage (.zraw and compressed .mha) round-trips") {
  for (const char* ext : {".mhd", ".mha"}) {
    for (lod::VoxelType type : allVoxelTypes()) {
      INFO(ext << " " << lod::voxelTypeName(type));
      const lod::LabelVolume v = patternVolume(type, {9, 4, 6});
      const std::string path = scratchPath(std::string("z_") + lod::voxelTypeName(type) + ext);
      REQUIRE(io::writeMetaImage(path, v, true).isOk());
      if (std::string(ext) == ".mhd") {
        CHECK(fileExists(path.substr(0, path.size() - 4) + ".zraw"));
      }
      auto got = io::readMetaImage(path);
      INFO(got.status().toString());
      REQUIRE(got.isOk());
      requireSameVolume(*got, v);
    }
  }
}

TEST_CASE("volume_io: single-voxel and single-slice volumes round-trip") {
  for (const char* ext : {".nii", ".inr", ".mha"}) {
    for (std::array<int64_t, 3> dims : {std::array<int64_t, 3>{1, 1, 1}, {6, 4, 1}, {1, 1, 9}}) {
      INFO(ext << " " << dims[0] << "x" << dims[1] << "x" << dims[2]);
      const lod::LabelVolume v = patternVolume(lod::VoxelType::kInt16, dims);
      const std::string path = scratchPath(std::string("small") + ext);
      REQUIRE(io::writeLabelVolume(path, v).isOk());
      auto got = io::readLabelVolume(path);
      REQUIRE(got.isOk());
      requireSameVolume(*got, v);
    }
  }
}

TEST_CASE("volume_io: a rotated (permuted) direction round-trips through NIfTI and MetaImage") {
  lod::LabelVolume v = patternVolume(lod::VoxelType::kUInt16);
  // i -> +y, j -> +z, k -> +x: a proper rotation whose columns all point forwards.
  v.direction = {0, 0, 1, 1, 0, 0, 0, 1, 0};
  for (const char* ext : {".nii", ".nii.gz", ".mhd", ".mha"}) {
    INFO(ext);
    const std::string path = scratchPath(std::string("rot") + ext);
    REQUIRE(io::writeLabelVolume(path, v).isOk());
    auto got = io::readLabelVolume(path);
    REQUIRE(got.isOk());
    requireSameVolume(*got, v);
  }
}

TEST_CASE("volume_io: a backwards axis is flipped in memory on read") {
  // Written with direction x -> -x: the reader must reverse i, keep spacing positive, and move
  // the origin to the lowest x.
  lod::LabelVolume v = patternVolume(lod::VoxelType::kFloat32);
  v.direction = {-1, 0, 0, 0, 1, 0, 0, 0, 1};
  v.origin = {10.0, 2.0, 10.5};
  for (const char* ext : {".nii", ".mha"}) {
    INFO(ext);
    const std::string path = scratchPath(std::string("back") + ext);
    REQUIRE(io::writeLabelVolume(path, v).isOk());
    auto got = io::readLabelVolume(path);
    REQUIRE(got.isOk());
    CHECK(got->spacing[0] == 0.5);
    CHECK(got->origin[0] == Approx(10.0 - 6 * 0.5));
    CHECK(got->origin[1] == Approx(2.0));
    CHECK(got->direction[0] == Approx(1.0));
    for (int64_t k = 0; k < 3; ++k) {
      for (int64_t j = 0; j < 5; ++j) {
        for (int64_t i = 0; i < 7; ++i) {
          REQUIRE(got->value(got->index(i, j, k)) == v.value(v.index(6 - i, j, k)));
        }
      }
    }
  }
}

TEST_CASE("volume_io: writers are atomic and reject inconsistent volumes") {
  lod::LabelVolume bad = patternVolume(lod::VoxelType::kUInt8);
  bad.data.pop_back();
  for (const char* ext : {".nii", ".nii.gz", ".inr", ".inr.gz", ".mhd", ".mha"}) {
    INFO(ext);
    const std::string path = scratchPath(std::string("bad") + ext);
    Status s = io::writeLabelVolume(path, bad);
    CHECK(s.code() == StatusCode::kInvalidArgument);
    CHECK(mentions(s, path));
    CHECK_FALSE(fileExists(path));
  }
  lod::LabelVolume zero_spacing = patternVolume(lod::VoxelType::kUInt8);
  zero_spacing.spacing[1] = 0;
  CHECK(io::writeLabelVolume(scratchPath("zs.nii"), zero_spacing).code() ==
        StatusCode::kInvalidArgument);
  // A folder that does not exist: an I/O error and nothing left behind.
  const std::string missing = scratchPath("no_such_dir/out.mhd");
  Status s = io::writeLabelVolume(missing, patternVolume(lod::VoxelType::kUInt8));
  CHECK(s.code() == StatusCode::kIoError);
  // Overwriting keeps the old file whole until the new one is committed, and leaves no temp.
  const std::string path = scratchPath("atomic_dir_probe.inr");
  REQUIRE(io::writeLabelVolume(path, patternVolume(lod::VoxelType::kUInt8)).isOk());
  CHECK(io::writeLabelVolume(path, bad).code() == StatusCode::kInvalidArgument);
  auto still = io::readLabelVolume(path);
  REQUIRE(still.isOk());
  requireSameVolume(*still, patternVolume(lod::VoxelType::kUInt8));
  for (const std::string& name : listDir(scratchDir())) CHECK(name.find(".tmp") == std::string::npos);
}

// ------------------------------------------------------------------ files written by VTK 9

TEST_CASE("volume_io: NIfTI written by vtkNIFTIImageWriter (qform only) reads exactly") {
  auto v = io::readLabelVolume(dataPath("volumes/vtk_uint8.nii"));
  INFO(v.status().toString());
  REQUIRE(v.isOk());
  CHECK(v->type == lod::VoxelType::kUInt8);
  requireVtkPattern(*v, false);
  requireVtkGeometry(*v, {-3.0, 2.0, 10.5});
}

TEST_CASE("volume_io: gzipped int16 NIfTI written by VTK reads exactly") {
  auto v = io::readLabelVolume(dataPath("volumes/vtk_int16.nii.gz"));
  INFO(v.status().toString());
  REQUIRE(v.isOk());
  CHECK(v->type == lod::VoxelType::kInt16);
  requireVtkPattern(*v, false);
  requireVtkGeometry(*v, {-3.0, 2.0, 10.5});
}

TEST_CASE("volume_io: VTK NIfTI with an x-flipping sform is flipped to a positive step") {
  // sform x = 7 - 0.5 i (the qform VTK writes alongside disagrees on y; the sform wins).
  auto v = io::readLabelVolume(dataPath("volumes/vtk_float32_flipx.nii"));
  INFO(v.status().toString());
  REQUIRE(v.isOk());
  CHECK(v->type == lod::VoxelType::kFloat32);
  requireVtkPattern(*v, true);
  requireVtkGeometry(*v, {4.0, 2.0, 10.5});
}

TEST_CASE("volume_io: MetaImage .mhd + .raw written by vtkMetaImageWriter reads exactly") {
  auto v = io::readLabelVolume(dataPath("volumes/vtk_uint16.mhd"));
  INFO(v.status().toString());
  REQUIRE(v.isOk());
  CHECK(v->type == lod::VoxelType::kUInt16);
  requireVtkPattern(*v, false);
  requireVtkGeometry(*v, {-3.0, 2.0, 10.5});
}

TEST_CASE("volume_io: compressed .mha written by vtkMetaImageWriter reads exactly") {
  auto v = io::readLabelVolume(dataPath("volumes/vtk_int32_compressed.mha"));
  INFO(v.status().toString());
  REQUIRE(v.isOk());
  CHECK(v->type == lod::VoxelType::kInt32);
  requireVtkPattern(*v, false);
  requireVtkGeometry(*v, {-3.0, 2.0, 10.5});
}

// ------------------------------------------------------------------ bundled real data

TEST_CASE("volume_io: the CGAL liver reads with its dims, spacing and label counts") {
  const std::string path = fetchedDataPath("liver.inr.gz");
  if (path.empty()) {
    WARN("data/liver.inr.gz not fetched (scripts/setup): skipped");
    return;
  }
  auto v = io::readLabelVolume(path);
  INFO(v.status().toString());
  REQUIRE(v.isOk());
  CHECK(v->dims == std::array<int64_t, 3>{438, 353, 165});
  CHECK(v->type == lod::VoxelType::kUInt8);
  CHECK(v->spacing[0] == Approx(0.617188));
  CHECK(v->spacing[1] == Approx(0.617188));
  CHECK(v->spacing[2] == Approx(1.33333));
  CHECK(v->origin == std::array<double, 3>{0, 0, 0});
  std::map<int, size_t> counts;
  for (size_t i = 0; i < v->voxelCount(); ++i) ++counts[int(v->data[i])];
  CHECK(counts.size() == 5);
  CHECK(counts[0] == 22019024);
  CHECK(counts[255] == 3160496);
  CHECK(counts[127] == 314086);
  CHECK(counts[85] == 17702);
  CHECK(counts[84] == 2);
  CHECK(v->data[v->index(219, 176, 82)] == 255);
}

TEST_CASE("volume_io: the AAL atlas (NIfTI, sform) reads with its dims, origin and labels") {
  const std::string path = fetchedDataPath("mricron/aal.nii.gz");
  if (path.empty()) {
    WARN("data/mricron/aal.nii.gz not fetched (scripts/setup): skipped");
    return;
  }
  auto v = io::readLabelVolume(path);
  INFO(v.status().toString());
  REQUIRE(v.isOk());
  CHECK(v->dims == std::array<int64_t, 3>{181, 217, 181});
  CHECK(v->type == lod::VoxelType::kUInt8);
  CHECK(v->spacing == std::array<double, 3>{1, 1, 1});
  CHECK(v->origin == std::array<double, 3>{-90, -125, -71});
  uint64_t sum = 0;
  int max_label = 0;
  for (uint8_t x : v->data) {
    sum += x;
    max_label = std::max(max_label, int(x));
  }
  CHECK(max_label == 116);
  CHECK(sum == 76656511);
  CHECK(countValue(*v, 0) == 5629168);
}

TEST_CASE("volume_io: ch2bet and the JHU white-matter atlas read with their geometry") {
  const std::string ch2 = fetchedDataPath("mricron/ch2bet.nii.gz");
  const std::string jhu = fetchedDataPath("mricron/JHU-WhiteMatter-labels-1mm.nii.gz");
  if (ch2.empty() || jhu.empty()) {
    WARN("data/mricron not fetched (scripts/setup): skipped");
    return;
  }
  auto a = io::readLabelVolume(ch2);
  REQUIRE(a.isOk());
  CHECK(a->dims == std::array<int64_t, 3>{181, 217, 181});
  CHECK(a->origin == std::array<double, 3>{-90, -125, -71});
  CHECK(countValue(*a, 0) == 5371944);
  auto b = io::readLabelVolume(jhu);
  INFO(b.status().toString());
  REQUIRE(b.isOk());
  // pixdim[0] = -1 (qfac) but sform_code = 2: the sform, axis-aligned and forwards, wins.
  CHECK(b->dims == std::array<int64_t, 3>{182, 218, 182});
  CHECK(b->spacing == std::array<double, 3>{1, 1, 1});
  CHECK(b->origin == std::array<double, 3>{-91, -126, -72});
  uint64_t sum = 0;
  for (uint8_t x : b->data) sum += x;
  CHECK(sum == 3384687);
  CHECK(countValue(*b, 0) == 7051026);
}
