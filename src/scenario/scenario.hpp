// A scenario: everything one run needs, read from a TOML file with every key declared once
// (scenario_keys()), validated (type, unit, range, relations), with `--set` overrides.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/types.hpp"
#include "engine/simulation.hpp"
#include "loading/lab_test.hpp"
#include "model/link_params.hpp"
#include "model/pore_pressure.hpp"
#include "sample/saturation_field.hpp"

namespace satdem {

struct Scenario {
  std::filesystem::path file;  ///< where it was read from ("" for the embedded default)
  std::string name = "run";
  LabTestSpec test;

  // [sample]
  std::string sample_file;  ///< load this sample instead of generating one
  /// sample.generator: "whole" (generate_sample, one process) or "cells" (generate_by_cells,
  /// every rank of the run: sample/packing_over_ranks.hpp)
  std::string generator = "whole";
  Vec3 size{0.07, 0.07, 0.14};          ///< box edges [m]
  double r_min = 0.002, r_max = 0.004;  ///< radii [m]
  double compacity = 0.60;
  std::uint64_t seed = 1;
  double links_per_sphere = 12.0;
  double interaction_radius = 0;  ///< I_r; 0: found for links_per_sphere

  // [material]
  std::string law = "saturated";  ///< a key of the law table (engine/law_table.hpp)
  double density = 2300;
  double saturation = 0;        ///< S_r of the whole sample (or of the core with a skin)
  double skin_saturation = -1;  ///< S_r within skin_thickness of the faces; < 0: no skin
  double skin_thickness = 0;    ///< [m]
  /// material.saturation_field: "uniform" (saturation, and the skin), "layers", "gradient",
  /// "table" (sample/saturation_field.hpp); saturation_field_of() builds the field.
  std::string saturation_field = "uniform";
  std::string saturation_patches = "none";  ///< material.saturation_patches: "none" or "spheres"
  std::string saturation_axis = "z";
  std::vector<double> saturation_layers, saturation_layer_thicknesses, saturation_gradient;
  std::string saturation_file;               ///< the table, relative to the scenario
  sample::SaturationTable saturation_table;  ///< read from saturation_file by parse_scenario
  std::string params_file;                   ///< TOML with a [link] table (calibrated parameters)
  model::LinkParams params;
  model::WaterModel water_model = model::WaterModel::Printed;  ///< material.water_model
  model::PorePressureParams pore;    ///< material.water_closure, _smoothing, _design_pressure_MPa
  std::string tensile_dif = "none";  ///< material.tensile_dif: "none" or "malvar_ross"
  double dif_compressive_strength_MPa = 34;  ///< material.dif_compressive_strength_MPa

  // [time]
  double safety_factor = 0.7;  ///< dt = safety_factor x critical estimate
  /// time.step_estimate: "spring_sum" (Simulation::critical_time_step()) or "eigenvalue"
  /// (Simulation::stability_limit())
  std::string step_estimate = "spring_sum";
  double damping = 0.4;        ///< Cundall local damping
  double density_scaling = 1;  ///< masses multiplied by this (quasi-static tests only; reported)
  std::int64_t max_steps = 2'000'000;
  double skin_fraction = 0.2;  ///< Verlet skin as a fraction of r_min

  // [walls]
  double wall_stiffness_factor = 1.0;

  // [output]
  std::int64_t history_every = 100;
  std::int64_t vtk_every = 0;  ///< 0: only the first and last state
  bool vtk_links = true;
  bool progress = true;

  // Where it came from, so that a checkpoint can rebuild it (parse_scenario fills these).
  std::string source_text;                    ///< the TOML text as read
  std::string source_origin;                  ///< its name in messages (the file path)
  std::filesystem::path source_dir;           ///< base for relative paths in it
  std::vector<std::string> source_overrides;  ///< the --set items, in order
};

/// Reads and validates a scenario. `overrides` are "dotted.key=value" strings (values in TOML
/// syntax; a bare word is taken as a string). Throws InputError naming the file, line and key.
/// The S_r field the scenario's material.saturation* keys describe (skin included).
sample::SaturationField saturation_field_of(const Scenario& s);

/// The number of spheres the scenario's generated sample will hold, from its box, compacity and
/// radii (0 with a sample file).
double expected_spheres(const Scenario& s);

Scenario load_scenario(const std::filesystem::path& file,
                       const std::vector<std::string>& overrides);

/// The keys of a variant file (docs/SCENARIO_KEYS.md, "Variants": a TOML file of scenario keys,
/// such as scenarios/variants/printed_law.toml) as "dotted.key=value" overrides, in the file's
/// order; a relative path in it (material.params_file, sample.file, material.saturation_file) is
/// made absolute against the variant's own folder. Unknown keys are refused naming the file and
/// line. `satdem run --variant` and `satdem reproduce` apply them before the --set items.
std::vector<std::string> variant_overrides(const std::filesystem::path& file);

/// The same, from TOML text (`origin` names it in messages).
Scenario parse_scenario(const std::string& text, const std::string& origin,
                        const std::vector<std::string>& overrides,
                        const std::filesystem::path& base_dir = {});

/// docs/SCENARIO_KEYS.md: a short header and the Markdown table of every scenario key with its
/// type, unit, default and allowed range (`satdem keys` prints it).
std::string scenario_keys_markdown();

/// One scenario key as `satdem keys` lists it (the Python module's keys()).
struct ScenarioKeyInfo {
  std::string key, type, unit, default_text, doc;
  std::vector<std::string> choices;  ///< the allowed strings (empty: any, or a number)
  double min = 0, max = 0;           ///< the range of a number (infinite: unbounded)
  bool min_inclusive = true;
};
std::vector<ScenarioKeyInfo> scenario_key_table();

}  // namespace satdem
