#include "engine/simulation.hpp"

#include <algorithm>
#include <cmath>
#include <span>
#include <stdexcept>

#include "core/reduce.hpp"
#include "model/elastic_law.hpp"
#include "model/saturated_law.hpp"
#include "neighbor/pair_search.hpp"

namespace satdem {

namespace {

/// Rotates a vector stored with an interaction along with the pair (MODEL.md 2): first by the
/// change of the normal, then about the new normal by `twist` [rad]; keeps it perpendicular to n
/// and keeps its length, so a rigid-body motion changes neither the strain nor the energy.
inline Vec3 carry_with_pair(const Vec3& u, const Vec3& n_old, const Vec3& n, double twist) {
  const double length = u.norm();
  if (length == 0) return u;
  Vec3 r = u + n_old.cross(n).cross(u);
  r += (twist * n).cross(r);
  r -= r.dot(n) * n;
  const double l2 = r.norm();
  return l2 > 0 ? Vec3(r * (length / l2)) : Vec3::Zero();
}

struct ElasticLaw {
  const model::LinkParams& p;
  model::LinkResponse link(const model::InteractionGeometry& g, const model::InteractionStrain& k,
                           const model::LinkHistory& h) const {
    return model::elastic_link(p, g, k, h);
  }
  model::LinkResponse contact(const model::InteractionGeometry& g,
                              const model::InteractionStrain& k, const model::LinkHistory& h) const {
    return model::elastic_contact(p, g, k, h);
  }
};

struct SaturatedLaw {
  const model::LinkParams& p;
  model::LinkResponse link(const model::InteractionGeometry& g, const model::InteractionStrain& k,
                           const model::LinkHistory& h) const {
    return model::saturated_link(p, g, k, h);
  }
  model::LinkResponse contact(const model::InteractionGeometry& g,
                              const model::InteractionStrain& k, const model::LinkHistory& h) const {
    return model::residual_contact(p, g, k, h);
  }
};

}  // namespace

void Simulation::set_density(double density, double mass_scale) {
  const std::size_t n = particles.size();
  for (std::size_t i = 0; i < n; ++i) {
    const double r = particles.radius[i];
    particles.mass[i] = mass_scale * density * 4.0 / 3.0 * kPi * r * r * r;
    particles.inertia[i] = 0.4 * particles.mass[i] * r * r;
  }
}

void Simulation::create_links(double interaction_radius) {
  const auto& x = particles.position;
  const auto pairs = neighbor::find_pairs(std::span<const Vec3>(x), std::span<const double>(particles.radius),
                                          interaction_radius, 0.0);
  links.clear();
  links.resize(pairs.size());
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const auto [a, b] = pairs[k];
    const Vec3 d = x[b] - x[a];
    const double rmin = std::min(particles.radius[a], particles.radius[b]);
    links.pair[k] = {a, b};
    links.geometry[k] = {kPi * rmin * rmin, d.norm(),
                         0.5 * (particles.saturation[a] + particles.saturation[b])};
    links.normal[k] = d.normalized();
    links.state[k] = kActive;
  }
  contacts.clear();
  neighbors_valid_ = false;
  adjacency_valid_ = false;
}

double Simulation::wall_stiffness(Index i) const {
  return walls.stiffness_factor * settings.params.E * kPi * particles.radius[i];
}

double Simulation::critical_time_step() const {
  const std::size_t n = particles.size();
  std::vector<double> k_trans(n, 0.0), k_rot(n, 0.0);
  const auto& p = settings.params;
  // The compressive law's stiffest branch is max(1, k_h) E (MODEL.md 5).
  const double stiff = std::max(1.0, p.k_h);
  auto add = [&](const Interactions& inter, bool with_moments) {
    for (std::size_t k = 0; k < inter.size(); ++k) {
      const auto& g = inter.geometry[k];
      const double kn = stiff * p.E * g.area / g.d0;
      const double ks = p.G * g.area / g.d0;
      const double arm = 0.5 * g.d0;
      const double kr = (with_moments ? std::max(model::bending_stiffness(p, g),
                                                 model::twisting_stiffness(p, g))
                                      : 0.0) +
                        ks * arm * arm;
      for (Index i : inter.pair[k]) {
        k_trans[i] += std::max(kn, ks);
        k_rot[i] += kr;
      }
    }
  };
  add(links, true);
  add(contacts, false);
  double dt = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    const double kw = walls.enabled ? 2.0 * wall_stiffness(static_cast<Index>(i)) : 0.0;
    const double kt = k_trans[i] + kw;
    if (kt > 0) dt = std::min(dt, std::sqrt(particles.mass[i] / kt));
    if (k_rot[i] > 0) dt = std::min(dt, std::sqrt(particles.inertia[i] / k_rot[i]));
  }
  return dt;
}

