#include "scenario/run.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>

#include "core/error.hpp"
#include "io/atomic_file.hpp"
#include "io/vtk.hpp"
#include "loading/lab_test.hpp"
#include "sample/generator.hpp"
#include "sample/interaction_radius.hpp"
#include "sample/sample_file.hpp"
#include "sample/statistics.hpp"

namespace satdem {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

void prepare_out_dir(const fs::path& dir, bool force) {
  if (dir.empty()) throw InputError("--out: an output directory is required");
  if (fs::exists(dir) && !fs::is_directory(dir))
    throw InputError(fmt::format("--out '{}' exists and is not a directory", dir.string()));
  if (!force && (fs::exists(dir / "summary.json") || fs::exists(dir / "history.csv")))
    throw InputError(fmt::format("--out '{}' already holds a run (summary.json or history.csv); "
                                 "choose another directory or pass --force to overwrite it",
                                 dir.string()));
  fs::create_directories(dir);
}

struct VtkSeries {
  fs::path dir;
  std::vector<std::pair<double, std::string>> spheres, links;
  std::vector<double> initial_links;  ///< per sphere, counted at the first write
};

void write_vtk(VtkSeries& series, const Simulation& sim, bool with_links) {
  const auto& P = sim.particles;
  const std::size_t n = P.size();
  std::vector<double> radius(P.radius), sat(P.saturation), intact(n, 0), damage(n, 0), group(n);
  std::vector<Vec3> disp(n);
  for (std::size_t i = 0; i < n; ++i) {
    disp[i] = P.position[i] - P.initial_position[i];
    group[i] = P.group[i];
  }
  for (std::size_t k = 0; k < sim.links.size(); ++k) {
    if (!(sim.links.state[k] & kActive)) continue;
    for (Index i : sim.links.pair[k]) {
      intact[i] += 1;
      damage[i] += sim.links.damage[k];
    }
  }
  if (series.initial_links.empty()) series.initial_links = intact;
  // damage of a sphere: its broken links count 1, its intact ones their omega, over its initial links
  std::vector<double> sphere_damage(n, 0.0), broken(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const double initial = series.initial_links[i];
    broken[i] = initial - intact[i];
    sphere_damage[i] = initial > 0 ? (broken[i] + damage[i]) / initial : 0.0;
    damage[i] = intact[i] > 0 ? damage[i] / intact[i] : 1.0;
  }
  const std::string step = fmt::format("{:09d}", sim.step_count);
  const std::string sname = "spheres_" + step + ".vtp";
  io::write_vtp_points(series.dir / sname, P.position,
                       {{"radius", radius}, {"saturation", sat}, {"intact_links", intact},
                        {"broken_links", broken}, {"damage", sphere_damage}, {"mean_intact_link_damage", damage}, {"boundary_group", group}},
                       {{"displacement", disp}, {"velocity", P.velocity}, {"spin", P.spin}});
  series.spheres.emplace_back(sim.time, sname);
  io::write_pvd(series.dir / "spheres.pvd", series.spheres);
  if (!with_links) return;
  const std::size_t m = sim.links.size();
  std::vector<std::array<Index, 2>> lines;
  std::vector<double> dmg, sig, pw, cap, slip;
  lines.reserve(m);
  for (std::size_t k = 0; k < m; ++k) {
    if (!(sim.links.state[k] & kActive)) continue;
    lines.push_back(sim.links.pair[k]);
    dmg.push_back(sim.links.damage[k]);
    sig.push_back(-1e-6 * sim.links.sigma_n[k]);
    pw.push_back(1e-6 * sim.links.water_pressure[k]);
    cap.push_back((sim.links.state[k] & kAtCap) ? 1.0 : 0.0);
    slip.push_back(sim.links.history[k].plastic_slip);
  }
  const std::string lname = "links_" + step + ".vtp";
  io::write_vtp_lines(series.dir / lname, P.position, lines,
                      {{"damage", dmg}, {"normal_stress_compression_MPa", sig},
                       {"water_pressure_MPa", pw}, {"at_shear_cap", cap}, {"plastic_slip", slip}});
  series.links.emplace_back(sim.time, lname);
  io::write_pvd(series.dir / "links.pvd", series.links);
}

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

nlohmann::json finite_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

}  // namespace

