// End-to-end tests of `satdem link` (the single-link driver): values on a unit link against the
// hand values of the law tests, and every kind of bad input refused with exit status 2 and a
// message naming the file, row, column or key.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "../scenario/cli_helpers.hpp"

namespace fs = std::filesystem;

namespace {

class LinkCommand : public ::testing::Test {
 protected:
  fs::path dir;
  void SetUp() override {
    dir = fs::temp_directory_path() /
          ("satdem_link_test_" + std::to_string(::getpid()) + "_" +
           ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  void TearDown() override { fs::remove_all(dir); }

  fs::path write(const std::string& name, const std::string& text) {
    const fs::path p = dir / name;
    std::ofstream(p) << text;
    return p;
  }
  /// Runs satdem with `args`; returns the exit status, stderr in `err`.
  int satdem(const std::string& args, std::string& err, const std::string& env = "") {
    const fs::path log = dir / "stderr.txt";
    const std::string cmd = env + " '" + std::string(SATDEM_BINARY) + "' " + args +
                            " >/dev/null 2>'" + log.string() + "'";
    const int status = std::system(cmd.c_str());
    std::ifstream in(log);
    std::stringstream s;
    s << in.rdbuf();
    err = s.str();
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
};

}  // namespace

TEST_F(LinkCommand, UnitLinkAgainstHandValues) {
  const fs::path path = write("path.csv", "eps_n,eps_s\n0,0\n-0.02,0\n0.0001,0\n0.003,0\n");
  const fs::path out = dir / "curve.csv";
  std::string err;
  ASSERT_EQ(
      satdem("link --sr 0.44 --path '" + path.string() + "' --out '" + out.string() + "'", err), 0)
      << err;
  auto c = satdem::testing::read_csv_columns(out);
  ASSERT_EQ(c["eps_n_tension"].size(), 4u);
  // written with 10 significant digits: compare at 1e-9 relative
  EXPECT_NEAR(c["sigma_n_tension_Pa"][1], -448.8e6, 1.0);          // skeleton, S_r = 0.44
  EXPECT_NEAR(c["sigma_total_tension_Pa"][1], -459005692.1, 1.0);  // + 3 phi p_w
  EXPECT_NEAR(c["water_pressure_compression_Pa"][1], 56698289.54, 0.1);
  EXPECT_NEAR(c["sigma_n_tension_Pa"][2], 3e6, 1e-3);  // tension after compaction: E eps_0
  EXPECT_EQ(c["broken"][2], 0);
  EXPECT_EQ(c["broken"][3], 1);
  EXPECT_EQ(c["damage"][3], 1);
  for (const char* col : {"eps_s", "sigma_s_Pa", "shear_cap_Pa", "kappa", "max_compaction",
                          "dissipated_J", "plastic_slip", "eps_s_elastic"})
    EXPECT_EQ(c[col].size(), 4u) << col;
}

TEST_F(LinkCommand, ParamsFileIsApplied) {
  const fs::path path = write("path.csv", "eps_n,eps_s\n-0.03,0\n");
  const fs::path params = write("p.toml", "[link]\nk_h = 3\nE = 30e9\n");
  const fs::path out = dir / "curve.csv";
  std::string err;
  ASSERT_EQ(satdem("link --sr 0 --params '" + params.string() + "' --path '" + path.string() +
                       "' --out '" + out.string() + "'",
                   err),
            0)
      << err;
  EXPECT_NEAR(satdem::testing::read_csv_columns(out)["sigma_n_tension_Pa"][0], -1230e6,
              1.0);  // 330 + 3 * 30e9 * 0.01 MPa
}

TEST_F(LinkCommand, BadInputsAreRefusedWithAClearMessage) {
  const fs::path good = write("good.csv", "eps_n,eps_s\n0,0\n");
  const std::string out = " --out '" + (dir / "c.csv").string() + "'";
  struct Case {
    std::string args;
    std::vector<std::string> expect;  // pieces of the message
  };
  const std::vector<Case> cases = {
      {"link --sr 1.5 --path '" + good.string() + "'", {"--sr", "[0, 1]"}},
      {"link --sr -0.1 --path '" + good.string() + "'", {"--sr", "[0, 1]"}},
      {"link --path '" + good.string() + "'", {"--sr"}},
      {"link --sr 0.5 --path '" + (dir / "missing.csv").string() + "'", {"missing.csv"}},
      {"link --sr 0.5 --path '" + write("h.csv", "eps_n;eps_s\n0;0\n").string() + "'",
       {"h.csv", "row 1", "header"}},
      {"link --sr 0.5 --path '" + write("n.csv", "eps_n,eps_s\n0,0\n0.1,abc\n").string() + "'",
       {"n.csv", "row 3", "column 'eps_s'", "abc"}},
      {"link --sr 0.5 --path '" + write("m.csv", "eps_n,eps_s\n0.1\n").string() + "'",
       {"m.csv", "row 2"}},
      {"link --sr 0.5 --path '" + write("e.csv", "eps_n,eps_s\n").string() + "'", {"e.csv"}},
      {"link --sr 0.5 --params '" + write("u.toml", "[link]\nlamda_0 = 3\n").string() +
           "' --path '" + good.string() + "'",
       {"u.toml", "lamda_0", "did you mean 'lambda_0'"}},
      {"link --sr 0.5 --params '" + write("r.toml", "[link]\nk_h = 0.5\n").string() + "' --path '" +
           good.string() + "'",
       {"r.toml", "k_h", "[1, inf)"}},
      {"link --sr 0.5 --params '" + write("l.toml", "[link]\neps_0 = 0.01\n").string() +
           "' --path '" + good.string() + "'",
       {"l.toml", "eps_f", "eps_0"}},
      {"link --sr 0.5 --params '" + write("s.toml", "[link]\neps_0 = \"x\"\n").string() +
           "' --path '" + good.string() + "'",
       {"s.toml", "eps_0", "number"}},
      {"link --sr 0.5 --params '" + write("t.toml", "[link\n").string() + "' --path '" +
           good.string() + "'",
       {"t.toml", "TOML"}},
      {"link --sr 0.5 --params '" + write("x.toml", "[lnk]\nE = 1\n").string() + "' --path '" +
           good.string() + "'",
       {"x.toml", "[link]"}},
      {"link --figure fig4", {"fig4", "fig2"}},
  };
  for (const Case& c : cases) {
    std::string err;
    EXPECT_EQ(satdem(c.args + out, err), 2) << c.args << "\n" << err;
    for (const std::string& piece : c.expect)
      EXPECT_NE(err.find(piece), std::string::npos)
          << c.args << "\nmissing '" << piece << "' in: " << err;
  }
}

TEST_F(LinkCommand, FigureKeepsTheCsvWhenThePlotFails) {
  std::string err;
  const int rc =
      satdem("link --figure fig6 --out '" + dir.string() + "'", err, "SATDEM_PYTHON=/bin/false");
  EXPECT_NE(rc, 0);
  EXPECT_NE(err.find("plotting"), std::string::npos) << err;
  EXPECT_NE(err.find("fig6.csv"), std::string::npos) << err;
  auto c = satdem::testing::read_csv_columns(dir / "fig6.csv");
  ASSERT_FALSE(c["S_r"].empty());
  // four saturation ratios, each with the cap at zero stress equal to C_0 = 4 MPa somewhere
  double max_cap = 0;
  for (double v : c["shear_cap_Pa"]) max_cap = std::max(max_cap, v);
  EXPECT_GT(max_cap, 20e6);  // dry: tends to (1 + 5) C_0 = 24 MPa
  EXPECT_LT(max_cap, 24e6);
}
