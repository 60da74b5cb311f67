#include <gtest/gtest.h>

#include <chrono>

#include "sample/generator.hpp"
#include "sample/interaction_radius.hpp"

using namespace satdem;

TEST(Generator, DefaultSample) {
  sample::GenerationReport rep;
  const sample::Sample s = sample::generate_sample(sample::PackingSpec{}, &rep);
  std::printf("spheres %d stages %d iterations %ld rebuilds %d overlap %.3g time %.2f s I_r %.4f\n",
              rep.spheres, rep.growth_stages, rep.relaxation_iterations, rep.neighbor_rebuilds,
              rep.max_overlap, rep.seconds, s.interaction_radius);
}
