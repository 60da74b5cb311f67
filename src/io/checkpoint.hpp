// The checkpoint container (docs/CHECKPOINTS.md): a binary file of named sections behind a
// header with a magic, a format version, the sizes and an FNV-1a 64 checksum of the payload.
// This layer knows bytes only; what goes into the sections is the run loop's business
// (run/state_codec.cpp), so the format can be read, checked and fuzzed without an engine.
//
//   offset  size  field
//   0       8     magic "SATDEMCK"
//   8       4     format version (u32)
//   12      4     number of sections (u32)
//   16      8     payload size in bytes (u64)
//   24      8     FNV-1a 64 of the payload (u64)
//   32      ...   payload: per section, u32 name length, the name, u64 size, the bytes
//
// Integers and floating-point numbers are stored little-endian, as in memory on x86-64 and
// aarch64 (the only byte order satdem builds for; a static_assert checks it).
#pragma once

#include <bit>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "core/types.hpp"

namespace satdem::io {

static_assert(std::endian::native == std::endian::little, "checkpoints are little-endian");

constexpr std::string_view kCheckpointMagic = "SATDEMCK";
constexpr std::uint32_t kCheckpointVersion =
    8;  // 2: LinkParams gained lambda_gate; 3: LinkHistory lost two unused fields (40 -> 24 bytes);
        // 4: the run section keeps the unbalanced-force ratio of each history row; 5: the law by
        // its key (a string), the history as columns (names and values) instead of CSV text;
        // 6: the impact section holds each sphere's half-skin (EngineSettings::adaptive_skin), and
        // a link's state may carry kRetired; 7: LinkParams gained shear_compaction and
        // shear_compaction_max, LinkHistory the shear-enhanced compaction and its drive's largest
        // distortion (24 -> 40 bytes); 8: a run on several ranks writes a manifest (a "slices"
        // section, no spheres) and one slice file per rank (a "slice" section;
        // run/state_slices.hpp)
constexpr std::size_t kCheckpointHeaderSize = 32;

/// FNV-1a, 64 bits (the same hash as the sample file's checksum, sample::fnv1a64).
std::uint64_t fnv1a64(std::string_view bytes);
/// The FNV-1a state `h` (14695981039346656037 to start) carried over `bytes`: the hash of a text
/// met piece by piece, fnv1a64(a + b) == fnv1a64_continue(fnv1a64(a), b).
std::uint64_t fnv1a64_continue(std::uint64_t h, std::string_view bytes);

/// Types stored as their bytes: trivially copyable ones whose every bit pattern is a valid
/// value (no bool, no enum: those are written as u8 and checked), and Vec3 (three doubles).
template <class T>
inline constexpr bool kStoredAsBytes =
    std::is_trivially_copyable_v<T> && !std::is_same_v<T, bool> && !std::is_enum_v<T>;
template <>
inline constexpr bool kStoredAsBytes<Vec3> = true;
static_assert(sizeof(Vec3) == 3 * sizeof(double));

/// Appends plain values to a byte string.
class ByteWriter {
 public:
  ByteWriter() = default;
  /// Writes into `buffer`, emptied first: its capacity is kept, so a writer filled again and
  /// again with a state of the same size does not allocate.
  explicit ByteWriter(std::string buffer) : bytes_(std::move(buffer)) { bytes_.clear(); }
  template <class T>
  void put(const T& v) {
    static_assert(kStoredAsBytes<T>);
    bytes_.append(reinterpret_cast<const char*>(&v), sizeof(T));
  }
  /// A count (u64) then the elements' bytes.
  template <class T>
  void put_vector(const std::vector<T>& v) {
    static_assert(kStoredAsBytes<T>);
    put<std::uint64_t>(v.size());
    if (!v.empty()) bytes_.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
  }
  /// As put_vector() of the elements v[rows[0]], v[rows[1]], ... (without copying them out).
  template <class T>
  void put_rows(const std::vector<T>& v, const std::vector<std::size_t>& rows) {
    static_assert(kStoredAsBytes<T>);
    put<std::uint64_t>(rows.size());
    for (const std::size_t r : rows) bytes_.append(reinterpret_cast<const char*>(&v[r]), sizeof(T));
  }
  void put_string(std::string_view s) {
    put<std::uint64_t>(s.size());
    bytes_.append(s);
  }
  void put_flag(bool b) { put<std::uint8_t>(b ? 1 : 0); }
  /// Bytes as they are, without a count.
  void put_raw(std::string_view s) { bytes_.append(s); }
  /// Overwrites bytes already written at `offset` (sizes known only later).
  template <class T>
  void patch(std::size_t offset, const T& v) {
    static_assert(kStoredAsBytes<T>);
    std::memcpy(bytes_.data() + offset, &v, sizeof(T));
  }
  std::size_t size() const { return bytes_.size(); }
  const std::string& bytes() const { return bytes_; }
  std::string take() { return std::move(bytes_); }

