#include "fcl/mesh_loader.h"

#include <gtest/gtest.h>

#include <fstream>

#include "test_robot.h"

namespace sati::planning::internal {
namespace {

TEST(MeshLoaderTest, DropsTheLineElementsOfLink6) {
  const auto dut = LoadTriangleMesh(testing::RobotPath("meshes/franka_panda/collision/link6.obj"),
                                    Eigen::Vector3d::Ones());
  // link6.obj: 1308 faces and 19 `l` elements; only triangles survive.
  EXPECT_GT(dut.triangles.size(), 1000u);
  EXPECT_LE(dut.triangles.size(), 1308u);
  for (const auto& t : dut.triangles) {
    EXPECT_TRUE(t[0] != t[1] && t[1] != t[2] && t[0] != t[2]);
  }
  // Welding merges the duplicated vertices of the triangle soup.
  EXPECT_LT(dut.vertices.size(), 966u);
}

TEST(MeshLoaderTest, AppliesScale) {
  const std::string path = testing::RobotPath("meshes/franka_panda/collision/link0.obj");
  const auto one = LoadTriangleMesh(path, Eigen::Vector3d::Ones());
  const auto two = LoadTriangleMesh(path, Eigen::Vector3d::Constant(2.0));
  ASSERT_EQ(one.vertices.size(), two.vertices.size());
  EXPECT_NEAR((two.vertices[5] - 2.0 * one.vertices[5]).norm(), 0.0, 1e-12);
}

TEST(MeshLoaderTest, RefusesUnreadableFilesNamingThem) {
  try {
    LoadTriangleMesh("/nonexistent/mesh.obj", Eigen::Vector3d::Ones());
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/mesh.obj"), std::string::npos);
  }
  const std::string lines_only = ::testing::TempDir() + "/lines_only.obj";
  std::ofstream(lines_only) << "v 0 0 0\nv 1 0 0\nl 1 2\n";
  EXPECT_THROW(LoadTriangleMesh(lines_only, Eigen::Vector3d::Ones()), std::runtime_error);
}

}  // namespace
}  // namespace sati::planning::internal

#include "fcl/convex_hull.h"

namespace sati::planning::internal {
namespace {

TEST(ConvexHullTest, KeepsOnlyHullVerticesAndContainsTheMesh) {
  const auto mesh = LoadTriangleMesh(testing::RobotPath("meshes/franka_panda/collision/link6.obj"),
                                     Eigen::Vector3d::Ones());
  const auto dut = ConvexHull(mesh);
  EXPECT_LT(dut.vertices.size(), mesh.vertices.size());
  // Euler: a closed triangulated convex surface has F = 2V - 4.
  EXPECT_EQ(dut.triangles.size(), 2 * dut.vertices.size() - 4);
  // Every input vertex lies inside (behind) every outward hull face.
  for (const auto& t : dut.triangles) {
    const Eigen::Vector3d a = dut.vertices[t[0]];
    const Eigen::Vector3d n = (dut.vertices[t[1]] - a).cross(dut.vertices[t[2]] - a).normalized();
    for (const auto& v : mesh.vertices) ASSERT_LE(n.dot(v - a), 1e-6);
  }
}

TEST(ConvexHullTest, RefusesFlatInput) {
  TriangleMesh flat;
  flat.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}};
  flat.triangles = {{0, 1, 2}, {1, 3, 2}};
  EXPECT_THROW(ConvexHull(flat), std::runtime_error);
}

}  // namespace
}  // namespace sati::planning::internal
