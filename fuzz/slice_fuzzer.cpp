// libFuzzer target: the reader of a checkpoint's slice file (the container and its "slice"
// section: the spheres, interactions, pore pairs and partners of one rank) on arbitrary bytes,
// with the run's sphere count taken from the slice. Each input is tried as it is, then with its
// header's payload size and checksum made right, so that mutations reach the section reader. A
// slice or an InputError; anything else is a bug.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

#include "core/error.hpp"
#include "io/checkpoint.hpp"
#include "run/state_slices.hpp"

namespace {
void try_read(const std::string& bytes) {
  try {
    (void)satdem::decode_slice(bytes, "fuzz.satdem-slice", 0);
  } catch (const satdem::InputError&) {
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string bytes(reinterpret_cast<const char*>(data), size);
  try_read(bytes);
  if (bytes.size() >= satdem::io::kCheckpointHeaderSize) {
    const std::uint64_t payload = bytes.size() - satdem::io::kCheckpointHeaderSize;
    const std::uint64_t sum =
        satdem::io::fnv1a64(std::string_view(bytes).substr(satdem::io::kCheckpointHeaderSize));
    std::memcpy(bytes.data(), satdem::io::kCheckpointMagic.data(), 8);
    std::memcpy(bytes.data() + 16, &payload, 8);
    std::memcpy(bytes.data() + 24, &sum, 8);
    try_read(bytes);
  }
  return 0;
}
