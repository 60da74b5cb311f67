// Analytic tests of the saturated link law (MODEL.md 4-8). Hand values use the R30A7 preset:
// E = 30 GPa, G = 12.5 GPa, eps_0 = 1e-4, eps_f = 2e-3, e_el = 2e-3, e_pl = 2e-2, k_p = 2, k_h = 1,
// C_0 = 4 MPa, Phi_c = 0.8, lambda_0 = 5, lambda_100 = 1, phi_i = 0.12, water 1000/1483/1.75/0.28.
// Tolerances: the law is closed-form double arithmetic, so hand values agree to ~1e-15 relative;
// we use 1e-9 relative (absorbs the rounding of the decimal literals written here, 10 digits),
// and looser bounds only where a comment says why.
#include <gtest/gtest.h>

#include <cmath>

#include "core/error.hpp"
#include "model/compression.hpp"
#include "model/saturated_law.hpp"
#include "model/shear_cap.hpp"
#include "model/tension.hpp"
#include "model/water_eos.hpp"

using namespace satdem;
using namespace satdem::model;

namespace {

constexpr double kRel = 1e-9;

InteractionGeometry unit_geometry(double saturation = 0) { return {1.0, 1.0, saturation}; }

InteractionStrain normal_strain(double eps_n) {
  InteractionStrain k;
  k.eps_n = eps_n;
  return k;
}

/// Evaluates the law at eps_n = -e after a monotonic compaction path to e (fresh link).
LinkResponse compressed(double e, double saturation = 0, const LinkParams& p = r30a7()) {
  return saturated_link(p, unit_geometry(saturation), normal_strain(-e), LinkHistory{});
}

/// Runs a normal strain path, carrying the history; returns the last response.
LinkResponse run_path(const std::vector<double>& path, double saturation = 0,
                      const LinkParams& p = r30a7()) {
  LinkHistory h;
  LinkResponse r;
  for (double eps : path) {
    r = saturated_link(p, unit_geometry(saturation), normal_strain(eps), h);
    h = r.history;
  }
  return r;
}

void expect_rel(double actual, double expected, double rel = kRel) {
  EXPECT_NEAR(actual, expected, rel * std::max(1.0, std::abs(expected))) << "expected " << expected;
}

}  // namespace

// ---------------------------------------------------------------- compression (eq. 21-23)

TEST(SaturatedCompression, DryPhaseCornersAndInteriors) {
  expect_rel(-compressed(1e-3).sigma_n, 30e6);    // A-B: E e = 30e9 * 1e-3
  expect_rel(-compressed(2e-3).sigma_n, 60e6);    // B: s_el = E e_el
  expect_rel(-compressed(0.011).sigma_n, 195e6);  // B-C: 60 + (30e9/2)(0.011 - 0.002) = 195 MPa
  expect_rel(-compressed(0.02).sigma_n, 330e6);   // C: 60 + 15e9 * 0.018 = 330 MPa
  expect_rel(-compressed(0.03).sigma_n, 630e6);   // C-D: 330 + 30e9 * 0.01 = 630 MPa
  // dry: no water, total = skeleton
  EXPECT_EQ(compressed(0.03).water_pressure, 0.0);
  EXPECT_EQ(compressed(0.03).sigma_total, compressed(0.03).sigma_n);
}

TEST(SaturatedCompression, ConsolidatedModulusKh) {
  LinkParams p = r30a7();
  p.k_h = 3;
  // C-D with k_h = 3: 330 + 3 * 30e9 * 0.01 = 1230 MPa; B-C unchanged (195 MPa)
  expect_rel(-compressed(0.03, 0, p).sigma_n, 1230e6);
  expect_rel(-compressed(0.011, 0, p).sigma_n, 195e6);
}

