// test.type = "triaxial": hydrostatic up to the confining pressure P_c, then the axial walls keep
// moving while the lateral walls hold P_c under their servos, to test.max_axial_strain of
// deviatoric axial strain.
#include "loading/test_types/test_types.hpp"

namespace satdem {

namespace test_types::triaxial {
void start(LabTest& test, Simulation& sim) {
  test.set_wall_rates(sim, {true, true, true});
  test.set_phase("hydrostatic");
}
void control(LabTest& test, Simulation& sim, const Measures& m) {
  if (test.phase() == "hydrostatic" && m.mean_stress >= test.spec().confining_pressure)
    test.start_deviatoric(sim, m.axial_strain);
  if (test.phase() == "deviatoric") {
    test.record_peak(m.deviatoric_stress);
    if (m.deviatoric_axial_strain >= test.spec().max_axial_strain)
      test.finish("max_axial_strain reached");
  }
}
}  // namespace test_types::triaxial

}  // namespace satdem
