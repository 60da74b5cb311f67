// test.type = "uniaxial_tension": the boundary layers pulled apart (paper 4.2.1).
#include "loading/test_types/uniaxial.hpp"

namespace satdem {

extern const TestTypeInfo kUniaxialTensionType = {
    .type = TestType::UniaxialTension,
    .key = "uniaxial_tension",
    .walls = false,
    .layers = true,
    .deviatoric = false,
    .tension = true,
    .loading = true,
    .to_peak = true,
    .layer_direction = -1,
    .staged = false,
    .start = uniaxial::start<-1>,
    .control = uniaxial::control<-1>,
};

}  // namespace satdem
