// test.type = "relax": a free run between fixed walls (energy and stability checks), complete
// after spec().duration_steps steps (the scenario's time.max_steps).
#include "engine/simulation.hpp"
#include "loading/lab_test.hpp"

namespace satdem {

namespace {
void start(LabTest&, Simulation&) {}
void control(LabTest& test, Simulation& sim, const Measures&) {
  if (test.spec().duration_steps > 0 && sim.step_count >= test.spec().duration_steps)
    test.finish("relaxed for time.max_steps steps");
}
}  // namespace

extern const TestTypeInfo kRelaxType = {
    .type = TestType::Relax,
    .key = "relax",
    .walls = true,
    .layers = false,
    .deviatoric = false,
    .tension = false,
    .loading = false,
    .to_peak = false,
    .layer_direction = 0,
    .staged = false,
    .start = start,
    .control = control,
};

}  // namespace satdem
