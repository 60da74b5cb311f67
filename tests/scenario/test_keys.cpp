// The scenario keys: docs/SCENARIO_KEYS.md is what `satdem keys` prints; exclusive upper bounds
// (time.damping, link.phi_i, link.Phi_c, link.Phi) are refused at the bound with the file, line,
// key and range; a relax test completes at time.max_steps.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "cli_helpers.hpp"
#include "core/error.hpp"
#include "scenario/scenario.hpp"

namespace fs = std::filesystem;
using satdem::testing::fresh_dir;
using satdem::testing::read_file;
using satdem::testing::run_satdem;

TEST(Keys, DocumentIsGenerated) {
  const std::string doc = read_file(fs::path(SATDEM_SOURCE_DIR) / "docs" / "SCENARIO_KEYS.md");
  ASSERT_FALSE(doc.empty());
  EXPECT_EQ(doc, satdem::scenario_keys_markdown())
      << "docs/SCENARIO_KEYS.md is stale: regenerate it with build/satdem keys > "
         "docs/SCENARIO_KEYS.md";
  const auto r = run_satdem("keys");
  EXPECT_EQ(r.status, 0);
  EXPECT_EQ(r.output, doc);
}

TEST(Keys, ExclusiveBoundsAreShownOpen) {
  const std::string doc = satdem::scenario_keys_markdown();
  for (const char* row : {"| `time.damping` | number | - | 0.4 | [0, 1) |",
                          "| `link.phi_i` | number | - | 0.12 | [0, 1) |",
                          "| `link.Phi_c` | number | rad | 0.8 | [0, 1.5708) |",
                          "| `link.Phi` | number | rad | -1 | [-1, 1.5708) |",
                          "| `test.strain_rate_per_s` | number | 1/s | 1.0 | (0, inf) |",
                          "| `material.saturation` | number | - | 0 | [0, 1] |"})
    EXPECT_NE(doc.find(row), std::string::npos) << row;
}