void Simulation::update_neighbors() {
  const std::size_t n = particles.size();
  if (neighbors_valid_) {
    const double limit = 0.25 * settings.skin * settings.skin;  // (skin / 2)^2
    bool moved = false;
#pragma omp parallel for schedule(static) reduction(|| : moved) if (n > kParallelMin)
    for (std::size_t i = 0; i < n; ++i)
      moved = moved || (particles.position[i] - position_at_rebuild_[i]).squaredNorm() > limit;
    if (!moved && !links_broke_) return;
  }
  // Drop broken links for good; their pairs become contact candidates below.
  if (links_broke_) {
    std::vector<std::uint8_t> keep(links.size());
    for (std::size_t k = 0; k < links.size(); ++k) keep[k] = !(links.state[k] & kBroken);
    links.compact(keep);
    links_broke_ = false;
  }
  const auto candidates =
      neighbor::find_pairs(std::span<const Vec3>(particles.position),
                           std::span<const double>(particles.radius), 1.0, settings.skin);
  // Merge the new candidate list with the old contacts (both sorted by pair) to keep the history
  // of touching contacts, and skip the pairs that hold an intact link.
  // First count the candidates that hold no intact link, so the arrays get their size once.
  std::size_t count = 0;
  {
    std::size_t li = 0;
    for (const auto& pr : candidates) {
      while (li < links.size() && links.pair[li] < pr) ++li;
      count += (li < links.size() && links.pair[li] == pr) ? 0 : 1;
    }
  }
  Interactions next;
  next.resize(count);
  std::size_t out = 0, old = 0, li = 0;
  for (const auto& pr : candidates) {
    while (li < links.size() && links.pair[li] < pr) ++li;
    if (li < links.size() && links.pair[li] == pr) continue;
    while (old < contacts.size() && contacts.pair[old] < pr) ++old;
    if (old < contacts.size() && contacts.pair[old] == pr) {
      next.pair[out] = pr;
      next.geometry[out] = contacts.geometry[old];
      next.normal[out] = contacts.normal[old];
      next.eps_s[out] = contacts.eps_s[old];
      next.history[out] = contacts.history[old];
      next.state[out] = contacts.state[old];
    } else {
      const auto [a, b] = pr;
      const double ra = particles.radius[a], rb = particles.radius[b];
      const double rmin = std::min(ra, rb);
      next.pair[out] = pr;
      next.geometry[out] = {kPi * rmin * rmin, ra + rb,
                            0.5 * (particles.saturation[a] + particles.saturation[b])};
      next.state[out] = 0;
    }
    ++out;
  }
  contacts = std::move(next);
  position_at_rebuild_ = particles.position;
  neighbors_valid_ = true;
  adjacency_valid_ = false;
  ++rebuilds_;
}

void Simulation::build_adjacency() {
  const std::size_t n = particles.size();
  adjacency_offset_.assign(n + 1, 0);
  auto count = [&](const Interactions& inter) {
    for (const auto& pr : inter.pair) {
      ++adjacency_offset_[pr[0] + 1];
      ++adjacency_offset_[pr[1] + 1];
    }
  };
  count(links);
  count(contacts);
  for (std::size_t i = 0; i < n; ++i) adjacency_offset_[i + 1] += adjacency_offset_[i];
  adjacency_.resize(static_cast<std::size_t>(adjacency_offset_[n]));
  std::vector<std::int64_t> cursor(adjacency_offset_.begin(), adjacency_offset_.end() - 1);
  auto fill = [&](const Interactions& inter, int kind) {
    for (std::size_t k = 0; k < inter.size(); ++k) {
      const auto [a, b] = inter.pair[k];
      const std::int64_t code = 4 * static_cast<std::int64_t>(k) + 2 * kind;
      adjacency_[static_cast<std::size_t>(cursor[a]++)] = code;
      adjacency_[static_cast<std::size_t>(cursor[b]++)] = code + 1;
    }
  };
  fill(links, 0);
  fill(contacts, 1);
  adjacency_valid_ = true;
}

