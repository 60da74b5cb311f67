#include <gtest/gtest.h>

#include <cstdio>

#include "core/error.hpp"
#include "sample/generator.hpp"
#include "sample/interaction_radius.hpp"
#include "sample/statistics.hpp"

using namespace satdem;
using sample::PackingSpec;

namespace {

// The default sample is used by several tests: generate it once.
const sample::Sample& default_sample() {
  static const sample::Sample s = [] {
    sample::GenerationReport rep;
    sample::Sample out = sample::generate_sample(PackingSpec{}, &rep);
    std::printf(
        "default sample: %d spheres, %d stages, %ld iterations, %d rebuilds, "
        "max overlap %.3g, %.2f s, I_r %.4f\n",
        rep.spheres, rep.growth_stages, rep.relaxation_iterations, rep.neighbor_rebuilds,
        rep.max_overlap, rep.seconds, out.interaction_radius);
    return out;
  }();
  return s;
}

// A small box (a few hundred spheres) for the fast tests. Only 8-10 diameters wide, its faces
// lower the compacity that can be reached (it jams near 0.58), hence 0.5.
PackingSpec small_spec(std::uint64_t seed) {
  PackingSpec spec;
  spec.size = {0.03, 0.03, 0.04};
  spec.compacity = 0.5;
  spec.seed = seed;
  return spec;
}

void expect_input_error_naming(const PackingSpec& spec, const std::string& key) {
  try {
    sample::validate(spec, "test");
    FAIL() << "accepted a spec with a bad " << key;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
  }
}

}  // namespace

TEST(Generator, DefaultSampleMeetsTheSpecification) {
  const auto& s = default_sample();
  const auto st = sample::compute_statistics(s);
  // 3,275 expected from the volume (0.6 x 686,000 mm^3 / 125.7 mm^3 mean sphere volume); the
  // paper's "about 4000" corresponds to the same order.
  EXPECT_GE(st.spheres, 3000);
  EXPECT_LE(st.spheres, 4500);
  // Radii are drawn until the volume matches to within half a sphere (2e-4 here): the +-0.03
  // window of the specification is wide.
  EXPECT_NEAR(st.compacity, 0.60, 0.03);
  EXPECT_NEAR(st.compacity, 0.60, 1e-3);
  // The relaxation stops at 1e-5 of a radius; clamping into the box may add as much again.
  EXPECT_LT(st.max_overlap, 1e-4);
  EXPECT_GE(st.r_min, PackingSpec{}.r_min);
  EXPECT_LE(st.r_max, PackingSpec{}.r_max);
  for (Index i = 0; i < s.size(); ++i)
    for (int a = 0; a < 3; ++a) {
      ASSERT_GE(s.centers[i][a] - s.radii[i], s.box_lo[a] - 1e-12) << "sphere " << i;
      ASSERT_LE(s.centers[i][a] + s.radii[i], s.box_hi[a] + 1e-12) << "sphere " << i;
    }
}

TEST(Generator, InteractionRadiusGivesTwelveLinksPerSphere) {
  const auto& s = default_sample();
  const auto st = sample::compute_statistics(s);
  // I_r is chosen between the K-th and (K+1)-th pair ratio, so the mean is exact to 1/N; the
  // +-0.5 of the specification is the acceptance window.
  EXPECT_NEAR(st.links_per_sphere, 12, 0.5);
  EXPECT_NEAR(st.links_per_sphere, 12, 2.0 / s.size());
  EXPECT_GE(s.interaction_radius, 1.0);
  // The paper needs I_r = 1.5 for 12 links at a compacity of 0.6: the same neighbourhood.
  EXPECT_GT(s.interaction_radius, 1.3);
  EXPECT_LT(s.interaction_radius, 1.7);
  // Other targets are met too.
  for (const double target : {6.0, 9.0, 14.0}) {
    const double ir = sample::find_interaction_radius(s, target);
    const double per_sphere = 2.0 * sample::find_link_pairs(s, ir).size() / s.size();
    EXPECT_NEAR(per_sphere, target, 2.0 / s.size()) << "target " << target;
  }
}

TEST(Generator, DefaultSampleIsIsotropic) {
  const auto st = sample::compute_statistics(default_sample());
  // About 19,700 links: random directions alone give ~1/sqrt(L) = 0.007. Faces order the
  // spheres near them a little; 0.05 leaves room for that and still fails a packing with a
  // real preferred direction (see the anisotropic set below, 0.6-1).
  EXPECT_LT(st.anisotropy, 0.05) << "noise level " << st.anisotropy_random_level;
  // The |cos| of the polar angle must be close to uniform: a 5 % KS distance is far above the
  // ~1/sqrt(L) sampling noise, far below what an ordered packing gives.
  EXPECT_LT(st.polar_ks_distance, 0.05);
  std::printf("anisotropy %.4f (random level %.4f), KS %.4f, eigenvalues %.4f %.4f %.4f\n",
              st.anisotropy, st.anisotropy_random_level, st.polar_ks_distance,
              st.fabric_eigenvalues[0], st.fabric_eigenvalues[1], st.fabric_eigenvalues[2]);
}

