// satdem::Run, the steppable run: chunks give the run of one piece, the history table and its
// CSV agree, the summary's peak strain, the confining pressure changed mid-run, checkpoints in
// memory and on disk.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.hpp"
#include "io/checkpoint.hpp"
#include "run/run.hpp"
#include "sample/sample_cache.hpp"
#include "scenario/scenario.hpp"

namespace fs = std::filesystem;
using namespace satdem;

namespace {

/// scenarios/<file> on a small sample (30 x 30 x 60 mm, ~400 spheres), with overrides.
Scenario small(const std::string& file, std::vector<std::string> overrides) {
  overrides.insert(overrides.begin(),
                   {"sample.size_m=[0.03,0.03,0.06]", "sample.compacity=0.55", "sample.seed=3",
                    "output.history_every=10", "output.progress=false"});
  return load_scenario(fs::path(SATDEM_SOURCE_DIR) / "scenarios" / file, overrides);
}

RunOptions in_memory() {
  RunOptions o;
  o.write_files = false;
  o.quiet = true;
  o.sample_cache_dir = sample::sample_cache_dir_from_environment();
  return o;
}

const std::vector<std::string> kShortTriaxial = {
    "test.confining_pressure_MPa=50", "test.max_axial_strain=0.003", "material.saturation=0.5"};

}  // namespace

TEST(SteppableRun, ChunksOfAnySizeGiveTheRunOfOnePiece) {
  const Scenario s = small("triaxial.toml", kShortTriaxial);
  satdem::Run whole(s, in_memory());
  const nlohmann::json a = whole.run_to_end();
  ASSERT_EQ(a["status"], "completed");
  for (std::int64_t chunk : {1, 7, 100}) {
    satdem::Run r(s, in_memory());
    std::int64_t calls = 0;
    while (!r.finished()) {
      const std::int64_t done = r.advance(chunk);
      EXPECT_LE(done, chunk);
      ++calls;
    }
    EXPECT_GE(calls, whole.step() / chunk);
    EXPECT_EQ(r.step(), whole.step()) << chunk;
    EXPECT_EQ(r.history().csv(), whole.history().csv()) << chunk;
    EXPECT_EQ(r.summary().dump(), whole.summary().dump()) << chunk;
    EXPECT_EQ(r.advance(10), 0);  // finished: no more steps
  }
}

TEST(SteppableRun, HistoryTableAndCsvAgree) {
  satdem::Run r(small("triaxial.toml", kShortTriaxial), in_memory());
  r.advance(205);
  const History& h = r.history();
  ASSERT_EQ(h.rows(), 21u);  // steps 0, 10, ..., 200
  const auto& columns = history_columns();
  std::istringstream csv(h.csv());
  std::string line;
  std::getline(csv, line);
  std::string header;
  for (const auto& c : columns) header += (header.empty() ? "" : ",") + std::string(c.name);
  EXPECT_EQ(line, header);
  std::size_t row = 0;
  while (std::getline(csv, line)) {
    std::istringstream cells(line);
    std::string cell;
    for (std::size_t c = 0; c < columns.size(); ++c) {
      ASSERT_TRUE(std::getline(cells, cell, ',')) << row << " " << c;
      if (columns[c].format == ColumnFormat::Text)
        EXPECT_EQ(cell, h.texts(c)[row]);
      else  // the CSV's 9 (6) significant digits of the value in memory
        EXPECT_NEAR(std::stod(cell), h.numbers(c)[row], 1e-5 * std::abs(h.numbers(c)[row]) + 1e-300)
            << columns[c].name << " row " << row;
    }
    ++row;
  }
  EXPECT_EQ(row, h.rows());
  EXPECT_EQ(h.numbers("step").back(), 200);
  EXPECT_THROW(h.numbers("phase"), std::out_of_range);
  EXPECT_EQ(r.summary()["status"], "running");
}

