// Numerical guards (docs/ERRORS.md, docs/CHECKPOINTS.md): after each step the Run asks them
// whether the state is still usable. Each failure names the sphere or the link, the step, the
// likely cause and what to change.
#pragma once

#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "engine/simulation.hpp"
#include "run/run_state.hpp"
#include "scenario/scenario.hpp"

namespace satdem {

struct Failure {
  std::string guard;   ///< non_finite, outside_walls, time_step, kinetic_energy
  std::string what;    ///< the diagnostic
  std::string advice;  ///< what to change
  nlohmann::json detail = nlohmann::json::object();
};

class Guards {
 public:
  /// stability_limit: the Lanczos limit the run's step was set from in this state (a fresh run
  /// with time.step_estimate = "eigenvalue"), which the time-step check then starts from instead
  /// of a Lanczos run of its own at its first check; 0 when unknown (a resumed run).
  Guards(const Scenario& s, const Simulation& sim, const RunState& st, double stability_limit = 0);

  /// The work the walls and the driven layers did on the sample during the last step.
  void add_work(const Simulation& sim, RunState& st) const;
  /// Every step: non-finite values and spheres outside the walls; the time step at each
  /// neighbour rebuild (and every kTimeStepCheckEvery steps); the kinetic energy every
  /// kEnergyCheckEvery steps.
  std::optional<Failure> check(const Simulation& sim, RunState& st) const;
  /// Lanczos runs of the time-step check (time.step_estimate = "eigenvalue"; timing.json)
  int stability_limit_runs() const { return eigen_runs_; }

 private:
  std::string step_text(const Simulation& sim) const;
  std::string stability_advice() const;
  std::optional<Failure> check_state(const Simulation& sim) const;
  std::optional<Failure> check_time_step(const Simulation& sim, RunState& st) const;
  std::optional<Failure> check_energy(const Simulation& sim, RunState& st) const;

  /// The critical step the time step is measured against: the spring sum, or (time.step_estimate
  /// = "eigenvalue") the stability limit, recomputed by Lanczos only when the spring sum fell by
  /// more than kEigenRecompute since the last Lanczos run and scaled by the spring sum's fall
  /// until then (the spring sum follows the stiffness the contacts add at a small fraction of
  /// the cost).
  double critical_estimate(const Simulation& sim) const;

  const Scenario& s_;
  std::vector<std::size_t> blocked_;
  double energy_floor_ = 0;
  double time_step_limit_ = 0;
  double warn_ratio_ = 0;  ///< warn once the step is above this fraction of the estimate
  bool eigenvalue_ = false;
  mutable double spring_reference_ = 0;  ///< the spring sum at the last Lanczos run
  mutable double eigen_reference_ = 0;   ///< its stability limit
  mutable int eigen_runs_ = 0;
};

}  // namespace satdem
