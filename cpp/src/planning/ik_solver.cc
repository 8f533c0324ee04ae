#include "sati/planning/ik_solver.h"

#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace sati::planning {

namespace {

double Elapsed(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::string Metres(double d) {
  std::ostringstream ss;
  ss.precision(2);
  ss << std::fixed << d << " m";
  return ss.str();
}

}  // namespace

Eigen::Vector3d RotationError(const Eigen::Matrix3d& from, const Eigen::Matrix3d& to) {
  const Eigen::AngleAxisd aa(to * from.transpose());
  return aa.axis() * aa.angle();
}

IkSolver::IkSolver(std::shared_ptr<const RobotModel> model, unsigned seed)
    : model_(std::move(model)), rng_(seed) {}

IkChain IkSolver::Chain(const Group& group, int tool_link) const {
  if (group.base_link < 0) {
    throw std::invalid_argument("group '" + group.name + "' has no base -> tip chain in the SRDF");
  }
  IkChain chain;
  std::vector<int> reversed;
  for (int link = tool_link; link != group.base_link;) {
    const int pj = model_->links().at(link).parent_joint;
    if (pj < 0) {
      throw std::invalid_argument(
          "link '" + model_->links()[tool_link].name + "' is not below the base '" +
          model_->links()[group.base_link].name + "' of group '" + group.name + "'");
    }
    reversed.push_back(pj);
    link = model_->links()[link].parent_link;
  }
  chain.joints.assign(reversed.rbegin(), reversed.rend());
  for (int j : chain.joints) {
    const int var = model_->joints()[j].variable;
    int column = -1;
    for (std::size_t c = 0; c < group.variables.size(); ++c) {
      if (group.variables[c] == var && var >= 0) column = static_cast<int>(c);
    }
    if (column >= 0 && chain.first_joint < 0) chain.first_joint = j;
    if (chain.first_joint >= 0 && j != chain.first_joint) {
      chain.reach += model_->joints()[j].origin.translation().norm();
    }
    chain.columns.push_back(column);
  }
  if (chain.first_joint < 0) {
    throw std::invalid_argument("group '" + group.name + "' has no moving joint above link '" +
                                model_->links()[tool_link].name + "'");
  }
  return chain;
}

bool IkSolver::Descend(const IkChain& chain, const Group& group, const Eigen::Isometry3d& base,
                       const Eigen::Isometry3d& target, const IkParams& params,
                       Eigen::VectorXd& q) const {
  const int n = static_cast<int>(group.variables.size());
  Eigen::Matrix<double, 6, Eigen::Dynamic> jac(6, n);
  std::vector<Eigen::Vector3d> axes(chain.joints.size()), origins(chain.joints.size());
  const double lambda2 = params.damping * params.damping;
  for (int it = 0; it < params.max_iterations; ++it) {
    Eigen::Isometry3d t = base;
    for (std::size_t k = 0; k < chain.joints.size(); ++k) {
      const Joint& j = model_->joints()[chain.joints[k]];
      const Eigen::Isometry3d frame = t * j.origin;
      axes[k] = frame.linear() * j.axis;
      origins[k] = frame.translation();
      const double value = j.variable >= 0 ? q[j.variable]
                           : j.mimic_variable >= 0
                               ? j.mimic_multiplier * q[j.mimic_variable] + j.mimic_offset
                               : 0.0;
      t = t * JointTransform(j, value);
    }
    Eigen::Matrix<double, 6, 1> err;
    err.head<3>() = target.translation() - t.translation();
    err.tail<3>() = RotationError(t.linear(), target.linear());
    if (err.head<3>().norm() < params.position_tolerance &&
        err.tail<3>().norm() < params.orientation_tolerance) {
      return true;
    }
    jac.setZero();
    for (std::size_t k = 0; k < chain.joints.size(); ++k) {
      const int c = chain.columns[k];
      if (c < 0) continue;
      if (model_->joints()[chain.joints[k]].type == JointType::kPrismatic) {
        jac.col(c).head<3>() = axes[k];
      } else {
        jac.col(c).head<3>() = axes[k].cross(t.translation() - origins[k]);
        jac.col(c).tail<3>() = axes[k];
      }
    }
    const Eigen::Matrix<double, 6, 6> a =
        jac * jac.transpose() + lambda2 * Eigen::Matrix<double, 6, 6>::Identity();
    Eigen::VectorXd dq = jac.transpose() * a.ldlt().solve(err);
    const double largest = dq.cwiseAbs().maxCoeff();
    if (largest > params.max_step) dq *= params.max_step / largest;
    for (int c = 0; c < n; ++c) {
      const int v = group.variables[c];
      const auto& var = model_->variables()[v];
      q[v] = std::clamp(q[v] + dq[c], var.lower, var.upper);
    }
  }
  return false;
}

void IkSolver::RandomizeGroup(const Group& group, Eigen::VectorXd& q) {
  for (int v : group.variables) {
    const auto& var = model_->variables()[v];
    q[v] = std::uniform_real_distribution<double>(var.lower, var.upper)(rng_);
  }
}

std::pair<double, double> IkSolver::PoseError(const Eigen::VectorXd& q, int tool_link,
                                              const Eigen::Isometry3d& target) const {
  const Eigen::Isometry3d t = model_->LinkPose(q, tool_link);
  return {(target.translation() - t.translation()).norm(),
          RotationError(t.linear(), target.linear()).norm()};
}

IkResult IkSolver::Solve(const Eigen::VectorXd& start, const Group& group, int tool_link,
                         const Eigen::Isometry3d& target, const IkParams& params,
                         const CollisionChecker* checker) {
  const auto t0 = std::chrono::steady_clock::now();
  const IkChain chain = Chain(group, tool_link);
  IkResult result;
  result.state = model_->Clamp(start);
  std::vector<Eigen::Isometry3d> poses;
  model_->ComputeLinkPoses(result.state, &poses);
  const Joint& first = model_->joints()[chain.first_joint];
  const Eigen::Vector3d shoulder = (poses[first.parent_link] * first.origin).translation();
  const double distance = (target.translation() - shoulder).norm();
  const std::string where = "target is " + Metres(distance) + " from the shoulder of " +
                            group.name + " (joint " + first.name + "); reach is " +
                            Metres(chain.reach);
  if (distance > chain.reach) {
    result.status = {StatusCode::kUnreachable, where};
    return result;
  }
  const Eigen::Isometry3d base = poses[group.base_link];
  Eigen::VectorXd q = result.state;
  while (result.attempts < params.max_attempts &&
         (result.attempts == 0 || Elapsed(t0) < params.timeout)) {
    if (result.attempts > 0 || params.random_start) RandomizeGroup(group, q);
    ++result.attempts;
    if (!Descend(chain, group, base, target, params, q)) continue;
    if (params.check_collision && checker != nullptr && checker->InCollision(q, &group)) {
      ++result.collisions;
      continue;
    }
    result.state = q;
    std::tie(result.position_error, result.orientation_error) = PoseError(q, tool_link, target);
    result.seconds = Elapsed(t0);
    return result;
  }
  result.seconds = Elapsed(t0);
  std::ostringstream ss;
  ss << result.attempts << " attempts in " << static_cast<int>(result.seconds * 1000) << " ms";
  if (result.collisions > 0) {
    result.status = {StatusCode::kGoalInCollision, "every IK solution found collides (" +
                                                       std::to_string(result.collisions) +
                                                       " solutions, " + ss.str() + ")"};
  } else {
    result.status = {
        StatusCode::kUnreachable,
        "no joint configuration within the limits reaches the pose (" + ss.str() + "); " + where};
  }
  return result;
}

}  // namespace sati::planning
