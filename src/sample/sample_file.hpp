// The sample file: a versioned text file with a checksum (docs/SAMPLE_FORMAT.md).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

#include "sample/sample.hpp"

namespace satdem::sample {

constexpr int kSampleFormatVersion = 1;

/// FNV-1a, 64 bits, of `bytes` (the checksum of the sample file).
std::uint64_t fnv1a64(std::string_view bytes);

/// The file's content for `s` (what save_sample writes).
std::string format_sample(const Sample& s);

/// Parses the content of a sample file; `name` is used in messages. Throws InputError
/// "<name>: <what is wrong>" (with a line number where there is one) on any defect: wrong magic,
/// unsupported version, missing or wrong checksum, malformed or missing header keys, sphere count
/// not matching the lines, non-finite numbers, radius <= 0, sphere outside the box, I_r < 1.
Sample parse_sample(std::string_view content, std::string_view name);

/// Writes `s` through write_file_atomic. Throws InputError naming the path if it cannot be
/// written, and std::invalid_argument if `s` would not load back (it is checked first).
void save_sample(const Sample& s, const std::filesystem::path& path);

/// Reads and validates a sample file; every failure is an InputError naming the file.
Sample load_sample(const std::filesystem::path& path);

}  // namespace satdem::sample