template <class Law, bool IsContact>
void Simulation::evaluate(Interactions& inter, const Law& law) {
  const auto& x = particles.position;
  const auto& v = particles.velocity;
  const auto& w = particles.spin;
  const double dt = settings.dt;
  const std::size_t m = inter.size();
  bool any_broken = false;
#pragma omp parallel for schedule(static) reduction(|| : any_broken) if (m > kParallelMin)
  for (std::size_t k = 0; k < m; ++k) {
    const auto [a, b] = inter.pair[k];
    const Vec3 d = x[b] - x[a];
    const double dist = d.norm();
    const Vec3 n = d / dist;
    const auto& g = inter.geometry[k];
    if constexpr (IsContact) {
      if (dist > g.d0) {  // separated: a residual contact has no memory once apart
        if (inter.state[k] & kActive) {
          inter.state[k] = 0;
          inter.eps_s[k].setZero();
          inter.history[k] = model::LinkHistory{};
        }
        inter.force_b[k].setZero();
        inter.torque_a[k].setZero();
        inter.torque_b[k].setZero();
        inter.sigma_n[k] = 0;
        continue;
      }
      if (!(inter.state[k] & kActive)) {  // just touched: start from the current normal
        inter.state[k] = kActive;
        inter.normal[k] = n;
      }
    }
    // Carry the stored vectors with the pair (MODEL.md 2), then add this step's increments,
    // measured with the half-step velocities that moved the spheres from t - dt to t.
    const Vec3& n_old = inter.normal[k];
    const double twist = 0.5 * dt * n.dot(w[a] + w[b]);
    const Vec3 arm = 0.5 * dist * n;  // contact point at mid-distance
    // The spins act on the arm at mid-step (the centres moved by v dt during the step): with
    // this, a rigid rotation gives a zero increment to O(dtheta^3) instead of O(dtheta^2).
    const Vec3 arm_mid = arm - 0.25 * dt * (v[b] - v[a]);
    const Vec3 v_rel = (v[b] - w[b].cross(arm_mid)) - (v[a] + w[a].cross(arm_mid));
    const Vec3 du = v_rel * dt;
    model::InteractionStrain s;
    s.eps_n = std::log(dist / g.d0);  // eq. 14
    s.eps_s = carry_with_pair(inter.eps_s[k], n_old, n, twist) + (du - du.dot(n) * n) / g.d0;
    const Vec3 dtheta = (w[b] - w[a]) * dt;
    const double dtwist = dtheta.dot(n);
    s.theta_b = carry_with_pair(inter.theta_b[k], n_old, n, twist) + (dtheta - dtwist * n);
    s.theta_t = inter.theta_t[k] + dtwist;

    const model::LinkResponse r = IsContact ? law.contact(g, s, inter.history[k])
                                            : law.link(g, s, inter.history[k]);
    inter.normal[k] = n;
    inter.eps_s[k] = r.eps_s;
    inter.theta_b[k] = s.theta_b;
    inter.theta_t[k] = s.theta_t;
    inter.history[k] = r.history;
    inter.sigma_n[k] = static_cast<float>(r.sigma_total);
    inter.water_pressure[k] = static_cast<float>(r.water_pressure);
    inter.damage[k] = static_cast<float>(r.damage);
    std::uint8_t st = kActive;
    if (r.shear_cap < std::numeric_limits<double>::infinity() && r.eps_s != s.eps_s) st |= kAtCap;
    if (r.broken) {
      st = kBroken;
      any_broken = true;
      inter.force_b[k].setZero();
      inter.torque_a[k].setZero();
      inter.torque_b[k].setZero();
      inter.state[k] = st;
      continue;
    }
    inter.state[k] = st;
    const Vec3 f_b = -(r.sigma_total * g.area) * n - g.area * r.sigma_s;
    const Vec3 moment_on_b = -(r.moment_b + r.moment_t * n);
    inter.force_b[k] = f_b;
    inter.torque_a[k] = arm.cross(-f_b) - moment_on_b;
    inter.torque_b[k] = (-arm).cross(f_b) + moment_on_b;
  }
  if (any_broken) {
    std::size_t count = 0;
    for (std::size_t k = 0; k < m; ++k) count += (inter.state[k] & kBroken) ? 1 : 0;
    broken_total_ += count;  // compacted away at the next neighbour update
    links_broke_ = true;
  }
}

