#include "run/guards.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "core/reduce.hpp"

namespace satdem {

namespace {

constexpr std::int64_t kEnergyCheckEvery = 10;
constexpr std::int64_t kTimeStepCheckEvery = 10000;  ///< besides every neighbour rebuild
/// Kinetic energy may not exceed this multiple of the work the loading has done: damping and
/// plasticity only dissipate, so more kinetic energy than work means the integration creates it.
constexpr double kEnergyFactor = 10;

/// The run's count of an interaction kind: each counted by the owner of its first sphere, summed
/// over the ranks (collective on several ranks); on one rank its size.
std::int64_t owned_count(const Simulation& sim, const Interactions& inter) {
  if (!sim.decomposed()) return static_cast<std::int64_t>(inter.size());
  std::int64_t n = 0;
  for (std::size_t k = 0; k < inter.size(); ++k)
    if (sim.owns(static_cast<std::size_t>(inter.pair[k][0]))) ++n;
  return sim.part().comm->sum(n);
}

std::string vec_text(const Vec3& v) {
  return fmt::format("[{:.6g}, {:.6g}, {:.6g}]", v[0], v[1], v[2]);
}

}  // namespace

Guards::Guards(const Scenario& s, const Simulation& sim, const RunState& st, double stability_limit)
    : s_(s), energy_floor_(st.energy_floor) {
  for (std::size_t i = 0; i < sim.particles.size(); ++i)
    if (sim.particles.blocked[i]) blocked_.push_back(i);
  eigenvalue_ = s.step_estimate == "eigenvalue";
  if (eigenvalue_) {
    // the estimate is the linearised scheme's limit itself: above it the run diverges; warn
    // halfway from the asked fraction to it
    time_step_limit_ = 1.0;
    warn_ratio_ = 0.5 * (1.0 + s.safety_factor);
    if (stability_limit > 0) {  // the set-up's Lanczos run, in this very state
      eigen_reference_ = stability_limit;
      spring_reference_ = sim.tracked_critical_time_step();
    }
  } else {
    // Leapfrog on the stiffest sphere is stable up to about sqrt(2) times the estimate (the
    // estimate sums every stiffness on the sphere); a scenario may ask for more (up to 1.5).
    time_step_limit_ = std::max(std::sqrt(2.0), 1.05 * s.safety_factor);
    warn_ratio_ = std::max(1.0, s.safety_factor);
  }
}

double Guards::critical_estimate(const Simulation& sim) const {
  const double spring = sim.tracked_critical_time_step();  // critical_time_step(), kept
  if (!eigenvalue_) return spring;
  // a fall of the spring sum by 3 % is a stiffness 6 % higher somewhere: then a new Lanczos run
  constexpr double kEigenRecompute = 0.03;
  if (!(eigen_reference_ > 0) || spring < (1 - kEigenRecompute) * spring_reference_) {
    eigen_reference_ = sim.stability_limit(false).dt;  // this rank's part: its own schedule
    spring_reference_ = spring;
    ++eigen_runs_;
  }
  return eigen_reference_ * std::min(1.0, spring / spring_reference_);
}

/// The work the walls, the driven layers and the projectile did on the sample during the last
/// step.
void Guards::add_work(const Simulation& sim, RunState& st) const {
  double w = 0;
  if (sim.walls.enabled)
    for (int a = 0; a < 3; ++a)
      w += sim.walls.at(a, 0).force * sim.walls.at(a, 0).velocity -
           sim.walls.at(a, 1).force * sim.walls.at(a, 1).velocity;
  // the driven spheres' work: an exact sum over the owned ones and the ranks (collective)
  const auto& P = sim.particles;
  ExactSum driven;
  const auto add = [&](std::size_t i) {
    for (int a = 0; a < 3; ++a) {
      if (P.blocked[i] & (1u << a)) driven.add(-P.force[i][a] * P.velocity[i][a]);
      if (P.blocked[i] & (8u << a)) driven.add(-P.torque[i][a] * P.spin[i][a]);
    }
  };
  if (sim.decomposed()) {
    // a rank's spheres change at each new plan (redistribute): no list of them is kept
    for (std::size_t i = 0; i < P.size(); ++i)
      if (P.blocked[i] && sim.owns(i)) add(i);
  } else {
    for (std::size_t i : blocked_) add(i);
  }
  w += sim.global_values(std::array<ExactSum, 1>{driven})[0];
  // the impact test's projectile: the work its contacts did on the target (its kinetic energy
  // is where the target's comes from)
  if (sim.projectile.enabled) w -= sim.projectile.force.dot(sim.projectile.velocity);
  st.external_work += w * sim.settings.dt;
}

std::optional<Failure> Guards::check(const Simulation& sim, RunState& st) const {
  std::optional<Failure> failure = check_state(sim);  // this rank's spheres
  const bool rebuilt = sim.neighbor_rebuilds() != st.rebuilds_checked;
  if (!sim.decomposed()) {
    if (!failure && (rebuilt || st.steps % kTimeStepCheckEvery == 0)) {
      st.rebuilds_checked = sim.neighbor_rebuilds();
      failure = check_time_step(sim, st);
    }
    if (!failure && st.steps % kEnergyCheckEvery == 0) failure = check_energy(sim, st);
    return failure;
  }
  // Several ranks: the time step and the kinetic energy are checked over the ranks (collective),
  // at steps every rank agrees on, the energy check's: the time step when any rank rebuilt its
  // neighbours since the last check (each searches on its own schedule), or every
  // kTimeStepCheckEvery steps, against the smallest estimate of the ranks, so that every rank
  // finds the same ratio, warns (rank 0 prints) and stops at the same step. A rank whose own
  // state check failed still joins them, and keeps its first failure (returning before them left
  // the others in a reduction it never joined: MPI_ERR_TRUNCATE; test
  // DecomposedRun.AGuardFailingOnOneRankStopsEveryRankAtItsStep).
  if (st.steps % kEnergyCheckEvery != 0) return failure;
  const parallel::Comm& comm = *sim.part().comm;
  const bool due = comm.max(rebuilt ? 1.0 : 0.0) > 0 || st.steps % kTimeStepCheckEvery == 0;
  st.rebuilds_checked = sim.neighbor_rebuilds();
  if (due) {
    std::optional<Failure> f = check_time_step(sim, st);
    if (!failure) failure = std::move(f);
  }
  std::optional<Failure> energy = check_energy(sim, st);
  if (!failure) failure = std::move(energy);
  return failure;
}

std::string Guards::step_text(const Simulation& sim) const {
  return fmt::format("step {} (time {:.6g} s)", sim.step_count, sim.time);
}
std::string Guards::stability_advice() const {
  return fmt::format("lower time.safety_factor (now {:g}), or raise time.damping (now {:g})",
                     s_.safety_factor, s_.damping);
}

std::optional<Failure> Guards::check_state(const Simulation& sim) const {
  for (int w = 0; w < 6; ++w) {
    const Wall& wall = sim.walls.wall[w];
    if (std::isfinite(wall.position) && std::isfinite(wall.velocity) && std::isfinite(wall.force))
      continue;
    Failure f;
    f.guard = "non_finite";
    f.what = fmt::format(
        "{}: wall {} ({} {}) has a non-finite position, velocity or force (position {:g}, velocity "
        "{:g}, force {:g}): the servo or the sample became unstable",
        step_text(sim), w, w % 2 ? "high" : "low", "xyz"[w / 2], wall.position, wall.velocity,
        wall.force);
    f.advice = stability_advice() +
               (s_.test.servo_response_transits > 0
                    ? fmt::format(", or raise test.servo_response_transits (now {:g})",
                                  s_.test.servo_response_transits)
                    : fmt::format(", or raise test.servo_response_steps (now {:g})",
                                  s_.test.servo_response_steps));
    f.detail["wall"] = w;
    return f;
  }
  const auto& P = sim.particles;
  const std::size_t n = P.size();
  const bool walls = sim.walls.enabled;
  auto finite = [&](std::size_t i) {
    return P.position[i].allFinite() && P.velocity[i].allFinite() && P.force[i].allFinite() &&
           P.spin[i].allFinite() && P.torque[i].allFinite();
  };
  auto inside = [&](std::size_t i) {
    if (!walls) return true;
    for (int a = 0; a < 3; ++a)
      if (P.position[i][a] < sim.walls.at(a, 0).position ||
          P.position[i][a] > sim.walls.at(a, 1).position)
        return false;
    return true;
  };
  // Every step, so first a pass that vectorises: 0 * x is 0 for a finite x and NaN otherwise, so
  // the sum `probe` is 0 exactly when every value is finite, in any order of summation; `margin`
  // is the smallest distance of a centre inside the walls. Only a failed pass looks for the first
  // sphere at fault (3-4 % of a triaxial run before, with Eigen's allFinite per vector).
  double probe = 0, margin = std::numeric_limits<double>::infinity();
  const double* X = P.position.data()->data();
  const double* V = P.velocity.data()->data();
  const double* F = P.force.data()->data();
  const double* W = P.spin.data()->data();
  const double* T = P.torque.data()->data();
  const double lo[3] = {sim.walls.at(0, 0).position, sim.walls.at(1, 0).position,
                        sim.walls.at(2, 0).position};
  const double hi[3] = {sim.walls.at(0, 1).position, sim.walls.at(1, 1).position,
                        sim.walls.at(2, 1).position};
#pragma omp parallel for simd schedule(static) reduction(+ : probe) reduction(min : margin) if (n > kParallelMin)
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t a = 0; a < 3; ++a) {
      const std::size_t k = 3 * i + a;
      probe += 0 * X[k] + 0 * V[k] + 0 * F[k] + 0 * W[k] + 0 * T[k];
      margin = std::min(margin, std::min(X[k] - lo[a], hi[a] - X[k]));
    }
  }
  if (probe == 0 && (!walls || margin >= 0)) return std::nullopt;
  std::size_t first = n;
  for (std::size_t i = 0; i < n && first == n; ++i)
    if (!finite(i) || !inside(i)) first = i;
  if (first == n) return std::nullopt;
  // the first sphere with a non-finite value, else the first outside the walls
  std::size_t i = first;
  while (i < n && finite(i)) ++i;
  Failure f;
  if (i < n) {
    const char* quantity = !P.position[i].allFinite()   ? "position"
                           : !P.velocity[i].allFinite() ? "velocity"
                           : !P.force[i].allFinite()    ? "force"
                           : !P.spin[i].allFinite()     ? "spin"
                                                        : "torque";
    f.guard = "non_finite";
    f.detail["sphere"] = sim.global_index(i);  // the sphere's number in the run, on any ranks
    f.detail["quantity"] = quantity;
    std::string link;
    for (const auto* inter : {&sim.links, &sim.contacts}) {
      for (std::size_t k = 0; k < inter->size() && link.empty(); ++k) {
        const auto [a, b] = inter->pair[k];
        if ((static_cast<std::size_t>(a) != i && static_cast<std::size_t>(b) != i) ||
            (inter->force_b[k].allFinite() && inter->torque_a[k].allFinite() &&
             inter->torque_b[k].allFinite()))
          continue;
        const char* kind = inter == &sim.links ? "link" : "contact";
        link = fmt::format("; its {} {} (spheres {} and {}) has a non-finite force", kind, k,
                           sim.global_index(static_cast<std::size_t>(a)),
                           sim.global_index(static_cast<std::size_t>(b)));
        f.detail[kind] = k;
      }
    }
    f.what = fmt::format(
        "{}: sphere {} has a non-finite {} (position {}, velocity {}, force {}){}: the state "
        "is no longer usable, usually after an instability (time step too large for the "
        "stiffness) or from parameters the law cannot evaluate",
        step_text(sim), sim.global_index(i), quantity, vec_text(P.position[i]),
        vec_text(P.velocity[i]), vec_text(P.force[i]), link);
    f.advice = stability_advice() + "; check the [link] parameters";
    return f;
  }
  i = first;
  int axis = 0, side = 0;
  for (int a = 0; a < 3; ++a) {
    if (P.position[i][a] < sim.walls.at(a, 0).position) axis = a, side = 0;
    if (P.position[i][a] > sim.walls.at(a, 1).position) axis = a, side = 1;
  }
  f.guard = "outside_walls";
  f.detail["sphere"] = sim.global_index(i);
  f.detail["wall"] = 2 * axis + side;
  f.what = fmt::format(
      "{}: sphere {} (centre {}, radius {:g} m) is outside the walls: {} = {:.6g} m is {} the {} "
      "{} wall at {:.6g} m; it passed through the wall (too soft for the load, or moved too "
      "far in one step)",
      step_text(sim), sim.global_index(i), vec_text(P.position[i]), P.radius[i], "xyz"[axis],
      P.position[i][axis], side ? "above" : "below", side ? "high" : "low", "xyz"[axis],
      sim.walls.at(axis, side).position);
  f.advice = fmt::format(
      "raise walls.stiffness_factor (now {:g}), lower test.strain_rate_per_s (now {:g}) or "
      "time.safety_factor (now {:g})",
      s_.wall_stiffness_factor, s_.test.strain_rate, s_.safety_factor);
  return f;
}

