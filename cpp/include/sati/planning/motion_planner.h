#pragma once
/// \file
/// Collision-free joint trajectories for one group: OMPL RRTConnect over the group's
/// variables with FCL validity checks, shortcutting, then time parametrization.

#include <Eigen/Geometry>
#include <cstdint>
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
  /// Motions are first checked at states at most this far apart (joint-space Euclidean
  /// distance over the group's variables), rad, which rejects most colliding motions quickly;
  /// a motion that passes is then certified free in between under the exact shapes
  /// (CollisionChecker::MotionCollides), so the resolution affects speed, not correctness.
  double motion_resolution = 0.12;
  /// Seeds the planner's sampler, the simplifier and the IK restarts: the same query with the
  /// same seed gives the same path (unless the time limit cuts the search short).
  unsigned seed = 1;
  /// Steer the search by the scene's clearance (its padding) when the start and every goal
  /// keep it; otherwise, or when that search fails within clearance_checks motion checks (or
  /// half the time left), plan with the exact shapes only. A state free under the exact shapes
  /// is never refused for lack of clearance.
  bool use_clearance = true;
  /// Motion checks the search with clearance may use. The clearance narrows every passage, so
  /// where the search needs many checks the exact shapes are tried early: on MotionBenchMaker
  /// (700 problems) 500 kept the clearance on 530 paths (628 without a limit) and cut the p95
  /// planning time from 73 to 41 ms (docs/planning.md).
  std::uint64_t clearance_checks = 500;
  /// RRTConnect's maximum extension per step, rad (joint-space distance); 0 = OMPL's default
  /// (a fifth of the space's diameter).
  double range = 0.7;
  /// Try the straight joint-space motion to each goal before running RRTConnect.
  bool try_direct = true;
  /// Shortcut and drop redundant vertices of the RRTConnect path.
  bool simplify = true;
  /// The simplifier may check this multiple of the motions the search checked (at least 50,
  /// and never past the timeout): shortcut motions run along obstacles, where their
  /// certification is costliest, so an unbounded simplifier took three quarters of a query on
  /// MBM. Counted in motions, not time, so that a seed repeats the path.
  double simplify_effort = 1.0;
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
  /// True when the returned path keeps the scene's clearance at its checked states.
  bool clearance_applied = false;
  /// Edges of the search's path that passed their checked states but not the certification
  /// (they slipped past an obstacle in between), each replaced by two through a middle state.
  int mended_edges = 0;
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
