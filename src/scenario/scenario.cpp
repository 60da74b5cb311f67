#include "scenario/scenario.hpp"

#include "engine/law_table.hpp"

#include <fmt/format.h>

#include <toml++/toml.h>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <sstream>
#include <variant>

#include "core/error.hpp"
#include "core/param_spec.hpp"
#include "parallel/comm.hpp"

namespace satdem {

double expected_spheres(const Scenario& s) {
  if (!s.sample_file.empty() || !(s.r_min > 0 && s.r_max >= s.r_min)) return 0;
  // mean sphere volume for radii uniform in [r_min, r_max]: (4/3) pi E[r^3]
  const double r4 = s.r_max > s.r_min
                        ? (std::pow(s.r_max, 4) - std::pow(s.r_min, 4)) / (4 * (s.r_max - s.r_min))
                        : std::pow(s.r_min, 3);
  return s.compacity * s.size[0] * s.size[1] * s.size[2] / (4.0 / 3.0 * 3.14159265358979 * r4);
}

namespace {

/// Generated samples: spheres per process (scenario check); the generator has its own 5e7.
constexpr double kMaxSpheresPerRank = 2e7;

constexpr double kInf = std::numeric_limits<double>::infinity();

enum class Kind { Number, Integer, Bool, String, Vector3, List };
using Value = std::variant<double, std::int64_t, bool, std::string, Vec3, std::vector<double>>;

struct KeyDecl {
  std::string key;
  Kind kind;
  std::string unit;
  double min = -kInf, max = kInf;
  bool min_inclusive = true;
  std::string doc;
  std::vector<std::string> choices;  ///< allowed strings (empty: any)
  std::function<void(Scenario&, const Value&)> apply;
  std::string default_text;
  bool max_inclusive = true;

