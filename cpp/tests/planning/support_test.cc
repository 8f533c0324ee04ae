#include "support.h"

#include <fcl/fcl.h>
#include <gtest/gtest.h>

#include <functional>
#include <random>

#include "test_hulls.h"

namespace sati::planning {
namespace {

using internal::Support;

Eigen::Vector3d RandomDirection(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
}

double Scan(const std::vector<Eigen::Vector3d>& points, const Eigen::Isometry3d& pose,
            const Eigen::Vector3d& d) {
  double best = -INFINITY;
  for (const auto& p : points) best = std::max(best, d.dot(pose * p));
  return best;
}

/* On every Panda mesh hull the walk over the vertex graph finds the extreme vertex a full scan
   finds, from any start (the hint carried over between directions, as in use). */
TEST(SupportTest, HullWalkMatchesAFullScanOnEveryPandaMesh) {
  std::mt19937 rng(5);
  int meshes = 0;
  for (const auto& m : testing::PandaMeshHulls()) {
    const Support walk = Support::Points(m.hull.vertices, m.origin, m.hull.triangles);
    int hint = 0;
    for (int k = 0; k < 2000; ++k) {
      const Eigen::Vector3d d = RandomDirection(rng);
      ASSERT_NEAR(walk(d, &hint), Scan(m.hull.vertices, m.origin, d), 1e-12) << m.link;
    }
    ++meshes;
  }
  EXPECT_GE(meshes, 8);
}

/* The closed-form supports match a dense sampling of each shape's surface from above (no
   sample beyond the support, some within 1 mm of it). */
TEST(SupportTest, PrimitiveSupportsBoundTheirShapes) {
  std::mt19937 rng(6);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.rotate(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
  pose.translation() << 0.3, -0.2, 0.5;
  const double r = 0.05, len = 0.2;
  const Eigen::Vector3d size(0.1, 0.2, 0.3);
  struct Case {
    Support support;
    std::function<Eigen::Vector3d()> sample;  // a point of the shape in its own frame
  };
  auto on_sphere = [&] { return Eigen::Vector3d(RandomDirection(rng)); };
  std::vector<Case> cases = {
      {Support::Box(size, pose),
       [&] { return Eigen::Vector3d(0.5 * size.x() * (u(rng) > 0 ? 1 : -1), 0.5 * size.y() * u(rng),
                                    0.5 * size.z() * (u(rng) > 0 ? 1 : -1)); }},
      {Support::Sphere(r, pose), [&] { return Eigen::Vector3d(r * on_sphere()); }},
      {Support::Cylinder(r, len, pose),
       [&] {
         const double a = M_PI * u(rng);
         return Eigen::Vector3d(r * std::cos(a), r * std::sin(a), 0.5 * len * (u(rng) > 0 ? 1 : -1));
       }},
      {Support::Capsule(r, len, pose),
       [&] { return Eigen::Vector3d(r * on_sphere() + Eigen::Vector3d(0, 0, 0.5 * len * (u(rng) > 0 ? 1 : -1))); }},
  };
  for (const auto& c : cases) {
    for (int k = 0; k < 100; ++k) {
      const Eigen::Vector3d d = RandomDirection(rng);
      double best = -INFINITY;
      for (int s = 0; s < 10000; ++s) best = std::max(best, d.dot(pose * c.sample()));
      EXPECT_LE(best, c.support(d) + 1e-12);
      EXPECT_GE(best, c.support(d) - 1e-3);
    }
  }
}

/* A separating plane is never claimed for shapes FCL finds in collision, and the gap it proves
   never exceeds FCL's distance (random box pairs, along random and centre-to-centre axes). */
TEST(SupportTest, SeparationNeverExceedsTheExactDistance) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int separated = 0, touching = 0;
  for (int k = 0; k < 3000; ++k) {
    Eigen::Isometry3d pa = Eigen::Isometry3d::Identity(), pb = Eigen::Isometry3d::Identity();
    pa.rotate(Eigen::AngleAxisd(M_PI * u(rng), RandomDirection(rng)));
    pb.rotate(Eigen::AngleAxisd(M_PI * u(rng), RandomDirection(rng)));
    pb.translation() = 0.25 * Eigen::Vector3d(u(rng), u(rng), u(rng));
    const Eigen::Vector3d sa(0.1, 0.05, 0.2), sb(0.15, 0.1, 0.05);
    const Support a = Support::Box(sa, Eigen::Isometry3d::Identity());
    const Support b = Support::Box(sb, Eigen::Isometry3d::Identity());
    fcl::CollisionObjectd oa(std::make_shared<fcl::Boxd>(sa), pa);
    fcl::CollisionObjectd ob(std::make_shared<fcl::Boxd>(sb), pb);
    fcl::DistanceRequestd request;
    fcl::DistanceResultd result;
    fcl::distance(&oa, &ob, request, result);
    for (const Eigen::Vector3d& n : {RandomDirection(rng),
                                     Eigen::Vector3d((pb.translation() - pa.translation()).normalized())}) {
      const double gap = internal::SeparationAlong(n, a, pa, b, pb);
      if (gap > 0) ++separated;
      if (result.min_distance <= 0) {
        ++touching;
        EXPECT_LE(gap, 1e-9);
      } else {
        EXPECT_LE(gap, result.min_distance + 1e-6);
      }
    }
  }
  EXPECT_GT(separated, 300);  // the test exercises both outcomes
  EXPECT_GT(touching, 300);
}

}  // namespace
}  // namespace sati::planning
