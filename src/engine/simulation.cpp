#include "engine/simulation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <span>
#include <stdexcept>
#include <utility>

#include "core/log1p_small.hpp"
#include "core/reduce.hpp"
#include "model/elastic_law.hpp"
#include "model/saturated_law.hpp"
#include "neighbor/pair_search.hpp"

namespace satdem {

namespace {

/// Interactions per SIMD block: four AVX-512 vectors. 32 against 16 made the saturated step 18 %
/// faster (the law's long dependency chains overlap across more vectors, and the per-block set-up
/// is shared by more links) and left the elastic one unchanged; 64 gained nothing more
/// (bench/RESULTS.md, "Latest").
constexpr std::size_t kLinkBlock = 32;
static_assert(sizeof(Vec3) == 3 * sizeof(double), "Vec3 arrays are read as flat doubles");

/// A pair as one 64-bit key, (a, b) -> a * 2^32 + b (indices are >= 0), which orders pairs as
/// (a, b) does. The merges of the contact lists compare with it: std::array's operators compiled
/// to calls to memcmp (8 % of a rebuild, bench/RESULTS.md, session 4).
std::uint64_t pair_key(const std::array<Index, 2>& p) {
  return (std::uint64_t(std::uint32_t(p[0])) << 32) | std::uint64_t(std::uint32_t(p[1]));
}

/// Contact `k` of `from` into slot `out` of `to`, with its history (the merges of the contact
/// list).
void copy_contact(Interactions& to, std::size_t out, const Interactions& from, std::size_t k) {
  to.pair[out] = from.pair[k];
  to.geometry[out] = from.geometry[k];
  to.normal[out] = from.normal[k];
  to.eps_s[out] = from.eps_s[k];
  to.history[out] = from.history[k];
  to.state[out] = from.state[k];
}

/// A new contact candidate for pair `pr` in slot `out` of `to`: reference distance R_a + R_b,
/// area pi min(R)^2, the pair's mean S_r (MODEL.md 8), no history.
void new_contact(Interactions& to, std::size_t out, const std::array<Index, 2>& pr,
                 const Particles& P) {
  const auto [a, b] = pr;
  const double ra = P.radius[a], rb = P.radius[b];
  const double rmin = std::min(ra, rb);
  to.pair[out] = pr;
  to.geometry[out] = {kPi * rmin * rmin, ra + rb, 0.5 * (P.saturation[a] + P.saturation[b])};
  to.state[out] = 0;
}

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
  alignas(64) double sat[B];              ///< S_r
  alignas(64) double lam[B];              ///< lambda of eq. 24 to use; < 0: the printed eq. 28
  alignas(64) double kap[B], emx[B];      ///< kappa, largest compaction
  alignas(64) double slip[B];             ///< plastic slip of this step
  alignas(64) double pole[B];             ///< 1: the water reached its EOS pole
  alignas(64) std::int64_t fresh[B];      ///< contact not touching at the last step
  alignas(64) std::int64_t separated[B];  ///< contact apart (no law, no force)
  alignas(64) std::int64_t state[B];      ///< state bits to store (64 bits wide, as the doubles)
};

/// Evaluates the entries [base, base + count) of `inter`: kinematics, law, forces and torques
/// written into their slots. Returns whether one of them broke.
template <class Law, bool IsContact, bool Full>
bool evaluate_block(Interactions& inter, const Particles& P, const Law& law, double dt,
                    std::size_t base, std::size_t count) {
  // A full block has a compile-time trip count (vector code only); the last, partial block of
  // the array runs the same arithmetic in a short loop.
  const std::size_t nb = Full ? kLinkBlock : count;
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
    const double dun = dux * nx + duy * ny + duz * nz;
    const double inv_d0 = 1.0 / d0;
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
      // (S_r = 0 in the law); lambda(S_r) of eq. 28 where either sphere's water carries pressure,
      // lambda_0 elsewhere
      for (std::size_t j = 0; j < nb; ++j) {
        const double u = law.pore_u[pair[j][0]] + law.pore_u[pair[j][1]];
        blk.sat[j] = 0;
        blk.lam[j] = u > 0 ? model::sliding_coefficient(law.p, geo[j].saturation) : law.p.lambda_0;
        blk.kap[j] = hist[j].kappa;
        blk.emx[j] = hist[j].max_compaction;
        __asm__ __volatile__("");
      }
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
          blk.tby[j], blk.tbz[j], blk.tt[j], blk.kap[j], blk.emx[j], blk.lam[j]);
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
      blk.pole[j] = r.pole;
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
      blk.state[j] = kActive;  // never breaks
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
        hist[j] = model::LinkHistory{};
        blk.state[j] = 0;
        continue;
      }
      respond(j);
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
  std::int64_t states = 0;
