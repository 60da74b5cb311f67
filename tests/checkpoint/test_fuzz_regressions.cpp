// Replays the fuzzers' seed corpora and every input that once crashed them (fuzz/regressions/)
// through the same readers, in every build (Release and ASan/UBSan): each must give a result
// or an InputError, nothing else.
#include <fstream>
#include <sstream>

#include "checkpoint_helpers.hpp"
#include "core/error.hpp"
#include "run/state_slices.hpp"
#include "sample/sample_file.hpp"

namespace fs = std::filesystem;
using namespace satdem;

namespace {

std::vector<fs::path> inputs(const std::string& target) {
  std::vector<fs::path> files;
  for (const char* kind : {"corpus", "regressions"}) {
    const fs::path dir = fs::path(SATDEM_SOURCE_DIR) / "fuzz" / kind / target;
    if (!fs::exists(dir)) continue;
    for (const auto& e : fs::directory_iterator(dir))
      if (e.is_regular_file()) files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

template <class F>
void replay(const std::string& target, F read) {
  const auto files = inputs(target);
  EXPECT_FALSE(files.empty()) << target;
  for (const auto& f : files) {
    const std::string bytes = satdem::testing::read_file(f);
    try {
      read(bytes);
    } catch (const InputError&) {
    } catch (const std::exception& e) {
      ADD_FAILURE() << f << ": not an InputError: " << e.what();
    }
  }
}

}  // namespace

TEST(FuzzRegressions, EachInputIsHandled) {
  replay("scenario", [](const std::string& b) {
    parse_scenario(b, "fuzz.toml", {}, "/nonexistent-satdem-fuzz");
  });
  replay("sample", [](const std::string& b) { sample::parse_sample(b, "fuzz.satdem"); });
  replay("checkpoint", [](const std::string& b) { validate_checkpoint(b, "fuzz.satdem-ckpt"); });
  replay("slice", [](const std::string& b) { decode_slice(b, "fuzz.satdem-slice", 0); });
}

TEST(FuzzRegressions, TableHeaderWithoutAKey) {
  // found by the scenario fuzzer: toml++ 3.3's headers assert on it in debug mode; the compiled
  // library the project links refuses it as invalid TOML
  try {
    parse_scenario("[\n", "fuzz.toml", {});
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not valid TOML"), std::string::npos) << e.what();
  }
}
