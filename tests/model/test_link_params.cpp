#include <gtest/gtest.h>

#include <cmath>
#include <string>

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

namespace {
/// validate() must reject p and name `key` in its message.
void expect_rejected(const model::LinkParams& p, const std::string& key) {
  try {
    model::validate(p, "case.toml");
    FAIL() << key << ": accepted";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("'" + key + "'"), std::string::npos) << m;
    EXPECT_NE(m.find("case.toml"), std::string::npos) << m;
  }
}
}  // namespace

TEST(ParamSpec, EveryRangeAndRelationIsChecked) {
  using model::LinkParams;
  auto with = [](auto set) {
    LinkParams p = model::r30a7();
    set(p);
    return p;
  };
  expect_rejected(with([](LinkParams& p) { p.eps_0 = 0; }), "eps_0");
  expect_rejected(with([](LinkParams& p) { p.eps_f = p.eps_0; }), "eps_f");  // 0 < eps_0 < eps_f
  expect_rejected(with([](LinkParams& p) { p.eps_0 = 3e-3; }), "eps_f");
  expect_rejected(with([](LinkParams& p) { p.eps_el = 0; }), "eps_el");
  expect_rejected(with([](LinkParams& p) { p.eps_pl = p.eps_el; }), "eps_pl");  // eps_el < eps_pl
  expect_rejected(with([](LinkParams& p) { p.k_p = 0; }), "k_p");
  expect_rejected(with([](LinkParams& p) { p.k_p = -1; }), "k_p");
  expect_rejected(with([](LinkParams& p) { p.k_h = 0.99; }), "k_h");
  expect_rejected(with([](LinkParams& p) { p.lambda_0 = 0.5; }), "lambda_0");  // < lambda_100
  expect_rejected(with([](LinkParams& p) { p.lambda_100 = -0.1; }), "lambda_100");
  expect_rejected(with([](LinkParams& p) { p.alpha_b = 1.01; }), "alpha_b");
  expect_rejected(with([](LinkParams& p) { p.alpha_t = -0.01; }), "alpha_t");
  expect_rejected(with([](LinkParams& p) { p.phi_i = 1; }), "phi_i");
  expect_rejected(with([](LinkParams& p) { p.phi_i = -0.01; }), "phi_i");
  expect_rejected(with([](LinkParams& p) { p.E = 0; }), "E");
  expect_rejected(with([](LinkParams& p) { p.G = -1; }), "G");
  expect_rejected(with([](LinkParams& p) { p.C_0 = -1; }), "C_0");
  expect_rejected(with([](LinkParams& p) { p.Phi_c = 1.6; }), "Phi_c");
  expect_rejected(with([](LinkParams& p) { p.rho_w = 0; }), "rho_w");
  expect_rejected(with([](LinkParams& p) { p.E = std::nan(""); }), "E");
  // water EOS pole reachable with open pores: s (phi_i - 3 eps_el) = 1.75 * 0.694 > 1
  expect_rejected(with([](LinkParams& p) { p.phi_i = 0.7; }), "phi_i");
  expect_rejected(with([](LinkParams& p) { p.Gamma_w = 20; }), "Gamma_w");
  // and the edges that are allowed
  EXPECT_NO_THROW(model::validate(with([](LinkParams& p) {
                                    p.k_h = 1;
                                    p.lambda_0 = 1;
                                  }),
                                  "ok"));
  EXPECT_NO_THROW(model::validate(with([](LinkParams& p) {
                                    p.phi_i = 0;
                                    p.alpha_b = 0;
                                  }),
                                  "ok"));
}
