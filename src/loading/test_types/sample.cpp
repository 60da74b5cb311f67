// test.type = "sample": build the sample and report its statistics; no loading, no motion.
#include "loading/test_types/test_types.hpp"

namespace satdem {

namespace test_types::sample {
void start(LabTest&, Simulation&) {}
void control(LabTest&, Simulation&, const Measures&) {}
}  // namespace test_types::sample

}  // namespace satdem
