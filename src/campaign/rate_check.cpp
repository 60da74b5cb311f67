#include "campaign/rate_check.hpp"
#include "campaign/json_read.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/error.hpp"
#include "run/history.hpp"

namespace satdem {

namespace fs = std::filesystem;

namespace {

std::size_t argmax(const std::vector<double>& y) {
  return y.empty() ? 0 : static_cast<std::size_t>(std::max_element(y.begin(), y.end()) - y.begin());
}

/// y(x) on the rising part of a curve (up to its peak), linear between rows; NaN outside.
double interpolate_rising(const std::vector<double>& x, const std::vector<double>& y, double at) {
  const std::size_t end = argmax(y) + 1;
  for (std::size_t i = 1; i < end && i < x.size(); ++i) {
    if ((x[i - 1] <= at && at <= x[i]) && x[i] > x[i - 1])
      return y[i - 1] + (y[i] - y[i - 1]) * (at - x[i - 1]) / (x[i] - x[i - 1]);
  }
  return std::nan("");
}

/// The first x where y crosses `level` upwards, linear between rows; NaN if never. (With the
/// arguments swapped: the y where x first crosses a level.)
double first_crossing(const std::vector<double>& x, const std::vector<double>& y, double level) {
  for (std::size_t i = 1; i < y.size() && i < x.size(); ++i)
    if (y[i - 1] < level && y[i] >= level)
      return x[i - 1] + (x[i] - x[i - 1]) * (level - y[i - 1]) / (y[i] - y[i - 1]);
  return std::nan("");
}

struct RunData {
  nlohmann::json summary;
  std::vector<double> x, y;  ///< the curve the test is judged on (compression positive)
  double rate = std::nan("");
};

RunData read_run(const std::string& test, const fs::path& dir) {
  RunData r;
  try {
    std::ifstream in(dir / "summary.json");
    if (in) r.summary = nlohmann::json::parse(in, nullptr, false);
    if (r.summary.is_discarded()) r.summary = nlohmann::json();
    const History t = History::read_csv(dir / "history.csv");
    if (test == "uniaxial_tension" || test == "uniaxial_compression") {
      const double sign = test == "uniaxial_tension" ? -1.0 : 1.0;
      r.x = t.numbers("axial_strain");
      r.y = t.numbers("stress_z_MPa");
      for (auto& v : r.x) v *= sign;
      for (auto& v : r.y) v *= sign;
    } else if (test == "triaxial") {
      const auto& phase = t.texts("phase");
      const auto &e = t.numbers("deviatoric_axial_strain"), &q = t.numbers("deviatoric_stress_MPa");
      for (std::size_t i = 0; i < phase.size(); ++i)
        if (phase[i] == "deviatoric") r.x.push_back(e[i]), r.y.push_back(q[i]);
    } else {
      r.x = t.numbers("mean_stress_MPa");
      r.y = t.numbers("volumetric_strain");
    }
  } catch (const InputError&) {
    r.x.clear();
    r.y.clear();
  }
  return r;
}

/// The last x where y is at or above `fraction` of its largest value; NaN for an empty curve.
double last_strain_above(const std::vector<double>& x, const std::vector<double>& y,
                         double fraction) {
  if (y.empty()) return std::nan("");
  const double level = fraction * y[argmax(y)];
  for (std::size_t i = y.size(); i-- > 0;)
    if (y[i] >= level) return x[i];
  return std::nan("");
}

}  // namespace

double strain_at_fraction_of_peak(const std::vector<double>& x, const std::vector<double>& y,
                                  double fraction) {
  if (y.empty()) return std::nan("");
  return first_crossing(x, y, fraction * y[argmax(y)]);
}

double strain_at_peak(const std::vector<double>& x, const std::vector<double>& y) {
  return y.empty() || x.size() != y.size() ? std::nan("") : x[argmax(y)];
}

double curve_gap(const std::vector<double>& xa, const std::vector<double>& ya,
                 const std::vector<double>& xb, const std::vector<double>& yb) {
  if (ya.empty() || yb.empty()) return std::nan("");
  const std::size_t end = argmax(ya) + 1;
  const double scale = std::abs(ya[end - 1]);
  if (!(scale > 0)) return std::nan("");
  double gap = 0;
  std::size_t compared = 0;
  for (std::size_t i = 0; i < end && i < xa.size(); ++i) {
    const double yb_at = interpolate_rising(xb, yb, xa[i]);
    if (!std::isfinite(yb_at)) continue;
    gap = std::max(gap, std::abs(ya[i] - yb_at));
    ++compared;
  }
  return compared ? gap / scale : std::nan("");
}

RateCheck rate_check(const std::string& test, const fs::path& dir, const fs::path& half_dir) {
  RateCheck c;
  c.test = test;
  c.run = dir.filename().string();
  c.half_run = half_dir.filename().string();
  const RunData a = read_run(test, dir), b = read_run(test, half_dir);
  auto add = [&](std::string quantity, double va, double vb, bool judged, std::string note = {}) {
    RateCheckRow row;
    row.quantity = std::move(quantity);
    row.at_rate = va;
    row.at_half = vb;
    row.change = vb / va - 1;
    row.judged = judged;
    row.pass = std::isfinite(row.change) && std::abs(row.change) < kRateTolerance;
    row.note = std::move(note);
    c.rows.push_back(row);
  };
  auto from_summary = [&](const char* key, std::string quantity) {
    add(std::move(quantity), json_number(a.summary, key), json_number(b.summary, key), true);
  };
  const bool strain_driven =
      test == "uniaxial_tension" || test == "uniaxial_compression" || test == "triaxial";
  if (test == "uniaxial_tension") from_summary("tensile_strength_MPa", "f_t [MPa]");
  if (test == "uniaxial_compression") {
    from_summary("young_modulus_GPa", "E [GPa] (fit over 5-40 % of the peak)");
    from_summary("poisson_ratio", "nu");
    from_summary("compressive_strength_MPa", "f_c [MPa]");
  }
  if (test == "triaxial")
    from_summary("peak_deviatoric_stress_MPa", "peak deviatoric stress [MPa]");
  if (strain_driven) {
    // The strain at the peak is well defined only where the curve has a peak: where the stress
    // stays within 1 % of its largest value over a strain range wider than kFlatTop of the strain
    // at the peak, the top is a plateau, any strain along it is the peak's within noise, and the
    // curve's gap (below) judges its shape instead.
    const double first99 = strain_at_fraction_of_peak(a.x, a.y, 0.99),
                 last99 = last_strain_above(a.x, a.y, 0.99);
    const double at = strain_at_peak(a.x, a.y);
    const bool flat = !(last99 - first99 <= kFlatTop * at);
    const std::string top = fmt::format(
        "the stress is within 1 % of its peak from a strain of {:.4g} to {:.4g}{}", first99, last99,
        flat ? ": a plateau, the shape is judged by the curve's gap" : "");
    add("strain where the curve first reaches 99 % of its peak", first99,
        strain_at_fraction_of_peak(b.x, b.y, 0.99), !flat, top);
    // the argmax moves along the top with any noise: shown, not judged
    add("strain at the peak (largest stress)", at, strain_at_peak(b.x, b.y), false, top);
  } else {
    for (double p : {300.0, 600.0})
      add(fmt::format("volumetric strain at a mean stress of {:g} MPa", p),
          first_crossing(a.y, a.x, p), first_crossing(b.y, b.x, p), true);
  }
  RateCheckRow gap;
  gap.quantity = strain_driven ? "curve: largest stress gap up to the peak, over the peak"
                               : "curve: largest volumetric-strain gap, over the largest";
  gap.at_rate = 0;
  gap.at_half = 0;
  gap.change = curve_gap(a.x, a.y, b.x, b.y);
  gap.pass = std::isfinite(gap.change) && gap.change < kRateTolerance;
  c.rows.push_back(gap);
  c.rate = json_number(a.summary, "strain_rate_per_s");
  c.half_rate = json_number(b.summary, "strain_rate_per_s");
  c.pass = !c.rows.empty();
  for (const auto& r : c.rows)
    if (r.judged && !r.pass) c.pass = false;
  return c;
}

}  // namespace satdem
