// The impact test (test.type = "impact", scenarios/impact_slab.toml) on small targets: a free
// target keeps the momentum the projectile brings, a clamped rim stays put, a thin target is
// perforated and a slow projectile is stopped, and the outputs say so.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <unistd.h>

#include "cli_helpers.hpp"
#include "run/run.hpp"
#include "sample/sample_cache.hpp"
#include "scenario/scenario.hpp"

namespace fs = std::filesystem;
using namespace satdem;

namespace {

/// scenarios/impact_slab.toml on a 60 x 60 x `thickness` mm target (0.5 compacity, about 500
/// spheres for 30 mm) with a 12.7 mm ogive of 20 g, and the overrides.
Scenario small_impact(double thickness, std::vector<std::string> overrides) {
  std::vector<std::string> o = {fmt::format("sample.size_m=[0.06,0.06,{}]", thickness),
                                "sample.compacity=0.5",
                                "sample.seed=3",
                                "projectile.diameter_m=0.0127",
                                "projectile.length_m=0.05",
                                "projectile.mass_kg=0.02",
                                "test.clamped_rim_m=0",
                                "test.duration_s=0.0003",
                                "output.history_every=20",
                                "output.vtk_every=0",
                                "output.progress=false"};
  o.insert(o.end(), overrides.begin(), overrides.end());
  return load_scenario(fs::path(SATDEM_SOURCE_DIR) / "scenarios" / "impact_slab.toml", o);
}

RunOptions in_memory() {
  RunOptions o;
  o.write_files = false;
  o.quiet = true;
  o.sample_cache_dir = sample::sample_cache_dir_from_environment();
  return o;
}

}  // namespace

TEST(Impact, FreeTargetKeepsTheProjectilesMomentum) {
  // no walls, free edges, no damping (the impact test's default): nothing outside the projectile
  // and the spheres acts on them, and every force between two of them is equal and opposite, so
  // the total momentum stays M v0 to round-off through links breaking and fragments flying
  const Scenario s = small_impact(0.03, {"projectile.velocity_m_s=[20,0,-300]"});
  EXPECT_EQ(s.damping, 0.0);
  satdem::Run run(s, in_memory());
  const nlohmann::json summary = run.run_to_end();
  const Simulation& sim = run.simulation();
  ASSERT_GT(summary["broken_links"].get<double>(), 0);  // the target did break
  Vec3 p = sim.projectile.mass * sim.projectile.velocity;
  for (std::size_t i = 0; i < sim.particles.size(); ++i)
    p += sim.particles.mass[i] * sim.particles.velocity[i];
  const Vec3 p0 = 0.02 * Vec3(20, 0, -300);
  // each step adds round-off of about 1e-16 of the largest momentum per sphere; 1e-9 of M v0
  // over about 1,500 steps leaves four orders of magnitude to spare
  EXPECT_NEAR((p - p0).norm(), 0.0, 1e-9 * p0.norm()) << p.transpose();
  EXPECT_EQ(summary["striking_velocity_m_s"].get<double>(), p0.norm() / 0.02);
}

TEST(Impact, ClampedRimStaysWhereItWas) {
  const Scenario s = small_impact(0.03, {"test.clamped_rim_m=0.008"});
  satdem::Run run(s, in_memory());
  run.run_to_end();
  const auto& P = run.simulation().particles;
  std::size_t rim = 0;
  for (std::size_t i = 0; i < P.size(); ++i) {
    const Vec3& x0 = P.initial_position[i];
    const bool near_edge = std::min({x0[0], 0.06 - x0[0], x0[1], 0.06 - x0[1]}) < 0.008;
    EXPECT_EQ(P.group[i] == 3, near_edge) << i;
    if (!near_edge) continue;
    ++rim;
    EXPECT_EQ(P.position[i], x0) << i;
  }
  EXPECT_GT(rim, 100u);
}

