// An optional strain-rate dependence of the links' tensile strength for impact runs
// (material.tensile_dif; docs/MODEL.md, "Rate effect in tension"). The paper's law is rate
// independent; concrete's tensile strength rises with the strain rate, by a factor of about 1.6
// at 1 /s and 5 to 8 at 100 /s. The dynamic increase factor (DIF) here is Malvar and Ross's
// (1998) fit of the tensile test data, the CEB-FIP Model Code's form with its kink moved to
// 1 /s:
//   DIF = (rate / rate_s)^delta              for rate_s <= rate <= 1 /s,
//   DIF = beta (rate / rate_s)^(1/3)         above 1 /s,
//   rate_s = 1e-6 /s, delta = 1 / (1 + 8 f'_c / f'_co), f'_co = 10 MPa, log10 beta = 6 delta - 2,
// and 1 below rate_s. Pure, allocation free.
#pragma once

#include <algorithm>
#include <cmath>

namespace satdem::model {

struct TensileRateEffect {
  bool on = false;         ///< off: the printed, rate-independent law
  double delta = 0;        ///< Malvar and Ross's exponent below 1 /s
  double beta = 0;         ///< their factor above 1 /s
  double ref_rate = 1e-6;  ///< rate_s [1/s]
};

/// Malvar and Ross's DIF for a concrete of compressive strength f_c [MPa].
inline TensileRateEffect malvar_ross(double f_c_MPa) {
  TensileRateEffect r;
  r.on = true;
  r.delta = 1.0 / (1.0 + 8.0 * f_c_MPa / 10.0);
  r.beta = std::pow(10.0, 6.0 * r.delta - 2.0);
  return r;
}

/// The dynamic increase factor of the tensile strength at the strain rate `rate` [1/s] (the
/// opening rate of a link; closing or slower than rate_s: 1). Continuous at 1 /s, where both
/// forms give (1 / rate_s)^delta.
inline double tensile_dif(const TensileRateEffect& r, double rate) {
  if (!r.on || !(rate > r.ref_rate)) return 1.0;
  const double x = rate / r.ref_rate;
  return rate <= 1.0 ? std::pow(x, r.delta) : r.beta * std::cbrt(x);
}

}  // namespace satdem::model
