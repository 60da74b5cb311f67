#include "run/summary.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>

#include "core/reduce.hpp"
#include "engine/law_table.hpp"
#include "run/diagnostics.hpp"

namespace satdem {

namespace {

/// damage_localisation()'s per-sphere values of the spheres this rank owns (any order).
SphereDamage owned_damage(const Simulation& sim, int axis) {
  const auto& P = sim.particles;
  const std::size_t n = P.size();
  std::vector<double> intact(n, 0.0), omega(n, 0.0);
  for (std::size_t k = 0; k < sim.links.size(); ++k) {
    if (!(sim.links.state[k] & kActive)) continue;
    for (Index i : sim.links.pair[k]) {
      intact[static_cast<std::size_t>(i)] += 1;
      omega[static_cast<std::size_t>(i)] += sim.links.damage[k];
    }
  }
  SphereDamage d;
  for (std::size_t i = 0; i < n; ++i) {
    if (!sim.owns(i)) continue;
    d.radius.push_back(P.radius[i]);
    d.z0.push_back(P.initial_position[i][axis]);
    d.intact.push_back(intact[i]);
    d.omega.push_back(omega[i]);
    d.initial.push_back(P.initial_links[i]);
  }
  return d;
}

/// Quasi-static: the median unbalanced-force ratio over the loading (quasi_static_summary()). At
/// or below it, halving the loading rate moved every judged value of the campaign's tests by less
/// than 1 % (docs/CALIBRATION.md, "Rates"); `satdem run` warns above kQuasiStaticWarning.
constexpr double kQuasiStaticLimit = 0.01;
constexpr double kQuasiStaticWarning = 3 * kQuasiStaticLimit;
/// History rows of the loading the warning waits for before it judges.
constexpr std::size_t kQuasiStaticWarningRows = 20;

/// Least-squares slope of y against x over the rows where lo <= y <= hi.
double slope(const std::vector<double>& x, const std::vector<double>& y, double lo, double hi) {
  double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (y[i] < lo || y[i] > hi) continue;
    n += 1, sx += x[i], sy += y[i], sxx += x[i] * x[i], sxy += x[i] * y[i];
  }
  const double var = sxx - sx * sx / n;
  return (n >= 3 && var > 0) ? (sxy - sx * sy / n) / var : std::nan("");
}

nlohmann::json finite_or_null(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
}

/// The history rows of the loading that the quasi-static measure judges: after the ramp, up to
/// the row of the largest axial stress (the peak) for the uniaxial and triaxial tests, to the end
/// for the hydrostatic and oedometric ones. Rows are at steps 0, every, 2 every, ...
std::size_t first_loading_row(const Scenario& s, const LabTest& test, double dt) {
  // row 0 is the state before any loading; row k is at step k every
  const double ramp_steps = test.ramp_time() / dt;
  return std::max<std::size_t>(
      1, static_cast<std::size_t>(std::ceil(ramp_steps / double(s.history_every))));
}

std::pair<std::size_t, std::size_t> loading_rows(const Scenario& s, const LabTest& test,
                                                 const RunState& st, double dt) {
  const std::size_t rows = st.h_stress.size();
  const std::size_t first = first_loading_row(s, test, dt);
  std::size_t last = rows;
  const TestTypeInfo& type = test_type_info(s.test.type);
  if (type.to_peak) {
    const double sign = type.tension ? -1.0 : 1.0;
    std::size_t peak = 0;
    for (std::size_t i = 0; i < rows; ++i)
      if (sign * st.h_stress[i] > sign * st.h_stress[peak]) peak = i;
    last = std::min(rows, peak + 1);
  }
  return {std::min(first, last), last};
}

/// summary.json's "quasi_static": how far the loading was from static (docs/OUTPUTS.md). The
/// judged measure is the median unbalanced-force ratio over the loading rows; the rate study of
/// docs/CALIBRATION.md found that halving the rate changes every judged value by less than 1 %
/// where it is at most kQuasiStaticLimit.
nlohmann::json quasi_static_summary(const Scenario& s, const Simulation& sim, const LabTest& test,
                                    const RunState& st) {
  const auto [first, last] = loading_rows(s, test, st, sim.settings.dt);
  const double median = median_of(st.h_unbalanced, first, last);
  double peak_unbalanced = 0;
  for (std::size_t i = first; i < last && i < st.h_unbalanced.size(); ++i)
    peak_unbalanced = std::max(peak_unbalanced, st.h_unbalanced[i]);
  // inertial number I = rate d sqrt(rho / p), p the largest mean stress magnitude of the loading
  double p = 0;
  for (std::size_t i = 0; i < last && i < st.h_stress.size(); ++i)
    p = std::max(p, std::abs(st.h_stress[i]) / 3);
  if (test.uses_walls()) p = std::max(p, st.max_mean);
  // the spheres' mean diameter and their mass (exact sums over the owned spheres and the ranks)
  const auto& P = sim.particles;
  const std::array<double, 3> sums =
      sim.global_values(exact_sums<3>(P.size(), [&](std::size_t i, std::array<double, 3>& t) {
        if (sim.owns(i)) t = {2 * P.radius[i], P.mass[i], 1.0};
      }));
  const double diameter = sums[0] / std::max(1.0, sums[2]), mass = sums[1];
  const auto& l0 = test.state().length0;
  const double bulk_density = mass / (l0[0] * l0[1] * l0[2]);
  const double inertial = p > 0 ? s.test.strain_rate * diameter * std::sqrt(bulk_density / p) : 0.0;
  const double loading_time =
      double(last > 0 ? last - 1 : 0) * double(s.history_every) * sim.settings.dt;
  nlohmann::json q;
  q["unbalanced_force_ratio_median"] = median;
  q["unbalanced_force_ratio_max"] = peak_unbalanced;
  q["accepted_median"] = kQuasiStaticLimit;
  q["quasi_static"] = last > first && median <= kQuasiStaticLimit;
  q["loading_rows"] = last - first;
  q["inertial_number"] = inertial;
  q["loading_time_in_wave_transits"] =
      test.wave_transit_time() > 0 ? loading_time / test.wave_transit_time() : 0.0;
  return q;
}

}  // namespace

