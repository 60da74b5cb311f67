// The force loop of the engine, templated on the interaction law: what the law table
// (engine/law_table.cpp) instantiates once per law. Internal to the engine: included by
// simulation.cpp (length3, which create_links() shares) and law_table.cpp.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <exception>

#include "core/log1p_small.hpp"
#include "core/reduce.hpp"
#include "core/types.hpp"
#include "engine/simulation.hpp"
#include "model/elastic_law.hpp"
#include "model/pore_pressure.hpp"
#include "model/rate_effect.hpp"
#include "model/saturated_law.hpp"

namespace satdem {

namespace detail {

/// Interactions per SIMD block: four AVX-512 vectors. 32 against 16 made the saturated step 18 %
/// faster (the law's long dependency chains overlap across more vectors, and the per-block set-up
/// is shared by more links) and left the elastic one unchanged; 64 gained nothing more
/// (bench/RESULTS.md, "Latest").
constexpr std::size_t kLinkBlock = 32;
static_assert(sizeof(Vec3) == 3 * sizeof(double), "Vec3 arrays are read as flat doubles");

/// |(x, y, z)|, one expression for create_links() and the vectorised force loop, so that both
/// round it the same way: a link at its creation distance has eps_n = 0 and no force, exactly.
#pragma omp declare simd
inline double length3(double x, double y, double z) { return std::sqrt(x * x + y * y + z * z); }

/// Rotates a vector stored with an interaction along with the pair (MODEL.md 2): first by the
/// change of the normal (c = n_old x n), then about the new normal by `twist` [rad]; keeps it
/// perpendicular to n and keeps its length, so a rigid-body motion changes neither the strain nor
/// the energy. Component form, branch-free, so that a loop over interactions vectorises; a zero
/// vector stays zero.
#pragma omp declare simd
inline void carry_with_pair(double& ux, double& uy, double& uz, double cx, double cy, double cz,
                            double nx, double ny, double nz, double twist) {
  const double length2 = ux * ux + uy * uy + uz * uz;
  // r = u + c x u
  double rx = ux + (cy * uz - cz * uy);
  double ry = uy + (cz * ux - cx * uz);
  double rz = uz + (cx * uy - cy * ux);
  // r += (twist n) x r
  const double tx = twist * nx, ty = twist * ny, tz = twist * nz;
  const double qx = rx + (ty * rz - tz * ry);
  const double qy = ry + (tz * rx - tx * rz);
  const double qz = rz + (tx * ry - ty * rx);
  // r -= (r . n) n
  const double rn = qx * nx + qy * ny + qz * nz;
  rx = qx - rn * nx;
  ry = qy - rn * ny;
  rz = qz - rn * nz;
  const double r2 = rx * rx + ry * ry + rz * rz;
  const double scale = r2 > 0 ? std::sqrt(length2 / r2) : 0.0;  // one square root, not two
  ux = rx * scale;
  uy = ry * scale;
  uz = rz * scale;
}

/// How evaluate_block() evaluates a law's links: in a vectorised loop over plain doubles
/// (model::elastic_link_stress, model::saturated_link_state) or one call per entry.
enum class LinkForm { PerEntry, Elastic, Saturated };

/// The per-block scratch of Simulation::evaluate: kinematics, then the law's response, one array
/// per component so that the loops over the block vectorise.
struct LinkBlock {
  static constexpr std::size_t B = kLinkBlock;
  // the spheres' data
  alignas(64) double dx[B], dy[B], dz[B];     ///< x_b - x_a
  alignas(64) double dvx[B], dvy[B], dvz[B];  ///< v_b - v_a
  alignas(64) double wax[B], way[B], waz[B];  ///< w_a
  alignas(64) double wbx[B], wby[B], wbz[B];  ///< w_b
  // kinematics
  alignas(64) double nx[B], ny[B], nz[B];     ///< current normal
  alignas(64) double dist[B];                 ///< current distance D
  alignas(64) double area[B], d0[B];          ///< A_eq, D0
  alignas(64) double u[B];                    ///< (D - D0) / D0
  alignas(64) double rate[B];                 ///< opening strain rate (dD / dt) / D0 [1/s]
  alignas(64) double dif[B], idif[B];         ///< tensile DIF at that rate, and 1 / DIF
  alignas(64) double eps_n[B];                ///< ln(D / D0)
  alignas(64) double esx[B], esy[B], esz[B];  ///< trial shear strain
  alignas(64) double tbx[B], tby[B], tbz[B];  ///< bending rotation
  alignas(64) double tt[B];                   ///< twist
  // the law's response
  alignas(64) double sig[B];                  ///< sigma_total
  alignas(64) double ssx[B], ssy[B], ssz[B];  ///< sigma_s
  alignas(64) double rsx[B], rsy[B], rsz[B];  ///< shear strain to store
  alignas(64) double mbx[B], mby[B], mbz[B];  ///< bending moment
  alignas(64) double mt[B];                   ///< twisting moment
  alignas(64) double wp[B], dmg[B];           ///< water pressure, damage
  // the saturated link's history (in, then out) and its flags
  alignas(64) double sat[B];          ///< S_r
  alignas(64) double lam[B];          ///< lambda of eq. 24 to use; < 0: the printed eq. 28
  alignas(64) double kap[B], emx[B];  ///< kappa, largest compaction
  alignas(64) double slip[B];         ///< plastic slip of this step
  /// the shear-enhanced compaction (link.shear_compaction): e_c and the largest distortion (in,
  /// then out), the pair's distortion now
  alignas(64) double esc[B], dmx[B], dis[B];
  alignas(64) double pole[B];  ///< 1: the water reached its EOS pole
  /// dissipated by this evaluation (the energy-tracking form only): damage, compaction, slip
  alignas(64) double dd[B], dc[B], ds[B];
  alignas(64) double eox[B], eoy[B],
      eoz[B];                             ///< the stored shear strain carried, before the increment
  alignas(64) std::int64_t fresh[B];      ///< contact not touching at the last step
  alignas(64) std::int64_t separated[B];  ///< contact apart (no law, no force)
  alignas(64) std::int64_t state[B];      ///< state bits to store (64 bits wide, as the doubles)
  alignas(64) std::int64_t dead[B];       ///< kBroken if the link was broken before (retired)
};

/// Evaluates the kLinkBlock entries [base, base + kLinkBlock) of `inter`: kinematics, law,
/// forces and torques written into their slots. Returns whether one of them broke. Energy: also
/// writes what each entry's law dissipated, by mechanism (damage, compaction, slip), into
/// dis[3 k .. 3 k + 2] (the energy balance of the impact test); without it the compiler drops the
/// dissipation. A compile-time trip count (vector code only); Simulation::evaluate() pads the
/// array's last, partial block to a full one.
template <class Law, bool IsContact, bool Energy>
bool evaluate_block(Interactions& inter, const Particles& P, const Law& law, double dt,
                    std::size_t base, double* dis) {
  constexpr std::size_t nb = kLinkBlock;
  LinkBlock blk;
  const double* X = P.position.data()->data();
  const double* V = P.velocity.data()->data();
  const double* W = P.spin.data()->data();
  const auto* pair = inter.pair.data() + base;
  const auto* geo = inter.geometry.data() + base;
  const std::uint8_t* st_in = inter.state.data() + base;
  double* N = inter.normal.data()->data() + 3 * base;
  double* ES = inter.eps_s.data()->data() + 3 * base;
  double* TB = inter.theta_b.data()->data() + 3 * base;
  double* TT = inter.theta_t.data() + base;

  // 1. Kinematics. Carry the stored vectors with the pair (MODEL.md 2), then add this step's
  // increments, measured with the half-step velocities that moved the spheres from t - dt to t.
  // The spheres' data first, into one array per component: these are the loop's only indirect
  // reads, and the loop below then vectorises with unit-stride accesses only. This loop stays
  // scalar on purpose (the empty asm keeps GCC from vectorising it): its AVX-512 gathers were
  // 3 % slower on the default sample and 15 % slower at 1e5 spheres (bench/RESULTS.md).
  std::int64_t any_dead = 0;  // a link broken at an earlier step, left in place (kRetired)
  const double inv_dt = 1.0 / dt;
  for (std::size_t j = 0; j < nb; ++j) {
    const std::size_t a = 3 * static_cast<std::size_t>(pair[j][0]);
    const std::size_t b = 3 * static_cast<std::size_t>(pair[j][1]);
    blk.dx[j] = X[b] - X[a];
    blk.dy[j] = X[b + 1] - X[a + 1];
    blk.dz[j] = X[b + 2] - X[a + 2];
    blk.dvx[j] = V[b] - V[a];
    blk.dvy[j] = V[b + 1] - V[a + 1];
    blk.dvz[j] = V[b + 2] - V[a + 2];
    blk.wax[j] = W[a];
    blk.way[j] = W[a + 1];
    blk.waz[j] = W[a + 2];
    blk.wbx[j] = W[b];
    blk.wby[j] = W[b + 1];
    blk.wbz[j] = W[b + 2];
    blk.area[j] = geo[j].area;
    blk.d0[j] = geo[j].d0;
    if constexpr (IsContact) blk.fresh[j] = !(st_in[j] & kActive);
    blk.dead[j] = IsContact ? 0 : (st_in[j] & kBroken);
    any_dead |= blk.dead[j];
    __asm__ __volatile__("");
  }
#pragma omp simd
  for (std::size_t j = 0; j < nb; ++j) {
    const double dx = blk.dx[j], dy = blk.dy[j], dz = blk.dz[j];
    const double dist = length3(dx, dy, dz);
    const double inv_dist = 1.0 / dist;
    const double nx = dx * inv_dist, ny = dy * inv_dist, nz = dz * inv_dist;
    const double d0 = blk.d0[j];
    double nox = N[3 * j], noy = N[3 * j + 1], noz = N[3 * j + 2];
    if constexpr (IsContact) {
      // apart: a residual contact has no memory once apart; just touched: start from the current
      // normal
      blk.separated[j] = dist > d0;
      if (blk.fresh[j]) {
        nox = nx;
        noy = ny;
        noz = nz;
      }
    }
    const double wax = blk.wax[j], way = blk.way[j], waz = blk.waz[j];
    const double wbx = blk.wbx[j], wby = blk.wby[j], wbz = blk.wbz[j];
    const double twist = 0.5 * dt * (nx * (wax + wbx) + ny * (way + wby) + nz * (waz + wbz));
    const double h = 0.5 * dist;  // contact point at mid-distance
    const double armx = h * nx, army = h * ny, armz = h * nz;
    // The spins act on the arm at mid-step (the centres moved by v dt during the step): with
    // this, a rigid rotation gives a zero increment to O(dtheta^3) instead of O(dtheta^2).
    const double q = 0.25 * dt;
    const double dvx = blk.dvx[j], dvy = blk.dvy[j], dvz = blk.dvz[j];
    const double mx = armx - q * dvx;
    const double my = army - q * dvy;
    const double mz = armz - q * dvz;
    // v_rel = (v_b - w_b x arm_mid) - (v_a + w_a x arm_mid)
    const double vx = dvx - ((wby * mz - wbz * my) + (way * mz - waz * my));
    const double vy = dvy - ((wbz * mx - wbx * mz) + (waz * mx - wax * mz));
    const double vz = dvz - ((wbx * my - wby * mx) + (wax * my - way * mx));
    const double dux = vx * dt, duy = vy * dt, duz = vz * dt;
    const double u = (dist - d0) / d0;  // D - D0 is exact for D0/2 <= D <= 2 D0
    blk.u[j] = u;
    blk.eps_n[j] = log1p_small(u);  // eq. 14; |u| > kLog1pSmallMax is redone below
    // c = n_old x n
    const double cx = noy * nz - noz * ny, cy = noz * nx - nox * nz, cz = nox * ny - noy * nx;
    double ex = ES[3 * j], ey = ES[3 * j + 1], ez = ES[3 * j + 2];
    carry_with_pair(ex, ey, ez, cx, cy, cz, nx, ny, nz, twist);
    if constexpr (Energy) {
      blk.eox[j] = ex;
      blk.eoy[j] = ey;
      blk.eoz[j] = ez;
    }
    const double dun = dux * nx + duy * ny + duz * nz;
    const double inv_d0 = 1.0 / d0;
    blk.rate[j] = dun * inv_d0 * inv_dt;  // the tensile rate effect's input (material.tensile_dif)
    blk.esx[j] = ex + (dux - dun * nx) * inv_d0;
    blk.esy[j] = ey + (duy - dun * ny) * inv_d0;
    blk.esz[j] = ez + (duz - dun * nz) * inv_d0;
    double bx = TB[3 * j], by = TB[3 * j + 1], bz = TB[3 * j + 2];
    carry_with_pair(bx, by, bz, cx, cy, cz, nx, ny, nz, twist);
    const double thx = (wbx - wax) * dt, thy = (wby - way) * dt, thz = (wbz - waz) * dt;
    const double dtwist = thx * nx + thy * ny + thz * nz;
    blk.tbx[j] = bx + (thx - dtwist * nx);
    blk.tby[j] = by + (thy - dtwist * ny);
    blk.tbz[j] = bz + (thz - dtwist * nz);
    blk.tt[j] = TT[j] + dtwist;
    blk.nx[j] = nx;
    blk.ny[j] = ny;
    blk.nz[j] = nz;
    blk.dist[j] = dist;
  }
  for (std::size_t j = 0; j < nb; ++j)  // D/D0 outside [0.5, 1.5]: rare, never in a smooth run
    if (std::abs(blk.u[j]) > kLog1pSmallMax) blk.eps_n[j] = std::log1p(blk.u[j]);
  // A retired link goes through the law at rest (no strain, nothing can reach the water's pole)
  // and its outcome is thrown away below: no force, no dissipation, its history as it was.
  // (raw bytes: an array of LinkHistory would zero its 32 entries at every block, dead or not)
  alignas(model::LinkHistory) std::byte kept_history[kLinkBlock * sizeof(model::LinkHistory)];
  if (any_dead) {
    for (std::size_t j = 0; j < nb; ++j) {
      if (!blk.dead[j]) continue;
      blk.u[j] = blk.eps_n[j] = 0;
      blk.esx[j] = blk.esy[j] = blk.esz[j] = 0;
      blk.tbx[j] = blk.tby[j] = blk.tbz[j] = blk.tt[j] = 0;
      if constexpr (Energy) blk.eox[j] = blk.eoy[j] = blk.eoz[j] = 0;
      std::memcpy(kept_history + j * sizeof(model::LinkHistory), &inter.history[base + j],
                  sizeof(model::LinkHistory));
    }
  }

  // 2. The law, a pure function of params, geometry, strain and history (src/model).
  model::LinkHistory* hist = inter.history.data() + base;
  float* water = inter.water_pressure.data() + base;
  float* damage = inter.damage.data() + base;
  auto respond = [&](std::size_t j) {
    model::InteractionStrain s;
    s.eps_n = blk.eps_n[j];
    s.eps_s = Vec3(blk.esx[j], blk.esy[j], blk.esz[j]);
    s.theta_b = Vec3(blk.tbx[j], blk.tby[j], blk.tbz[j]);
    s.theta_t = blk.tt[j];
    if constexpr (!IsContact && Law::kLinks == LinkForm::Saturated) {
      s.dif = blk.dif[j];
      s.distortion = blk.dis[j];
    }
    const model::LinkResponse r =
        IsContact ? law.contact(geo[j], s, hist[j]) : law.link(geo[j], s, hist[j]);
    blk.sig[j] = r.sigma_total;
    blk.ssx[j] = r.sigma_s[0];
    blk.ssy[j] = r.sigma_s[1];
    blk.ssz[j] = r.sigma_s[2];
    blk.rsx[j] = r.eps_s[0];
    blk.rsy[j] = r.eps_s[1];
    blk.rsz[j] = r.eps_s[2];
    blk.mbx[j] = r.moment_b[0];
    blk.mby[j] = r.moment_b[1];
    blk.mbz[j] = r.moment_b[2];
    blk.mt[j] = r.moment_t;
    blk.wp[j] = r.water_pressure;
    blk.dmg[j] = r.damage;
    if constexpr (Energy) {
      blk.dd[j] = r.dissipated_damage;
      blk.dc[j] = r.dissipated_compaction;
      blk.ds[j] = r.dissipated_slip;
    }
    hist[j] = r.history;
    // at the cap: the law returned a shear strain other than the trial one
    const bool returned = r.eps_s != s.eps_s;
    const bool at_cap = r.shear_cap < std::numeric_limits<double>::infinity() && returned;
    blk.state[j] = r.broken ? kBroken : (at_cap ? kActive | kAtCap : kActive);
  };
  if constexpr (!IsContact && Law::kLinks == LinkForm::Saturated) {
    // the saturated link on plain doubles (model::saturated_link_state, the function behind
    // model::saturated_link): the history values in (scalar: a 40-byte struct), the law
    // vectorised, the history out
    if (law.pore_u == nullptr) {
      for (std::size_t j = 0; j < nb; ++j) {
        blk.sat[j] = geo[j].saturation;
        blk.lam[j] = -1;
        blk.kap[j] = hist[j].kappa;
        blk.emx[j] = hist[j].max_compaction;
        __asm__ __volatile__("");
      }
    } else {
      // the per-sphere pore pressure: the skeleton has the dry envelope and no water of its own
      // (S_r = 0 in the law); lambda(S_r) of eq. 28 where either sphere's gate is open (its
      // water carries pressure, or its compaction is past the closure), lambda_0 elsewhere
      for (std::size_t j = 0; j < nb; ++j) {
        const double u = law.lambda_gate[pair[j][0]] + law.lambda_gate[pair[j][1]];
        blk.sat[j] = 0;
        blk.lam[j] = u > 0 ? model::sliding_coefficient(law.p, geo[j].saturation) : law.p.lambda_0;
        blk.kap[j] = hist[j].kappa;
        blk.emx[j] = hist[j].max_compaction;
        __asm__ __volatile__("");
      }
    }
    // the tensile strength's dynamic increase factor at each link's opening rate
    // (material.tensile_dif), 1 in the printed law
    if (law.rate.on) {
      for (std::size_t j = 0; j < nb; ++j) {
        blk.dif[j] = model::tensile_dif(law.rate, blk.rate[j]);
        blk.idif[j] = 1.0 / blk.dif[j];
      }
    } else {
      for (std::size_t j = 0; j < nb; ++j) blk.dif[j] = blk.idif[j] = 1.0;
    }
    // the shear-enhanced compaction (link.shear_compaction), off in the printed law: the pair's
    // distortion, the mean of its spheres' (Simulation::update_sphere_distortion)
    if (law.distortion != nullptr) {
      for (std::size_t j = 0; j < nb; ++j) {
        blk.dis[j] = 0.5 * (law.distortion[pair[j][0]] + law.distortion[pair[j][1]]);
        blk.esc[j] = hist[j].shear_compaction;
        blk.dmx[j] = hist[j].distortion_max;
        __asm__ __volatile__("");
      }
    } else {
      for (std::size_t j = 0; j < nb; ++j) blk.dis[j] = blk.esc[j] = blk.dmx[j] = 0;
    }
    // a local copy of the parameters: the law reads some of them in the arms of its selects, and
    // from memory that the loop's stores might alias GCC makes those reads masked gathers
    const model::LinkParams lp = law.p;
    const double tan_phi = law.tan_phi;
    double poles = 0;
#pragma omp simd reduction(+ : poles)
    for (std::size_t j = 0; j < nb; ++j) {
      const double esx = blk.esx[j], esy = blk.esy[j], esz = blk.esz[j];
      const model::SaturatedLinkState r = model::saturated_link_state(
          lp, tan_phi, blk.area[j], blk.d0[j], blk.sat[j], blk.eps_n[j], esx, esy, esz, blk.tbx[j],
          blk.tby[j], blk.tbz[j], blk.tt[j], blk.kap[j], blk.emx[j], blk.lam[j], blk.dif[j],
          blk.idif[j], blk.esc[j], blk.dis[j], blk.dmx[j]);
      blk.sig[j] = r.sigma_total;
      blk.ssx[j] = r.sx;
      blk.ssy[j] = r.sy;
      blk.ssz[j] = r.sz;
      blk.rsx[j] = r.ex;
      blk.rsy[j] = r.ey;
      blk.rsz[j] = r.ez;
      blk.mbx[j] = r.mbx;
      blk.mby[j] = r.mby;
      blk.mbz[j] = r.mbz;
      blk.mt[j] = r.mt;
      blk.wp[j] = r.water_pressure;
      blk.dmg[j] = r.damage;
      blk.kap[j] = r.kappa;
      blk.emx[j] = r.max_compaction;
      blk.slip[j] = r.slip;
      blk.esc[j] = r.shear_compaction;
      blk.dmx[j] = r.distortion_max;
      blk.pole[j] = r.pole;
      if constexpr (Energy) {
        blk.dd[j] = r.dissipated_damage;
        blk.dc[j] = r.dissipated_compaction;
        blk.ds[j] = r.dissipated_slip;
      }
      poles += r.pole;
      // at the cap: the law returned a shear strain other than the trial one
      const bool returned = (r.ex != esx) | (r.ey != esy) | (r.ez != esz);
      blk.state[j] = r.broken != 0 ? kBroken : (returned ? kActive | kAtCap : kActive);
    }
    if (poles != 0) {  // the scalar law names the state in its NumericalError
      for (std::size_t j = 0; j < nb; ++j)
        if (blk.pole[j] != 0) respond(j);
    }
    for (std::size_t j = 0; j < nb; ++j) {
      model::LinkHistory& h = hist[j];
      h.kappa = blk.kap[j];
      h.max_compaction = blk.emx[j];
      h.plastic_slip += blk.slip[j];
    }
    if (law.distortion != nullptr) {
      for (std::size_t j = 0; j < nb; ++j) {
        hist[j].shear_compaction = blk.esc[j];
        hist[j].distortion_max = blk.dmx[j];
      }
    }
  } else if constexpr (!IsContact && Law::kLinks == LinkForm::Elastic) {
    // the elastic link on plain doubles: model::elastic_link in two parts, the stresses
    // vectorised, then the history in place
#pragma omp simd
    for (std::size_t j = 0; j < nb; ++j) {
      const model::InteractionGeometry g{blk.area[j], blk.d0[j], 0.0};
      const model::ElasticLinkStress r =
          model::elastic_link_stress(law.p, g, blk.eps_n[j], blk.esx[j], blk.esy[j], blk.esz[j],
                                     blk.tbx[j], blk.tby[j], blk.tbz[j], blk.tt[j]);
      blk.sig[j] = r.sigma_n;
      blk.ssx[j] = r.sx;
      blk.ssy[j] = r.sy;
      blk.ssz[j] = r.sz;
      blk.rsx[j] = blk.esx[j];  // never slides
      blk.rsy[j] = blk.esy[j];
      blk.rsz[j] = blk.esz[j];
      blk.mbx[j] = r.mbx;
      blk.mby[j] = r.mby;
      blk.mbz[j] = r.mbz;
      blk.mt[j] = r.mt;
      blk.wp[j] = 0;
      blk.dmg[j] = 0;
      blk.state[j] = kActive;                                       // never breaks
      if constexpr (Energy) blk.dd[j] = blk.dc[j] = blk.ds[j] = 0;  // nor dissipates
    }
    for (std::size_t j = 0; j < nb; ++j) model::elastic_link_history(hist[j], blk.eps_n[j]);
  } else {
    for (std::size_t j = 0; j < nb; ++j) {
      if (IsContact && blk.separated[j]) {
        // apart: no force, the shear strain and the history are forgotten; the normal, the
        // rotations and the last water pressure and damage are kept as they were
        blk.sig[j] = blk.ssx[j] = blk.ssy[j] = blk.ssz[j] = 0;
        blk.rsx[j] = blk.rsy[j] = blk.rsz[j] = 0;
        blk.mbx[j] = blk.mby[j] = blk.mbz[j] = blk.mt[j] = 0;
        blk.nx[j] = N[3 * j];
        blk.ny[j] = N[3 * j + 1];
        blk.nz[j] = N[3 * j + 2];
        blk.tbx[j] = TB[3 * j];
        blk.tby[j] = TB[3 * j + 1];
        blk.tbz[j] = TB[3 * j + 2];
        blk.tt[j] = TT[j];
        blk.wp[j] = water[j];
        blk.dmg[j] = damage[j];
        if constexpr (Energy) {
          // a touching contact that comes apart lets its stored shear strain go (the normal
          // stress is back to 0 on its own by then)
          const double e2 =
              ES[3 * j] * ES[3 * j] + ES[3 * j + 1] * ES[3 * j + 1] + ES[3 * j + 2] * ES[3 * j + 2];
          blk.dd[j] = blk.dc[j] = 0;
          blk.ds[j] = (st_in[j] & kActive) ? 0.5 * law.p.G * e2 * blk.area[j] * blk.d0[j] : 0.0;
        }
        hist[j] = model::LinkHistory{};
        blk.state[j] = 0;
        continue;
      }
      respond(j);
    }
  }

  if (any_dead) {
    for (std::size_t j = 0; j < nb; ++j) {
      if (!blk.dead[j]) continue;
      blk.state[j] = st_in[j];  // broken and retired: not active, so no force nor torque below
      blk.sig[j] = blk.ssx[j] = blk.ssy[j] = blk.ssz[j] = 0;
      blk.rsx[j] = blk.rsy[j] = blk.rsz[j] = 0;
      blk.mbx[j] = blk.mby[j] = blk.mbz[j] = blk.mt[j] = 0;
      blk.wp[j] = water[j];
      blk.dmg[j] = damage[j];
      if constexpr (Energy) blk.dd[j] = blk.dc[j] = blk.ds[j] = 0;
      std::memcpy(&hist[j], kept_history + j * sizeof(model::LinkHistory),
                  sizeof(model::LinkHistory));
    }
  }

  // 3. Store the state and the forces: force on b, torques on a and b (zero unless active:
  // broken links, separated contacts).
  double* FB = inter.force_b.data()->data() + 3 * base;
  double* TA = inter.torque_a.data()->data() + 3 * base;
  double* TQ = inter.torque_b.data()->data() + 3 * base;
  float* sigma_n = inter.sigma_n.data() + base;
  std::uint8_t* st_out = inter.state.data() + base;
#pragma omp simd
  for (std::size_t j = 0; j < nb; ++j) {
    const double nx = blk.nx[j], ny = blk.ny[j], nz = blk.nz[j];
    N[3 * j] = nx;
    N[3 * j + 1] = ny;
    N[3 * j + 2] = nz;
    ES[3 * j] = blk.rsx[j];
    ES[3 * j + 1] = blk.rsy[j];
    ES[3 * j + 2] = blk.rsz[j];
    TB[3 * j] = blk.tbx[j];
    TB[3 * j + 1] = blk.tby[j];
    TB[3 * j + 2] = blk.tbz[j];
    TT[j] = blk.tt[j];
    const std::int64_t active = blk.state[j] & kActive;  // not a bool: keeps the loop in doubles
    const double A = blk.area[j];
    const double sa = blk.sig[j] * A;
    // f_b = -(sigma_total A) n - A sigma_s; moment on b = -(M_b + M_t n)
    const double fx = -sa * nx - A * blk.ssx[j];
    const double fy = -sa * ny - A * blk.ssy[j];
    const double fz = -sa * nz - A * blk.ssz[j];
    const double ox = -(blk.mbx[j] + blk.mt[j] * nx);
    const double oy = -(blk.mby[j] + blk.mt[j] * ny);
    const double oz = -(blk.mbz[j] + blk.mt[j] * nz);
    const double h = 0.5 * blk.dist[j];
    const double ax = h * nx, ay = h * ny, az = h * nz;
    // torque_a = arm x (-f_b) - moment_on_b, torque_b = (-arm) x f_b + moment_on_b
    const double cx = ay * fz - az * fy, cy = az * fx - ax * fz, cz = ax * fy - ay * fx;
    FB[3 * j] = active ? fx : 0.0;
    FB[3 * j + 1] = active ? fy : 0.0;
    FB[3 * j + 2] = active ? fz : 0.0;
    TA[3 * j] = active ? -cx - ox : 0.0;
    TA[3 * j + 1] = active ? -cy - oy : 0.0;
    TA[3 * j + 2] = active ? -cz - oz : 0.0;
    TQ[3 * j] = active ? -cx + ox : 0.0;
    TQ[3 * j + 1] = active ? -cy + oy : 0.0;
    TQ[3 * j + 2] = active ? -cz + oz : 0.0;
  }
  if constexpr (Energy) {
    // The slip's dissipation as the explicit scheme does the work: the spheres feel the stress
    // of the last and of this evaluation (the leapfrog's kinetic energy changes by their mean
    // times the displacement), so the step dissipates the trapezoid work less the change of the
    // stored shear energy, 1/2 G A D0 (eps_old + eps_new) . (eps_trial - eps_new). It is the
    // sliding work cap x slip when sliding steadily and the released energy when the cap drops
    // at a fixed strain; the law's own estimate (slip x mean of trial and cap, MODEL.md 8)
    // counts G slip^2 / 2 more per step, an energy-balance error of first order in the step
    // (measured 6 % of the projectile's energy in an impact, against 1 % with this).
    for (std::size_t j = 0; j < nb; ++j) {
      const bool live = (blk.state[j] & kActive) != 0;
      if (!live) continue;  // broken (the law's breaking work), apart (the release above)
      const double sx = blk.eox[j] + blk.rsx[j], sy = blk.eoy[j] + blk.rsy[j],
                   sz = blk.eoz[j] + blk.rsz[j];
      const double px = blk.esx[j] - blk.rsx[j], py = blk.esy[j] - blk.rsy[j],
                   pz = blk.esz[j] - blk.rsz[j];
      blk.ds[j] = 0.5 * law.p.G * blk.area[j] * blk.d0[j] * (sx * px + sy * py + sz * pz);
    }
    for (std::size_t j = 0; j < nb; ++j) {
      dis[3 * (base + j)] = blk.dd[j];
      dis[3 * (base + j) + 1] = blk.dc[j];
      dis[3 * (base + j) + 2] = blk.ds[j];
    }
  }
  std::int64_t states = 0;
#pragma omp simd reduction(| : states)
  for (std::size_t j = 0; j < nb; ++j) {
    sigma_n[j] = static_cast<float>(blk.sig[j]);
    water[j] = static_cast<float>(blk.wp[j]);
    damage[j] = static_cast<float>(blk.dmg[j]);
    st_out[j] = static_cast<std::uint8_t>(blk.state[j]);
    states |= blk.state[j] & ~blk.dead[j];  // broke at this step (a retired link broke before)
  }
  return states & kBroken;
}

/// Adds the pore water's normal force to every active entry of `inter` (force on b
/// +(A s_w) n, away from a, compression positive s_w = 1.5 (u_a + u_b) / rho_l): a force along the
/// line of centres, so no torque. Also into the stored total normal stress and water pressure.
/// Inside the force stage's parallel region; no barrier at the end.
inline void add_pore_water(Interactions& inter, const std::vector<double>& u, double link_density) {
  const std::size_t m = inter.size();
#pragma omp for schedule(static) nowait
  for (std::size_t k = 0; k < m; ++k) {
    if (!(inter.state[k] & kActive)) continue;
    const auto [a, b] = inter.pair[k];
    const double sw = model::pore_link_stress(u[a], u[b], link_density);
    if (sw == 0) continue;
    inter.force_b[k] += (inter.geometry[k].area * sw) * inter.normal[k];  // pushes b away
    inter.sigma_n[k] = static_cast<float>(inter.sigma_n[k] - sw);
    inter.water_pressure[k] = static_cast<float>(0.5 * (u[a] + u[b]));
  }
}

}  // namespace detail

template <class Law, bool IsContact>
void Simulation::evaluate(Interactions& inter, const Law& law, bool& any_broken) {
  // the energy-tracking form (settings.track_energy): the same arithmetic, plus the law's
  // dissipation of each entry into the stage's array
  std::vector<double>& dis = IsContact ? contact_dissipation_ : link_dissipation_;
  double* const out = settings.track_energy ? dis.data() : nullptr;
  const std::size_t m = inter.size();
  const std::size_t blocks = (m + detail::kLinkBlock - 1) / detail::kLinkBlock;
  const double dt = settings.dt;
  // Fixed blocks of kLinkBlock entries from index 0, whatever the thread count, and every entry
  // computed by the same code: the last, partial block is copied into a full block padded with
  // inert entries and evaluated by the full block's vector code, so an entry's bits depend
  // neither on the thread count nor on whether it falls in the array's last block. A decomposed
  // run holds other lists than the one-rank run (docs/PARALLEL.md): with a short loop of its own
  // for the partial block, one link of a rank's partial block took other last bits than the full
  // block gave it in the one-rank run (Decomposed.EveryPartCountGivesTheOneRankRunInOneProcess,
  // 3 parts, from step 278 on). Called inside the parallel region of compute_forces(); no
  // barrier at the end (the next loop of the region has one).
  // any_broken is the caller's shared flag: set by an atomic write (a reduction onto a reference
  // parameter of an orphaned loop is refused by clang)
#pragma omp for schedule(static) nowait
  for (std::size_t blk = 0; blk < blocks; ++blk) {
    const std::size_t base = blk * detail::kLinkBlock;
    const std::size_t count = std::min<std::size_t>(detail::kLinkBlock, m - base);
    try {
      bool broke;
      if (count == detail::kLinkBlock) {
        broke = out == nullptr ? detail::evaluate_block<Law, IsContact, false>(
                                     inter, particles, law, dt, base, nullptr)
                               : detail::evaluate_block<Law, IsContact, true>(inter, particles, law,
                                                                              dt, base, out);
      } else {
        // the tail: its entries, then copies of its last one, retired (links) or discarded
        // (contacts), evaluated as a full block; its entries' results copied back
        Interactions& t = tail_block_[IsContact ? 1 : 0];
        t.resize(detail::kLinkBlock);
        for (std::size_t j = 0; j < detail::kLinkBlock; ++j)
          t.copy_entry(j, inter, base + std::min(j, count - 1));
        if constexpr (!IsContact)
          for (std::size_t j = count; j < detail::kLinkBlock; ++j) t.state[j] = kBroken | kRetired;
        double tail_dis[3 * detail::kLinkBlock];
        broke =
            out == nullptr
                ? detail::evaluate_block<Law, IsContact, false>(t, particles, law, dt, 0, nullptr)
                : detail::evaluate_block<Law, IsContact, true>(t, particles, law, dt, 0, tail_dis);
        for (std::size_t j = 0; j < count; ++j) inter.copy_entry(base + j, t, j);
        if (out != nullptr)
          for (std::size_t j = 0; j < 3 * count; ++j) out[3 * base + j] = tail_dis[j];
      }
      if (broke) {
#pragma omp atomic write
        any_broken = true;
      }
    } catch (...) {
      // a law's NumericalError (the water EOS pole) must not leave the parallel region, where it
      // would terminate the program: kept, and thrown by forces() after the region
#pragma omp critical(satdem_law_error)
      if (!law_error_) law_error_ = std::current_exception();
    }
  }
}

template <class Law>
bool Simulation::force_region(const Law& law, bool check_neighbors, bool& links_broken) {
  // One parallel region for the whole stage: the neighbour check, links and contacts (no barrier
  // between them), then the spheres. A region costs a wake-up of the other threads, and with
  // OMP_WAIT_POLICY=passive that is several microseconds (bench/RESULTS.md).
  const std::size_t n = particles.size();
  bool moved = false;
  bool contacts_broken = false;  // stays false: neither contact law breaks (LinkResponse::broken)
#pragma omp parallel if (links.size() + contacts.size() > kParallelMin)
  {
    if (check_neighbors) {
#pragma omp for schedule(static) reduction(|| : moved)
      for (std::size_t i = 0; i < n; ++i) moved = moved || moved_past_skin(i);
    }
    if (!moved) {  // the same on every thread: read after the check's barrier
      evaluate<Law, false>(links, law, links_broken);
      evaluate<Law, true>(contacts, law, contacts_broken);
#ifdef _OPENMP
#pragma omp barrier
#endif
      // material.water_model = "pore_pressure" with water_pairs = "intact": the water's pair
      // forces on the interactions (the "initial" form adds its forces after the stage)
      if (pore_pressure_on_interactions()) {
        detail::add_pore_water(links, pore_u_, settings.link_density);
        detail::add_pore_water(contacts, pore_u_, settings.link_density);
#ifdef _OPENMP
#pragma omp barrier
#endif
      }
      gather_and_walls();
    }
  }
  return moved;
}

/// The force stage of one law: what a law table row points to.
template <class Law>
bool force_stage(Simulation& sim, bool check_neighbors, bool& links_broken) {
  return sim.force_region(Law::make(sim), check_neighbors, links_broken);
}

}  // namespace satdem
