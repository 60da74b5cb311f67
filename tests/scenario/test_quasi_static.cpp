// The quasi-static machinery of the lab tests: the smooth start of the boundaries, the
// quasi-static measure and its warning, the localisation measure, the campaign's rate check, and
// the equivalence of density scaling with a change of rate.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "campaign/rate_check.hpp"
#include "cli_helpers.hpp"
#include "loading/lab_test.hpp"
#include "run/diagnostics.hpp"
#include "run/history.hpp"
#include "run/run_scenario.hpp"
#include "sample/sample_cache.hpp"
#include "scenario/scenario.hpp"
#include "small_runs.hpp"

namespace fs = std::filesystem;
using namespace satdem;
using satdem::testing::run_small;

namespace {

const std::vector<std::string> kSmall = satdem::testing::small_sample_keys(5);

}  // namespace

TEST(Ramp, FactorIsSmoothFromZeroToOne) {
  const double T = 2e-4;
  EXPECT_EQ(ramp_factor(0.0, T), 0.0);
  EXPECT_NEAR(ramp_factor(0.5 * T, T), 0.5, 1e-15);  // (1 - cos(pi/2)) / 2
  EXPECT_EQ(ramp_factor(T, T), 1.0);
  EXPECT_EQ(ramp_factor(3 * T, T), 1.0);
  EXPECT_EQ(ramp_factor(1.0, 0.0), 1.0);  // no ramp: full speed at once
  // monotone, and its slope vanishes at both ends: f(h) and 1 - f(T - h) are O(h^2)
  double prev = 0;
  for (int k = 1; k <= 100; ++k) {
    const double f = ramp_factor(k * T / 100, T);
    EXPECT_GE(f, prev);
    prev = f;
  }
  // (1 - cos x) / 2 = x^2 / 4 - x^4 / 48 + ...: with x = pi 1e-3 the quartic term is 2e-12
  const double h = 1e-3 * T;
  EXPECT_NEAR(ramp_factor(h, T), 0.25 * std::pow(kPi * 1e-3, 2), 1e-11);
  EXPECT_NEAR(1 - ramp_factor(T - h, T), 0.25 * std::pow(kPi * 1e-3, 2), 1e-11);
}

// Without the ramp, the layers' jump to full speed launches a compression wave: the layer stress
// right after the start is the wave's rho c v, several times the elastic E eps (the 2.84
// against 0.6 MPa at a strain of 2e-5 on the default sample). With the ramp over four transits
// the stress at strains of 1e-5 to 2e-5 is the elastic one: within 20 % of the secant modulus at
// 4e-5 of the ramped run (elastic, no link damaged yet; the 1e-5 row is a quarter into the ramp,
// where the layers still accelerate and the few spheres next to them carry a little more).
TEST(Ramp, RemovesTheStartingWaveOfTheUniaxialTest) {
  auto curve = [](const std::string& ramp) {
    const auto [summary, h] =
        run_small("uniaxial_tension.toml", "qs_ramp" + ramp,
                  {"test.strain_rate_per_s=5", "test.ramp_transits=" + ramp,
                   "test.max_axial_strain=4e-5", "test.stop_fraction_of_peak=0"},
                  5);
    return std::pair{h.numbers("axial_strain"), h.numbers("stress_z_MPa")};
  };
  const auto [eps4, sig4] = curve("4");
  const auto [eps0, sig0] = curve("0");
  const double E = sig4.back() / eps4.back();
  auto worst = [&](const std::vector<double>& eps, const std::vector<double>& sig) {
    double w = 0;
    for (std::size_t i = 1; i < eps.size(); ++i)
      if (-eps[i] >= 1e-5 && -eps[i] <= 2e-5) w = std::max(w, sig[i] / (E * eps[i]));
    return w;
  };
  EXPECT_GT(worst(eps0, sig0), 2.0);
  EXPECT_LT(worst(eps4, sig4), 1.2);
}

// Density scaling by f = 4 at the rate r is, for a rate-independent law with Cundall damping,
// the same computation as no scaling at the rate 2 r: dt doubles and the masses quadruple
// exactly (powers of two), so each step moves every sphere by the same dt^2 F / m. The stress
// against strain must be bitwise identical, the time twice as long.
TEST(LabTests, DensityScalingIsARateChange) {
  const auto [sa, ha] = run_small("uniaxial_tension.toml", "qs_dens4",
                                  {"time.density_scaling=4", "test.strain_rate_per_s=0.25"}, 5);
  const auto [sb, hb] = run_small("uniaxial_tension.toml", "qs_dens1",
                                  {"time.density_scaling=1", "test.strain_rate_per_s=0.5"}, 5);
  ASSERT_EQ(sa["steps"], sb["steps"]);
  EXPECT_EQ(sa["time_step_s"].get<double>(), 2 * sb["time_step_s"].get<double>());
  for (const char* col :
       {"axial_strain", "stress_z_MPa", "strain_x", "broken_links", "unbalanced_force_ratio"})
    EXPECT_EQ(ha.numbers(col), hb.numbers(col)) << col;
  EXPECT_EQ(sa["tensile_strength_MPa"], sb["tensile_strength_MPa"]);
  EXPECT_EQ(sa["quasi_static"]["unbalanced_force_ratio_median"],
            sb["quasi_static"]["unbalanced_force_ratio_median"]);
}

