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

// type, key, walls, layers, deviatoric, tension, loading, to_peak, layer_direction, staged
extern const TestTypeInfo kRelaxType = {TestType::Relax, "relax", true, false, false, false,
                                        false,           false,   0,    false, start, control};

}  // namespace satdem
