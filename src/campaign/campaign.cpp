#include "campaign/campaign.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <sys/wait.h>
#include <unistd.h>

#include <toml++/toml.h>
#include <array>
#include <chrono>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "campaign/calibrate.hpp"
#include "campaign/child_process.hpp"
#include "campaign/json_read.hpp"
#include "campaign/rate_check.hpp"
#include "core/error.hpp"
#include "io/atomic_file.hpp"
#include "model/shear_cap.hpp"
#include "parallel/comm.hpp"
#include "run/history.hpp"
#include "scenario/scenario.hpp"

namespace satdem {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

std::vector<CampaignRun> campaign_runs(bool quick) {
  std::vector<CampaignRun> runs;
  auto add = [&](std::string name, std::string scenario, std::vector<std::string> o) {
    runs.push_back({std::move(name), std::move(scenario), std::move(o)});
  };
  auto sr = [](int percent) { return fmt::format("material.saturation={:g}", percent / 100.0); };
  if (quick) {
    // CI: the targets that are cheap (sample, uniaxial dry and saturated, hydrostatic at 600 MPa).
    // The hydrostatic runs go to 660 MPa, past the 650 MPa of the bound.
    for (int s : {0, 100}) {
      add(fmt::format("uniaxial_tension_sr{}", s), "uniaxial_tension.toml", {sr(s)});
      add(fmt::format("uniaxial_compression_sr{}", s), "uniaxial_compression.toml", {sr(s)});
    }
    for (int s : {0, 100})
      add(fmt::format("hydrostatic_sr{}", s), "hydrostatic.toml",
          {sr(s), "test.max_mean_stress_MPa=660"});
    return runs;
  }
  // The long runs first, so that both cores stay busy to the end. Each test type has one run at
  // half its rate (quasi-static check, rate_check()): "<run>_half_rate".
  add("uniaxial_compression_sr0_half_rate", "uniaxial_compression.toml", {sr(0), "@half_rate"});
  for (int s : {0, 44, 78, 100})
    add(fmt::format("triaxial600_sr{}", s), "triaxial.toml",
        {sr(s), "test.confining_pressure_MPa=600"});
  for (int s : {0, 100})
    add(fmt::format("uniaxial_compression_sr{}", s), "uniaxial_compression.toml", {sr(s)});
  // The triaxial test's rate is checked at 100 MPa, its most rate-sensitive confinement (halving
  // 40 /s moves the peak by -0.64 % there, by -0.13 % at 600 MPa: docs/CALIBRATION.md, "Rates")
  add("triaxial100_sr0_half_rate", "triaxial.toml",
      {sr(0), "test.confining_pressure_MPa=100", "@half_rate"});
  for (int pc : {100, 200})
    for (int s : {0, 44, 78, 100})
      add(fmt::format("triaxial{}_sr{}", pc, s), "triaxial.toml",
          {sr(s), fmt::format("test.confining_pressure_MPa={}", pc)});
  for (int s : {0, 44, 78, 100}) add(fmt::format("oedometric_sr{}", s), "oedometric.toml", {sr(s)});
  add("oedometric_sr0_half_rate", "oedometric.toml", {sr(0), "@half_rate"});
  add("uniaxial_tension_sr0_half_rate", "uniaxial_tension.toml", {sr(0), "@half_rate"});
  for (int s : {0, 44, 78, 93, 100})
    add(fmt::format("hydrostatic_sr{}", s), "hydrostatic.toml",
        {sr(s), "test.max_mean_stress_MPa=660"});
  add("hydrostatic_sr0_half_rate", "hydrostatic.toml",
      {sr(0), "test.max_mean_stress_MPa=660", "@half_rate"});
  for (int s : {0, 100})
    add(fmt::format("uniaxial_tension_sr{}", s), "uniaxial_tension.toml", {sr(s)});
  return runs;
}

namespace {

struct Job {
  CampaignRun run;
  std::vector<std::string> sets;  ///< every --set of its `satdem run`, in order (see reproduce())
  double seconds = 0;
  int status = -1;
  double cap_asymptote =
      0;  ///< (1 + lambda(S_r)) C_0 of its scenario with its keys [Pa] (report.md)
};

std::string fmt_value(double v) {
  if (!std::isfinite(v)) return "n/a";
  return fmt::format("{:.4g}", v);
}

}  // namespace

std::vector<TargetCheck> check_targets(const fs::path& targets_file,
                                       const nlohmann::json& results) {
  toml::table t;
  try {
    t = toml::parse_file(targets_file.string());
  } catch (const toml::parse_error& e) {
    throw InputError(fmt::format("{}: not valid TOML: {}", targets_file.string(), e.description()));
  }
  const std::map<std::string, std::string> kinds = {
      {"uniaxial.compressive_strength_MPa", "calibration"},
      {"uniaxial.tensile_strength_MPa", "calibration"},
      {"uniaxial.young_modulus_GPa", "calibration"},
      {"uniaxial.poisson_ratio", "calibration"},
      {"uniaxial.strength_change_dry_to_saturated", "prediction"},
      {"hydrostatic_600MPa.relative_volumetric_strain_difference", "calibration"},
      {"triaxial_600MPa.peak_deviatoric_stress_dry_MPa", "calibration"},
      {"triaxial_600MPa.peak_deviatoric_stress_saturated_MPa", "calibration"},
      {"triaxial_100MPa.peak_deviatoric_stress_dry_MPa", "prediction"},
      {"experiment.dry_volumetric_strain_at_650MPa_max", "bound"},
      {"experiment.fc28_reference_concrete_MPa", "information"},
  };
  std::vector<TargetCheck> out;
  for (const auto& [section, node] : t) {
    const toml::table* sec = node.as_table();
    if (!sec) continue;
    for (const auto& [key, entry] : *sec) {
      if (key.str() == "source") continue;
      TargetCheck c;
      c.name = std::string(section.str()) + "." + std::string(key.str());
      const auto kit = kinds.find(c.name);
      c.kind =
          kit != kinds.end() ? kit->second : (section.str() == "sample" ? "sample" : "prediction");
      if (results.contains(c.name) && results[c.name].contains("value") &&
          results[c.name]["value"].is_number()) {
        c.value = results[c.name]["value"].get<double>();
        c.has_value = std::isfinite(c.value);
        c.source = results[c.name].value("source", "");
      } else if (results.contains(c.name)) {
        c.source = results[c.name].value("source", "");
      }
      if (const toml::table* tt = entry.as_table()) {
        if (auto v = (*tt)["value"].value<double>()) {
          c.target = *v;
          if (auto r = (*tt)["rel_tol"].value<double>()) {
            c.tolerance = fmt::format("rel {:g} %", 100 * *r);
            c.pass = c.has_value && std::abs(c.value - c.target) <= *r * std::abs(c.target);
          } else if (auto a = (*tt)["abs_tol"].value<double>()) {
            c.tolerance = fmt::format("abs {:g}", *a);
            c.pass = c.has_value && std::abs(c.value - c.target) <= *a;
          }
        } else {
          const double lo = (*tt)["min"].value<double>().value_or(-INFINITY);
          const double hi = (*tt)["max"].value<double>().value_or(INFINITY);
          c.target = 0.5 * (lo + hi);
          c.tolerance = fmt::format("[{:g}, {:g}]", lo, hi);
          c.pass = c.has_value && c.value >= lo && c.value <= hi;
        }
      } else if (auto v = entry.value<double>()) {
        c.target = *v;
        if (c.kind == "bound") {
          c.tolerance = fmt::format("<= {:g}", *v);
          c.pass = c.has_value && c.value <= *v;
        } else {
          c.tolerance = "(information)";
          c.judged = false;
        }
      } else {
        continue;
      }
      out.push_back(c);
    }
  }
  return out;
}

namespace {

/// The rows of a triaxial history's deviatoric phase where its deviatoric stress is largest (the
/// first such) and where the phase ends; both the row count if it has no deviatoric row.
std::pair<std::size_t, std::size_t> deviatoric_peak(const History& t) {
  const auto& q = t.numbers("deviatoric_stress_MPa");
  const auto& phase = t.texts("phase");
  std::size_t k = q.size(), last = q.size();
  for (std::size_t i = 0; i < q.size(); ++i)
    if (phase[i] == "deviatoric") {
      if (k == q.size() || q[i] > q[k]) k = i;
      last = i;
    }
  return {k, last};
}

}  // namespace

namespace {

/// What one campaign gave (report.md and summary.json are written in its folder).
struct CampaignOutcome {
  int status = 0;  ///< 0: every run completed; 4: some failed
  int passed = 0, judged = 0;
};

/// One campaign into `dir`: every run with `law_sets` (a variant's keys; empty: the shipped
/// scenarios as they are) and then the user's overrides. `law` names it in report.md.
/// A key of a variant as the report and summary.json show it: a path inside the data directory
/// relative to it (the runs themselves get the absolute path).
std::string shown_key(const std::string& item, const fs::path& data_dir) {
  const std::string prefix = fs::absolute(data_dir).lexically_normal().string() + "/";
  std::string out = item;
  for (std::size_t at = out.find(prefix); at != std::string::npos; at = out.find(prefix))
    out.erase(at, prefix.size());
  return out;
}

CampaignOutcome run_campaign(const CampaignOptions& opt, const fs::path& dir,
                             const std::vector<std::string>& law_sets, const std::string& law) {
  // On several MPI ranks (mpirun -np N satdem reproduce) the runs are shared out: each rank runs
  // every N-th run as its own child processes, `jobs` at a time, and rank 0, once all have
  // ended, makes the results, figures and report from the runs' folders (a file system every
  // rank sees). docs/PARALLEL.md.
  const parallel::Comm comm = parallel::Comm::world();
  const int rank = comm.rank(), ranks = comm.size();
  const auto t0 = Clock::now();
  if (fs::exists(dir / "summary.json") && !opt.force)
    throw InputError(
        fmt::format("--out '{}' already holds a campaign; choose another directory or pass --force",
                    dir.string()));
  if (!fs::exists(opt.targets))
    throw InputError(fmt::format("--targets: file '{}' does not exist", opt.targets.string()));
  const std::string self = "/proc/self/exe";
  const fs::path scen = opt.data_dir / "scenarios";
  // The user's overrides: a relative parameter file is the user's, not the scenarios'; every
  // scenario of the campaign must accept them, checked before anything runs.
  std::vector<std::string> user_sets;  // the law's keys and the user's, in that order
  std::vector<std::string> users_own;  // the user's alone (report.md)
  for (const auto& o : opt.overrides) {
    const std::string key = "material.params_file=";
    if (o.rfind(key, 0) == 0 && !o.substr(key.size()).empty() &&
        fs::path(o.substr(key.size())).is_relative())
      user_sets.push_back(key + fs::absolute(o.substr(key.size())).string());
    else
      user_sets.push_back(o);
  }
  users_own = user_sets;
  user_sets.insert(user_sets.begin(), law_sets.begin(), law_sets.end());
  // Every run's keys, in order: its own, the quick campaign's, the user's, then the loading rate
  // scaled from the one the run would have (the scenario's, or the user's). Each run's scenario is
  // loaded with them here, so that a bad key stops the campaign before anything runs.
  auto checked = [&](const std::string& file, const std::vector<std::string>& sets) {
    try {
      return load_scenario(scen / file, sets);
    } catch (const InputError& e) {
      throw InputError(fmt::format("reproduce{}: {}", users_own.empty() ? "" : " --set", e.what()));
    }
  };
  (void)checked("sample.toml", user_sets);
  std::vector<Job> pending;
  for (const auto& r : campaign_runs(opt.quick)) {
    Job j;
    j.run = r;
    double rate_scale = opt.rate_scale;
    for (const auto& o : r.overrides) {
      if (o == "@half_rate")
        rate_scale *= 0.5;
      else
        j.sets.push_back(o);
    }
    if (opt.quick) j.sets.push_back("output.vtk_links=false");
    j.sets.insert(j.sets.end(), user_sets.begin(), user_sets.end());
    const Scenario sc = checked(r.scenario, j.sets);
    const double rate = sc.test.strain_rate;
    j.cap_asymptote = (1 + model::sliding_coefficient(sc.params, sc.saturation)) * sc.params.C_0;
    if (rate_scale != 1.0)
      j.sets.push_back(fmt::format("test.strain_rate_per_s={:.9g}", rate * rate_scale));
    pending.push_back(j);
  }
  fs::create_directories(dir / "runs");

  // 1. The sample, once (by rank 0): every run loads it.
  fmt::print("reproduce ({}): sample ...\n", law);
  std::fflush(stdout);
  bool sample_ok = true;
  if (rank == 0) {
    const fs::path sdir = dir / "runs" / "sample";
    std::vector<std::string> args = {
        self, "run", (scen / "sample.toml").string(), "--out", sdir.string(), "--force", "--quiet"};
    for (const auto& o : user_sets) {
      args.push_back("--set");
      args.push_back(o);
    }
    const pid_t pid = spawn_child(args, dir / "runs" / "sample.log");
    int st = 0;
    ::waitpid(pid, &st, 0);
    sample_ok = child_exit_status(st) == 0;
  }
  if (comm.max(sample_ok ? 0.0 : 1.0) > 0)  // every rank waits for it, and stops with it
    throw std::runtime_error(
        fmt::format("the sample run failed: see {}", (dir / "runs" / "sample.log").string()));
  const fs::path sample_file = fs::absolute(dir / "runs" / "sample" / "sample.satdem");

  // 2. Every run, `jobs` at a time.
  std::vector<ChildJob> children;
  for (const Job& j : pending) {
    ChildJob c;
    c.name = j.run.name;
    c.args = {self,
              "run",
              (scen / j.run.scenario).string(),
              "--out",
              (dir / "runs" / j.run.name).string(),
              "--force",
              "--quiet",
              "--set",
              "sample.file=" + sample_file.string()};
    for (const auto& o : j.sets) {
      c.args.push_back("--set");
      c.args.push_back(o);
    }
    c.log = dir / "runs" / (j.run.name + ".log");
    children.push_back(std::move(c));
  }
  fs::create_directories(dir / "runs");
  std::vector<Job> done;  // in the order they ended (on several ranks, in the runs' order)
  const ChildRuns ran = run_children_on_ranks(children, opt.jobs, stdout, "reproduce", comm);
  for (std::size_t i : ran.ended) {
    Job j = pending[i];
    j.seconds = ran.results[i].seconds;
    j.status = ran.results[i].status;
    done.push_back(std::move(j));
  }
  // rank 0 writes the results; the others end with its exit status
  if (rank != 0) return {static_cast<int>(comm.max(0.0)), 0, 0};

  // 3. Results.
  auto summary_of = [&](const std::string& name) {
    return read_json_or_null(dir / "runs" / name / "summary.json");
  };
  nlohmann::json results;
  auto put = [&](const std::string& name, double v, const std::string& src) {
    results[name] = {{"value", finite_or_null(v)}, {"source", src}};
  };
  const nlohmann::json sample = read_json_or_null(dir / "runs" / "sample" / "summary.json");
  put("sample.compacity", json_number(sample, "compacity"), "sample");
  put("sample.links_per_sphere", json_number(sample, "links_per_sphere"), "sample");
  put("sample.spheres", json_number(sample, "spheres"), "sample");
  const auto uc0 = summary_of("uniaxial_compression_sr0"), ut0 = summary_of("uniaxial_tension_sr0");
  put("uniaxial.compressive_strength_MPa", json_number(uc0, "compressive_strength_MPa"),
      "uniaxial_compression_sr0");
  put("uniaxial.tensile_strength_MPa", json_number(ut0, "tensile_strength_MPa"),
      "uniaxial_tension_sr0");
  put("uniaxial.young_modulus_GPa", json_number(uc0, "young_modulus_GPa"),
      "uniaxial_compression_sr0 (fit 5-40 % of the peak)");
  put("uniaxial.poisson_ratio", json_number(uc0, "poisson_ratio"),
      "uniaxial_compression_sr0 (fit 5-40 % of the peak)");
  {
    const auto uc1 = summary_of("uniaxial_compression_sr100"),
               ut1 = summary_of("uniaxial_tension_sr100");
    const double dc = json_number(uc1, "compressive_strength_MPa") /
                          json_number(uc0, "compressive_strength_MPa") -
                      1;
    const double dt =
        json_number(ut1, "tensile_strength_MPa") / json_number(ut0, "tensile_strength_MPa") - 1;
    put("uniaxial.strength_change_dry_to_saturated", std::abs(dc) > std::abs(dt) ? dc : dt,
        fmt::format("uniaxial_*_sr0 and _sr100 (f_c {:+.3f}, f_t {:+.3f}; the larger change)", dc,
                    dt));
  }
  const fs::path h0 = dir / "runs" / "hydrostatic_sr0" / "history.csv";
  const fs::path h1 = dir / "runs" / "hydrostatic_sr100" / "history.csv";
  const double ev0 = volumetric_strain_at_mean_stress(h0, 600),
               ev1 = volumetric_strain_at_mean_stress(h1, 600);
  put("hydrostatic_600MPa.relative_volumetric_strain_difference", (ev0 - ev1) / ev0,
      fmt::format("hydrostatic_sr0 and _sr100 at 600 MPa (ev = {} and {})", fmt_value(ev0),
                  fmt_value(ev1)));
  put("experiment.dry_volumetric_strain_at_650MPa_max", volumetric_strain_at_mean_stress(h0, 650.0),
      "hydrostatic_sr0 at 650 MPa");
  put("experiment.fc28_reference_concrete_MPa", json_number(uc0, "compressive_strength_MPa"),
      "uniaxial_compression_sr0");
  if (!opt.quick) {
    put("triaxial_600MPa.peak_deviatoric_stress_dry_MPa",
        json_number(summary_of("triaxial600_sr0"), "peak_deviatoric_stress_MPa"),
        "triaxial600_sr0");
    put("triaxial_600MPa.peak_deviatoric_stress_saturated_MPa",
        json_number(summary_of("triaxial600_sr100"), "peak_deviatoric_stress_MPa"),
        "triaxial600_sr100");
    put("triaxial_100MPa.peak_deviatoric_stress_dry_MPa",
        json_number(summary_of("triaxial100_sr0"), "peak_deviatoric_stress_MPa"),
        "triaxial100_sr0");
  }
  const std::vector<TargetCheck> checks = check_targets(opt.targets, results);

  // 4. Figures (python3-matplotlib from Debian).
  const fs::path script = opt.data_dir / "scripts" / "plot_campaign.py";
  int plot_rc = -1;  // -1: the interpreter could not be started
  try {
    const pid_t pid = spawn_child({opt.python, script.string(), dir.string(), opt.targets.string()},
                                  dir / "plots.log", false);
    int st = 0;
    if (::waitpid(pid, &st, 0) == pid) plot_rc = child_exit_status(st);
  } catch (const std::runtime_error& e) {
    io::write_file_atomic(dir / "plots.log", std::string(e.what()) + "\n");
  }

  // 5. Report and summary.
  double wall = std::chrono::duration<double>(Clock::now() - t0).count();
  double isteps = 0, loop_s = 0;
  for (const auto& j : done) {
    const auto tj = read_json_or_null(dir / "runs" / j.run.name / "timing.json");
    isteps += json_number(tj, "interaction_steps");
    loop_s += json_number(tj, "loop_wall_time_s");
  }
  nlohmann::json summary;
  summary["campaign"] = opt.quick ? "quick" : "full";
  summary["wall_time_s"] = wall;
  summary["interaction_steps"] = isteps;
  summary["interaction_steps_per_s_per_core"] = loop_s > 0 ? isteps / loop_s : 0.0;
  summary["interaction_steps_per_s"] = wall > 0 ? isteps / wall : 0.0;
  summary["jobs"] = opt.jobs;
  summary["ranks"] = ranks;
  summary["rate_scale"] = opt.rate_scale;
  summary["law"] = law;
  {  // the variant's keys (none: the shipped scenarios), paths relative to the data directory
    nlohmann::json keys = nlohmann::json::array();
    for (const auto& o : law_sets) keys.push_back(shown_key(o, opt.data_dir));
    summary["law_keys"] = keys;
  }
  summary["overrides"] = users_own;
  nlohmann::json tl = nlohmann::json::array();
  int passed = 0, judged = 0;
  for (const auto& c : checks) {
    nlohmann::json e = {{"name", c.name},
                        {"kind", c.kind},
                        {"target", c.target},
                        {"tolerance", c.tolerance},
                        {"source", c.source}};
    e["value"] = c.has_value ? nlohmann::json(c.value) : nlohmann::json();
    e["pass"] = c.judged ? nlohmann::json(c.pass) : nlohmann::json();
    tl.push_back(e);
    if (c.judged && c.has_value) {
      ++judged;
      passed += c.pass ? 1 : 0;
    }
  }
  summary["targets"] = tl;
  nlohmann::json runs = nlohmann::json::array();
  for (const auto& j : done)
    runs.push_back({{"name", j.run.name}, {"status", j.status}, {"seconds", j.seconds}});
  summary["runs"] = runs;
  // Quasi-static honesty: each test type at half its rate (full campaign), and every run's own
  // measure (summary.json's quasi_static), density scaling and damping.
  std::vector<RateCheck> rate_checks;
  if (!opt.quick) {
    for (const auto& [test, run] : std::vector<std::pair<std::string, std::string>>{
             {"uniaxial_tension", "uniaxial_tension_sr0"},
             {"uniaxial_compression", "uniaxial_compression_sr0"},
             {"hydrostatic", "hydrostatic_sr0"},
             {"oedometric", "oedometric_sr0"},
             {"triaxial", "triaxial100_sr0"}})
      rate_checks.push_back(
          rate_check(test, dir / "runs" / run, dir / "runs" / (run + "_half_rate")));
  }
  {
    nlohmann::json qs;
    nlohmann::json checks = nlohmann::json::array();
    for (const auto& c : rate_checks) {
      nlohmann::json rows = nlohmann::json::array();
      for (const auto& r : c.rows)
        rows.push_back({{"quantity", r.quantity},
                        {"at_rate", finite_or_null(r.at_rate)},
                        {"at_half_rate", finite_or_null(r.at_half)},
                        {"change", finite_or_null(r.change)},
                        {"judged", r.judged},
                        {"pass", r.pass}});
      checks.push_back({{"test", c.test},
                        {"run", c.run},
                        {"half_rate_run", c.half_run},
                        {"rate_per_s", finite_or_null(c.rate)},
                        {"half_rate_per_s", finite_or_null(c.half_rate)},
                        {"rows", rows},
                        {"pass", c.pass}});
    }
    qs["rate_checks"] = checks;
    qs["tolerance"] = kRateTolerance;
    nlohmann::json per_run = nlohmann::json::object();
    for (const auto& j : done) {
      const auto s = summary_of(j.run.name);
      if (!s.is_object() || !s.contains("quasi_static")) continue;
      nlohmann::json e = s["quasi_static"];
      for (const char* key : {"strain_rate_per_s", "ramp_time_s", "wave_transit_time_s",
                              "density_scaling", "damping"})
        e[key] = s.contains(key) ? s[key] : nlohmann::json();
      per_run[j.run.name] = e;
    }
    qs["runs"] = per_run;
    summary["quasi_static"] = qs;
  }

  std::string md = fmt::format("# satdem reproduce: {} campaign\n\n", opt.quick ? "quick" : "full");
  md += fmt::format(
      "{} runs in {:.0f} s on {} cores ({:.3g} million interaction-steps per second per core). "
      "{} of {} judged targets pass.\n\n",
      done.size() + 1, wall, opt.jobs * ranks,
      1e-6 * summary["interaction_steps_per_s_per_core"].get<double>(), passed, judged);
  if (law_sets.empty())
    md += fmt::format("The {}: the shipped scenarios as they are.\n\n", law);
  else {
    md += fmt::format(
        "The {}: every run with the keys of its variant file (scenarios/variants/), before any "
        "`--set`:",
        law);
    for (const auto& o : law_sets) md += fmt::format(" `{}`", shown_key(o, opt.data_dir));
    md += " (paths relative to satdem's data directory).\n\n";
  }
  if (!users_own.empty()) {
    md += "Every run with `--set`:";
    for (const auto& o : users_own) md += fmt::format(" `{}`", o);
    md +=
        " (the calibration targets below were calibrated with the shipped parameters unless these "
        "name a parameter file calibrated for them).\n\n";
  }
  md +=
      "Compression positive. *calibration*: the parameters were fitted to this target (by `satdem "
      "calibrate` "
      "or in the paper's Table 2); *prediction*: nothing was tuned to it; *sample*: a property of "
      "the packing; "
      "*bound*: a physical limit any credible simulation must respect.\n\n";
  md +=
      "| target | kind | simulated | target | tolerance | pass | from "
      "|\n|---|---|---|---|---|---|---|\n";
  for (const auto& c : checks) {
    md += fmt::format(
        "| `{}` | {} | {} | {:g} | {} | {} | {} |\n", c.name, c.kind,
        c.has_value ? fmt_value(c.value) : "not run", c.target, c.tolerance,
        !c.judged ? "-" : (!c.has_value ? "not run" : (c.pass ? "**pass**" : "**FAIL**")),
        c.source);
  }
  md += "\n## Misses\n\n";
  bool any_miss = false;
  for (const auto& c : checks) {
    if (!c.judged || !c.has_value || c.pass) continue;
    any_miss = true;
    const std::string off =
        c.target != 0 ? fmt::format("{:+.1f} %", 100 * (c.value - c.target) / std::abs(c.target))
                      : fmt::format("{:+.4g}", c.value - c.target);
    md += fmt::format("- `{}` ({}): simulated {}, target {:g} ({}): off by {}.\n", c.name, c.kind,
                      fmt_value(c.value), c.target, c.tolerance, off);
  }
  if (!any_miss) md += "None among the targets this campaign ran.\n";
  if (law_sets.empty()) {
    // the shape of the 600 MPa curves after their peaks (paper Fig. 12: they rise to a plateau),
    // read from the histories: what the targets' rows do not judge
    std::string shapes;
    double dry_end = -1;  // the dry curve's last value over its peak
    for (const char* name : {"triaxial600_sr0", "triaxial600_sr100"}) {
      const fs::path h = dir / "runs" / name / "history.csv";
      if (!fs::exists(h)) continue;
      try {
        const History t = History::read_csv(h);
        const auto &q = t.numbers("deviatoric_stress_MPa"),
                   &ea = t.numbers("deviatoric_axial_strain");
        const auto [k, last] = deviatoric_peak(t);
        if (k == q.size() || !(q[k] > 0)) continue;
        if (std::string(name) == "triaxial600_sr0") dry_end = q[last] / q[k];
        shapes += fmt::format(
            "{}{}: peak {:.0f} MPa at a deviatoric axial strain of {:.3f}, {:.0f} % of it at the "
            "end ({:.3f})",
            shapes.empty() ? "" : "; ", name, q[k], ea[k], 100 * q[last] / q[k], ea[last]);
      } catch (const InputError&) {
      }
    }
    md += "\nBeyond these rows: the 600 MPa curves (the paper's rise to a plateau, Fig. 12): " +
          (shapes.empty() ? std::string("not run") : shapes) +
          ". Whether the peaks fall with S_r at every confinement: the table below.\n";
    // why we think it misses what it misses, for each miss this campaign shows
    std::string why;
    for (const auto& c : checks)
      if (c.name == "sample.links_per_sphere" && c.judged && c.has_value && !c.pass)
        why +=
            "- The links per sphere: the recommended model runs 10 because at the "
            "specification's 12 the network is so over-constrained that the dry 600 MPa peak "
            "stays at 1050-1090 MPa whatever the shear cap, the friction or the compaction "
            "(docs/CALIBRATION.md, rows 1-23 and 32); how the paper counted its 12 is not said "
            "(its I_r = 1.5 gives 13 per sphere over all spheres with this packing, 14.7 in the "
            "bulk: \"How the count relates to I_r\"), so the target stays.\n";
    if (dry_end >= 0 && dry_end < 0.9)
      why += fmt::format(
          "- The dry 600 MPa curve falls to {:.0f} % of its peak by the end of the test where the "
          "paper's holds a plateau: after the peak the lateral links lose their compression and "
          "break in tension; more room or rate for the compaction, more contact friction, more "
          "tensile ductility, a later consolidation, half the rate and more damping all left it "
          "(docs/CALIBRATION.md, rows 29-35). We think the crushed paste's compressive plasticity, "
          "which a link of this law does not have, holds the real concrete's plateau.\n",
          100 * dry_end);
    if (!why.empty()) md += "\nWhy we think it misses these:\n\n" + why;
  }
  // The paper's Fig. 14 and its 600 MPa campaign: the peak falls as S_r rises at every
  // confinement (issue 11's target; read from the runs' summary.json).
  if (!opt.quick) {
    std::string rows;
    for (int pc : {100, 200, 600}) {
      std::vector<double> peaks;
      std::string cells;
      for (int s : {0, 44, 78, 100}) {
        const double q = json_number(summary_of(fmt::format("triaxial{}_sr{}", pc, s)),
                                     "peak_deviatoric_stress_MPa");
        peaks.push_back(q);
        cells += fmt::format(" {} |", fmt_value(q));
      }
      // a fall is a drop by more than the campaign's quasi-static tolerance (1 %: halving the
      // rate may move a peak that much); a change within it is no fall
      bool falls = true;
      std::string why;
      for (std::size_t i = 1; i < peaks.size(); ++i) {
        const double change = peaks[i] / peaks[i - 1] - 1;
        if (change < -kRateTolerance) continue;
        falls = false;
        why +=
            fmt::format("{}S_r {} % gives {} against {} at {} % ({:+.1f} %)",
                        why.empty() ? "" : "; ", std::array{0, 44, 78, 100}[i], fmt_value(peaks[i]),
                        fmt_value(peaks[i - 1]), std::array{0, 44, 78, 100}[i - 1], 100 * change);
      }
      rows +=
          fmt::format("| {} |{} {} |\n", pc, cells, falls ? "falls" : "**does not fall**: " + why);
    }
    md +=
        "\n## The peak against S_r (paper Fig. 14)\n\nThe peak deviatoric stress [MPa] of the "
        "triaxial tests (summary.json, every step): the paper's peaks fall as S_r rises at each "
        "confinement. A fall is a drop by more than 1 % (the quasi-static tolerance below).\n\n| "
        "P_c [MPa] | S_r 0 | 44 % | 78 % | 100 % | as S_r rises |\n"
        "|---|---|---|---|---|---|\n" +
        rows;
  }
  // What carries the load at the peak of the 600 MPa triaxial tests (docs/CALIBRATION.md, "What
  // the confined stage found"): read from the histories, so the report shows the mechanism.
  {
    std::string rows;
    std::vector<std::string> caps;  // the cap's asymptote of each run, from the keys it ran with
    for (const char* name : {"triaxial600_sr0", "triaxial600_sr100"}) {
      for (const auto& j : done)
        if (j.run.name == name)
          caps.push_back(fmt::format("{:.3g} MPa in {}", 1e-6 * j.cap_asymptote, name));
      const fs::path h = dir / "runs" / name / "history.csv";
      if (!fs::exists(h)) continue;
      try {
        const History t = History::read_csv(h);
        const auto &q = t.numbers("deviatoric_stress_MPa"),
                   &ea = t.numbers("deviatoric_axial_strain"), &cap = t.numbers("links_at_cap"),
                   &intact = t.numbers("intact_links"), &broken = t.numbers("broken_links"),
                   &contacts = t.numbers("contacts");
        const std::size_t k = deviatoric_peak(t).first;
        if (k == q.size() || cap.empty()) continue;
        rows += fmt::format(
            "| {} | {:.0f} | {:.4f} | {:.0f} of {:.0f} ({:.0f} %) | {:.0f} | {:.0f} |\n", name,
            q[k], ea[k], cap[k], intact[k], 100 * cap[k] / std::max(1.0, intact[k]), broken[k],
            contacts[k]);
      } catch (const InputError&) {
      }
    }
    if (!rows.empty()) {
      md +=
          "\nAt the peak of the 600 MPa triaxial tests (history row of the largest deviatoric "
          "stress): links "
          "sliding on their shear cap, broken links and frictional contacts. The cap's "
          "asymptote (1 + lambda(S_r)) C_0 is " +
          fmt::format("{}", fmt::join(caps, " and ")) +
          " with the C_0 and lambda these runs used. With the printed law nearly every link is "
          "at its cap there, and the deviatoric stress is carried by the normal forces of the "
          "link network, which lambda(S_r) does not change (docs/CALIBRATION.md).\n\n"
          "| run | peak q [MPa] | deviatoric axial strain | links at cap | broken links | contacts "
          "|\n"
          "|---|---|---|---|---|---|\n" +
          rows;
    }
  }
  md += "\n## Quasi-static honesty\n\n";
  if (!rate_checks.empty()) {
    md += fmt::format(
        "Each test type once more at half its rate (S_r = 0): a value is converged when halving "
        "the rate "
        "moves it by less than {:g} %. The strain at the largest stress moves along a flat top "
        "with any "
        "noise: the judged strain is the one where the curve first reaches 99 % of its peak, and "
        "only "
        "where the curve has a peak (the stress stays within 1 % of it over less than {:g} % of "
        "the "
        "strain at the peak); a plateau is judged by the curve's gap, the largest difference of "
        "the "
        "two curves' stresses at the same strain up to the peak over the peak. The argmax is shown "
        "for "
        "information.\n\n",
        100 * kRateTolerance, 100 * kFlatTop);
    md +=
        "| test | rate [1/s] | quantity | at the rate | at half | change | verdict "
        "|\n|---|---|---|---|---|---|---|\n";
    for (const auto& c : rate_checks) {
      for (const auto& r : c.rows) {
        const bool curve = r.quantity.rfind("curve", 0) == 0;
        md +=
            fmt::format("| {} | {} | {}{} | {} | {} | {} | {} |\n", c.test, fmt_value(c.rate),
                        r.quantity, r.note.empty() ? "" : " (" + r.note + ")",
                        curve ? "" : fmt_value(r.at_rate), curve ? "" : fmt_value(r.at_half),
                        std::isfinite(r.change) ? fmt::format("{:+.2f} %", 100 * r.change) : "n/a",
                        !r.judged ? "(information)" : (r.pass ? "converged" : "**NOT converged**"));
      }
    }
    int converged = 0;
    for (const auto& c : rate_checks) converged += c.pass ? 1 : 0;
    md += fmt::format("\n{} of {} test types converged.\n\n", converged, rate_checks.size());
  }
  md +=
      "Every run's own measure (summary.json, `quasi_static`): the median unbalanced-force ratio "
      "over its loading "
      "(after the ramp, up to the peak; quasi-static at or below 0.01, docs/OUTPUTS.md), the "
      "inertial number "
      "rate x d sqrt(rho / p) and the loading time in wave transits; the boundary ramp, density "
      "scaling and "
      "damping each run used.\n\n"
      "| run | rate [1/s] | median unbalanced-force ratio | quasi-static | inertial number | "
      "loading time [transits] "
      "| ramp [s] | density scaling | damping |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& j : done) {
    const auto s = summary_of(j.run.name);
    if (!s.is_object() || !s.contains("quasi_static")) continue;
    const auto& q = s["quasi_static"];
    md += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} |\n", j.run.name,
                      fmt_value(json_number(s, "strain_rate_per_s")),
                      fmt_value(json_number(q, "unbalanced_force_ratio_median")),
                      q.value("quasi_static", false) ? "yes" : "**no**",
                      fmt_value(json_number(q, "inertial_number")),
                      fmt_value(json_number(q, "loading_time_in_wave_transits")),
                      fmt_value(json_number(s, "ramp_time_s")),
                      fmt_value(json_number(s, "density_scaling")),
                      fmt_value(json_number(s, "damping")));
  }
  {
    // the values the runs used (their summary.json), not the shipped scenarios' defaults
    double damping_lo = INFINITY, damping_hi = -INFINITY, scaling_lo = INFINITY,
           scaling_hi = -INFINITY;
    for (const auto& j : done) {
      const auto s = summary_of(j.run.name);
      const double d = json_number(s, "damping"), f = json_number(s, "density_scaling");
      if (std::isfinite(d))
        damping_lo = std::min(damping_lo, d), damping_hi = std::max(damping_hi, d);
      if (std::isfinite(f))
        scaling_lo = std::min(scaling_lo, f), scaling_hi = std::max(scaling_hi, f);
    }
    auto span = [](double lo, double hi) {
      if (!std::isfinite(lo)) return std::string("not reported");
      return lo == hi ? fmt::format("{:g} on every run", lo)
                      : fmt::format("from {:g} to {:g} (see the table)", lo, hi);
    };
    md += fmt::format("\nCundall local damping: {}. Density scaling: {}.\n",
                      span(damping_lo, damping_hi),
                      scaling_lo == 1 && scaling_hi == 1 ? std::string("none (1 on every run)")
                                                         : span(scaling_lo, scaling_hi));
  }
  md +=
      "\nDensity scaling is not needed: for this rate-independent law with non-viscous (Cundall) "
      "damping, masses "
      "scaled by f at the rate r give the same positions step for step as no scaling at the rate r "
      "sqrt(f) "
      "(the leapfrog moves each sphere by dt^2 F / m per step, and dt grows as sqrt(f)); it saves "
      "no step for the "
      "same quasi-static quality (test `LabTests.DensityScalingIsARateChange`, "
      "docs/CALIBRATION.md).\n";
  // Failure patterns of the uniaxial tests (paper Fig. 10)
  {
    std::string rows;
    for (const char* name : {"uniaxial_tension_sr0", "uniaxial_tension_sr100",
                             "uniaxial_compression_sr0", "uniaxial_compression_sr100"}) {
      const auto s = summary_of(name);
      if (!s.is_object() || !s.contains("localisation")) continue;
      const auto& l = s["localisation"];
      std::string profile;
      for (const auto& v : l.value("broken_links_per_tenth", nlohmann::json::array()))
        profile += (profile.empty() ? "" : " ") + fmt::format("{:.0f}", v.get<double>());
      rows += fmt::format("| {} | {:.0f} | {:.0f}-{:.0f} mm | {:.2f} | {:.2f} | {} |\n", name,
                          json_number(l, "broken_links"), 1e3 * json_number(l, "band_low_m"),
                          1e3 * (json_number(l, "band_low_m") + json_number(l, "band_thickness_m")),
                          json_number(l, "broken_share_in_band"), json_number(l, "uniform_share"),
                          profile);
    }
    if (!rows.empty()) {
      md +=
          "\n## Failure patterns (paper Fig. 10)\n\n"
          "Broken links of the uniaxial tests by the spheres' initial height: the most damaged "
          "band two mean "
          "diameters thick, the share of the broken links in it (a single crack gives most of "
          "them; a uniform "
          "spread gives the band's share of the length), and the broken links per tenth of the "
          "height from the "
          "bottom (the boundary layers are the first and last 8 mm). Pictures: fig10_damage.png (a "
          "cut through "
          "the mid-plane) and the VTK files `runs/uniaxial_*_sr0/spheres.pvd` (field `damage`).\n\n"
          "| run | broken links | most damaged band | share in it | uniform share | per tenth of "
          "the height |\n"
          "|---|---|---|---|---|---|\n" +
          rows;
    }
  }
  md += "\n## Figures\n\n";
  if (plot_rc == 0) {
    for (const auto& e : fs::directory_iterator(dir))
      if (e.path().extension() == ".png" && e.path().filename().string().rfind("cmp_", 0) != 0)
        md += fmt::format("![{}]({})\n", e.path().stem().string(), e.path().filename().string());
  } else {
    md += fmt::format(
        "The plot script failed (status {}): see plots.log; the CSV histories are in runs/.\n",
        plot_rc);
  }
  md +=
      "\nVTK damage fields of the uniaxial tests (paper Fig. 10): "
      "`runs/uniaxial_tension_sr0/spheres.pvd` and "
      "`runs/uniaxial_compression_sr0/spheres.pvd` (field `damage`).\n";
  md += "\n## Runs\n\n| run | status | seconds |\n|---|---|---|\n";
  for (const auto& j : done)
    md += fmt::format("| {} | {} | {:.0f} |\n", j.run.name, j.status == 0 ? "ok" : "FAILED",
                      j.seconds);
  wall = std::chrono::duration<double>(Clock::now() - t0).count();
  summary["wall_time_s"] = wall;
  io::write_file_atomic(dir / "report.md", md);
  io::write_file_atomic(dir / "summary.json", summary.dump(2) + "\n");
  fmt::print("reproduce: {} of {} judged targets pass; {:.0f} s -> {}/report.md\n", passed, judged,
             wall, dir.string());
  int failed = 0;
  for (const auto& j : done) failed += j.status != 0 ? 1 : 0;
  const int status = failed == 0 ? 0 : 4;
  if (ranks > 1) comm.max(double(status));  // the other ranks end with it
  return {status, passed, judged};
}

}  // namespace

