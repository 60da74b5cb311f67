// Drivers of the laboratory tests of MODEL.md 9: which walls or boundary layers move, how fast,
// under which servo, and when a test is over. Reports use the experimenters' convention:
// compression positive for strains and stresses.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <string>

#include <string_view>
#include <vector>

#include "engine/simulation.hpp"
#include "loading/servo.hpp"
#include "model/projectile.hpp"

namespace satdem {

enum class TestType {
  Sample,  ///< build the sample and report its statistics; no loading
  Relax,   ///< free run with fixed walls: energy, stability checks; over after duration_steps
  UniaxialTension,      ///< boundary layers pulled apart (paper 4.2.1)
  UniaxialCompression,  ///< boundary layers pushed together (paper 4.2.1)
  Hydrostatic,          ///< six walls move alike until the mean stress reaches the target
  Triaxial,    ///< hydrostatic to P_c, then axial strain with servo-controlled lateral walls
  Oedometric,  ///< axial walls move, lateral walls fixed (quasi-oedometric)
  Impact,      ///< a rigid projectile strikes the target's top face (z = L_z), no walls
};

class LabTest;
struct Measures;

/// One row per test type: its key (scenario `test.type`, summary.json's `test`), what it is
/// made of, and its motion: two functions in the type's own file under src/loading/test_types/.
/// test_type_table() (lab_test.cpp) lists the rows. A new type is that file (with its
/// declarations in test_types.hpp), its row and its name in TestType (which scenarios and the
/// campaign use to name a type in C++).
struct TestTypeInfo {
  TestType type;
  const char* key;
  bool walls;       ///< loaded by the six walls
  bool layers;      ///< loaded by boundary layers of spheres
  bool deviatoric;  ///< reports the peak of q (peak_deviatoric_stress_MPa)
  bool tension;     ///< loads in tension (its strength and curve are negated)
  bool loading;     ///< has a loading the quasi-static measure judges (not sample, relax)
  bool to_peak;     ///< the quasi-static measure judges the loading up to the axial stress peak
  /// Boundary layers: +1 pushed together (compression), -1 pulled apart, 0 no layers.
  int layer_direction;
  /// A hydrostatic stage before the deviatoric one: deviatoric_axial_strain counts from the
  /// switch (0 before it); otherwise it is the axial strain.
  bool staged;
  /// At setup(), after the common part (walls on the box faces, layers tagged, servos made):
  /// the type's motion and first phase.
  void (*start)(LabTest& test, Simulation& sim);
  /// After each step, before the servos act: phase switches, the peak, the end of the test.
  void (*control)(LabTest& test, Simulation& sim, const Measures& m);
};

/// The table, in the order `satdem keys` lists the types.
const std::vector<TestTypeInfo>& test_type_table();
const TestTypeInfo& test_type_info(TestType t);
/// The type of a key; nullptr if none.
const TestTypeInfo* test_type_from_key(std::string_view key);
const char* to_string(TestType t);

/// The impact test (test.type = "impact", keys projectile.* and test.*): a rigid projectile
/// strikes the target's top face (z = L_z) moving down; docs/TUTORIAL_IMPACT.md.
struct ImpactSpec {
  model::ProjectileShape shape;
  model::ProjectileContactLaw contact;
  double mass = 0.5;          ///< [kg]
  Vec3 velocity{0, 0, -300};  ///< at the start [m/s]; its z component is negative
  std::vector<double>
      impact_point;         ///< (x, y) where the flight line meets the top face; []: its centre
  double standoff = 0.001;  ///< gap between the nose tip and the top face at the start [m]
  double clamped_rim = 0;   ///< width of the rim of fixed spheres at the lateral faces [m]; 0: free
  bool cylinder = false;    ///< a cylindrical target (axis z, the box's inscribed cylinder)
  double duration = 1e-3;   ///< the test ends at this time at the latest [s]
};

struct LabTestSpec {
  TestType type = TestType::Sample;
  int axis = 2;                    ///< loading axis (z)
  double strain_rate = 1.0;        ///< axial (or volumetric / 3) strain rate magnitude [1/s]
  double confining_pressure = 0;   ///< P_c for the triaxial test [Pa]
  double max_mean_stress = 0;      ///< end of the hydrostatic test; 0: none [Pa]
  double max_axial_strain = 0.12;  ///< end of strain-driven tests (compression positive)
  double layer_thickness = 0;      ///< boundary layers: spheres with centre within it of an end [m]
  double stop_fraction_of_peak =
      0;  ///< uniaxial: stop when stress falls below this fraction of the peak; 0: off
  double servo_response_steps = 50;  ///< the servo removes a stress error in about this many steps
  /// > 0: ... in this many wave transit times instead (wave_transit_time()), a response that does
  /// not change with the time step
  double servo_response_transits = 0;
  /// stiffness estimate that turns a stress error into a strain [Pa]; 0: the link modulus E of
  /// the run's parameters (derived where the servo starts, so a scenario whose parameters are
  /// changed after loading, as the calibration does, cannot keep a stale gain)
  double servo_modulus = 0;
  /// The driven walls and layers start at rest and reach their velocity smoothly over this many
  /// wave transit times (ramp_factor()); 0: a jump to full speed at the first step.
  double ramp_transits = 4;
  /// Relax: the test is complete once the simulation has run this many steps (the scenario sets
  /// it to time.max_steps, so a relax run ends "completed" there, not "max_steps reached"); 0:
  /// never.
  std::int64_t duration_steps = 0;
  ImpactSpec impact;  ///< test.type = "impact"
};

/// What the impact test follows as it runs (LabTest::impact()).
struct ImpactTrack {
  double face_z = 0;          ///< the struck (top) face at the start [m]
  double rear_z = 0;          ///< the rear (bottom) face [m]
  double striking_speed = 0;  ///< |v| at the start [m/s]
  double max_depth = 0;       ///< the nose tip's deepest reach below the struck face [m]
  bool perforated = false;    ///< the nose tip has passed the rear face
  bool cleared = false;       ///< ... and the whole body too
  bool touched = false;       ///< the projectile has met the target
};

/// Velocity factor of a smooth start over `ramp_time` [s]: (1 - cos(pi t / T)) / 2 for t < T, 1
/// after; zero slope at both ends, so the boundary's acceleration has no jump either. T <= 0: 1.
double ramp_factor(double time, double ramp_time);

/// What a test reports at one instant (compression positive).
struct Measures {
  std::array<double, 3> strain{0, 0, 0};  ///< engineering strains from walls or layers (or fits)
  std::array<double, 3> stress{0, 0, 0};  ///< wall stresses or the layer stress on the axis [Pa]
  double axial_strain = 0;
  /// triaxial: axial strain since the start of the deviatoric phase (0 before); else axial_strain
  double deviatoric_axial_strain = 0;
  double volumetric_strain = 0;
  double mean_stress = 0;        ///< (s_x + s_y + s_z) / 3 [Pa]
  double deviatoric_stress = 0;  ///< s_axial - mean of the two lateral stresses [Pa]
  /// material.water_model = "undrained": the sample's pore pressure u [Pa], included in `stress`
  /// (total stresses at the walls; the skeleton carries stress - u)
  double pore_pressure = 0;
};

class LabTest {
 public:
  explicit LabTest(const LabTestSpec& spec) : spec_(spec) {}

