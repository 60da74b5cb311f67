// libFuzzer target: the checkpoint reader (container and every section) on arbitrary bytes.
// Each input is tried as it is, then with its header's payload size and checksum made right,
// so that mutations reach the section readers behind the checksum. A step count or an
// InputError; anything else is a bug.
#include <cstddef>
#include <cstdint>
#include <string>

#include "container_fix.hpp"
#include "core/error.hpp"
#include "io/checkpoint.hpp"
#include "run/run_scenario.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  satdem::fuzz::try_as_is_and_mended(
      std::string(reinterpret_cast<const char*>(data), size),
      [](const std::string& b) { (void)satdem::validate_checkpoint(b, "fuzz.satdem-ckpt"); });
  return 0;
}