  /// "[0, 1)", "(0, inf)": an infinite bound is open
  std::string range_text() const {
    ParamSpec p{key, unit, 0, min, max, min_inclusive, max_inclusive, doc};
    return p.range_text();
  }
};

const char* kind_name(Kind k) {
  switch (k) {
    case Kind::Number:
      return "number";
    case Kind::Integer:
      return "integer";
    case Kind::Bool:
      return "boolean";
    case Kind::String:
      return "string";
    case Kind::Vector3:
      return "array of 3 numbers";
    case Kind::List:
      return "array of numbers";
  }
  return "?";
}

TestType test_type_from(const std::string& s) {
  const TestTypeInfo* t = test_type_from_key(s);
  return t ? t->type : TestType::Sample;
}

/// The keys of the test-type table (src/loading/lab_test.cpp), the choices of test.type.
std::vector<std::string> test_type_keys() {
  std::vector<std::string> keys;
  for (const TestTypeInfo& t : test_type_table()) keys.emplace_back(t.key);
  return keys;
}

const std::vector<KeyDecl>& declarations() {
  static const std::vector<KeyDecl> table = [] {
    std::vector<KeyDecl> d;
    auto num = [&](std::string key, std::string unit, double lo, double hi, bool lo_incl,
                   std::string doc, std::function<void(Scenario&, double)> f, std::string def) {
      d.push_back({std::move(key),
                   Kind::Number,
                   std::move(unit),
                   lo,
                   hi,
                   lo_incl,
                   std::move(doc),
                   {},
                   [f](Scenario& s, const Value& v) { f(s, std::get<double>(v)); },
                   std::move(def)});
    };
    auto integer = [&](std::string key, double lo, double hi, std::string doc,
                       std::function<void(Scenario&, std::int64_t)> f, std::string def) {
      d.push_back({std::move(key),
                   Kind::Integer,
                   "-",
                   lo,
                   hi,
                   true,
                   std::move(doc),
                   {},
                   [f](Scenario& s, const Value& v) { f(s, std::get<std::int64_t>(v)); },
                   std::move(def)});
    };
    auto text = [&](std::string key, std::string doc, std::vector<std::string> choices,
                    std::function<void(Scenario&, const std::string&)> f, std::string def) {
      d.push_back(
          {std::move(key), Kind::String, "-", -kInf, kInf, true, std::move(doc), std::move(choices),
           [f](Scenario& s, const Value& v) { f(s, std::get<std::string>(v)); }, std::move(def)});
    };
    auto flag = [&](std::string key, std::string doc, std::function<void(Scenario&, bool)> f,
                    std::string def) {
      d.push_back({std::move(key),
                   Kind::Bool,
                   "-",
                   -kInf,
                   kInf,
                   true,
                   std::move(doc),
                   {},
                   [f](Scenario& s, const Value& v) { f(s, std::get<bool>(v)); },
                   std::move(def)});
    };
    // clang-format off
    text("name", "name of the run, written into summary.json", {}, [](Scenario& s, const std::string& v) { s.name = v; }, "\"run\"");
    text("test.type", "the laboratory test to run (MODEL.md 9)",
         test_type_keys(),
         [](Scenario& s, const std::string& v) { s.test.type = test_type_from(v); }, "\"sample\"");
    num("test.strain_rate_per_s", "1/s", 0, kInf, false, "loading strain rate (axial; each axis for the hydrostatic phase)",
        [](Scenario& s, double v) { s.test.strain_rate = v; }, "1.0");
    num("test.confining_pressure_MPa", "MPa", 0, kInf, true, "confining pressure P_c of the triaxial test",
        [](Scenario& s, double v) { s.test.confining_pressure = v * 1e6; }, "0");
    num("test.max_mean_stress_MPa", "MPa", 0, kInf, true, "end of the hydrostatic and oedometric tests (0: none)",
        [](Scenario& s, double v) { s.test.max_mean_stress = v * 1e6; }, "0");
    num("test.max_axial_strain", "-", 0, 1, false, "end of the strain-driven tests, compression positive magnitude (triaxial: of the deviatoric phase)",
        [](Scenario& s, double v) { s.test.max_axial_strain = v; }, "0.12");
    num("test.layer_thickness_m", "m", 0, kInf, true, "uniaxial tests: spheres whose centre lies within this of an end are driven (0: 2 r_max)",
        [](Scenario& s, double v) { s.test.layer_thickness = v; }, "0");
    num("test.stop_fraction_of_peak", "-", 0, 1, true, "uniaxial tests: stop when the stress falls below this fraction of its peak (0: off)",
        [](Scenario& s, double v) { s.test.stop_fraction_of_peak = v; }, "0");
    num("test.ramp_transits", "-", 0, 1e4, true, "the driven walls and layers start at rest and reach their velocity smoothly ((1 - cos) / 2) over this many times the time a compression wave takes to cross the sample's longest edge (0: at once)",
        [](Scenario& s, double v) { s.test.ramp_transits = v; }, "4");
    num("test.servo_response_steps", "-", 1, kInf, true, "servo walls remove a stress error in about this many steps",
        [](Scenario& s, double v) { s.test.servo_response_steps = v; }, "50");
    num("test.servo_response_transits", "-", 0, 1e4, true, "servo walls remove a stress error in about this many times the time a compression wave takes to cross the sample's longest edge, instead of test.servo_response_steps: a response that does not change with the time step (0: test.servo_response_steps sets it)",
        [](Scenario& s, double v) { s.test.servo_response_transits = v; }, "0");

    // the impact test (test.type = "impact", docs/TUTORIAL_IMPACT.md)
    num("test.duration_s", "s", 0, kInf, false, "impact: the test ends at this time at the latest (earlier when the projectile has perforated the target and left it, rebounded or come to rest)",
        [](Scenario& s, double v) { s.test.impact.duration = v; }, "0.001");
    num("test.clamped_rim_m", "m", 0, kInf, true, "impact: spheres within this width of the target's lateral faces are held fixed (a clamped edge); 0: free edges",
        [](Scenario& s, double v) { s.test.impact.clamped_rim = v; }, "0");
    text("test.target", "impact: the target's shape: the generated box (\"slab\") or the cylinder inscribed in it with its axis along z (\"cylinder\")",
         {"slab", "cylinder"}, [](Scenario& s, const std::string& v) { s.test.impact.cylinder = v == "cylinder"; }, "\"slab\"");
    text("projectile.shape", "impact: a ball (\"sphere\"), a flat-nosed cylinder (\"flat\") or an ogive-nosed cylinder (\"ogive\", tangent ogive of projectile.crh)",
         {"sphere", "flat", "ogive"},
         [](Scenario& s, const std::string& v) { s.test.impact.shape.nose = v == "sphere" ? model::ProjectileNose::Sphere : (v == "flat" ? model::ProjectileNose::Flat : model::ProjectileNose::Ogive); }, "\"ogive\"");
    num("projectile.mass_kg", "kg", 0, kInf, false, "impact: the projectile's mass (rigid; summary.json gives the mean density it implies)",
        [](Scenario& s, double v) { s.test.impact.mass = v; }, "0.5");
    num("projectile.diameter_m", "m", 0, kInf, false, "impact: the projectile's diameter d (the ball's diameter for a sphere)",
        [](Scenario& s, double v) { s.test.impact.shape.diameter = v; }, "0.0254");
    num("projectile.length_m", "m", 0, kInf, false, "impact: the length from the nose tip to the back (flat and ogive; a sphere's is its diameter), at least the ogive nose's length",
        [](Scenario& s, double v) { s.test.impact.shape.length = v; }, "0.1");
    num("projectile.crh", "-", 0.5, 100, true, "impact: the ogive's caliber-radius-head psi: the nose's arc has the radius psi d (0.5: a hemisphere)",
        [](Scenario& s, double v) { s.test.impact.shape.crh = v; }, "3");
    d.push_back({"projectile.velocity_m_s", Kind::Vector3, "m/s", -1e5, 1e5, true, "impact: the projectile's velocity at the start; its z component must be negative (it strikes the top face z = L_z); the projectile flies nose first along it", {},
                 [](Scenario& s, const Value& v) { s.test.impact.velocity = std::get<Vec3>(v); }, "[0, 0, -300]"});
    d.push_back({"projectile.impact_point_m", Kind::List, "m", -kInf, kInf, true, "impact: [x, y] where the flight line meets the top face ([]: the face's centre)", {},
                 [](Scenario& s, const Value& v) { s.test.impact.impact_point = std::get<std::vector<double>>(v); }, "[]"});
    num("projectile.standoff_m", "m", 0, kInf, true, "impact: the gap between the nose tip and the top face at the start, along z",
        [](Scenario& s, double v) { s.test.impact.standoff = v; }, "0.001");
    num("projectile.steel_modulus_GPa", "GPa", 0, kInf, false, "impact: the projectile's Young modulus E_s: its contact with a sphere of radius R has the normal stiffness pi R E_s E / (E_s + E), E the link modulus",
        [](Scenario& s, double v) { s.test.impact.contact.steel_modulus = v * 1e9; }, "200");
    num("projectile.friction", "-", 0, 2, true, "impact: the Coulomb friction coefficient of the projectile on the concrete",
        [](Scenario& s, double v) { s.test.impact.contact.friction = v; }, "0.2");

    text("sample.file", "load this sample file (relative to the scenario) instead of generating one", {},
         [](Scenario& s, const std::string& v) { s.sample_file = v; }, "\"\"");
    text("sample.generator", "how a generated sample is packed: \"whole\", from one random sequence for the whole box, by one process (rank 0 of an MPI run); \"cells\", from a random sequence per cell of a fixed grid, by every rank of an MPI run together, none holding the whole sample (the generator for 1e8 spheres): the same spheres on any number of ranks and threads, but not \"whole\"'s (docs/PARALLEL.md, \"The generator by cells\")",
         {"whole", "cells"}, [](Scenario& s, const std::string& v) { s.generator = v; }, "\"whole\"");
    d.push_back({"sample.size_m", Kind::Vector3, "m", 0, kInf, false, "box edges Lx, Ly, Lz of a generated sample", {},
                 [](Scenario& s, const Value& v) { s.size = std::get<Vec3>(v); }, "[0.07, 0.07, 0.14]"});
    num("sample.r_min_m", "m", 0, kInf, false, "smallest radius (radii uniform in [r_min, r_max])",
        [](Scenario& s, double v) { s.r_min = v; }, "0.002");
    num("sample.r_max_m", "m", 0, kInf, false, "largest radius", [](Scenario& s, double v) { s.r_max = v; }, "0.004");
    num("sample.compacity", "-", 0, 0.64, false, "target solid fraction of the packing",
        [](Scenario& s, double v) { s.compacity = v; }, "0.60");
    integer("sample.seed", 0, 9.0e18, "seed of the packing generator",
            [](Scenario& s, std::int64_t v) { s.seed = static_cast<std::uint64_t>(v); }, "1");
    num("sample.links_per_sphere", "-", 1, 40, true, "target mean number of links per sphere (sets I_r)",
        [](Scenario& s, double v) { s.links_per_sphere = v; }, "12");
    num("sample.interaction_radius", "-", 0, kInf, true, "I_r of eq. 2 (>= 1); 0: found for links_per_sphere",
        [](Scenario& s, double v) { s.interaction_radius = v; }, "0");

    text("material.law", "interaction law: the saturated concrete law or plain elasticity",
         law_keys(),  // the law table, src/engine/law_table.hpp
         [](Scenario& s, const std::string& v) { s.law = v; }, "\"saturated\"");
    text("material.water_model", "pore water: \"printed\", eq. 26-27 inside each link (3 phi p_w); \"pore_pressure\", a pressure per sphere from the compaction of its links beyond material.water_closure, eq. 27 for the water (S_r phi_i of the volume), carried by its pairs as 1.5 (u_a + u_b) / rho_l (see material.water_pairs), the skeleton dry, lambda(S_r) where u > 0; \"undrained\", one pressure for the sample from its volume loss beyond material.undrained_closure, carried at the walls (tests with walls only), the skeleton dry, lambda(S_r) once u > 0 (docs/CALIBRATION.md, \"Saturation\")",
         {"printed", "pore_pressure", "undrained"},
         [](Scenario& s, const std::string& v) { s.water_model = v == "pore_pressure" ? model::WaterModel::PorePressure : (v == "undrained" ? model::WaterModel::Undrained : model::WaterModel::Printed); }, "\"printed\"");
    text("material.tensile_dif", "the links' tensile strength against their opening strain rate (impact runs; docs/MODEL.md, \"Rate effect in tension\"): \"none\", the paper's rate-independent law; \"malvar_ross\", Malvar and Ross's (1998) dynamic increase factor, about 1.6 at 1 /s and 7.6 at 100 /s for f_c = 34 MPa, which stretches the tensile envelope in stress and strain",
         {"none", "malvar_ross"}, [](Scenario& s, const std::string& v) { s.tensile_dif = v; }, "\"none\"");
    num("material.dif_compressive_strength_MPa", "MPa", 0, 200, false, "material.tensile_dif = \"malvar_ross\": the concrete's compressive strength f'_c in the exponent delta = 1 / (1 + 8 f'_c / 10 MPa) (34: the R30A7 concrete)",
        [](Scenario& s, double v) { s.dif_compressive_strength_MPa = v; }, "34");
    num("material.undrained_closure", "-", 0, 0.12, true, "water_model = \"undrained\": the sample's volume loss 1 - V/V0 at which its free porosity is closed; beyond it the water (S_r phi_i of the volume) takes the volume lost, eq. 27, and the walls carry its pressure on top of the skeleton's stress (0.032: the hydrostatic difference 0.25 at 600 MPa on a 50 x 50 x 100 mm sample)",
        [](Scenario& s, double v) { s.pore.sample_closure = v; }, "0.032");
    d.back().max_inclusive = false;
    text("material.water_pairs", "water_model = \"pore_pressure\": the pairs whose strain measures a sphere's compaction: \"initial\", the links it had at the start, broken or not, with the forces of the water's energy (stable); \"intact\", its intact links and touching contacts with the earlier prototype's forces (not a potential: u grows as the links break, docs/CALIBRATION.md); \"deformation\", -ln det F of the best-fit deformation gradient of its initial neighbours, with the forces of the water's energy",
         {"initial", "intact", "deformation"},
         [](Scenario& s, const std::string& v) { s.pore.pairs = v == "initial" ? model::PorePairs::Initial : (v == "deformation" ? model::PorePairs::Deformation : model::PorePairs::Intact); }, "\"initial\"");
    num("material.water_closure", "-", 0, 0.12, true, "water_model = \"pore_pressure\": the sphere's volumetric compaction at which its free porosity is closed and the water starts to carry pressure (fitted by satdem calibrate --hydrostatic-only to the 600 MPa hydrostatic test; the recommended model's value is in its parameter file)",
        [](Scenario& s, double v) { s.pore.closure = v; }, "0.020");
    d.back().max_inclusive = false;
    text("material.water_lambda_gate", "water_model = \"pore_pressure\": where a link's shear cap uses lambda(S_r) of eq. 28 (lambda_0 elsewhere): \"pressure\", where either sphere's water carries pressure; \"compaction\", where either sphere's compaction is past material.water_closure, whatever its air (docs/CALIBRATION.md, row 39)",
         {"pressure", "compaction"}, [](Scenario& s, const std::string& v) { s.pore.lambda_on_compaction = v == "compaction"; }, "\"pressure\"");
    num("material.water_air_first", "-", 0, 1, true, "water_model = \"pore_pressure\" or \"undrained\": the share of the air's volume (1 - S_r) phi_i that closes before the water carries pressure, added to the closure (1: a partly saturated pore space loads its water only once its air is closed; 0: the closure is the same at any S_r)",
        [](Scenario& s, double v) { s.pore.air_first = v; }, "0");
    integer("material.water_smoothing", 0, 20, "water_model = \"pore_pressure\": passes of the neighbour average of the sphere compaction before eq. 27 (0: purely local)",
            [](Scenario& s, std::int64_t v) { s.pore.smoothing = static_cast<int>(v); }, "1");
    num("material.water_design_pressure_MPa", "MPa", 0, 1e5, false, "water_model = \"pore_pressure\": the water follows eq. 27 up to this pressure and its tangent there beyond (a bounded stiffness for the explicit integration); the time step includes that undrained stiffness",
        [](Scenario& s, double v) { s.pore.design_pressure = v * 1e6; }, "1000");
    num("material.density_kg_m3", "kg/m^3", 0, kInf, false, "density of the spheres",
        [](Scenario& s, double v) { s.density = v; }, "2300");
    num("material.saturation", "-", 0, 1, true, "saturation ratio S_r of the sample (of its core when a skin is set)",
        [](Scenario& s, double v) { s.saturation = v; }, "0");
    num("material.skin_saturation", "-", -1, 1, true, "S_r of the spheres within skin_thickness_m of a face; -1: no skin",
        [](Scenario& s, double v) { s.skin_saturation = v; }, "-1");
    num("material.skin_thickness_m", "m", 0, kInf, true, "thickness of the skin", [](Scenario& s, double v) { s.skin_thickness = v; }, "0");
    text("material.saturation_field", "how S_r varies over the sample: uniform (material.saturation, with the skin if set), layers or a linear gradient along material.saturation_axis, or a table file (docs/SATURATION_FIELDS.md); the skin applies over any of them",
         {"uniform", "layers", "gradient", "table"}, [](Scenario& s, const std::string& v) { s.saturation_field = v; }, "\"uniform\"");
    text("material.saturation_patches", "how the water fills the pore space at a given S_r: \"none\", every sphere's pore space at the field's S_r; \"spheres\", whole spheres' pore spaces (a patchy saturation): each sphere saturated with the probability S_r of the field at its centre and dry otherwise, drawn from sample.seed and the sphere's index (S_r 0 and 1 unchanged; docs/CALIBRATION.md, \"Intermediate saturations\")",
         {"none", "spheres"}, [](Scenario& s, const std::string& v) { s.saturation_patches = v; }, "\"none\"");
    text("material.saturation_axis", "the axis of the layers and of the gradient", {"x", "y", "z"},
         [](Scenario& s, const std::string& v) { s.saturation_axis = v; }, "\"z\"");
    d.push_back({"material.saturation_layers", Kind::List, "-", 0, 1, true, "saturation_field = \"layers\": S_r of each layer, from the low face along the axis", {},
                 [](Scenario& s, const Value& v) { s.saturation_layers = std::get<std::vector<double>>(v); }, "[]"});
    d.push_back({"material.saturation_layer_thicknesses_m", Kind::List, "m", 0, kInf, false, "the thicknesses of every layer but the last, which runs to the high face ([]: equal layers)", {},
                 [](Scenario& s, const Value& v) { s.saturation_layer_thicknesses = std::get<std::vector<double>>(v); }, "[]"});
    d.push_back({"material.saturation_gradient", Kind::List, "-", 0, 1, true, "saturation_field = \"gradient\": [S_r at the low face, S_r at the high face] along the axis, linear between", {},
                 [](Scenario& s, const Value& v) { s.saturation_gradient = std::get<std::vector<double>>(v); }, "[]"});
    text("material.saturation_file", "saturation_field = \"table\": a CSV table of S_r (a profile along x_m, y_m, z_m or depth_m, or a regular x_m, y_m, z_m grid), relative to the scenario", {},
         [](Scenario& s, const std::string& v) { s.saturation_file = v; }, "\"\"");
    text("material.params_file", "TOML file with a [link] table and optionally a [material] table with water_closure (e.g. from satdem calibrate), relative to the scenario; the scenario's own keys override it", {},
         [](Scenario& s, const std::string& v) { s.params_file = v; }, "\"\"");

    num("time.safety_factor", "-", 0, 1.5, false, "time step as a fraction of the critical estimate (time.step_estimate); below 1 with \"eigenvalue\"",
        [](Scenario& s, double v) { s.safety_factor = v; }, "0.7");
    text("time.step_estimate", "the critical time step the safety factor multiplies (docs/MODEL.md, \"Time step\"): \"spring_sum\", min sqrt(m / K) of each sphere with its springs summed as if its neighbours were held (cheap, about 2.4 times below the real limit on the default sample); \"eigenvalue\", the scheme's stability limit 2 / omega_max of the whole linearised sample by Lanczos (not with material.water_model = \"pore_pressure\")",
         {"spring_sum", "eigenvalue"}, [](Scenario& s, const std::string& v) { s.step_estimate = v; }, "\"spring_sum\"");
    num("time.damping", "-", 0, 1, true, "Cundall local damping coefficient (< 1)",
        [](Scenario& s, double v) { s.damping = v; }, "0.4");
    d.back().max_inclusive = false;  // 1 would cancel every unbalanced force
    num("time.density_scaling", "-", 1, kInf, true, "mass multiplier for quasi-static tests (reported)",
        [](Scenario& s, double v) { s.density_scaling = v; }, "1");
    integer("time.max_steps", 0, 9.0e18, "hard limit on the number of steps (test.type = \"relax\": its length, the run completes there)", [](Scenario& s, std::int64_t v) { s.max_steps = v; }, "2000000");
    num("time.skin_fraction", "-", 0, 10, false, "Verlet skin as a fraction of r_min",
        [](Scenario& s, double v) { s.skin_fraction = v; }, "0.2");

    num("walls.stiffness_factor", "-", 0, kInf, false, "wall stiffness k = factor E pi R",
        [](Scenario& s, double v) { s.wall_stiffness_factor = v; }, "1");

    integer("output.history_every", 1, 9.0e18, "write a history.csv row every this many steps",
            [](Scenario& s, std::int64_t v) { s.history_every = v; }, "100");
    integer("output.vtk_every", 0, 9.0e18, "write VTK files every this many steps (0: first and last only)",
            [](Scenario& s, std::int64_t v) { s.vtk_every = v; }, "0");
    flag("output.vtk_links", "write the links as lines in VTK", [](Scenario& s, bool v) { s.vtk_links = v; }, "true");
    flag("output.progress", "progress line with ETA on a terminal", [](Scenario& s, bool v) { s.progress = v; }, "true");
    // clang-format on
    for (const ParamSpec& p : model::link_param_specs()) {
      const std::string name = p.name;
      d.push_back({"link." + name,
                   Kind::Number,
                   p.unit,
                   p.min,
                   p.max,
                   p.min_inclusive,
                   p.doc,
                   {},
                   [name](Scenario& s, const Value& v) {
                     model::set_param(s.params, name, std::get<double>(v), "link");
                   },
                   fmt::format("{:g}", p.default_value)});
      d.back().max_inclusive =
          p.max_inclusive;  // checked here, with the file and line (set_param checks again)
    }
    return d;
  }();
  return table;
}

std::string where(const std::string& origin, const toml::node& node) {
  const auto& src = node.source();
  if (src.begin.line == 0) return origin;
  return fmt::format("{}:{}:{}", origin, src.begin.line, src.begin.column);
}

Value read_value(const KeyDecl& decl, const toml::node& node, const std::string& at) {
  auto type_error = [&]() -> Value {
    throw InputError(
        fmt::format("{}: key '{}' must be a {} ({}), got {}", at, decl.key, kind_name(decl.kind),
                    decl.doc, toml::impl::node_type_friendly_names[static_cast<int>(node.type())]));
  };
  auto check_range = [&](double v) {
    const bool ok = std::isfinite(v) && (decl.min_inclusive ? v >= decl.min : v > decl.min) &&
                    (decl.max_inclusive ? v <= decl.max : v < decl.max);
    if (!ok) {
      throw InputError(fmt::format("{}: key '{}' = {:g} is outside the allowed range {} ({}): {}",
                                   at, decl.key, v, decl.range_text(), decl.unit, decl.doc));
    }
  };
  switch (decl.kind) {
    case Kind::Number: {
      double v;
      if (auto f = node.value_exact<double>())
        v = *f;
      else if (auto i = node.value_exact<std::int64_t>())
        v = static_cast<double>(*i);
      else
        return type_error();
      check_range(v);
      return v;
    }
    case Kind::Integer: {
      auto i = node.value_exact<std::int64_t>();
      if (!i) return type_error();
      check_range(static_cast<double>(*i));
      return *i;
    }
    case Kind::Bool: {
      auto b = node.value_exact<bool>();
      if (!b) return type_error();
      return *b;
    }
    case Kind::String: {
      auto s = node.value_exact<std::string>();
      if (!s) return type_error();
      if (!decl.choices.empty() &&
          std::find(decl.choices.begin(), decl.choices.end(), *s) == decl.choices.end()) {
        std::string list;
        for (const auto& c : decl.choices) list += (list.empty() ? "" : ", ") + c;
        throw InputError(
            fmt::format("{}: key '{}' = \"{}\" is not one of: {}", at, decl.key, *s, list));
      }
      return *s;
    }
    case Kind::Vector3: {
      const toml::array* arr = node.as_array();
      if (!arr || arr->size() != 3) return type_error();
      Vec3 v;
      for (int k = 0; k < 3; ++k) {
        const toml::node& e = *arr->get(static_cast<std::size_t>(k));
        if (auto f = e.value_exact<double>())
          v[k] = *f;
        else if (auto i = e.value_exact<std::int64_t>())
          v[k] = static_cast<double>(*i);
        else
          return type_error();
        check_range(v[k]);
      }
      return v;
    }
    case Kind::List: {
      const toml::array* arr = node.as_array();
      if (!arr || arr->empty()) return type_error();
      std::vector<double> v;
      for (const toml::node& e : *arr) {
        if (auto f = e.value_exact<double>())
          v.push_back(*f);
        else if (auto i = e.value_exact<std::int64_t>())
          v.push_back(static_cast<double>(*i));
        else
          return type_error();
        check_range(v.back());
      }
      return v;
    }
  }
  return type_error();
}

std::string unknown_key_message(const std::string& at, const std::string& key) {
  std::vector<std::string> names;
  for (const auto& d : declarations()) names.push_back(d.key);
  const std::string guess = closest_name(key, names);
  return fmt::format("{}: unknown key '{}'{}", at, key,
                     guess.empty() ? std::string(" (see docs/SCENARIO_KEYS.md)")
                                   : fmt::format(" (did you mean '{}'?)", guess));
}

/// Applies every leaf of `table` (recursively) to the scenario, in document order.
void apply_table(Scenario& s, const toml::table& table, const std::string& prefix,
                 const std::string& origin, std::vector<std::string>* seen) {
  for (const auto& [k, node] : table) {
    const std::string key =
        prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    const toml::table* sub = node.as_table();
    for (const auto& d : declarations())
      if (sub && d.key == key)
        (void)read_value(d, node, where(origin, node));  // a table for a value: type error
    if (sub) {
      bool is_section = false;
      for (const auto& d : declarations())
        if (d.key.rfind(key + ".", 0) == 0) is_section = true;
      if (!is_section) throw InputError(unknown_key_message(where(origin, node), key));
      apply_table(s, *sub, key, origin, seen);
      continue;
    }
    const KeyDecl* decl = nullptr;
    for (const auto& d : declarations())
      if (d.key == key) decl = &d;
    if (!decl) throw InputError(unknown_key_message(where(origin, node), key));
    const std::string at = where(origin, node);
    decl->apply(s, read_value(*decl, node, at));
    if (seen) seen->push_back(key);
  }
}

toml::table parse_toml(const std::string& text, const std::string& origin) {
  try {
    return toml::parse(std::string_view(text), std::string_view(origin));
  } catch (const toml::parse_error& e) {
    const auto& src = e.source();
    throw InputError(fmt::format("{}:{}:{}: not valid TOML: {}", origin, src.begin.line,
                                 src.begin.column, e.description()));
  }
}

std::string read_text(const std::filesystem::path& file, const std::string& what) {
  // a directory or a device (/dev/zero) would read as empty or never end
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec))
    throw InputError(fmt::format("{} '{}' is not a regular file", what, file.string()));
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(fmt::format("cannot open {} '{}'", what, file.string()));
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// "a.b.c=value" -> inserts value (parsed as TOML, or as a string) at a.b.c in `root`.
void apply_override(toml::table& root, const std::string& item) {
  const auto eq = item.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError(fmt::format("--set '{}': expected dotted.key=value", item));
  const std::string key = item.substr(0, eq);
  const std::string value = item.substr(eq + 1);
  toml::table parsed;
  try {
    const std::string doc = "v = " + value;
    parsed = toml::parse(std::string_view(doc), std::string_view("--set"));
  } catch (const toml::parse_error&) {
    parsed.insert_or_assign("v", value);  // a bare word: a string
  }
  toml::table* t = &root;
  std::size_t start = 0;
  while (true) {
    const auto dot = key.find('.', start);
    const std::string part =
        key.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    if (part.empty()) throw InputError(fmt::format("--set '{}': empty key part", item));
    if (dot == std::string::npos) {
      t->insert_or_assign(part, *parsed.get("v"));
      break;
    }
    toml::node* next = t->get(part);
    if (!next) next = &t->insert_or_assign(part, toml::table{}).first->second;
    if (!next->is_table())
      throw InputError(fmt::format("--set '{}': '{}' is not a table", item, part));
    t = next->as_table();
    start = dot + 1;
  }
}

void check_relations(const Scenario& s, const std::string& origin) {
  auto fail = [&](const std::string& key, const std::string& what) {
    throw InputError(fmt::format("{}: key '{}': {}", origin, key, what));
  };
  if (s.r_max < s.r_min)
    fail("sample.r_max_m",
         fmt::format("must be >= sample.r_min_m, got r_min = {:g} m, r_max = {:g} m", s.r_min,
                     s.r_max));
  if (s.sample_file.empty()) {
    for (int a = 0; a < 3; ++a)
      if (s.size[a] <= 2 * s.r_max)
        fail("sample.size_m",
             fmt::format(
                 "edge {} = {:g} m leaves no room between the walls for a sphere of radius {:g} m "
                 "(walls would cross); it must exceed 2 r_max",
                 "xyz"[a], s.size[a], s.r_max));
  }
  if (s.interaction_radius != 0 && s.interaction_radius < 1)
    fail("sample.interaction_radius",
         fmt::format("I_r = {:g} must be >= 1 (eq. 2), or 0 to find it automatically",
                     s.interaction_radius));
  // About c (2 I_r)^3 links per sphere: I_r = 3 already gives more than a hundred at a compacity
  // of 0.6, well past the 40 sample.links_per_sphere allows; more only exhausts the memory.
  if (s.interaction_radius > 3)
    fail("sample.interaction_radius",
         fmt::format("I_r = {:g} would link each sphere to about {:.0f} others; it must "
                     "be at most 3 (or 0 to find it from sample.links_per_sphere)",
                     s.interaction_radius, s.compacity * std::pow(2 * s.interaction_radius, 3)));
  if (const double spheres = expected_spheres(s); spheres > 0) {
    // 2e7 spheres on one process; on several MPI ranks each sets up its own part, so 2e7 per
    // rank (the memory check before the run has the last word; the generator has its own limit)
    const int ranks = std::max(1, parallel::launched_rank_count());
    const double limit = kMaxSpheresPerRank * ranks;
    if (spheres > limit)
      fail("sample.size_m",
           fmt::format("a box of {:g} x {:g} x {:g} m with radii {:g} to {:g} m would hold about "
                       "{:.3g} spheres, more than the {:g} satdem accepts{}; use a smaller box or "
                       "larger spheres{}",
                       s.size[0], s.size[1], s.size[2], s.r_min, s.r_max, spheres, limit,
                       ranks > 1 ? fmt::format(" on {} ranks", ranks) : std::string(),
                       ranks > 1 ? ", or more ranks" : ", or run it on several MPI ranks"));
  }
  if (s.test.type == TestType::UniaxialTension || s.test.type == TestType::UniaxialCompression) {
    const double length = s.size[s.test.axis];
    if (s.sample_file.empty() && 2 * s.test.layer_thickness >= length)
      fail("test.layer_thickness_m",
           fmt::format("the two boundary layers ({:g} m each) would take the whole sample "
                       "({:g} m along the loading axis), leaving no free spheres",
                       s.test.layer_thickness, length));
  }
  if (s.skin_thickness > 0 && s.skin_saturation < 0)
    fail("material.skin_thickness_m",
         "a skin thickness has no effect without material.skin_saturation (>= 0)");
  if (s.test.type == TestType::Triaxial && s.test.confining_pressure <= 0)
    fail("test.confining_pressure_MPa", "a triaxial test needs a confining pressure > 0");
  if (s.test.type == TestType::Hydrostatic && s.test.max_mean_stress <= 0)
    fail("test.max_mean_stress_MPa", "a hydrostatic test needs a target mean stress > 0");
  if (s.skin_saturation >= 0 && s.skin_thickness <= 0)
    fail("material.skin_thickness_m", "a skin saturation needs a skin thickness > 0");
  // the keys of one kind of field have no effect with another: refused rather than ignored
  auto only_for = [&](bool given, const char* key, const char* kind) {
    if (given && s.saturation_field != kind)
      fail(key, fmt::format("has no effect unless material.saturation_field = \"{}\" (it is "
                            "\"{}\")",
                            kind, s.saturation_field));
  };
  only_for(!s.saturation_layers.empty(), "material.saturation_layers", "layers");
  only_for(!s.saturation_layer_thicknesses.empty(), "material.saturation_layer_thicknesses_m",
           "layers");
  only_for(!s.saturation_gradient.empty(), "material.saturation_gradient", "gradient");
  only_for(!s.saturation_file.empty(), "material.saturation_file", "table");
  if (s.saturation_field == "layers") {
    if (s.saturation_layers.empty())
      fail("material.saturation_layers",
           "saturation_field = \"layers\" needs the S_r of each "
           "layer, e.g. [0.2, 1.0, 0.2]");
    const std::size_t n = s.saturation_layers.size();
    if (!s.saturation_layer_thicknesses.empty() && s.saturation_layer_thicknesses.size() != n - 1)
      fail("material.saturation_layer_thicknesses_m",
           fmt::format("{} layers need the thicknesses of the first {} (the last runs to the high "
                       "face), not {} values",
                       n, n - 1, s.saturation_layer_thicknesses.size()));
  }
  if (s.saturation_field == "gradient" && s.saturation_gradient.size() != 2)
    fail("material.saturation_gradient",
         fmt::format("a gradient is two values, [S_r at the low face, S_r at the high face], not "
                     "{}",
                     s.saturation_gradient.size()));
  if (s.saturation_field == "table" && s.saturation_file.empty())
    fail("material.saturation_file", "saturation_field = \"table\" needs a table file");
  // the impact keys: refused for another test rather than ignored
  const bool impact = s.test.type == TestType::Impact;
  if (impact) {
    const ImpactSpec& im = s.test.impact;
    if (!(im.velocity[2] < 0))
      fail("projectile.velocity_m_s",
           fmt::format("the z component is {:g} m/s; it must be negative (the projectile strikes "
                       "the top face z = L_z, moving down)",
                       im.velocity[2]));
    if (!im.impact_point.empty() && im.impact_point.size() != 2)
      fail("projectile.impact_point_m",
           fmt::format("an impact point is [x, y] on the top face, not {} values",
                       im.impact_point.size()));
    if (im.impact_point.size() == 2 && s.sample_file.empty() &&
        (im.impact_point[0] < 0 || im.impact_point[0] > s.size[0] || im.impact_point[1] < 0 ||
         im.impact_point[1] > s.size[1]))
      fail("projectile.impact_point_m",
           fmt::format("[{:g}, {:g}] lies outside the top face [0, {:g}] x [0, {:g}] m",
                       im.impact_point[0], im.impact_point[1], s.size[0], s.size[1]));
    try {
      model::validate(im.shape);
    } catch (const std::invalid_argument& e) {
      fail(im.shape.nose == model::ProjectileNose::Ogive ? "projectile.length_m"
                                                         : "projectile.diameter_m",
           e.what());
    }
    if (s.sample_file.empty() && 2 * im.clamped_rim >= std::min(s.size[0], s.size[1]))
      fail("test.clamped_rim_m",
           fmt::format("a rim of {:g} m on each side would hold the whole {:g} x {:g} m face",
                       im.clamped_rim, s.size[0], s.size[1]));
  }
  model::validate(s.params, origin + ": [link]");
}

}  // namespace

