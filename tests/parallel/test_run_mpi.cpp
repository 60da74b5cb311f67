// The run layer on the MPI ranks of this test: a Run decomposes itself over the world's ranks
// (run/run.hpp), so that `satdem run` under mpirun is this code. An impact (the projectile's
// contacts, links breaking, fragments fast enough for new plans every few tens of steps) and a
// uniaxial tension test (spheres driven by their boundary layers) run in memory on 1, 2 and 4
// ranks (ctest Mpi.Ranks1, 2, 4): every rank ends with the same numbers, and the physics checks
// hold. Under the sanitizers this is the memory check of the decomposed run layer (the
// comparison with one rank, byte for byte, is tests/scenario/mpi_run.sh's). Small and loose
// samples (compacity 0.5: the dense packing is what takes minutes under the sanitizers) and a
// tension test loaded 20 times faster than the shipped one (a consistency check, not a
// quasi-static one: 399 steps, 2.63 MPa, 70 broken links on one rank, 2026-12-20).
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "parallel/comm.hpp"
#include "run/diagnostics.hpp"
#include "run/run.hpp"
#include "run/run_scenario.hpp"
#include "run/state_slices.hpp"
#include "scenario/scenario.hpp"

using namespace satdem;

namespace {
nlohmann::json run_in_memory(const std::string& file, const std::vector<std::string>& sets,
                             std::function<void(Simulation&, std::int64_t)> after_step = {}) {
  const Scenario s = load_scenario(std::string(SATDEM_SOURCE_DIR) + "/scenarios/" + file, sets);
  RunOptions o;
  o.write_files = false;
  o.quiet = true;
  o.after_step = std::move(after_step);
  return run_scenario(s, o);
}
/// The small, fast uniaxial tension test of these tests (399 steps on one rank).
const std::vector<std::string> kSmallTension{"sample.size_m=[0.05,0.05,0.1]",
                                             "sample.compacity=0.5", "test.strain_rate_per_s=1.25"};
/// The message of the NumericalError that stops the small tension test with `fault` after each
/// step; empty if it ran to its end.
std::string guard_message(std::function<void(Simulation&, std::int64_t)> fault) {
  try {
    run_in_memory("uniaxial_tension.toml", kSmallTension, std::move(fault));
  } catch (const NumericalError& e) {
    return e.what();
  }
  return {};
}
}  // namespace

TEST(DecomposedRun, ImpactEndsAlikeOnEveryRank) {
  const parallel::Comm comm = parallel::Comm::world();
  const nlohmann::json r = run_in_memory(
      "impact_slab.toml",
      {"sample.size_m=[0.1,0.1,0.04]", "sample.compacity=0.5", "test.duration_s=0.00004"});
  ASSERT_EQ(r.value("status", ""), "completed") << r.dump(2);
  const double depth = r.at("penetration_depth_m").get<double>();
  EXPECT_GT(depth, 0.005) << "the projectile should enter the slab";
  EXPECT_TRUE(comm.same_on_every_rank(depth));
  EXPECT_TRUE(comm.same_on_every_rank(r.at("ejected_mass_kg").get<double>()));
  EXPECT_TRUE(comm.same_on_every_rank(double(r.at("broken_links").get<std::int64_t>())));
  EXPECT_GT(r.at("broken_links").get<std::int64_t>(), 0);
  // without damping the energy balance closes (the 2 % of the striking energy)
  EXPECT_LT(std::abs(r.at("energy_balance_error").get<double>()), 0.02);
  // on several ranks the fragments' motion made new plans: spheres changed ranks mid-run
  if (comm.size() > 1) {
    EXPECT_GT(r.at("timing").at("replans").get<std::int64_t>(), 0);
  }
}

TEST(DecomposedRun, UniaxialTensionEndsAlikeOnEveryRank) {
  const parallel::Comm comm = parallel::Comm::world();
  const nlohmann::json r = run_in_memory("uniaxial_tension.toml", kSmallTension);
  const double strength = r.at("tensile_strength_MPa").get<double>();
  // R30A7's tensile strength is about 3.5 MPa (targets.toml) at compacity 0.6; the loose sample
  // has fewer links per sphere and is weaker (2.63 MPa measured): within a factor of about 1.7
  // of that on any rank count, or the decomposition changed the physics
  EXPECT_GT(strength, 1.5);
  EXPECT_LT(strength, 4.5);
  EXPECT_GT(r.at("broken_links").get<std::int64_t>(), 0) << "the sample should crack";
  EXPECT_TRUE(comm.same_on_every_rank(strength));
  EXPECT_TRUE(
      comm.same_on_every_rank(r.at("localisation").at("broken_share_in_band").get<double>()));
}

