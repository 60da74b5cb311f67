#include "io/checkpoint.hpp"

#include "io/atomic_file.hpp"

#include <fmt/format.h>

#include <fstream>
#include <sstream>
#include <stdexcept>

#include "core/error.hpp"

namespace satdem::io {

std::uint64_t fnv1a64(std::string_view bytes) {
  return fnv1a64_continue(14695981039346656037ULL, bytes);
}

std::uint64_t fnv1a64_continue(std::uint64_t h, std::string_view bytes) {
  for (const char c : bytes) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ULL;
  }
  return h;
}

void ByteReader::fail(const std::string& what) const {
  throw InputError(fmt::format("{}: {}", context_, what));
}

void ByteReader::need(std::size_t bytes, std::string_view what) const {
  if (bytes > data_.size() - pos_)
    fail(fmt::format("truncated: '{}' needs {} bytes at offset {}, only {} left", what, bytes, pos_,
                     data_.size() - pos_));
}

void ByteReader::need_elements(std::uint64_t count, std::size_t size, std::string_view what) const {
  fail(
      fmt::format("truncated or damaged: '{}' declares {} elements of {} bytes, only {} bytes left",
                  what, count, size, data_.size() - pos_));
}

void ByteReader::count_mismatch(std::string_view what, std::uint64_t count,
                                std::size_t expected) const {
  fail(fmt::format("inconsistent sizes: '{}' has {} elements, expected {}", what, count, expected));
}

std::string ByteReader::get_string(std::string_view what) {
  const auto count = get<std::uint64_t>(what);
  if (count > data_.size() - pos_) need_elements(count, 1, what);
  std::string s(data_.substr(pos_, static_cast<std::size_t>(count)));
  pos_ += s.size();
  return s;
}

bool ByteReader::get_flag(std::string_view what) {
  const auto v = get<std::uint8_t>(what);
  if (v > 1) fail(fmt::format("damaged: flag '{}' = {} (must be 0 or 1)", what, v));
  return v == 1;
}

void ByteReader::expect_end() const {
  if (pos_ != data_.size())
    fail(fmt::format("damaged: {} unexpected bytes after the last field", data_.size() - pos_));
}

CheckpointWriter::CheckpointWriter(std::string buffer) : out_(std::move(buffer)) {
  out_.put_raw(std::string_view("\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0",
                                kCheckpointHeaderSize));
}

void CheckpointWriter::begin_section(std::string_view name) {
  if (open_) throw std::logic_error("CheckpointWriter: a section is already open");
  out_.put<std::uint32_t>(static_cast<std::uint32_t>(name.size()));
  out_.put_raw(name);
  section_start_ = out_.size();
  out_.put<std::uint64_t>(0);  // the size, patched by end_section
  open_ = true;
}

void CheckpointWriter::end_section() {
  if (!open_) throw std::logic_error("CheckpointWriter: no section is open");
  out_.patch<std::uint64_t>(section_start_, out_.size() - section_start_ - 8);
  ++sections_;
  open_ = false;
}

std::string CheckpointWriter::finish() {
  if (open_) throw std::logic_error("CheckpointWriter: a section is still open");
  const std::uint64_t payload = out_.size() - kCheckpointHeaderSize;
  const std::uint64_t sum = fnv1a64(std::string_view(out_.bytes()).substr(kCheckpointHeaderSize));
  std::string file = out_.take();
  std::memcpy(file.data(), kCheckpointMagic.data(), kCheckpointMagic.size());
  std::memcpy(file.data() + 8, &kCheckpointVersion, 4);
  std::memcpy(file.data() + 12, &sections_, 4);
  std::memcpy(file.data() + 16, &payload, 8);
  std::memcpy(file.data() + 24, &sum, 8);
  return file;
}

std::string encode_checkpoint(const std::vector<CheckpointSection>& sections) {
  CheckpointWriter w;
  for (const auto& s : sections) {
    w.begin_section(s.name);
    w.data().put_raw(s.bytes);
    w.end_section();
  }
  return w.finish();
}

