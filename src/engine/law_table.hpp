// The interaction laws by key: the key a scenario's material.law gives, a checkpoint stores and
// the CLI prints ("elastic", "saturated").
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "engine/simulation.hpp"

namespace satdem {

struct LawEntry {
  std::string_view key;
  LawKind kind;
  std::string_view description;
};

/// Every law, one row each.
inline constexpr LawEntry kLawTable[] = {
    {"saturated", LawKind::Saturated, "the saturated concrete law (docs/MODEL.md)"},
    {"elastic", LawKind::Elastic, "plain elasticity (links never break)"},
};

inline std::string_view law_key(LawKind kind) {
  for (const LawEntry& e : kLawTable)
    if (e.kind == kind) return e.key;
  return "unknown";
}

inline std::optional<LawKind> law_from_key(std::string_view key) {
  for (const LawEntry& e : kLawTable)
    if (e.key == key) return e.kind;
  return std::nullopt;
}

/// The keys, in the table's order (the choices of material.law).
inline std::vector<std::string> law_keys() {
  std::vector<std::string> keys;
  for (const LawEntry& e : kLawTable) keys.emplace_back(e.key);
  return keys;
}

}  // namespace satdem
