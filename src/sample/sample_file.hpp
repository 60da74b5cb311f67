// The sample file: a versioned text file with a checksum (docs/SAMPLE_FORMAT.md).
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>

#include "sample/sample.hpp"

namespace satdem::sample {

constexpr int kSampleFormatVersion = 1;

/// FNV-1a, 64 bits, of `bytes` (the checksum of the sample file).
std::uint64_t fnv1a64(std::string_view bytes);

/// The file's content for `s` (what save_sample writes).
std::string format_sample(const Sample& s);

/// The pieces of format_sample(), for a sample written a slice at a time
/// (save_sample_over_ranks): the header, the lines of some spheres, and the checksum line of the
/// FNV-1a hash of every byte before it.
std::string format_sample_header(const Vec3& box_lo, const Vec3& box_hi, std::size_t spheres,
                                 std::uint64_t seed, double interaction_radius);
std::string format_sphere_lines(std::span<const Vec3> centers, std::span<const double> radii);
std::string format_sample_checksum(std::uint64_t hash);
/// save_sample()'s check of some of a sample's spheres (numbered from `first` in the messages)
/// and of its box and I_r: std::invalid_argument when they would not load back.
void check_slice(const Vec3& box_lo, const Vec3& box_hi, double interaction_radius,
                 std::span<const Vec3> centers, std::span<const double> radii, std::size_t first);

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