  /// Places the walls on the box faces or tags the boundary layers, and sets their motion.
  void setup(Simulation& sim, const Vec3& box_lo, const Vec3& box_hi);
  /// Measures at the observer instant (forces and positions of the same time).
  Measures measure(const Simulation& sim) const;
  /// After a step: sets the wall and layer velocities for the next one, switches phases.
  void control(Simulation& sim, const Measures& m);
  /// A new confining pressure [Pa] from the next step on (triaxial): the hydrostatic stage ends
  /// at it, and in the deviatoric stage the lateral walls under stress control follow it.
  void set_confining_pressure(Simulation& sim, double pressure);

  bool finished() const { return finished_; }
  const std::string& phase() const { return phase_; }
  std::string end_reason() const { return end_reason_; }
  double peak_stress() const { return peak_; }
  bool uses_walls() const;
  bool uses_layers() const;
  /// Time a compression wave takes to cross the longest edge of the sample, sqrt(rho_bulk / E)
  /// L with the bulk density of the sample (masses over box volume, density scaling included)
  /// and the link modulus E [s] (set by setup()).
  double wave_transit_time() const { return transit_time_; }
  /// The servo's response time tau set at setup() (spec().servo_response_transits wave transits,
  /// or spec().servo_response_steps steps) [s].
  double servo_response_time() const { return servo_tau_; }
  /// spec().ramp_transits x wave_transit_time() [s].
  double ramp_time() const { return spec_.ramp_transits * transit_time_; }
  const LabTestSpec& spec() const { return spec_; }