Scenario parse_scenario(const std::string& text, const std::string& origin,
                        const std::vector<std::string>& overrides,
                        const std::filesystem::path& base_dir) {
  toml::table root = parse_toml(text, origin);
  for (const auto& o : overrides) apply_override(root, o);
  Scenario s;
  // A parameter file comes first, so the scenario's own [link] keys override it.
  if (const auto* mat = root["material"].as_table()) {
    if (const auto pf = (*mat)["params_file"].value<std::string>(); pf && !pf->empty()) {
      const std::filesystem::path path = base_dir / *pf;
      if (!std::filesystem::exists(path))
        throw InputError(
            fmt::format("{}: key 'material.params_file': cannot open parameter file '{}'", origin,
                        path.string()));
      if (std::error_code ec; !std::filesystem::is_regular_file(path, ec))
        throw InputError(fmt::format("{}: key 'material.params_file': '{}' is not a regular file",
                                     origin, path.string()));
      const std::string ptext = read_text(path, "parameter file (material.params_file)");
      const toml::table ptable = parse_toml(ptext, path.string());
      for (const auto& [k, node] : ptable) {
        if (k.str() != "link" && k.str() != "calibration" && k.str() != "material")
          throw InputError(fmt::format(
              "{}: unknown table '{}' (a parameter file holds a [link] table, and a [material] "
              "table of the calibrated water keys)",
              where(path.string(), node), k.str()));
      }
      toml::table wrapper;
      if (const auto* link = ptable["link"].as_table()) wrapper.insert("link", *link);
      if (const auto* water = ptable["material"].as_table()) {
        // only what `satdem calibrate` fits beside the link parameters: the scenario's other
        // material keys (its S_r, its water model) are the scenario's
        for (const auto& [k, node] : *water)
          if (k.str() != "water_closure")
            throw InputError(fmt::format(
                "{}: key 'material.{}' is not a calibrated parameter (a parameter file's "
                "[material] table holds water_closure only; set the others in the scenario)",
                where(path.string(), node), k.str()));
        wrapper.insert("material", *water);
      }
      apply_table(s, wrapper, "", path.string(), nullptr);
    }
  }
  std::vector<std::string> given;
  apply_table(s, root, "", origin, &given);
  // an impact is a dynamic test: no local damping unless the scenario asks for it
  if (s.test.type == TestType::Impact &&
      std::find(given.begin(), given.end(), "time.damping") == given.end())
    s.damping = 0;
  if (s.test.impact.shape.nose == model::ProjectileNose::Sphere)
    s.test.impact.shape.length = s.test.impact.shape.diameter;
  // the impact test's keys have no effect on another test: refused rather than ignored
  if (s.test.type != TestType::Impact) {
    for (const std::string& key : given) {
      if (key.rfind("projectile.", 0) == 0 || key == "test.duration_s" ||
          key == "test.clamped_rim_m" || key == "test.target")
        throw InputError(
            fmt::format("{}: key '{}': has no effect unless test.type = \"impact\" "
                        "(it is \"{}\")",
                        origin, key, to_string(s.test.type)));
    }
  }
  // the rate effect's strength key does nothing without the rate effect: refused, not ignored
  if (s.tensile_dif == "none" &&
      std::find(given.begin(), given.end(), "material.dif_compressive_strength_MPa") != given.end())
    throw InputError(
        fmt::format("{}: key 'material.dif_compressive_strength_MPa': has no effect unless "
                    "material.tensile_dif = \"malvar_ross\" (it is \"none\")",
                    origin));
  // the rate effect is a variant of the saturated law's tension: with another law it would do
  // nothing without a word
  if (s.tensile_dif != "none" && s.law != "saturated")
    throw InputError(fmt::format(
        "{}: key 'material.tensile_dif' = \"{}\" needs material.law = \"saturated\" (it is \"{}\")",
        origin, s.tensile_dif, s.law));
  // one response for the servo, in steps or in transits
  if (std::find(given.begin(), given.end(), "test.servo_response_transits") != given.end() &&
      std::find(given.begin(), given.end(), "test.servo_response_steps") != given.end())
    throw InputError(fmt::format(
        "{}: keys 'test.servo_response_steps' and 'test.servo_response_transits' both set the "
        "servo's response: give one of them",
        origin));
  // the stability limit is the real one: a step at or above it diverges
  if (s.step_estimate == "eigenvalue" && !(s.safety_factor < 1))
    throw InputError(fmt::format(
        "{}: key 'time.safety_factor' = {:g}: with time.step_estimate = \"eigenvalue\" the "
        "estimate is the scheme's stability limit itself, so the factor must be in (0, 1)",
        origin, s.safety_factor));
  // the pore-pressure water couples every pair of a sphere: its stiffness is not in the operator
  if (s.step_estimate == "eigenvalue" && s.water_model == model::WaterModel::PorePressure)
    throw InputError(fmt::format(
        "{}: key 'time.step_estimate' = \"eigenvalue\" does not include the stiffness of "
        "material.water_model = \"pore_pressure\"; use \"spring_sum\" with it",
        origin));
  // the undrained water acts at the walls: a test without them would run dry without a word
  if (s.water_model == model::WaterModel::Undrained && !test_type_info(s.test.type).walls)
    throw InputError(
        fmt::format("{}: key 'material.water_model' = \"undrained\" needs a test "
                    "loaded by walls (hydrostatic, triaxial, oedometric); "
                    "test.type is \"{}\"",
                    origin, to_string(s.test.type)));
  if (s.test.layer_thickness == 0) s.test.layer_thickness = 2 * s.r_max;
  s.test.duration_steps = s.max_steps;  // the length of a relax test (LabTestSpec::duration_steps)
  if (!s.sample_file.empty() && !base_dir.empty() &&
      std::filesystem::path(s.sample_file).is_relative())
    s.sample_file = (base_dir / s.sample_file).string();
  if (!s.saturation_file.empty() && !base_dir.empty() &&
      std::filesystem::path(s.saturation_file).is_relative())
    s.saturation_file = (base_dir / s.saturation_file).string();
  check_relations(s, origin);
  if (!s.saturation_file.empty()) {
    try {
      s.saturation_table = sample::read_saturation_table(s.saturation_file);
    } catch (const InputError& e) {
      throw InputError(fmt::format("{}: key 'material.saturation_file': {}", origin, e.what()));
    }
  }
  if (!s.sample_file.empty() && !std::filesystem::exists(s.sample_file))
    throw InputError(fmt::format("{}: key 'sample.file': sample file '{}' does not exist", origin,
                                 s.sample_file));
  if (std::error_code ec;
      !s.sample_file.empty() && !std::filesystem::is_regular_file(s.sample_file, ec))
    throw InputError(
        fmt::format("{}: key 'sample.file': '{}' is not a regular file", origin, s.sample_file));
  s.source_text = text;
  s.source_origin = origin;
  s.source_dir = base_dir;
  s.source_overrides = overrides;
  return s;
}

