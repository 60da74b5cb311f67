// The state of a run besides its Simulation and LabTest: everything its outputs depend on. A
// checkpoint stores all of it (state_codec.hpp), so a resumed run writes the same bytes.
#pragma once

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "loading/lab_test.hpp"
#include "run/history.hpp"
#include "run/options.hpp"

namespace satdem {

/// The VTK series written so far (recorders.hpp).
struct VtkSeries {
  std::filesystem::path dir;
  std::vector<std::pair<double, std::string>> spheres, links;
  std::vector<std::pair<double, std::string>> projectile;  ///< the impact test's projectile
};

struct RunState {
  nlohmann::json summary;  ///< the part of summary.json written before the loop
  History history;
  /// per history row, in SI units: the elastic fit's series and the quasi-static measure's
  std::vector<double> h_strain, h_stress, h_lat, h_unbalanced;
  Measures m;
  double peak_q = -1e300, strain_at_peak_q = 0, peak_axial = -1e300, strain_at_peak_axial = 0;
  double max_mean = 0, max_unbalanced = 0;
  std::int64_t steps = 0;
  std::uint64_t interaction_steps = 0;
  double external_work = 0;            ///< work of the walls and layers on the sample so far [J]
  double energy_floor = 0;             ///< kinetic energy always tolerated by the guard [J]
  std::uint64_t rebuilds_checked = 0;  ///< neighbour rebuilds seen by the time-step guard
  bool time_step_warned = false;
  double max_time_step_ratio = 0;    ///< largest dt / critical estimate seen (timing.json)
  double max_kinetic_over_work = 0;  ///< largest kinetic energy / (work + floor) seen (timing.json)
  VtkSeries vtk;
  CheckpointEvery checkpoint_every;
  double earlier_loop_seconds =
      0;                       ///< loop wall time of the segments before this one (timing.json)
  std::int64_t segments = 1;   ///< 1 + the number of resumes (timing.json)
  std::string projectile_csv;  ///< the impact test's projectile.csv so far
  std::string pore_csv;        ///< pore_pressure.csv so far (a water other than the printed)
};

}  // namespace satdem
