#include "sphere_model.h"

#include <fcl/fcl.h>
#include <gtest/gtest.h>

#include <random>

#include "shape_distance.h"
#include "test_hulls.h"

namespace sati::planning {
namespace {

using internal::Sphere;

bool Covered(const std::vector<Sphere>& spheres, const Eigen::Vector3d& p) {
  for (const auto& s : spheres) {
    if ((p - s.centre).norm() <= s.radius) return true;
  }
  return false;
}

/* Random points of the convex hull of vertices: random convex combinations of a few vertices
   (pushed to the hull's surface half of the time, where covering is hardest). */
std::vector<Eigen::Vector3d> HullPoints(const std::vector<Eigen::Vector3d>& v, std::mt19937& rng,
                                        int count) {
  std::uniform_int_distribution<std::size_t> pick(0, v.size() - 1);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Eigen::Vector3d> out;
  for (int i = 0; i < count; ++i) {
    const int n = i % 2 ? 2 : 4;  // two vertices: a point on a segment, often an edge
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    double total = 0.0;
    for (int k = 0; k < n; ++k) {
      const double w = u(rng);
      p += w * v[pick(rng)];
      total += w;
    }
    out.push_back(p / total);
  }
  for (const auto& x : v) out.push_back(x);
  return out;
}

/* Every collision mesh of the Panda: the spheres hold every hull vertex and random hull points
   (on edges and inside), with at most 24 spheres a mesh. */
TEST(SphereModelTest, PandaLinkSpheresContainTheirMeshes) {
  std::mt19937 rng(3);
  int meshes = 0;
  for (const auto& m : testing::PandaMeshHulls()) {
    const auto spheres = internal::CoverHull(m.hull);
    ASSERT_FALSE(spheres.empty()) << m.link;
    EXPECT_LE(spheres.size(), 24u) << m.link;
    for (const auto& p : HullPoints(m.hull.vertices, rng, 4000)) {
      ASSERT_TRUE(Covered(spheres, p)) << m.link << " point " << p.transpose();
    }
    ++meshes;
  }
  EXPECT_GE(meshes, 8);
}

TEST(SphereModelTest, BoxAndCylinderCoversContainThem) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  for (const Eigen::Vector3d size : {Eigen::Vector3d(0.3, 0.05, 0.02), Eigen::Vector3d(0.1, 0.1, 0.1),
                                     Eigen::Vector3d(1.2, 0.6, 0.04)}) {
    const auto spheres = internal::CoverBox(size);
    for (int i = 0; i < 5000; ++i) {
      Eigen::Vector3d p(u(rng), u(rng), u(rng));
      p[i % 3] = p[i % 3] < 0 ? -0.5 : 0.5;  // on a face
      ASSERT_TRUE(Covered(spheres, p.cwiseProduct(size))) << size.transpose();
    }
  }
  const auto cyl = internal::CoverCylinder(0.04, 0.3);
  for (int i = 0; i < 5000; ++i) {
    const double a = 2 * M_PI * (u(rng) + 0.5);
    ASSERT_TRUE(Covered(cyl, {0.04 * std::cos(a), 0.04 * std::sin(a), 0.3 * u(rng)}));
  }
}

/* The distance from a point to each closed-form shape matches FCL's distance from a tiny
   sphere at the point (outside) within 0.1 mm, and is not positive inside. */
TEST(SphereModelTest, ShapeDistanceMatchesFcl) {
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> u(-0.4, 0.4);
  SceneBox box;
  box.pose = Eigen::Translation3d(0.1, -0.05, 0.2) * Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized());
  std::vector<std::pair<SceneBox, std::shared_ptr<fcl::CollisionGeometryd>>> shapes;
  box.shape = ShapeType::kBox;
  box.size = {0.3, 0.1, 0.05};
  shapes.emplace_back(box, std::make_shared<fcl::Boxd>(box.size));
  box.shape = ShapeType::kSphere;
  box.radius = 0.08;
  shapes.emplace_back(box, std::make_shared<fcl::Sphered>(box.radius));
  box.shape = ShapeType::kCylinder;
  box.radius = 0.05;
  box.length = 0.25;
  shapes.emplace_back(box, std::make_shared<fcl::Cylinderd>(box.radius, box.length));
  box.shape = ShapeType::kCapsule;
  shapes.emplace_back(box, std::make_shared<fcl::Capsuled>(box.radius, box.length));
  const double r = 1e-4;
  fcl::CollisionObjectd probe(std::make_shared<fcl::Sphered>(r));
  for (const auto& [shape, geometry] : shapes) {
    fcl::CollisionObjectd obj(geometry);
    obj.setTransform(shape.pose);
    obj.computeAABB();
    const internal::ShapeDistance distance(shape, obj.getAABB().min_, obj.getAABB().max_);
    int outside = 0;
    for (int i = 0; i < 3000; ++i) {
      const Eigen::Vector3d p = shape.pose.translation() + Eigen::Vector3d(u(rng), u(rng), u(rng));
      probe.setTransform(Eigen::Isometry3d(Eigen::Translation3d(p)));
      probe.computeAABB();
      fcl::CollisionRequestd creq;
      fcl::CollisionResultd cres;
      fcl::collide(&probe, &obj, creq, cres);
      if (cres.isCollision()) {
        EXPECT_LE(distance(p), r + 1e-4) << static_cast<int>(shape.shape);
        continue;
      }
      fcl::DistanceRequestd dreq;
      dreq.gjk_solver_type = fcl::GST_INDEP;
      fcl::DistanceResultd dres;
      fcl::distance(&probe, &obj, dreq, dres);
      EXPECT_NEAR(distance(p), dres.min_distance + r, 1e-4) << static_cast<int>(shape.shape);
      ++outside;
    }
    EXPECT_GT(outside, 1000);
  }
}

}  // namespace
}  // namespace sati::planning
