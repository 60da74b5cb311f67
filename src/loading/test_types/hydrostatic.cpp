// test.type = "hydrostatic": the six walls move inward alike until the mean stress reaches
// test.max_mean_stress_MPa.
#include "loading/test_types/test_types.hpp"

namespace satdem {

namespace test_types::hydrostatic {
void start(LabTest& test, Simulation& sim) {
  test.set_wall_rates(sim, {true, true, true});
  test.set_phase("hydrostatic");
}
void control(LabTest& test, Simulation&, const Measures& m) {
  if (test.spec().max_mean_stress > 0 && m.mean_stress >= test.spec().max_mean_stress)
    test.finish("max_mean_stress reached");
}
}  // namespace test_types::hydrostatic

}  // namespace satdem