sample::SaturationField saturation_field_of(const Scenario& s) {
  using K = sample::SaturationFieldKind;
  sample::SaturationField f;
  f.kind = s.saturation_field == "layers"     ? K::Layers
           : s.saturation_field == "gradient" ? K::Gradient
           : s.saturation_field == "table"    ? K::Table
                                              : K::Uniform;
  f.uniform = s.saturation;
  f.axis = sample::axis_from_name(s.saturation_axis);
  f.layers = s.saturation_layers;
  f.layer_thickness = s.saturation_layer_thicknesses;
  if (s.saturation_gradient.size() == 2)
    f.gradient = {s.saturation_gradient[0], s.saturation_gradient[1]};
  f.table = s.saturation_table;
  f.skin_saturation = s.skin_saturation;
  f.skin_thickness = s.skin_thickness;
  f.patches = s.saturation_patches == "spheres";
  f.patch_seed = s.seed;
  return f;
}

Scenario load_scenario(const std::filesystem::path& file,
                       const std::vector<std::string>& overrides) {
  if (!std::filesystem::exists(file))
    throw InputError(fmt::format("scenario file '{}' does not exist", file.string()));
  const std::string text = read_text(file, "scenario file");
  Scenario s = parse_scenario(text, file.string(), overrides, file.parent_path());
  s.file = file;
  return s;
}

