// Every output file goes through here: written to a temporary file beside the target, flushed
// to disk (fsync), then renamed over the target, and the directory flushed too, so a reader never
// sees a half-written file and a crash after the call cannot lose the rename. And the one checked
// reader of whole input files (samples, checkpoints).
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace satdem::io {

/// A file written piece by piece and published atomically: the pieces go to a temporary file
/// beside `path`, commit() flushes it, renames it over `path` and flushes the directory; a writer
/// destroyed before commit() removes its temporary file and leaves `path` as it was. For outputs
/// too large to be formed in memory at once (a sample streamed from the ranks that hold it).
/// Each call throws std::runtime_error naming the path on failure.
class AtomicFileWriter {
 public:
  explicit AtomicFileWriter(std::filesystem::path path);
  ~AtomicFileWriter();
  AtomicFileWriter(const AtomicFileWriter&) = delete;
  AtomicFileWriter& operator=(const AtomicFileWriter&) = delete;
  void append(std::string_view bytes);
  void commit();

 private:
  [[noreturn]] void fail(const char* what);
  std::filesystem::path path_, tmp_;
  int fd_ = -1;
  bool committed_ = false;
};

/// Writes `content` to `path` atomically. Throws std::runtime_error naming the path on failure.
void write_file_atomic(const std::filesystem::path& path, std::string_view content);

/// Reads a whole regular file. Throws InputError "<path>: is a directory, not a <what>",
/// "... is not a regular file, not a <what>" (a device or a pipe would never end),
/// "... cannot open the <what>" (also when it does not exist) or "... cannot read the <what>".
std::string read_regular_file(const std::filesystem::path& path, std::string_view what);

}  // namespace satdem::io
