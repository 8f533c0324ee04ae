#include "inner_spheres.h"

#include <fcl/fcl.h>
#include <gtest/gtest.h>

#include <memory>
#include <random>

#include "fcl/mesh_loader.h"
#include "test_hulls.h"

namespace sati::planning {
namespace {

using internal::Sphere;

std::shared_ptr<fcl::Convexd> Solid(const internal::TriangleMesh& hull) {
  auto vertices =
      std::make_shared<std::vector<fcl::Vector3d>>(hull.vertices.begin(), hull.vertices.end());
  auto faces = std::make_shared<std::vector<int>>();
  for (const auto& t : hull.triangles) faces->insert(faces->end(), {3, t[0], t[1], t[2]});
  return std::make_shared<fcl::Convexd>(vertices, static_cast<int>(hull.triangles.size()), faces);
}

/* FCL's GJK on the solid hull: a tiny sphere at p touches it. */
bool InSolid(const fcl::CollisionObjectd& solid, const Eigen::Vector3d& p) {
  fcl::CollisionObjectd point(std::make_shared<fcl::Sphered>(1e-7),
                              Eigen::Isometry3d(Eigen::Translation3d(p)));
  fcl::CollisionRequestd request;
  fcl::CollisionResultd result;
  fcl::collide(&point, &solid, request, result);
  return result.isCollision();
}

/* The centre and points all over the sphere's surface lie in the solid hull, per FCL: the
   sphere lies inside the hull. */
void ExpectInside(const internal::TriangleMesh& hull, const Sphere& s, const std::string& what,
                  std::mt19937& rng) {
  const fcl::CollisionObjectd solid(Solid(hull));
  EXPECT_TRUE(InSolid(solid, s.centre)) << what << ": centre outside the hull";
  std::normal_distribution<double> n(0.0, 1.0);
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector3d d = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
    ASSERT_TRUE(InSolid(solid, s.centre + s.radius * d)) << what << ": sphere leaves the hull";
  }
}

/* Every Panda collision mesh gets inner spheres about its covering spheres' centres, each
   inside the mesh's hull (checked by FCL), and together they fill a fair part of it. */
TEST(InnerSpheresTest, PandaLinkInnerSpheresLieInsideTheirHulls) {
  std::mt19937 rng(9);
  int meshes = 0;
  for (const auto& m : testing::PandaMeshHulls()) {
    const auto cover = internal::CoverHull(m.hull);
    const auto inside = internal::InsideHull(m.hull, internal::Centres(cover), 0.005);
    ++meshes;
    if (m.link.find("finger") != std::string::npos) continue;  // too thin for 5 mm
    ASSERT_FALSE(inside.empty()) << m.link;
    double largest = 0.0, cover_largest = 0.0;
    for (const auto& s : inside) {
      ExpectInside(m.hull, s, m.link, rng);
      largest = std::max(largest, s.radius);
    }
    for (const auto& s : cover) cover_largest = std::max(cover_largest, s.radius);
    EXPECT_GT(largest, 0.3 * cover_largest) << m.link;
  }
  EXPECT_GE(meshes, 8);
}

/* Closed-form shapes: random centres inside a box, cylinder and capsule give spheres inside
   them (every point of each sphere's surface is within the shape); centres outside give none. */
TEST(InnerSpheresTest, ShapeInnerSpheresLieInsideAndOutsideCentresAreDropped) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-0.2, 0.2);
  std::normal_distribution<double> n(0.0, 1.0);
  SceneBox box, cyl, cap;
  box.shape = ShapeType::kBox;
  box.size = {0.3, 0.12, 0.06};
  box.pose = Eigen::Translation3d(0.1, 0.0, 0.3) *
             Eigen::AngleAxisd(0.6, Eigen::Vector3d(1, 1, 0).normalized());
  cyl.shape = ShapeType::kCylinder;
  cyl.radius = 0.05;
  cyl.length = 0.25;
  cyl.pose = box.pose;
  cap = cyl;
  cap.shape = ShapeType::kCapsule;
  auto inside_shape = [](const SceneBox& s, const Eigen::Vector3d& world) {
    const Eigen::Vector3d l = s.pose.inverse() * world;
    switch (s.shape) {
      case ShapeType::kBox:
        return (l.cwiseAbs() - 0.5 * s.size).maxCoeff() <= 1e-12;
      case ShapeType::kCylinder:
        return std::hypot(l.x(), l.y()) <= s.radius + 1e-12 &&
               std::abs(l.z()) <= 0.5 * s.length + 1e-12;
      default: {
        const double z = std::clamp(l.z(), -0.5 * s.length, 0.5 * s.length);
        return (l - Eigen::Vector3d(0, 0, z)).norm() <= s.radius + 1e-12;
      }
    }
  };
  for (const SceneBox* s : {&box, &cyl, &cap}) {
    std::vector<Eigen::Vector3d> centres;
    for (int i = 0; i < 2000; ++i) {
      centres.push_back(s->pose * Eigen::Vector3d(u(rng), u(rng), u(rng)));
    }
    const auto spheres = internal::InsideShape(*s, centres, 0.002);
    ASSERT_GT(spheres.size(), 20u);
    EXPECT_LT(spheres.size(), centres.size());  // some centres fall outside
    for (const auto& sp : spheres) {
      ASSERT_TRUE(inside_shape(*s, sp.centre));
      for (int k = 0; k < 50; ++k) {
        const Eigen::Vector3d d = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
        ASSERT_TRUE(inside_shape(*s, sp.centre + sp.radius * d));
      }
    }
  }
  SceneBox mesh;
  mesh.shape = ShapeType::kMesh;
  EXPECT_TRUE(internal::InsideShape(mesh, {Eigen::Vector3d::Zero()}, 0.0).empty());
}

}  // namespace
}  // namespace sati::planning
