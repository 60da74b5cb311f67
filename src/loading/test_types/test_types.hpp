// The motion of each test type, one file each in this folder: start() at setup, control() after
// each step (TestTypeInfo). test_type_table() (loading/lab_test.cpp) holds the rows.
#pragma once

#include "engine/simulation.hpp"
#include "loading/lab_test.hpp"
#include "loading/test_types/uniaxial.hpp"

namespace satdem::test_types {

namespace sample {
void start(LabTest& test, Simulation& sim);
void control(LabTest& test, Simulation& sim, const Measures& m);
}  // namespace sample
namespace relax {
void start(LabTest& test, Simulation& sim);
void control(LabTest& test, Simulation& sim, const Measures& m);
}  // namespace relax
namespace hydrostatic {
void start(LabTest& test, Simulation& sim);
void control(LabTest& test, Simulation& sim, const Measures& m);
}  // namespace hydrostatic
namespace triaxial {
void start(LabTest& test, Simulation& sim);
void control(LabTest& test, Simulation& sim, const Measures& m);
}  // namespace triaxial
namespace oedometric {
void start(LabTest& test, Simulation& sim);
void control(LabTest& test, Simulation& sim, const Measures& m);
}  // namespace oedometric
namespace impact {
void start(LabTest& test, Simulation& sim);
void control(LabTest& test, Simulation& sim, const Measures& m);
}  // namespace impact

}  // namespace satdem::test_types
