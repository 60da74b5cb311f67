#include "campaign/calibrate.hpp"
#include "campaign/json_read.hpp"

#include <fmt/format.h>

#include <unistd.h>
#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>
#include <thread>
#ifdef _OPENMP
#include <omp.h>
#endif
#include <toml++/toml.h>
#include <tuple>
#include <utility>
#include <vector>

#include "core/error.hpp"
#include "run/history.hpp"
#include "run/run_scenario.hpp"

namespace satdem {

CalibrationTargets read_calibration_targets(const std::filesystem::path& file) {
  toml::table t;
  try {
    t = toml::parse_file(file.string());
  } catch (const toml::parse_error& e) {
    throw InputError(fmt::format("{}: not valid TOML: {}", file.string(), e.description()));
  }
  CalibrationTargets c;
  auto get = [&](const char* key, double& out, double scale) {
    const auto v = t["uniaxial"][key]["value"].value<double>();
    if (!v)
      throw InputError(
          fmt::format("{}: missing [uniaxial] {} = {{ value = ... }}", file.string(), key));
    out = *v * scale;
  };
  get("young_modulus_GPa", c.young_modulus, 1e9);
  get("poisson_ratio", c.poisson_ratio, 1);
  get("tensile_strength_MPa", c.tensile_strength, 1e6);
  get("compressive_strength_MPa", c.compressive_strength, 1e6);
  if (auto v =
          t["hydrostatic_600MPa"]["relative_volumetric_strain_difference"]["value"].value<double>())
    c.hydro_600_relative_difference = *v;
  if (auto v = t["triaxial_600MPa"]["peak_deviatoric_stress_dry_MPa"]["value"].value<double>())
    c.peak_q_600_dry = *v * 1e6;
  if (auto v =
          t["triaxial_600MPa"]["peak_deviatoric_stress_saturated_MPa"]["value"].value<double>())
    c.peak_q_600_saturated = *v * 1e6;
  return c;
}

double solve_monotone(const std::function<double(double)>& f, double x0, double x1, double target,
                      double tol, int max_evals, int* evals) {
  int n = 0;
  std::vector<std::pair<double, double>> seen;  // each point is simulated once
  auto g = [&](double x) {
    for (const auto& [xs, gs] : seen)
      if (xs == x) return gs;
    ++n;
    const double gx = f(x) - target;
    seen.emplace_back(x, gx);
    return gx;
  };
  double a = x0, b = x1;
  double ga = g(a);
  if (std::abs(ga) <= tol) {
    if (evals) *evals = n;
    return a;
  }
  double gb = g(b);
  if (std::abs(gb) <= tol) {
    if (evals) *evals = n;
    return b;
  }
  // expand geometrically in the direction that closes the gap until the root is bracketed (a
  // function that is not monotone can send the expansion back to points already simulated: the
  // steps are counted too, so that it ends)
  for (int steps = 0; ga * gb > 0 && n < max_evals && steps < 2 * max_evals; ++steps) {
    const bool toward_b = std::abs(gb) < std::abs(ga);
    const double ratio = b / a;
    if (toward_b) {
      a = b, ga = gb;
      b = b * ratio;
      gb = g(b);
      if (std::abs(gb) <= tol) break;
    } else {
      b = a, gb = ga;
      a = a / ratio;
      ga = g(a);
      if (std::abs(ga) <= tol) {
        if (evals) *evals = n;
        return a;
      }
    }
  }
  if (std::abs(gb) <= tol || ga * gb > 0) {
    if (evals) *evals = n;
    return std::abs(ga) < std::abs(gb) ? a : b;
  }
  // Illinois false position on log(x)
  double la = std::log(a), lb = std::log(b);
  int side = 0;
  double best = std::abs(ga) < std::abs(gb) ? a : b, best_g = std::min(std::abs(ga), std::abs(gb));
  while (n < max_evals) {
    const double lc = (la * gb - lb * ga) / (gb - ga);
    const double c = std::exp(lc);
    const double gc = g(c);
    if (std::abs(gc) < best_g) best = c, best_g = std::abs(gc);
    if (std::abs(gc) <= tol) break;
    if (gc * gb < 0) {
      la = lb, ga = gb;
      if (side == -1) ga /= 2;
      side = -1;
    } else {
      if (side == 1) ga /= 2;
      side = 1;
    }
    lb = lc, gb = gc;
  }
  if (evals) *evals = n;
  return best;
}

namespace {

Scenario uniaxial(const Scenario& base, TestType type, const model::LinkParams& p,
                  const std::string& law) {
  Scenario s = base;
  s.params = p;
  s.law = law;
  s.test.type = type;
  s.history_every = 5;
  s.vtk_every = 0;
  s.progress = false;
  switch (type) {
    case TestType::UniaxialCompression:
      if (law == "elastic") {
        // at most the rate of the saturated runs and at most 1/s: the fit window (30-100 % of
        // 1e-3) starts many wave transits (3e-5 s each) after the ramp
        s.test.strain_rate = std::min(s.test.strain_rate, 1.0);
        s.test.max_axial_strain = 1e-3;
        s.test.stop_fraction_of_peak = 0;
      } else {
        // the peak is a plateau between about 0.2 and 0.35 % of strain: stop on the fall after it
        s.test.max_axial_strain = 0.005;
        s.test.stop_fraction_of_peak = 0.85;
      }
      break;
    case TestType::UniaxialTension:
      s.test.max_axial_strain = 3e-3;
      s.test.stop_fraction_of_peak = 0.5;
      break;
    default:
      break;
  }
  return s;
}

/// The triaxial test at 600 MPa of the confined stages, dry or saturated, with parameters p.
Scenario triaxial_600(const Scenario& base, const model::LinkParams& p, bool saturated) {
  Scenario s = base;
  s.params = p;
  s.saturation = saturated ? 1.0 : 0.0;
  s.skin_saturation = -1;
  s.test.type = TestType::Triaxial;
  s.test.confining_pressure = 600e6;
  s.history_every = 100;
  s.progress = false;
  return s;
}

/// The stage's scenario with the water closure the calibration has so far (a pore-pressure
/// model's).
Scenario with_closure(const Scenario& s, const CalibrationResult& r) {
  Scenario out = s;
  if (r.water_closure) out.pore.closure = *r.water_closure;
  return out;
}

/// Runs that return only their summary, on the calibration's sample, without writing files.
RunOptions summary_only(const sample::Sample& smp) {
  RunOptions ro;
  ro.write_files = false;
  ro.quiet = true;
  ro.sample = &smp;
  return ro;
}

}  // namespace

CalibrationResult calibrate(const Scenario& base, const Scenario& tension_base,
                            const sample::Sample& smp, const CalibrationTargets& t,
                            const CalibrationOptions& opt) {
  CalibrationResult r;
  r.params = base.params;
  auto say = [&](const std::string& line) {
    r.log.push_back(line);
    if (opt.progress) opt.progress(line);
  };
  const RunOptions ro = summary_only(smp);
  auto run = [&](const Scenario& s) { return run_scenario(s, ro); };

  // 1. Elastic: nu depends on G/E only; E_macro is proportional to E_link at fixed G/E.
  double e_macro = 0, nu = 0;
  auto elastic = [&](double g_over_e) {
    model::LinkParams p = r.params;
    p.G = g_over_e * p.E;
    const auto j = run(uniaxial(base, TestType::UniaxialCompression, p, "elastic"));
    e_macro = 1e9 * json_number(j, "young_modulus_GPa");
    nu = json_number(j, "poisson_ratio");
    ++r.evaluations;
    say(fmt::format("elastic: E_link = {:.4g} GPa, G/E = {:.4f} -> E = {:.3f} GPa, nu = {:.4f}",
                    1e-9 * p.E, g_over_e, 1e-9 * e_macro, nu));
    if (!std::isfinite(nu) || !std::isfinite(e_macro))
      throw NumericalError(
          "calibration: the elastic test gave no modulus (check the sample and the rates)");
    return -nu;  // nu decreases as G/E grows: solve on -nu, increasing
  };
  const double ratio0 = r.params.G / r.params.E;
  int n = 0;
  const double ratio =
      solve_monotone(elastic, ratio0, ratio0 * 0.7, -t.poisson_ratio, opt.poisson_tolerance, 8, &n);
  r.params.G = ratio * r.params.E;
  elastic(ratio);  // the state of the chosen ratio (the solver's last evaluation may differ)
  for (int k = 0; k < 3 && std::abs(e_macro / t.young_modulus - 1) > opt.modulus_tolerance; ++k) {
    const double scale = t.young_modulus / e_macro;
    r.params.E *= scale;
    r.params.G *= scale;
    elastic(ratio);
  }
  r.achieved.young_modulus = e_macro;
  r.achieved.poisson_ratio = nu;
  if (!opt.strength) return r;

  // 2-4 are repeated in passes: the campaign's report measures E and nu on the *saturated* law's
  // uniaxial compression, over 5-40 % of its peak (run.cpp), where early tensile damage of the
  // lateral links and shear slip already soften the curve by several per cent against the
  // elastic law's modulus of stage 1. Each pass rescales the link moduli by target / measured E
  // (and eps_0 inversely, which keeps the tensile strength E eps_0 of a link), then refits eps_0
  // and C_0, until E, f_t and f_c are all within tolerance.
  const double ductility = r.params.eps_f / r.params.eps_0;  // eps_f/eps_0 kept (Table 1: 20)
  // strengths already simulated, keyed by the parameters that change: each set runs once
  using Key = std::tuple<double, double, double>;  // (E_link, eps_0, C_0)
  struct Compression {
    double fc, young, nu;
  };
  std::map<Key, double> ft_seen;
  std::map<Key, Compression> fc_seen;
  auto tension = [&](double eps0) {
    const Key key{r.params.E, eps0, r.params.C_0};
    if (const auto it = ft_seen.find(key); it != ft_seen.end()) return it->second;
    model::LinkParams p = r.params;
    p.eps_0 = eps0;
    p.eps_f = ductility * eps0;
    const auto j = run(uniaxial(tension_base, TestType::UniaxialTension, p, "saturated"));
    const double ft = 1e6 * json_number(j, "tensile_strength_MPa");
    ++r.evaluations;
    say(fmt::format("tension: eps_0 = {:.4g} -> f_t = {:.3f} MPa", eps0, 1e-6 * ft));
    ft_seen[key] = ft;
    return ft;
  };
  auto compression_run = [&](double c0) {
    const Key key{r.params.E, r.params.eps_0, c0};
    if (const auto it = fc_seen.find(key); it != fc_seen.end()) return it->second;
    model::LinkParams p = r.params;
    p.C_0 = c0;
    const auto j = run(uniaxial(base, TestType::UniaxialCompression, p, "saturated"));
    const Compression out{1e6 * json_number(j, "compressive_strength_MPa"),
                          1e9 * json_number(j, "young_modulus_GPa"),
                          json_number(j, "poisson_ratio")};
    ++r.evaluations;
    say(
        fmt::format("compression: C_0 = {:.4g} MPa -> f_c = {:.3f} MPa (E = {:.3f} GPa, nu = "
                    "{:.4f} over 5-40 % of "
                    "the peak)",
                    1e-6 * c0, 1e-6 * out.fc, 1e-9 * out.young, out.nu));
    if (!std::isfinite(out.young))
      throw NumericalError(
          "calibration: the uniaxial compression gave no modulus (check the sample and the rates)");
    fc_seen[key] = out;
    return out;
  };
  auto compression = [&](double c0) { return compression_run(c0).fc; };
  for (int pass = 1;; ++pass) {
    // 2. Tension: f_t grows with eps_0.
    const double ft_start = tension(r.params.eps_0);
    const double eps0 =
        solve_monotone(tension, r.params.eps_0, r.params.eps_0 * t.tensile_strength / ft_start,
                       t.tensile_strength, opt.strength_tolerance * t.tensile_strength, 8, &n);
    r.params.eps_0 = eps0;
    r.params.eps_f = ductility * eps0;
    // 3. Compression: f_c grows with the cohesion C_0.
    const double fc0 = compression(r.params.C_0);
    r.params.C_0 = solve_monotone(
        compression, r.params.C_0, r.params.C_0 * t.compressive_strength / fc0,
        t.compressive_strength, opt.strength_tolerance * t.compressive_strength, 8, &n);
    // 4. Check everything with the chosen parameters (f_t may move a little with C_0).
    const Compression c = compression_run(r.params.C_0);
    r.achieved.tensile_strength = tension(r.params.eps_0);
    r.achieved.compressive_strength = c.fc;
    r.achieved.young_modulus = c.young;
    r.achieved.poisson_ratio = c.nu;
    const bool modulus_ok = std::abs(c.young / t.young_modulus - 1) <= opt.modulus_tolerance;
    const bool strengths_ok =
        std::abs(r.achieved.tensile_strength / t.tensile_strength - 1) <= opt.strength_tolerance &&
        std::abs(r.achieved.compressive_strength / t.compressive_strength - 1) <=
            opt.strength_tolerance;
    say(fmt::format(
        "pass {}: E = {:.3f} GPa, nu = {:.4f}, f_t = {:.3f} MPa, f_c = {:.3f} MPa (saturated law, "
        "E and nu over 5-40 % of the peak)",
        pass, 1e-9 * c.young, c.nu, 1e-6 * r.achieved.tensile_strength,
        1e-6 * r.achieved.compressive_strength));
    if ((modulus_ok && strengths_ok) || pass == opt.max_passes) {
      if (!(modulus_ok && strengths_ok))
        say(fmt::format("stopped after {} passes, not every target within tolerance", pass));
      break;
    }
    const double scale = t.young_modulus / c.young;
    r.params.E *= scale;
    r.params.G *= scale;
    r.params.eps_0 /= scale;
    r.params.eps_f = ductility * r.params.eps_0;
  }
  return r;
}

void calibrate_confined(const Scenario& triaxial_in, const sample::Sample& smp,
                        const CalibrationTargets& t, const CalibrationOptions& opt,
                        CalibrationResult& r) {
  const Scenario triaxial = with_closure(triaxial_in, r);
  std::mutex log_mutex;
  auto say = [&](const std::string& line) {
    const std::lock_guard<std::mutex> lock(log_mutex);
    r.log.push_back(line);
    if (opt.progress) opt.progress(line);
  };
  const RunOptions ro = summary_only(smp);
  const model::LinkParams start = r.params;
  // peak deviatoric stress at 600 MPa for a given lambda at S_r = 0 (lambda_0) or 1 (lambda_100);
  // lambda(S_r) = lambda_0 (1 - S_r) + lambda_100 S_r (eq. 28), so each fit sees one parameter
  auto peak = [&](double lambda, bool saturated) {
    model::LinkParams p = start;
    if (saturated) {
      p.lambda_100 = lambda;
      p.lambda_0 = std::max(start.lambda_0, lambda);  // keep lambda_0 >= lambda_100
    } else {
      p.lambda_0 = lambda;
      p.lambda_100 = std::min(start.lambda_100, lambda);
    }
    const Scenario s = triaxial_600(triaxial, p, saturated);
#ifdef _OPENMP
    omp_set_num_threads(1);
#endif
    const auto j = run_scenario(s, ro);
    const double q = 1e6 * json_number(j, "peak_deviatoric_stress_MPa");
    say(fmt::format("triaxial 600 MPa, S_r = {}: lambda = {:.4g} -> peak q = {:.1f} MPa",
                    saturated ? 1 : 0, lambda, 1e-6 * q));
    return q;
  };
  // The peak grows with lambda; (1 + lambda) scales the cap's asymptote (eq. 24), so the second
  // guess rescales 1 + lambda by the ratio of the target to the first peak.
  auto fit = [&](bool saturated, double lambda0, double target, double& lambda_out,
                 double& achieved, int& evals) {
    const double q0 = peak(lambda0, saturated);
    const double guess = std::max(0.05, (1 + lambda0) * target / q0 - 1);
    std::map<double, double> seen{{lambda0, q0}};
    auto f = [&](double lambda) {
      if (const auto it = seen.find(lambda); it != seen.end()) return it->second;
      return seen[lambda] = peak(lambda, saturated);
    };
    lambda_out =
        solve_monotone(f, lambda0, guess, target, opt.strength_tolerance * target, 6, &evals);
    achieved = f(lambda_out);
    evals = static_cast<int>(seen.size());
  };
  double l0 = 0, l100 = 0, q_dry = 0, q_sat = 0;
  int n0 = 0, n100 = 0;
  std::thread dry([&] { fit(false, start.lambda_0, t.peak_q_600_dry, l0, q_dry, n0); });
  fit(true, start.lambda_100, t.peak_q_600_saturated, l100, q_sat, n100);
  dry.join();
  r.params.lambda_0 = std::max(l0, l100);
  r.params.lambda_100 = l100;
  r.achieved.peak_q_600_dry = q_dry;
  r.achieved.peak_q_600_saturated = q_sat;
  r.evaluations += n0 + n100;
}

void calibrate_compaction(const Scenario& triaxial_in, const sample::Sample& smp,
                          const CalibrationTargets& t, const CalibrationOptions& opt,
                          CalibrationResult& r) {
  const Scenario triaxial = with_closure(triaxial_in, r);
  if (!(r.params.shear_compaction > 0))
    throw InputError(
        "calibrate --compaction: the starting link.shear_compaction must be > 0 (the "
        "recommended model's params/r30a7_compaction.toml has 0.5)");
  const RunOptions ro = summary_only(smp);
  auto peak = [&](const model::LinkParams& p, bool saturated) {
    const auto j = run_scenario(triaxial_600(triaxial, p, saturated), ro);
    const double q = 1e6 * json_number(j, "peak_deviatoric_stress_MPa");
    const std::string line = fmt::format(
        "triaxial 600 MPa, S_r = {}: beta = {:.4g}, lambda_0 = {:.4g} -> peak q = "
        "{:.1f} MPa",
        saturated ? 1 : 0, p.shear_compaction, p.lambda_0, 1e-6 * q);
    r.log.push_back(line);
    if (opt.progress) opt.progress(line);
    return q;
  };
  // beta from the saturated peak, which falls as beta grows from 0 (solve_monotone brackets
  // either way; the second guess doubles or halves beta toward the target). The peak is not
  // monotone in beta: on the default sample it has a minimum of about 260 MPa near 0.5-1 (0.25:
  // 357, 0.5: 260, 1: 265 MPa), so the search may end at its best point rather than at the target.
  // lambda_0 is not fitted here: raised to meet the dry 600 MPa peak (5 -> 8.5 for 739 -> 785 MPa)
  // it raises f_c by 23 % and the 100 MPa dry peak by 13 % (docs/CALIBRATION.md, row 36), so it
  // would need a joint fit with C_0 on the uniaxial test; the dry peak is reported.
  std::map<double, double> seen;
  auto f = [&](double beta) {
    if (const auto it = seen.find(beta); it != seen.end()) return it->second;
    model::LinkParams p = r.params;
    p.shear_compaction = beta;
    return seen[beta] = peak(p, true);
  };
  const double b0 = r.params.shear_compaction;
  const double q0 = f(b0);
  const double tol = opt.strength_tolerance * t.peak_q_600_saturated;
  int evals = 0;
  r.params.shear_compaction =
      std::abs(q0 - t.peak_q_600_saturated) <= tol
          ? b0
          : solve_monotone(f, b0, q0 > t.peak_q_600_saturated ? 2 * b0 : 0.5 * b0,
                           t.peak_q_600_saturated, tol, 4, &evals);
  r.achieved.peak_q_600_saturated = f(r.params.shear_compaction);
  r.achieved.peak_q_600_dry = peak(r.params, false);
  r.evaluations += static_cast<int>(seen.size()) + 1;
}

double volumetric_strain_at_mean_stress(const std::filesystem::path& history_csv,
                                        double stress_mpa) {
  const History t = History::read_csv(history_csv);
  return volumetric_strain_at_mean_stress(t.numbers("mean_stress_MPa"),
                                          t.numbers("volumetric_strain"), stress_mpa);
}

double volumetric_strain_at_mean_stress(const std::vector<double>& p, const std::vector<double>& e,
                                        double stress_mpa) {
  if (p.empty() || e.empty()) return std::nan("");
  for (std::size_t i = 1; i < p.size(); ++i)
    if (p[i - 1] < stress_mpa && p[i] >= stress_mpa)
      return e[i - 1] + (e[i] - e[i - 1]) * (stress_mpa - p[i - 1]) / (p[i] - p[i - 1]);
  return std::nan("");
}

namespace {

/// The volumetric strain at 600 MPa of the hydrostatic test `hydro` with parameters p, S_r and
/// the water closure (one run, counted in r.evaluations).
double hydrostatic_ev600(const Scenario& hydro, const sample::Sample& smp,
                         const model::LinkParams& p, double saturation, double closure,
                         CalibrationResult& r) {
  Scenario s = hydro;
  s.params = p;
  s.pore.closure = closure;
  s.saturation = saturation;
  s.skin_saturation = -1;
  s.test.type = TestType::Hydrostatic;
  s.test.max_mean_stress = std::max(s.test.max_mean_stress, 610e6);
  s.history_every = 20;
  s.vtk_every = 0;
  s.vtk_links = false;
  s.progress = false;
  // in memory: the history's values, not their 9 digits in history.csv
  Run run(s, summary_only(smp));
  run.run_to_end();
  const History& h = run.history();
  const double ev = volumetric_strain_at_mean_stress(h.numbers("mean_stress_MPa"),
                                                     h.numbers("volumetric_strain"), 600);
  ++r.evaluations;
  if (!std::isfinite(ev))
    throw InputError(fmt::format(
        "calibrate (hydrostatic stage): the {} hydrostatic test did not reach 600 MPa of mean "
        "stress (test.max_mean_stress_MPa = {:g})",
        saturation > 0 ? "saturated" : "dry", 1e-6 * s.test.max_mean_stress));
  return ev;
}

}  // namespace

void measure_hydrostatic(const Scenario& hydro_in, const sample::Sample& smp,
                         CalibrationResult& r) {
  const Scenario hydro = with_closure(hydro_in, r);
  const double dry = hydrostatic_ev600(hydro, smp, r.params, 0.0, hydro.pore.closure, r);
  const double sat = hydrostatic_ev600(hydro, smp, r.params, 1.0, hydro.pore.closure, r);
  r.achieved.hydro_600_ev_dry = dry;
  r.achieved.hydro_600_ev_saturated = sat;
  r.achieved.hydro_600_relative_difference = (dry - sat) / dry;
  r.log.push_back(fmt::format("hydrostatic (measured): relative difference {:.3f}",
                              r.achieved.hydro_600_relative_difference));
}

void calibrate_hydrostatic(const Scenario& hydro_in, const sample::Sample& smp,
                           const CalibrationTargets& t, const CalibrationOptions& opt,
                           CalibrationResult& r) {
  const Scenario hydro = with_closure(hydro_in, r);
  const bool pore_water = hydro.water_model == model::WaterModel::PorePressure;
  auto ev600 = [&](const model::LinkParams& p, double saturation, double closure) {
    return hydrostatic_ev600(hydro, smp, p, saturation, closure, r);
  };
  auto report = [&](const std::string& what, double ev_dry, double ev_sat, double d) {
    if (opt.progress)
      opt.progress(fmt::format(
          "hydrostatic 600 MPa: {} -> ev dry {:.4f}, saturated {:.4f}, relative difference {:.3f}",
          what, ev_dry, ev_sat, d));
    r.log.push_back(fmt::format("hydrostatic: {} -> relative difference {:.3f}", what, d));
  };
  if (pore_water) {
    // S_r = 0 has no water at all: the dry strain does not depend on the closure, and the
    // saturated one grows with it (the water loads later), so the difference falls as it grows
    const double ev_dry = ev600(r.params, 0.0, hydro.pore.closure);
    std::map<double, double> ev_sat_of;  // each closure simulated once
    auto ev_sat = [&](double c) {
      if (const auto it = ev_sat_of.find(c); it != ev_sat_of.end()) return it->second;
      const double e = ev_sat_of[c] = ev600(r.params, 1.0, c);
      report(fmt::format("water_closure = {:.5g}", c), ev_dry, e, (ev_dry - e) / ev_dry);
      return e;
    };
    auto f = [&](double c) { return (ev_dry - ev_sat(c)) / ev_dry; };
    // a closure of 0 has no logarithm (the search works in log x): start from 0.005 at least
    const double c0 = std::max(hydro.pore.closure, 0.005);
    const double d0 = f(c0);
    double c = c0;
    if (std::abs(d0 - t.hydro_600_relative_difference) > 0.01)
      c = solve_monotone(f, c0, d0 < t.hydro_600_relative_difference ? 0.7 * c0 : 1.4 * c0,
                         t.hydro_600_relative_difference, 0.01, 7);
    // the key's range is [0, 0.12): the free porosity phi_i
    c = std::clamp(c, 1e-4, 0.9 * r.params.phi_i);
    const double d = f(c);
    if (std::abs(d - t.hydro_600_relative_difference) > 0.01) {
      // the water cannot do more than carry all the mean stress past the closure: on a small
      // sample (few neighbours per sphere near its faces) the difference levels off below 0.25
      const std::string line = fmt::format(
          "hydrostatic: the difference does not reach {:.3f} on this sample; the closest, "
          "{:.3f}, is at water_closure = {:.5g}",
          t.hydro_600_relative_difference, d, c);
      r.log.push_back(line);
      if (opt.progress) opt.progress(line);
    }
    r.water_closure = c;
    r.achieved.hydro_600_relative_difference = d;
    r.achieved.hydro_600_ev_saturated = ev_sat(c);
    r.achieved.hydro_600_ev_dry = ev_dry;
    return;
  }
  // independent of eps_pl (eq. 25 at S_r = 1)
  const double ev_sat = ev600(r.params, 1.0, hydro.pore.closure);
  std::map<double, double> seen;
  auto f = [&](double x) {
    if (const auto it = seen.find(x); it != seen.end()) return it->second;
    model::LinkParams p = r.params;
    p.eps_pl = x;
    const double dry = ev600(p, 0.0, hydro.pore.closure);
    const double d = (dry - ev_sat) / dry;
    report(fmt::format("eps_pl = {:.4g}", x), dry, ev_sat, d);
    return seen[x] = d;
  };
  // keep eps_pl > eps_el (MODEL.md 5): the second guess shrinks the compaction range by half
  const double x0 = r.params.eps_pl,
               x1 = r.params.eps_el + 0.5 * (r.params.eps_pl - r.params.eps_el);
  double eps_pl = solve_monotone(f, x0, x1, t.hydro_600_relative_difference, 0.01, 7);
  eps_pl = std::max(eps_pl, 1.05 * r.params.eps_el);
  r.params.eps_pl = eps_pl;
  const double d = f(eps_pl);
  r.achieved.hydro_600_relative_difference = d;
  r.achieved.hydro_600_ev_saturated = ev_sat;
  r.achieved.hydro_600_ev_dry = ev_sat / (1 - d);
}

std::string calibration_toml(const CalibrationResult& r, const CalibrationTargets& t,
                             const sample::Sample& smp) {
  std::string out =
      "# Link parameters of the R30A7 concrete, calibrated by `satdem calibrate` on the default "
      "sample\n"
      "# (paper Tables 1 and 2 for everything not calibrated). Rerun it to recalibrate; see "
      "docs/CALIBRATION.md.\n";
  if (r.params.shear_compaction > 0)
    out +=
        "# The recommended model (docs/MODEL.md, \"The recommended model and the printed law\"):\n"
        "# the link moduli, eps_0 and C_0 fitted to the uniaxial targets; the pore water's "
        "closure\n"
        "# ([material] water_closure) to the 600 MPa hydrostatic difference; the shear-enhanced\n"
        "# compaction beta (shear_compaction) to the saturated 600 MPa triaxial peak, the dry one\n"
        "# reported (lambda_0 is Table 2's: docs/CALIBRATION.md, row 36). `satdem calibrate "
        "--all`\n"
        "# runs those stages; the keys that go with this file are the shipped lab scenarios'.\n";
  out += "[link]\n";
  for (const ParamSpec& spec : model::link_param_specs())
    // the shortest text that reads back to the same double: a run from this file is the
    // calibration's own last run to the bit (a plateau's peak moves by several per cent when the
    // parameters move in their ninth digit, docs/CALIBRATION.md)
    out += fmt::format("{} = {}\n", spec.name, model::get_param(r.params, spec.name));
  if (r.water_closure)
    out += fmt::format(
        "\n# the pore-pressure water's closure (satdem calibrate --hydrostatic-only, or --all)\n"
        "[material]\nwater_closure = {}\n",
        *r.water_closure);
  out += "\n[calibration]\n";
  out += fmt::format("sample_spheres = {}\nsample_seed = {}\nevaluations = {}\n",
                     smp.centers.size(), smp.seed, r.evaluations);
  out += fmt::format("target_young_modulus_GPa = {:.6g}\nachieved_young_modulus_GPa = {:.6g}\n",
                     1e-9 * t.young_modulus, 1e-9 * r.achieved.young_modulus);
  out += fmt::format("target_poisson_ratio = {:.6g}\nachieved_poisson_ratio = {:.6g}\n",
                     t.poisson_ratio, r.achieved.poisson_ratio);
  out +=
      fmt::format("target_tensile_strength_MPa = {:.6g}\nachieved_tensile_strength_MPa = {:.6g}\n",
                  1e-6 * t.tensile_strength, 1e-6 * r.achieved.tensile_strength);
  out += fmt::format(
      "target_compressive_strength_MPa = {:.6g}\nachieved_compressive_strength_MPa = {:.6g}\n",
      1e-6 * t.compressive_strength, 1e-6 * r.achieved.compressive_strength);
  if (r.achieved.hydro_600_relative_difference > 0) {
    out += fmt::format(
        "target_hydrostatic_600MPa_relative_difference = {:.6g}\n"
        "achieved_hydrostatic_600MPa_relative_difference = {:.6g}\n",
        t.hydro_600_relative_difference, r.achieved.hydro_600_relative_difference);
    out += fmt::format(
        "hydrostatic_600MPa_ev_dry = {:.6g}\nhydrostatic_600MPa_ev_saturated = {:.6g}\n",
        r.achieved.hydro_600_ev_dry, r.achieved.hydro_600_ev_saturated);
  }
  if (r.achieved.peak_q_600_dry > 0) {
    out += fmt::format(
        "target_peak_q_600MPa_dry_MPa = {:.6g}\nachieved_peak_q_600MPa_dry_MPa = {:.6g}\n",
        1e-6 * t.peak_q_600_dry, 1e-6 * r.achieved.peak_q_600_dry);
    out += fmt::format(
        "target_peak_q_600MPa_saturated_MPa = {:.6g}\nachieved_peak_q_600MPa_saturated_MPa = "
        "{:.6g}\n",
        1e-6 * t.peak_q_600_saturated, 1e-6 * r.achieved.peak_q_600_saturated);
  }
  return out;
}

}  // namespace satdem
