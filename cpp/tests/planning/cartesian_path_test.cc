#include "sati/planning/cartesian_path.h"

#include <gtest/gtest.h>

#include "test_robot.h"

namespace sati::planning {
namespace {

using testing::Down;
using testing::Dual;
using testing::Pose;

TEST(CartesianPathTest, StraightDescentStaysOnTheLine) {
  auto& r = Dual();
  IkSolver ik(r.model, 5);
  const Group& left = *r.model->FindGroup("left_arm");
  const IkResult above = ik.Solve(r.model->DefaultState(), left, left.tip_link,
                                  Pose(0.55, 0.15, 1.0, Down()), {}, r.checker.get());
  ASSERT_TRUE(above.status.ok());
  const CartesianResult dut =
      ComputeCartesianPath(*r.model, *r.checker, ik, above.state, left, left.tip_link,
                           {Pose(0.55, 0.15, 0.85, Down()), Pose(0.65, 0.15, 0.85, Down())}, {});
  ASSERT_TRUE(dut.status.ok()) << dut.status.message;
  EXPECT_DOUBLE_EQ(dut.fraction, 1.0);
  EXPECT_LE(dut.max_deviation, 0.005);
  EXPECT_GE(dut.path.size(), 25u);  // 25 cm at 1 cm steps
  const auto [pe, oe] = ik.PoseError(WithGroup(above.state, left, dut.path.back()), left.tip_link,
                                     Pose(0.65, 0.15, 0.85, Down()));
  EXPECT_LE(pe, 1e-3);
  EXPECT_LE(oe, 0.5 * M_PI / 180);
  EXPECT_GT(dut.trajectory.duration(), 0.0);
}

TEST(CartesianPathTest, StopsAtAnObstacleAndReportsTheFraction) {
  auto& r = Dual();
  IkSolver ik(r.model, 5);
  const Group& left = *r.model->FindGroup("left_arm");
  const IkResult above = ik.Solve(r.model->DefaultState(), left, left.tip_link,
                                  Pose(0.55, 0.15, 1.0, Down()), {}, r.checker.get());
  ASSERT_TRUE(above.status.ok());
  Scene scene;
  SceneBox plate;
  plate.id = "plate";
  plate.size = Eigen::Vector3d(0.3, 0.3, 0.02);
  plate.pose.translation() = Eigen::Vector3d(0.55, 0.15, 0.80);
  scene.Upsert(plate);
  r.checker->SetScene(scene);
  const CartesianResult dut =
      ComputeCartesianPath(*r.model, *r.checker, ik, above.state, left, left.tip_link,
                           {Pose(0.55, 0.15, 0.7, Down())}, {});
  r.checker->SetScene(Scene());
  ASSERT_TRUE(dut.status.ok());
  EXPECT_GT(dut.fraction, 0.3);
  EXPECT_LT(dut.fraction, 0.8);
  const double z = r.model->LinkPose(WithGroup(above.state, left, dut.path.back()), left.tip_link)
                       .translation()
                       .z();
  EXPECT_GT(z, 0.80);
}

TEST(CartesianPathTest, NoWaypointIsInvalid) {
  auto& r = Dual();
  IkSolver ik(r.model, 5);
  const Group& left = *r.model->FindGroup("left_arm");
  EXPECT_EQ(ComputeCartesianPath(*r.model, *r.checker, ik, r.model->DefaultState(), left,
                                 left.tip_link, {}, {})
                .status.code,
            StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace sati::planning
