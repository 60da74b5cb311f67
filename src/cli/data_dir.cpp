#include "cli/data_dir.hpp"

#include <cstdlib>
#include <system_error>

namespace satdem::cli {

namespace fs = std::filesystem;

const fs::path& data_dir() {
  static const fs::path dir = [] {
    if (const char* env = std::getenv("SATDEM_DATA_DIR"); env && *env) return fs::path(env);
    std::error_code ec;
    const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    if (!ec) {
      const fs::path share = (exe.parent_path() / ".." / "share" / "satdem").lexically_normal();
      if (fs::exists(share / "validation" / "targets.toml", ec)) return share;
    }
    return fs::path(SATDEM_SOURCE_DIR);
  }();
  return dir;
}

std::string python_interpreter() {
  const char* env = std::getenv("SATDEM_PYTHON");
  return env && *env ? std::string(env) : std::string("/usr/bin/python3");
}

std::string default_targets_path() { return (data_dir() / "validation" / "targets.toml").string(); }

}  // namespace satdem::cli