TEST(SaturatedCompression, WetPhaseCorners) {
  // S_r = 0.44: e_plC = 0.002 + 0.018 * 0.56 = 0.01208, s_plC = 60 + 15e9 * 0.01008 = 211.2 MPa
  expect_rel(-compressed(0.01208, 0.44).sigma_n, 211.2e6);
  // skeleton at 0.02: 211.2 + 30e9 * 0.00792 = 448.8 MPa
  expect_rel(-compressed(0.02, 0.44).sigma_n, 448.8e6);
  // saturated: e_plC = e_el, straight from A-B into C-D: 60 + 30e9 * 0.008 = 300 MPa at 0.01
  expect_rel(-compressed(0.01, 1.0).sigma_n, 300e6);
}

TEST(SaturatedCompression, ContinuousAtEveryPhaseChange) {
  // Relative jump across each corner, probed at +-1e-10 in strain: the slopes are at most
  // k_h E = 30 GPa, so a continuous law changes by < 30e9 * 2e-10 = 6 Pa: bound 10 Pa; a jump
  // of the size of any term of the law (MPa) fails it.
  for (double sr : {0.0, 0.44, 0.78, 1.0}) {
    const LinkParams p = r30a7();
    const double corners[] = {0.0, p.eps_el, consolidation_strain(p, sr)};
    for (double e : corners) {
      const double lo = compressed(std::max(0.0, e - 1e-10), sr).sigma_total;
      const double hi = compressed(e + 1e-10, sr).sigma_total;
      EXPECT_NEAR(lo, hi, 10.0) << "S_r " << sr << " corner " << e;
    }
  }
  // tension/compression switch at eps_n = 0 after damage and after compaction
  const LinkResponse t = run_path({5e-4, 1e-10});
  const LinkResponse c = run_path({5e-4, -1e-10});
  EXPECT_NEAR(t.sigma_total, c.sigma_total, 10.0);
}

TEST(SaturatedCompression, CyclesKeepPermanentStrainAndReturnToEnvelope) {
  const LinkParams p = r30a7();
  // unload from e_max = 0.011 (B-C, s = 195 MPa) with k_h = 1: modulus E, permanent strain
  // 0.011 - 195e6 / 30e9 = 0.0045
  const CompressionEnvelope c = compression_envelope(p, 0);
  expect_rel(unloading_modulus(c, 0.011), 30e9);
  expect_rel(permanent_strain(c, 0.011), 0.0045);
  expect_rel(-run_path({-0.011, -0.008}).sigma_n, 195e6 - 30e9 * 0.003);  // on the line
  EXPECT_EQ(run_path({-0.011, -0.004}).sigma_n, 0.0);                     // under e_p: slack
  EXPECT_EQ(run_path({-0.011, -0.004}).history.max_compaction, 0.011);
  // reload along the same line, then back on the envelope
  expect_rel(-run_path({-0.011, -0.004, -0.008}).sigma_n, 105e6);
  expect_rel(-run_path({-0.011, 0.0, -0.011}).sigma_n, 195e6);
  expect_rel(-run_path({-0.011, 0.0, -0.015}).sigma_n, 60e6 + 15e9 * 0.013);
  // several cycles through all three phases end on the monotonic envelope
  const LinkResponse r = run_path({-0.005, 0, -0.015, -0.005, -0.025, 0, -0.03});
  expect_rel(-r.sigma_n, 630e6);
  // unloading from C-D (0.03, 630 MPa): permanent strain 0.03 - 0.021 = 0.009
  expect_rel(permanent_strain(c, 0.03), 0.009);
}

TEST(SaturatedCompression, UnloadingModulusGrowsFromEToKhE) {
  LinkParams p = r30a7();
  p.k_h = 2;
  const CompressionEnvelope c = compression_envelope(p, 0);
  expect_rel(unloading_modulus(c, 0.001), 30e9);
  expect_rel(unloading_modulus(c, 0.011), 45e9);  // halfway from e_el to e_pl: (1 + 0.5) E
  expect_rel(unloading_modulus(c, 0.02), 60e9);
  expect_rel(unloading_modulus(c, 0.05), 60e9);
  // a wet link past its consolidation point unloads at least as stiffly as its envelope rises
  const CompressionEnvelope w = compression_envelope(p, 0.78);
  expect_rel(unloading_modulus(w, 0.01), 60e9);
  // and every reloading line stays under the envelope
  for (double sr : {0.0, 0.44, 1.0}) {
    const CompressionEnvelope e = compression_envelope(p, sr);
    for (double e_max = 1e-4; e_max < 0.05; e_max += 1e-3)
      for (double x = 0; x < e_max; x += 1e-4)
        EXPECT_LE(compressive_stress(e, x, e_max), envelope_stress(e, x) * (1 + 1e-12) + 1e-6);
  }
}

