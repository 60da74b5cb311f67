// test.type = "uniaxial_compression": the boundary layers pushed together (paper 4.2.1).
#include "loading/test_types/uniaxial.hpp"

namespace satdem {

namespace {
constexpr int kDirection = 1;
void start(LabTest& test, Simulation& sim) { uniaxial::start(test, sim, kDirection); }
void control(LabTest& test, Simulation&, const Measures& m) {
  uniaxial::control(test, m, kDirection);
}
}  // namespace

// type, key, walls, layers, deviatoric, tension, loading, to_peak, layer_direction, staged
extern const TestTypeInfo kUniaxialCompressionType = {TestType::UniaxialCompression,
                                                      "uniaxial_compression",
                                                      false,
                                                      true,
                                                      true,
                                                      false,
                                                      true,
                                                      true,
                                                      kDirection,
                                                      false,
                                                      start,
                                                      control};

}  // namespace satdem