TEST(SteppableRun, UniaxialAxialStrainAtPeakIsThatOfTheAxialStressPeak) {
  // one value, the strain at the largest axial stress (layers load the sample), not that of q;
  // a fast rate (not quasi-static, which does not matter here) and a row at every step
  satdem::Run r(
      small("uniaxial_compression.toml",
            {"test.max_axial_strain=0.004", "test.strain_rate_per_s=10", "output.history_every=1"}),
      in_memory());
  const nlohmann::json s = r.run_to_end();
  const History& h = r.history();
  const auto& stress = h.numbers("stress_z_MPa");
  const auto& strain = h.numbers("axial_strain");
  const std::size_t k =
      static_cast<std::size_t>(std::max_element(stress.begin(), stress.end()) - stress.begin());
  EXPECT_DOUBLE_EQ(s["axial_strain_at_peak"].get<double>(), strain[k]);
}

TEST(SteppableRun, ConfiningPressureChangedMidRun) {
  satdem::Run r(
      small("triaxial.toml", {"test.confining_pressure_MPa=50", "test.max_axial_strain=0.004"}),
      in_memory());
  while (r.test().phase() != "deviatoric" && !r.finished()) r.advance(10);
  ASSERT_FALSE(r.finished());
  r.advance(40);  // of the deviatoric phase's ~200 steps
  ASSERT_FALSE(r.finished());
  r.set_confining_pressure(80);
  r.run_to_end();
  const History& h = r.history();
  const double lateral =
      0.5 * (h.numbers("stress_x_MPa").back() + h.numbers("stress_y_MPa").back());
  // the servo holds the walls at the target within a few % (test.servo_response_steps)
  EXPECT_NEAR(lateral, 80, 0.05 * 80);
  EXPECT_EQ(r.summary()["changed_during_run"][0]["set"], "test.confining_pressure_MPa=80");
  satdem::Run u(small("uniaxial_compression.toml", {}), in_memory());
  EXPECT_THROW(u.set_confining_pressure(10), InputError);
  EXPECT_THROW(r.set_confining_pressure(-1), InputError);
}

TEST(SteppableRun, CheckpointAndResumeGiveTheSameRun) {
  const fs::path dir = fs::temp_directory_path() / "satdem_test_run_checkpoint";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const Scenario s = small("triaxial.toml", kShortTriaxial);
  satdem::Run whole(s, in_memory());
  whole.run_to_end();
  satdem::Run part(s, in_memory());
  part.advance(180);                // of 265 steps, in the deviatoric phase (from about 125)
  part.set_confining_pressure(50);  // the same value: recorded, and replayed by the resume
  part.checkpoint(dir / "state.satdem-ckpt");
  satdem::Run resumed = satdem::Run::resume(dir / "state.satdem-ckpt", in_memory());
  EXPECT_EQ(resumed.step(), 180);
  EXPECT_EQ(resumed.scenario().test.confining_pressure, 50e6);
  resumed.run_to_end();
  EXPECT_EQ(resumed.history().csv(), whole.history().csv());
  nlohmann::json a = resumed.summary(), b = whole.summary();
  a.erase("changed_during_run");
  EXPECT_EQ(a.dump(), b.dump());
  EXPECT_EQ(io::read_checkpoint_file(dir / "state.satdem-ckpt").substr(0, 8), "SATDEMCK");
  fs::remove_all(dir);
}

