// The saturation ratio S_r of each sphere, from the sphere's position in the sample's box: a
// uniform value, layers or a linear gradient along an axis, or a table read from a file (a
// profile along an axis or against the depth below the nearest face, interpolated linearly; or a
// regular 3-D grid, interpolated trilinearly); and over any of them, optionally, a skin of
// another S_r within a thickness of the faces (a dried skin on a wet core). Pure: no engine, no
// files but the table's (read_saturation_table). Links and contacts take the mean of their two
// spheres' S_r (MODEL.md 8).
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "core/types.hpp"

namespace satdem::sample {

enum class SaturationFieldKind { Uniform, Layers, Gradient, Table };

/// A table of S_r read from a CSV file (docs/SATURATION_FIELDS.md).
struct SaturationTable {
  /// The coordinate of a profile: 0, 1, 2 for x_m, y_m, z_m; 3 for depth_m (the distance to the
  /// nearest face of the box); -1 for a 3-D grid.
  int coordinate = -1;
  std::vector<double> at;  ///< a profile's coordinates, increasing [m]
  std::vector<double> sr;  ///< a profile's S_r at them; a grid's, x fastest, then y, then z
  std::array<std::vector<double>, 3> grid;  ///< a grid's coordinates per axis, increasing [m]
};

struct SaturationField {
  SaturationFieldKind kind = SaturationFieldKind::Uniform;
  double uniform = 0;  ///< S_r of the uniform field
  int axis = 2;        ///< layers and gradient: along x (0), y (1) or z (2)
  /// Layers from the low face along the axis: their S_r, and their thicknesses [m] (empty: equal
  /// layers over the box; else the last layer runs to the high face).
  std::vector<double> layers, layer_thickness;
  std::array<double, 2> gradient{0, 0};  ///< S_r at the low and the high face along the axis
  SaturationTable table;
  double skin_saturation = -1;  ///< < 0: no skin
  double skin_thickness = 0;    ///< [m]
  /// material.saturation_patches = "spheres": the water in whole spheres' pore spaces, each
  /// sphere saturated with the probability S_r of the field at its centre and dry otherwise
  /// (patchy_saturation); false: every sphere takes the field's S_r
  bool patches = false;
  std::uint64_t patch_seed = 0;  ///< sample.seed: the same sample, the same patches
};

/// S_r at the point x of the box [lo, hi], in [0, 1].
double saturation_at(const SaturationField& f, const Vec3& x, const Vec3& lo, const Vec3& hi);

/// A table from CSV text: a header naming the columns, then one row per point. Either two
/// columns, one of x_m, y_m, z_m or depth_m and saturation (a profile: the coordinates strictly
/// increasing, at least two rows; S_r is interpolated linearly and held at the ends), or four,
/// x_m, y_m, z_m and saturation, the points of a regular grid in any order (each axis at least
/// two values; every combination present once), interpolated trilinearly and held outside.
/// Throws InputError naming `source`, the line and the column.
SaturationTable parse_saturation_table(std::string_view text, const std::string& source);
SaturationTable read_saturation_table(const std::filesystem::path& path);

/// A patchy saturation (White 1975; Mavko and Mukerji 1998): sphere `id` is saturated (1) with
/// probability `sr` and dry (0) otherwise, from a hash of (seed, id), so that the same sample and
/// seed give the same patches on any thread or rank count; sr = 0 and 1 stay exactly 0 and 1.
double patchy_saturation(double sr, std::uint64_t seed, std::uint64_t id);

/// S_r of sphere `id` at x: saturation_at, then patchy_saturation when f.patches.
double sphere_saturation(const SaturationField& f, const Vec3& x, const Vec3& lo, const Vec3& hi,
                         std::uint64_t id);

/// "x", "y", "z" -> 0, 1, 2; -1 otherwise.
int axis_from_name(std::string_view name);

}  // namespace satdem::sample
