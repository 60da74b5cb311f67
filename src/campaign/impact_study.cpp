#include "campaign/impact_study.hpp"

#include <fmt/format.h>
#include <sys/wait.h>
#include <unistd.h>

#include <toml++/toml.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "campaign/child_process.hpp"
#include "campaign/json_read.hpp"
#include "campaign/penetration.hpp"
#include "core/error.hpp"
#include "io/atomic_file.hpp"
#include "model/projectile.hpp"
#include "run/run.hpp"
#include "sample/sample_cache.hpp"
#include "scenario/scenario.hpp"

namespace satdem {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

const std::vector<ImpactStudyCase>& impact_study_cases() {
  static const std::vector<ImpactStudyCase> cases = {
      {"sr0", "S_r = 0 (dry)", {"material.saturation=0"}},
      {"sr50", "S_r = 0.5", {"material.saturation=0.5"}},
      {"sr100", "S_r = 1 (saturated)", {"material.saturation=1"}},
      {"skin",
       "dry 20 mm skin on a saturated core",
       {"material.saturation=1", "material.skin_saturation=0", "material.skin_thickness_m=0.02"}},
  };
  return cases;
}

std::vector<double> impact_study_velocities(bool quick) {
  if (quick) return {300, 600, 900};
  std::vector<double> v;
  for (int k = 2; k <= 10; ++k) v.push_back(100.0 * k);
  return v;
}

std::vector<double> impact_study_thick_velocities(bool quick) {
  if (quick) return {200, 300};
  return impact_study_velocities(false);
}

namespace {

/// The keys the study sets for each run: a user's --set of one of them would make every run of
/// a sweep the same.
const std::vector<std::string> kSweptKeys = {"projectile.velocity_m_s", "material.saturation",
                                             "material.skin_saturation",
                                             "material.skin_thickness_m"};

/// The quick study's slab (the tutorial's) and the lateral size of its thick target.
constexpr double kQuickSlab[3] = {0.2, 0.2, 0.06};
constexpr double kQuickThickLateral = 0.15;

/// A slab run lasts this many times the flight of the projectile's length plus the slab's
/// thickness at the striking speed (it ends earlier, once the projectile has left the target,
/// rebounded or stopped): a projectile that perforates at half its striking speed on average
/// still leaves the target within it.
constexpr double kSlabDurationFactor = 2.0;
/// A thick-target run lasts this many times the time to rest under Forrestal's force law (it ends
/// earlier if the projectile comes to rest). The discrete target stops the projectile more slowly
/// than the equation: at 1.5 times that time, the quick study's 200 m/s runs still moved at 15-24 %
/// of their striking speed, and slowed by about 9 m/s per 0.12 ms (2026-12-17), so that reaching
/// a tenth of it takes about twice Forrestal's time; 2.5 leaves a margin.
constexpr double kThickDurationFactor = 2.5;
/// The automatic thick target: this many times Forrestal's depth at the fastest speed of the sweep,
/// one target for every speed. A target sized for each speed by the equation was too thin at the
/// low speeds, where the discrete target lets the projectile deeper than the equation: at
/// 200 m/s, 150 mm thick (twice 73 mm), the rear face failed over 109-122 mm and the projectile
/// went deeper than at 300 m/s into 270 mm (the quick study, 2026-12-17).
constexpr double kThickDepthFactor = 2.0;
/// The penetration depth of a thick-target run: the tip's depth when the projectile's speed first
/// falls to this fraction of its striking speed, 99 % of its kinetic energy spent
/// (depth_at_speed()). The projectile does not come to rest in the discrete target: once stopped
/// it creeps on through the loose spheres ahead of its nose (0.5 kg at 300 m/s, dry: at about 6 %
/// of its speed from 0.8 ms to the end at 1.2 ms, 5 mm more), so the deepest reach grows with
/// the run's length. A run that never slowed that far gives its deepest reach, marked *still
/// moving* (a lower bound).
constexpr double kSlowedFraction = 0.1;
/// --quick runs the thick target for these cases only (the two ends of S_r), unless --cases
/// names them.
const std::vector<std::string> kQuickThickCases = {"sr0", "sr100"};

struct StudyRun {
  std::string name;
  std::string sweep;  ///< "perforation" or "thick"
  std::string case_name;
  double velocity = 0;            ///< striking speed asked for [m/s]
  double thickness = 0;           ///< the target's thickness [m]
  double duration = 0;            ///< test.duration_s it ran with [s]
  std::vector<std::string> sets;  ///< every --set of its `satdem run`, in order
  double weight = 0;              ///< the cost estimate: target volume x duration
  double seconds = 0;
  int status = -1;
  std::string sample_key;  ///< its packing's cache name ("" when it loads a sample file)
};

std::string key_of(const std::string& set) { return set.substr(0, set.find('=')); }

bool starts_with(const std::string& s, const std::string& prefix) {
  return s.rfind(prefix, 0) == 0;
}

std::string fmt_or(double v, const char* format_spec, const std::string& none = "-") {
  if (!std::isfinite(v)) return none;
  return fmt::format(fmt::runtime(format_spec), v);
}

/// The speeds of an option, checked: each a finite speed above 0, none twice; returned in
/// increasing order.
std::vector<double> checked_speeds(std::vector<double> v, const char* option) {
  for (double x : v)
    if (!std::isfinite(x) || x <= 0)
      throw InputError(fmt::format(
          "{}: {:g} is not a striking speed: each must be a number of m/s in (0, inf), e.g. {} "
          "200,400,600",
          option, x, option));
  std::sort(v.begin(), v.end());
  for (std::size_t i = 1; i < v.size(); ++i)
    if (v[i] == v[i - 1])
      throw InputError(fmt::format("{}: {:g} m/s is given twice", option, v[i]));
  return v;
}

/// A relative file of a user's --set is the user's, taken relative to the working directory (the
/// runs read the scenario from elsewhere).
std::string absolute_file_set(const std::string& o) {
  for (const char* key : {"material.params_file=", "sample.file=", "material.saturation_file="}) {
    const std::string k = key;
    if (!starts_with(o, k)) continue;
    std::string value = o.substr(k.size());
    // a TOML string may come quoted
    if (value.size() >= 2 && value.front() == '"' && value.back() == '"')
      value = value.substr(1, value.size() - 2);
    if (!value.empty() && fs::path(value).is_relative())
      return k + "\"" + fs::absolute(value).string() + "\"";
  }
  return o;
}

std::string vec_set(const char* key, double x, double y, double z) {
  return fmt::format("{}=[{:.17g},{:.17g},{:.17g}]", key, x, y, z);
}

double f_c_of(const fs::path& targets) {
  toml::table t;
  try {
    t = toml::parse_file(targets.string());
  } catch (const toml::parse_error& e) {
    throw InputError(
        fmt::format("--targets {}: not valid TOML: {}", targets.string(), e.description()));
  }
  const auto v = t["uniaxial"]["compressive_strength_MPa"]["value"].value<double>();
  if (!v || !(*v > 0))
    throw InputError(fmt::format(
        "--targets {}: no [uniaxial] compressive_strength_MPa = {{ value = ... }} above 0 (the "
        "concrete's f_c for Forrestal's equation)",
        targets.string()));
  return *v;
}

/// The speed and the tip's depth of each row of a run's projectile.csv (empty if unreadable).
std::pair<std::vector<double>, std::vector<double>> read_track(const fs::path& csv) {
  std::pair<std::vector<double>, std::vector<double>> out;
  std::ifstream in(csv);
  std::string line;
  if (!std::getline(in, line)) return out;
  auto cells = [](const std::string& l) {
    std::vector<std::string> c;
    std::size_t start = 0;
    for (std::size_t k = 0; k <= l.size(); ++k)
      if (k == l.size() || l[k] == ',') c.push_back(l.substr(start, k - start)), start = k + 1;
    return c;
  };
  const auto header = cells(line);
  const auto at = [&](const char* name) {
    return std::size_t(std::find(header.begin(), header.end(), name) - header.begin());
  };
  const std::size_t is = at("speed_m_s"), id = at("depth_m");
  if (is >= header.size() || id >= header.size()) return out;
  while (std::getline(in, line)) {
    const auto c = cells(line);
    if (c.size() != header.size()) break;
    try {
      out.first.push_back(std::stod(c[is]));
      out.second.push_back(std::stod(c[id]));
    } catch (const std::exception&) {
      break;
    }
  }
  return out;
}

/// Points of a curve for the figures: v from lo to hi in n steps, where f(v) is finite.
template <class F>
nlohmann::json curve(double lo, double hi, int n, F f) {
  nlohmann::json c = nlohmann::json::array();
  for (int k = 0; k <= n; ++k) {
    const double v = lo + (hi - lo) * k / n;
    const double y = f(v);
    if (std::isfinite(y)) c.push_back({v, y});
  }
  return c;
}

}  // namespace

int impact_study(const ImpactStudyOptions& opt) {
  const auto t0 = Clock::now();
  const fs::path dir = opt.out_dir;
  if (dir.empty()) throw InputError("--out: an output directory is required");
  if (fs::exists(dir / "summary.json") && !opt.force)
    throw InputError(fmt::format(
        "--out '{}' already holds an impact study; choose another directory or pass --force",
        dir.string()));
  if (!fs::exists(opt.targets))
    throw InputError(fmt::format("--targets: file '{}' does not exist", opt.targets.string()));
  if (!(opt.thick_thickness >= 0) || !std::isfinite(opt.thick_thickness))
    throw InputError(fmt::format(
        "--thick-m: {:g} is not a thickness: a number of metres in (0, inf), or 0 for the "
        "automatic one",
        opt.thick_thickness));
  const std::vector<double> velocities = checked_speeds(
      opt.velocities.empty() ? impact_study_velocities(opt.quick) : opt.velocities, "--velocities");
  const std::vector<double> thick_velocities =
      opt.thick
          ? checked_speeds(opt.thick_velocities.empty() ? impact_study_thick_velocities(opt.quick)
                                                        : opt.thick_velocities,
                           "--thick-velocities")
          : std::vector<double>{};
  std::vector<ImpactStudyCase> cases;
  {
    std::string allowed;
    for (const auto& c : impact_study_cases()) allowed += (allowed.empty() ? "" : ", ") + c.name;
    if (opt.cases.empty()) cases = impact_study_cases();
    for (const auto& name : opt.cases) {
      auto it = std::find_if(impact_study_cases().begin(), impact_study_cases().end(),
                             [&](const ImpactStudyCase& c) { return c.name == name; });
      if (it == impact_study_cases().end())
        throw InputError(
            fmt::format("--cases: unknown saturation case '{}'; the cases are {}", name, allowed));
      for (const auto& c : cases)
        if (c.name == name) throw InputError(fmt::format("--cases: '{}' is given twice", name));
      cases.push_back(*it);
    }
  }

  // The user's keys: after the study's own, before the swept ones, which they may not set.
  std::vector<std::string> user_sets;
  bool user_duration = false, user_size = false;
  for (const auto& o : opt.overrides) {
    const std::string key = key_of(o);
    for (const auto& swept : kSweptKeys)
      if (key == swept)
        throw InputError(fmt::format(
            "impact-study --set {}: the study sets this key in every run ({}); choose the "
            "striking speeds with --velocities and the saturation with --cases",
            o, key == "projectile.velocity_m_s" ? "the sweep" : "the saturation cases"));
    user_duration |= key == "test.duration_s";
    user_size |= key == "sample.size_m";
    user_sets.push_back(absolute_file_set(o));
  }
  std::vector<std::string> base = {"output.vtk_every=0", "output.vtk_links=false",
                                   "output.progress=false"};
  if (opt.quick)
    base.push_back(vec_set("sample.size_m", kQuickSlab[0], kQuickSlab[1], kQuickSlab[2]));
  auto checked = [&](const std::vector<std::string>& sets) {
    try {
      return load_scenario(opt.scenario, sets);
    } catch (const InputError& e) {
      throw InputError(
          fmt::format("impact-study{}: {}", user_sets.empty() ? "" : " --set", e.what()));
    }
  };
  std::vector<std::string> base_sets = base;
  base_sets.insert(base_sets.end(), user_sets.begin(), user_sets.end());
  const Scenario scen = checked(base_sets);
  if (scen.test.type != TestType::Impact)
    throw InputError(fmt::format("--scenario {}: a {} test; the study needs test.type = \"impact\"",
                                 opt.scenario.string(), to_string(scen.test.type)));
  if (opt.thick && !scen.sample_file.empty())
    throw InputError(
        "impact-study --set sample.file: the thick target is generated with its own thickness; "
        "pass --no-thick to study a loaded sample");
  const ImpactSpec& im = scen.test.impact;
  const Vec3 dir_u = im.velocity / im.velocity.norm();
  const model::ProjectileShape& shape = im.shape;
  const double slab_h = scen.size[2];
  const bool ogive = shape.nose == model::ProjectileNose::Ogive;
  const double fc_MPa = f_c_of(opt.targets);
  const ForrestalInput forrestal_in{im.mass, shape.diameter, shape.crh, scen.density, 1e6 * fc_MPa};
  auto forrestal = [&](double v) { return forrestal_penetration(forrestal_in, v); };

  // The runs, every scenario loaded with its keys here so that a bad one stops the study before
  // anything runs.
  std::vector<StudyRun> runs;
  auto add = [&](const std::string& sweep, const ImpactStudyCase& c, double v, double thickness,
                 double lateral_x, double lateral_y, double duration) {
    StudyRun r;
    r.sweep = sweep;
    r.case_name = c.name;
    r.velocity = v;
    r.thickness = thickness;
    r.name = fmt::format("{}_{}_v{:g}", sweep, c.name, v);
    r.sets = base;
    if (!user_duration) r.sets.push_back(fmt::format("test.duration_s={:.9g}", duration));
    r.sets.insert(r.sets.end(), user_sets.begin(), user_sets.end());
    if (sweep == "thick")
      r.sets.push_back(vec_set("sample.size_m", lateral_x, lateral_y, thickness));
    r.sets.insert(r.sets.end(), c.sets.begin(), c.sets.end());
    r.sets.push_back(vec_set("projectile.velocity_m_s", v * dir_u[0], v * dir_u[1], v * dir_u[2]));
    const Scenario s = checked(r.sets);
    r.duration = s.test.impact.duration;
    r.weight = s.size[0] * s.size[1] * s.size[2] * r.duration;
    if (s.sample_file.empty()) r.sample_key = sample::sample_cache_name(packing_spec(s));
    runs.push_back(r);
  };
  for (const auto& c : cases)
    for (double v : velocities)
      add("perforation", c, v, slab_h, scen.size[0], scen.size[1],
          kSlabDurationFactor * (slab_h / std::abs(dir_u[2]) + shape.length) / v);
  const double thick_x = opt.quick && !user_size ? kQuickThickLateral : scen.size[0];
  const double thick_y = opt.quick && !user_size ? kQuickThickLateral : scen.size[1];
  double thick_h = opt.thick_thickness;
  if (thick_h <= 0 && !thick_velocities.empty()) {
    // below the cratering region (no value of the equation): the region's depth 4a
    const ForrestalResult f = forrestal(thick_velocities.back());
    const double depth = std::isfinite(f.depth) ? f.depth : 2 * shape.diameter;
    thick_h = std::max(slab_h, 0.01 * std::ceil(100 * kThickDepthFactor * depth - 1e-9));
  }
  for (const auto& c : cases) {
    if (opt.quick && opt.cases.empty() &&
        std::find(kQuickThickCases.begin(), kQuickThickCases.end(), c.name) ==
            kQuickThickCases.end())
      continue;
    for (double v : thick_velocities) {
      const ForrestalResult f = forrestal(v);
      const double duration = std::isfinite(f.time)
                                  ? kThickDurationFactor * f.time
                                  : kSlabDurationFactor * (2 * shape.diameter + shape.length) / v;
      add("thick", c, v, thick_h, thick_x, thick_y, duration);
    }
  }
  // the costly runs first, so that every core stays busy to the end
  std::vector<StudyRun> order = runs;
  std::stable_sort(order.begin(), order.end(),
                   [](const StudyRun& a, const StudyRun& b) { return a.weight > b.weight; });

  fs::create_directories(dir / "runs");
  const fs::path cache = opt.sample_cache_dir.empty() ? dir / "sample-cache" : opt.sample_cache_dir;
  fs::create_directories(cache);
  // On several MPI ranks (mpirun -np N satdem impact-study) rank 0 makes the packings, the runs
  // are shared out over the ranks (run_children_on_ranks) and rank 0 writes the results from the
  // runs' folders (a file system every rank sees; docs/PARALLEL.md).
  const parallel::Comm comm = parallel::Comm::world();
  // 1. Each target's packing once, into the cache every run then reads.
  std::string packing_error;
  if (comm.rank() == 0) try {
      std::set<std::string> done;
      std::size_t count = 0, total = 0;
      {
        std::set<std::string> keys;
        for (const auto& r : runs)
          if (!r.sample_key.empty()) keys.insert(r.sample_key);
        total = keys.size();
      }
      for (const auto& r : order) {
        if (r.sample_key.empty() || !done.insert(r.sample_key).second) continue;
        const Scenario s = checked(r.sets);
        // the packing by cells is made by each run itself, over its ranks (no cache)
        if (s.sample_file.empty() && s.generator == "cells") continue;
        fmt::print(stderr, "impact-study: target {}/{} ({:g} x {:g} x {:g} m) ...\n", ++count,
                   total, s.size[0], s.size[1], s.size[2]);
        std::fflush(stderr);
        const sample::Sample smp = sample::cached_generate_sample(packing_spec(s), cache);
        fmt::print(stderr, "impact-study: target {}/{}: {} spheres\n", count, total,
                   smp.centers.size());
      }
    } catch (const std::exception& e) {
      packing_error = e.what();
    }
  if (comm.max(packing_error.empty() ? 0.0 : 1.0) > 0)  // every rank waits for the packings
    throw std::runtime_error(packing_error.empty() ? "impact-study: rank 0 could not make a packing"
                                                   : packing_error);

  // 2. The runs, `jobs` at a time.
  const std::string self = "/proc/self/exe";
  const auto thick_runs = static_cast<std::size_t>(std::count_if(
      order.begin(), order.end(), [](const StudyRun& r) { return r.sweep == "thick"; }));
  fmt::print(stderr, "impact-study: {} runs ({} slab, {} thick target), {} at a time -> {}\n",
             order.size(), order.size() - thick_runs, thick_runs, std::max(1, opt.jobs),
             dir.string());
  std::fflush(stderr);
  std::vector<ChildJob> children;
  for (const StudyRun& r : order) {
    ChildJob c;
    c.name = r.name;
    c.args = {
        self,      "run",     opt.scenario.string(), "--out", (dir / "runs" / r.name).string(),
        "--force", "--quiet", "--no-plots"};
    for (const auto& o : r.sets) {
      c.args.push_back("--set");
      c.args.push_back(o);
    }
    c.log = dir / "runs" / (r.name + ".log");
    c.env = {"SATDEM_SAMPLE_CACHE=" + fs::absolute(cache).string()};
    c.weight = r.weight;
    children.push_back(std::move(c));
  }
  const ChildRuns ran = run_children_on_ranks(children, opt.jobs, stderr, "impact-study", comm);
  if (comm.rank() != 0) return static_cast<int>(comm.max(0.0));  // rank 0's exit status
  std::map<std::string, StudyRun> finished;
  for (std::size_t i : ran.ended) {
    StudyRun r = order[i];
    r.seconds = ran.results[i].seconds;
    r.status = ran.results[i].status;
    finished[r.name] = std::move(r);
  }

  // 3. Results, in the order of the runs' list (case, then speed).
  nlohmann::json run_rows = nlohmann::json::array();
  std::map<std::string, std::vector<ResidualPoint>> points;
  int failed = 0;
  for (const auto& r0 : runs) {
    const StudyRun& r = finished.count(r0.name) ? finished.at(r0.name) : r0;
    const nlohmann::json s = read_json_or_null(dir / "runs" / r.name / "summary.json");
    nlohmann::json row = {{"name", r.name},
                          {"sweep", r.sweep},
                          {"case", r.case_name},
                          {"velocity_m_s", r.velocity},
                          {"target_thickness_m", r.thickness},
                          {"duration_s", r.duration},
                          {"exit_status", r.status}};
    const bool ok = r.status == 0 && s.is_object() && s.contains("perforated");
    row["completed"] = ok;
    if (!ok) ++failed;
    if (s.is_object()) {
      for (const char* key :
           {"striking_velocity_m_s", "residual_velocity_m_s", "penetration_depth_m",
            "front_crater_diameter_m", "rear_crater_diameter_m", "ejected_mass_kg", "broken_links",
            "initial_links", "spheres", "steps"})
        row[key] = finite_or_null(json_number(s, key));
      for (const char* key : {"perforated", "left_target"})
        row[key] = s.contains(key) ? s[key] : nlohmann::json();
      row["end_reason"] = s.value("end_reason", "");
      double speed = std::nan("");
      if (s.contains("final_velocity_m_s") && s["final_velocity_m_s"].is_array()) {
        double q = 0;
        for (const auto& c : s["final_velocity_m_s"]) q += c.get<double>() * c.get<double>();
        speed = std::sqrt(q);
      }
      row["final_speed_m_s"] = finite_or_null(speed);
    }
    if (r.sweep == "thick") {
      // the depth where the projectile had slowed to a tenth of its speed (kSlowedFraction)
      const auto track = read_track(dir / "runs" / r.name / "projectile.csv");
      const double d = depth_at_speed(track.first, track.second, kSlowedFraction * r.velocity);
      row["depth_at_tenth_speed_m"] = finite_or_null(d);
      row["still_moving"] = ok && !std::isfinite(d);
    }
    if (r.sweep == "thick" && ogive) {
      const ForrestalResult f = forrestal(r.velocity);
      row["forrestal_depth_m"] = finite_or_null(f.depth);
    }
    if (ok && r.sweep == "perforation")
      points[r.case_name].push_back({json_number(s, "striking_velocity_m_s"),
                                     json_number(s, "residual_velocity_m_s"),
                                     s["perforated"].get<bool>()});
    run_rows.push_back(row);
  }
  const double v_top = 1.05 * velocities.back();
  const double v_top_thick =
      1.05 * (thick_velocities.empty() ? velocities.back() : thick_velocities.back());
  nlohmann::json fits = nlohmann::json::object();
  std::map<std::string, RechtIpsonFit> fit_of;
  for (const auto& c : cases) {
    const RechtIpsonFit f = fit_recht_ipson(points[c.name], 2.0);
    fit_of[c.name] = f;
    nlohmann::json j = {{"p", f.p},
                        {"runs", f.points},
                        {"perforating_runs", f.perforating},
                        {"fitted", f.fitted},
                        {"fastest_not_perforating_m_s", finite_or_null(f.bound_low)},
                        {"slowest_perforating_m_s", finite_or_null(f.bound_high)},
                        {"runs_consistent", f.consistent},
                        {"note", f.note}};
    if (f.fitted) {
      j["a"] = f.a;
      j["ballistic_limit_m_s"] = f.v_bl;
      j["rms_residual_m_s"] = f.rms_residual;
      j["max_residual_m_s"] = f.max_residual;
      j["ballistic_limit_at_bound"] = f.v_bl_at_bound;
      j["curve"] = curve(0, v_top, 200, [&](double v) { return recht_ipson(v, f.a, f.v_bl, f.p); });
    }
    fits[c.name] = j;
  }
  nlohmann::json fj = {{"reference",
                        "Forrestal, Altman, Cargile and Hanchak (1994), Int. J. Impact Eng. 15(4) "
                        "395-405; S from Frew, Hanchak, Green and Forrestal (1998)"},
                       {"applies", ogive}};
  // the discrete target's mass per volume: the spheres' density times the packing's compacity
  // (of a thick target when there is one, the slab's otherwise)
  const double bulk_density =
      scen.density *
      json_number(read_json_or_null(dir / "runs" / runs.back().name / "summary.json"), "compacity");
  if (ogive) {
    const ForrestalResult f0 = forrestal(velocities.front());
    fj["inputs"] = {
        {"mass_kg", im.mass},
        {"shank_radius_m", 0.5 * shape.diameter},
        {"crh", shape.crh},
        {"density_kg_m3", scen.density},
        {"f_c_MPa", fc_MPa},
        {"f_c_source", opt.targets.filename().string() + " [uniaxial] compressive_strength_MPa"},
        {"N", f0.N},
        {"S", f0.S}};
    // the lowest speed with a tunnel: m V_s^2 = 4 pi a^3 S f_c
    const double a = 0.5 * shape.diameter;
    const double v_min =
        std::sqrt(4 * 3.14159265358979323846 * a * a * a * f0.S * 1e6 * fc_MPa / im.mass);
    fj["lowest_speed_m_s"] = v_min;
    fj["curve"] = curve(v_min, std::max(v_min, v_top_thick), 200,
                        [&](double v) { return forrestal(v).depth; });
    if (std::isfinite(bulk_density) && !thick_velocities.empty()) {
      ForrestalInput light = forrestal_in;
      light.density = bulk_density;
      fj["target_bulk_density_kg_m3"] = bulk_density;
      fj["depth_at_fastest_thick_speed_m"] =
          finite_or_null(forrestal(thick_velocities.back()).depth);
      fj["depth_at_fastest_thick_speed_with_bulk_density_m"] =
          finite_or_null(forrestal_penetration(light, thick_velocities.back()).depth);
    }
  }
  nlohmann::json case_rows = nlohmann::json::array();
  for (const auto& c : cases)
    case_rows.push_back({{"name", c.name}, {"label", c.label}, {"sets", c.sets}});
  nlohmann::json summary = {{"study", opt.quick ? "quick" : "full"},
                            {"scenario", opt.scenario.string()},
                            {"overrides", user_sets},
                            {"cases", case_rows},
                            {"velocities_m_s", velocities},
                            {"thick_velocities_m_s", thick_velocities},
                            {"slab_size_m", {scen.size[0], scen.size[1], scen.size[2]}},
                            {"thick_size_m", {thick_x, thick_y, thick_h}},
                            {"projectile",
                             {{"shape", model::to_string(shape.nose)},
                              {"mass_kg", im.mass},
                              {"diameter_m", shape.diameter},
                              {"length_m", shape.length},
                              {"crh", ogive ? nlohmann::json(shape.crh) : nlohmann::json()}}},
                            {"runs", run_rows},
                            {"recht_ipson", fits},
                            {"forrestal", fj},
                            {"failed_runs", failed}};
  io::write_file_atomic(dir / "summary.json", summary.dump(2) + "\n");

  // 4. Figures (python3-matplotlib from Debian).
  const fs::path script = opt.data_dir / "scripts" / "plot_impact_study.py";
  int plot_rc = -1;  // -1: the interpreter could not be started
  try {
    const pid_t pid =
        spawn_child({opt.python, script.string(), dir.string()}, dir / "plots.log", false);
    int st = 0;
    if (::waitpid(pid, &st, 0) == pid) plot_rc = child_exit_status(st);
  } catch (const std::runtime_error& e) {
    io::write_file_atomic(dir / "plots.log", std::string(e.what()) + "\n");
  }

  // 5. The report.
  const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
  std::string md = fmt::format("# satdem impact-study: {} study\n\n", opt.quick ? "quick" : "full");
  md += fmt::format(
      "{} runs in {:.0f} s with {} at a time{}. Scenario `{}`; the projectile: {}, {:g} kg, "
      "{:g} mm diameter, {:g} mm long{}; striking normal to the top face unless the scenario says "
      "otherwise.\n\n",
      runs.size(), wall, std::max(1, opt.jobs),
      failed ? fmt::format(" (**{} did not complete**: see their rows and logs)", failed) : "",
      opt.scenario.filename().string(), model::to_string(shape.nose), im.mass, 1e3 * shape.diameter,
      1e3 * shape.length, ogive ? fmt::format(", caliber-radius-head {:g}", shape.crh) : "");
  if (!user_sets.empty()) {
    md += "Every run with `--set`:";
    for (const auto& o : user_sets) md += fmt::format(" `{}`", o);
    md += ".\n\n";
  }
  md += fmt::format(
      "The slab: {:g} x {:g} x {:g} m. Each slab run lasts {:g} times the flight of the slab's "
      "thickness plus the projectile's length at its striking speed{}, and ends earlier once the "
      "projectile has left the target (its whole body through the rear face, touching nothing), "
      "rebounded or come to rest. Residual velocity: the projectile's speed at the end of a "
      "perforating run, 0 otherwise (a run marked *in target* ended with the projectile still in "
      "the hole: its residual velocity was still falling).\n\n",
      scen.size[0], scen.size[1], scen.size[2], kSlabDurationFactor,
      user_duration ? " (here: the user's test.duration_s)" : "");
  md += "Saturation cases:";
  for (const auto& c : cases) {
    md += fmt::format(" **{}** {} (", c.name, c.label);
    for (std::size_t k = 0; k < c.sets.size(); ++k)
      md += fmt::format("{}`{}`", k ? ", " : "", c.sets[k]);
    md += ");";
  }
  md.back() = '.';
  md += "\n\n## Residual velocity and ballistic limit\n\n";
  md +=
      "The Recht-Ipson curve v_r = a (v_s^p - v_bl^p)^(1/p) for v_s > v_bl, 0 below, fitted by "
      "least squares with **p = 2** fixed (the classical form; a and the ballistic limit v_bl "
      "fitted) over every slab run of the case (a non-perforating run counts with v_r = 0), with "
      "v_bl kept between the fastest non-perforating and the slowest perforating run. The fit "
      "residual is the root mean square of v_r - fit over the case's runs. With fewer than 2 "
      "perforating runs there is no fit: the runs bound v_bl.\n\n";
  std::map<std::string, std::vector<const nlohmann::json*>> rows_of;
  for (const auto& row : run_rows)
    rows_of[row["sweep"].get<std::string>() + "/" + row["case"].get<std::string>()].push_back(&row);
  auto cell = [](const nlohmann::json& row, const char* key, const char* spec, double scale = 1) {
    return row.contains(key) && row[key].is_number()
               ? fmt::format(fmt::runtime(spec), scale * row[key].get<double>())
               : std::string("-");
  };
  auto yesno = [](const nlohmann::json& row, const char* key) {
    return row.contains(key) && row[key].is_boolean() ? (row[key].get<bool>() ? "yes" : "no") : "-";
  };
  for (const auto& c : cases) {
    const RechtIpsonFit& f = fit_of[c.name];
    md += fmt::format("### {}: {}\n\n", c.name, c.label);
    md +=
        "| striking [m/s] | residual [m/s] | perforated | left target | tip's deepest [mm] | "
        "front crater [mm] | rear crater [mm] | ejected [kg] | end |\n"
        "|---|---|---|---|---|---|---|---|---|\n";
    for (const nlohmann::json* row : rows_of["perforation/" + c.name]) {
      const auto& r = *row;
      md += fmt::format(
          "| {} | {} | {} | {} | {} | {} | {} | {} | {} |\n", cell(r, "velocity_m_s", "{:g}"),
          cell(r, "residual_velocity_m_s", "{:.1f}"), yesno(r, "perforated"),
          r.value("perforated", false) && !r.value("left_target", false) ? "no (*in target*)"
                                                                         : yesno(r, "left_target"),
          cell(r, "penetration_depth_m", "{:.1f}", 1e3),
          cell(r, "front_crater_diameter_m", "{:.0f}", 1e3),
          cell(r, "rear_crater_diameter_m", "{:.0f}", 1e3), cell(r, "ejected_mass_kg", "{:.3f}"),
          r.value("completed", false)
              ? r.value("end_reason", "")
              : fmt::format("**FAILED** (status {}, runs/{}.log)", r["exit_status"].get<int>(),
                            r["name"].get<std::string>()));
    }
    md += "\n";
    if (f.fitted) {
      md += fmt::format(
          "Fit (p = 2): **v_bl = {:.1f} m/s**, a = {:.4f}; residual {:.2f} m/s rms, {:.2f} m/s at "
          "most, over {} runs ({} perforating).",
          f.v_bl, f.a, f.rms_residual, f.max_residual, f.points, f.perforating);
      if (!f.note.empty()) md += " Note: " + f.note + ".";
      md += "\n\n";
    } else {
      md += fmt::format("The fit is not possible: {}. ", f.note);
      if (std::isfinite(f.bound_low) && std::isfinite(f.bound_high) && f.consistent)
        md += fmt::format(
            "The ballistic limit lies between {:g} m/s (no perforation) and {:g} m/s "
            "(perforation).\n\n",
            f.bound_low, f.bound_high);
      else if (std::isfinite(f.bound_high))
        md += fmt::format("The ballistic limit is below {:g} m/s (the slowest run perforated).\n\n",
                          f.bound_high);
      else if (std::isfinite(f.bound_low))
        md += fmt::format("The ballistic limit is above {:g} m/s (no run perforated).\n\n",
                          f.bound_low);
      else
        md += "No run completed.\n\n";
    }
  }
  md +=
      "| case | ballistic limit v_bl [m/s] | a | fit residual (rms) [m/s] | perforating runs |\n"
      "|---|---|---|---|---|\n";
  for (const auto& c : cases) {
    const RechtIpsonFit& f = fit_of[c.name];
    if (f.fitted)
      md += fmt::format("| {} | {:.1f} | {:.4f} | {:.2f} | {} of {} |\n", c.name, f.v_bl, f.a,
                        f.rms_residual, f.perforating, f.points);
    else
      md += fmt::format("| {} | no fit: in ({}, {}) | - | - | {} of {} |\n", c.name,
                        fmt_or(f.bound_low, "{:g}", "0"), fmt_or(f.bound_high, "{:g}", "inf"),
                        f.perforating, f.points);
  }
  if (opt.thick) {
    md += "\n## Penetration into a thick target\n\n";
    md += fmt::format(
        "The same projectile against a target {:g} x {:g} m wide and {:g} m thick ({}), meant "
        "not to be perforated{}; each run lasts {:g} times the time to rest "
        "under Forrestal's force law and ends earlier if the projectile comes to rest (below "
        "1e-3 of its striking speed). Penetration depth: the nose tip's depth below the struck "
        "face when the projectile has slowed to {:g} % of its striking speed (99 % of its "
        "kinetic energy spent): the projectile does not come to rest in the discrete target but "
        "creeps on through the loose spheres ahead of its nose, so its deepest reach at the end "
        "(shown beside) grows with the run's length. A run that never slowed that far is marked "
        "*still moving*: its deepest reach is a lower bound (a longer run: `--set "
        "test.duration_s=...`).\n\n",
        thick_x, thick_y, thick_h,
        opt.thick_thickness > 0
            ? std::string("--thick-m")
            : fmt::format("{:g} times Forrestal's depth at the fastest speed, {:g} m/s, rounded up "
                          "to 10 mm, at least the slab's {:g} m",
                          kThickDepthFactor, thick_velocities.back(), slab_h),
        opt.quick && opt.cases.empty() ? " (--quick: the cases sr0 and sr100)" : "",
        kThickDurationFactor, 100 * kSlowedFraction);
    if (ogive) {
      md += fmt::format(
          "Forrestal's equation (Forrestal, Altman, Cargile and Hanchak 1994, Int. J. Impact Eng. "
          "15(4) 395-405; Frew et al. 1998): P = (m / (2 pi a^2 rho N)) ln(1 + N rho V1^2 / (S "
          "f_c)) + 4a, after a cratering region of depth 4a, V1^2 = (m V_s^2 - 4 pi a^3 S f_c) / "
          "(m + 4 pi a^3 rho N), N = (8 psi - 1) / (24 psi^2), S = 82.6 f_c^-0.544 (f_c in MPa). "
          "Here m = {:g} kg, a = {:g} mm, psi = {:g} (N = {:.4f}), rho = {:g} kg/m^3 "
          "(material.density_kg_m3), f_c = {:g} MPa (`{}`, [uniaxial] compressive_strength_MPa, "
          "the R30A7 value the parameters were calibrated to), S = {:.3f}. It is empirical: a "
          "rigid, non-deforming ogive-nosed projectile, normal impact, striking speeds of about "
          "200-1200 m/s and f_c of about 13-100 MPa in the experiments it was fitted to (S is "
          "fitted to them); it has no value below {:.0f} m/s, where the projectile stops within "
          "the cratering region.",
          im.mass, 1e3 * 0.5 * shape.diameter, shape.crh, fj["inputs"]["N"].get<double>(),
          scen.density, fc_MPa, opt.targets.filename().string(), fj["inputs"]["S"].get<double>(),
          fj["lowest_speed_m_s"].get<double>());
      if (fj.contains("target_bulk_density_kg_m3"))
        md += fmt::format(
            " The discrete target is lighter than the concrete: its spheres fill {:.0f} % of "
            "the box, so it weighs {:.0f} kg/m^3; with that rho the equation gives {} mm "
            "instead of {} mm at {:g} m/s, where the inertial term N rho V^2 is {:.2f} times "
            "the strength term S f_c with the concrete's rho.",
            100 * bulk_density / scen.density, bulk_density,
            fmt_or(1e3 * fj["depth_at_fastest_thick_speed_with_bulk_density_m"].get<double>(),
                   "{:.1f}"),
            fmt_or(1e3 * fj["depth_at_fastest_thick_speed_m"].get<double>(), "{:.1f}"),
            thick_velocities.back(),
            fj["inputs"]["N"].get<double>() * scen.density * thick_velocities.back() *
                thick_velocities.back() / (fj["inputs"]["S"].get<double>() * 1e6 * fc_MPa));
      md += "\n\n";
    } else {
      md += fmt::format(
          "Forrestal's equation is for ogive-nosed projectiles; this one is {}-nosed, so the "
          "table has no column for it.\n\n",
          model::to_string(shape.nose));
    }
    md +=
        "| case | striking [m/s] | target [mm] | penetration [mm] | Forrestal [mm] | ratio | "
        "deepest reach [mm] | final speed [m/s] | perforated | front crater [mm] | rear crater "
        "[mm] | end |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& c : cases)
      for (const nlohmann::json* row : rows_of["thick/" + c.name]) {
        const auto& r = *row;
        const double p =
            r.contains("depth_at_tenth_speed_m") && r["depth_at_tenth_speed_m"].is_number()
                ? r["depth_at_tenth_speed_m"].get<double>()
                : std::nan("");
        const bool moving = r.value("still_moving", false) && !r.value("perforated", false);
        const double pf = r.contains("forrestal_depth_m") && r["forrestal_depth_m"].is_number()
                              ? r["forrestal_depth_m"].get<double>()
                              : std::nan("");
        md += fmt::format(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n", c.name,
            cell(r, "velocity_m_s", "{:g}"), cell(r, "target_thickness_m", "{:.0f}", 1e3),
            moving ? std::string("*still moving*") : fmt_or(1e3 * p, "{:.1f}"),
            fmt_or(1e3 * pf, "{:.1f}"), fmt_or(p / pf, "{:.2f}"),
            cell(r, "penetration_depth_m", "{:.1f}", 1e3) + (moving ? " (a lower bound)" : ""),
            cell(r, "final_speed_m_s", "{:.1f}"),
            r.value("perforated", false) ? "**yes** (not a depth)" : yesno(r, "perforated"),
            cell(r, "front_crater_diameter_m", "{:.0f}", 1e3),
            cell(r, "rear_crater_diameter_m", "{:.0f}", 1e3),
            r.value("completed", false)
                ? r.value("end_reason", "")
                : fmt::format("**FAILED** (status {}, runs/{}.log)", r["exit_status"].get<int>(),
                              r["name"].get<std::string>()));
      }
  }
  md += "\n## Figures\n\n";
  if (plot_rc == 0) {
    for (const char* png : {"residual_velocity.png", "penetration_depth.png"})
      if (fs::exists(dir / png))
        md += fmt::format("![{}]({})\n", fs::path(png).stem().string(), png);
  } else {
    md += fmt::format(
        "The plot script failed (status {}): see plots.log; the numbers are in summary.json.\n",
        plot_rc);
  }
  md +=
      "\nEach run's folder under runs/ holds its summary.json, history.csv, projectile.csv and the "
      "first and last VTK states; `/usr/bin/python3 scripts/plot_impact.py runs/NAME` draws its "
      "speed against time and its damage cut.\n";
  md += "\n## Runs\n\n| run | status | seconds |\n|---|---|---|\n";
  for (const auto& r0 : runs) {
    const StudyRun& r = finished.count(r0.name) ? finished.at(r0.name) : r0;
    md += fmt::format("| {} | {} | {:.0f} |\n", r.name,
                      r.status == 0 ? "ok" : fmt::format("FAILED ({})", r.status), r.seconds);
  }
  io::write_file_atomic(dir / "report.md", md);
  nlohmann::json timing = {{"wall_time_s", wall}, {"jobs", std::max(1, opt.jobs)}};
  nlohmann::json per_run = nlohmann::json::object();
  for (const auto& [name, r] : finished) per_run[name] = r.seconds;
  timing["runs_s"] = per_run;
  io::write_file_atomic(dir / "timing.json", timing.dump(2) + "\n");
  fmt::print(stderr, "impact-study: {} runs in {:.0f} s -> {}/report.md\n", runs.size(), wall,
             dir.string());
  const int status = failed == 0 ? 0 : 4;
  if (comm.size() > 1) comm.max(double(status));  // the other ranks end with it
  return status;
}

}  // namespace satdem
