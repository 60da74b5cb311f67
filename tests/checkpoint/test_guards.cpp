// Numerical guards: each is triggered on purpose through the run loop's test hook. The run
// must stop with a NumericalError naming the step and the sphere, write summary.json with
// status "failed" and what happened, and leave the last good state as a checkpoint that
// resumes (without the fault) to the end.
#include <cmath>
#include <limits>

#include "checkpoint_helpers.hpp"
#include "core/error.hpp"
#include "io/checkpoint.hpp"
#include "sample/sample_cache.hpp"

#ifdef _OPENMP
#include <omp.h>
#endif

namespace fs = std::filesystem;
using namespace satdem;
using namespace satdem::testing;

namespace {

struct Outcome {
  std::string message;
  nlohmann::json summary;
  fs::path dir;
};

Outcome run_with_fault(const std::string& name, const std::function<void(Simulation&)>& fault,
                       std::int64_t at, CheckpointEvery every = {},
                       const std::vector<std::string>& overrides = {}) {
#ifdef _OPENMP
  omp_set_num_threads(1);
#endif
  const Scenario s = load(short_compression(), overrides);
  Outcome o;
  o.dir = fresh_dir("guard_" + name);
  RunOptions opt;
  opt.sample_cache_dir = sample::sample_cache_dir_from_environment();
  opt.quiet = true;
  opt.out_dir = o.dir;
  opt.checkpoint_every = every;
  opt.after_step = [&](Simulation& sim, std::int64_t step) {
    if (step == at) fault(sim);
  };
  try {
    run_scenario(s, opt);
    ADD_FAILURE() << name << ": the run did not fail";
  } catch (const NumericalError& e) {
    o.message = e.what();
  }
  o.summary = read_json(o.dir / "summary.json");
  return o;
}

void expect_failure(const Outcome& o, const std::string& guard, std::int64_t step,
                    std::int64_t good_step) {
  EXPECT_EQ(o.summary["status"], "failed") << o.message;
  const auto& f = o.summary["failure"];
  EXPECT_EQ(f["guard"], guard) << o.message;
  EXPECT_EQ(f["step"], step) << o.message;
  EXPECT_NE(o.message.find("step " + std::to_string(step) + " "), std::string::npos) << o.message;
  EXPECT_NE(o.message.find("What to do:"), std::string::npos) << o.message;
  EXPECT_FALSE(f["advice"].get<std::string>().empty());
  // the last good state, saved before the failing step, is a valid checkpoint
  EXPECT_EQ(f["last_good_step"], good_step) << o.message;
  const fs::path ckpt = o.dir / "checkpoint.satdem-ckpt";
  EXPECT_EQ(validate_checkpoint(io::read_checkpoint_file(ckpt), ckpt.string()), good_step);
  EXPECT_NE(o.message.find("last good state (step " + std::to_string(good_step) + ")"),
            std::string::npos)
      << o.message;
  EXPECT_TRUE(fs::exists(o.dir / "history.csv"));
}

}  // namespace

TEST(Guards, NonFinitePositionNamesTheSphereAndTheStep) {
  const auto o = run_with_fault(
      "nan",
      [](Simulation& sim) {
        sim.particles.position[7][1] = std::numeric_limits<double>::quiet_NaN();
      },
      120);
  expect_failure(o, "non_finite", 120, 0);
  EXPECT_NE(o.message.find("sphere 7 has a non-finite position"), std::string::npos) << o.message;
  EXPECT_EQ(o.summary["failure"]["sphere"], 7);
  EXPECT_NE(o.message.find("time.safety_factor"), std::string::npos) << o.message;
}

TEST(Guards, NonFiniteForceNamesTheLink) {
  const auto o = run_with_fault(
      "nan_force",
      [](Simulation& sim) {
        sim.links.force_b[3].setConstant(std::numeric_limits<double>::infinity());
        const Index a = sim.links.pair[3][0];
        sim.particles.force[a].setConstant(std::numeric_limits<double>::infinity());
      },
      50);
  EXPECT_NE(o.message.find("has a non-finite force"), std::string::npos) << o.message;
  EXPECT_NE(o.message.find("its link 3 (spheres"), std::string::npos) << o.message;
  EXPECT_EQ(o.summary["failure"]["link"], 3);
}

