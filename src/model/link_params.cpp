#include "model/link_params.hpp"

#include <fmt/format.h>

#include <cmath>
#include <limits>

#include "core/error.hpp"

namespace satdem::model {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Field {
  double LinkParams::*member;
  ParamSpec spec;
};

const std::vector<Field>& fields() {
  static const std::vector<Field> table = [] {
    const LinkParams d;
    // clang-format off
    return std::vector<Field>{
      {&LinkParams::E,          {"E", "Pa", d.E, 0, kInf, false, true, "link Young modulus (eq. 6, 11); calibrate it to the macroscopic E"}},
      {&LinkParams::G,          {"G", "Pa", d.G, 0, kInf, false, true, "link shear modulus (eq. 7, 12); calibrate G/E to the macroscopic nu"}},
      {&LinkParams::alpha_b,    {"alpha_b", "-", d.alpha_b, 0, 1, true, true, "bending stiffness coefficient, K_b = alpha_b K_s A_eq (eq. 17)"}},
      {&LinkParams::alpha_t,    {"alpha_t", "-", d.alpha_t, 0, 1, true, true, "twisting stiffness coefficient, K_t = alpha_t K_s A_eq (eq. 18)"}},
      {&LinkParams::eps_0,      {"eps_0", "-", d.eps_0, 0, kInf, false, true, "tensile elastic limit strain; tensile strength E eps_0 (eq. 19)"}},
      {&LinkParams::eps_f,      {"eps_f", "-", d.eps_f, 0, kInf, false, true, "tensile failure strain, the link breaks when kappa reaches it (eq. 20)"}},
      {&LinkParams::eps_el,     {"eps_el", "-", d.eps_el, 0, kInf, false, true, "compressive elastic limit strain, magnitude (eq. 21)"}},
      {&LinkParams::eps_pl,     {"eps_pl", "-", d.eps_pl, 0, kInf, false, true, "compaction strain of a dry link (pore closure), magnitude (eq. 22)"}},
      {&LinkParams::k_p,        {"k_p", "-", d.k_p, 0, kInf, false, true, "strain hardening ratio: the compaction modulus is E / k_p (eq. 22)"}},
      {&LinkParams::k_h,        {"k_h", "-", d.k_h, 1, kInf, true, true, "consolidated stiffness ratio: modulus k_h E after consolidation (eq. 23)"}},
      {&LinkParams::C_0,        {"C_0", "Pa", d.C_0, 0, kInf, true, true, "shear cohesion of a link (eq. 24)"}},
      {&LinkParams::Phi_c,      {"Phi_c", "rad", d.Phi_c, 0, kPi / 2, true, false, "contact friction angle (paper 3.1.2)"}},
      {&LinkParams::Phi,        {"Phi", "rad", d.Phi, -1, kPi / 2, true, false, "link friction angle in eq. 24; -1 means: use Phi_c"}},
      {&LinkParams::lambda_0,   {"lambda_0", "-", d.lambda_0, 0, kInf, true, true, "dry sliding threshold coefficient (eq. 28)"}},
      {&LinkParams::lambda_100, {"lambda_100", "-", d.lambda_100, 0, kInf, true, true, "saturated sliding threshold coefficient (eq. 28)"}},
      {&LinkParams::phi_i,      {"phi_i", "-", d.phi_i, 0, 1, true, false, "initial porosity of the concrete (eq. 26)"}},
      {&LinkParams::rho_w,      {"rho_w", "kg/m^3", d.rho_w, 0, kInf, false, true, "water density rho_0 (eq. 27)"}},
      {&LinkParams::C_w,        {"C_w", "m/s", d.C_w, 0, kInf, false, true, "sound speed in water C_w0 (eq. 27)"}},
      {&LinkParams::s_w,        {"s_w", "-", d.s_w, 0, kInf, true, true, "Mie-Grueneisen slope s of water (eq. 27)"}},
      {&LinkParams::Gamma_w,    {"Gamma_w", "-", d.Gamma_w, 0, kInf, true, true, "Grueneisen coefficient Gamma_0 of water (eq. 27)"}},
      {&LinkParams::lambda_gate,{"lambda_gate", "-", d.lambda_gate, 0, 1, true, true, "1: the water lowers the shear cap (eq. 28) only once the link is consolidated (its free pores closed), lambda_0 before; 0: lambda(S_r) at every state"}},
      {&LinkParams::shear_compaction,{"shear_compaction", "-", d.shear_compaction, 0, kInf, true, true, "shear-enhanced compaction beta (not in the paper; docs/MODEL.md): a link whose skeleton stress is at least E eps_el shortens the rest length of its compressive law by beta times the growth of the largest distortion of its two spheres' neighbourhoods (pore collapse under shear at high stress); 0: the printed law"}},
      {&LinkParams::shear_compaction_max,{"shear_compaction_max", "-", d.shear_compaction_max, 0, kInf, false, true, "the largest shear-enhanced compaction e_c of a link: its rate falls linearly to zero there (0.04 = phi_i / 3 of R30A7, the link's pores closed)"}},
    };
    // clang-format on
  }();
  return table;
}

}  // namespace

