#pragma once
/* internal: the time-optimal speed along one straight segment from rest to rest under a
   speed and an acceleration bound on its arc length: accelerate, cruise, decelerate (a
   trapezoid, or a triangle when the segment is too short to reach the speed). */

namespace sati::planning::internal {

class RestToRestProfile {
 public:
  /* \param length arc length, rad (>= 0). \param speed, accel bounds along it (> 0). */
  RestToRestProfile(double length, double speed, double accel);

  double duration() const { return 2 * t_accel_ + t_cruise_; }
  /* Arc length at time t in [0, duration] (clamped). */
  double ArcAt(double t) const;
  /* Time at arc length s in [0, length] (clamped). */
  double TimeAt(double s) const;

 private:
  double length_, v_, a_, t_accel_ = 0.0, t_cruise_ = 0.0;
};

}  // namespace sati::planning::internal