// ---------------------------------------------------------------- tension (eq. 19-20)

TEST(SaturatedTension, PeakAndLinearSoftening) {
  expect_rel(compressed(-1e-4).sigma_n, 3e6);  // peak E eps_0 = 30e9 * 1e-4
  EXPECT_EQ(compressed(-1e-4).damage, 0.0);
  // on the envelope: E eps_0 (eps_f - k)/(eps_f - eps_0); halfway 1.5 MPa, quarter 2.25 MPa
  expect_rel(compressed(-1.05e-3).sigma_n, 1.5e6);
  expect_rel(compressed(-5.75e-4).sigma_n, 2.25e6);
  // omega(1.05e-3) = (1 - 1/10.5) / 0.95 = 0.952380952...
  expect_rel(compressed(-1.05e-3).damage, (1 - 1e-4 / 1.05e-3) / 0.95);
}

TEST(SaturatedTension, SecantUnloadingAndReloading) {
  // kappa = 5e-4: omega = 0.8 / 0.95; at 2e-4: (1 - omega) E 2e-4 = 0.947368421 MPa
  const LinkResponse r = run_path({5e-4, 2e-4});
  expect_rel(r.sigma_n, (1 - 0.8 / 0.95) * 30e9 * 2e-4);
  EXPECT_EQ(r.history.kappa, 5e-4);
  expect_rel(run_path({5e-4, 2e-4, 5e-4}).sigma_n, 3e6 * 1.5e-3 / 1.9e-3);  // back on envelope
  // damage acts on tension only: the cracked link closes with its intact modulus
  expect_rel(run_path({5e-4, -1e-3}).sigma_n, -30e6);
}

TEST(SaturatedTension, DamageNeverDecreasesAndBreaksExactlyAtEpsF) {
  const LinkParams p = r30a7();
  LinkHistory h;
  double last = 0;
  for (double eps : {1e-5, 2e-4, 1e-4, -5e-3, 8e-4, 3e-4, 1.5e-3, -1e-2, 1.9e-3, 1e-4}) {
    const LinkResponse r = saturated_link(p, unit_geometry(), normal_strain(eps), h);
    EXPECT_GE(r.damage, last);
    EXPECT_FALSE(r.broken);
    last = r.damage;
    h = r.history;
  }
  const LinkResponse before =
      saturated_link(p, unit_geometry(), normal_strain(p.eps_f * (1 - 1e-12)), h);
  EXPECT_FALSE(before.broken);
  EXPECT_LT(before.damage, 1.0);
  InteractionStrain k = normal_strain(p.eps_f);
  k.eps_s = Vec3(1e-4, 0, 0);
  k.theta_b = Vec3(0, 1e-3, 0);
  k.theta_t = 1e-3;
  const LinkResponse at = saturated_link(p, unit_geometry(), k, before.history);
  EXPECT_TRUE(at.broken);
  EXPECT_EQ(at.damage, 1.0);
  EXPECT_EQ(at.sigma_total, 0.0);
  EXPECT_EQ(at.sigma_s.norm(), 0.0);
  EXPECT_EQ(at.moment_b.norm(), 0.0);
  EXPECT_EQ(at.moment_t, 0.0);
  EXPECT_GT(at.dissipated, 0.0);
  // broken for good, even when compressed again
  const LinkResponse later = saturated_link(p, unit_geometry(), normal_strain(-1e-2), at.history);
  EXPECT_TRUE(later.broken);
  EXPECT_EQ(later.sigma_total, 0.0);
  EXPECT_EQ(later.dissipated, 0.0);
}

