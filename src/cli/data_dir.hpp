// Where the command finds its data (parameter files, validation targets, shipped scenarios, plot
// scripts), resolved once: $SATDEM_DATA_DIR if set; else <dir of the executable>/../share/satdem
// when it holds the data (an installed satdem, `cmake --install`); else the source tree the binary
// was built from (a build-tree binary). Only the CLI knows it: the library is given paths.
#pragma once

#include <filesystem>
#include <string>

namespace satdem::cli {

const std::filesystem::path& data_dir();

/// The Python interpreter for the plot scripts: $SATDEM_PYTHON if set, else /usr/bin/python3
/// (Debian's, which has python3-matplotlib).
std::string python_interpreter();

/// data_dir()/validation/targets.toml
std::string default_targets_path();

}  // namespace satdem::cli