TEST(DecomposedRun, ImpactCheckpointResumedOnTheRanksEndsAsUninterrupted) {
  // a checkpoint of a decomposed impact, written and resumed on these ranks, gives the summary of
  // the uninterrupted run to the bit: its motion, and the law's dissipation totals and energy
  // balance (global sums that a checkpoint gathered on rank 0 once lost: the resumed balance was
  // off by 4.7 % of the striking energy on 2 ranks)
  const parallel::Comm comm = parallel::Comm::world();
  const Scenario s = load_scenario(
      std::string(SATDEM_SOURCE_DIR) + "/scenarios/impact_slab.toml",
      {"sample.size_m=[0.1,0.1,0.04]", "sample.compacity=0.5", "test.duration_s=0.00004"});
  RunOptions o;
  o.write_files = false;
  o.quiet = true;
  const nlohmann::json whole = satdem::Run(s, o).run_to_end();
  // in the temporary folder, one name per launch (the ranks of one mpiexec share its pid as
  // their parent); on several ranks a manifest and a folder of slices, removed together
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("decomposed_impact_" + std::to_string(::getppid()) + "_on_" +
                             std::to_string(comm.size()) + "_ranks.satdem-ckpt"))
                               .string();
  {
    satdem::Run first(s, o);
    ASSERT_EQ(first.advance(60), 60);
    first.checkpoint(path);
  }
  const nlohmann::json resumed = satdem::Run::resume(path, o).run_to_end();
  comm.barrier();
  if (comm.rank() == 0) remove_checkpoint(path);
  ASSERT_EQ(resumed.value("status", ""), "completed") << resumed.dump(2);
  for (const char* key : {"penetration_depth_m", "energy_balance_error"})
    EXPECT_EQ(resumed.at(key).get<double>(), whole.at(key).get<double>()) << key;
  for (const char* key : {"dissipated_damage", "dissipated_compaction", "dissipated_slip"})
    EXPECT_EQ(resumed.at("energies_J").at(key).get<double>(),
              whole.at("energies_J").at(key).get<double>())
        << key;
  EXPECT_GT(whole.at("energies_J").at("dissipated_damage").get<double>(), 0)
      << "links should break";
}

// A guard that fails on one rank only stops every rank at the same step with its message (and
// summary.json, written by rank 0, with its failure): a NaN put into one owned sphere's position of
// the last rank, at a step of the kinetic-energy check (every 10 steps, a sum over the ranks, which
// the failing rank must still join: before the fix the job died there with MPI_ERR_TRUNCATE on 2
// ranks) and at a step without it. One rank: its own message.
TEST(DecomposedRun, AGuardFailingOnOneRankStopsEveryRankAtItsStep) {
  const parallel::Comm comm = parallel::Comm::world();
  for (const std::int64_t at : {20, 25}) {  // with and without the energy check (every 10 steps)
    const std::string message = guard_message([&](Simulation& sim, std::int64_t steps) {
      if (steps != at || comm.rank() != comm.size() - 1) return;
      for (std::size_t i = 0; i < sim.particles.size(); ++i)
        if (sim.owns(i)) {
          sim.particles.position[i][0] = std::numeric_limits<double>::quiet_NaN();
          return;
        }
    });
    ASSERT_FALSE(message.empty()) << "the run should have stopped at step " << at;
    // the failing rank's message on every rank: its step, the sphere by its number in the run
    EXPECT_NE(message.find("non-finite position"), std::string::npos) << message;
    EXPECT_EQ(message.find("step " + std::to_string(at) + " "), 0u) << message;
    EXPECT_EQ(comm.first_message(comm.rank() == 0 ? message : std::string()), message);
  }
}

// The time step checked over the ranks: the step tripled on every rank at step 20 (as if the
// contacts had stiffened the sample), a neighbour rebuild forced on the last rank only (the
// ranks rebuild on their own schedules). On several ranks every rank checks at the next step of
// the energy check, 30, against the smallest estimate of the ranks, and finds the same ratio: the
// failure is rank 0's (the lowest that found it), the same message on every rank. (Each rank on
// its own schedule: the last rank alone at step 21.) One rank: at its rebuild, step 21.
TEST(DecomposedRun, TheTimeStepIsCheckedOverTheRanksAtOneStep) {
  const parallel::Comm comm = parallel::Comm::world();
  const std::string message = guard_message([&](Simulation& sim, std::int64_t steps) {
    if (steps != 20) return;
    sim.settings.dt *= 3;
    if (comm.rank() == comm.size() - 1) sim.invalidate_neighbors();
  });
  ASSERT_FALSE(message.empty()) << "the tripled step should have stopped the run";
  EXPECT_NE(message.find("times the critical estimate"), std::string::npos) << message;
  EXPECT_EQ(message.find(comm.size() > 1 ? "step 30 " : "step 21 "), 0u) << message;
  EXPECT_EQ(comm.first_message(comm.rank() == 0 ? message : std::string()), message);
}