#pragma omp simd reduction(| : states)
  for (std::size_t j = 0; j < nb; ++j) {
    sigma_n[j] = static_cast<float>(blk.sig[j]);
    water[j] = static_cast<float>(blk.wp[j]);
    damage[j] = static_cast<float>(blk.dmg[j]);
    st_out[j] = static_cast<std::uint8_t>(blk.state[j]);
    states |= blk.state[j];
  }
  return states & kBroken;
}

struct ElasticLaw {
  static constexpr LinkForm kLinks = LinkForm::Elastic;
  const model::LinkParams& p;
  model::LinkResponse link(const model::InteractionGeometry& g, const model::InteractionStrain& k,
                           const model::LinkHistory& h) const {
    return model::elastic_link(p, g, k, h);
  }
  model::LinkResponse contact(const model::InteractionGeometry& g,
                              const model::InteractionStrain& k,
                              const model::LinkHistory& h) const {
    return model::elastic_contact(p, g, k, h);
  }
};

struct SaturatedLaw {
  static constexpr LinkForm kLinks = LinkForm::Saturated;
  const model::LinkParams& p;
  double tan_phi = std::tan(p.link_friction_angle());  ///< eq. 24, once per stage
  /// The per-sphere pore pressure (material.water_model = "pore_pressure"), or null: the printed
  /// water of eq. 26-27. With it the law sees S_r = 0 (dry envelope, no water term of its own).
  const double* pore_u = nullptr;
  model::InteractionGeometry skeleton(const model::InteractionGeometry& g) const {
    return pore_u == nullptr ? g : model::InteractionGeometry{g.area, g.d0, 0.0};
  }
  model::LinkResponse link(const model::InteractionGeometry& g, const model::InteractionStrain& k,
                           const model::LinkHistory& h) const {
    return model::saturated_link(p, skeleton(g), k, h);
  }
  model::LinkResponse contact(const model::InteractionGeometry& g,
                              const model::InteractionStrain& k,
                              const model::LinkHistory& h) const {
    return model::residual_contact(p, skeleton(g), k, h);
  }
};

/// Adds the pore water's normal force to every active entry of `inter` (force on b
/// +(A s_w) n, away from a, compression positive s_w = 1.5 (u_a + u_b) / rho_l): a force along the
/// line of centres, so no torque. Also into the stored total normal stress and water pressure.
void add_pore_water(Interactions& inter, const std::vector<double>& u, double link_density) {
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
  const auto pairs = neighbor::find_pairs(
      std::span<const Vec3>(x), std::span<const double>(particles.radius), interaction_radius, 0.0);
  links.clear();
  links.resize(pairs.size());
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const auto [a, b] = pairs[k];
    const Vec3 d = x[b] - x[a];
    const double rmin = std::min(particles.radius[a], particles.radius[b]);
    links.pair[k] = {a, b};
    const double dist = length3(d[0], d[1], d[2]);  // as evaluate() measures it
    links.geometry[k] = {kPi * rmin * rmin, dist,
                         0.5 * (particles.saturation[a] + particles.saturation[b])};
    const double inv_dist = 1.0 / dist;
    links.normal[k] = Vec3(d[0] * inv_dist, d[1] * inv_dist, d[2] * inv_dist);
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
      const double kr =
          (with_moments ? std::max(model::bending_stiffness(p, g), model::twisting_stiffness(p, g))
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
  if (settings.law == LawKind::Saturated &&
      settings.water_model == model::WaterModel::PorePressure) {
    // the water's undrained stiffness (model::pore_water_stiffness) with the EOS tangent at the
    // design pressure, the largest of model::capped_water_pressure()
    const double tangent = model::mie_gruneisen_tangent(
        p, model::mie_gruneisen_compression_at(p, settings.pore.design_pressure));
    auto add_water = [&](const Interactions& inter) {
      for (std::size_t k = 0; k < inter.size(); ++k) {
        const auto& g = inter.geometry[k];
        const auto [a, b] = inter.pair[k];
        const double kw = model::pore_water_stiffness(g.area, g.d0, tangent, g.saturation, p.phi_i,
                                                      settings.link_density);
        k_trans[a] += kw;
        k_trans[b] += kw;
      }
    };
    add_water(links);
    add_water(contacts);
  }
  double dt = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    const double kw = walls.enabled ? 2.0 * wall_stiffness(static_cast<Index>(i)) : 0.0;
    const double kt = k_trans[i] + kw;
    if (kt > 0) dt = std::min(dt, std::sqrt(particles.mass[i] / kt));
    if (k_rot[i] > 0) dt = std::min(dt, std::sqrt(particles.inertia[i] / k_rot[i]));
  }
  return dt;
}

