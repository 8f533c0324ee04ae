#include "rest_to_rest_profile.h"

#include <algorithm>
#include <cmath>

namespace sati::planning::internal {

RestToRestProfile::RestToRestProfile(double length, double speed, double accel)
    : length_(std::max(0.0, length)), v_(speed), a_(accel) {
  if (length_ * a_ >= v_ * v_) {
    t_accel_ = v_ / a_;
    t_cruise_ = (length_ - v_ * v_ / a_) / v_;
  } else {
    v_ = std::sqrt(length_ * a_);
    t_accel_ = v_ / a_;
  }
}

double RestToRestProfile::ArcAt(double t) const {
  const double s_accel = 0.5 * a_ * t_accel_ * t_accel_;
  if (t <= 0) return 0.0;
  if (t <= t_accel_) return 0.5 * a_ * t * t;
  if (t <= t_accel_ + t_cruise_) return s_accel + v_ * (t - t_accel_);
  const double r = std::max(0.0, duration() - t);
  return std::max(0.0, length_ - 0.5 * a_ * r * r);
}

double RestToRestProfile::TimeAt(double s) const {
  const double s_accel = 0.5 * a_ * t_accel_ * t_accel_;
  s = std::clamp(s, 0.0, length_);
  if (s <= s_accel) return std::sqrt(2 * s / a_);
  if (s <= length_ - s_accel) return t_accel_ + (s - s_accel) / v_;
  return std::max(0.0, duration() - std::sqrt(2 * std::max(0.0, length_ - s) / a_));
}

}  // namespace sati::planning::internal