namespace {

/// The message of the InputError a scenario text gives (empty if it loads).
std::string error_of(const std::string& text, const std::string& origin) {
  try {
    (void)satdem::parse_scenario(text, origin, {});
  } catch (const satdem::InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Keys, ExclusiveUpperBoundRefusedWithFileAndLine) {
  struct Case {
    std::string table, key, value, range;
  };
  for (const Case& c : std::vector<Case>{{"time", "damping", "1.0", "[0, 1)"},
                                         {"link", "phi_i", "1.0", "[0, 1)"},
                                         {"link", "Phi_c", "1.5707963267948966", "[0, 1.5708)"},
                                         {"link", "Phi", "1.5707963267948966", "[-1, 1.5708)"}}) {
    const std::string text =
        "name = \"bound\"\n[" + c.table + "]\n" + c.key + " = " + c.value + "\n";
    const std::string msg = error_of(text, "bound.toml");
    const std::string expected = "bound.toml:3:" + std::to_string(c.key.size() + 4) + ": key '" +
                                 c.table + "." + c.key + "' = ";
    EXPECT_EQ(msg.rfind(expected, 0), 0u) << "expected '" << expected << "...', got: " << msg;
    EXPECT_NE(msg.find("outside the allowed range " + c.range), std::string::npos) << msg;
    // just inside the bound is accepted
    const std::string inside = c.key == "damping" ? "0.999" : (c.key == "phi_i" ? "0.5" : "1.5");
    EXPECT_EQ(error_of("[" + c.table + "]\n" + c.key + " = " + inside + "\n", "inside.toml"), "")
        << c.key;
  }
}

// test.type = "relax" has no end condition of its own: it is over after time.max_steps steps and
// ends "completed" (exit status 0), not "max_steps reached" (4).
TEST(Keys, RelaxCompletesAtMaxSteps) {
  const fs::path dir = fresh_dir("relax");
  fs::create_directories(dir);
  std::ofstream(dir / "relax.toml")
      << "[test]\ntype = \"relax\"\n[sample]\nsize_m = [0.03, 0.03, 0.06]\n"
         "compacity = 0.55\n[time]\nmax_steps = 40\n[output]\nhistory_every = 10\n";
  const auto r = run_satdem("run " + (dir / "relax.toml").string() + " --out " +
                            (dir / "out").string() + " --quiet -j1");
  ASSERT_EQ(r.status, 0) << r.output;
  const auto summary = nlohmann::json::parse(read_file(dir / "out" / "summary.json"));
  EXPECT_EQ(summary["status"], "completed");
  EXPECT_EQ(summary["steps"], 40);
}

// A variant file (satdem run --variant, scenarios/variants/): its keys become --set items in the
// order of its tables, paths taken against the variant's own folder, numbers in their shortest
// form; an unknown key is refused with the file and line.
TEST(Keys, VariantFileBecomesOverrides) {
  const fs::path dir = fresh_dir("variant") / "sub";
  fs::create_directories(dir);
  std::ofstream(dir / "v.toml") << "[material]\nparams_file = \"../p.toml\"\nwater_model = "
                                   "\"printed\"\n[time]\nsafety_factor = 0.8\n"
                                   "[sample]\nsize_m = [0.03, 0.03, 0.06]\nseed = 2\n";
  const std::vector<std::string> sets = satdem::variant_overrides(dir / "v.toml");
  const std::vector<std::string> expected = {
      "material.params_file=\"" +
          (fs::absolute(dir) / ".." / "p.toml").lexically_normal().string() + "\"",
      "material.water_model=\"printed\"", "sample.seed=2", "sample.size_m=[0.03, 0.03, 0.06]",
      "time.safety_factor=0.8"};
  EXPECT_EQ(sets, expected);

  std::ofstream(dir / "bad.toml") << "[time]\nsafety_factor = 0.8\nsafty = 1\n";
  try {
    (void)satdem::variant_overrides(dir / "bad.toml");
    ADD_FAILURE() << "an unknown key must be refused";
  } catch (const satdem::InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find((dir / "bad.toml").string() + ":3"), std::string::npos) << m;
    EXPECT_NE(m.find("time.safty"), std::string::npos) << m;
  }
  EXPECT_THROW((void)satdem::variant_overrides(dir / "none.toml"), satdem::InputError);
}

// The shipped printed law's variant gives the law as the paper prints it on every lab scenario,
// which otherwise runs the recommended model.
TEST(Keys, PrintedLawVariantTurnsTheRecommendedModelOff) {
  const fs::path root = SATDEM_SOURCE_DIR;
  const auto sets = satdem::variant_overrides(root / "scenarios" / "variants" / "printed_law.toml");
  for (const char* name :
       {"triaxial", "hydrostatic", "oedometric", "uniaxial_compression", "uniaxial_tension"}) {
    const fs::path file = root / "scenarios" / (std::string(name) + ".toml");
    const satdem::Scenario rec = satdem::load_scenario(file, {});
    EXPECT_EQ(rec.water_model, satdem::model::WaterModel::PorePressure) << name;
    EXPECT_GT(rec.params.shear_compaction, 0) << name;
    const satdem::Scenario printed = satdem::load_scenario(file, sets);
    EXPECT_EQ(printed.water_model, satdem::model::WaterModel::Printed) << name;
    EXPECT_EQ(printed.params.shear_compaction, 0) << name;
    EXPECT_EQ(printed.links_per_sphere, 12.0) << name;
    EXPECT_EQ(printed.step_estimate, "eigenvalue") << name;
    EXPECT_EQ(printed.safety_factor, 0.8) << name;
  }
}

// A parameter file (material.params_file) carries the calibrated water closure in a [material]
// table beside its [link] table; the scenario's own key overrides it, and any other material key
// there is refused with the file and line (a parameter file is not a second scenario).
TEST(Keys, ParameterFileCarriesTheWaterClosure) {
  const fs::path dir = fresh_dir("params_material");
  fs::create_directories(dir);
  std::ofstream(dir / "p.toml") << "[link]\nC_0 = 3e6\n[material]\nwater_closure = 0.0137\n"
                                   "[calibration]\nevaluations = 3\n";
  const std::string scen =
      "[material]\nparams_file = \"p.toml\"\nwater_model = \"pore_pressure\"\n";
  const satdem::Scenario s = satdem::parse_scenario(scen, "s.toml", {}, dir);
  EXPECT_EQ(s.pore.closure, 0.0137);
  EXPECT_EQ(s.params.C_0, 3e6);
  const satdem::Scenario own =
      satdem::parse_scenario(scen + "water_closure = 0.03\n", "s.toml", {}, dir);
  EXPECT_EQ(own.pore.closure, 0.03);
  const satdem::Scenario set =
      satdem::parse_scenario(scen, "s.toml", {"material.water_closure=0.025"}, dir);
  EXPECT_EQ(set.pore.closure, 0.025);

  std::ofstream(dir / "bad.toml") << "[link]\nC_0 = 3e6\n[material]\nwater_closure = 0.01\n"
                                     "saturation = 1\n";
  try {
    (void)satdem::parse_scenario("[material]\nparams_file = \"bad.toml\"\n", "s.toml", {}, dir);
    ADD_FAILURE() << "a material key other than water_closure must be refused";
  } catch (const satdem::InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find((dir / "bad.toml").string() + ":5"), std::string::npos) << m;
    EXPECT_NE(m.find("material.saturation"), std::string::npos) << m;
  }
  // out of the key's range in the parameter file: refused naming the file, the key and the range
  std::ofstream(dir / "range.toml") << "[material]\nwater_closure = 0.5\n";
  try {
    (void)satdem::parse_scenario("[material]\nparams_file = \"range.toml\"\n", "s.toml", {}, dir);
    ADD_FAILURE() << "a closure outside [0, 0.12) must be refused";
  } catch (const satdem::InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find((dir / "range.toml").string()), std::string::npos) << m;
    EXPECT_NE(m.find("material.water_closure"), std::string::npos) << m;
    EXPECT_NE(m.find("[0, 0.12)"), std::string::npos) << m;
  }
}

// satdem calibrate: --all chooses its triaxial stage from the water model, so it refuses
// --confined, --compaction and the one-stage flags beside it, and --elastic-only (it fits the
// strengths); each refusal exits non-zero before any run, naming the flags.
TEST(CalibrateCli, RefusesConflictingStages) {
  const fs::path dir = fresh_dir("calibrate_cli");
  fs::create_directories(dir);
  for (const char* flags : {"--all --confined", "--all --compaction", "--all --hydrostatic-only",
                            "--all --elastic-only", "--hydrostatic-only --compaction-only"}) {
    const auto r =
        run_satdem(std::string("calibrate ") + flags + " --out " + (dir / "p.toml").string() +
                   " --set 'sample.size_m=[0.03,0.03,0.06]' --set sample.compacity=0.55");
    EXPECT_NE(r.status, 0) << flags << ": " << r.output;
    EXPECT_NE(r.output.find("error: calibrate:"), std::string::npos) << flags << ": " << r.output;
    EXPECT_EQ(r.output.find("spheres, targets"), std::string::npos) << flags;  // before the sample
    EXPECT_FALSE(fs::exists(dir / "p.toml")) << flags;
  }
}