TEST(Impact, ThinTargetIsPerforatedASlowProjectileIsStopped) {
  // 600 m/s through 16 mm: the nose leaves through the rear face, and the residual velocity is
  // the projectile's speed at the end, below the striking velocity
  {
    satdem::Run run(
        small_impact(0.016, {"projectile.velocity_m_s=[0,0,-600]", "test.duration_s=0.0004"}),
        in_memory());
    const nlohmann::json s = run.run_to_end();
    EXPECT_TRUE(s["perforated"].get<bool>()) << s.dump(2);
    const double residual = s["residual_velocity_m_s"];
    EXPECT_GT(residual, 0.0);
    EXPECT_LT(residual, 600.0);
    EXPECT_DOUBLE_EQ(residual, run.simulation().projectile.velocity.norm());
    EXPECT_GT(s["penetration_depth_m"].get<double>(), 0.016);
  }
  // 20 m/s against 30 mm held by its rim (a free target would be pushed away as a whole): the
  // nose goes in a little, and the projectile stops or comes back
  {
    satdem::Run run(small_impact(0.03, {"projectile.velocity_m_s=[0,0,-20]",
                                        "test.clamped_rim_m=0.008", "test.duration_s=0.002"}),
                    in_memory());
    const nlohmann::json s = run.run_to_end();
    EXPECT_FALSE(s["perforated"].get<bool>());
    EXPECT_EQ(s["residual_velocity_m_s"].get<double>(), 0.0);
    const double depth = s["penetration_depth_m"];
    EXPECT_GT(depth, 0.0);
    EXPECT_LT(depth, 0.015);
    const std::string reason = s["end_reason"];
    EXPECT_TRUE(reason == "the projectile rebounded" ||
                reason == "the projectile came to rest in the target")
        << reason;
    // a held target gives back at most what it took: it comes back slower than it struck
    // (about 11 m/s, 2026-12-17: the target keeps its waves and its broken links)
    EXPECT_LT(run.simulation().projectile.velocity.norm(), 20.0);
  }
}

TEST(Impact, WritesTheProjectilesHistory) {
  const fs::path dir = fs::temp_directory_path() / fmt::format("satdem-impact-{}", ::getpid());
  fs::remove_all(dir);
  RunOptions o;
  o.out_dir = dir;
  o.quiet = true;
  o.sample_cache_dir = sample::sample_cache_dir_from_environment();
  satdem::Run run(small_impact(0.03, {"test.duration_s=0.0001"}), o);
  const nlohmann::json s = run.run_to_end();
  std::ifstream in(dir / "projectile.csv");
  std::string header, line, last;
  std::getline(in, header);
  EXPECT_EQ(header.rfind("step,time_s,tip_x_m,tip_y_m,tip_z_m,velocity_x_m_s", 0), 0u) << header;
  std::size_t rows = 0;
  while (std::getline(in, line)) last = line, ++rows;
  // a row every 20 steps and the final one
  EXPECT_EQ(rows, run.history().rows());
  std::istringstream cells(last);
  std::string step;
  std::getline(cells, step, ',');
  EXPECT_EQ(std::stoll(step), s["steps"].get<std::int64_t>());
  for (const char* key : {"striking_velocity_m_s", "residual_velocity_m_s", "penetration_depth_m",
                          "perforated", "front_crater_diameter_m", "rear_crater_diameter_m",
                          "ejected_mass_kg", "broken_links", "projectile", "energies_J"})
    EXPECT_TRUE(s.contains(key)) << key;
  fs::remove_all(dir);
}

