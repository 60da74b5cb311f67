// A steppable run (docs/ARCHITECTURE.md, "One run"): built from a Scenario, it owns the
// Simulation, the LabTest and the RunState, and advances them step by step. After each step it
// calls its pieces in a fixed order: the guards (guards.hpp), the test's control, the history
// (history.hpp), the recorders (recorders.hpp) and the checkpoint policy
// (checkpoint_policy.hpp). `satdem run`, `satdem resume`, calibration and the Python module
// drive it; stepping in chunks gives the same bytes as running to the end at once.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <vector>

#include "engine/simulation.hpp"
#include "loading/lab_test.hpp"
#include "run/history.hpp"
#include "run/options.hpp"
#include "sample/generator.hpp"
#include "sample/packing_over_ranks.hpp"
#include "sample/sample.hpp"
#include "scenario/scenario.hpp"

namespace satdem {

/// The generator's input for the scenario's sample.* keys.
sample::PackingSpec packing_spec(const Scenario& s);

/// The packing by cells' options for the scenario (the impact test's cylinder, a given I_r).
sample::CellPackingOptions cell_packing_options(const Scenario& s);

/// Builds the sample (generated, through the cache directory if not empty, or loaded) with its
/// links, as the scenario says; the packing by cells (sample.generator = "cells") by this
/// process alone.
sample::Sample build_sample(const Scenario& s, const std::filesystem::path& cache_dir = {});

/// The volume-weighted mean S_r of the sample's spheres under the scenario's saturation field
/// (the undrained water's sample S_r), its sums exact (sample_saturation_over_slices()'s bits).
double sample_saturation_of(const Scenario& s, const sample::Sample& smp);

/// sample_saturation_of() the sample that every rank's slice makes up, as an exact sum over the
/// ranks (collective): the same bits on any number of them.
double sample_saturation_over_slices(const Scenario& s, const sample::SampleSlice& slice,
                                     const parallel::Comm& comm);

/// A decomposed run's part of the sample: the global index of each of its spheres, in order, and
/// what needs the whole sample.
struct SamplePart {
  std::span<const std::size_t> index;
  double sample_saturation = 0;  ///< sample_saturation_of() the whole sample
};

/// Sets up a Simulation from a sample: particles, saturation field, masses, links, time step.
/// With `part`, a decomposed run's part (the set-up by regions, docs/PARALLEL.md): smp holds the
/// part's spheres (entry k is sphere part->index[k], in global order, in the whole sample's box)
/// and sim's part is set (make_local_domain_from_slices()); its links are those among them but the
/// ones between two ghosts, and every sum and estimate is over all the ranks (collective), so
/// that each rank's part is the one-rank simulation's, to the bit.
void setup_simulation(Simulation& sim, const Scenario& s, const sample::Sample& smp,
                      const SamplePart* part = nullptr);

/// The scenario keys a resumed run may change (`satdem resume --set`): where it stops and what it
/// writes, never its physics.
const std::vector<std::string>& resumable_keys();

class Run {
 public:
  /// Builds the sample and the simulation, prepares the output directory (opt.write_files) and
  /// writes the initial outputs. A "sample" scenario is finished at once.
  Run(const Scenario& s, const RunOptions& opt);
  /// Continues the run saved in `checkpoint` (a checkpoint file, or a run's directory holding
  /// checkpoint.satdem-ckpt). Outputs go to opt.out_dir if opt.write_files (empty: the
  /// directory of the checkpoint). `changes` ("key=value") may change only resumable_keys().
  static Run resume(const std::filesystem::path& checkpoint, const RunOptions& opt,
                    const std::vector<std::string>& changes = {});
  Run(Run&&) noexcept;
  Run& operator=(Run&&) noexcept;
  ~Run();

  /// Advances by up to `steps` steps, stopping early at the end of the test or at max_steps;
  /// when the run reaches its end, writes its final outputs. Returns the steps done. A guard that
  /// fails throws NumericalError (after writing summary.json with status "failed" and the last
  /// good state); a stop signal throws RunInterrupted after a checkpoint.
  std::int64_t advance(std::int64_t steps);
  /// Advances to the end; returns summary.json's content with "timing" (timing.json) added.
  nlohmann::json run_to_end();
  /// The test ended or max_steps was reached, and the final outputs are written.
  bool finished() const;
  /// Steps of the loop done so far (resumes included).
  std::int64_t step() const;
  /// Simulated time [s].
  double time() const;

  const History& history() const;
  /// summary.json as it is now: the final one when finished(), else with status "running".
  nlohmann::json summary() const;
  /// timing.json of the segment so far.
  nlohmann::json timing() const;

  const Scenario& scenario() const;
  const Simulation& simulation() const;
  const LabTest& test() const;
  const Particles& particles() const { return simulation().particles; }
  const Interactions& links() const { return simulation().links; }
  const Interactions& contacts() const { return simulation().contacts; }

  /// Changes the confining pressure of a triaxial test from the next step on [Pa] (the walls
  /// under stress control follow it; before the deviatoric phase, the hydrostatic stage ends at
  /// the new value). InputError for another test type or a pressure <= 0.
  void set_confining_pressure(double pressure);

  /// Writes the state to `path` (atomically); resume() continues from it. InputError if the
  /// scenario was built in code (a checkpoint stores the scenario's text).
  void checkpoint(const std::filesystem::path& path) const;

 private:
  struct Impl;
  explicit Run(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace satdem
