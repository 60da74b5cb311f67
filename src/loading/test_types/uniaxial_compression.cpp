// test.type = "uniaxial_compression": the boundary layers pushed together (paper 4.2.1).
#include "loading/test_types/uniaxial.hpp"

namespace satdem {

extern const TestTypeInfo kUniaxialCompressionType = {
    .type = TestType::UniaxialCompression,
    .key = "uniaxial_compression",
    .walls = false,
    .layers = true,
    .deviatoric = true,
    .tension = false,
    .loading = true,
    .to_peak = true,
    .layer_direction = 1,
    .staged = false,
    .start = uniaxial::start<1>,
    .control = uniaxial::control<1>,
};

}  // namespace satdem