TEST(SaturatedTension, WorkToBreakIsTheAreaUnderTheEnvelope) {
  // E eps_0 eps_f / 2 = 30e9 * 1e-4 * 2e-3 / 2 = 3000 J/m^3 for the unit link
  const LinkResponse r = run_path({1e-4, 3e-4, 1e-3, 2.5e-3});
  EXPECT_TRUE(r.broken);
  double sum = 0;
  LinkHistory h;
  for (double eps : {1e-4, 3e-4, 1e-3, 2.5e-3}) {
    const LinkResponse s = saturated_link(r30a7(), unit_geometry(), normal_strain(eps), h);
    sum += s.dissipated;
    h = s.history;
  }
  expect_rel(sum, 3000.0);
}

// ---------------------------------------------------------------- water (eq. 25-27)

TEST(SaturatedWater, ConsolidationPointAndLambda) {
  const LinkParams p = r30a7();
  expect_rel(consolidation_strain(p, 0), 0.02);
  expect_rel(consolidation_strain(p, 0.44), 0.01208);  // 0.002 + 0.018 * 0.56
  expect_rel(consolidation_strain(p, 1), 0.002);
  expect_rel(sliding_coefficient(p, 0), 5);
  expect_rel(sliding_coefficient(p, 0.44), 3.24);  // 4 * 0.56 + 1
  expect_rel(sliding_coefficient(p, 1), 1);
}

TEST(SaturatedWater, EosHandValues) {
  const LinkParams p = r30a7();
  // rho C^2 = 1000 * 1483^2 = 2.199289e9 Pa
  // eta = 0.01: 2.199289e7 * (1 - 0.0014) / (1 - 0.0175)^2 = 22.75143246 MPa
  expect_rel(water_pressure(p, 0.01), 22751432.46);
  // eta = 0.05: 1.0996445e8 * 0.993 / 0.9125^2 = 131.1401900 MPa
  expect_rel(water_pressure(p, 0.05), 131140190.0);
  EXPECT_EQ(water_pressure(p, 0), 0.0);
  EXPECT_THROW(water_pressure(p, 0.6), NumericalError);  // s eta = 1.05: past the pole
}

TEST(SaturatedWater, TotalStressOfAWetLink) {
  // S_r = 0.44 at e = 0.02: eta = 3 (0.02 - 0.01208) = 0.02376, p_w = 56.69828954 MPa,
  // phi = 0.12 - 0.06 = 0.06, total = 448.8 + 3 * 0.06 * 56.698 = 459.0056921 MPa
  const LinkResponse r = compressed(0.02, 0.44);
  expect_rel(r.water_pressure, 56698289.54);
  expect_rel(-r.sigma_total, 459005692.1);
}

TEST(SaturatedWater, NoWaterWhenDryOrBeforeConsolidation) {
  EXPECT_EQ(compressed(0.035, 0).water_pressure, 0.0);     // dry, even far past e_pl
  EXPECT_EQ(compressed(0.012, 0.44).water_pressure, 0.0);  // just before e_plC = 0.01208
  EXPECT_GT(compressed(0.0121, 0.44).water_pressure, 0.0);
  EXPECT_EQ(compressed(-5e-5, 1.0).water_pressure, 0.0);  // tension: no water term
  // pores closed (phi_i + 3 eps_n <= 0 at e >= 0.04): no pore water term left
  EXPECT_EQ(compressed(0.045, 1.0).water_pressure, 0.0);
  EXPECT_EQ(compressed(0.045, 1.0).sigma_total, compressed(0.045, 1.0).sigma_n);
  // water is elastic: unloading below e_plC removes it, the skeleton keeps its history
  const LinkResponse r = run_path({-0.03, -0.005}, 0.44);
  EXPECT_EQ(r.water_pressure, 0.0);
}

