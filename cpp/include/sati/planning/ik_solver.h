#pragma once
/// \file
/// Inverse kinematics for one planning group: damped least squares (Levenberg-Marquardt
/// style) on the group's chain, with joint limits, random restarts, collision rejection and
/// a time limit.

#include <Eigen/Geometry>
#include <memory>
#include <random>

#include "sati/planning/collision_checker.h"
#include "sati/planning/robot_model.h"
#include "sati/planning/status.h"

namespace sati::planning {

struct IkParams {
  /// Converged when the tool position is within this distance of the target, m. The
  /// protocol promises <= 1 mm; the solver aims ten times tighter.
  double position_tolerance = 1e-4;
  /// Converged when the orientation is within this angle of the target, rad (0.057 deg; the
  /// protocol promises <= 0.5 deg).
  double orientation_tolerance = 1e-3;
  /// Iterations per attempt before a random restart.
  int max_iterations = 80;
  /// Damping lambda of the least-squares step (m and rad mixed; larger = slower but steadier).
  double damping = 1e-2;
  /// Largest change of one joint per iteration, rad or m.
  double max_step = 0.4;
  /// Wall-clock limit over all attempts, s.
  double timeout = 0.05;
  /// Attempts (the seed, then random restarts) before giving up, whatever the time.
  int max_attempts = 500;
  /// Reject solutions that collide (needs a checker).
  bool check_collision = true;
  /// Start with a random state instead of the seed (used to collect distinct solutions).
  bool random_start = false;
};

struct IkResult {
  Status status;
  Eigen::VectorXd state;           ///< the full state; the group's variables are solved
  double position_error = 0.0;     ///< m, of the returned state
  double orientation_error = 0.0;  ///< rad, of the returned state
  int attempts = 0;
  int collisions = 0;  ///< converged attempts rejected for collisions
  double seconds = 0.0;
};

/// The chain from a group's base to a tool link.
struct IkChain {
  std::vector<int> joints;   ///< every joint from base to tool, in order
  std::vector<int> columns;  ///< per joint: index into the group's variables, or -1
  int first_joint = -1;      ///< the first moving joint (the "shoulder")
  double reach = 0.0;        ///< upper bound on the distance from the shoulder to the tool, m
};

class IkSolver {
 public:
  /// \param[in] seed seeds the random restarts (reproducible results).
  explicit IkSolver(std::shared_ptr<const RobotModel> model, unsigned seed = 7);

  /// Restarts the random restarts' sequence from seed (a repeatable query).
  void Seed(unsigned seed) { rng_.seed(seed); }

  /// The chain of group up to tool_link.
  /// \throws std::invalid_argument if tool_link is not below the group's base, or the group
  ///   has no chain.
  IkChain Chain(const Group& group, int tool_link) const;

  /// Solves for the group's variables so that tool_link reaches target.
  /// \param[in] start the full state: the seed of the first attempt, and the value of every
  ///   variable outside the group.
  /// \param[in] target desired pose of tool_link in the world (root link) frame.
  /// \param[in] checker rejects colliding solutions when given and params.check_collision.
  /// \returns kOk; kUnreachable (farther than the chain's reach, or no attempt converged) with a
  ///   message naming the distance and the reach; kGoalInCollision (every converged attempt
  ///   collided).
  /// \throws std::invalid_argument on a chain error (see Chain).
  IkResult Solve(const Eigen::VectorXd& start, const Group& group, int tool_link,
                 const Eigen::Isometry3d& target, const IkParams& params,
                 const CollisionChecker* checker);

  /// Position and orientation error of the tool at q, m and rad.
  std::pair<double, double> PoseError(const Eigen::VectorXd& q, int tool_link,
                                      const Eigen::Isometry3d& target) const;

 private:
  bool Descend(const IkChain& chain, const Group& group, const Eigen::Isometry3d& base,
               const Eigen::Isometry3d& target, const IkParams& params, Eigen::VectorXd& q) const;
  void RandomizeGroup(const Group& group, Eigen::VectorXd& q);

  std::shared_ptr<const RobotModel> model_;
  std::mt19937 rng_;
};

/// Rotation vector (axis * angle, rad) taking orientation `from` to `to`, in the world frame.
Eigen::Vector3d RotationError(const Eigen::Matrix3d& from, const Eigen::Matrix3d& to);

}  // namespace sati::planning
