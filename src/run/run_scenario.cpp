#include "run/run_scenario.hpp"

#include <fmt/format.h>

#include <cmath>
#include <cstdlib>

#include "core/error.hpp"

namespace satdem {

namespace fs = std::filesystem;

CheckpointEvery parse_checkpoint_every(const std::string& text) {
  CheckpointEvery every;
  auto bad = [&]() -> CheckpointEvery {
    throw InputError(
        fmt::format("--checkpoint-every '{}': expected a number of steps (e.g. 10000), a number of "
                    "wall-clock seconds (e.g. 300s), or 0 for none",
                    text));
  };
  if (text.empty()) return bad();
  const bool seconds = text.back() == 's';
  const std::string number = seconds ? text.substr(0, text.size() - 1) : text;
  if (number.empty() || number.find_first_not_of("0123456789.") != std::string::npos) return bad();
  if (seconds) {
    char* end = nullptr;
    const double v = std::strtod(number.c_str(), &end);
    if (end != number.c_str() + number.size() || !std::isfinite(v) || v <= 0) return bad();
    every.seconds = v;
  } else {
    if (number.find('.') != std::string::npos || number.size() > 18) return bad();
    every.steps = std::stoll(number);
  }
  return every;
}

nlohmann::json run_scenario(const Scenario& s, const RunOptions& opt) {
  return Run(s, opt).run_to_end();
}

nlohmann::json resume_run(const fs::path& dir, const RunOptions& opt,
                          const std::vector<std::string>& changes) {
  RunOptions o = opt;
  o.out_dir = dir;
  o.write_files = true;
  return Run::resume(dir / std::string(kCheckpointFileName), o, changes).run_to_end();
}

}  // namespace satdem