TEST(Impact, CheckpointAndResumeGiveTheUninterruptedRun) {
  // an impact run stopped mid-penetration and resumed gives the same files as the run of one
  // piece: the projectile, its contacts' shear springs and what the test tracked are in the
  // state; with the tensile rate effect too (the resumed run must apply it again)
  for (const std::string dif : {"none", "malvar_ross"}) {
    SCOPED_TRACE(dif);
    const fs::path base =
        fs::temp_directory_path() / fmt::format("satdem-impact-ckpt-{}-{}", ::getpid(), dif);
    fs::remove_all(base);
    auto options = [&](const char* sub) {
      RunOptions o;
      o.out_dir = base / sub;
      o.quiet = true;
      o.sample_cache_dir = sample::sample_cache_dir_from_environment();
      return o;
    };
    const Scenario s =
        small_impact(0.03, {"projectile.velocity_m_s=[10,0,-300]", "projectile.friction=0.4",
                            "test.duration_s=0.0002", "material.tensile_dif=\"" + dif + "\""});
    satdem::Run whole(s, options("whole"));
    whole.run_to_end();
    {
      satdem::Run first(s, options("first"));
      first.advance(100);
      while (!first.finished() && first.simulation().projectile.touching < 3) first.advance(1);
      first.advance(3);  // mid-penetration, the shear springs loaded
      ASSERT_FALSE(first.finished());
      ASSERT_GT(first.simulation().projectile.touching, 0u);
      ASSERT_GT(first.simulation().projectile.friction_dissipated, 0.0);
      first.checkpoint(base / "first" / "state.satdem-ckpt");
    }
    satdem::Run resumed =
        satdem::Run::resume(base / "first" / "state.satdem-ckpt", options("second"));
    resumed.run_to_end();
    auto bytes = [](const fs::path& f) {
      std::ifstream in(f, std::ios::binary);
      std::stringstream ss;
      ss << in.rdbuf();
      return ss.str();
    };
    for (const char* file : {"projectile.csv", "history.csv"})
      EXPECT_EQ(bytes(base / "whole" / file), bytes(base / "second" / file)) << file;
    nlohmann::json a = nlohmann::json::parse(bytes(base / "whole" / "summary.json"));
    nlohmann::json b = nlohmann::json::parse(bytes(base / "second" / "summary.json"));
    for (const char* key : {"residual_velocity_m_s", "penetration_depth_m", "broken_links",
                            "energies_J", "front_crater_diameter_m", "ejected_mass_kg", "steps"})
      EXPECT_EQ(a[key], b[key]) << key;
    fs::remove_all(base);
  }
}

TEST(Impact, CommandDrawsTheFigures) {
  // `satdem run` of an impact test ends with scripts/plot_impact.py: the speed against time and
  // the mid-plane damage cut, from projectile.csv and the last spheres_*.vtp
  const fs::path dir = fs::temp_directory_path() / fmt::format("satdem-impact-cli-{}", ::getpid());
  fs::remove_all(dir);
  const fs::path scenario = fs::path(SATDEM_SOURCE_DIR) / "scenarios" / "impact_slab.toml";
  const auto r = satdem::testing::run_satdem(
      "run " + scenario.string() + " --out " + dir.string() +
      " -q --set 'sample.size_m=[0.06,0.06,0.03]' --set sample.compacity=0.5 --set sample.seed=3"
      " --set projectile.diameter_m=0.0127 --set projectile.length_m=0.05"
      " --set projectile.mass_kg=0.02 --set test.clamped_rim_m=0.008"
      " --set test.duration_s=0.00005 --set output.history_every=20");
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* file : {"impact_velocity.png", "impact_damage_cut.png", "projectile.csv",
                           "spheres.pvd", "projectile.pvd", "projectile_000000000.vtp"})
    EXPECT_GT(fs::file_size(dir / file), 200u) << file << "\n" << r.output;
  fs::remove_all(dir);
}

TEST(Impact, EnergyBalanceClosesWithoutDamping) {
  // No damping: the projectile's initial kinetic energy is found again, at every row, as kinetic
  // energy (projectile, spheres), energy stored in the links and contacts (their law's unloading
  // paths, model/link_energy.hpp) and in the projectile's contact springs, and what the law
  // dissipated (damage, compaction, slip) and the projectile's friction. Nothing of it is computed
  // from the others: the kinetic energies come from the integrated velocities, the rest from the
  // interactions' state and the law. The issue asks for 2 %; measured 0.08 % at the default
  // step and 0.035 % at half of it (2026-12-17, a 100 x 100 x 40 mm slab at 300 m/s): the
  // remainder is the time integration's.
  satdem::Run run(small_impact(0.03, {"projectile.velocity_m_s=[0,0,-300]",
                                      "test.clamped_rim_m=0.008", "test.duration_s=0.0002"}),
                  in_memory());
  const nlohmann::json s = run.run_to_end();
  ASSERT_FALSE(s["energy_balance_error"].is_null());
  const double error = s["energy_balance_error"];
  EXPECT_LT(std::abs(error), 0.02) << s["energies_J"].dump(2);
  // the target took a real share of it: broken links, dissipation, flying fragments
  const auto& e = s["energies_J"];
  EXPECT_GT(e["dissipated_damage"].get<double>() + e["dissipated_slip"].get<double>(),
            0.05 * e["projectile_kinetic_initial"].get<double>());
  // with damping the balance has a sink it does not sum: no figure rather than a wrong one
  satdem::Run damped(small_impact(0.03, {"time.damping=0.2", "test.duration_s=0.00005"}),
                     in_memory());
  EXPECT_TRUE(damped.run_to_end()["energy_balance_error"].is_null());
}