namespace {
/// A TOML value as --set writes it: strings in double quotes, numbers in their shortest form
/// that reads back to the same bits (0.8, not 0.80000000000000004), arrays of those.
std::string toml_value_text(const toml::node& node) {
  if (const auto* str = node.as_string()) {
    std::string out = "\"";
    for (const char c : str->get()) {
      if (c == '"' || c == '\\') out += '\\';
      out += c;
    }
    return out + "\"";
  }
  if (const auto* f = node.as_floating_point()) {
    std::string t = fmt::format("{}", f->get());
    if (t.find_first_of(".eEn") == std::string::npos) t += ".0";  // stays a float
    return t;
  }
  if (const auto* i = node.as_integer()) return fmt::format("{}", i->get());
  if (const auto* b = node.as_boolean()) return b->get() ? "true" : "false";
  if (const auto* a = node.as_array()) {
    std::string out = "[";
    for (std::size_t k = 0; k < a->size(); ++k)
      out += (k ? ", " : "") + toml_value_text(*a->get(k));
    return out + "]";
  }
  std::ostringstream other;  // dates and times: toml++'s own form
  node.visit([&](const auto& n) { other << n; });
  return other.str();
}
}  // namespace

std::vector<std::string> variant_overrides(const std::filesystem::path& file) {
  if (!std::filesystem::exists(file))
    throw InputError(fmt::format("variant file '{}' does not exist", file.string()));
  const std::string origin = file.string();
  const toml::table root = parse_toml(read_text(file, "variant file"), origin);
  const std::filesystem::path dir = std::filesystem::absolute(file).parent_path();
  std::vector<std::string> out;
  // depth first, tables in their keys' order (the keys are distinct, so the order changes nothing)
  std::function<void(const toml::table&, const std::string&)> walk = [&](const toml::table& t,
                                                                         const std::string& pre) {
    for (const auto& [k, node] : t) {
      const std::string key = pre.empty() ? std::string(k.str()) : pre + "." + std::string(k.str());
      if (const toml::table* sub = node.as_table()) {
        walk(*sub, key);
        continue;
      }
      bool known = false;
      for (const auto& d : declarations()) known = known || d.key == key;
      if (!known) throw InputError(unknown_key_message(where(origin, node), key));
      if ((key == "material.params_file" || key == "sample.file" ||
           key == "material.saturation_file") &&
          node.is_string()) {
        const std::string v = *node.value<std::string>();
        const std::filesystem::path pv = v.empty() || std::filesystem::path(v).is_absolute()
                                             ? std::filesystem::path(v)
                                             : (dir / v).lexically_normal();
        out.push_back(key + "=" + toml_value_text(toml::value<std::string>(pv.string())));
        continue;
      }
      out.push_back(key + "=" + toml_value_text(node));
    }
  };
  walk(root, "");
  return out;
}

