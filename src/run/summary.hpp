// summary.json (docs/OUTPUTS.md): the headline numbers of a run, from its state at the end (or
// at any step, for Run::summary() in the middle of a run).
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "engine/simulation.hpp"
#include "loading/lab_test.hpp"
#include "run/run_state.hpp"
#include "scenario/scenario.hpp"

namespace satdem {

/// The impact test's energy balance at one instant: the initial kinetic energy of the projectile
/// against the projectile's and the spheres' kinetic energy, the energy stored in the links and
/// contacts and in the projectile's contacts, and what the law and the projectile's friction
/// dissipated. The error is (initial - all of them) / initial: the part no mechanism accounts
/// for (time integration, the law's energy densities taken per A D0). Local damping dissipates
/// too and is not summed: with time.damping > 0 the error is NaN (summary.json: null).
struct ImpactEnergies {
  double initial = 0, stored = 0, accounted = 0, balance_error = 0;
};
ImpactEnergies impact_energies(const Simulation& sim, const LabTest& test, double spheres_kinetic);

/// summary.json: the part written before the loop plus the end of the run.
nlohmann::json end_summary(const Scenario& s, const Simulation& sim, const LabTest& test,
                           const RunState& st, const std::string& status,
                           const std::string& end_reason);

/// Once, when the loading has enough history rows past the ramp: a warning on stderr if their
/// median unbalanced-force ratio shows a rate set too fast by mistake.
void warn_if_not_quasi_static(const Scenario& s, const Simulation& sim, const LabTest& test,
                              const RunState& st);

}  // namespace satdem
