#pragma once
// The single-link driver of `satdem link` (and of the Python module's link_response): one unit
// link (D0 = 1, A = 1) of the saturated law along a strain path, its response in the columns of
// link_curve_columns(). Signs are the law's: strains and stresses tension positive, the water
// pressure compression positive (MODEL.md 6).

#include <string>
#include <string_view>
#include <vector>

#include "model/link_params.hpp"
#include "model/saturated_law.hpp"

namespace satdem::model {

struct PathPoint {
  double eps_n = 0;
  double eps_s = 0;
};

struct CurveRow {
  double saturation = 0;
  PathPoint at;
  LinkResponse r;
};

/// Link parameters: the R30A7 preset, with the [link] table of a TOML file if `file` is not
/// empty (every key range-checked, then the relations). InputError naming the file and line.
LinkParams read_params(const std::string& file);

/// Runs the unit link along the path; the shear strain is driven in a fixed direction (x), its
/// increments added to the stored (returned) strain as the engine does.
void drive_link(const LinkParams& p, double sr, const std::vector<PathPoint>& path,
                std::vector<CurveRow>& out);

/// The columns of a link curve, in order (after "S_r" where the curve has several).
const std::vector<std::string_view>& link_curve_columns();
/// One row's values, in the order of link_curve_columns().
std::vector<double> link_curve_values(const CurveRow& row);

/// The curve as CSV (10 significant digits, no "-0"), with a first S_r column if asked.
std::string curve_csv(const std::vector<CurveRow>& rows, bool with_saturation);

}  // namespace satdem::model
