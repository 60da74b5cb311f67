#include "engine/law_table.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <stdexcept>

#include "engine/force_loop.hpp"
#include "engine/laws/elastic.hpp"
#include "engine/laws/saturated.hpp"

namespace satdem {

std::span<const LawEntry> law_table() {
  // key, description, breaks, the force loop instantiated for the law
  static const LawEntry table[] = {
      {"saturated", "the saturated concrete law (docs/MODEL.md)", true,
       &force_stage<laws::SaturatedLaw>},
      {"elastic", "plain elasticity (links never break)", false, &force_stage<laws::ElasticLaw>},
  };
  return table;
}

const LawEntry* find_law(std::string_view key) {
  for (const LawEntry& e : law_table())
    if (e.key == key) return &e;
  return nullptr;
}

const LawEntry& law_entry(std::string_view key) {
  if (const LawEntry* e = find_law(key)) return *e;
  throw std::invalid_argument(
      fmt::format("unknown interaction law '{}' (one of: {})", key, fmt::join(law_keys(), ", ")));
}

std::vector<std::string> law_keys() {
  std::vector<std::string> keys;
  for (const LawEntry& e : law_table()) keys.emplace_back(e.key);
  return keys;
}

}  // namespace satdem