sample::Sample build_sample(const Scenario& s) {
  sample::Sample smp;
  if (!s.sample_file.empty()) {
    smp = sample::load_sample(s.sample_file);
  } else {
    sample::PackingSpec spec;
    spec.size = s.size;
    spec.r_min = s.r_min;
    spec.r_max = s.r_max;
    spec.compacity = s.compacity;
    spec.seed = s.seed;
    spec.target_links_per_sphere = s.links_per_sphere;
    smp = sample::generate_sample(spec);
  }
  smp.interaction_radius = s.interaction_radius > 0 ? s.interaction_radius
                                                    : sample::find_interaction_radius(smp, s.links_per_sphere);
  return smp;
}

void setup_simulation(Simulation& sim, const Scenario& s, const sample::Sample& smp) {
  const std::size_t n = smp.centers.size();
  auto& P = sim.particles;
  P.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    P.position[i] = smp.centers[i];
    P.initial_position[i] = smp.centers[i];
    P.radius[i] = smp.radii[i];
    double sr = s.saturation;
    if (s.skin_saturation >= 0) {
      const Vec3 x = smp.centers[i];
      double depth = std::numeric_limits<double>::infinity();
      for (int a = 0; a < 3; ++a) depth = std::min({depth, x[a] - smp.box_lo[a], smp.box_hi[a] - x[a]});
      if (depth < s.skin_thickness) sr = s.skin_saturation;
    }
    P.saturation[i] = sr;
  }
  sim.set_density(s.density, s.density_scaling);
  sim.settings.law = s.law;
  sim.settings.params = s.params;
  sim.settings.damping = s.damping;
  sim.settings.skin = s.skin_fraction * s.r_min;
  sim.walls.stiffness_factor = s.wall_stiffness_factor;
  sim.create_links(smp.interaction_radius);
  sim.walls.enabled = true;  // for the time step estimate (walls add stiffness)
  sim.settings.dt = s.safety_factor * sim.critical_time_step();
}

