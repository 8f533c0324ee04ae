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

/* A goal 3 mm from a box is free under the exact shapes: the 1 cm clearance (default padding)
   does not refuse it, and the path to it is free under a dense check of the exact shapes. */
TEST_F(MotionPlannerTest, GoalWithThreeMillimetreClearanceIsAccepted) {
  auto& r = Dual();
  IkSolver ik(r.model, 3);
  MotionPlanner dut(r.model, r.checker.get(), &ik);
  const Group& left = *r.model->FindGroup("left_arm");
  PlanRequest req;
  req.group = &left;
  req.start = r.model->DefaultState();
  IkResult goal =
      ik.Solve(req.start, left, left.tip_link, Pose(0.5, 0.1, 0.95, Down()), {}, r.checker.get());
  ASSERT_TRUE(goal.status.ok()) << goal.status.message;
  // A box beside the goal hand, 3 mm from it: slide it in from afar until it touches, back off.
  std::vector<Eigen::Isometry3d> poses;
  Scene s = Tabletop();
  ASSERT_EQ(s.padding(), 0.01);
  const Eigen::Vector3d hand = r.model->LinkPose(goal.state, left.tip_link).translation();
  double y = hand.y() + 0.3;
  auto place = [&](double at) {
    s.Upsert(Box("near", {hand.x(), at, hand.z()}, {0.1, 0.1, 0.1}));
    r.checker->SetScene(s);
    return r.checker->InCollision(goal.state);
  };
  while (!place(y - 0.0005)) y -= 0.0005;
  ASSERT_FALSE(place(y + 0.003));
  ASSERT_TRUE(r.checker->InCollision(goal.state, &left, true));  // inside the clearance
  req.joint_goal = GroupValues(goal.state, left);
  const PlanResult res = dut.Plan(req, {});
  ASSERT_TRUE(res.status.ok()) << res.status.message;
  EXPECT_FALSE(res.clearance_applied);
  Scene exact = s;
  exact.set_padding(0.0);
  CollisionChecker judge(r.model, {});
  judge.SetAllowedCollisions(r.checker->allowed_collisions());
  judge.SetScene(exact);
  for (std::size_t k = 1; k < res.path.size(); ++k) {
    EXPECT_FALSE(MotionInCollision(judge, left, req.start, res.path[k - 1], res.path[k], 0.001));
  }
}

/* The same request with the same seed gives the same path; RRTConnect is needed here. */
TEST_F(MotionPlannerTest, SameSeedSamePath) {
  auto& r = Dual();
  IkSolver ik(r.model, 3);
  MotionPlanner dut(r.model, r.checker.get(), &ik);
  const Group& left = *r.model->FindGroup("left_arm");
  Scene s = Tabletop();
  s.Upsert(Box("wall", {0.55, 0.15, 1.05}, {0.5, 0.02, 0.6}));
  r.checker->SetScene(s);
  PlanRequest req;
  req.group = &left;
  req.start = r.model->DefaultState();
  IkResult goal =
      ik.Solve(req.start, left, left.tip_link, Pose(0.55, 0.0, 0.95, Down()), {}, r.checker.get());
  ASSERT_TRUE(goal.status.ok()) << goal.status.message;
  req.joint_goal = GroupValues(goal.state, left);  // pose goals also depend on IK's time limit
  PlannerParams params;
  params.seed = 42;
  params.timeout = 20.0;  // a search cut short by the time limit is not repeatable
  params.use_clearance = false;
  const PlanResult first = dut.Plan(req, params);
  ASSERT_TRUE(first.status.ok()) << first.status.message;
  ASSERT_EQ(first.method, "rrtconnect");
  const PlanResult again = dut.Plan(req, params);
  ASSERT_TRUE(again.status.ok()) << again.status.message;
  ASSERT_EQ(first.path.size(), again.path.size());
  for (std::size_t k = 0; k < first.path.size(); ++k) {
    EXPECT_LT((first.path[k] - again.path[k]).norm(), 1e-12) << "vertex " << k;
  }
}

/* The timeout is hard: a query returns within 10 ms of it, whatever it was doing (IK, search
   or simplification) when the time ran out. */
TEST_F(MotionPlannerTest, TimeoutIsHonouredWithinTenMilliseconds) {
  auto& r = Dual();
  IkSolver ik(r.model, 3);
  MotionPlanner dut(r.model, r.checker.get(), &ik);
  const Group& left = *r.model->FindGroup("left_arm");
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
  int timeouts = 0;
  for (double timeout : {0.002, 0.005, 0.01, 0.02, 0.05}) {
    PlannerParams params;
    params.timeout = timeout;
    const auto t0 = std::chrono::steady_clock::now();
    const PlanResult res = dut.Plan(req, params);
    const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_TRUE(res.status.ok() || res.status.code == StatusCode::kTimeout) << res.status.message;
    timeouts += res.status.code == StatusCode::kTimeout;
    EXPECT_LE(took, timeout + 0.010) << "timeout " << timeout << ": " << res.status.message
                                     << " (" << res.method << ", " << res.planning_time << " s)";
  }
  EXPECT_GT(timeouts, 0);  // at least the shortest limit cut a query short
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