  // What a test type's start() and control() (src/loading/test_types/) do to the test.
  /// The walls of the axes with `moving` set move inward at the strain rate (velocity mode),
  /// the others are fixed.
  void set_wall_rates(Simulation& sim, std::array<bool, 3> moving);
  /// v > 0: the layers move towards each other at v each [m/s].
  void set_layer_velocity(Simulation& sim, double v);
  /// Half the strain rate times the initial distance of the layers' centres [m/s].
  double layer_speed() const { return 0.5 * spec_.strain_rate * layer_length0_; }
  void set_phase(const std::string& phase) { phase_ = phase; }
  /// Ends the test for `why` (summary.json's end_reason).
  void finish(const std::string& why) {
    finished_ = true;
    end_reason_ = why;
  }
  /// The peak stress is the largest `value` seen.
  void record_peak(double value) { peak_ = std::max(peak_, value); }
  /// Starts the deviatoric stage at this axial strain: the lateral walls go under stress control
  /// at the confining pressure, the axial walls keep moving.
  void start_deviatoric(Simulation& sim, double axial_strain);
  /// The impact test's record (zero for the other types).
  const ImpactTrack& impact() const { return impact_; }
  ImpactTrack& impact() { return impact_; }
  /// The box the target was set up in (setup()).
  const Vec3& box_lo() const { return box_lo_; }
  const Vec3& box_hi() const { return box_hi_; }

  /// Everything setup() and control() change, for checkpoints (the spec comes from the scenario).
  struct State {
    std::string phase;
    std::string end_reason;
    bool finished = false;
    std::array<double, 3> length0{0, 0, 0};
    double layer_length0 = 0;
    double deviatoric_start_strain = 0;
    double area0 = 0;
    double peak = 0;
    std::array<ServoController, 6> servo;
    ImpactTrack impact;
    Vec3 box_lo = Vec3::Zero(), box_hi = Vec3::Zero();
  };
  State state() const {
    return {phase_, end_reason_, finished_, length0_, layer_length0_, deviatoric_start_strain_,
            area0_, peak_,       servo_,    impact_,  box_lo_,        box_hi_};
  }
  void set_state(const State& s) {
    phase_ = s.phase;
    end_reason_ = s.end_reason;
    finished_ = s.finished;
    length0_ = s.length0;
    layer_length0_ = s.layer_length0;
    deviatoric_start_strain_ = s.deviatoric_start_strain;
    area0_ = s.area0;
    peak_ = s.peak;
    servo_ = s.servo;
    impact_ = s.impact;
    box_lo_ = s.box_lo;
    box_hi_ = s.box_hi;
  }

 private:
  /// During the ramp: the walls in velocity mode and the layers get their velocity at sim.time.
  void apply_ramp(Simulation& sim);

  LabTestSpec spec_;
  std::string phase_ = "setup";
  std::string end_reason_;
  bool finished_ = false;
  std::array<double, 3> length0_{0, 0, 0};
  double layer_length0_ = 0;
  double deviatoric_start_strain_ = 0;  ///< axial strain when the deviatoric phase began
  double area0_ = 0;
  double peak_ = 0;
  std::array<ServoController, 6> servo_;
  ImpactTrack impact_;
  Vec3 box_lo_ = Vec3::Zero(), box_hi_ = Vec3::Zero();
  /// Derived from the masses and length0_ at the first setup() or control() (not state: a
  /// resumed run derives the same value).
  double transit_time_ = 0;
  double servo_tau_ = 0;
  void derive_transit_time(const Simulation& sim);
};

}  // namespace satdem