std::optional<Failure> Guards::check_time_step(const Simulation& sim, RunState& st) const {
  // on several ranks the smallest of the ranks' estimates of their parts (collective), and the
  // run's counts of links and contact candidates (each counted by the owner of its first sphere)
  const parallel::Comm* comm = sim.decomposed() ? sim.part().comm : nullptr;
  const double critical = comm ? comm->min(critical_estimate(sim)) : critical_estimate(sim);
  const double ratio = sim.settings.dt / critical;
  st.max_time_step_ratio = std::max(st.max_time_step_ratio, ratio);
  // a scenario may ask for up to 1.5 times the spring sum: warn only when the ratio grew past it
  if (!(ratio > warn_ratio_ * (1 + 1e-9))) return std::nullopt;
  const double suggestion = 0.9 * s_.safety_factor * warn_ratio_ / ratio;
  const char* estimate = eigenvalue_ ? "stability limit" : "critical estimate";
  if (ratio <= time_step_limit_) {
    if (!st.time_step_warned && (!comm || comm->rank() == 0))
      fmt::print(stderr,
                 "satdem: warning: {}: the time step is {:.3f} times the {} (the contacts added "
                 "stiffness); the run goes on, and stops above {:.3f} (time.safety_factor <= "
                 "{:.2g} avoids it)\n",
                 step_text(sim), ratio, estimate, time_step_limit_, suggestion);
    st.time_step_warned = true;
    return std::nullopt;
  }
  Failure f;
  f.guard = "time_step";
  f.detail["time_step_s"] = sim.settings.dt;
  f.detail["critical_time_step_estimate_s"] = critical;
  f.detail["ratio"] = ratio;
  f.what = fmt::format(
      "{}: the time step {:.4g} s is {:.3f} times the {} {:.4g} s recomputed at "
      "neighbour rebuild {} ({} links, {} contact candidates add their stiffness); above {:.3f} "
      "times it the integration is not stable",
      step_text(sim), sim.settings.dt, ratio, estimate, critical, sim.neighbor_rebuilds(),
      owned_count(sim, sim.links), owned_count(sim, sim.contacts), time_step_limit_);
  f.advice = fmt::format("lower time.safety_factor (now {:g}) to {:.2g} or less", s_.safety_factor,
                         suggestion);
  return f;
}

