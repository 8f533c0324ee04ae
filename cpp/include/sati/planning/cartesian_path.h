#pragma once
/// \file
/// Straight-line tool paths through Cartesian waypoints, like MoveIt's computeCartesianPath.

#include <Eigen/Geometry>
#include <vector>

#include "sati/planning/collision_checker.h"
#include "sati/planning/ik_solver.h"
#include "sati/planning/robot_model.h"
#include "sati/planning/status.h"
#include "sati/planning/trajectory.h"

namespace sati::planning {

struct CartesianParams {
  /// Largest tool translation between consecutive IK waypoints, m.
  double max_step = 0.01;
  /// Largest tool rotation between consecutive IK waypoints, rad.
  double max_rotation_step = 0.05;
  /// MoveIt's relative jump threshold: the path is cut before the first step whose joint-space
  /// distance exceeds jump_threshold times the mean step; 0 disables it.
  double jump_threshold = 0.0;
  /// Absolute limit on any one joint's change between consecutive waypoints, rad; 0 disables.
  double max_joint_jump = 0.5;
  /// Check every waypoint and the motion between them for collisions.
  bool avoid_collisions = true;
  /// Collision-check resolution of the motion between waypoints, rad (joint-space distance).
  double motion_resolution = 0.02;
  /// Timing. The tool must follow its lines, so corners get blends of at most 1 mrad of
  /// joint-space deviation (about a millimetre at the tool): the dense steps of a line are
  /// passed at speed, a corner between waypoints is taken almost at rest.
  TimeParams time = CartesianTiming();

  static TimeParams CartesianTiming() {
    TimeParams t;
    t.max_deviation = 1e-3;
    return t;
  }
};

struct CartesianResult {
  /// kOk even when only part of the path was achieved (see fraction); kStartInCollision when
  /// the start collides; kInvalidArgument when there is no waypoint.
  Status status;
  /// Share of the interpolated steps achieved, in [0, 1].
  double fraction = 0.0;
  Trajectory trajectory;              ///< the group's variables
  std::vector<Eigen::VectorXd> path;  ///< the IK waypoints (group variables)
  /// Largest distance of the tool from the straight line, checked at the IK waypoints and
  /// midway between them, and at the trajectory's waypoints (blends included), m.
  double max_deviation = 0.0;
  double planning_time = 0.0;  ///< s
};

/// Moves tool_link from its pose at start through every waypoint along straight lines
/// (position linear, orientation slerp), solving IK step by step seeded from the previous step,
/// and stops at the first step that has no IK solution, jumps, or collides.
/// \param[in] start full state.
/// \param[in] waypoints tool poses in the world frame.
CartesianResult ComputeCartesianPath(const RobotModel& model, const CollisionChecker& checker,
                                     IkSolver& ik, const Eigen::VectorXd& start, const Group& group,
                                     int tool_link, const std::vector<Eigen::Isometry3d>& waypoints,
                                     const CartesianParams& params);

}  // namespace sati::planning