void Simulation::update_pore_pressure() {
  const std::size_t n = particles.size();
  const auto& P = particles;
  const auto& p = settings.params;
  // per sphere: sum of w eps_n and of w (w = A D0) over its intact links and touching contacts
  const bool deformation = settings.pore.pairs == model::PorePairs::Deformation;
  std::vector<double>& sums = pore_scratch_;
  // per sphere [w eps, w, compaction, next compaction]; Deformation: then 9 per sphere, G_i
  sums.assign((deformation ? 13 : 4) * n, 0.0);
  auto accumulate = [&](const Interactions& inter, bool is_contact) {
    for (std::size_t k = 0; k < inter.size(); ++k) {
      if (!is_contact && (inter.state[k] & kBroken)) continue;
      const auto [a, b] = inter.pair[k];
      const auto& g = inter.geometry[k];
      const Vec3 d = P.position[b] - P.position[a];
      const double dist = length3(d[0], d[1], d[2]);
      if (is_contact && !(dist < g.d0)) continue;  // apart: no contact
      const double eps = std::log(dist / g.d0);
      const double w = g.area * g.d0;
      for (Index i : inter.pair[k]) {
        sums[4 * i] += w * eps;
        sums[4 * i + 1] += w;
      }
    }
  };
  const bool initial = settings.pore.pairs == model::PorePairs::Initial || deformation;
  if (initial) {
    if (pore_pairs_.empty()) {  // the links as they are at the first evaluation: the start
      for (std::size_t k = 0; k < links.size(); ++k) {
        if (links.state[k] & kBroken) continue;
        pore_pairs_.push_back(links.pair[k]);
        pore_d0_.push_back(links.geometry[k].d0);
        pore_w_.push_back(links.geometry[k].area * links.geometry[k].d0);
      }
    }
    if (deformation) {
      // F_i = A_i M_i^-1, A_i = sum w dx dX^T, M_i = sum w dX dX^T over the initial pairs
      // (dX from the initial positions): the best-fit deformation gradient of the neighbourhood;
      // the compaction is -ln det F_i, and G_i = M_i^-1 F_i^-1 gives its gradient
      std::vector<Mat3> A(n, Mat3::Zero()), M(n, Mat3::Zero());
      for (std::size_t k = 0; k < pore_pairs_.size(); ++k) {
        const auto [a, b] = pore_pairs_[k];
        const Vec3 dX = P.initial_position[b] - P.initial_position[a];
        const Vec3 dx = P.position[b] - P.position[a];
        const double w = pore_w_[k];
        const Mat3 ax = w * dx * dX.transpose(), mx = w * dX * dX.transpose();
        A[a] += ax;
        A[b] += ax;  // (-dx)(-dX)^T
        M[a] += mx;
        M[b] += mx;
        sums[4 * a + 1] += w;
        sums[4 * b + 1] += w;
      }
      for (std::size_t i = 0; i < n; ++i) {
        const double scale = M[i].trace() / 3;
        if (!(sums[4 * i + 1] > 0) || !(M[i].determinant() > 1e-9 * scale * scale * scale))
          continue;
        const Mat3 Minv = M[i].inverse();
        const Mat3 F = A[i] * Minv;
        const double J = F.determinant();
        if (!(J > 0)) continue;
        sums[4 * i + 2] = -std::log(J);
        const Mat3 G = Minv * F.inverse();
        for (int r = 0; r < 3; ++r)
          for (int c = 0; c < 3; ++c) sums[4 * n + 9 * i + 3 * r + c] = G(r, c);
      }
    } else {
      for (std::size_t k = 0; k < pore_pairs_.size(); ++k) {
        const auto [a, b] = pore_pairs_[k];
        const Vec3 d = P.position[b] - P.position[a];
        const double eps = std::log(length3(d[0], d[1], d[2]) / pore_d0_[k]);
        sums[4 * a] += pore_w_[k] * eps;
        sums[4 * a + 1] += pore_w_[k];
        sums[4 * b] += pore_w_[k] * eps;
        sums[4 * b + 1] += pore_w_[k];
      }
    }
  } else {
    accumulate(links, false);
    accumulate(contacts, true);
  }
  if (!deformation)
    for (std::size_t i = 0; i < n; ++i)
      sums[4 * i + 2] = model::sphere_compaction(sums[4 * i], sums[4 * i + 1]);
  // neighbour averages: each sphere's compaction becomes the weight-averaged compaction of itself
  // and the spheres it is linked to (weights: their W), so a uniform field stays as it is
  for (int pass = 0; pass < settings.pore.smoothing; ++pass) {
    for (std::size_t i = 0; i < n; ++i) {
      sums[4 * i] = sums[4 * i + 1] * sums[4 * i + 2];  // reused: sum of W e
      sums[4 * i + 3] = sums[4 * i + 1];                // sum of W
    }
    auto spread = [&](Index a, Index b) {
      sums[4 * a] += sums[4 * b + 1] * sums[4 * b + 2];
      sums[4 * a + 3] += sums[4 * b + 1];
      sums[4 * b] += sums[4 * a + 1] * sums[4 * a + 2];
      sums[4 * b + 3] += sums[4 * a + 1];
    };
    if (initial) {
      for (const auto& pr : pore_pairs_) spread(pr[0], pr[1]);
    } else {
      for (std::size_t k = 0; k < links.size(); ++k)
        if (!(links.state[k] & kBroken)) spread(links.pair[k][0], links.pair[k][1]);
    }
    for (std::size_t i = 0; i < n; ++i)
      sums[4 * i + 2] = sums[4 * i + 3] > 0 ? sums[4 * i] / sums[4 * i + 3] : sums[4 * i + 2];
  }
  pore_u_.assign(n, 0.0);
  pore_eta_.assign(n, 0.0);
  const double eta_cap = model::mie_gruneisen_compression_at(p, settings.pore.design_pressure);
  for (std::size_t i = 0; i < n; ++i) {
    const double eta = model::pore_water_compression(sums[4 * i + 2], settings.pore.closure,
                                                     P.saturation[i], p.phi_i);
    pore_eta_[i] = eta;
    pore_u_[i] = model::capped_water_pressure(p, eta, eta_cap);
  }
  if (!initial) return;
  // PorePairs::Initial: the forces are those of the potential sum_i V_i Phi(e_i) (Phi' = u,
  // V_i = W_i / (2 rho_l), e the averaged compaction): each pair carries
  // 1.5 w_k (ub_a + ub_b) / (rho_l D), where ub is u averaged back through the transpose of the
  // neighbour average, ub_j = sum over i in {j and its neighbours} of (W_i / S_i) ub_i per pass
  // (S_i the weight sum of sphere i's average). Stored in slot 0 of the scratch for
  // add_pore_pair_forces().
  for (std::size_t i = 0; i < n; ++i) sums[4 * i] = pore_u_[i];
  for (int pass = 0; pass < settings.pore.smoothing; ++pass) {
    for (std::size_t i = 0; i < n; ++i)  // t_i = W_i ub_i / S_i into slot 2 (no longer needed)
      sums[4 * i + 2] = sums[4 * i + 3] > 0 ? sums[4 * i + 1] * sums[4 * i] / sums[4 * i + 3] : 0;
    for (std::size_t i = 0; i < n; ++i) sums[4 * i] = sums[4 * i + 2];
    for (const auto& pr : pore_pairs_) {
      sums[4 * pr[0]] += sums[4 * pr[1] + 2];
      sums[4 * pr[1]] += sums[4 * pr[0] + 2];
    }
  }
}

