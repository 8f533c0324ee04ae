#include "fcl/mesh_loader.h"

#include <fstream>

#include <gtest/gtest.h>

#include "test_robot.h"

namespace sati::planning::internal {
namespace {

TEST(MeshLoaderTest, DropsTheLineElementsOfLink6) {
  const auto dut = LoadTriangleMesh(
      testing::RobotPath("meshes/franka_panda/collision/link6.obj"), Eigen::Vector3d::Ones());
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