TEST(Guards, SpherePastAWall) {
  const auto o = run_with_fault(
      "wall",
      [](Simulation& sim) {
        sim.particles.position[3][0] =
            sim.walls.at(0, 0).position - 1e-3;  // teleported past the low x wall
      },
      200, CheckpointEvery{50, 0});
  expect_failure(o, "outside_walls", 200, 150);
  EXPECT_NE(o.message.find("sphere 3 (centre"), std::string::npos) << o.message;
  EXPECT_NE(o.message.find("below the low x wall"), std::string::npos) << o.message;
  EXPECT_NE(o.message.find("walls.stiffness_factor"), std::string::npos) << o.message;
  EXPECT_EQ(o.summary["failure"]["wall"], 0);
  // the last good state resumes, without the fault, to the end
  RunOptions r;
  r.sample_cache_dir = sample::sample_cache_dir_from_environment();
  r.quiet = true;
  const auto summary = resume_run(o.dir, r);
  EXPECT_EQ(summary["status"], "completed");
}

TEST(Guards, TimeStepAboveTheCriticalEstimate) {
  // as if the contacts had made the sample three times stiffer than the step was chosen for
  const auto o = run_with_fault(
      "dt",
      [](Simulation& sim) {
        sim.settings.dt *= 3;
        sim.invalidate_neighbors();
      },
      100);
  EXPECT_EQ(o.summary["failure"]["guard"], "time_step") << o.message;
  EXPECT_NE(o.message.find("times the critical estimate"), std::string::npos) << o.message;
  EXPECT_NE(o.message.find("lower time.safety_factor (now 0.7) to"), std::string::npos)
      << o.message;
  EXPECT_GT(o.summary["failure"]["ratio"].get<double>(), 1.414);
}

TEST(Guards, TimeStepAboveTheStabilityLimit) {
  // time.step_estimate = "eigenvalue": the step at 0.8 of the Lanczos limit, then 1.5 times that,
  // 1.2 times the limit, where the linearised scheme diverges. The guard sees the spring sum
  // unchanged (no contact added stiffness), keeps the limit it computed and stops on it.
  const auto o =
      run_with_fault("dt_eigen",
                     [](Simulation& sim) {
                       sim.settings.dt *= 1.5;
                       sim.invalidate_neighbors();
                     },
                     100, {}, {"time.step_estimate=\"eigenvalue\"", "time.safety_factor=0.8"});
  EXPECT_EQ(o.summary["failure"]["guard"], "time_step") << o.message;
  EXPECT_NE(o.message.find("times the stability limit"), std::string::npos) << o.message;
  // the limit the guard holds is the one the run started from (computed again at the guard's
  // first check, a step later: the normals have turned by ~1e-7 since), so the ratio is 1.2
  EXPECT_NEAR(o.summary["failure"]["ratio"].get<double>(), 1.2, 1.2e-4);
  EXPECT_NEAR(o.summary["failure"]["critical_time_step_estimate_s"].get<double>(),
              o.summary["stability_limit_s"].get<double>(),
              1e-4 * o.summary["stability_limit_s"].get<double>());
}

TEST(Guards, KineticEnergyFromNowhere) {
  // energy the loading never supplied: every free sphere kicked at 5 m/s (the work so far is ~0.01
  // J)
  const auto o = run_with_fault(
      "energy",
      [](Simulation& sim) {
        for (std::size_t i = 0; i < sim.particles.size(); ++i)
          sim.particles.velocity[i] = Vec3(3.0, -4.0, 0.0);
      },
      300);
  expect_failure(o, "kinetic_energy", 300, 0);
  EXPECT_NE(o.message.find("the integration creates energy"), std::string::npos) << o.message;
  EXPECT_GT(o.summary["failure"]["kinetic_energy_J"].get<double>(),
            10 * o.summary["failure"]["external_work_J"].get<double>());
}

// Steady runs of each kind stay far from every guard (the thresholds leave a margin).
TEST(Guards, QuietOnNormalRuns) {
#ifdef _OPENMP
  omp_set_num_threads(1);
#endif
  for (const auto& [file, extra] : std::vector<std::pair<fs::path, std::vector<std::string>>>{
           {short_compression(), {}},
           {scenario_file("uniaxial_tension.toml"), {"output.vtk_links=false"}},
           {scenario_file("triaxial.toml"),
            {"test.confining_pressure_MPa=20", "test.max_axial_strain=0.003",
             "test.strain_rate_per_s=50"}}}) {
    RunOptions opt;
    opt.sample_cache_dir = sample::sample_cache_dir_from_environment();
    opt.write_files = false;
    opt.quiet = true;
    const auto summary = run_scenario(load(file, extra), opt);
    EXPECT_EQ(summary["status"], "completed") << file;
    const auto& g = summary["timing"]["guards"];
    EXPECT_LT(g["max_kinetic_energy_over_external_work"].get<double>(), 1.0) << file;
    EXPECT_LT(g["max_time_step_over_critical_estimate"].get<double>(), 1.0) << file;
  }
}