std::vector<std::pair<std::string, std::string_view>> decode_checkpoint(std::string_view file,
                                                                        std::string_view name) {
  auto fail = [&](const std::string& what) -> void {
    throw InputError(fmt::format(
        "{}: {}; the checkpoint cannot be used (resume from another one or rerun)", name, what));
  };
  if (file.size() < kCheckpointMagic.size() ||
      file.substr(0, kCheckpointMagic.size()) != kCheckpointMagic)
    fail(fmt::format("not a satdem checkpoint (wrong magic: the file must start with '{}')",
                     kCheckpointMagic));
  if (file.size() < kCheckpointHeaderSize)
    fail(fmt::format("truncated: {} bytes, shorter than the {}-byte header", file.size(),
                     kCheckpointHeaderSize));
  ByteReader h(
      file.substr(kCheckpointMagic.size(), kCheckpointHeaderSize - kCheckpointMagic.size()),
      std::string(name) + ": header");
  const auto version = h.get<std::uint32_t>("version");
  const auto count = h.get<std::uint32_t>("section count");
  const auto size = h.get<std::uint64_t>("payload size");
  const auto stored = h.get<std::uint64_t>("checksum");
  if (version != kCheckpointVersion)
    fail(fmt::format("unsupported checkpoint format version {} (this satdem {} reads version {})",
                     version, SATDEM_VERSION, kCheckpointVersion));
  const std::uint64_t present = file.size() - kCheckpointHeaderSize;
  if (size > present)
    fail(fmt::format("truncated: the header declares a payload of {} bytes, the file holds {}",
                     size, present));
  if (size < present)
    fail(fmt::format("damaged: {} bytes after the declared payload of {} bytes", present - size,
                     size));
  const std::string_view payload = file.substr(kCheckpointHeaderSize);
  const std::uint64_t actual = fnv1a64(payload);
  if (actual != stored)
    fail(fmt::format(
        "checksum mismatch (stored {:016x}, payload gives {:016x}): the file is corrupted", stored,
        actual));
  std::vector<std::pair<std::string, std::string_view>> sections;
  std::size_t offset = 0;
  for (std::uint32_t i = 0; i < count; ++i) {
    // a section is read through a sub-reader so that its bytes can be handed out as a view
    ByteReader head(payload.substr(offset), std::string(name) + ": section table");
    const auto name_size = head.get<std::uint32_t>("section name length");
    if (name_size > 64) head.fail(fmt::format("damaged: section name of {} bytes", name_size));
    offset += 4;
    if (name_size > payload.size() - offset) head.fail("truncated: section name");
    std::string section_name(payload.substr(offset, name_size));
    offset += name_size;
    ByteReader sz(payload.substr(offset), std::string(name) + ": section '" + section_name + "'");
    const auto bytes = sz.get<std::uint64_t>("section size");
    offset += 8;
    if (bytes > payload.size() - offset)
      sz.fail(fmt::format("truncated: declares {} bytes, {} left", bytes, payload.size() - offset));
    for (const auto& s : sections)
      if (s.first == section_name) sz.fail("damaged: the section appears twice");
    sections.emplace_back(std::move(section_name),
                          payload.substr(offset, static_cast<std::size_t>(bytes)));
    offset += static_cast<std::size_t>(bytes);
  }
  if (offset != payload.size())
    fail(fmt::format("damaged: {} bytes after the last of {} sections", payload.size() - offset,
                     count));
  return sections;
}

ByteReader section_reader(const std::vector<std::pair<std::string, std::string_view>>& sections,
                          std::string_view section, std::string_view name) {
  for (const auto& [n, bytes] : sections)
    if (n == section) return ByteReader(bytes, fmt::format("{}: section '{}'", name, section));
  throw InputError(fmt::format("{}: damaged: the checkpoint has no section '{}'", name, section));
}

std::string read_checkpoint_file(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec))
    throw InputError(
        fmt::format("{}: no checkpoint there (run with --checkpoint-every, or was the run "
                    "interrupted before its first checkpoint?)",
                    path.string()));
  return read_regular_file(path, "checkpoint");
}

}  // namespace satdem::io
