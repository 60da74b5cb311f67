// libFuzzer target: satdem::parse_scenario on arbitrary text. Any outcome but a Scenario or an
// InputError (a crash, a sanitizer report, another exception, a hang) is a bug.
#include <cstddef>
#include <cstdint>
#include <string>

#include "core/error.hpp"
#include "scenario/scenario.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    // relative file names (sample.file, material.params_file) resolve under a folder that does not
    // exist
    (void)satdem::parse_scenario(text, "fuzz.toml", {}, "/nonexistent-satdem-fuzz");
  } catch (const satdem::InputError&) {
  }
  return 0;
}
