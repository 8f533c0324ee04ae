#pragma once
/// \file
/// A timed joint trajectory and the time parametrization of a geometric path.

#include <Eigen/Core>
#include <vector>

namespace sati::planning {

/// Waypoints of a group's variables with timestamps. Consecutive waypoints are joined by
/// straight joint-space segments, so linear interpolation reproduces the checked path.
struct Trajectory {
  std::vector<int> variables;              ///< RobotModel variable index of each column
  std::vector<Eigen::VectorXd> positions;  ///< rad or m, one vector per waypoint
  std::vector<double> times;               ///< s from the start, increasing, times[0] = 0

  double duration() const { return times.empty() ? 0.0 : times.back(); }
};

struct TimeParams {
  /// Fraction of the URDF velocity limits used, (0, 1].
  double velocity_scaling = 1.0;
  /// Acceleration limit of every joint, rad/s^2 (or m/s^2); the URDF has none. The Panda's
  /// datasheet allows 7.5-20 rad/s^2; 3 keeps motions gentle.
  double max_acceleration = 3.0;
  /// The trajectory stops at a vertex whose direction change exceeds this angle, rad; gentler
  /// vertices (a dense Cartesian path) are passed at speed.
  double corner_angle = 0.05;
  /// Spacing of the time samples added between vertices, s. Every vertex is kept as well.
  double sample_dt = 0.05;
};

/// Times a piecewise-linear joint path: the path is split at sharp corners into runs; each run
/// gets a trapezoidal speed profile (accelerate, cruise, decelerate, at rest at both ends) along
/// its arc length, with the speed and acceleration bounds the tightest over the run's
/// segments, so no joint exceeds its velocity or acceleration limit on any segment.
/// \param[in] path waypoints (at least one), each of the same size as max_velocity.
/// \param[in] max_velocity per-joint limit, rad/s, > 0.
/// \throws std::invalid_argument on an empty path, mismatched sizes or non-positive limits.
Trajectory TimeParametrize(const std::vector<Eigen::VectorXd>& path,
                           const Eigen::VectorXd& max_velocity, const TimeParams& params);

/// Position at time t (clamped to the trajectory's span), linear between waypoints.
Eigen::VectorXd Interpolate(const Trajectory& trajectory, double t);

/// Sum of joint-space segment lengths of a path, rad.
double PathLength(const std::vector<Eigen::VectorXd>& path);

}  // namespace sati::planning