void Simulation::add_pore_pair_forces() {
  const auto& ub = pore_scratch_;
  const double rho = settings.link_density;
  if (!(rho > 0)) return;
  const std::size_t n = particles.size();
  if (settings.pore.pairs == model::PorePairs::Deformation) {
    // f = sum_i V_i ub_i d ln det F_i / dx, V_i = W_i / (2 rho_l); d ln det F_i / d dx_k =
    // w_k G_i^T dX_k with dx_k, dX_k from sphere i to its neighbour
    auto G = [&](Index i) {
      Mat3 g;
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) g(r, c) = ub[4 * n + 9 * i + 3 * r + c];
      return g;
    };
    for (std::size_t k = 0; k < pore_pairs_.size(); ++k) {
      const auto [a, b] = pore_pairs_[k];
      const double ca = ub[4 * a] * ub[4 * a + 1] / (2 * rho);
      const double cb = ub[4 * b] * ub[4 * b + 1] / (2 * rho);
      if (ca == 0 && cb == 0) continue;
      const Vec3 dX = particles.initial_position[b] - particles.initial_position[a];
      const Vec3 ga = pore_w_[k] * (G(a).transpose() * dX);   // d ln det F_a / d x_b
      const Vec3 gb = pore_w_[k] * (G(b).transpose() * -dX);  // d ln det F_b / d x_a
      particles.force[b] += ca * ga - cb * gb;
      particles.force[a] += cb * gb - ca * ga;
    }
    return;
  }
  for (std::size_t k = 0; k < pore_pairs_.size(); ++k) {
    const auto [a, b] = pore_pairs_[k];
    const double u = ub[4 * a] + ub[4 * b];
    if (u == 0) continue;
    const Vec3 d = particles.position[b] - particles.position[a];
    const double dist = length3(d[0], d[1], d[2]);
    const Vec3 f = (1.5 * pore_w_[k] * u / (rho * dist * dist)) * d;  // repulsive, along n
    particles.force[a] -= f;
    particles.force[b] += f;
  }
}