std::optional<Failure> Guards::check_energy(const Simulation& sim, RunState& st) const {
  const auto& P = sim.particles;
  const double kinetic =
      sim.global_values(exact_sums<1>(P.size(), [&](std::size_t i, std::array<double, 1>& t) {
        if (!sim.owns(i)) return;
        for (int a = 0; a < 3; ++a) {
          if (!(P.blocked[i] & (1u << a)))
            t[0] += 0.5 * P.mass[i] * P.velocity[i][a] * P.velocity[i][a];
          if (!(P.blocked[i] & (8u << a))) t[0] += 0.5 * P.inertia[i] * P.spin[i][a] * P.spin[i][a];
        }
      }))[0];
  const double work = std::max(st.external_work, 0.0);
  st.max_kinetic_over_work = std::max(st.max_kinetic_over_work, kinetic / (work + energy_floor_));
  if (!(kinetic > kEnergyFactor * work + energy_floor_)) return std::nullopt;
  // the fastest sphere of the run: each rank's fastest owned sphere, then the fastest of those
  // (the lowest number among equals), on every rank (the kinetic energy failed on every rank)
  std::vector<double> mine;  // speed, number in the run
  for (std::size_t i = 0; i < P.size(); ++i)
    if (sim.owns(i) && (mine.empty() || P.velocity[i].norm() > mine[0]))
      mine = {P.velocity[i].norm(), double(sim.global_index(i))};
  const std::vector<double> all =
      sim.decomposed() ? sim.part().comm->all_gather(mine) : std::move(mine);
  double speed = 0, fastest = 0;
  for (std::size_t k = 0; k + 1 < all.size(); k += 2)
    if (k == 0 || all[k] > speed || (all[k] == speed && all[k + 1] < fastest))
      speed = all[k], fastest = all[k + 1];
  Failure f;
  f.guard = "kinetic_energy";
  f.detail["kinetic_energy_J"] = kinetic;
  f.detail["external_work_J"] = st.external_work;
  f.detail["sphere"] = static_cast<std::size_t>(fastest);
  f.what = fmt::format(
      "{}: the kinetic energy of the free spheres ({:.4g} J) exceeds {:g} times the work the "
      "loading has done on the sample ({:.4g} J): the integration creates energy, it is unstable "
      "(fastest sphere {}, |v| = {:.4g} m/s)",
      step_text(sim), kinetic, kEnergyFactor, st.external_work, static_cast<std::size_t>(fastest),
      speed);
  f.advice = stability_advice();
  return f;
}

// ---------------------------------------------------------------------------------------------

}  // namespace satdem
