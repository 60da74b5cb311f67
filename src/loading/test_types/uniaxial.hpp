// test.type = "uniaxial_tension" and "uniaxial_compression" (paper 4.2.1): the boundary layers
// pulled apart or pushed together at the strain rate, the peak of the axial stress, the ends.
// Templates on the direction: the rows of test_type_table() instantiate them.
#pragma once

#include <cmath>

#include "engine/simulation.hpp"
#include "loading/lab_test.hpp"

namespace satdem::test_types::uniaxial {

/// Direction +1: compression (the layers pushed together), -1: tension (pulled apart).
template <int Direction>
void start(LabTest& test, Simulation& sim) {
  test.set_layer_velocity(sim, Direction * test.layer_speed());
}

/// The axial stress of the loading's sign is the peak's measure; over at max_axial_strain, or
/// once the stress fell below stop_fraction_of_peak of the peak.
template <int Direction>
void control(LabTest& test, Simulation&, const Measures& m) {
  const LabTestSpec& spec = test.spec();
  const double s = Direction * m.stress[spec.axis];
  test.record_peak(s);
  if (std::abs(m.axial_strain) >= spec.max_axial_strain) test.finish("max_axial_strain reached");
  const double peak = test.peak_stress();
  if (spec.stop_fraction_of_peak > 0 && peak > 0 && s < spec.stop_fraction_of_peak * peak)
    test.finish("stress fell below stop_fraction_of_peak of the peak");
}

}  // namespace satdem::test_types::uniaxial
