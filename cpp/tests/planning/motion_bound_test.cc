#include "motion_bound.h"

#include <gtest/gtest.h>

#include <random>

#include "test_robot.h"

namespace sati::planning {
namespace {

using testing::Dual;

Eigen::VectorXd RandomState(const RobotModel& model, std::mt19937& rng) {
  Eigen::VectorXd q(model.num_variables());
  for (int v = 0; v < model.num_variables(); ++v) {
    q[v] = std::uniform_real_distribution<double>(model.variables()[v].lower,
                                                  model.variables()[v].upper)(rng);
  }
  return q;
}

/* Along random straight motions, no link-frame point within the radius moves faster than the
   bound: measured densely on points at the radius in six directions. */
TEST(MotionBoundTest, BoundsTheMotionOfEveryLink) {
  auto& r = Dual();
  const RobotModel& model = *r.model;
  std::mt19937 rng(5);
  const double radius = 0.1;
  const std::vector<Eigen::Vector3d> points = {
      {radius, 0, 0}, {-radius, 0, 0}, {0, radius, 0}, {0, -radius, 0}, {0, 0, radius}, {0, 0, -radius}};
  for (int trial = 0; trial < 30; ++trial) {
    const Eigen::VectorXd a = RandomState(model, rng), b = RandomState(model, rng);
    for (int link = 0; link < static_cast<int>(model.links().size()); ++link) {
      const auto dut = internal::MotionArms(model, link, radius);
      double bound = 0.0;
      for (const auto& [v, c] : dut) bound += c * std::abs(b[v] - a[v]);
      // Path length of each point, sampled finely (a lower bound on the true length).
      for (const auto& p : points) {
        double length = 0.0;
        Eigen::Vector3d last = model.LinkPose(a, link) * p;
        for (int k = 1; k <= 200; ++k) {
          const Eigen::Vector3d now = model.LinkPose(a + (b - a) * (k / 200.0), link) * p;
          length += (now - last).norm();
          last = now;
        }
        EXPECT_LE(length, bound + 1e-9) << model.links()[link].name;
      }
    }
  }
}

/* Relative to the common ancestor of two links, each link's points move no farther than the
   bound that counts only the joints below that ancestor (a pair's approach rate). */
TEST(MotionBoundTest, BoundsTheMotionRelativeToTheCommonAncestor) {
  auto& r = Dual();
  const RobotModel& model = *r.model;
  std::mt19937 rng(7);
  const double radius = 0.1;
  const int links = static_cast<int>(model.links().size());
  std::uniform_int_distribution<int> pick(0, links - 1);
  int below_root = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const Eigen::VectorXd a = RandomState(model, rng), b = RandomState(model, rng);
    const int one = pick(rng), other = pick(rng);
    const int above = internal::CommonAncestor(model, one, other);
    ASSERT_GE(above, 0);
    below_root += above != 0;
    const auto dut = internal::MotionArms(model, one, radius, above);
    double bound = 0.0;
    for (const auto& [v, c] : dut) bound += c * std::abs(b[v] - a[v]);
    auto at = [&](double t, const Eigen::Vector3d& p) {
      const Eigen::VectorXd q = a + (b - a) * t;
      return Eigen::Vector3d(model.LinkPose(q, above).inverse() * (model.LinkPose(q, one) * p));
    };
    for (const Eigen::Vector3d& p : {Eigen::Vector3d(radius, 0, 0), Eigen::Vector3d(0, -radius, 0),
                                     Eigen::Vector3d(0, 0, radius)}) {
      double length = 0.0;
      Eigen::Vector3d last = at(0.0, p);
      for (int k = 1; k <= 200; ++k) {
        const Eigen::Vector3d now = at(k / 200.0, p);
        length += (now - last).norm();
        last = now;
      }
      EXPECT_LE(length, bound + 1e-9) << model.links()[one].name << " in "
                                      << model.links()[above].name;
    }
  }
  EXPECT_GT(below_root, 10);  // many pairs share an ancestor below the root (one arm)
}

TEST(MotionBoundTest, CommonAncestorOfALinkAndItsDescendantIsTheLink) {
  const RobotModel& model = *Dual().model;
  const int hand = model.FindLink("left_hand");
  const int parent = model.joints()[model.links()[hand].parent_joint].parent_link;
  EXPECT_EQ(internal::CommonAncestor(model, hand, parent), parent);
  EXPECT_EQ(internal::CommonAncestor(model, parent, hand), parent);
  EXPECT_EQ(internal::CommonAncestor(model, hand, hand), hand);
  EXPECT_EQ(internal::CommonAncestor(model, hand, model.FindLink("right_hand")) >= 0, true);
}

TEST(MotionBoundTest, RootLinkDoesNotMove) {
  EXPECT_TRUE(internal::MotionArms(*Dual().model, 0, 1.0).empty());
}

}  // namespace
}  // namespace sati::planning
