// test.type = "oedometric": the axial walls move, the lateral walls stay fixed (quasi-oedometric),
// until test.max_mean_stress_MPa or test.max_axial_strain.
#include "loading/test_types/test_types.hpp"

namespace satdem {

namespace test_types::oedometric {
void start(LabTest& test, Simulation& sim) {
  std::array<bool, 3> moving{false, false, false};
  moving[test.spec().axis] = true;
  test.set_wall_rates(sim, moving);
}
void control(LabTest& test, Simulation&, const Measures& m) {
  if (test.spec().max_mean_stress > 0 && m.mean_stress >= test.spec().max_mean_stress)
    test.finish("max_mean_stress reached");
  if (m.axial_strain >= test.spec().max_axial_strain) test.finish("max_axial_strain reached");
}
}  // namespace test_types::oedometric

}  // namespace satdem
