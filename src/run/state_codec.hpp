// A run's state as checkpoint bytes and back (docs/CHECKPOINTS.md): sections "run" (the
// scenario's text, the RunState), "simulation" (the law by its key, particles, links, contacts,
// walls, neighbour state) and "lab_test" (phase and servo state).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "engine/simulation.hpp"
#include "loading/lab_test.hpp"
#include "run/run_state.hpp"
#include "scenario/scenario.hpp"

namespace satdem {

/// The scenario as given: its text, where it came from, the overrides.
struct ScenarioSource {
  std::string text, origin, dir, file;
  std::vector<std::string> overrides;
};

/// The checkpoint file's bytes, built in `buffer` (whose capacity is reused: a state of the same
/// size is serialised again without allocating).
std::string encode_state(const Scenario& s, const Simulation& sim, const LabTest& test,
                         const RunState& st, std::string buffer = {});

struct DecodedState {
  ScenarioSource source;
  Simulation sim;
  LabTest::State test;
  RunState st;
  /// The checkpoint has the pore water's section (material.water_model = "pore_pressure"): its
  /// pairs, link volume density and pore_pressure.csv are in sim and st.
  bool pore_water = false;
};

/// The same bytes from the parts of a decoded state.
std::string encode_state(const ScenarioSource& source, const Simulation& sim,
                         const LabTest::State& test, const RunState& st, std::string buffer = {});

/// A decoded state without its spheres and interactions: what every rank of a resumed run needs
/// besides its part (the run's state, the test's, the settings, clock, walls, projectile and
/// dissipation totals; the count of broken links left to the whole's holder), as checkpoint bytes
/// that decode_state(bytes, name, true) reads.
std::string encode_globals(const DecodedState& d);

/// Reads and checks a checkpoint's bytes; InputError naming `name` and what is wrong. With
/// `globals`, encode_globals()'s bytes: no spheres, and the initial links per sphere of the
/// whole run.
DecodedState decode_state(std::string_view bytes, const std::string& name, bool globals = false);

/// Reads a checkpoint's bytes down to the last field and checks their consistency (sizes,
/// indices, flags), without running. Returns the step the checkpoint was written at.
std::int64_t validate_checkpoint(std::string_view bytes, const std::string& name);

}  // namespace satdem