TEST(SaturatedWater, TotalCompressiveStressGrowsWithSaturation) {
  // at equal strain past the consolidation point of the wetter links, strictly
  for (double e : {0.015, 0.02, 0.03, 0.038}) {
    double last = -1;
    for (double sr : {0.0, 0.44, 0.78, 0.93, 1.0}) {
      const double s = -compressed(e, sr).sigma_total;
      EXPECT_GT(s, last) << "e " << e << " S_r " << sr;
      last = s;
    }
  }
}

// ---------------------------------------------------------------- shear (eq. 24, 28)

namespace {
/// eq. 24 written over a common denominator, as an independent evaluation:
/// C_0 [(1 - w)(t + B) + lambda t] / (t + B), B = (lambda + 1 - w) F_t, closed below -(1-w) F_t.
double cap_reference(double lambda, double omega, double s_eff) {
  const double C0 = 4e6, Ft = 3e6, t = s_eff * std::tan(0.8);
  const double B = (lambda + 1 - omega) * Ft;
  if (t <= -(1 - omega) * Ft) return 0;
  return C0 * ((1 - omega) * (t + B) + lambda * t) / (t + B);
}
}  // namespace

TEST(SaturatedShear, CapAgainstIndependentEvaluation) {
  // hand values (omega = 0, tan 0.8 = 1.029638557): lambda = 5, s = 10 MPa: 11.27752705 MPa
  expect_rel(compressed(10e6 / 30e9).shear_cap, 11277527.05);
  expect_rel(shear_cap(4e6, 5, 0, 3e6, 200e6 * std::tan(0.8)), 22392338.32);
  // eq. 28 at every state (lambda_gate = 0); the gated default is tested below
  LinkParams ungated = r30a7();
  ungated.lambda_gate = 0;
  for (double sr : {0.0, 0.44, 0.78, 1.0}) {
    const double lambda = sliding_coefficient(r30a7(), sr);
    for (double e : {-2e-5, 0.0, 1e-4, 1e-3, 5e-3, 0.01, 0.02, 0.03}) {
      const LinkResponse r = compressed(e, sr, ungated);
      expect_rel(r.shear_cap, cap_reference(lambda, 0, -r.sigma_n), 1e-12);
    }
    // with damage (kappa = 5e-4, then compressed): the cap shrinks
    const LinkResponse d = run_path({5e-4, -1e-3}, sr, ungated);
    expect_rel(d.shear_cap, cap_reference(lambda, d.damage, 30e6), 1e-12);
    EXPECT_LT(d.shear_cap, compressed(1e-3, sr, ungated).shear_cap);
  }
  // lambda(0.44) = 3.24, s = 50 MPa: 14.3923014 MPa; saturated, 200 MPa: 7.886753838 MPa
  expect_rel(compressed(0.0011, 0.44, ungated).shear_cap, cap_reference(3.24, 0, 33e6), 1e-12);
  expect_rel(shear_cap(4e6, 3.24, 0, 3e6, 50e6 * std::tan(0.8)), 14392301.4);
  expect_rel(shear_cap(4e6, 1, 0, 3e6, 200e6 * std::tan(0.8)), 7886753.838);
}

