#include "motion_bound.h"

#include <gtest/gtest.h>

#include <random>

#include "test_robot.h"

namespace sati::planning {
namespace {

using testing::Dual;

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
    Eigen::VectorXd a(model.num_variables()), b(model.num_variables());
    for (int v = 0; v < model.num_variables(); ++v) {
      std::uniform_real_distribution<double> u(model.variables()[v].lower, model.variables()[v].upper);
      a[v] = u(rng);
      b[v] = u(rng);
    }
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

TEST(MotionBoundTest, RootLinkDoesNotMove) {
  EXPECT_TRUE(internal::MotionArms(*Dual().model, 0, 1.0).empty());
}

}  // namespace
}  // namespace sati::planning
