// libFuzzer target: the reader of a checkpoint's slice file (the container and its "slice"
// section: the spheres, interactions, pore pairs and partners of one rank) on arbitrary bytes,
// with the run's sphere count taken from the slice. Each input is tried as it is, then with its
// header's payload size and checksum made right, so that mutations reach the section reader. A
// slice or an InputError; anything else is a bug.
#include <cstddef>
#include <cstdint>
#include <string>

#include "container_fix.hpp"
#include "core/error.hpp"
#include "io/checkpoint.hpp"
#include "run/state_slices.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  satdem::fuzz::try_as_is_and_mended(
      std::string(reinterpret_cast<const char*>(data), size),
      [](const std::string& b) { (void)satdem::decode_slice(b, "fuzz.satdem-slice", 0); });
  return 0;
}
