// test.type = "sample": build the sample and report its statistics; no loading, no motion.
#include "engine/simulation.hpp"
#include "loading/lab_test.hpp"

namespace satdem {

namespace {
void start(LabTest&, Simulation&) {}
void control(LabTest&, Simulation&, const Measures&) {}
}  // namespace

// type, key, walls, layers, deviatoric, tension, loading, to_peak, layer_direction, staged
extern const TestTypeInfo kSampleType = {
    TestType::Sample, "sample", false, false, false, false, false, false, 0, false, start, control};

}  // namespace satdem