// The quasi-static measure follows the rate (the net force on the spheres is their inertia), and
// satdem run warns when it is far above the accepted value.
TEST(LabTests, QuasiStaticMeasureAndWarning) {
  // 0.125 /s: twice the shipped rate and still quasi-static (docs/CALIBRATION.md, "Rates": a
  // median ratio of 0.0037 on the default sample; this smaller sample's shorter transit gives less)
  const auto [slow, hs] =
      run_small("uniaxial_tension.toml", "qs_slow", {"test.strain_rate_per_s=0.125"}, 5);
  const auto [fast, hf] =
      run_small("uniaxial_tension.toml", "qs_fast", {"test.strain_rate_per_s=4"}, 5);
  const double m_slow = slow["quasi_static"]["unbalanced_force_ratio_median"].get<double>();
  const double m_fast = fast["quasi_static"]["unbalanced_force_ratio_median"].get<double>();
  EXPECT_TRUE(slow["quasi_static"]["quasi_static"].get<bool>()) << m_slow;
  EXPECT_FALSE(fast["quasi_static"]["quasi_static"].get<bool>()) << m_fast;
  // 32 times the rate: the ratio grows roughly in proportion (well over 10 times)
  EXPECT_GT(m_fast, 10 * m_slow);
  EXPECT_GT(slow["quasi_static"]["loading_time_in_wave_transits"].get<double>(),
            10 * fast["quasi_static"]["loading_time_in_wave_transits"].get<double>());

  const fs::path out = satdem::testing::fresh_dir("qs_warn");
  std::string args =
      "run " + (fs::path(SATDEM_SOURCE_DIR) / "scenarios" / "uniaxial_tension.toml").string() +
      " --out " + out.string() + " --quiet --set test.strain_rate_per_s=4";
  for (const auto& k : kSmall) args += " --set '" + k + "'";
  const auto r = satdem::testing::run_satdem(args);
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("warning"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("far from quasi-static"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("test.strain_rate_per_s"), std::string::npos) << r.output;
  args = "run " + (fs::path(SATDEM_SOURCE_DIR) / "scenarios" / "uniaxial_tension.toml").string() +
         " --out " + (out / "slow").string() + " --quiet --set test.strain_rate_per_s=0.125";
  for (const auto& k : kSmall) args += " --set '" + k + "'";
  const auto q = satdem::testing::run_satdem(args);
  EXPECT_EQ(q.output.find("quasi-static"), std::string::npos) << q.output;
}

// A column of spheres 1 mm apart, each linked to its neighbours: break the links around one
// height and the measure must find that band, with every broken link in it; spread the broken
// links evenly and the share falls to the band's share of the length.
TEST(Diagnostics, LocalisationFindsTheBrokenBand) {
  const std::size_t n = 100;
  Particles P;
  P.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    P.position[i] = P.initial_position[i] = Vec3(0, 0, 0.0005 + 0.001 * double(i));
    P.radius[i] = 0.0005;
  }
  Interactions L;
  L.resize(n - 1);
  for (std::size_t k = 0; k + 1 < n; ++k) {
    L.pair[k] = {static_cast<Index>(k), static_cast<Index>(k + 1)};
    L.state[k] = kActive;
  }
  const std::vector<double> initial = intact_links_per_sphere(L, n);
  EXPECT_EQ(initial.front(), 1.0);
  EXPECT_EQ(initial[50], 2.0);
  // the link between spheres 59 and 60 broken (removed from the list, as the engine does)
  Interactions cracked = L;
  std::vector<std::uint8_t> keep(n - 1, 1);
  keep[59] = 0;
  cracked.compact(keep);
  DamageLocalisation d = damage_localisation(P, cracked, initial, 2, 0.0, 0.1);
  EXPECT_DOUBLE_EQ(d.band_thickness, 0.002);  // two mean diameters
  EXPECT_DOUBLE_EQ(d.broken_links, 1.0);
  EXPECT_DOUBLE_EQ(d.share, 1.0);
  EXPECT_LE(d.band_low, 0.0595 + 1e-12);  // the band holds spheres 59 and 60
  EXPECT_GT(d.band_low + d.band_thickness, 0.0605);
  EXPECT_DOUBLE_EQ(d.uniform_share, 0.02);
  EXPECT_DOUBLE_EQ(d.broken_profile[5], 0.5);  // sphere 59 (59.5 mm) in the tenth 50-60 mm,
  EXPECT_DOUBLE_EQ(d.broken_profile[6], 0.5);  // sphere 60 (60.5 mm) in the next
  // every tenth link broken: a band of 2 mm holds at most 2 of the 10 broken links' 20 ends
  std::vector<std::uint8_t> every(n - 1, 1);
  for (std::size_t k = 4; k < n - 1; k += 10) every[k] = 0;
  Interactions spread = L;
  spread.compact(every);
  d = damage_localisation(P, spread, initial, 2, 0.0, 0.1);
  EXPECT_DOUBLE_EQ(d.broken_links, 10.0);
  EXPECT_DOUBLE_EQ(d.share, 0.1);
}

