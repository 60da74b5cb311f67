// The S_r fields of sample/saturation_field.hpp against values worked out by hand, and the
// table reader's errors.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <array>
#include <cmath>
#include <string>

#include "core/error.hpp"
#include "sample/saturation_field.hpp"

using namespace satdem;
using namespace satdem::sample;

namespace {

const Vec3 kLo(0, 0, 0), kHi(0.07, 0.07, 0.14);  // the default sample's box
const Vec3 kMid(0.035, 0.035, 0.07);

Vec3 at_z(double z) { return Vec3(0.035, 0.035, z); }

std::string error_of(const std::string& csv) {
  try {
    (void)parse_saturation_table(csv, "sr.csv");
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

// Interpolated values are sums of a few products of numbers of order 1: 1e-12 is a thousand
// times their rounding, and far below any S_r difference that matters.
constexpr double kTol = 1e-12;

TEST(SaturationField, UniformWithASkinOverIt) {
  SaturationField f;
  f.uniform = 0.8;
  EXPECT_EQ(saturation_at(f, kMid, kLo, kHi), 0.8);
  f.skin_saturation = 0.1;
  f.skin_thickness = 0.02;
  EXPECT_EQ(saturation_at(f, kMid, kLo, kHi), 0.8);                       // core
  EXPECT_EQ(saturation_at(f, Vec3(0.035, 0.019, 0.07), kLo, kHi), 0.1);   // 19 mm below y = 0
  EXPECT_EQ(saturation_at(f, Vec3(0.035, 0.035, 0.125), kLo, kHi), 0.1);  // 15 mm below the top
  EXPECT_EQ(saturation_at(f, Vec3(0.035, 0.021, 0.07), kLo, kHi), 0.8);
}

TEST(SaturationField, LayersEqualOrOfGivenThickness) {
  SaturationField f;
  f.kind = SaturationFieldKind::Layers;
  f.layers = {0.2, 1.0, 0.5};  // equal: 46.7 mm each along z
  EXPECT_EQ(saturation_at(f, at_z(0.010), kLo, kHi), 0.2);
  EXPECT_EQ(saturation_at(f, at_z(0.050), kLo, kHi), 1.0);
  EXPECT_EQ(saturation_at(f, at_z(0.130), kLo, kHi), 0.5);
  EXPECT_EQ(saturation_at(f, at_z(0.150), kLo, kHi), 0.5);   // past the top: the last layer
  EXPECT_EQ(saturation_at(f, at_z(-0.010), kLo, kHi), 0.2);  // below: the first
  f.layer_thickness = {0.02, 0.1};                           // 0-20 mm, 20-120 mm, 120-140 mm
  EXPECT_EQ(saturation_at(f, at_z(0.019), kLo, kHi), 0.2);
  EXPECT_EQ(saturation_at(f, at_z(0.021), kLo, kHi), 1.0);
  EXPECT_EQ(saturation_at(f, at_z(0.119), kLo, kHi), 1.0);
  EXPECT_EQ(saturation_at(f, at_z(0.121), kLo, kHi), 0.5);
  f.axis = 0;  // along x: the point's x = 35 mm is in the second layer
  EXPECT_EQ(saturation_at(f, kMid, kLo, kHi), 1.0);
}

TEST(SaturationField, LinearGradientHeldOutsideTheBox) {
  SaturationField f;
  f.kind = SaturationFieldKind::Gradient;
  f.gradient = {0.2, 1.0};
  EXPECT_NEAR(saturation_at(f, at_z(0.0), kLo, kHi), 0.2, kTol);
  EXPECT_NEAR(saturation_at(f, at_z(0.035), kLo, kHi), 0.4, kTol);  // a quarter of the way
  EXPECT_NEAR(saturation_at(f, at_z(0.14), kLo, kHi), 1.0, kTol);
  EXPECT_NEAR(saturation_at(f, at_z(0.2), kLo, kHi), 1.0, kTol);
}

TEST(SaturationField, DepthProfileFromATable) {
  // a drying profile: 0.3 at the faces, 1 from 20 mm in
  SaturationField f;
  f.kind = SaturationFieldKind::Table;
  f.table =
      parse_saturation_table("# drying, 28 days\ndepth_m,saturation\n0,0.3\n0.02,1.0\n", "sr.csv");
  EXPECT_EQ(f.table.coordinate, 3);
  EXPECT_NEAR(saturation_at(f, Vec3(0.035, 0.01, 0.07), kLo, kHi), 0.65, kTol);     // 10 mm deep
  EXPECT_NEAR(saturation_at(f, Vec3(0.035, 0.035, 0.135), kLo, kHi), 0.475, kTol);  // 5 mm
  EXPECT_NEAR(saturation_at(f, kMid, kLo, kHi), 1.0, kTol);                         // held
  f.table = parse_saturation_table("z_m , saturation\n0.0, 0.0\n0.1, 0.5\n0.14, 1.0\n", "sr.csv");
  EXPECT_EQ(f.table.coordinate, 2);
  EXPECT_NEAR(saturation_at(f, at_z(0.05), kLo, kHi), 0.25, kTol);
  EXPECT_NEAR(saturation_at(f, at_z(0.12), kLo, kHi), 0.75, kTol);
}

TEST(SaturationField, GridTableIsTrilinear) {
  // the corners of a 2 x 2 x 2 grid (in shuffled order) of the affine field
  // S_r = 0.1 + 0.2 x / Lx + 0.3 y / Ly + 0.4 z / Lz, which trilinear interpolation reproduces
  // exactly inside the grid; outside, the value on the nearest face of the grid
  auto sr = [](double x, double y, double z) {
    return 0.1 + 0.2 * x / 0.07 + 0.3 * y / 0.07 + 0.4 * z / 0.14;
  };
  std::string csv = "x_m,y_m,z_m,saturation\n";
  for (const auto& [x, y, z] : {std::array<double, 3>{0.07, 0, 0.14},
                                {0, 0, 0},
                                {0.07, 0.07, 0},
                                {0, 0.07, 0.14},
                                {0.07, 0, 0},
                                {0, 0.07, 0},
                                {0, 0, 0.14},
                                {0.07, 0.07, 0.14}})
    csv += fmt::format("{},{},{},{:.17g}\n", x, y, z, sr(x, y, z));
  SaturationField f;
  f.kind = SaturationFieldKind::Table;
  f.table = parse_saturation_table(csv, "grid.csv");
  EXPECT_EQ(f.table.coordinate, -1);
  for (const Vec3& p : {Vec3(0.01, 0.02, 0.03), kMid, Vec3(0.069, 0.001, 0.13)})
    EXPECT_NEAR(saturation_at(f, p, kLo, kHi), sr(p[0], p[1], p[2]), kTol) << p.transpose();
  EXPECT_NEAR(saturation_at(f, Vec3(0.035, 0.035, 0.5), kLo, kHi), sr(0.035, 0.035, 0.14), kTol);
}

TEST(SaturationField, TableErrorsNameTheFileLineAndColumn) {
  EXPECT_NE(error_of("x,saturation\n0,0\n1,1\n").find("sr.csv: the header is 'x,saturation'"),
            std::string::npos);
  EXPECT_NE(error_of("depth_m,saturation\n0,0.1\n0.01,abc\n")
                .find("sr.csv: line 3, column 'saturation': 'abc' is not a number"),
            std::string::npos);
  EXPECT_NE(error_of("depth_m,saturation\n0,1.5\n1,1\n")
                .find("line 2, column 'saturation': 1.5 is outside [0, 1]"),
            std::string::npos);
  EXPECT_NE(error_of("depth_m,saturation\n0.02,0.1\n0.01,0.2\n")
                .find("line 3: depth_m = 0.01 does not increase"),
            std::string::npos);
  EXPECT_NE(error_of("depth_m,saturation\n0.02,0.1\n").find("at least two rows, it has 1"),
            std::string::npos);
  EXPECT_NE(error_of("depth_m,saturation\n0,0.1,7\n").find("line 2 has 3 values"),
            std::string::npos);
  const std::string grid =
      "x_m,y_m,z_m,saturation\n0,0,0,1\n1,0,0,1\n0,1,0,1\n1,1,0,1\n"
      "0,0,1,1\n1,0,1,1\n0,1,1,1\n";
  EXPECT_NE(error_of(grid).find("7 rows, but the grid's 2 x 2 x 2 values"), std::string::npos)
      << error_of(grid);
  EXPECT_NE(error_of(grid + "0,1,1,0.5\n").find("line 9: the point (0, 1, 1) is given twice"),
            std::string::npos)
      << error_of(grid + "0,1,1,0.5\n");
  EXPECT_THROW((void)read_saturation_table("/nonexistent/sr.csv"), InputError);
}

// The patchy saturation: each sphere wet (1) or dry (0); over N spheres the wet fraction is a
// binomial draw of mean S_r and standard deviation sqrt(S_r (1 - S_r) / N), so with N = 1e5 it is
// within 5 of those (about 0.008 at S_r = 0.44) unless the hash is biased (a 5-sigma miss of an
// unbiased draw has a chance below 1e-6). S_r 0 and 1 are exact; the same seed and index give the
// same value, another seed other patches; over a skin the skin's S_r is drawn from.
TEST(SaturationField, PatchesKeepTheMeanAndAreDeterministic) {
  constexpr int n = 100000;
  for (const double sr : {0.0, 0.44, 0.78, 1.0}) {
    int wet = 0;
    for (int i = 0; i < n; ++i) {
      const double s = patchy_saturation(sr, 1, static_cast<std::uint64_t>(i));
      ASSERT_TRUE(s == 0.0 || s == 1.0);
      wet += s > 0;
    }
    const double mean = double(wet) / n, sigma = std::sqrt(sr * (1 - sr) / n);
    if (sr == 0.0 || sr == 1.0)
      EXPECT_EQ(mean, sr);
    else
      EXPECT_NEAR(mean, sr, 5 * sigma) << sr;
  }
  int same = 0, differ = 0;
  for (std::uint64_t i = 0; i < 1000; ++i) {
    same += patchy_saturation(0.5, 7, i) == patchy_saturation(0.5, 7, i);
    differ += patchy_saturation(0.5, 7, i) != patchy_saturation(0.5, 8, i);
  }
  EXPECT_EQ(same, 1000);
  EXPECT_GT(differ, 400);  // independent draws differ half the time: 500 +- 16
  SaturationField f;
  f.uniform = 0.6;
  f.patches = true;
  f.patch_seed = 3;
  f.skin_saturation = 0.0;
  f.skin_thickness = 0.01;
  EXPECT_EQ(sphere_saturation(f, Vec3(0.035, 0.005, 0.07), kLo, kHi, 11), 0.0);  // in the dry skin
  EXPECT_EQ(sphere_saturation(f, kMid, kLo, kHi, 11), patchy_saturation(0.6, 3, 11));
  f.patches = false;
  EXPECT_EQ(sphere_saturation(f, kMid, kLo, kHi, 11), 0.6);
}
