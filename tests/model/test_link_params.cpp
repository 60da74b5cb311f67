#include <gtest/gtest.h>

#include "core/error.hpp"
#include "model/link_params.hpp"

using namespace satdem;

TEST(ParamSpec, DefaultsAreValidAndInRange) {
  EXPECT_NO_THROW(model::validate(model::r30a7(), "test"));
}

TEST(ParamSpec, OutOfRangeNamesTheKey) {
  model::LinkParams p;
  try {
    model::set_param(p, "alpha_b", 1.5, "scenario.toml");
    FAIL() << "alpha_b = 1.5 accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("alpha_b"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("[0, 1]"), std::string::npos) << e.what();
  }
}

TEST(ParamSpec, UnknownKeySuggestsClosest) {
  model::LinkParams p;
  try {
    model::set_param(p, "lamda_0", 3, "f.toml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("did you mean 'lambda_0'"), std::string::npos) << e.what();
  }
}