TEST(Diagnostics, MedianOfAWindow) {
  const std::vector<double> v = {5, 1, 4, 2, 3, 100};
  EXPECT_EQ(median_of(v, 0, 5), 3.0);
  EXPECT_EQ(median_of(v, 1, 5), 2.5);
  EXPECT_EQ(median_of(v, 4, 4), 0.0);
  EXPECT_EQ(median_of(v, 5, 99), 100.0);
}

// The rate check's curve measures on curves whose answer is known.
TEST(RateCheck, StrainAtAFractionOfThePeakAndCurveGap) {
  std::vector<double> x, y, y2;
  for (int i = 0; i <= 200; ++i) {
    const double e = 1e-5 * i;
    x.push_back(e);
    y.push_back(std::min(e, 1e-3) * 3e4 -
                (e > 1.5e-3 ? (e - 1.5e-3) * 1e4 : 0));  // rise, flat top, fall
    y2.push_back(1.005 * y.back());
  }
  EXPECT_NEAR(strain_at_fraction_of_peak(x, y, 0.99), 0.99e-3, 1e-12);
  EXPECT_NEAR(strain_at_peak(x, y), 1e-3, 1e-12);  // the first of the equal maxima
  EXPECT_NEAR(curve_gap(x, y, x, y2), 0.005, 1e-12);
  EXPECT_NEAR(curve_gap(x, y, x, y), 0.0, 1e-15);
}

// rate_check() on two hand-written runs: a curve with a peak has its strain at 99 % of the peak
// judged; the same rise into a plateau has it shown only, and the curves' gap judges the shape.
TEST(RateCheck, APlateauIsJudgedByItsShapeNotByItsPeakStrain) {
  auto write_run = [](const std::string& name, double top_end, double scale) {
    const fs::path dir = satdem::testing::fresh_dir("ratecheck_" + name);
    fs::create_directories(dir);
    History h;
    const std::string phase = "uniaxial_compression";
    const Observation o;
    for (int i = 0; i <= 400; ++i) {
      const double e = 1e-5 * i;  // rise to 30 MPa at 1e-3, flat to top_end, then a fall
      const double s = e <= 1e-3
                           ? 3e4 * e
                           : (e <= top_end ? 30 + 1e2 * (e - 1e-3)
                                           : 30 + 1e2 * (top_end - 1e-3) - 1e4 * (e - top_end));
      Measures m;
      m.axial_strain = m.strain[2] = e;
      m.stress[2] = 1e6 * scale * s;
      h.append({i, 0.0, &phase, &m, &o});
    }
    std::ofstream(dir / "history.csv") << h.csv();
    std::ofstream(dir / "summary.json") << "{\"compressive_strength_MPa\": " << scale * 30 << "}";
    return dir;
  };
  const RateCheck peaked = rate_check("uniaxial_compression", write_run("peak_a", 1.05e-3, 1.0),
                                      write_run("peak_b", 1.05e-3, 0.998));
  const RateCheck flat = rate_check("uniaxial_compression", write_run("flat_a", 3e-3, 1.0),
                                    write_run("flat_b", 3e-3, 0.998));
  auto row = [](const RateCheck& c, const std::string& start) {
    for (const auto& r : c.rows)
      if (r.quantity.rfind(start, 0) == 0) return r;
    return RateCheckRow{};
  };
  EXPECT_TRUE(row(peaked, "strain where the curve first reaches 99 %").judged);
  EXPECT_FALSE(row(flat, "strain where the curve first reaches 99 %").judged);
  EXPECT_FALSE(row(flat, "strain at the peak").judged);
  EXPECT_NEAR(row(flat, "curve").change, 0.002, 1e-9);  // the 0.2 % lower copy
  EXPECT_TRUE(row(flat, "curve").pass);
  EXPECT_NEAR(row(flat, "f_c").change, -0.002, 1e-12);
}
