#include "sati/planning/cartesian_path.h"

#include <algorithm>
#include <chrono>
#include <cmath>

namespace sati::planning {

namespace {

/* A pose on the segment a -> b at f in [0, 1]. */
Eigen::Isometry3d Blend(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double f) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.translation() = (1 - f) * a.translation() + f * b.translation();
  out.linear() =
      Eigen::Quaterniond(a.linear()).slerp(f, Eigen::Quaterniond(b.linear())).toRotationMatrix();
  return out;
}

double DistanceToSegment(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                         const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double f = len2 < 1e-18 ? 0.0 : std::clamp((p - a).dot(ab) / len2, 0.0, 1.0);
  return (p - (a + f * ab)).norm();
}

/* Distance from p to the nearest of the tool's straight lines. */
double DistanceToLines(const Eigen::Vector3d& p,
                       const std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>>& lines) {
  double best = lines.empty() ? 0.0 : 1e300;
  for (const auto& [a, b] : lines) best = std::min(best, DistanceToSegment(p, a, b));
  return best;
}

/* The poses of every interpolation step, and for each the index of its straight segment. */
void Interpolate(const Eigen::Isometry3d& from, const std::vector<Eigen::Isometry3d>& waypoints,
                 const CartesianParams& p, std::vector<Eigen::Isometry3d>& poses,
                 std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>>& lines) {
  Eigen::Isometry3d a = from;
  for (const auto& b : waypoints) {
    const double d = (b.translation() - a.translation()).norm();
    const double r = Eigen::AngleAxisd(b.linear() * a.linear().transpose()).angle();
    const int n =
        std::max(1, static_cast<int>(std::ceil(std::max(d / p.max_step, r / p.max_rotation_step))));
    for (int i = 1; i <= n; ++i) {
      poses.push_back(Blend(a, b, static_cast<double>(i) / n));
      lines.emplace_back(a.translation(), b.translation());
    }
    a = b;
  }
}

/* MoveIt's relative jump test: the index of the first step longer than threshold times the
   mean step, or path.size() when none. */
std::size_t FirstJump(const std::vector<Eigen::VectorXd>& path, double threshold) {
  if (threshold <= 0 || path.size() < 3) return path.size();
  std::vector<double> steps;
  for (std::size_t k = 1; k < path.size(); ++k) steps.push_back((path[k] - path[k - 1]).norm());
  double mean = 0;
  for (double s : steps) mean += s / steps.size();
  for (std::size_t k = 0; k < steps.size(); ++k) {
    if (steps[k] > threshold * mean) return k + 1;
  }
  return path.size();
}

}  // namespace

CartesianResult ComputeCartesianPath(const RobotModel& model, const CollisionChecker& checker,
                                     IkSolver& ik, const Eigen::VectorXd& start, const Group& group,
                                     int tool_link, const std::vector<Eigen::Isometry3d>& waypoints,
                                     const CartesianParams& params) {
  const auto t0 = std::chrono::steady_clock::now();
  CartesianResult result;
  auto finish = [&] {
    result.planning_time =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return result;
  };
  if (waypoints.empty()) {
    result.status = {StatusCode::kInvalidArgument, "plan_cartesian needs at least one waypoint"};
    return finish();
  }
  const Eigen::VectorXd base = model.Clamp(start);
  if (params.avoid_collisions && checker.InCollision(base, &group)) {
    result.status = {StatusCode::kStartInCollision, "the start state is in collision"};
    return finish();
  }
  std::vector<Eigen::Isometry3d> poses;
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> lines;
  Interpolate(model.LinkPose(base, tool_link), waypoints, params, poses, lines);
  IkParams ik_params;
  ik_params.max_attempts = 1;
  ik_params.max_iterations = 60;
  ik_params.check_collision = false;  // checked below, with the motion
  Eigen::VectorXd q = base;
  result.path.push_back(GroupValues(q, group));
  std::vector<std::size_t> line_of = {0};
  for (std::size_t k = 0; k < poses.size(); ++k) {
    const IkResult r = ik.Solve(q, group, tool_link, poses[k], ik_params, nullptr);
    if (!r.status.ok()) break;
    const Eigen::VectorXd v = GroupValues(r.state, group);
    if (params.max_joint_jump > 0 &&
        (v - result.path.back()).cwiseAbs().maxCoeff() > params.max_joint_jump) {
      break;
    }
    if (params.avoid_collisions &&
        MotionInCollision(checker, group, q, result.path.back(), v, params.motion_resolution)) {
      break;
    }
    q = r.state;
    result.path.push_back(v);
    line_of.push_back(k);
  }
  result.path.resize(FirstJump(result.path, params.jump_threshold));
  result.fraction = static_cast<double>(result.path.size() - 1) / poses.size();
  for (std::size_t k = 1; k < result.path.size(); ++k) {
    const auto& [a, b] = lines[line_of[k]];
    for (double f : {0.5, 1.0}) {
      const Eigen::VectorXd mid = result.path[k - 1] + f * (result.path[k] - result.path[k - 1]);
      const Eigen::Vector3d p =
          model.LinkPose(WithGroup(base, group, mid), tool_link).translation();
      result.max_deviation = std::max(result.max_deviation, DistanceToSegment(p, a, b));
    }
  }
  MotionCheck blend_free;  // blends are checked like the steps, when the steps are
  if (params.avoid_collisions) {
    blend_free = BlendMotionCheck(checker, group, base, params.motion_resolution);
  }
  result.trajectory = TimeParametrize(result.path, VelocityLimits(model, group), params.time, blend_free);
  result.trajectory.variables = group.variables;
  lines.erase(std::unique(lines.begin(), lines.end()), lines.end());
  for (const auto& q : result.trajectory.positions) {
    const Eigen::Vector3d p = model.LinkPose(WithGroup(base, group, q), tool_link).translation();
    result.max_deviation = std::max(result.max_deviation, DistanceToLines(p, lines));
  }
  return finish();
}

}  // namespace sati::planning
