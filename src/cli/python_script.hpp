// Runs one of the project's plot scripts (data_dir()/scripts/NAME) with python_interpreter():
// Debian's python3 (which has matplotlib), or $SATDEM_PYTHON. Returns the script's exit status, -1
// if it could not start.
#pragma once

#include <string>
#include <vector>

namespace satdem::cli {

int run_python_script(const std::string& name, const std::vector<std::string>& args);

}  // namespace satdem::cli
