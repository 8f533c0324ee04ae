#pragma once
/* internal: the time-optimal speed along a blended path under per-joint velocity and
   acceleration limits, from rest to rest, by phase-plane integration (Kunz and Stilman 2012):
   integrate forward at the largest path acceleration until the limit curve is hit, find the
   next switching point on the limit curve, integrate backward from it at the smallest
   acceleration until the forward curve is met, and repeat; finally integrate backward from
   the path's end at rest. */

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "blended_path.h"

namespace sati::planning::internal {

/* One integration step in the phase plane: arc length s, path speed v = ds/dt, time t. */
struct PhaseStep {
  double s = 0.0, v = 0.0, t = 0.0;
};

class TimeOptimalProfile {
 public:
  /* \param max_velocity, max_acceleration per joint, > 0.
     \param step integration time step, s (1 ms keeps the limits within 0.1 %).
     \returns nullopt when the integration fails (a backward pass misses the forward curve,
       or the speed turns negative): the caller then stops at the corners instead. */
  static std::optional<TimeOptimalProfile> Compute(const BlendedPath& path,
                                                   const Eigen::VectorXd& max_velocity,
                                                   const Eigen::VectorXd& max_acceleration,
                                                   double step);

  double duration() const { return steps_.back().t; }
  /* Arc length at time t (clamped to [0, duration]), constant acceleration within a step. */
  double ArcAt(double t) const;
  /* Time at arc length s (clamped to [0, length]). */
  double TimeAt(double s) const;
  const std::vector<PhaseStep>& steps() const { return steps_; }

 private:
  explicit TimeOptimalProfile(std::vector<PhaseStep> steps) : steps_(std::move(steps)) {}
  std::vector<PhaseStep> steps_;
};

}  // namespace sati::planning::internal
