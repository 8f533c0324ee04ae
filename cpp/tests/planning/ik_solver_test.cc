#include "sati/planning/ik_solver.h"

#include <gtest/gtest.h>

#include "test_robot.h"

namespace sati::planning {
namespace {

using testing::Down;
using testing::Dual;
using testing::Pose;

TEST(IkSolverTest, ReachesTabletopPosesWithinTolerance) {
  auto& r = Dual();
  IkSolver dut(r.model, 1);
  const Group& left = *r.model->FindGroup("left_arm");
  const int hand = r.model->FindLink("left_hand");
  IkParams params;
  params.timeout = 0.2;
  int solved = 0;
  for (double x : {0.4, 0.55, 0.7}) {
    for (double y : {-0.1, 0.1, 0.3}) {
      const Eigen::Isometry3d target = Pose(x, y, 0.85, Down());
      const IkResult res =
          dut.Solve(r.model->DefaultState(), left, hand, target, params, r.checker.get());
      if (!res.status.ok()) continue;
      ++solved;
      EXPECT_LE(res.position_error, 1e-3);
      EXPECT_LE(res.orientation_error, 0.5 * M_PI / 180);
      EXPECT_TRUE(r.model->WithinLimits(res.state));
      EXPECT_FALSE(r.checker->InCollision(res.state));
      const auto [pe, oe] = dut.PoseError(res.state, hand, target);
      EXPECT_LE(pe, 1e-3);
      EXPECT_LE(oe, 0.5 * M_PI / 180);
    }
  }
  EXPECT_EQ(solved, 9);
}

TEST(IkSolverTest, FarTargetIsUnreachableWithDistanceAndReach) {
  auto& r = Dual();
  IkSolver dut(r.model, 1);
  const IkResult res =
      dut.Solve(r.model->DefaultState(), *r.model->FindGroup("left_arm"),
                r.model->FindLink("left_hand"), Pose(2.0, 0.3, 0.9, Down()), {}, r.checker.get());
  EXPECT_EQ(res.status.code, StatusCode::kUnreachable);
  EXPECT_NE(res.status.message.find("from the shoulder"), std::string::npos) << res.status.message;
  EXPECT_NE(res.status.message.find("reach is"), std::string::npos);
}

TEST(IkSolverTest, TargetInsideAnObstacleIsGoalInCollision) {
  auto& r = Dual();
  Scene scene;
  SceneBox block;
  block.id = "block";
  block.size = Eigen::Vector3d(0.2, 0.2, 0.2);
  block.pose.translation() = Eigen::Vector3d(0.55, 0.2, 0.85);
  scene.Upsert(block);
  r.checker->SetScene(scene);
  IkSolver dut(r.model, 1);
  IkParams params;
  params.timeout = 0.05;
  const IkResult res = dut.Solve(r.model->DefaultState(), *r.model->FindGroup("left_arm"),
                                 r.model->FindLink("left_hand"), Pose(0.55, 0.2, 0.85, Down()),
                                 params, r.checker.get());
  EXPECT_EQ(res.status.code, StatusCode::kGoalInCollision) << res.status.message;
  r.checker->SetScene(Scene());
}

TEST(IkSolverTest, ChainErrorsAreNamed) {
  auto& r = Dual();
  IkSolver dut(r.model, 1);
  EXPECT_THROW(dut.Chain(*r.model->FindGroup("left_arm"), r.model->FindLink("right_hand")),
               std::invalid_argument);
  EXPECT_THROW(dut.Chain(*r.model->FindGroup("left_gripper"), r.model->FindLink("left_hand")),
               std::invalid_argument);
}

}  // namespace
}  // namespace sati::planning