void Simulation::update_neighbors() {
  const std::size_t n = particles.size();
  bool moved = true;
  if (neighbors_valid_) {
    const double limit = 0.25 * settings.skin * settings.skin;  // (skin / 2)^2
    moved = false;
#pragma omp parallel for schedule(static) reduction(|| : moved) if (n > kParallelMin)
    for (std::size_t i = 0; i < n; ++i)
      moved = moved || (particles.position[i] - position_at_rebuild_[i]).squaredNorm() > limit;
    if (!moved && !links_broke_) return;
  }
  // Drop broken links for good; their pairs become contact candidates below.
  if (links_broke_) {
    std::vector<std::uint8_t> keep(links.size());
    std::vector<std::array<Index, 2>> broken;  // in link order, i.e. sorted by pair
    for (std::size_t k = 0; k < links.size(); ++k) {
      keep[k] = !(links.state[k] & kBroken);
      if (!keep[k]) broken.push_back(links.pair[k]);
    }
    links.compact(keep);
    links_broke_ = false;
    if (!moved) {  // the candidate list still holds: only the broken links' pairs join it
      add_contact_candidates(broken);
      return;
    }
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
      const std::uint64_t k = pair_key(pr);
      while (li < links.size() && pair_key(links.pair[li]) < k) ++li;
      count += (li < links.size() && pair_key(links.pair[li]) == k) ? 0 : 1;
    }
  }
  Interactions next;
  next.resize(count);
  std::size_t out = 0, old = 0, li = 0;
  for (const auto& pr : candidates) {
    const std::uint64_t k = pair_key(pr);
    while (li < links.size() && pair_key(links.pair[li]) < k) ++li;
    if (li < links.size() && pair_key(links.pair[li]) == k) continue;
    while (old < contacts.size() && pair_key(contacts.pair[old]) < k) ++old;
    if (old < contacts.size() && pair_key(contacts.pair[old]) == k)
      copy_contact(next, out, contacts, old);
    else
      new_contact(next, out, pr, particles);
    ++out;
  }
  contacts = std::move(next);
  position_at_rebuild_ = particles.position;
  neighbors_valid_ = true;
  adjacency_valid_ = false;
  ++rebuilds_;
}

