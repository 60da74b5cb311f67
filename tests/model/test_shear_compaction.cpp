// The shear-enhanced compaction of the saturated link law (link.shear_compaction, docs/MODEL.md
// "Shear-enhanced compaction") and its drive, the equivalent deviatoric strain of a deformation
// gradient. Hand values use the R30A7 preset (E = 30 GPa, e_el = 2e-3, e_pl = 2e-2, k_p = 2,
// k_h = 1). The law is closed-form double arithmetic, so hand values agree to ~1e-15 relative;
// 1e-9 relative absorbs the rounding of the literals written here.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <utility>
#include <vector>

#include "model/compression.hpp"
#include "model/distortion.hpp"
#include "model/saturated_law.hpp"

using namespace satdem;
using namespace satdem::model;

namespace {

constexpr double kRel = 1e-9;

/// The law at a normal strain, on a unit link, with a history and a distortion of the pair.
LinkResponse at(const LinkParams& p, double eps_n, const LinkHistory& h, double distortion,
                double saturation = 0) {
  InteractionStrain k;
  k.eps_n = eps_n;
  k.distortion = distortion;
  return saturated_link(p, InteractionGeometry{1.0, 1.0, saturation}, k, h);
}

LinkParams with_beta(double beta) {
  LinkParams p = r30a7();
  p.shear_compaction = beta;
  return p;
}

/// A link taken along monotonic compaction to e (its history as the law leaves it).
LinkHistory compacted_to(const LinkParams& p, double e) { return at(p, -e, {}, 0).history; }

}  // namespace

TEST(Distortion, ZeroForRotationsAndIsotropicStretches) {
  const Mat3 R = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  EXPECT_NEAR(equivalent_deviatoric_strain(R), 0.0, 1e-15);
  EXPECT_NEAR(equivalent_deviatoric_strain(0.97 * R), 0.0, 1e-15);
  EXPECT_NEAR(equivalent_deviatoric_strain(1.02 * Mat3::Identity()), 0.0, 1e-15);
}

TEST(Distortion, SmallShearAndIsochoricStretchGiveTheirEquivalentStrain) {
  // E carries second-order terms (gamma^2 / 2 on the diagonal for the shear, e^2 for the
  // stretch), relative O(gamma) = 1e-4 against the first-order value: 1e-3 relative covers them
  const double g = 1e-4;
  Mat3 shear = Mat3::Identity();
  shear(0, 1) = g;  // engineering shear strain g
  EXPECT_NEAR(equivalent_deviatoric_strain(shear), g / std::sqrt(3.0), 1e-3 * g);
  const double e = 1e-4;
  const Mat3 axial = Vec3(1 + e, 1 / std::sqrt(1 + e), 1 / std::sqrt(1 + e)).asDiagonal();
  EXPECT_NEAR(equivalent_deviatoric_strain(axial), e, 1e-3 * e);
  // the same after a rigid rotation of the deformed state (F -> R F)
  const Mat3 R = Eigen::AngleAxisd(0.3, Vec3::UnitZ()).toRotationMatrix();
  EXPECT_NEAR(equivalent_deviatoric_strain(R * axial), equivalent_deviatoric_strain(axial), 1e-15);
}

// The best fit of a neighbourhood (fit_moment with add_fit_entries): for positions moved by one
// homogeneous gradient F (any rotation, stretch and shear), A M^-1 is F itself whatever the pairs'
// weights, and M is the weighted second moment of the initial pair vectors. Sums of a dozen
// products of numbers of order 1e-3: 1e-12 relative to |F| is far above their rounding.
TEST(Distortion, BestFitOfAHomogeneousDeformationIsItsGradient) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1e-3, 1e-3), w(0.5, 2.0);
  std::vector<Vec3> X(13);
  for (Vec3& x : X) x = Vec3(u(rng), u(rng), u(rng));
  std::vector<std::pair<Index, double>> pairs;
  for (Index j = 1; j < 13; ++j) pairs.push_back({j, w(rng)});
  std::vector<FitEntry> entries;
  const Mat3 M = add_fit_entries(0, pairs, X, entries);
  ASSERT_EQ(entries.size(), pairs.size());
  Mat3 expect_m = Mat3::Zero();
  for (const auto& [j, wj] : pairs)
    expect_m += wj * (X[static_cast<std::size_t>(j)] - X[0]) *
                (X[static_cast<std::size_t>(j)] - X[0]).transpose();
  EXPECT_LT((M - expect_m).norm(), 1e-12 * expect_m.norm());
  Mat3 F;
  F << 0.97, 0.02, -0.01, 0.015, 1.01, 0.03, -0.02, 0.005, 0.99;
  const Vec3 shift(0.3, -0.2, 0.1);  // a rigid translation changes nothing
  std::vector<Vec3> x(X.size());
  for (std::size_t k = 0; k < X.size(); ++k) x[k] = shift + F * X[k];
  const Mat3 A = fit_moment(entries, x, x[0]);
  EXPECT_LT((A * M.inverse() - F).norm(), 1e-12 * F.norm());
  // and the drive of the shear-enhanced compaction on it is F's own
  EXPECT_NEAR(equivalent_deviatoric_strain(A * M.inverse()), equivalent_deviatoric_strain(F),
              1e-12);
}

