// Every output file goes through here: written to a temporary file beside the target, flushed
// to disk (fsync), then renamed over the target, so a reader never sees a half-written file.
#pragma once

#include <filesystem>
#include <string_view>

namespace satdem::io {

/// Writes `content` to `path` atomically. Throws std::runtime_error naming the path on failure.
void write_file_atomic(const std::filesystem::path& path, std::string_view content);

}  // namespace satdem::io
