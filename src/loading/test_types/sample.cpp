// test.type = "sample": build the sample and report its statistics; no loading, no motion.
#include "engine/simulation.hpp"
#include "loading/lab_test.hpp"

namespace satdem {

namespace {
void start(LabTest&, Simulation&) {}
void control(LabTest&, Simulation&, const Measures&) {}
}  // namespace

extern const TestTypeInfo kSampleType = {
    .type = TestType::Sample,
    .key = "sample",
    .walls = false,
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
