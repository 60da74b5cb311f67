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

/// summary.json: the part written before the loop plus the end of the run.
nlohmann::json end_summary(const Scenario& s, const Simulation& sim, const LabTest& test,
                           const RunState& st, const std::string& status,
                           const std::string& end_reason);

/// Once, when the loading has enough history rows past the ramp: a warning on stderr if their
/// median unbalanced-force ratio shows a rate set too fast by mistake.
void warn_if_not_quasi_static(const Scenario& s, const Simulation& sim, const LabTest& test,
                              const RunState& st);

}  // namespace satdem