// The damage localisation over the ranks (run/diagnostics.hpp), each rank a scattered share of a
// made-up set of spheres in a shuffled order, against (1) the same function on one process with
// every sphere (the result must be the same bits, whatever the ranks and the order) and (2) the
// band by brute force: for every sphere's coordinate a as the low edge, the broken link ends in
// [a, a + thickness), the largest such sum and the lowest a that gives it. The coordinates are
// rounded to a grid of 0.5 mm so that many spheres share one (ties in the sort), and a sphere in
// four has no broken link (a candidate edge that holds no term of its own). Mutation-checked: a
// rank that takes only the terms of its own slab fails it on 2 and 4 ranks.
TEST(DamageLocalisationOverRanks, SameOnAnyRanksAndTheBruteForceBand) {
  const parallel::Comm comm = parallel::Comm::world();
  const std::size_t n = 1500;
  const double lo = -0.01, length = 0.1;
  SphereDamage all;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (std::size_t i = 0; i < n; ++i) {
    all.radius.push_back(0.002 + 0.002 * u(rng));
    // more spheres near z = 0.05 (a band across the slabs' boundary on 2 and 4 ranks: a rank
    // must hold the terms above its slab), the rest uniform; on a 0.5 mm grid
    const double z = u(rng) < 0.3 ? 0.05 + 0.004 * (u(rng) - 0.5) : length * u(rng);
    all.z0.push_back(lo + 0.0005 * std::round(z / 0.0005));
    const double initial = std::floor(8 + 6 * u(rng));
    const double broken = u(rng) < 0.25 ? 0.0 : std::floor(u(rng) * 4);
    all.initial.push_back(initial);
    all.intact.push_back(initial - broken);
    all.omega.push_back((initial - broken) * 0.3 * u(rng));
  }
  const DamageLocalisation whole = damage_localisation(all, lo, length);
  // this rank's share, in a shuffled order
  std::vector<std::size_t> mine;
  for (std::size_t i = 0; i < n; ++i)
    if ((i * 7919) % std::size_t(comm.size()) == std::size_t(comm.rank())) mine.push_back(i);
  std::shuffle(mine.begin(), mine.end(), std::mt19937_64(100 + std::uint64_t(comm.rank())));
  SphereDamage part;
  for (const std::size_t i : mine) {
    part.radius.push_back(all.radius[i]);
    part.z0.push_back(all.z0[i]);
    part.initial.push_back(all.initial[i]);
    part.intact.push_back(all.intact[i]);
    part.omega.push_back(all.omega[i]);
  }
  const DamageLocalisation over = damage_localisation_over_ranks(part, lo, length, comm);
  EXPECT_EQ(over.band_thickness, whole.band_thickness);
  EXPECT_EQ(over.band_low, whole.band_low);
  EXPECT_EQ(over.share, whole.share);
  EXPECT_EQ(over.uniform_share, whole.uniform_share);
  EXPECT_EQ(over.broken_links, whole.broken_links);
  EXPECT_EQ(over.broken_profile, whole.broken_profile);
  EXPECT_EQ(over.damage_profile, whole.damage_profile);

  // the brute force (every rank, on every sphere)
  double diameter = 0, total = 0;
  for (std::size_t i = 0; i < n; ++i) diameter += 2 * all.radius[i] / double(n);
  const double t = std::min(length, 2 * diameter);
  // the mean diameter summed naively: within the worst-case bound of a naive sum, n eps |sum|
  // = 1,500 x 1.1e-16 x 6 mm = 1e-15 m, and the thickness (two diameters) within twice that
  EXPECT_NEAR(whole.band_thickness, t, 2e-15);
  std::vector<double> broken(n);
  for (std::size_t i = 0; i < n; ++i) total += broken[i] = all.initial[i] - all.intact[i];
  EXPECT_EQ(whole.broken_links, 0.5 * total);
  double best = -1, best_low = 0;
  for (std::size_t j = 0; j < n; ++j) {
    const double a = all.z0[j] - lo;
    double w = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double z = all.z0[i] - lo;
      if (z >= a && z < a + whole.band_thickness) w += broken[i];
    }
    if (w > best || (w == best && a < best_low)) best = w, best_low = a;
  }
  EXPECT_EQ(whole.share, best / total);
  EXPECT_EQ(whole.band_low, best_low);
  // the band (some 12 mm) holds the crowd of spheres in [0.048, 0.052] (to the rounding of the
  // coordinates)
  EXPECT_LE(whole.band_low, 0.048 + 1e-12);
  EXPECT_GT(whole.band_low + whole.band_thickness, 0.052 - 1e-12);
  // the damage profile: each band's mean of (broken + omega) / initial, summed naively
  for (int b = 0; b < 10; ++b) {
    double sum = 0, count = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double z = all.z0[i] - lo;
      if (std::clamp(static_cast<int>(z / length * 10), 0, 9) != b) continue;
      sum += (broken[i] + all.omega[i]) / all.initial[i];
      count += 1;
    }
    ASSERT_GT(count, 0);
    // a naive sum of `count` terms in [0, 1]: its mean within count eps (the worst-case bound
    // of the sum, n eps |sum|, over count) of the exact one
    EXPECT_NEAR(whole.damage_profile[std::size_t(b)], sum / count, count * 1.2e-16) << "band " << b;
  }
}
