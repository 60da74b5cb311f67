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
  Guards(const Scenario& s, const Simulation& sim, const RunState& st);

  /// The work the walls and the driven layers did on the sample during the last step.
  void add_work(const Simulation& sim, RunState& st) const;
  /// Every step: non-finite values and spheres outside the walls; the time step at each
  /// neighbour rebuild (and every kTimeStepCheckEvery steps); the kinetic energy every
  /// kEnergyCheckEvery steps.
  std::optional<Failure> check(const Simulation& sim, RunState& st) const;

 private:
  std::string step_text(const Simulation& sim) const;
  std::string stability_advice() const;
  std::optional<Failure> check_state(const Simulation& sim) const;
  std::optional<Failure> check_time_step(const Simulation& sim, RunState& st) const;
  std::optional<Failure> check_energy(const Simulation& sim, RunState& st) const;

  const Scenario& s_;
  std::vector<std::size_t> blocked_;
  double energy_floor_ = 0;
  double time_step_limit_ = 0;
};

}  // namespace satdem
