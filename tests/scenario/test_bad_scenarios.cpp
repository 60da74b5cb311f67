// Every file in tests/scenario/bad/ is a malformed scenario whose first line says the message
// expected: `satdem check` must refuse it with exit status 2, naming the file and the key.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "cli_helpers.hpp"

namespace fs = std::filesystem;
using satdem::testing::run_satdem;

TEST(BadScenarios, EachIsRefusedWithItsMessage) {
  const fs::path dir = fs::path(SATDEM_TEST_DATA) / "scenario" / "bad";
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".toml") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  ASSERT_GE(files.size(), 30u);
  for (const auto& f : files) {
    std::ifstream in(f);
    std::string first;
    std::getline(in, first);
    const std::string tag = "# expect: ";
    ASSERT_EQ(first.rfind(tag, 0), 0u) << f << " has no '# expect:' line";
    std::string expected = first.substr(tag.size());
    while (!expected.empty() && expected.back() == ' ') expected.pop_back();
    const auto r = run_satdem("check " + f.string());
    EXPECT_EQ(r.status, 2) << f.filename() << ": " << r.output;
    EXPECT_NE(r.output.find(expected), std::string::npos)
        << f.filename() << ": expected '" << expected << "' in:\n"
        << r.output;
    EXPECT_NE(r.output.find(f.filename().string()), std::string::npos)
        << f.filename() << ": the message does not name the file:\n"
        << r.output;
  }
}

TEST(BadScenarios, MissingScenarioFile) {
  const auto r = run_satdem("check /nonexistent/scenario.toml");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("/nonexistent/scenario.toml"), std::string::npos) << r.output;
}

TEST(BadScenarios, BadOverrideNamesTheKey) {
  const fs::path good = fs::path(SATDEM_SOURCE_DIR) / "scenarios" / "sample.toml";
  auto r = run_satdem("check " + good.string() + " --set sample.compacity=0.9");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("sample.compacity"), std::string::npos) << r.output;
  r = run_satdem("check " + good.string() + " --set sample.sed=4");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("did you mean 'sample.seed'"), std::string::npos) << r.output;
  r = run_satdem("check " + good.string() + " --set sample.seed=4");
  EXPECT_EQ(r.status, 0) << r.output;
}

namespace satdem::testing {
namespace {

// Started by an MPI launcher on several ranks, satdem refuses before it reads anything: each
// rank would run the whole scenario into the same folder (docs/PARALLEL.md).
TEST(BadScenarios, StartedOnSeveralMpiRanksIsRefused) {
  // only `satdem run` decomposes over ranks; every other command would run whole on each rank
  // (the rank count as mpirun's launchers tell it; an MPI build also starts MPI only for `run`)
  const std::string scenario = std::string(SATDEM_SOURCE_DIR) + "/scenarios/sample.toml";
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "SLURM_STEP_NUM_TASKS"}) {
    ::setenv(name, "4", 1);
    const CommandResult r = run_satdem("check " + scenario);
    ::unsetenv(name);
    EXPECT_EQ(r.status, 2) << name;
    EXPECT_NE(r.output.find("started on 4 MPI ranks"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("docs/PARALLEL.md"), std::string::npos) << r.output;
  }
  // one rank is a plain run
  ::setenv("OMPI_COMM_WORLD_SIZE", "1", 1);
  const CommandResult one = run_satdem("--version");
  ::unsetenv("OMPI_COMM_WORLD_SIZE");
  EXPECT_EQ(one.status, 0) << one.output;
}

}  // namespace
}  // namespace satdem::testing
