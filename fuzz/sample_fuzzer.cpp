// libFuzzer target: satdem::sample::parse_sample on arbitrary bytes. A sample or an InputError;
// anything else is a bug.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/error.hpp"
#include "sample/sample_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  try {
    (void)satdem::sample::parse_sample(bytes, "fuzz.satdem");
  } catch (const satdem::InputError&) {
  }
  return 0;
}