/// Once, when the loading has kQuasiStaticWarningRows history rows past the ramp: a warning on
/// stderr if their median unbalanced-force ratio is above kQuasiStaticWarning (a rate set too
/// fast by mistake), with the rate that would bring it to the accepted value.
void warn_if_not_quasi_static(const Scenario& s, const Simulation& sim, const LabTest& test,
                              const RunState& st) {
  if (!test_type_info(s.test.type).loading) return;
  const std::size_t first = first_loading_row(s, test, sim.settings.dt);
  const std::size_t rows = st.h_unbalanced.size();
  if (rows != first + kQuasiStaticWarningRows) return;
  const double median = median_of(st.h_unbalanced, first, rows);
  if (!(median > kQuasiStaticWarning)) return;
  fmt::print(stderr,
             "satdem: warning: step {}: the loading is far from quasi-static: the median "
             "unbalanced-force ratio of "
             "the first {} history rows of the loading is {:.3g} (quasi-static: at most {:g}); "
             "results will depend "
             "on the rate. Lower test.strain_rate_per_s (now {:g}) to about {:.3g}\n",
             sim.step_count, kQuasiStaticWarningRows, median, kQuasiStaticLimit, s.test.strain_rate,
             s.test.strain_rate * kQuasiStaticLimit / median);
}

/// summary.json: the part written before the loop plus the end of the run.
ImpactEnergies impact_energies(const Simulation& sim, const LabTest& test, double spheres_kinetic) {
  ImpactEnergies e;
  const Projectile& pr = sim.projectile;
  const double v0 = test.impact().striking_speed;
  e.initial = 0.5 * pr.mass * v0 * v0;
  e.stored = sim.stored_energy();
  e.accounted = pr.kinetic_energy() + spheres_kinetic + e.stored + pr.contact_energy +
                pr.friction_dissipated + sim.dissipation.total();
  e.balance_error = sim.settings.damping > 0 || !(e.initial > 0)
                        ? std::nan("")
                        : (e.initial - e.accounted) / e.initial;
  return e;
}

