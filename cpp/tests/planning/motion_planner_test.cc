#include "sati/planning/motion_planner.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>

#include "test_robot.h"

namespace sati::planning {
namespace {

using testing::Down;
using testing::Box;
using testing::Dual;
using testing::Pose;

/* The README's table plus a few blocks on it. */
Scene Tabletop() {
  Scene s;
  s.Upsert(Box("table", {0.625, 0, 0.725}, {0.55, 1.0, 0.05}));
  s.Upsert(Box("a", {0.5, 0.05, 0.8}, {0.05, 0.05, 0.1}));
  s.Upsert(Box("b", {0.65, 0.25, 0.82}, {0.06, 0.06, 0.14}));
  s.Upsert(Box("c", {0.45, 0.3, 0.85}, {0.04, 0.2, 0.2}));
  return s;
}

class MotionPlannerTest : public ::testing::Test {
 protected:
  void SetUp() override { Dual().checker->SetScene(Tabletop()); }
  void TearDown() override { Dual().checker->SetScene(Scene()); }

  bool DenseFree(const Eigen::VectorXd& start, const Group& g, const Trajectory& t) {
    Scene unpadded = Tabletop();
    unpadded.set_padding(0.0);
    CollisionChecker judge(Dual().model, {});
    judge.SetAllowedCollisions(Dual().checker->allowed_collisions());
    judge.SetScene(unpadded);
    for (std::size_t k = 1; k < t.positions.size(); ++k) {
      if (MotionInCollision(judge, g, start, t.positions[k - 1], t.positions[k], 0.002))
        return false;
    }
    return true;
  }
};

TEST_F(MotionPlannerTest, PoseGoalsAroundTheTable) {
  auto& r = Dual();
  IkSolver ik(r.model, 3);
  MotionPlanner dut(r.model, r.checker.get(), &ik);
  std::vector<double> times;
  int ok = 0;
  const Group& left = *r.model->FindGroup("left_arm");
  for (double x : {0.45, 0.6, 0.72}) {
    for (double y : {-0.1, 0.15, 0.45}) {
      PlanRequest req;
      req.group = &left;
      req.start = r.model->DefaultState();
      req.pose_goal = PoseGoal{r.model->FindLink("left_hand"), Pose(x, y, 0.95, Down()), {}};
      const PlanResult res = dut.Plan(req, {});
      times.push_back(res.planning_time);
      std::printf("  (%.2f, %.2f): %s %.2f ms, %d goals\n", x, y, res.method.c_str(),
                  1e3 * res.planning_time, res.goal_candidates);
      if (!res.status.ok()) {
        ADD_FAILURE() << x << "," << y << ": " << res.status.message;
        continue;
      }
      ++ok;
      EXPECT_TRUE(DenseFree(req.start, left, res.trajectory)) << x << "," << y;
      EXPECT_NEAR((res.trajectory.positions.front() - GroupValues(req.start, left)).norm(), 0,
                  1e-9);
      const auto [pe, oe] = ik.PoseError(res.goal_state, left.tip_link, req.pose_goal->pose);
      EXPECT_LE(pe, 1e-3);
      EXPECT_LE(oe, 0.5 * M_PI / 180);
    }
  }
  std::sort(times.begin(), times.end());
  std::printf("pose goals: %d/%zu solved, median %.2f ms, max %.2f ms\n", ok, times.size(),
              1e3 * times[times.size() / 2], 1e3 * times.back());
}

TEST_F(MotionPlannerTest, JointGoalThroughClutterNeedsRrt) {
  auto& r = Dual();
  IkSolver ik(r.model, 3);
  MotionPlanner dut(r.model, r.checker.get(), &ik);
  const Group& left = *r.model->FindGroup("left_arm");
  // Reach under the hand-made arch: a goal below a wall between start and goal.
  Scene s = Tabletop();
  s.Upsert(Box("wall", {0.55, 0.15, 1.05}, {0.5, 0.02, 0.6}));
  r.checker->SetScene(s);
  PlanRequest req;
  req.group = &left;
  req.start = r.model->DefaultState();
  IkResult goal =
      ik.Solve(req.start, left, left.tip_link, Pose(0.55, 0.0, 0.95, Down()), {}, r.checker.get());
  ASSERT_TRUE(goal.status.ok()) << goal.status.message;
  req.joint_goal = GroupValues(goal.state, left);
  const PlanResult res = dut.Plan(req, {});
  ASSERT_TRUE(res.status.ok()) << res.status.message;
  EXPECT_GE(res.path.size(), 2u);
  std::printf("wall: %s in %.2f ms, %zu vertices\n", res.method.c_str(), 1e3 * res.planning_time,
              res.path.size());
}

TEST_F(MotionPlannerTest, StatusCodes) {
  auto& r = Dual();
  IkSolver ik(r.model, 3);
  MotionPlanner dut(r.model, r.checker.get(), &ik);
  const Group& left = *r.model->FindGroup("left_arm");
  PlanRequest req;
  req.group = &left;
  req.start = r.model->DefaultState();
  req.pose_goal = PoseGoal{left.tip_link, Pose(1.8, 0.3, 0.9, Down()), {}};
  EXPECT_EQ(dut.Plan(req, {}).status.code, StatusCode::kUnreachable);
  req.pose_goal = PoseGoal{left.tip_link, Pose(0.625, 0.0, 0.725, Down()), {}};  // inside the table
  EXPECT_EQ(dut.Plan(req, {}).status.code, StatusCode::kGoalInCollision);
  req.pose_goal.reset();
  IkParams no_check;
  no_check.check_collision = false;
  const IkResult sunk =
      ik.Solve(req.start, left, left.tip_link, Pose(0.55, 0.0, 0.70, Down()), no_check, nullptr);
  ASSERT_TRUE(sunk.status.ok());
  const Eigen::VectorXd in_table = GroupValues(sunk.state, left);  // the fingers in the table
  req.joint_goal = in_table;
  const PlanResult goal_hit = dut.Plan(req, {});
  EXPECT_EQ(goal_hit.status.code, StatusCode::kGoalInCollision);
  EXPECT_NE(goal_hit.status.message.find("object 'table'"), std::string::npos)
      << goal_hit.status.message;
  PlanRequest swapped = req;
  swapped.start = WithGroup(req.start, left, in_table);
  swapped.joint_goal = GroupValues(req.start, left);
  EXPECT_EQ(dut.Plan(swapped, {}).status.code, StatusCode::kStartInCollision);
  req.joint_goal = Eigen::VectorXd::Constant(7, 10.0);
  EXPECT_EQ(dut.Plan(req, {}).status.code, StatusCode::kInvalidArgument);
  // A goal enclosed in a box of walls cannot be reached: timeout.
  Scene cage = Tabletop();
  cage.Upsert(Box("lid", {0.55, -0.1, 1.1}, {0.4, 0.4, 0.02}));
  cage.Upsert(Box("w1", {0.35, -0.1, 0.95}, {0.02, 0.4, 0.3}));
  cage.Upsert(Box("w2", {0.75, -0.1, 0.95}, {0.02, 0.4, 0.3}));
  cage.Upsert(Box("w3", {0.55, 0.1, 0.95}, {0.4, 0.02, 0.3}));
  cage.Upsert(Box("w4", {0.55, -0.3, 0.95}, {0.4, 0.02, 0.3}));
  r.checker->SetScene(cage);
  req.joint_goal.reset();
  req.pose_goal = PoseGoal{left.tip_link, Pose(0.55, -0.1, 0.86, Down()), {}};
  PlannerParams quick;
  quick.timeout = 0.2;
  const auto caged = dut.Plan(req, quick);
  EXPECT_TRUE(caged.status.code == StatusCode::kTimeout ||
              caged.status.code == StatusCode::kGoalInCollision ||
              caged.status.code == StatusCode::kUnreachable)
      << caged.status.message;
}

}  // namespace
}  // namespace sati::planning
