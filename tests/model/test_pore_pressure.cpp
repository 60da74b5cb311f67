// The pure pieces of the per-sphere pore pressure (src/model/pore_pressure.hpp) against hand
// values. R30A7 water: rho_w = 1000 kg/m^3, C_w = 1483 m/s, s_w = 1.75, Gamma_w = 0.28, so
// rho_w C_w^2 = 2.199289e9 Pa; phi_i = 0.12. Tolerances: closed-form double arithmetic agrees with
// the hand formulas to ~1e-15 relative; 1e-12 relative leaves room for the few roundings of each
// side. The finite-difference check of the tangent uses a central step h = 1e-6 in eta: its
// truncation error is h^2 p'''/6 ~ 1e-12 relative and its rounding about 1e-16 p / h ~ 1e-10
// relative, so 1e-7 relative is a safe bound that still catches a wrong term (those differ by
// percents).
#include <gtest/gtest.h>

#include <cmath>

#include "model/pore_pressure.hpp"

using namespace satdem::model;

namespace {
constexpr double kRoundoff = 1e-12;  // relative: closed forms evaluated two ways agree to round-off
constexpr double kRhoC2 = 1000.0 * 1483.0 * 1483.0;
}  // namespace

TEST(PorePressure, CompactionOfASphereIsMinusThreeTimesItsMeanLinkStrain) {
  // two links of weights 1 and 3 at eps_n = -0.01 and -0.02: -3 (0.01 + 0.06) / 4 = 0.0525
  const double sum = 1 * (-0.01) + 3 * (-0.02);
  EXPECT_NEAR(sphere_compaction(sum, 4.0), 0.0525, kRoundoff * 0.0525);
  EXPECT_EQ(sphere_compaction(0.0, 0.0), 0.0);  // no interactions: no compaction
}

TEST(PorePressure, PressureFromAKnownCompaction) {
  const LinkParams p = r30a7();
  // compaction 0.04 beyond a closure of 0.025, saturated: eta = 0.015 / 0.12 = 0.125
  const double eta = pore_water_compression(0.04, 0.025, 1.0, p.phi_i);
  EXPECT_NEAR(eta, 0.125, kRoundoff * 0.125);
  // p = rho C^2 eta (1 - Gamma eta / 2) / (1 - s eta)^2 = 2.199289e9 x 0.125 x 0.9825 / 0.78125^2
  const double expected = kRhoC2 * 0.125 * (1 - 0.14 * 0.125) / (0.78125 * 0.78125);
  EXPECT_NEAR(mie_gruneisen_pressure(p, eta), expected, kRoundoff * expected);
  EXPECT_NEAR(expected, 442.532135e6, 1.0);  // the same, written out (to the 9 digits shown)
  // half saturated: the water is half the volume, so twice the compression
  EXPECT_NEAR(pore_water_compression(0.04, 0.025, 0.5, p.phi_i), 0.25, kRoundoff * 0.25);
}

TEST(PorePressure, NoPressureBeforeTheClosureOrWhenDry) {
  const LinkParams p = r30a7();
  EXPECT_EQ(pore_water_compression(0.02, 0.025, 1.0, p.phi_i), 0.0);
  EXPECT_EQ(pore_water_compression(0.025, 0.025, 1.0, p.phi_i), 0.0);
  EXPECT_EQ(pore_water_compression(0.05, 0.025, 0.0, p.phi_i), 0.0);
  EXPECT_EQ(pore_water_compression(-0.01, 0.0, 1.0, p.phi_i), 0.0);  // dilated
}

TEST(PorePressure, TangentIsTheDerivativeOfTheEquationOfState) {
  const LinkParams p = r30a7();
  EXPECT_NEAR(mie_gruneisen_tangent(p, 0.0), kRhoC2, kRoundoff * kRhoC2);  // rho C^2 at eta = 0
  for (double eta : {0.01, 0.1, 0.151, 0.3, 0.5}) {
    const double h = 1e-6;
    const double fd =
        (mie_gruneisen_pressure(p, eta + h) - mie_gruneisen_pressure(p, eta - h)) / (2 * h);
    EXPECT_NEAR(mie_gruneisen_tangent(p, eta), fd, 1e-7 * fd) << "eta = " << eta;
  }
}

