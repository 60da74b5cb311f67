// The campaign's quasi-static check (docs/CALIBRATION.md, "Rates"): a run of a test type at its
// rate against the same run at half the rate, value by value, from their history.csv and
// summary.json. A value is converged when halving the rate moves it by less than kRateTolerance.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace satdem {

/// Halving the rate may move a judged value by at most this (relative).
inline constexpr double kRateTolerance = 0.01;
/// A curve whose stress stays within 1 % of its peak over a strain range wider than this fraction
/// of the strain at the peak has a plateau, not a peak: its peak strain is not judged.
inline constexpr double kFlatTop = 0.2;

struct RateCheckRow {
  std::string quantity;  ///< e.g. "f_t [MPa]"
  double at_rate = 0;    ///< at the campaign's rate
  double at_half = 0;    ///< at half of it
  double change =
      0;  ///< at_half / at_rate - 1 (for the curve: the largest gap over the peak value)
  bool judged = true;  ///< false: shown for information (an ill-conditioned value, e.g. the argmax
                       ///< of a flat top)
  bool pass = false;
  std::string note;
};

struct RateCheck {
  std::string test;                ///< the test type (uniaxial_tension, ..., triaxial)
  std::string run, half_run;       ///< the two runs' folder names
  double rate = 0, half_rate = 0;  ///< their strain rates [1/s]
  std::vector<RateCheckRow> rows;
  bool pass = false;  ///< every judged row passes
};

/// Compares the runs in `dir` and `half_dir` (their history.csv and summary.json). Missing files
/// or columns give rows without values (pass false); never throws for a missing run.
RateCheck rate_check(const std::string& test_type, const std::filesystem::path& dir,
                     const std::filesystem::path& half_dir);

/// The strain at which a rising curve first reaches `fraction` of its largest value (linear
/// between rows), and the strain at the largest value; x and y compression positive.
double strain_at_fraction_of_peak(const std::vector<double>& x, const std::vector<double>& y,
                                  double fraction);
double strain_at_peak(const std::vector<double>& x, const std::vector<double>& y);

/// The largest |y_a(x) - y_b(x)| over the points of curve a up to its peak (x ascending there),
/// with y_b interpolated linearly at a's x, over the largest |y_a|.
double curve_gap(const std::vector<double>& xa, const std::vector<double>& ya,
                 const std::vector<double>& xb, const std::vector<double>& yb);

}  // namespace satdem