int reproduce(const CampaignOptions& opt) {
  if (opt.law != "both" && opt.law != "recommended" && opt.law != "printed")
    throw InputError(
        fmt::format("--law '{}': expected \"both\", \"recommended\" or \"printed\"", opt.law));
  const fs::path dir = opt.out_dir;
  const fs::path printed_dir = opt.law == "both" ? dir / "printed_law" : dir;
  for (const fs::path& d : {dir, printed_dir})
    if (fs::exists(d / "summary.json") && !opt.force)
      throw InputError(fmt::format(
          "--out '{}' already holds a campaign; choose another directory or pass --force",
          dir.string()));
  const fs::path variant = opt.data_dir / "scenarios" / "variants" / "printed_law.toml";
  const std::vector<std::string> printed_sets = variant_overrides(variant);
  if (opt.law == "printed") return run_campaign(opt, dir, printed_sets, "printed law").status;
  const CampaignOutcome rec = run_campaign(opt, dir, {}, "recommended model");
  if (opt.law == "recommended") return rec.status;
  const CampaignOutcome pr = run_campaign(opt, printed_dir, printed_sets, "printed law");
  const int status = std::max(rec.status, pr.status);
  if (parallel::Comm::world().rank() != 0) return status;

  // Both side by side (scripts/compare_campaigns.py): DIR/comparison.md and DIR/cmp_*.png, the
  // paper's Figs. 11-15 with both laws and the targets' bands, appended to DIR/report.md.
  const fs::path script = opt.data_dir / "scripts" / "compare_campaigns.py";
  int rc = -1;
  try {
    const pid_t pid = spawn_child({opt.python, script.string(), printed_dir.string(), dir.string(),
                                   dir.string(), opt.targets.string()},
                                  dir / "compare.log", false);
    int st = 0;
    if (::waitpid(pid, &st, 0) == pid) rc = child_exit_status(st);
  } catch (const std::runtime_error& e) {
    io::write_file_atomic(dir / "compare.log", std::string(e.what()) + "\n");
  }
  std::string md;
  {
    std::ifstream in(dir / "report.md");
    std::stringstream ss;
    ss << in.rdbuf();
    md = ss.str();
  }
  md += fmt::format(
      "\n## The printed law beside it\n\nThe same campaign with the law exactly as the paper "
      "prints it (scenarios/variants/printed_law.toml: 12 links per sphere, params/r30a7.toml, "
      "the printed water, no shear-enhanced compaction), in printed_law/ (its own report.md): {} "
      "of {} judged targets pass, against {} of {} for the recommended model above.\n\n",
      pr.passed, pr.judged, rec.passed, rec.judged);
  std::string cmp;
  if (rc == 0) {
    std::ifstream in(dir / "comparison.md");
    std::string line;
    bool first = true;
    while (std::getline(in, line)) {
      if (first && line.rfind("# ", 0) == 0) {  // its title: this section's heading says it
        first = false;
        continue;
      }
      first = false;
      cmp += line + "\n";
    }
  }
  md += !cmp.empty() ? cmp
                     : fmt::format(
                           "The comparison script failed (status {}): see compare.log; both "
                           "campaigns' files are complete.\n",
                           rc);
  io::write_file_atomic(dir / "report.md", md);
  nlohmann::json summary = read_json_or_null(dir / "summary.json");
  if (summary.is_object()) {
    summary["printed_law"] = {{"dir", "printed_law"},
                              {"passed", pr.passed},
                              {"judged", pr.judged},
                              {"status", pr.status}};
    io::write_file_atomic(dir / "summary.json", summary.dump(2) + "\n");
  }
  fmt::print("reproduce: recommended model {} of {}, printed law {} of {} judged targets -> {}\n",
             rec.passed, rec.judged, pr.passed, pr.judged, (dir / "report.md").string());
  return status;
}

}  // namespace satdem
