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

#include <cmath>
#include <filesystem>
#include <string>

#include "parallel/comm.hpp"
#include "run/run.hpp"
#include "run/run_scenario.hpp"
#include "run/state_slices.hpp"
#include "scenario/scenario.hpp"

using namespace satdem;

namespace {
nlohmann::json run_in_memory(const std::string& file, const std::vector<std::string>& sets) {
  const Scenario s = load_scenario(std::string(SATDEM_SOURCE_DIR) + "/scenarios/" + file, sets);
  RunOptions o;
  o.write_files = false;
  o.quiet = true;
  return run_scenario(s, o);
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
  const nlohmann::json r = run_in_memory(
      "uniaxial_tension.toml",
      {"sample.size_m=[0.05,0.05,0.1]", "sample.compacity=0.5", "test.strain_rate_per_s=1.25"});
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
  const std::string path =
      (std::filesystem::temp_directory_path() /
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