TEST(SaturatedShear, WaterLowersTheCapOnlyOnceConsolidated) {
  // lambda_gate = 1 (default): a wet link keeps lambda_0 until its largest compaction reaches
  // e_plC (eq. 25), then uses lambda(S_r) (eq. 28), also when it unloads afterwards.
  const LinkParams p = r30a7();
  ASSERT_EQ(p.lambda_gate, 1);
  for (double sr : {0.44, 0.78, 1.0}) {
    const double e_plC = consolidation_strain(p, sr);  // 0.01208, 0.00596, 0.002
    const double lambda = sliding_coefficient(p, sr);
    // before consolidation: the dry cap, whatever S_r
    const LinkResponse before = compressed(0.9 * e_plC, sr);
    expect_rel(before.shear_cap, cap_reference(5, 0, -before.sigma_n), 1e-12);
    expect_rel(before.shear_cap, compressed(0.9 * e_plC, 0).shear_cap, 1e-12);
    // at and past it: the wet cap, lower than the dry one at the same skeleton stress
    const LinkResponse after = compressed(1.1 * e_plC, sr);
    expect_rel(after.shear_cap, cap_reference(lambda, 0, -after.sigma_n), 1e-12);
    EXPECT_LT(after.shear_cap, cap_reference(5, 0, -after.sigma_n));
    // unloaded below e_plC afterwards: still wet (history), on the unloading line's stress
    const LinkResponse unloaded = run_path({-1.1 * e_plC, -e_plC + 0.5 * (e_plC - 0.002)}, sr);
    ASSERT_GT(-unloaded.sigma_n, 0.0);
    expect_rel(unloaded.shear_cap, cap_reference(lambda, 0, -unloaded.sigma_n), 1e-12);
  }
  // a dry link: lambda_0 on both sides of e_pl, so the gate changes nothing
  for (double e : {0.5 * p.eps_pl, 1.5 * p.eps_pl}) {
    const LinkResponse r = compressed(e, 0);
    expect_rel(r.shear_cap, cap_reference(5, 0, -r.sigma_n), 1e-12);
  }
  // the key is a switch: values other than 0 and 1 are refused
  LinkParams bad = r30a7();
  bad.lambda_gate = 0.5;
  EXPECT_THROW(validate(bad, "test"), InputError);
}

TEST(SaturatedShear, AsymptoteAndTension) {
  // (1 + lambda - omega) C_0 as t -> infinity: at t = 1e15 Pa the gap is lambda C0 B / t ~ 1e-3 Pa
  for (double lambda : {0.0, 1.0, 3.24, 5.0})
    for (double omega : {0.0, 0.3, 0.9})
      EXPECT_NEAR(shear_cap(4e6, lambda, omega, 3e6, 1e15), (1 + lambda - omega) * 4e6, 1.0);
  EXPECT_EQ(shear_cap(4e6, 5, 0, 3e6, 0), 4e6);  // cohesion at zero normal stress
  // in tension the surface closes at t = -(1 - omega) F_t, continuously, and stays closed
  EXPECT_NEAR(shear_cap(4e6, 5, 0.2, 3e6, -2.4e6 * (1 - 1e-9)), 0.0, 1.0);
  EXPECT_EQ(shear_cap(4e6, 5, 0.2, 3e6, -2.4e6), 0.0);
  EXPECT_EQ(shear_cap(4e6, 5, 0.2, 3e6, -1e9), 0.0);
  EXPECT_EQ(shear_cap(4e6, 0, 0, 3e6, -3e6), 0.0);  // lambda = 0: no 0/0
  // through the law: closed at the tensile peak (t = -F_t tan 0.8 < -F_t), open on the secant
  // below it: on any secant, t = -(1 - omega) E eps tan(Phi) reaches -(1 - omega) F_t at
  // eps = eps_0 / tan(Phi) = 0.971e-4, whatever the damage
  EXPECT_EQ(compressed(-1e-4).shear_cap, 0.0);
  EXPECT_EQ(run_path({5e-4, 0.98e-4}).shear_cap, 0.0);
  EXPECT_GT(run_path({5e-4, 0.96e-4}).shear_cap, 0.0);
  const LinkResponse sec = run_path({5e-4, 5e-5});
  EXPECT_GT(sec.shear_cap, 0.0);
  expect_rel(sec.shear_cap, cap_reference(5, sec.damage, -sec.sigma_n), 1e-12);
  // increasing in t
  double last = 0;
  for (double t = -3e6; t < 1e9; t = t < 0 ? t + 1e5 : t * 1.5 + 1e5) {
    const double c = shear_cap(4e6, 5, 0, 3e6, t);
    EXPECT_GE(c, last);
    last = c;
  }
}

