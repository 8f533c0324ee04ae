#pragma once
/// \file
/// Collision-free joint trajectories for one group: OMPL RRTConnect over the group's
/// variables with FCL validity checks, shortcutting, then time parametrization.

#include <Eigen/Geometry>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sati/planning/collision_checker.h"
#include "sati/planning/ik_solver.h"
#include "sati/planning/robot_model.h"
#include "sati/planning/status.h"
#include "sati/planning/trajectory.h"

namespace sati::planning {

struct PlannerParams {
  /// Wall-clock limit for the whole query (IK for pose goals included), s.
  double timeout = 1.0;
  /// Motions are collision-checked at states at most this far apart (joint-space Euclidean
  /// distance over the group's variables), rad. 0.02 rad moves a Panda fingertip by <= ~3 cm
  /// (arm stretched, all joints moving), typically < 1 cm; the scene padding (default 1 cm per
  /// side) covers the gap in between, and the pybullet judge of the tests confirms it.
  double motion_resolution = 0.02;
  /// RRTConnect's maximum extension per step, rad (joint-space distance); 0 = OMPL's default
  /// (a fifth of the space's diameter).
  double range = 1.5;
  /// Try the straight joint-space motion to each goal before running RRTConnect.
  bool try_direct = true;
  /// Shortcut and drop redundant vertices of the RRTConnect path.
  bool simplify = true;
  /// Pose goals: distinct collision-free IK solutions collected as goal states.
  int goal_candidates = 4;
  /// Pose goals: share of timeout spent on collecting IK candidates (at least one is sought).
  double ik_time_fraction = 0.3;
  /// Pose goals: IK time limit for each candidate after the first, s (the first uses ik.timeout).
  double extra_candidate_timeout = 0.005;
  IkParams ik;
  TimeParams time;
};

/// A goal for the group's tool link: reach pose, optionally rotated about the tool's z axis by
/// any of yaw_offsets (symmetric grasps). An empty yaw_offsets means {0}.
struct PoseGoal {
  int link = -1;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  ///< in the world (root) frame
  std::vector<double> yaw_offsets;                         ///< rad
};

struct PlanRequest {
  const Group* group = nullptr;
  Eigen::VectorXd start;                      ///< full state
  std::optional<Eigen::VectorXd> joint_goal;  ///< the group's variables
  std::optional<PoseGoal> pose_goal;          ///< used when joint_goal is empty
};

struct PlanResult {
  Status status;
  Trajectory trajectory;              ///< the group's variables, timed
  std::vector<Eigen::VectorXd> path;  ///< the geometric path (group variables), vertices only
  Eigen::VectorXd goal_state;         ///< full state at the end
  double planning_time = 0.0;         ///< s, whole query
  double path_length = 0.0;           ///< rad, joint-space length of path
  int goal_candidates = 0;            ///< goal states offered to the planner
  std::string method;                 ///< "direct" or "rrtconnect"
};

class MotionPlanner {
 public:
  /// \param[in] checker, ik must outlive the planner; the checker carries the scene.
  MotionPlanner(std::shared_ptr<const RobotModel> model, const CollisionChecker* checker,
                IkSolver* ik);
  ~MotionPlanner();

  /// Plans from request.start to the goal.
  /// \returns a status: kOk; kStartInCollision; kGoalInCollision; kUnreachable (pose goal no
  ///   arm configuration reaches); kTimeout; kInvalidArgument (goal outside the limits, wrong
  ///   sizes, no goal).
  PlanResult Plan(const PlanRequest& request, const PlannerParams& params);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sati::planning