TEST(Generator, AnisotropyMeasure) {
  // All directions along one axis: 1 by construction of the scale.
  EXPECT_NEAR(sample::fabric_anisotropy({Vec3(0, 0, 1), Vec3(0, 0, -2)}), 1.0, 1e-12);
  // The three axes equally: isotropic fabric, 0.
  EXPECT_NEAR(sample::fabric_anisotropy({Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)}), 0, 1e-12);
  // Directions in a cone of 30 degrees about z: strongly anisotropic.
  std::vector<Vec3> cone;
  for (int i = 0; i < 360; ++i) {
    const double phi = i * kPi / 180;
    cone.emplace_back(0.5 * std::cos(phi), 0.5 * std::sin(phi), std::sqrt(0.75));
  }
  EXPECT_GT(sample::fabric_anisotropy(cone), 0.5);
}

TEST(Generator, SameSeedSameSampleOtherSeedOtherSample) {
  const auto a = sample::generate_sample(small_spec(5));
  const auto b = sample::generate_sample(small_spec(5));
  const auto c = sample::generate_sample(small_spec(6));
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(a.radii, b.radii);
  EXPECT_EQ(a.centers, b.centers);
  EXPECT_EQ(a.interaction_radius, b.interaction_radius);
  EXPECT_NE(a.radii, c.radii);
  EXPECT_EQ(c.seed, 6u);
}

TEST(Generator, SortedAlongTheMortonCurve) {
  // Consecutive spheres should be near each other: the mean distance between memory neighbours
  // is a few radii, far below the mean distance of random pairs (~ a third of the box).
  const auto& s = default_sample();
  double sum = 0;
  for (Index i = 1; i < s.size(); ++i) sum += (s.centers[i] - s.centers[i - 1]).norm();
  EXPECT_LT(sum / (s.size() - 1), 4 * 0.003);
}

TEST(Generator, SmallRadiiGiveAboutEightTimesMoreSpheres) {
  // Diameters 2-4 mm in a quarter-height box: about 26,000 / 4 spheres.
  PackingSpec spec;
  spec.size = {0.07, 0.07, 0.035};
  spec.r_min = 0.001;
  spec.r_max = 0.002;
  const auto s = sample::generate_sample(spec);
  const auto st = sample::compute_statistics(s);
  EXPECT_GT(st.spheres, 6000);
  EXPECT_LT(st.spheres, 7500);
  EXPECT_NEAR(st.compacity, 0.60, 0.03);
  EXPECT_LT(st.max_overlap, 1e-3);
  EXPECT_NEAR(st.links_per_sphere, 12, 0.5);
}

TEST(Generator, EqualRadiiAndLowCompacity) {
  PackingSpec spec = small_spec(3);
  spec.r_min = spec.r_max = 0.003;
  spec.compacity = 0.3;
  const auto st = sample::compute_statistics(sample::generate_sample(spec));
  EXPECT_NEAR(st.compacity, 0.3, 0.01);
  EXPECT_EQ(st.r_min, st.r_max);
  EXPECT_LT(st.max_overlap, 1e-4);
}

TEST(Generator, UnreachableCompacityIsAnInputError) {
  PackingSpec spec = small_spec(1);
  spec.compacity = 0.62;
  try {
    sample::generate_sample(spec);
    FAIL() << "a jammed packing was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("sample.compacity"), std::string::npos) << e.what();
  }
}

TEST(Generator, ValidationNamesTheKey) {
  PackingSpec spec;
  spec.r_min = 0;
  expect_input_error_naming(spec, "sample.r_min_m");
  spec = PackingSpec{};
  spec.r_max = 0.001;
  expect_input_error_naming(spec, "sample.r_max_m");
  spec = PackingSpec{};
  spec.size = {0.07, 0.007, 0.14};
  expect_input_error_naming(spec, "sample.size_m");
  spec = PackingSpec{};
  spec.size = {0.07, std::nan(""), 0.14};
  expect_input_error_naming(spec, "sample.size_m");
  spec = PackingSpec{};
  spec.compacity = 0.65;
  expect_input_error_naming(spec, "sample.compacity");
  spec.compacity = 0;
  expect_input_error_naming(spec, "sample.compacity");
  spec = PackingSpec{};
  spec.target_links_per_sphere = -1;
  expect_input_error_naming(spec, "sample.links_per_sphere");
  spec = PackingSpec{};
  spec.size = {10, 10, 10};
  expect_input_error_naming(spec, "sample.size_m");
  EXPECT_NO_THROW(sample::validate(PackingSpec{}, "test"));
}

#ifdef _OPENMP
#include <omp.h>

TEST(Generator, IndependentOfThreadCount) {
  // Above 20,000 spheres the relaxation and the pair search run in parallel: one and three
  // threads must give bitwise the same sample.
  PackingSpec spec;
  spec.size = {0.087, 0.087, 0.087};
  spec.r_min = 0.001;
  spec.r_max = 0.002;
  spec.compacity = 0.5;
  const int before = omp_get_max_threads();
  omp_set_num_threads(1);
  const auto one = sample::generate_sample(spec);
  omp_set_num_threads(3);
  const auto three = sample::generate_sample(spec);
  omp_set_num_threads(before);
  ASSERT_GT(one.size(), 20000);
  EXPECT_EQ(one.centers, three.centers);
  EXPECT_EQ(one.radii, three.radii);
  EXPECT_EQ(one.interaction_radius, three.interaction_radius);
}
#endif
