// A run's state as checkpoint bytes and back (docs/CHECKPOINTS.md): sections "run" (the
// scenario's text, the RunState), "simulation" (the law by its key, particles, links, contacts,
// walls, neighbour state) and "lab_test" (phase and servo state).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "engine/simulation.hpp"
#include "io/checkpoint.hpp"
#include "loading/lab_test.hpp"
#include "run/run_state.hpp"
#include "scenario/scenario.hpp"

namespace satdem {

/// The scenario as given: its text, where it came from, the overrides.
struct ScenarioSource {
  std::string text, origin, dir, file;
  std::vector<std::string> overrides;
};
/// The scenario's source as a checkpoint stores it.
ScenarioSource source_of(const Scenario& s);

/// A checkpoint written by slices (docs/CHECKPOINTS.md, "On several ranks"): its manifest's list
/// of the slice files, each named relative to the manifest's folder, with its size in bytes, its
/// payload's FNV-1a 64 (the slice's header holds it too) and its sphere count.
struct SliceEntry {
  std::string file;
  std::uint64_t bytes = 0, checksum = 0, spheres = 0;
};
struct SliceList {
  std::uint64_t spheres = 0;  ///< of the whole run: the sum of the slices'
  std::vector<SliceEntry> slices;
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
  /// The file is the manifest of a checkpoint written by slices: `sim` has no spheres (as
  /// encode_globals()'s), the slices hold them (state_slices.hpp reads them).
  std::optional<SliceList> slices;
  /// A state read by slices over the ranks (read_state_over_ranks): the global index of each of
  /// sim's spheres and whether this rank owns it (the others are partners of its interactions,
  /// held for their position only). Empty when sim is the whole state (or none of it).
  std::vector<std::size_t> held_global;
  std::vector<std::uint8_t> held_owned;
};

/// The same bytes from the parts of a decoded state; with `slices`, a manifest (sim without
/// spheres, and the list of the slice files).
std::string encode_state(const ScenarioSource& source, const Simulation& sim,
                         const LabTest::State& test, const RunState& st, std::string buffer = {},
                         const SliceList* slices = nullptr);

/// The columns of the particles (but their initial links) and of interactions (but their pairs),
/// as the "simulation" section and the slices write them; the readers check each row's values
/// (radius, mass, inertia positive; an interaction's state flags, reference distance and area).
/// With `rows`, only those rows, in that order (a slice's, without copying them out).
void put_particle_columns(io::ByteWriter& w, const Particles& P,
                          const std::vector<std::size_t>* rows = nullptr);
void get_particle_columns(io::ByteReader& r, Particles& P,
                          std::size_t expected = io::ByteReader::kAnyCount);
void put_interaction_columns(io::ByteWriter& w, const Interactions& I,
                             const std::vector<std::size_t>* rows = nullptr);
void get_interaction_columns(io::ByteReader& r, Interactions& I, std::size_t rows,
                             const std::string& which);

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
