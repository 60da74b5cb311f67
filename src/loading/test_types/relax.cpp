// test.type = "relax": a free run between fixed walls (energy and stability checks), complete
// after spec().duration_steps steps (the scenario's time.max_steps).
#include "loading/test_types/test_types.hpp"

namespace satdem {

namespace test_types::relax {
void start(LabTest&, Simulation&) {}
void control(LabTest& test, Simulation& sim, const Measures&) {
  if (test.spec().duration_steps > 0 && sim.step_count >= test.spec().duration_steps)
    test.finish("relaxed for time.max_steps steps");
}
}  // namespace test_types::relax

}  // namespace satdem