namespace {

/// The impact test's results (summary.json): the projectile's striking and residual velocities,
/// the nose's depth, perforation (the tip past the rear face; residual velocity: the speed at the
/// end of a perforating run, 0 otherwise), the craters on the two faces, the ejected mass, the
/// energies. A crater: the spheres of the face's layer (initial centre within 2 r_max of the face)
/// that lost at least half their links or were ejected; its diameter is that of the disc with their
/// share of the face's area. Ejected: a sphere with no intact link left whose centre lies outside
/// the target's box by more than its radius.
void impact_summary(nlohmann::json& summary, const Simulation& sim, const LabTest& test) {
  const ImpactTrack& track = test.impact();
  const Projectile& pr = sim.projectile;
  const auto& P = sim.particles;
  const std::size_t n = P.size();
  const std::vector<double> intact = intact_links_per_sphere(sim.links, n);
  const Vec3& lo = test.box_lo();
  const Vec3& hi = test.box_hi();
  // over the owned spheres of every rank (on one rank, every sphere): the largest radius, the
  // ejected mass as an exact sum, the counts
  double r_max = 0;
  for (double r : P.radius) r_max = std::max(r_max, r);
  if (sim.decomposed()) r_max = sim.part().comm->max(r_max);
  ExactSum ejected_sum;
  std::int64_t ejected = 0;
  std::array<std::int64_t, 2> layer{0, 0}, cratered{0, 0};  // front, rear
  for (std::size_t i = 0; i < n; ++i) {
    if (!sim.owns(i)) continue;
    const double initial = P.initial_links[i];
    const Vec3& x = P.position[i];
    const double R = P.radius[i];
    bool out = false;
    for (int a = 0; a < 3; ++a) out = out || x[a] < lo[a] - R || x[a] > hi[a] + R;
    const bool is_ejected = initial > 0 && intact[i] == 0 && out;
    if (is_ejected) {
      ejected_sum.add(P.mass[i]);
      ++ejected;
    }
    const bool damaged = is_ejected || (initial > 0 && intact[i] <= 0.5 * initial);
    const double z0 = P.initial_position[i][2];
    for (int face = 0; face < 2; ++face) {
      const bool in_layer =
          face == 0 ? z0 > track.face_z - 2 * r_max : z0 < track.rear_z + 2 * r_max;
      if (!in_layer) continue;
      ++layer[face];
      if (damaged) ++cratered[face];
    }
  }
  const double ejected_mass = sim.global_values(std::array<ExactSum, 1>{ejected_sum})[0];
  ejected = sim.global_count(ejected);
  for (int face = 0; face < 2; ++face) {
    layer[face] = sim.global_count(layer[face]);
    cratered[face] = sim.global_count(cratered[face]);
  }
  const bool cylinder = test.spec().impact.cylinder;
  const double radius = 0.5 * std::min(hi[0] - lo[0], hi[1] - lo[1]);
  const double face_area = cylinder ? kPi * radius * radius : (hi[0] - lo[0]) * (hi[1] - lo[1]);
  auto diameter = [&](int face) {
    if (layer[face] == 0) return 0.0;
    const double area = face_area * double(cratered[face]) / double(layer[face]);
    return std::sqrt(4 * area / kPi);
  };
  const double speed = pr.velocity.norm();
  summary["striking_velocity_m_s"] = track.striking_speed;
  summary["residual_velocity_m_s"] = track.perforated ? speed : 0.0;
  summary["final_velocity_m_s"] = {pr.velocity[0], pr.velocity[1], pr.velocity[2]};
  summary["penetration_depth_m"] = std::max(0.0, track.max_depth);
  summary["perforated"] = track.perforated;
  summary["left_target"] = track.cleared;
  summary["front_crater_diameter_m"] = diameter(0);
  summary["rear_crater_diameter_m"] = diameter(1);
  summary["ejected_mass_kg"] = ejected_mass;
  summary["ejected_spheres"] = ejected;
  const double spheres_kinetic = sim.observe().kinetic_energy;
  const ImpactEnergies e = impact_energies(sim, test, spheres_kinetic);
  summary["energies_J"] = {{"projectile_kinetic_initial", e.initial},
                           {"projectile_kinetic", pr.kinetic_energy()},
                           {"spheres_kinetic", spheres_kinetic},
                           {"stored_in_links_and_contacts", e.stored},
                           {"dissipated_damage", sim.dissipation.damage},
                           {"dissipated_compaction", sim.dissipation.compaction},
                           {"dissipated_slip", sim.dissipation.slip},
                           {"projectile_contact_elastic", pr.contact_energy},
                           {"projectile_contact_friction", pr.friction_dissipated}};
  summary["energy_balance_error"] = finite_or_null(e.balance_error);
}

}  // namespace

