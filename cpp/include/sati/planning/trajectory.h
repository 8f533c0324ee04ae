#pragma once
/// \file
/// A timed joint trajectory and the time parametrization of a geometric path.

#include <Eigen/Core>
#include <functional>
#include <vector>

#include "sati/planning/robot_model.h"

namespace sati::planning {

/// Waypoints of a group's variables with timestamps. Consecutive waypoints are joined by
/// straight joint-space segments, and linear interpolation is the motion that was checked:
/// pieces of the path's own segments, plus chords of the blends at corners passed at speed
/// (each certified free by the caller's motion check, see TimeParametrize).
struct Trajectory {
  std::vector<int> variables;              ///< RobotModel variable index of each column
  std::vector<Eigen::VectorXd> positions;  ///< rad or m, one vector per waypoint
  std::vector<double> times;               ///< s from the start, increasing, times[0] = 0
  /// Largest deviation from the path allowed at any corner it blends, rad (joint-space
  /// distance); 0 when it blends none.
  double max_deviation = 0.0;
  /// Interior path vertices at which the trajectory comes to rest (a corner whose blend was
  /// not free even when shrunk, a reversal, or max_deviation 0).
  int stops = 0;

  double duration() const { return times.empty() ? 0.0 : times.back(); }
};

struct TimeParams {
  /// Fraction of the URDF velocity limits used, (0, 1].
  double velocity_scaling = 1.0;
  /// Acceleration limit of every joint, rad/s^2 (or m/s^2); the URDF has none. The Panda's
  /// datasheet allows 7.5-20 rad/s^2; 3 keeps motions gentle.
  double max_acceleration = 3.0;
  /// Per-joint acceleration limits in the path's joint order, each > 0; empty: every joint
  /// uses max_acceleration.
  Eigen::VectorXd joint_accelerations;
  /// Corners are passed at speed on circular blends that stay within this joint-space
  /// distance of the path, rad (Kunz and Stilman's maximum deviation); 0 stops at every
  /// corner. MoveIt's TOTG default is 0.1.
  double max_deviation = 0.1;
  /// Largest time between consecutive waypoints on the straight pieces, s; blends get the
  /// waypoints that keep their chords within a tenth of the deviation of the arc.
  double sample_dt = 0.05;
  /// Time step of the phase-plane integration, s.
  double integration_step = 1e-3;
};

/// True when the straight joint-space motion between two states of the path's joints is free
/// (e.g. the planner's certified motion check with the rest of the robot fixed). With
/// certify false a quick check suffices (sampled states only): its true is provisional, its
/// false final; the motions it passes are asked again with certify true, and only those (so
/// the check may skip its quick pass then).
using MotionCheck =
    std::function<bool(const Eigen::VectorXd& a, const Eigen::VectorXd& b, bool certify)>;

/// Times a piecewise-linear joint path time-optimally under per-joint velocity and
/// acceleration limits (Kunz and Stilman 2012, "TOTG"): each corner is replaced by a circular
/// blend within max_deviation of the path, and the speed along the blended path follows the
/// limit curves of the phase plane (integration forward and backward between switching
/// points), so the trajectory passes corners without stopping and starts and ends at rest.
/// A blend leaves the path: when motion_free is given, every chord of every blend must pass
/// it, and a blend that does not is shrunk (halved, four times) and finally dropped, which
/// makes the trajectory stop at that corner. Without motion_free the blends are not checked.
/// Should the integration fail on a stretch (numerically), that stretch stops at its corners.
/// \param[in] path waypoints (at least one), each of the same size as max_velocity.
/// \param[in] max_velocity per-joint limit, rad/s, > 0 (scaled by params.velocity_scaling).
/// \throws std::invalid_argument on an empty path, mismatched sizes, non-finite waypoints or
///   non-positive limits, naming the bad parameter.
Trajectory TimeParametrize(const std::vector<Eigen::VectorXd>& path,
                           const Eigen::VectorXd& max_velocity, const TimeParams& params,
                           const MotionCheck& motion_free = {});

/// The URDF velocity limits of the group's variables, rad/s (or m/s), in the group's order.
Eigen::VectorXd VelocityLimits(const RobotModel& model, const Group& group);

/// Position at time t (clamped to the trajectory's span), linear between waypoints.
Eigen::VectorXd Interpolate(const Trajectory& trajectory, double t);

/// Sum of joint-space segment lengths of a path, rad.
double PathLength(const std::vector<Eigen::VectorXd>& path);

}  // namespace sati::planning
