// The interaction laws by key: the key a scenario's material.law gives, a checkpoint stores and
// the CLI prints ("elastic", "saturated"). Each row also holds the law's force stage, the force
// loop instantiated for it (engine/law_table.cpp), so the engine calls a law through its row.
// A new law is its adapter file under src/engine/laws/ (the model's functions for a link and a
// contact) and one row in law_table.cpp.
#pragma once

#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace satdem {

class Simulation;

struct LawEntry {
  std::string_view key;
  std::string_view description;
  /// Links can break, so a loading has a peak (the elastic law's has none: the report fits its
  /// elastic constants over another window, run/summary.cpp).
  bool breaks;
  /// The force stage of this law (engine/force_loop.hpp): returns whether a sphere moved more
  /// than half the skin, in which case nothing was computed.
  bool (*force_stage)(Simulation& sim, bool check_neighbors, bool& links_broken);
};

/// Every law, one row each, in the order `satdem keys` lists them.
std::span<const LawEntry> law_table();

/// The row of a key; nullptr if none.
const LawEntry* find_law(std::string_view key);

/// The row of a key; throws std::invalid_argument naming the keys if none.
const LawEntry& law_entry(std::string_view key);

/// The keys, in the table's order (the choices of material.law).
std::vector<std::string> law_keys();

}  // namespace satdem