TEST(SaturatedShear, RadialReturnOntoTheCap) {
  const LinkParams p = r30a7();
  InteractionStrain k = normal_strain(-1e-3);  // s = 30 MPa, cap = cap_reference(5, 0, 30e6)
  k.eps_s = Vec3(3e-3, 4e-3, 0);               // trial 62.5 MPa, far above the cap
  const LinkResponse r = saturated_link(p, unit_geometry(), k, LinkHistory{});
  const double cap = cap_reference(5, 0, 30e6);
  expect_rel(r.sigma_s.norm(), cap);
  expect_rel(r.sigma_s.x() / r.sigma_s.y(), 0.75);  // direction kept
  expect_rel(r.eps_s.norm(), cap / p.G);
  expect_rel(r.history.plastic_slip, 5e-3 - cap / p.G);
  // dissipation: slip times the mean of trial and cap stresses (unit volume)
  expect_rel(r.dissipated, 0.5 * (62.5e6 + cap) * (5e-3 - cap / p.G));
  // below the cap: elastic, nothing stored as slip
  k.eps_s = Vec3(1e-4, 0, 0);
  const LinkResponse e = saturated_link(p, unit_geometry(), k, LinkHistory{});
  expect_rel(e.sigma_s.x(), 1.25e6);
  EXPECT_EQ(e.history.plastic_slip, 0.0);
  EXPECT_EQ(e.dissipated, 0.0);
}

TEST(SaturatedShear, MomentsAreElasticBeams) {
  const LinkParams p = r30a7();
  const InteractionGeometry g{2e-5, 5e-3, 0.5};
  InteractionStrain k = normal_strain(-1e-4);
  k.theta_b = Vec3(1e-3, -2e-3, 0);
  k.theta_t = 3e-3;
  const LinkResponse r = saturated_link(p, g, k, LinkHistory{});
  // K_b = alpha_b K_s A = alpha_b G A^2 / D0 (eq. 17): 0.190986 * 12.5e9 * 4e-10 / 5e-3
  const double kb = 0.190986 * 12.5e9 * 4e-10 / 5e-3, kt = 0.159155 * 12.5e9 * 4e-10 / 5e-3;
  expect_rel(r.moment_b.x(), kb * 1e-3);
  expect_rel(r.moment_b.y(), -kb * 2e-3);
  expect_rel(r.moment_t, kt * 3e-3);
}

// ---------------------------------------------------------------- residual contact (MODEL.md 8)

TEST(ResidualContact, CompressionOnlyWithWaterAndCoulomb) {
  const LinkParams p = r30a7();
  const InteractionGeometry g{1.0, 1.0, 0.44};
  InteractionStrain k = normal_strain(2e-4);
  k.eps_s = Vec3(1e-4, 0, 0);
  const LinkResponse apart = residual_contact(p, g, k, LinkHistory{});
  EXPECT_EQ(apart.sigma_total, 0.0);
  EXPECT_EQ(apart.sigma_s.norm(), 0.0);
  EXPECT_EQ(apart.eps_s.norm(), 0.0);
  // same compressive envelope as a link of the same S_r, water included
  k.eps_n = -0.02;
  k.eps_s = Vec3(0, 0, 1.0);  // far above the cap
  const LinkResponse r = residual_contact(p, g, k, LinkHistory{});
  expect_rel(-r.sigma_n, 448.8e6);
  expect_rel(-r.sigma_total, 459005692.1);
  expect_rel(r.shear_cap, std::tan(0.8) * 448.8e6);  // Coulomb on the skeleton stress
  expect_rel(r.sigma_s.norm(), r.shear_cap);
  EXPECT_EQ(r.moment_b.norm(), 0.0);
  EXPECT_EQ(r.moment_t, 0.0);
  EXPECT_EQ(r.damage, 0.0);
  EXPECT_FALSE(r.broken);
  // no cohesion: zero normal stress, zero shear (slack under the permanent strain)
  k.eps_n = -0.005;
  const LinkResponse s = residual_contact(p, g, k, r.history);
  EXPECT_EQ(s.sigma_n, 0.0);
  EXPECT_EQ(s.sigma_s.norm(), 0.0);
}