TEST(ShearCompaction, ZeroBetaIsThePrintedLawToTheBit) {
  // with beta = 0 a distortion changes nothing: every output equals the one without it
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> eps(-0.04, 0.003), d(0, 0.05);
  const LinkParams p = r30a7();
  for (int trial = 0; trial < 500; ++trial) {
    LinkHistory h;
    h.kappa = std::max(0.0, eps(rng)) * 0.5;
    h.max_compaction = std::max(0.0, -eps(rng));
    const double e = eps(rng), sr = trial % 3 == 0 ? 0.0 : 0.5;
    const LinkResponse a = at(p, e, h, 0, sr), b = at(p, e, h, d(rng), sr);
    ASSERT_EQ(a.sigma_total, b.sigma_total);
    ASSERT_EQ(a.sigma_n, b.sigma_n);
    ASSERT_EQ(a.dissipated, b.dissipated);
    ASSERT_EQ(a.history.max_compaction, b.history.max_compaction);
    ASSERT_EQ(b.history.shear_compaction, 0.0);
  }
}

TEST(ShearCompaction, OnlyPastTheElasticLimitStressAndOnTheGrowthOfTheDistortion) {
  const LinkParams p = with_beta(0.5);
  // below s_el = E e_el = 60 MPa: no compaction, however large the distortion
  const LinkResponse low = at(p, -1e-3, compacted_to(p, 1e-3), 0.01);
  EXPECT_EQ(low.history.shear_compaction, 0.0);
  EXPECT_EQ(low.history.distortion_max, 0.01);  // the ratchet still moves
  // consolidated (e = 0.025 > e_pl): beta times the distortion's growth, room 1 at e_c = 0
  LinkHistory h = compacted_to(p, 0.025);
  const LinkResponse first = at(p, -0.025, h, 0.004);
  EXPECT_NEAR(first.history.shear_compaction, 0.5 * 0.004, kRel * 0.002);
  // the same distortion again, or a smaller one: no more compaction
  const LinkResponse again = at(p, -0.025, first.history, 0.004);
  EXPECT_EQ(again.history.shear_compaction, first.history.shear_compaction);
  const LinkResponse smaller = at(p, -0.025, first.history, 0.001);
  EXPECT_EQ(smaller.history.shear_compaction, first.history.shear_compaction);
  EXPECT_EQ(smaller.history.distortion_max, 0.004);
  // a larger one: its growth, times the room left 1 - e_c / e_c,max
  const LinkResponse more = at(p, -0.025, first.history, 0.006);
  const double room = 1 - 0.002 / p.shear_compaction_max;
  EXPECT_NEAR(more.history.shear_compaction, 0.002 + 0.5 * 0.002 * room, kRel * 0.003);
}

TEST(ShearCompaction, TheCompactionIsBoundedByItsMaximum) {
  const LinkParams p = with_beta(10);
  LinkHistory h = compacted_to(p, 0.06);
  double d = 0;
  for (int i = 0; i < 2000; ++i) {  // e_c approaches e_c,max from below and never passes it
    d += 1e-3;
    h = at(p, -0.06, h, d).history;
    ASSERT_LE(h.shear_compaction, p.shear_compaction_max);
  }
  EXPECT_GT(h.shear_compaction, 0.99 * p.shear_compaction_max);
}

TEST(ShearCompaction, TheStressRelaxesAlongTheUnloadingLine) {
  // a consolidated dry link (k_h = 1: unloading modulus E) at e = 0.03 with e_c = 1e-3 carries
  // the envelope stress at its largest compaction less E e_c, to the bit of the formula
  const LinkParams p = with_beta(0.5);
  LinkHistory h = compacted_to(p, 0.03);
  h.shear_compaction = 1e-3;
  const LinkResponse r = at(p, -0.03, h, 0);
  const CompressionEnvelope c = compression_envelope(p, 0);
  const double expected = envelope_stress(c, 0.03) - unloading_modulus(c, 0.03) * 1e-3;
  EXPECT_NEAR(-r.sigma_n, expected, kRel * expected);
  EXPECT_EQ(r.history.max_compaction, 0.03);
}

TEST(ShearCompaction, TensionIsStillMeasuredFromTheInitialLength) {
  const LinkParams p = with_beta(0.5);
  LinkHistory h = compacted_to(p, 0.03);
  h.shear_compaction = 0.01;
  // shorter than D0 but longer than D0 exp(-e_c) and past the permanent strain: no stress
  const LinkResponse slack = at(p, -0.002, h, 0);
  EXPECT_EQ(slack.sigma_n, 0.0);
  EXPECT_EQ(slack.history.kappa, 0.0);
  // longer than D0: the printed tensile law of eps_n itself (elastic below eps_0)
  const LinkResponse pulled = at(p, 5e-5, h, 0);
  EXPECT_NEAR(pulled.sigma_n, p.E * 5e-5, kRel * p.E * 5e-5);
}

TEST(ShearCompaction, TheStressThatWorksThroughItIsDissipated) {
  // dissipated by the evaluation = s de_c V on top of what the same evaluation dissipates
  // without the compaction (no change of e_max here, so only the new term differs)
  const LinkParams p = with_beta(0.5), off = r30a7();
  const LinkHistory h = compacted_to(p, 0.025);
  const LinkResponse on = at(p, -0.025, h, 0.004), none = at(off, -0.025, h, 0.004);
  const double s = -none.sigma_n, de = on.history.shear_compaction;
  EXPECT_GT(de, 0.0);
  EXPECT_NEAR(on.dissipated - none.dissipated, s * de, kRel * s * de);
  EXPECT_NEAR(on.dissipated_compaction - none.dissipated_compaction, s * de, kRel * s * de);
}