void Simulation::wall_forces() {
  const std::size_t n = particles.size();
  wall_force_of_particle_.resize(n);
  if (!walls.enabled) {
    for (auto& w : walls.wall) w.force = 0;
    return;
  }
#pragma omp parallel for schedule(static) if (n > kParallelMin)
  for (std::size_t i = 0; i < n; ++i) {
    auto& wf = wall_force_of_particle_[i];
    const double r = particles.radius[i];
    const double kw = wall_stiffness(static_cast<Index>(i));
    for (int axis = 0; axis < 3; ++axis) {
      const double xi = particles.position[i][axis];
      // compression only, frictionless (MODEL.md 9)
      wf[2 * axis] = kw * std::max(0.0, r - (xi - walls.at(axis, 0).position));
      wf[2 * axis + 1] = kw * std::max(0.0, r - (walls.at(axis, 1).position - xi));
      particles.force[i][axis] += wf[2 * axis] - wf[2 * axis + 1];
    }
  }
  using Six = Eigen::Matrix<double, 6, 1>;
  const Six total = deterministic_sum<Six>(n, Six::Zero().eval(), [&](std::size_t i) {
    return Six(Eigen::Map<const Six>(wall_force_of_particle_[i].data()));
  });
  for (int k = 0; k < 6; ++k) walls.wall[k].force = total[k];
}

void Simulation::gather() {
  const std::size_t n = particles.size();
#pragma omp parallel for schedule(static) if (n > kParallelMin)
  for (std::size_t i = 0; i < n; ++i) {
    Vec3 f = Vec3::Zero(), t = Vec3::Zero();
    for (auto e = adjacency_offset_[i]; e < adjacency_offset_[i + 1]; ++e) {
      const std::int64_t code = adjacency_[static_cast<std::size_t>(e)];
      const auto k = static_cast<std::size_t>(code >> 2);
      const Interactions& inter = (code & 2) ? contacts : links;
      if (code & 1) {
        f += inter.force_b[k];
        t += inter.torque_b[k];
      } else {
        f -= inter.force_b[k];
        t += inter.torque_a[k];
      }
    }
    particles.force[i] = f;
    particles.torque[i] = t;
  }
}

void Simulation::compute_forces() {
  if (!adjacency_valid_) build_adjacency();
  const model::LinkParams& p = settings.params;
  switch (settings.law) {
    case LawKind::Elastic: {
      const ElasticLaw law{p};
      evaluate<ElasticLaw, false>(links, law);
      evaluate<ElasticLaw, true>(contacts, law);
      break;
    }
    case LawKind::Saturated: {
      const SaturatedLaw law{p};
      evaluate<SaturatedLaw, false>(links, law);
      evaluate<SaturatedLaw, true>(contacts, law);
      break;
    }
  }
  gather();
  wall_forces();
}

void Simulation::integrate() {
  const std::size_t n = particles.size();
  const double dt = settings.dt;
  const double c = settings.damping;
  auto& P = particles;
#pragma omp parallel for schedule(static) if (n > kParallelMin)
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t blocked = P.blocked[i];
    for (int a = 0; a < 3; ++a) {
      if (!(blocked & (1u << a))) {
        double f = P.force[i][a];
        // Cundall local damping: a force opposing the velocity, proportional to |f| (MODEL.md 9)
        if (c > 0) f -= c * std::abs(f) * ((P.velocity[i][a] > 0) - (P.velocity[i][a] < 0));
        P.velocity[i][a] += dt * f / P.mass[i];
      }
      if (!(blocked & (8u << a))) {
        double t = P.torque[i][a];
        if (c > 0) t -= c * std::abs(t) * ((P.spin[i][a] > 0) - (P.spin[i][a] < 0));
        P.spin[i][a] += dt * t / P.inertia[i];
      }
    }
    P.position[i] += dt * P.velocity[i];
  }
}

void Simulation::move_walls() {
  if (!walls.enabled) return;
  for (auto& w : walls.wall) w.position += w.velocity * settings.dt;
}

void Simulation::step(const Observer* observer) {
  update_neighbors();
  compute_forces();
  if (observer) (*observer)(*this);  // state and forces of the same instant
  integrate();
  move_walls();
  time += settings.dt;
  ++step_count;
}

