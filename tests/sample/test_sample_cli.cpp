#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "sample/sample_file.hpp"

namespace fs = std::filesystem;

namespace {

int run(const std::string& args) {
  const std::string cmd = std::string(SATDEM_BINARY) + " " + args + " > /dev/null 2>&1";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace

TEST(SampleCli, GenerateThenStats) {
  const fs::path dir =
      fs::temp_directory_path() / ("satdem_sample_cli_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path file = dir / "small.sample", json = dir / "small.json";
  ASSERT_EQ(run("sample generate --size 0.03 0.03 0.04 --radii 0.002 0.003 --compacity 0.5 "
                "--seed 9 --links 10 --out " +
                file.string()),
            0);
  const auto s = satdem::sample::load_sample(file);
  EXPECT_EQ(s.seed, 9u);
  EXPECT_EQ(s.box_hi, satdem::Vec3(0.03, 0.03, 0.04));
  ASSERT_EQ(run("sample stats " + file.string() + " --json " + json.string()), 0);
  std::ifstream in(json);
  const auto j = nlohmann::json::parse(in);
  for (const char* key :
       {"spheres", "compacity", "links_per_sphere", "anisotropy", "interaction_radius"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["spheres"].get<int>(), s.size());
  // 10 links per sphere to within 1/N (I_r sits between two pair ratios).
  EXPECT_NEAR(j["links_per_sphere"].get<double>(), 10, 2.0 / s.size());
  EXPECT_NEAR(j["compacity"].get<double>(), 0.5, 0.01);
}

TEST(SampleCli, BadInputsExitWithStatusTwo) {
  const fs::path dir =
      fs::temp_directory_path() / ("satdem_sample_cli_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  EXPECT_EQ(run("sample generate --radii 0.004 0.002 --out " + (dir / "x.sample").string()), 2);
  EXPECT_EQ(run("sample generate --compacity 0.9 --out " + (dir / "x.sample").string()), 2);
  std::ofstream(dir / "junk.sample") << "hello\n";
  EXPECT_EQ(run("sample stats " + (dir / "junk.sample").string()), 2);
  EXPECT_EQ(run("sample stats " + (dir / "missing.sample").string()), 2);
}
