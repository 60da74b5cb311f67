// The two tables a new law or test type is one row of: the law table (engine/law_table.cpp,
// each row the force loop instantiated for its law) and the test types (src/loading/test_types/,
// one file per row). The rows are defined apart from the enum and the lookups, so these check
// that they agree; the laws' and tests' physics are checked by their own tests.
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <stdexcept>
#include <string>

#include "engine/law_table.hpp"
#include "engine_fixtures.hpp"
#include "loading/lab_test.hpp"

using namespace satdem;

TEST(LawTable, KeysAreUniqueAndFoundAgain) {
  std::set<std::string> seen;
  for (const LawEntry& e : law_table()) {
    EXPECT_TRUE(seen.insert(std::string(e.key)).second) << e.key;
    EXPECT_EQ(find_law(e.key), &e);
    EXPECT_EQ(&law_entry(e.key), &e);
    EXPECT_NE(e.force_stage, nullptr) << e.key;
    EXPECT_FALSE(e.description.empty()) << e.key;
  }
  EXPECT_EQ(law_keys(), (std::vector<std::string>{"saturated", "elastic"}));
  // the elastic law never breaks a link, so a loading has no peak (run/summary.cpp)
  EXPECT_FALSE(law_entry("elastic").breaks);
  EXPECT_TRUE(law_entry("saturated").breaks);
}

TEST(LawTable, AnUnknownKeyIsAnErrorNotAnotherLaw) {
  EXPECT_EQ(find_law("Saturated"), nullptr);  // keys are exact
  try {
    (void)law_entry("plastic");
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "unknown interaction law 'plastic' (one of: saturated, elastic)");
  }
  Simulation sim = satdem::testing::linked_pair();
  sim.settings.law = "plastic";
  EXPECT_THROW(sim.compute_forces(), std::invalid_argument);
}

TEST(LawTable, EachRowRunsItsOwnLaw) {
  // a linked pair stretched by 1 %, far past the saturated law's tensile strain (about 1e-4):
  // the elastic row keeps the linear stress sigma = E eps_n with eps_n = ln(D / D0) (eq. 11),
  // the saturated row has damaged the link to nearly nothing. sigma_n is stored as a float:
  // 1e-6 relative is a few of its units in the last place.
  for (const char* key : {"elastic", "saturated"}) {
    Simulation sim = satdem::testing::linked_pair();
    sim.settings.law = key;
    const double d0 = (sim.particles.position[1] - sim.particles.position[0]).norm();
    sim.particles.position[1][0] += 0.01 * d0;  // 1 % of extension, far past the peak
    sim.compute_forces();
    const double sigma = sim.links.sigma_n[0];
    const double linear = sim.settings.params.E * std::log(1.01);
    if (std::string(key) == "elastic")
      EXPECT_NEAR(sigma, linear, 1e-6 * linear) << key;
    else
      EXPECT_LT(std::abs(sigma), 0.01 * linear) << key;  // damaged nearly to zero
  }
}

TEST(TestTypeTable, EachFileRowNamesItsOwnType) {
  std::set<std::string> seen;
  for (const TestTypeInfo& t : test_type_table()) {
    EXPECT_TRUE(seen.insert(t.key).second) << t.key;
    EXPECT_EQ(test_type_from_key(t.key)->type, t.type) << t.key;
    EXPECT_STREQ(test_type_info(t.type).key, t.key);
    EXPECT_NE(t.start, nullptr) << t.key;
    EXPECT_NE(t.control, nullptr) << t.key;
    // a loading by layers pushes or pulls them; the walls' tests have none
    EXPECT_EQ(t.layers, t.layer_direction != 0) << t.key;
    EXPECT_EQ(t.tension, t.layer_direction < 0) << t.key;
  }
  EXPECT_EQ(seen.size(), 8u);  // every TestType, once
  EXPECT_TRUE(test_type_info(TestType::Triaxial).staged);
  EXPECT_EQ(test_type_from_key("biaxial"), nullptr);
}