Observation Simulation::observe() const {
  Observation o;
  const auto& P = particles;
  const std::size_t n = P.size();
  o.kinetic_energy = deterministic_sum<double>(n, 0.0, [&](std::size_t i) {
    return 0.5 * P.mass[i] * P.velocity[i].squaredNorm() + 0.5 * P.inertia[i] * P.spin[i].squaredNorm();
  });
  // Love-Weber: sigma = (1/V) sum over interactions of f_on_a (x) (x_b - x_a) ... written with the
  // force on b: -(1/V) sum f_b (x) l, plus the wall contacts f_w (x) (contact point - centre).
  auto interaction_sum = [&](const Interactions& inter) {
    return deterministic_sum<Mat3>(inter.size(), Mat3::Zero().eval(), [&](std::size_t k) {
      const auto [a, b] = inter.pair[k];
      return Mat3(-inter.force_b[k] * (P.position[b] - P.position[a]).transpose());
    });
  };
  Mat3 sum = interaction_sum(links) + interaction_sum(contacts);
  if (walls.enabled && wall_force_of_particle_.size() == n) {
    sum += deterministic_sum<Mat3>(n, Mat3::Zero().eval(), [&](std::size_t i) {
      Mat3 m = Mat3::Zero();
      for (int axis = 0; axis < 3; ++axis) {
        // force +f e_axis at the low wall's plane, -f e_axis at the high one's; the arm is the
        // centre's distance to the plane, so that the sum is exactly the walls' virial
        const double xi = P.position[i][axis];
        m(axis, axis) -= wall_force_of_particle_[i][2 * axis] * (xi - walls.at(axis, 0).position) +
                         wall_force_of_particle_[i][2 * axis + 1] * (walls.at(axis, 1).position - xi);
      }
      return m;
    });
  }
  const double volume = walls.enabled ? walls.volume() : reference_volume;
  if (volume > 0) o.stress = 0.5 * (sum + sum.transpose()) / volume;

  const double net = deterministic_sum<double>(n, 0.0, [&](std::size_t i) {
    return P.blocked[i] ? 0.0 : P.force[i].norm();
  });
  const std::size_t free_count = deterministic_sum<std::size_t>(
      n, std::size_t{0}, [&](std::size_t i) { return P.blocked[i] ? std::size_t{0} : std::size_t{1}; });
  auto force_sum = [&](const Interactions& inter, std::size_t& active, std::size_t& at_cap) {
    active = 0;
    at_cap = 0;
    for (std::size_t k = 0; k < inter.size(); ++k) {
      active += (inter.state[k] & kActive) ? 1 : 0;
      at_cap += (inter.state[k] & kAtCap) ? 1 : 0;
    }
    return deterministic_sum<double>(inter.size(), 0.0,
                                     [&](std::size_t k) { return inter.force_b[k].norm(); });
  };
  std::size_t contact_cap = 0;
  const double fl = force_sum(links, o.intact_links, o.links_at_cap);
  const double fc = force_sum(contacts, o.active_contacts, contact_cap);
  const std::size_t carrying = o.intact_links + o.active_contacts;
  if (carrying > 0 && free_count > 0 && fl + fc > 0)
    o.unbalanced_force = (net / free_count) / ((fl + fc) / carrying);
  o.broken_links = broken_total_;
  return o;
}

double Simulation::elastic_energy() const {
  const auto& p = settings.params;
  const auto& x = particles.position;
  auto energy = [&](const Interactions& inter, bool is_contact) {
    return deterministic_sum<double>(inter.size(), 0.0, [&](std::size_t k) {
      if (!(inter.state[k] & kActive)) return 0.0;
      const auto& g = inter.geometry[k];
      const auto [a, b] = inter.pair[k];
      const double ratio = (x[b] - x[a]).norm() / g.d0;
      if (is_contact && ratio >= 1) return 0.0;
      // integral of E A ln(D/D0) dD, and the quadratic shear and rotation springs
      double e = p.E * g.area * g.d0 * (ratio * std::log(ratio) - ratio + 1);
      e += 0.5 * p.G * g.area * g.d0 * inter.eps_s[k].squaredNorm();
      if (!is_contact) {
        e += 0.5 * model::bending_stiffness(p, g) * inter.theta_b[k].squaredNorm();
        e += 0.5 * model::twisting_stiffness(p, g) * inter.theta_t[k] * inter.theta_t[k];
      }
      return e;
    });
  };
  double e = energy(links, false) + energy(contacts, true);
  if (walls.enabled && wall_force_of_particle_.size() == particles.size()) {
    e += deterministic_sum<double>(particles.size(), 0.0, [&](std::size_t i) {
      double s = 0;
      const double kw = wall_stiffness(static_cast<Index>(i));
      for (double f : wall_force_of_particle_[i]) s += 0.5 * f * f / kw;
      return s;
    });
  }
  return e;
}

}  // namespace satdem
