#pragma once
/* Shared fixtures of the planning tests: the repo's robots, loaded once per process. */

#include <memory>
#include <string>

#include "sati/planning/collision_checker.h"
#include "sati/planning/collision_matrix.h"
#include "sati/planning/robot_model.h"
#include "sati/planning/scene.h"

namespace sati::planning::testing {

inline std::string RobotPath(const std::string& file) {
  return std::string(SATI_SOURCE_DIR) + "/python/sati/robots/" + file;
}

/* A robot with its checker and a sampled collision matrix (cached beside the URDF like load_robot). */
struct TestRobot {
  std::shared_ptr<const RobotModel> model;
  std::unique_ptr<CollisionChecker> checker;
};

inline TestRobot MakeRobot(const std::string& name, CollisionShape shape = CollisionShape::kConvex,
                           int samples = 10000) {
  TestRobot r;
  r.model = std::make_shared<RobotModel>(
      RobotModel::Load(RobotPath(name + ".urdf"), RobotPath(name + ".srdf")));
  CollisionParams cp;
  cp.shape = shape;
  r.checker = std::make_unique<CollisionChecker>(r.model, cp);
  CollisionMatrixParams mp;
  mp.samples = samples;  // load_robot uses 10000 (about 1 s for the dual-arm robot)
  mp.use_cache = true;  // the same cache file as load_robot: computed once, then read
  r.checker->SetAllowedCollisions(
      ComputeCollisionMatrix(*r.model, *r.checker, RobotPath(name + ".srdf"), cp, mp).allowed);
  return r;
}

inline TestRobot& Dual() {
  static TestRobot robot = MakeRobot("dual_panda");
  return robot;
}

inline TestRobot& Panda() {
  static TestRobot robot = MakeRobot("panda");
  return robot;
}

inline Eigen::Isometry3d Pose(double x, double y, double z, const Eigen::Quaterniond& q) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(x, y, z);
  t.linear() = q.toRotationMatrix();
  return t;
}

/* The hand pointing straight down (tool z = -world z). */
inline Eigen::Quaterniond Down() {
  return Eigen::Quaterniond(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()));
}

/* A world box of the given full size, axis-aligned, centred at centre. */
inline SceneBox Box(const std::string& id, const Eigen::Vector3d& centre, const Eigen::Vector3d& size) {
  SceneBox b;
  b.id = id;
  b.size = size;
  b.pose.translation() = centre;
  return b;
}

}  // namespace sati::planning::testing