void Simulation::add_contact_candidates(const std::vector<std::array<Index, 2>>& pairs) {
  // Both lists are sorted by pair and disjoint (a linked pair is never a candidate). A kept
  // contact carries what a full rebuild keeps (update_neighbors() above), so the two give the same
  // touching contacts with the same history, in the same order: the same forces. The new pairs
  // join whatever their distance; a full rebuild drops them once they are beyond the cutoff.
  Interactions next;
  next.resize(contacts.size() + pairs.size());
  std::size_t out = 0, old = 0;
  for (const auto& pr : pairs) {
    const std::uint64_t k = pair_key(pr);
    for (; old < contacts.size() && pair_key(contacts.pair[old]) < k; ++old, ++out)
      copy_contact(next, out, contacts, old);
    new_contact(next, out, pr, particles);
    ++out;
  }
  for (; old < contacts.size(); ++old, ++out) copy_contact(next, out, contacts, old);
  contacts = std::move(next);
  adjacency_valid_ = false;
  ++rebuilds_;  // the contact list changed (the time-step guard re-checks on this count)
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
void Simulation::evaluate(Interactions& inter, const Law& law, bool& any_broken) {
  const std::size_t m = inter.size();
  const std::size_t blocks = (m + kLinkBlock - 1) / kLinkBlock;
  const double dt = settings.dt;
  // Fixed blocks of kLinkBlock entries from index 0, whatever the thread count: every entry is
  // computed by the same code (the last, partial block by the same short loop), so the results
  // are independent of the number of threads. Called inside the parallel region of
  // compute_forces(); no barrier at the end (the next loop of the region has one).
  // any_broken is the caller's shared flag: set by an atomic write (a reduction onto a reference
  // parameter of an orphaned loop is refused by clang)
#pragma omp for schedule(static) nowait
  for (std::size_t blk = 0; blk < blocks; ++blk) {
    const std::size_t base = blk * kLinkBlock;
    const std::size_t count = std::min<std::size_t>(kLinkBlock, m - base);
    try {
      const bool broke =
          count == kLinkBlock
              ? evaluate_block<Law, IsContact, true>(inter, particles, law, dt, base, count)
              : evaluate_block<Law, IsContact, false>(inter, particles, law, dt, base, count);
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

void Simulation::count_broken_links() {
  std::size_t count = 0;
  for (std::size_t k = 0; k < links.size(); ++k) count += (links.state[k] & kBroken) ? 1 : 0;
  broken_total_ += count;  // compacted away at the next neighbour update
  links_broke_ = true;
}

void Simulation::gather_and_walls() {
  // Per sphere: the sum of its interactions' forces in the fixed CSR order, then the walls (their
  // pushes and, per block of kWallBlock spheres in order, their sum: independent of threads).
  // Called inside the parallel region of compute_forces(), after the interactions' barrier, as
  // its last loop: no barrier at the end (the region's end has one).
  const std::size_t n = particles.size();
  const std::size_t blocks = (n + kWallBlock - 1) / kWallBlock;
  auto& P = particles;
#pragma omp for schedule(static) nowait
  for (std::size_t blk = 0; blk < blocks; ++blk) {
    const std::size_t end = std::min(n, (blk + 1) * kWallBlock);
    std::array<double, 6> wall_sum{};
    for (std::size_t i = blk * kWallBlock; i < end; ++i) {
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
      if (walls.enabled) {
        auto& wf = wall_force_of_particle_[i];
        const double r = P.radius[i];
        const double kw = wall_stiffness(static_cast<Index>(i));
        for (int axis = 0; axis < 3; ++axis) {
          const double xi = P.position[i][axis];
          // compression only, frictionless (MODEL.md 9)
          wf[2 * axis] = kw * std::max(0.0, r - (xi - walls.at(axis, 0).position));
          wf[2 * axis + 1] = kw * std::max(0.0, r - (walls.at(axis, 1).position - xi));
          f[axis] += wf[2 * axis] - wf[2 * axis + 1];
        }
        for (int w = 0; w < 6; ++w) wall_sum[w] += wf[w];
      }
      P.force[i] = f;
      P.torque[i] = t;
    }
    wall_partial_[blk] = wall_sum;
  }
}

void Simulation::advance_interactions() { forces(false); }

void Simulation::compute_forces() {
  // The force stage writes each interaction's new state in place (its fastest form): keep what
  // it writes, run it, and put it back; the forces, torques and the per-evaluation outputs
  // (sigma_n, water pressure, damage) are those of the evaluation.
  struct Kept {
    std::vector<Vec3> normal, eps_s, theta_b;
    std::vector<double> theta_t;
    std::vector<model::LinkHistory> history;
    std::vector<std::uint8_t> state;
  };
  auto keep = [](const Interactions& in) {
    return Kept{in.normal, in.eps_s, in.theta_b, in.theta_t, in.history, in.state};
  };
  auto restore = [](Interactions& in, Kept& k) {
    in.normal.swap(k.normal);
    in.eps_s.swap(k.eps_s);
    in.theta_b.swap(k.theta_b);
    in.theta_t.swap(k.theta_t);
    in.history.swap(k.history);
    in.state.swap(k.state);
  };
  Kept kept_links = keep(links), kept_contacts = keep(contacts);
  const std::size_t broken_total = broken_total_;
  const bool links_broke = links_broke_;
  auto put_back = [&] {
    restore(links, kept_links);
    restore(contacts, kept_contacts);
    broken_total_ = broken_total;
    links_broke_ = links_broke;
  };
  try {
    forces(false);
  } catch (...) {
    put_back();
    throw;
  }
  put_back();
}

bool Simulation::forces(bool check_neighbors) {
  if (!adjacency_valid_) build_adjacency();
  const std::size_t n = particles.size();
  wall_force_of_particle_.resize(n);
  wall_partial_.resize((n + kWallBlock - 1) / kWallBlock);
  bool moved = false, links_broken = false;
  bool contacts_broken = false;  // stays false: neither contact law breaks (LinkResponse::broken)
  const double limit = 0.25 * settings.skin * settings.skin;  // (skin / 2)^2
  const model::LinkParams& p = settings.params;
  // the per-sphere pore pressure from the positions the interactions are evaluated at (the
  // saturated law only: elasticity has no water)
  const bool pore =
      settings.law == LawKind::Saturated && settings.water_model == model::WaterModel::PorePressure;
  if (pore) update_pore_pressure();
  // One parallel region for the whole stage: the neighbour check, links and contacts (no barrier
  // between them), then the spheres. A region costs a wake-up of the other threads, and with
  // OMP_WAIT_POLICY=passive that is several microseconds (bench/RESULTS.md).
  auto stage = [&](const auto& law) {
    using Law = std::decay_t<decltype(law)>;
#pragma omp parallel if (links.size() + contacts.size() > kParallelMin)
    {
      if (check_neighbors) {
#pragma omp for schedule(static) reduction(|| : moved)
        for (std::size_t i = 0; i < n; ++i)
          moved = moved || (particles.position[i] - position_at_rebuild_[i]).squaredNorm() > limit;
      }
      if (!moved) {  // the same on every thread: read after the check's barrier
        evaluate<Law, false>(links, law, links_broken);
        evaluate<Law, true>(contacts, law, contacts_broken);
#ifdef _OPENMP
#pragma omp barrier
#endif
        if (pore && settings.pore.pairs == model::PorePairs::Intact) {
          add_pore_water(links, pore_u_, settings.link_density);
          add_pore_water(contacts, pore_u_, settings.link_density);
#ifdef _OPENMP
#pragma omp barrier
#endif
        }
        gather_and_walls();
      }
    }
  };
  law_error_ = nullptr;
  switch (settings.law) {
    case LawKind::Elastic:
      stage(ElasticLaw{p});
      break;
    case LawKind::Saturated:
      if (pore)
        stage(SaturatedLaw{p, std::tan(p.link_friction_angle()), pore_u_.data()});
      else
        stage(SaturatedLaw{p});
      break;
  }
  if (law_error_) std::rethrow_exception(std::exchange(law_error_, nullptr));
  if (moved) return false;  // nothing computed: the caller rebuilds the neighbour list first
  if (pore && settings.pore.pairs != model::PorePairs::Intact) add_pore_pair_forces();
  if (links_broken) count_broken_links();
  if (!walls.enabled) {
    for (auto& w : walls.wall) w.force = 0;
    return true;
  }
  std::array<double, 6> total{};
  for (const auto& s : wall_partial_)
    for (int w = 0; w < 6; ++w) total[w] += s[w];
  for (int w = 0; w < 6; ++w) walls.wall[w].force = total[w];
  return true;
}

void Simulation::integrate() {
  // Leapfrog with Cundall local damping (MODEL.md 9): a force opposing the velocity,
  // proportional to |f|. Per block of kIntegrateBlock spheres: every degree of freedom is advanced
  // as if free, in a vectorised loop over the flat component arrays; the few blocked ones get
  // their prescribed velocity back (saved before); then the positions advance. Per component the
  // arithmetic is that of a loop over spheres (a branch per blocked bit kept the old loop
  // scalar: 7 % of a step). One loop over the blocks: one barrier per step, as before.
  constexpr std::size_t kIntegrateBlock = 64;
  const std::size_t n = particles.size();
  const std::size_t blocks = (n + kIntegrateBlock - 1) / kIntegrateBlock;
  const double dt = settings.dt;
  const double c = settings.damping;
  auto& P = particles;
  double* V = P.velocity.data()->data();
  double* W = P.spin.data()->data();
  double* X = P.position.data()->data();
  const double* F = P.force.data()->data();
  const double* T = P.torque.data()->data();
  const double* M = P.mass.data();
  const double* I = P.inertia.data();
  const std::uint8_t* blocked = P.blocked.data();
  // f - c |f| sign(v); c = 0 leaves f as it is (the same test as before, hoisted out of the loop)
  const bool damping = c > 0;
  auto damped = [c](double f, double v) {
    const double sign = v > 0 ? 1.0 : (v < 0 ? -1.0 : 0.0);
    return f - c * std::abs(f) * sign;
  };
#pragma omp parallel for schedule(static) if (n > kParallelMin)
  for (std::size_t blk = 0; blk < blocks; ++blk) {
    const std::size_t begin = blk * kIntegrateBlock, end = std::min(n, begin + kIntegrateBlock);
    std::uint8_t any = 0;
    for (std::size_t i = begin; i < end; ++i) any |= blocked[i];
    std::array<double, 6 * kIntegrateBlock> saved;  // v and w of the block, if one is blocked
    if (any) {
      std::copy(V + 3 * begin, V + 3 * end, saved.begin());
      std::copy(W + 3 * begin, W + 3 * end, saved.begin() + 3 * kIntegrateBlock);
    }
    if (damping) {
#pragma omp simd
      for (std::size_t i = begin; i < end; ++i) {
        const double m = M[i], in = I[i];
        V[3 * i] += dt * damped(F[3 * i], V[3 * i]) / m;
        V[3 * i + 1] += dt * damped(F[3 * i + 1], V[3 * i + 1]) / m;
        V[3 * i + 2] += dt * damped(F[3 * i + 2], V[3 * i + 2]) / m;
        W[3 * i] += dt * damped(T[3 * i], W[3 * i]) / in;
        W[3 * i + 1] += dt * damped(T[3 * i + 1], W[3 * i + 1]) / in;
        W[3 * i + 2] += dt * damped(T[3 * i + 2], W[3 * i + 2]) / in;
      }
    } else {
#pragma omp simd
      for (std::size_t i = begin; i < end; ++i) {
        const double m = M[i], in = I[i];
        V[3 * i] += dt * F[3 * i] / m;
        V[3 * i + 1] += dt * F[3 * i + 1] / m;
        V[3 * i + 2] += dt * F[3 * i + 2] / m;
        W[3 * i] += dt * T[3 * i] / in;
        W[3 * i + 1] += dt * T[3 * i + 1] / in;
        W[3 * i + 2] += dt * T[3 * i + 2] / in;
      }
    }
    if (any) {
      for (std::size_t i = begin; i < end; ++i) {
        for (std::size_t a = 0; a < 3; ++a) {
          if (blocked[i] & (1u << a)) V[3 * i + a] = saved[3 * (i - begin) + a];
          if (blocked[i] & (8u << a))
            W[3 * i + a] = saved[3 * kIntegrateBlock + 3 * (i - begin) + a];
        }
      }
    }
#pragma omp simd
    for (std::size_t k = 3 * begin; k < 3 * end; ++k) X[k] += dt * V[k];
  }
}

void Simulation::move_walls() {
  if (!walls.enabled) return;
  for (auto& w : walls.wall) w.position += w.velocity * settings.dt;
}

void Simulation::step(const Observer* observer) {
  using Clock = std::chrono::steady_clock;
  auto since = [](Clock::time_point& t) {
    const auto now = Clock::now();
    const double s = std::chrono::duration<double>(now - t).count();
    t = now;
    return s;
  };
  auto t = Clock::now();
  // Usually the neighbour list holds: check it and compute the forces in one parallel region.
  const bool held = neighbors_valid_ && !links_broke_ && forces(true);
  stage_times.forces += since(t);
  if (!held) {
    update_neighbors();
    if (!adjacency_valid_) build_adjacency();  // part of the update's cost, not of the forces'
    stage_times.neighbors += since(t);
    forces(false);
    stage_times.forces += since(t);
  }
  if (observer) (*observer)(*this);  // state and forces of the same instant
  t = Clock::now();                  // the observer's time is its caller's
  integrate();
  stage_times.integrate += since(t);
  move_walls();
  stage_times.walls += since(t);
  ++stage_times.steps;
  time += settings.dt;
  ++step_count;
}

Observation Simulation::observe() const {
  Observation o;
  const auto& P = particles;
  const std::size_t n = P.size();
  o.kinetic_energy = deterministic_sum<double>(n, 0.0, [&](std::size_t i) {
    return 0.5 * P.mass[i] * P.velocity[i].squaredNorm() +
           0.5 * P.inertia[i] * P.spin[i].squaredNorm();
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
        m(axis, axis) -=
            wall_force_of_particle_[i][2 * axis] * (xi - walls.at(axis, 0).position) +
            wall_force_of_particle_[i][2 * axis + 1] * (walls.at(axis, 1).position - xi);
      }
      return m;
    });
  }
  const double volume = walls.enabled ? walls.volume() : reference_volume;
  if (volume > 0) o.stress = 0.5 * (sum + sum.transpose()) / volume;

  const double net = deterministic_sum<double>(
      n, 0.0, [&](std::size_t i) { return P.blocked[i] ? 0.0 : P.force[i].norm(); });
  const std::size_t free_count = deterministic_sum<std::size_t>(
      n, std::size_t{0},
      [&](std::size_t i) { return P.blocked[i] ? std::size_t{0} : std::size_t{1}; });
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
