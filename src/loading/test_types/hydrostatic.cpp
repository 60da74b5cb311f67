// test.type = "hydrostatic": the six walls move inward alike until the mean stress reaches
// test.max_mean_stress_MPa.
#include "engine/simulation.hpp"
#include "loading/lab_test.hpp"

namespace satdem {

namespace {
void start(LabTest& test, Simulation& sim) {
  test.set_wall_rates(sim, {true, true, true});
  test.set_phase("hydrostatic");
}
void control(LabTest& test, Simulation&, const Measures& m) {
  if (test.spec().max_mean_stress > 0 && m.mean_stress >= test.spec().max_mean_stress)
    test.finish("max_mean_stress reached");
}
}  // namespace

extern const TestTypeInfo kHydrostaticType = {
    .type = TestType::Hydrostatic,
    .key = "hydrostatic",
    .walls = true,
    .layers = false,
    .deviatoric = false,
    .tension = false,
    .loading = true,
    .to_peak = false,
    .layer_direction = 0,
    .staged = false,
    .start = start,
    .control = control,
};

}  // namespace satdem