namespace {

/// The file="..." entries of a ParaView collection.
std::vector<std::string> pvd_files(const fs::path& pvd) {
  std::ifstream in(pvd);
  std::stringstream text;
  text << in.rdbuf();
  std::vector<std::string> files;
  const std::string s = text.str(), key = "file=\"";
  for (std::size_t at = s.find(key); at != std::string::npos; at = s.find(key, at + 1)) {
    const std::size_t start = at + key.size();
    files.push_back(s.substr(start, s.find('"', start) - start));
  }
  return files;
}

fs::path test_dir(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("satdem_test_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(dir);
  return dir;
}

}  // namespace

TEST(SteppableRun, ResumedIntoAnotherFolderItsCollectionsNameEveryFile) {
  // A run writes VTK files into a/, is checkpointed into c/ (another folder, as Python's
  // run.checkpoint(path) allows) and resumed into b/: b/spheres.pvd and b/links.pvd must name
  // the files of both segments where they are, in time order.
  const fs::path root = test_dir("resume_vtk"), a = root / "a", b = root / "b", c = root / "c";
  fs::create_directories(c);
  const Scenario s = small("triaxial.toml",
                           // the step this test counts in: with the shipped 0.95 the 50 MPa phase
                           // ends before step 450, and the switch writes a file of its own
                           {"test.confining_pressure_MPa=50", "test.max_axial_strain=0.002",
                            "output.vtk_every=200", "time.safety_factor=0.7"});
  RunOptions oa = in_memory();
  oa.write_files = true;
  oa.out_dir = a;
  satdem::Run first(s, oa);
  first.advance(450);  // VTK files at steps 0, 200, 400
  first.checkpoint(c / "state.satdem-ckpt");
  const auto before = pvd_files(a / "spheres.pvd");
  ASSERT_EQ(before.size(), 3u);
  RunOptions ob = oa;
  ob.out_dir = b;
  satdem::Run resumed = satdem::Run::resume(c / "state.satdem-ckpt", ob);
  // at once, before any new file: the earlier ones, named from b/
  const auto at_resume = pvd_files(b / "spheres.pvd");
  ASSERT_EQ(at_resume.size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(at_resume[k], "../a/" + before[k]);
    EXPECT_TRUE(fs::is_regular_file(b / at_resume[k])) << at_resume[k];
  }
  resumed.run_to_end();
  for (const char* pvd : {"spheres.pvd", "links.pvd"}) {
    const auto files = pvd_files(b / pvd);
    EXPECT_GT(files.size(), 3u) << pvd;  // the resumed segment's files too
    for (const auto& f : files) EXPECT_TRUE(fs::is_regular_file(b / f)) << pvd << ": " << f;
  }
  fs::remove_all(root);
}

TEST(SteppableRun, SaturationFieldsSetEachSpheresSr) {
  // a generated sample's box is [0, size]: the S_r of each sphere from its initial centre,
  // worked out here from the keys' meaning (not through sample/saturation_field)
  const double lz = 0.06;
  {
    const Scenario s =
        small("hydrostatic.toml",
              {"material.saturation_field=\"gradient\"", "material.saturation_axis=\"z\"",
               "material.saturation_gradient=[0.2, 1.0]", "test.max_mean_stress_MPa=1"});
    satdem::Run run(s, in_memory());
    const auto& P = run.simulation().particles;
    ASSERT_GT(P.size(), 100u);
    for (std::size_t i = 0; i < P.size(); ++i)
      EXPECT_NEAR(P.saturation[i], 0.2 + 0.8 * P.initial_position[i][2] / lz, 1e-12) << i;
    // a link's S_r is its pair's mean (MODEL.md 8)
    const auto& L = run.simulation().links;
    for (std::size_t k = 0; k < L.size(); ++k) {
      const auto [a, b] = L.pair[k];
      EXPECT_NEAR(L.geometry[k].saturation, 0.5 * (P.saturation[a] + P.saturation[b]), 1e-12);
    }
  }
  {
    // layers of 10 and 20 mm, then the rest, with a 5 mm dry skin over them
    const Scenario s = small(
        "hydrostatic.toml",
        {"material.saturation_field=\"layers\"", "material.saturation_layers=[1.0, 0.5, 0.8]",
         "material.saturation_layer_thicknesses_m=[0.01, 0.02]", "material.skin_saturation=0.1",
         "material.skin_thickness_m=0.005", "test.max_mean_stress_MPa=1"});
    satdem::Run run(s, in_memory());
    const auto& P = run.simulation().particles;
    std::size_t skin = 0, layer[3] = {0, 0, 0};
    for (std::size_t i = 0; i < P.size(); ++i) {
      const Vec3 x = P.initial_position[i];
      const double depth = std::min({x[0], 0.03 - x[0], x[1], 0.03 - x[1], x[2], lz - x[2]});
      const int l = x[2] < 0.01 ? 0 : x[2] < 0.03 ? 1 : 2;
      const double want = depth < 0.005 ? 0.1 : (l == 0 ? 1.0 : l == 1 ? 0.5 : 0.8);
      EXPECT_EQ(P.saturation[i], want) << i;
      (depth < 0.005 ? skin : layer[l]) += 1;
    }
    for (int l = 0; l < 3; ++l) EXPECT_GT(layer[l], 0u) << l;  // every layer has spheres
    EXPECT_GT(skin, 0u);
  }
}