TEST(Impact, TensileRateEffectKeepsTheEnergyBalanceAndStrengthensTheTarget) {
  // material.tensile_dif = "malvar_ross": the links' tensile envelope stretched by the DIF of
  // their opening rate (model/rate_effect.hpp). The damage energies the law reports scale with
  // DIF^2 and the stored energy follows the same damage, so the balance closes as without it
  // (the 2 %); the stronger links take more of the projectile's energy: fewer break and
  // the projectile keeps less speed.
  std::vector<std::string> o = {"projectile.velocity_m_s=[0,0,-300]", "test.clamped_rim_m=0.008",
                                "test.duration_s=0.0002"};
  satdem::Run plain(small_impact(0.03, o), in_memory());
  const nlohmann::json a = plain.run_to_end();
  o.push_back("material.tensile_dif=\"malvar_ross\"");
  satdem::Run rated(small_impact(0.03, o), in_memory());
  const nlohmann::json b = rated.run_to_end();
  ASSERT_FALSE(b["energy_balance_error"].is_null());
  EXPECT_LT(std::abs(b["energy_balance_error"].get<double>()), 0.02) << b["energies_J"].dump(2);
  EXPECT_LT(b["broken_links"].get<double>(), a["broken_links"].get<double>());
  auto speed = [](const nlohmann::json& s) {
    const auto v = s["final_velocity_m_s"].get<std::vector<double>>();
    return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  };
  EXPECT_LT(speed(b), speed(a));
}

TEST(Impact, TrackedTimeStepEstimateIsTheFullOneAtEveryStep) {
  // The time-step guard asks for the spring-sum estimate at every change of the contact list,
  // which in an impact is almost every step (links break, their pairs join the contacts); the
  // tracked form recomputes only the spheres whose interactions changed since its last call and
  // must give the full computation's bits whatever happened in between: breaks not yet retired,
  // retirements, the compaction of the retired links, searches of the whole sample.
  // Twice: the shipped water, and the per-sphere pore water whose undrained stiffness the
  // estimate adds over every unbroken pair (with the spring sum's step: Lanczos leaves it out)
  for (const std::vector<std::string>& water :
       {std::vector<std::string>{},
        std::vector<std::string>{"material.water_model=\"pore_pressure\"", "material.saturation=1",
                                 "time.step_estimate=\"spring_sum\"", "time.safety_factor=0.7"}}) {
    std::vector<std::string> keys = {"projectile.velocity_m_s=[0,0,-400]",
                                     "test.clamped_rim_m=0.008", "test.duration_s=0.0001"};
    keys.insert(keys.end(), water.begin(), water.end());
    satdem::Run run(small_impact(0.03, keys), in_memory());
    const Simulation& sim = run.simulation();
    std::size_t checked = 0;
    while (!run.finished()) {
      run.advance(1);
      const double tracked = sim.tracked_critical_time_step();
      ASSERT_EQ(tracked, sim.critical_time_step()) << "step " << run.step();
      ++checked;
      // and twice in a row (nothing changed): the kept sums as they are
      if (run.step() % 50 == 0) {
        ASSERT_EQ(sim.tracked_critical_time_step(), tracked);
      }
    }
    // the run did what the estimate has to follow
    EXPECT_GT(sim.total_broken_links(), 100u);
    EXPECT_GT(sim.neighbor_searches(), 2u);
    EXPECT_GT(sim.neighbor_rebuilds(), sim.neighbor_searches() + 20);  // retirements
    EXPECT_GT(checked, 100u);
  }
}
