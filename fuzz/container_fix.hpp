// The fuzz targets of the checkpoint container's readers (checkpoint_fuzzer.cpp,
// slice_fuzzer.cpp): each input is tried as it is, then with its header's magic, payload size
// and checksum made right, so that mutations reach the section readers behind the checksum.
#pragma once

#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>

#include "core/error.hpp"
#include "io/checkpoint.hpp"

namespace satdem::fuzz {

/// Calls read(bytes), then read() of the bytes with their header made right (when they hold one);
/// an InputError is an answer, anything else escapes (a bug).
template <class Read>
void try_as_is_and_mended(std::string bytes, Read read_it) {
  const auto read = [&](const std::string& b) {
    try {
      read_it(b);
    } catch (const InputError&) {
    }
  };
  read(bytes);
  if (bytes.size() < io::kCheckpointHeaderSize) return;
  const std::uint64_t payload = bytes.size() - io::kCheckpointHeaderSize;
  const std::uint64_t sum = io::fnv1a64(std::string_view(bytes).substr(io::kCheckpointHeaderSize));
  std::memcpy(bytes.data(), io::kCheckpointMagic.data(), 8);
  std::memcpy(bytes.data() + 16, &payload, 8);
  std::memcpy(bytes.data() + 24, &sum, 8);
  read(bytes);
}

}  // namespace satdem::fuzz