TEST(PorePressure, CompressionAtAPressureInvertsTheEquationOfState) {
  const LinkParams p = r30a7();
  for (double pressure : {1e6, 250e6, 600e6, 1e9, 5e9}) {
    const double eta = mie_gruneisen_compression_at(p, pressure);
    EXPECT_LT(p.s_w * eta, 1.0);
    // bisection to 1e-12 in eta; the tangent is at most ~1e13 Pa there: 10 Pa, far below 1e-6 p
    EXPECT_NEAR(mie_gruneisen_pressure(p, eta), pressure, 1e-6 * pressure) << pressure;
  }
  EXPECT_EQ(mie_gruneisen_compression_at(p, 0.0), 0.0);
}

TEST(PorePressure, LinksTogetherCarryThePressureOfTheMeanStress) {
  // every interaction at 3 u / rho_l: the Love-Weber mean stress (1/V) sum s A D / 3 is
  // s rho_l / 3 = u
  const double u = 300e6, rho = 5.8;
  EXPECT_NEAR(pore_link_stress(u, u, rho) * rho / 3, u, kRoundoff * u);
  EXPECT_NEAR(pore_link_stress(100e6, 0.0, 2.0), 75e6, kRoundoff * 75e6);
  EXPECT_EQ(pore_link_stress(u, u, 0.0), 0.0);
}

TEST(PorePressure, StiffnessForTheTimeStep) {
  const LinkParams p = r30a7();
  // A = 1e-5 m^2, D0 = 6e-3 m, tangent rho C^2, saturated, rho_l = 5: 9 A B / (rho_l D0) with
  // B = rho C^2 / 0.12
  const double B = kRhoC2 / 0.12;
  const double expected = 9 * 1e-5 * B / (5 * 6e-3);
  EXPECT_NEAR(pore_water_stiffness(1e-5, 6e-3, kRhoC2, 1.0, p.phi_i, 5.0), expected,
              kRoundoff * expected);
  EXPECT_EQ(pore_water_stiffness(1e-5, 6e-3, kRhoC2, 0.0, p.phi_i, 5.0), 0.0);  // dry
}

TEST(PorePressure, CappedCurveIsEq27BelowTheDesignPressureAndItsTangentBeyond) {
  const LinkParams p = r30a7();
  const double cap = mie_gruneisen_compression_at(p, 1e9);
  EXPECT_EQ(capped_water_pressure(p, 0.05, cap), mie_gruneisen_pressure(p, 0.05));
  EXPECT_EQ(capped_water_pressure(p, 0.0, cap), 0.0);
  EXPECT_EQ(capped_water_pressure(p, -0.1, cap), 0.0);
  const double at = mie_gruneisen_pressure(p, cap), slope = mie_gruneisen_tangent(p, cap);
  EXPECT_NEAR(capped_water_pressure(p, cap + 0.1, cap), at + 0.1 * slope,
              kRoundoff * (at + 0.1 * slope));
  // beyond the pole of eq. 27 it stays finite and increasing
  const double far = capped_water_pressure(p, 2.0 / p.s_w, cap);
  EXPECT_TRUE(std::isfinite(far));
  EXPECT_GT(far, at);
}

TEST(PorePressure, TheAirClosesFirstWhenAsked) {
  // air_first = 1: the closure grows by the air's volume (1 - S_r) phi_i; 0 or a full pore
  // space: the closure itself (exact: one product and one sum of literals)
  EXPECT_EQ(water_closure(0.02, 0.0, 0.44, 0.12), 0.02);
  EXPECT_EQ(water_closure(0.02, 1.0, 1.0, 0.12), 0.02);
  EXPECT_DOUBLE_EQ(water_closure(0.02, 1.0, 0.44, 0.12), 0.02 + 0.56 * 0.12);
  EXPECT_DOUBLE_EQ(water_closure(0.02, 0.5, 0.0, 0.12), 0.02 + 0.06);
  // so a partly saturated neighbourhood at a compaction between the two closures has no pressure
  const double e = 0.05;
  EXPECT_GT(pore_water_compression(e, 0.02, 0.44, 0.12), 0.0);
  EXPECT_EQ(pore_water_compression(e, water_closure(0.02, 1.0, 0.44, 0.12), 0.44, 0.12), 0.0);
}