std::string scenario_keys_markdown() {
  std::string out =
      "# Scenario keys\n\n"
      "Every key a scenario file may hold, generated from the declarations in "
      "`src/scenario/scenario.cpp`\n"
      "and `src/model/link_params.cpp` by `satdem keys` (regenerate it with\n"
      "`build/satdem keys > docs/SCENARIO_KEYS.md`; the test `Keys.DocumentIsGenerated` compares "
      "them).\n"
      "Unknown keys are refused with a \"did you mean\"; every value is checked for its type and "
      "range\n"
      "(`[a, b]` closed, `(a, b)` open: `[0, 1)` allows 0 but not 1), then the relations between "
      "keys\n"
      "(r_min <= r_max, box > 2 r_max, I_r >= 1, eps_0 < eps_f, eps_el < eps_pl, lambda_0 >= "
      "lambda_100,\n"
      "...). Any key can be overridden on the command line with `--set dotted.key=value` (TOML "
      "syntax\n"
      "for the value).\n\n"
      "| key | type | unit | default | allowed | meaning |\n|---|---|---|---|---|---|\n";
  for (const auto& d : declarations()) {
    std::string allowed;
    if (!d.choices.empty()) {
      for (const auto& c : d.choices) allowed += (allowed.empty() ? "" : ", ") + c;
    } else if (d.kind == Kind::Number || d.kind == Kind::Integer || d.kind == Kind::Vector3 ||
               d.kind == Kind::List) {
      allowed = d.range_text();
    }
    out += fmt::format("| `{}` | {} | {} | {} | {} | {} |\n", d.key, kind_name(d.kind), d.unit,
                       d.default_text, allowed, d.doc);
  }
  return out;
}

std::vector<ScenarioKeyInfo> scenario_key_table() {
  std::vector<ScenarioKeyInfo> table;
  for (const auto& d : declarations())
    table.push_back({d.key, kind_name(d.kind), d.unit, d.default_text, d.doc, d.choices, d.min,
                     d.max, d.min_inclusive});
  return table;
}

}  // namespace satdem