 private:
  std::string bytes_;
};

/// Reads what a ByteWriter wrote, checking every size against what is left. Every failure is
/// an InputError "<context>: <what> ...", context naming the file and the section.
class ByteReader {
 public:
  ByteReader(std::string_view data, std::string context)
      : data_(data), context_(std::move(context)) {}

  template <class T>
  T get(std::string_view what) {
    static_assert(kStoredAsBytes<T>);
    need(sizeof(T), what);
    T v;
    std::memcpy(static_cast<void*>(&v), data_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  /// A vector written by put_vector; `expected` (if not npos) is the count it must have.
  template <class T>
  std::vector<T> get_vector(std::string_view what, std::size_t expected = kAnyCount) {
    static_assert(kStoredAsBytes<T>);
    const std::uint64_t count = get<std::uint64_t>(what);
    if (expected != kAnyCount && count != expected) count_mismatch(what, count, expected);
    if (count > (data_.size() - pos_) / sizeof(T)) need_elements(count, sizeof(T), what);
    std::vector<T> v(static_cast<std::size_t>(count));
    if (count > 0)
      std::memcpy(static_cast<void*>(v.data()), data_.data() + pos_, v.size() * sizeof(T));
    pos_ += v.size() * sizeof(T);
    return v;
  }
  std::string get_string(std::string_view what);
  bool get_flag(std::string_view what);  ///< a u8 that must be 0 or 1
  /// Throws unless every byte was read.
  void expect_end() const;
  [[noreturn]] void fail(const std::string& what) const;
  const std::string& context() const { return context_; }

  static constexpr std::size_t kAnyCount = std::numeric_limits<std::size_t>::max();

 private:
  void need(std::size_t bytes, std::string_view what) const;
  [[noreturn]] void need_elements(std::uint64_t count, std::size_t size,
                                  std::string_view what) const;
  [[noreturn]] void count_mismatch(std::string_view what, std::uint64_t count,
                                   std::size_t expected) const;

  std::string_view data_;
  std::size_t pos_ = 0;
  std::string context_;
};

struct CheckpointSection {
  std::string name;
  std::string bytes;
};

/// Builds a checkpoint file in one buffer: the header is patched in at the end, each section's
/// size when the section ends, so the state is serialised once, without copies.
class CheckpointWriter {
 public:
  explicit CheckpointWriter(std::string buffer = {});
  /// Starts a section; write its fields through data(), then call end_section().
  void begin_section(std::string_view name);
  void end_section();
  ByteWriter& data() { return out_; }
  /// The whole file: header (magic, version, count, payload size, checksum) and payload.
  std::string finish();

 private:
  ByteWriter out_;
  std::size_t section_start_ = 0;
  std::uint32_t sections_ = 0;
  bool open_ = false;
};

/// The whole file for these sections: header, payload, checksum.
std::string encode_checkpoint(const std::vector<CheckpointSection>& sections);

/// Checks the header (magic, version, sizes, checksum) and splits the payload into its
/// sections (views into `file`). `name` (the file's path) starts every message. Throws
/// InputError on any defect; nothing of a damaged file is returned.
std::vector<std::pair<std::string, std::string_view>> decode_checkpoint(std::string_view file,
                                                                        std::string_view name);

/// The section named `section` as a reader; InputError naming the file if it is missing.
ByteReader section_reader(const std::vector<std::pair<std::string, std::string_view>>& sections,
                          std::string_view section, std::string_view name);

/// Reads a checkpoint file's bytes (a regular file; InputError naming it otherwise).
std::string read_checkpoint_file(const std::filesystem::path& path);

}  // namespace satdem::io