const std::vector<ParamSpec>& link_param_specs() {
  static const std::vector<ParamSpec> specs = [] {
    std::vector<ParamSpec> s;
    for (const auto& f : fields()) s.push_back(f.spec);
    return s;
  }();
  return specs;
}

LinkParams r30a7() { return LinkParams{}; }

void set_param(LinkParams& p, std::string_view key, double value, std::string_view where) {
  for (const auto& f : fields()) {
    if (f.spec.name == key) {
      check_in_range(f.spec, value, where);
      p.*(f.member) = value;
      return;
    }
  }
  std::vector<std::string> names;
  for (const auto& f : fields()) names.push_back(f.spec.name);
  const std::string guess = closest_name(key, names);
  throw InputError(fmt::format("{}: unknown link parameter '{}'{}", where, key,
                               guess.empty() ? "" : fmt::format(" (did you mean '{}'?)", guess)));
}

double get_param(const LinkParams& p, std::string_view key) {
  for (const auto& f : fields())
    if (f.spec.name == key) return p.*(f.member);
  throw InputError(fmt::format("unknown link parameter '{}'", key));
}

void validate(const LinkParams& p, std::string_view where) {
  for (const auto& f : fields()) check_in_range(f.spec, p.*(f.member), where);
  auto relation = [&](bool ok, const char* key, const std::string& what) {
    if (!ok) throw InputError(fmt::format("{}: key '{}': {}", where, key, what));
  };
  relation(p.eps_0 < p.eps_f, "eps_f",
           fmt::format("must exceed eps_0 (0 < eps_0 < eps_f), got eps_0 = {:g}, eps_f = {:g}",
                       p.eps_0, p.eps_f));
  relation(p.eps_el < p.eps_pl, "eps_pl",
           fmt::format("must exceed eps_el (0 < eps_el < eps_pl), got eps_el = {:g}, eps_pl = {:g}",
                       p.eps_el, p.eps_pl));
  relation(p.lambda_0 >= p.lambda_100, "lambda_0",
           fmt::format("must be >= lambda_100 (lambda_0 >= lambda_100 >= 0), got lambda_0 = {:g}, "
                       "lambda_100 = {:g}",
                       p.lambda_0, p.lambda_100));
  relation(p.lambda_gate == 0 || p.lambda_gate == 1, "lambda_gate",
           fmt::format("must be 0 or 1, got {:g}", p.lambda_gate));
  // With open pores (phi > 0, i.e. e < phi_i / 3) the water compression is below
  // eta_max = phi_i - 3 eps_el (the saturated case, eq. 25-27): keep it off the EOS pole and the
  // sign change of its Grueneisen factor, so the law never meets an undefined water state.
  const double eta_max = p.phi_i - 3 * p.eps_el;
  relation(
      p.s_w * eta_max <= 1, "phi_i",
      fmt::format("with s_w = {:g} the water EOS pole s eta = 1 is reachable with open pores: need "
                  "s_w (phi_i - 3 eps_el) <= 1, got phi_i = {:g}, eps_el = {:g}",
                  p.s_w, p.phi_i, p.eps_el));
  relation(
      p.Gamma_w * eta_max < 2, "Gamma_w",
      fmt::format("the water pressure would turn negative with open pores: need "
                  "Gamma_w (phi_i - 3 eps_el) < 2, got Gamma_w = {:g}, phi_i = {:g}, eps_el = {:g}",
                  p.Gamma_w, p.phi_i, p.eps_el));
}

}  // namespace satdem::model
