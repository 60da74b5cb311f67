// libFuzzer target: the checkpoint reader (container and every section) on arbitrary bytes.
// Each input is tried as it is, then with its header's payload size and checksum made right,
// so that mutations reach the section readers behind the checksum. A step count or an
// InputError; anything else is a bug.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

#include "core/error.hpp"
#include "io/checkpoint.hpp"
#include "run/run_scenario.hpp"

namespace {
void try_read(const std::string& bytes) {
  try {
    (void)satdem::validate_checkpoint(bytes, "fuzz.satdem-ckpt");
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