nlohmann::json run_scenario(const Scenario& s, const RunOptions& opt) {
  const auto wall_start = Clock::now();
  const bool files = opt.write_files;
  if (files) prepare_out_dir(opt.out_dir, opt.force);
  const sample::Sample smp = opt.sample ? *opt.sample : build_sample(s);
  nlohmann::json summary;
  summary["satdem_version"] = SATDEM_VERSION;
  summary["name"] = s.name;
  summary["scenario"] = s.file.string();
  summary["test"] = to_string(s.test.type);
  const sample::SampleStatistics stats = sample::compute_statistics(smp);
  summary["sample"] = sample::to_json(stats);
  for (const char* key : {"spheres", "compacity", "links_per_sphere", "anisotropy"}) summary[key] = summary["sample"][key];
  if (files) sample::save_sample(smp, opt.out_dir / "sample.satdem");

  Simulation sim;
  setup_simulation(sim, s, smp);
  VtkSeries vtk;
  vtk.dir = opt.out_dir;
  if (s.test.type == TestType::Sample) {
    summary["status"] = "completed";
    nlohmann::json timing;
    timing["wall_time_s"] = std::chrono::duration<double>(Clock::now() - wall_start).count();
    if (files) {
      write_vtk(vtk, sim, s.vtk_links);
      io::write_file_atomic(opt.out_dir / "summary.json", summary.dump(2) + "\n");
      io::write_file_atomic(opt.out_dir / "timing.json", timing.dump(2) + "\n");
    }
    summary["timing"] = timing;
    return summary;
  }

  LabTest test(s.test);
  const double critical = sim.critical_time_step();
  test.setup(sim, smp.box_lo, smp.box_hi);
  summary["time_step_s"] = sim.settings.dt;
  summary["critical_time_step_estimate_s"] = critical;
  summary["safety_factor"] = s.safety_factor;
  summary["density_scaling"] = s.density_scaling;
  summary["damping"] = s.damping;
  summary["initial_links"] = sim.links.size();
  summary["interaction_radius"] = smp.interaction_radius;

  std::string history =
      "step,time_s,phase,axial_strain,deviatoric_axial_strain,strain_x,strain_y,strain_z,volumetric_strain,stress_x_MPa,stress_y_MPa,"
      "stress_z_MPa,mean_stress_MPa,deviatoric_stress_MPa,lw_stress_xx_MPa,lw_stress_yy_MPa,lw_stress_zz_MPa,"
      "kinetic_energy_J,unbalanced_force_ratio,intact_links,broken_links,contacts,links_at_cap\n";
  const bool tty = !opt.quiet && s.progress && ::isatty(STDERR_FILENO);
  std::vector<double> h_strain, h_stress, h_lat;
  Measures m;
  double peak_q = -1e300, strain_at_peak_q = 0, peak_axial = -1e300, strain_at_peak_axial = 0;
  double max_mean = 0, max_unbalanced = 0;
  bool want_row = false;
  Observation obs;
  auto last_flush = Clock::now(), last_progress = Clock::now();
  const Simulation::Observer observer = [&](const Simulation& sm) {
    m = test.measure(sm);
    if (want_row) obs = sm.observe();
  };
  std::string status = "completed";
  if (files) write_vtk(vtk, sim, s.vtk_links);
  std::int64_t steps = 0;
  std::uint64_t interaction_steps = 0;
  const auto loop_start = Clock::now();
  for (; steps < s.max_steps && !test.finished(); ++steps) {
    want_row = sim.step_count % s.history_every == 0;
    interaction_steps += sim.links.size() + sim.contacts.size();
    sim.step(&observer);
    test.control(sim, m);
    const int ax = s.test.axis;
    if (m.deviatoric_stress > peak_q) peak_q = m.deviatoric_stress, strain_at_peak_q = m.deviatoric_axial_strain;
    if (m.stress[ax] > peak_axial) peak_axial = m.stress[ax], strain_at_peak_axial = m.axial_strain;
    max_mean = std::max(max_mean, m.mean_stress);
    if (want_row) {
      if (!std::isfinite(obs.kinetic_energy) || !std::isfinite(m.mean_stress))
        throw NumericalError(fmt::format("non-finite state at step {} (time {:g} s): the run is unstable; "
                                         "lower time.safety_factor (now {:g})", sim.step_count, sim.time, s.safety_factor));
      if (test.phase() != "hydrostatic" || s.test.type == TestType::Hydrostatic)
        max_unbalanced = std::max(max_unbalanced, steps > 10 * s.history_every ? obs.unbalanced_force : 0.0);
      history += fmt::format(
          "{},{:.9g},{},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.6g},{:.6g},{},{},{},{}\n",
          sim.step_count - 1, sim.time - sim.settings.dt, test.phase(), m.axial_strain, m.deviatoric_axial_strain, m.strain[0], m.strain[1], m.strain[2],
          m.volumetric_strain, 1e-6 * m.stress[0], 1e-6 * m.stress[1], 1e-6 * m.stress[2], 1e-6 * m.mean_stress,
          1e-6 * m.deviatoric_stress, -1e-6 * obs.stress(0, 0), -1e-6 * obs.stress(1, 1), -1e-6 * obs.stress(2, 2),
          obs.kinetic_energy, obs.unbalanced_force, obs.intact_links, obs.broken_links, obs.active_contacts,
          obs.links_at_cap);
      h_strain.push_back(m.axial_strain);
      h_stress.push_back(m.stress[ax]);
      h_lat.push_back(0.5 * (m.strain[(ax + 1) % 3] + m.strain[(ax + 2) % 3]));
    }
    if (files && s.vtk_every > 0 && sim.step_count % s.vtk_every == 0) write_vtk(vtk, sim, s.vtk_links);
    const auto now = Clock::now();
    if (files && now - last_flush > std::chrono::seconds(30)) {
      io::write_file_atomic(opt.out_dir / "history.csv", history);
      last_flush = now;
    }
    if (tty && now - last_progress > std::chrono::milliseconds(500)) {
      double frac = double(steps) / double(s.max_steps);
      if (s.test.max_axial_strain > 0) frac = std::max(frac, std::abs(m.axial_strain) / s.test.max_axial_strain);
      if (s.test.max_mean_stress > 0 && test.phase() == "hydrostatic" && s.test.type != TestType::Triaxial)
        frac = std::max(frac, m.mean_stress / s.test.max_mean_stress);
      const double elapsed = std::chrono::duration<double>(now - loop_start).count();
      const double eta = frac > 1e-6 ? elapsed * (1 - frac) / frac : 0;
      std::fprintf(stderr, "\r[%s] step %lld  axial strain %.4f  mean %.1f MPa  q %.1f MPa  %3.0f%%  ETA %.0f s   ",
                   test.phase().c_str(), static_cast<long long>(sim.step_count), m.axial_strain, 1e-6 * m.mean_stress,
                   1e-6 * m.deviatoric_stress, 100 * frac, eta);
      last_progress = now;
    }
  }
  if (tty) std::fprintf(stderr, "\n");
  const double loop_seconds = std::chrono::duration<double>(Clock::now() - loop_start).count();
  if (!test.finished()) status = "max_steps reached";
  if (files) {
    write_vtk(vtk, sim, s.vtk_links);
    io::write_file_atomic(opt.out_dir / "history.csv", history);
  }

  summary["status"] = status;
  summary["end_reason"] = test.finished() ? test.end_reason() : "time.max_steps reached";
  summary["steps"] = steps;
  summary["simulated_time_s"] = sim.time;
  summary["interaction_steps"] = interaction_steps;
  summary["neighbor_rebuilds"] = sim.neighbor_rebuilds();
  summary["broken_links"] = sim.total_broken_links();
  summary["max_unbalanced_force_ratio"] = max_unbalanced;
  summary["max_mean_stress_MPa"] = 1e-6 * max_mean;
  summary["final_volumetric_strain"] = m.volumetric_strain;
  summary["final_axial_strain"] = m.axial_strain;
  const bool deviatoric = s.test.type == TestType::Triaxial || s.test.type == TestType::Oedometric ||
                          s.test.type == TestType::UniaxialCompression;
  if (deviatoric) {
    summary["peak_deviatoric_stress_MPa"] = 1e-6 * peak_q;
    summary["axial_strain_at_peak"] = strain_at_peak_q;
  }
  if (test.uses_layers()) {
    const bool tension = s.test.type == TestType::UniaxialTension;
    const double peak = test.peak_stress();
    summary[tension ? "tensile_strength_MPa" : "compressive_strength_MPa"] = 1e-6 * peak;
    if (!tension) summary["axial_strain_at_peak"] = strain_at_peak_axial;
    std::vector<double> sig = h_stress, eps = h_strain;
    if (tension) {
      for (auto& v : sig) v = -v;
      for (auto& v : eps) v = -v;
    }
    // Elastic constants: a linear fit over the part of the curve between 5 % and 40 % of the
    // peak (compression positive); an elastic law has no peak, so there the fit takes 30 % to
    // 100 % of the final stress, after the start-up transient of the layers.
    const bool elastic = s.law == LawKind::Elastic;
    const double lo = (elastic ? 0.3 : 0.05) * peak, hi = (elastic ? 1.0 : 0.4) * peak;
    const double young = slope(eps, sig, lo, hi);
    std::vector<double> lat_over(h_lat.size());
    double nu = std::nan("");
    {
      double n = 0, sxy = 0, sxx = 0;
      for (std::size_t i = 0; i < h_strain.size(); ++i) {
        if (sig[i] < lo || sig[i] > hi) continue;
        n += 1, sxy += h_strain[i] * h_lat[i], sxx += h_strain[i] * h_strain[i];
      }
      if (n >= 3 && sxx > 0) nu = -sxy / sxx;
    }
    summary["young_modulus_GPa"] = finite_or_null(1e-9 * young);
    summary["poisson_ratio"] = finite_or_null(nu);
  }
  if (files) io::write_file_atomic(opt.out_dir / "summary.json", summary.dump(2) + "\n");
  // Timings vary from run to run: they live apart, so summary.json is byte-identical for the
  // same input, seed and thread count.
  nlohmann::json timing;
  timing["wall_time_s"] = std::chrono::duration<double>(Clock::now() - wall_start).count();
  timing["loop_wall_time_s"] = loop_seconds;
  timing["interaction_steps_per_s"] = loop_seconds > 0 ? double(interaction_steps) / loop_seconds : 0.0;
  if (files) io::write_file_atomic(opt.out_dir / "timing.json", timing.dump(2) + "\n");
  summary["timing"] = timing;
  return summary;
}

}  // namespace satdem