nlohmann::json end_summary(const Scenario& s, const Simulation& sim, const LabTest& test,
                           const RunState& st, const std::string& status,
                           const std::string& end_reason) {
  nlohmann::json summary = st.summary;
  const Measures& m = st.m;
  summary["status"] = status;
  summary["end_reason"] = end_reason;
  summary["steps"] = st.steps;
  summary["simulated_time_s"] = sim.time;
  summary["broken_links"] = sim.global_count(static_cast<std::int64_t>(sim.total_broken_links()));
  summary["max_unbalanced_force_ratio"] = st.max_unbalanced;
  summary["max_mean_stress_MPa"] = 1e-6 * st.max_mean;
  summary["final_volumetric_strain"] = m.volumetric_strain;
  summary["final_axial_strain"] = m.axial_strain;
  const TestTypeInfo& type = test_type_info(s.test.type);
  const bool deviatoric = type.deviatoric;
  if (deviatoric) summary["peak_deviatoric_stress_MPa"] = 1e-6 * st.peak_q;
  // the strain at the peak: of q where walls load the sample (triaxial, oedometric), of the axial
  // stress where layers do (uniaxial compression); written once
  if (deviatoric && !test.uses_layers()) summary["axial_strain_at_peak"] = st.strain_at_peak_q;
  if (test.uses_layers()) {
    const bool tension = type.tension;
    const double peak = test.peak_stress();
    summary[tension ? "tensile_strength_MPa" : "compressive_strength_MPa"] = 1e-6 * peak;
    if (!tension) summary["axial_strain_at_peak"] = st.strain_at_peak_axial;
    std::vector<double> sig = st.h_stress, eps = st.h_strain;
    if (tension) {
      for (auto& v : sig) v = -v;
      for (auto& v : eps) v = -v;
    }
    // Elastic constants: a linear fit over the part of the curve between 5 % and 40 % of the
    // peak (compression positive); an elastic law has no peak, so there the fit takes 30 % to
    // 100 % of the final stress, after the start-up transient of the layers.
    const bool elastic = !law_entry(s.law).breaks;
    const double lo = (elastic ? 0.3 : 0.05) * peak, hi = (elastic ? 1.0 : 0.4) * peak;
    // rows up to the peak row only: the softening branch also crosses the window
    const std::size_t rising =
        sig.empty()
            ? 0
            : static_cast<std::size_t>(std::max_element(sig.begin(), sig.end()) - sig.begin()) + 1;
    sig.resize(rising);
    eps.resize(rising);
    const double young = slope(eps, sig, lo, hi);
    double nu = std::nan("");
    {
      double n = 0, sxy = 0, sxx = 0;
      for (std::size_t i = 0; i < rising; ++i) {
        if (sig[i] < lo || sig[i] > hi) continue;
        n += 1, sxy += st.h_strain[i] * st.h_lat[i], sxx += st.h_strain[i] * st.h_strain[i];
      }
      if (n >= 3 && sxx > 0) nu = -sxy / sxx;
    }
    summary["young_modulus_GPa"] = finite_or_null(1e-9 * young);
    summary["poisson_ratio"] = finite_or_null(nu);
  }
  if (type.loading) summary["quasi_static"] = quasi_static_summary(s, sim, test, st);
  if (s.test.type == TestType::Impact) impact_summary(summary, sim, test);
  if (test.uses_layers()) {
    const int ax = s.test.axis;
    const double lo = sim.walls.at(ax, 0).position;
    const DamageLocalisation d =
        sim.decomposed()
            ? damage_localisation_over_ranks(owned_damage(sim, ax), lo, test.state().length0[ax],
                                             *sim.part().comm)
            : damage_localisation(sim.particles, sim.links, sim.particles.initial_links, ax, lo,
                                  test.state().length0[ax]);
    summary["localisation"] = {
        {"band_thickness_m", d.band_thickness}, {"band_low_m", d.band_low},
        {"broken_share_in_band", d.share},      {"uniform_share", d.uniform_share},
        {"broken_links", d.broken_links},       {"broken_links_per_tenth", d.broken_profile},
        {"damage_per_tenth", d.damage_profile}};
  }
  return summary;
}

}  // namespace satdem
