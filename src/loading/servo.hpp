// A small proportional-integral servo: turns a stress error into a wall velocity. It knows
// nothing of walls or particles and is tested on a spring and a mass (tests/engine/test_servo).
#pragma once

#include <algorithm>
#include <cmath>

namespace satdem {

class ServoController {
 public:
  /// gain: velocity per unit stress error [m/s/Pa]; integral_time: PI time constant [s]
  /// (<= 0: proportional only); max_speed: saturation of the output [m/s].
  ServoController(double gain = 0, double integral_time = 0, double max_speed = 1)
      : gain_(gain), integral_time_(integral_time), max_speed_(max_speed) {}

  /// error = measured compressive stress - target [Pa]; positive error: the wall must back off.
  /// Returns the velocity with which the wall moves outward [m/s].
  double update(double error, double dt) {
    double integral_term = 0;
    if (integral_time_ > 0) {
      integral_ += error * dt;
      integral_term = integral_ / integral_time_;
    }
    double v = gain_ * (error + integral_term);
    if (std::abs(v) > max_speed_) {
      v = std::copysign(max_speed_, v);
      if (integral_time_ > 0)
        integral_ -= error * dt;  // anti wind-up: no integration while saturated
    }
    return v;
  }

  void reset() { integral_ = 0; }
  double integral() const { return integral_; }
  void set_integral(double i) { integral_ = i; }
  double gain() const { return gain_; }
  double integral_time() const { return integral_time_; }
  double max_speed() const { return max_speed_; }

 private:
  double gain_;
  double integral_time_;
  double max_speed_;
  double integral_ = 0;
};

}  // namespace satdem
