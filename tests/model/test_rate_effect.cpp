// The tensile rate effect (model/rate_effect.hpp, material.tensile_dif): Malvar and Ross's DIF
// against its closed forms in powers of ten, and the saturated link's tensile envelope at a
// constant DIF D against the static one stretched by D (peak stress D E eps_0, failure at
// D eps_f, fracture energy D^2 E eps_0 eps_f / 2 per volume).
#include <gtest/gtest.h>

#include <cmath>

#include "model/rate_effect.hpp"
#include "model/saturated_law.hpp"

using namespace satdem;
using namespace satdem::model;

namespace {

TEST(RateEffect, MalvarRossInPowersOfTen) {
  // f'_c = 34 MPa: delta = 1 / (1 + 8 x 3.4); with rate_s = 1e-6 /s the DIF is
  // 10^(delta log10(rate / rate_s)) up to 1 /s and 10^(6 delta - 2) 10^(log10(rate / rate_s) / 3)
  // above: 10^(3 delta) at 1e-3 /s, 10^(6 delta) at 1 /s, 10^(6 delta - 2 + 8 / 3) at 100 /s
  const TensileRateEffect r = malvar_ross(34);
  const double delta = 1.0 / 28.2;
  EXPECT_NEAR(r.delta, delta, 1e-15);
  const double rel = 1e-12;  // pow, cbrt and the decimal exponents: a few ulps
  EXPECT_NEAR(tensile_dif(r, 1e-3), std::pow(10.0, 3 * delta), rel);
  EXPECT_NEAR(tensile_dif(r, 1.0), std::pow(10.0, 6 * delta), rel);
  EXPECT_NEAR(tensile_dif(r, 100.0), std::pow(10.0, 6 * delta - 2 + 8.0 / 3.0), 10 * rel);
  // the published magnitudes: about 1.63 at 1 /s and 7.6 at 100 /s for this concrete
  EXPECT_NEAR(tensile_dif(r, 1.0), 1.632, 0.001);
  EXPECT_NEAR(tensile_dif(r, 100.0), 7.58, 0.01);
}

TEST(RateEffect, ContinuousMonotoneAndOneWhenSlowOrClosingOrOff) {
  const TensileRateEffect r = malvar_ross(34);
  EXPECT_NEAR(tensile_dif(r, 1.0 - 1e-9), tensile_dif(r, 1.0 + 1e-9), 1e-8);
  double last = 1.0;
  for (double rate = 1e-7; rate < 1e4; rate *= 1.7) {
    const double d = tensile_dif(r, rate);
    EXPECT_GE(d, last) << rate;
    last = d;
  }
  EXPECT_EQ(tensile_dif(r, 1e-7), 1.0);                     // below rate_s
  EXPECT_EQ(tensile_dif(r, -50.0), 1.0);                    // a closing link
  EXPECT_EQ(tensile_dif(TensileRateEffect{}, 100.0), 1.0);  // off: the printed law
}

/// A fresh unit link (A = D0 = 1) pulled monotonically at a constant DIF d in `steps` equal
/// steps to eps_max: the largest stress, the strain where it broke (0: not broken), the energy
/// the law dissipated.
struct Pull {
  double peak = 0, broke_at = 0, dissipated = 0;
};
Pull pull(double d, double eps_max, int steps) {
  const LinkParams p = r30a7();
  LinkHistory h;
  Pull out;
  for (int i = 1; i <= steps; ++i) {
    InteractionStrain k;
    k.eps_n = eps_max * i / steps;
    k.dif = d;
    const LinkResponse r = saturated_link(p, {1.0, 1.0, 0.0}, k, h);
    out.peak = std::max(out.peak, r.sigma_n);
    out.dissipated += r.dissipated;
    h = r.history;
    if (r.broken && out.broke_at == 0) out.broke_at = k.eps_n;
  }
  return out;
}

TEST(RateEffect, TheTensileEnvelopeIsStretchedByTheDif) {
  const LinkParams p = r30a7();
  const int steps = 200000;  // strain steps of 3e-8 at most: the peak and the break to 1e-4
  for (double d : {1.0, 1.6322, 7.58}) {
    const double eps_max = 1.5 * d * p.eps_f;
    const Pull r = pull(d, eps_max, steps);
    const double step = eps_max / steps;
    EXPECT_NEAR(r.peak, d * p.E * p.eps_0, p.E * step) << d;  // within one step's stress
    EXPECT_NEAR(r.broke_at, d * p.eps_f, step) << d;
    // damage (and the break's remainder) dissipates the whole envelope, D^2 E eps_0 eps_f / 2
    EXPECT_NEAR(r.dissipated, d * d * 0.5 * p.E * p.eps_0 * p.eps_f,
                1e-9 * d * d * p.E * p.eps_0 * p.eps_f)
        << d;
  }
}

TEST(RateEffect, DifOfOneIsThePrintedLawToTheBit) {
  const LinkParams p = r30a7();
  LinkHistory h0, h1;
  for (double eps : {1e-5, 8e-5, 3e-4, -1e-3, 5e-4}) {
    InteractionStrain k;
    k.eps_n = eps;
    k.eps_s = Vec3(1e-5, -2e-5, 0);
    const LinkResponse a = saturated_link(p, {1e-5, 0.006, 0.5}, k, h0);
    k.dif = 1.0;  // explicitly
    const LinkResponse b = saturated_link(p, {1e-5, 0.006, 0.5}, k, h1);
    EXPECT_EQ(a.sigma_total, b.sigma_total);
    EXPECT_EQ(a.damage, b.damage);
    EXPECT_EQ(a.dissipated, b.dissipated);
    h0 = a.history;
    h1 = b.history;
  }
}

}  // namespace
