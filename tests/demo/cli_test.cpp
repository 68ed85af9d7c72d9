// Tests of the tetlod command-line tool, run as a separate process as a user would.
#include <sys/wait.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <string>

#include "test_support.h"
#include "tetlod/io/tet_mesh_io.h"
#include "tetlod/io/volume_io.h"
#include "tetlod/lod/label_volume.h"

using namespace tetlod;

namespace {

struct Run {
  int exit_code = -1;
  std::string out;
  std::string err;
};

Run runCli(const std::string& args) {
  static int counter = 0;
  std::string base = test::scratchPath("cli_" + std::to_string(counter++));
  std::string cmd = std::string("'") + TETLOD_CLI + "' " + args + " >'" + base + ".out' 2>'" +
                    base + ".err' </dev/null";
  int raw = std::system(cmd.c_str());
  Run r;
  r.exit_code = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  auto out = test::readBytes(base + ".out");
  auto err = test::readBytes(base + ".err");
  r.out.assign(out.begin(), out.end());
  r.err.assign(err.begin(), err.end());
  return r;
}

size_t lineCount(const std::string& s) {
  size_t n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

// A 6x5x4 uint8 volume: an L-shaped block of label 3 and a single voxel of label 7.
std::string writeSmallVolume(const std::string& name) {
  lod::LabelVolume v;
  v.dims = {6, 5, 4};
  v.spacing = {0.5, 0.5, 1.25};
  v.origin = {10, -3, 2};
  v.type = lod::VoxelType::kUInt8;
  v.data.assign(v.voxelCount(), 0);
  for (int k = 1; k < 3; ++k)
    for (int j = 1; j < 4; ++j)
      for (int i = 1; i < 5; ++i)
        if (!(i > 2 && j > 2)) v.data[v.index(i, j, k)] = 3;
  v.data[v.index(5, 4, 3)] = 7;
  std::string path = test::scratchPath(name);
  REQUIRE(io::writeLabelVolume(path, v).isOk());
  return path;
}

std::string q(const std::string& s) { return "'" + s + "'"; }

nlohmann::json parseFile(const std::string& path) {
  const auto bytes = test::readBytes(path);
  return nlohmann::json::parse(std::string(bytes.begin(), bytes.end()));
}

}  // namespace

TEST_CASE("cli: --help and --version succeed") {
  Run help = runCli("--help");
  CHECK(help.exit_code == 0);
  CHECK(help.out.find("mesh") != std::string::npos);
  CHECK(help.out.find("check") != std::string::npos);
  CHECK(help.out.find("convert") != std::string::npos);
  for (const char* sub : {"mesh", "check", "convert"}) {
    Run r = runCli(std::string(sub) + " --help");
    CHECK(r.exit_code == 0);
    CHECK_FALSE(r.out.empty());
  }
  CHECK(runCli("--version").exit_code == 0);
}

TEST_CASE("cli: bad arguments give one line on stderr and exit 2") {
  for (const char* args : {"", "frobnicate", "mesh", "mesh in.nii", "check", "convert a.vtu",
                           "mesh in.nii -o out.vtu --label 1 --threshold 2",
                           "check --max-listed -3 m.vtu"}) {
    INFO("args: " << args);
    Run r = runCli(args);
    CHECK(r.exit_code == 2);
    CHECK(lineCount(r.err) == 1);
    CHECK(r.err.rfind("tetlod", 0) == 0);
  }
}

TEST_CASE("cli: mesh, check and convert a small volume") {
  std::string vol = writeSmallVolume("small.nii.gz");
  std::string vtu = test::scratchPath("small.vtu");
  Run m = runCli("mesh " + q(vol) + " --label 3 -o " + q(vtu));
  INFO(m.err);
  REQUIRE(m.exit_code == 0);
  CHECK(m.out.find("120 tets") != std::string::npos);  // 20 voxels x 6 tets
  REQUIRE(test::fileExists(vtu));

  Run c = runCli("check " + q(vtu));
  CHECK(c.exit_code == 0);
  CHECK(c.out.find("VALID") != std::string::npos);

  Run j = runCli("check --json " + q(vtu));
  REQUIRE(j.exit_code == 0);
  auto doc = nlohmann::json::parse(j.out);
  CHECK(doc.at("valid").get<bool>());
  CHECK(doc.at("tets").get<int>() == 120);

  std::string msh = test::scratchPath("small.msh");
  Run cv = runCli("convert " + q(vtu) + " " + q(msh));
  REQUIRE(cv.exit_code == 0);
  auto back = io::readTetMesh(msh);
  REQUIRE(back.isOk());
  CHECK(back->tetCount() == 120);
  CHECK(runCli("check " + q(msh)).exit_code == 0);

  // Both labels, largest component only: the single voxel of label 7 touches nothing.
  Run both = runCli("mesh " + q(vol) + " --label 3,7 --largest-component --check -o " +
                    q(test::scratchPath("both.mesh")));
  CHECK(both.exit_code == 0);
  CHECK(both.out.find("120 tets") != std::string::npos);
}

TEST_CASE("cli: user errors name the file and leave no output behind") {
  std::string vol = writeSmallVolume("errors.nii");
  std::string out = test::scratchPath("errors_out.vtu");

  Run missing = runCli("mesh " + q(test::scratchPath("nope.nii")) + " --label 1 -o " + q(out));
  CHECK(missing.exit_code == 2);
  CHECK(missing.err.find("nope.nii") != std::string::npos);
  CHECK(lineCount(missing.err) == 1);

  Run wrong_label = runCli("mesh " + q(vol) + " --label 42 -o " + q(out));
  CHECK(wrong_label.exit_code == 2);
  CHECK(wrong_label.err.find("42") != std::string::npos);
  CHECK(lineCount(wrong_label.err) == 1);

  Run no_selection = runCli("mesh " + q(vol) + " -o " + q(out));
  CHECK(no_selection.exit_code == 2);

  Run bad_factor = runCli("mesh " + q(vol) + " --label 3 --downsample 2,0,1 -o " + q(out));
  CHECK(bad_factor.exit_code == 2);
  CHECK(bad_factor.err.find("--downsample") != std::string::npos);

  Run bad_ext = runCli("mesh " + q(vol) + " --label 3 -o " + q(test::scratchPath("x.xyz")));
  CHECK(bad_ext.exit_code == 2);

  Run bad_dir = runCli("mesh " + q(vol) + " --label 3 -o " +
                       q(test::scratchPath("no/such/dir/out.vtu")));
  CHECK(bad_dir.exit_code == 2);
  CHECK(lineCount(bad_dir.err) == 1);

  CHECK_FALSE(test::fileExists(out));
  for (const auto& name : test::listDir(test::scratchDir())) {
    INFO(name);
    CHECK(name.find(".tmp") == std::string::npos);
  }

  std::string garbage = test::scratchPath("garbage.msh");
  test::writeText(garbage, "$MeshFormat\n9.9 0 8\n$EndMeshFormat\n");
  Run bad_mesh = runCli("check " + q(garbage));
  CHECK(bad_mesh.exit_code == 2);
  CHECK(bad_mesh.err.find("garbage.msh") != std::string::npos);
}

TEST_CASE("cli: simplify and table a layered volume") {
  // A 6 x 6 block on 6 slices with a notch through its upper half: 1 188 tets.
  lod::LabelVolume v;
  v.dims = {8, 8, 8};
  v.spacing = {1.0, 1.0, 1.0};
  v.type = lod::VoxelType::kUInt8;
  v.data.assign(v.voxelCount(), 0);
  for (int k = 1; k < 7; ++k)
    for (int j = 1; j < 7; ++j)
      for (int i = 1; i < 7; ++i)
        if (!(k > 3 && i > 2 && i < 5 && j < 4)) v.data[v.index(i, j, k)] = 3;
  const std::string vol = test::scratchPath("block.nii.gz");
  REQUIRE(io::writeLabelVolume(vol, v).isOk());
  const std::string out = test::scratchPath("block75.vtu");
  const std::string report = test::scratchPath("block75.json");

  // One count beyond the paper's 3 slabs (the default tries 3; each is a search of its own).
  Run s = runCli("simplify " + q(vol) + " --label 3 --rate 0.75 --extra-slabs 1 -o " + q(out) +
                 " --report " + q(report));
  INFO(s.out << s.err);
  REQUIRE(s.exit_code == 0);
  CHECK(s.out.find("Planes") != std::string::npos);
  auto doc = parseFile(report);
  const auto& level = doc.at("level");
  const double target = level.at("target_tets").get<double>();
  CHECK(std::abs(level.at("tets").get<double>() - target) <= 0.05 * target);
  CHECK(level.at("valid").get<bool>());
  CHECK(level.at("adaptive_planes").get<bool>());
  CHECK(level.at("paper_layers").get<int>() == 3);
  CHECK(level.at("extra_slabs_tried").get<int>() == 1);
  CHECK(level.at("extra_slabs").get<int>() <= 1);
  // Rebuilds on planes chosen again from measured slab errors: at most the default two.
  CHECK(level.at("plane_rebuilds").get<int>() <= 2);
  CHECK((level.at("planes_refined").get<bool>() ? level.at("plane_rebuilds").get<int>() >= 1
                                                : true));
  // Every level built is counted: the returned slab count's first level and its rebuilds, and
  // at least one per other slab count tried.
  CHECK(level.at("levels_built").get<int>() >= 1 + level.at("plane_rebuilds").get<int>() +
                                                   level.at("extra_slabs_tried").get<int>());
  CHECK(runCli("check " + q(out)).exit_code == 0);
  // --plane-rebuilds: none asked, none made; a count out of range is a usage error.
  {
    const std::string once = test::scratchPath("block75_once.vtu");
    const std::string once_report = test::scratchPath("block75_once.json");
    Run r = runCli("simplify " + q(vol) + " --label 3 --rate 0.75 --extra-slabs 0 " +
                   "--plane-rebuilds 0 -o " + q(once) + " --report " + q(once_report));
    INFO(r.out << r.err);
    REQUIRE(r.exit_code == 0);
    CHECK(parseFile(once_report).at("level").at("plane_rebuilds").get<int>() == 0);
    CHECK(runCli("simplify " + q(vol) + " --label 3 --rate 0.75 --plane-rebuilds -1 -o " + q(once))
              .exit_code == 2);
  }
  // --search reduced: no extra slab count and no rebuild, said in the text and the JSON (the
  // default run above was full: a small input); an unknown value is refused. (Without the
  // fitting and smoothing, which do not depend on the search: the sanitizer build is slow.)
  {
    const std::string quick = test::scratchPath("block75_reduced.vtu");
    const std::string quick_report = test::scratchPath("block75_reduced.json");
    Run r = runCli("simplify " + q(vol) + " --label 3 --rate 0.75 --search reduced " +
                   "--no-fitting --no-smoothing -o " + q(quick) + " --report " + q(quick_report));
    INFO(r.out << r.err);
    REQUIRE(r.exit_code == 0);
    CHECK(r.out.find("Search      reduced") != std::string::npos);
    const auto reduced = parseFile(quick_report).at("level");
    CHECK(reduced.at("search_reduced").get<bool>());
    CHECK(reduced.at("extra_slabs_tried").get<int>() == 0);
    CHECK(reduced.at("plane_rebuilds").get<int>() == 0);
    CHECK_FALSE(level.at("search_reduced").get<bool>());
    CHECK(s.out.find("Search      reduced") == std::string::npos);
    Run bad = runCli("simplify " + q(vol) + " --label 3 --rate 0.75 --search quick -o " + q(quick));
    CHECK(bad.exit_code != 0);
    CHECK(bad.err.find("--search") != std::string::npos);
  }
  // The boundary fitting: reported, and when kept it brought the level closer.
  const auto& fitting = doc.at("boundary_fitting");
  const double fitted_mm = doc.at("fidelity").at("hausdorff_mm").get<double>();
  if (fitting.at("fitted").get<bool>()) {
    CHECK(fitting.at("vertices_moved").get<int>() > 0);
    CHECK(fitted_mm < fitting.at("hausdorff_before_mm").get<double>());
    CHECK(s.out.find("Fitting") != std::string::npos);
  }
  // The time of each step, in the JSON and the text.
  const auto& time = doc.at("time");
  double step_sum = 0;
  for (const char* step : {"thinning", "slabs", "conformity", "repair", "coarsening", "quality"}) {
    INFO(step);
    CHECK(time.at("build_steps").at(step).get<double>() >= 0);
    step_sum += time.at("build_steps").at(step).get<double>();
  }
  CHECK(step_sum <= time.at("build_seconds").get<double>() + 1e-6);
  CHECK(time.at("layering_seconds").get<double>() > 0);
  CHECK(time.at("layering_seconds").get<double>() <= time.at("seconds").get<double>());
  CHECK(time.at("unlayered_seconds").get<double>() >= 0);
  CHECK(time.at("unlayered_seconds").get<double>() <= time.at("layering_seconds").get<double>());
  CHECK(doc.at("method").at("layered_slabs").get<size_t>() >=
        doc.at("level").at("layers").get<size_t>());
  CHECK(doc.at("method").at("unlayered_slabs").get<size_t>() <
        doc.at("method").at("layered_slabs").get<size_t>());
  CHECK(s.out.find("Steps       layering") != std::string::npos);
  CHECK(doc.at("sliver_smoothing").at("passes").get<int>() <= 4);

  // The paper's planes: every second one (M = 2 at 75 %).
  // (At a fixed core spacing: one build, no budget search.)
  Run every = runCli("simplify " + q(vol) + " --label 3 --rate 0.75 --planes every-m --scale 2 -o " +
                     q(out) + " --report " + q(report));
  REQUIRE(every.exit_code == 0);
  doc = parseFile(report);
  CHECK_FALSE(doc.at("level").at("adaptive_planes").get<bool>());
  // The same without the fitting: nothing moved, and no closer than with it.
  const double every_mm = doc.at("fidelity").at("hausdorff_mm").get<double>();
  Run unfitted = runCli("simplify " + q(vol) + " --label 3 --rate 0.75 --planes every-m --scale 2 " +
                        "--no-fitting --no-smoothing -o " + q(out) + " --report " + q(report));
  REQUIRE(unfitted.exit_code == 0);
  auto unfitted_doc = parseFile(report);
  CHECK_FALSE(unfitted_doc.at("boundary_fitting").at("fitted").get<bool>());
  CHECK(unfitted_doc.at("boundary_fitting").at("moves").get<int>() == 0);
  CHECK_FALSE(unfitted_doc.at("sliver_smoothing").at("smoothed").get<bool>());
  CHECK(unfitted_doc.at("sliver_smoothing").at("moves").get<int>() == 0);
  // The fitting lowers no angle below 10 degrees (or below what it was), the smoothing none.
  CHECK(doc.at("quality").at("dihedral_min_deg").get<double>() >=
        std::min(10.0, unfitted_doc.at("quality").at("dihedral_min_deg").get<double>()) - 1e-9);
  CHECK(unfitted_doc.at("fidelity").at("hausdorff_mm").get<double>() >= every_mm);
  for (size_t p : doc.at("level").at("kept_planes").get<std::vector<size_t>>())
    CHECK((p % 2 == 0 || p == 6));
  // --threads 1: the same file, byte for byte, and the same report numbers; a count out of
  // range is a usage error.
  {
    const std::string one = test::scratchPath("block75_one_thread.vtu");
    const std::string one_report = test::scratchPath("block75_one_thread.json");
    const std::string all = test::scratchPath("block75_all_threads.vtu");
    Run r1 = runCli("simplify " + q(vol) + " --label 3 --rate 0.75 --planes every-m --scale 2 " +
                    "--no-fitting --no-smoothing --threads 1 -o " + q(one) + " --report " +
                    q(one_report));
    Run r0 = runCli("simplify " + q(vol) + " --label 3 --rate 0.75 --planes every-m --scale 2 " +
                    "--no-fitting --no-smoothing -o " + q(all));
    INFO(r1.out << r1.err);
    REQUIRE(r1.exit_code == 0);
    REQUIRE(r0.exit_code == 0);
    CHECK(test::readBytes(one) == test::readBytes(all));
    const auto one_doc = parseFile(one_report);
    CHECK(one_doc.at("fidelity").at("hausdorff_mm") ==
          unfitted_doc.at("fidelity").at("hausdorff_mm"));
    CHECK(one_doc.at("quality") == unfitted_doc.at("quality"));
    Run bad_threads = runCli("simplify " + q(vol) + " --label 3 --rate 0.75 --threads -2 -o " +
                             q(test::scratchPath("block75_bad_threads.vtu")));
    CHECK(bad_threads.exit_code == 2);
    CHECK(bad_threads.err.find("--threads") != std::string::npos);
    CHECK_FALSE(test::fileExists(test::scratchPath("block75_bad_threads.vtu")));
  }

  const std::string none = test::scratchPath("block_none.vtu");
  Run bad = runCli("simplify " + q(vol) + " --label 3 --rate 0.75 --planes some -o " + q(none));
  CHECK(bad.exit_code == 2);
  CHECK(bad.err.find("--planes") != std::string::npos);
  CHECK(lineCount(bad.err) == 1);
  CHECK_FALSE(test::fileExists(none));
  Run bad_layering =
      runCli("simplify " + q(vol) + " --label 3 --rate 0.75 --layering sideways -o " + q(none));
  CHECK(bad_layering.exit_code == 2);
  CHECK(bad_layering.err.find("--layering 'sideways'") != std::string::npos);
  CHECK(lineCount(bad_layering.err) == 1);
  CHECK_FALSE(test::fileExists(none));
  Run bad_extra =
      runCli("simplify " + q(vol) + " --label 3 --rate 0.75 --extra-slabs many -o " + q(none));
  CHECK(bad_extra.exit_code == 2);
  CHECK(bad_extra.err.find("--extra-slabs") != std::string::npos);
  CHECK(lineCount(bad_extra.err) == 1);
  CHECK_FALSE(test::fileExists(none));

  Run t = runCli("table " + q(vol) + " --label 3 --rates 0.5");
  INFO(t.out << t.err);
  CHECK(t.exit_code == 0);
  CHECK(t.out.find("original") != std::string::npos);
  CHECK(t.out.find("50%") != std::string::npos);
}

TEST_CASE("cli: check exits 1 on an invalid mesh") {
  lod::TetMesh mesh;
  mesh.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
  mesh.tets = {0, 2, 1, 3};  // negative orientation
  std::string path = test::scratchPath("inverted.vtk");
  REQUIRE(io::writeTetMesh(path, mesh).isOk());
  Run r = runCli("check " + q(path));
  CHECK(r.exit_code == 1);
  CHECK(r.out.find("inverted") != std::string::npos);
}

TEST_CASE("cli: mesh a closed surface on slice planes") {
  // An axis-aligned box 4 x 3 x 2 mm as an OBJ, outward triangles.
  std::string obj = test::scratchPath("box.obj");
  test::writeText(obj,
                  "v 0 0 0\nv 4 0 0\nv 4 3 0\nv 0 3 0\nv 0 0 2\nv 4 0 2\nv 4 3 2\nv 0 3 2\n"
                  "f 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\n"
                  "f 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n");
  std::string out = test::scratchPath("box.vtu");
  Run no_spacing = runCli("mesh " + q(obj) + " -o " + q(out));
  CHECK(no_spacing.exit_code == 2);
  CHECK(no_spacing.err.find("--slice-spacing") != std::string::npos);

  Run r = runCli("mesh " + q(obj) + " --slice-spacing 0.5 --voxel-size 0.5 -o " + q(out));
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  auto mesh = io::readTetMesh(out);
  REQUIRE(mesh.isOk());
  // Voxel centres strictly inside the box: 8 x 6 x 4 voxels of 0.5 mm.
  CHECK(mesh->tetCount() == 6u * 8 * 6 * 4);
  CHECK(runCli("check " + q(out)).exit_code == 0);
}
