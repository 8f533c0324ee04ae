#include "sati/perception/table_detection.h"

#include <cmath>

#include <gtest/gtest.h>

#include "synthetic_scene.h"

namespace sati::perception {
namespace {

using testing::RenderScene;
using testing::SceneParams;

TEST(TableDetectionTest, FindsTablePlaneFacingSensor) {
  SceneParams scene;
  const auto rendered = RenderScene(scene);
  SegmentParams params;
  const auto small = DecimateOrganized(*rendered.cloud.xyz, params.plane_decimation);
  const TableDetection dut = DetectTable(small, std::nullopt, params);
  ASSERT_TRUE(dut.table.has_value()) << dut.message;
  const Table& t = *dut.table;
  /* In the sensor frame: the normal is the world's +z seen from the camera. */
  const Eigen::Vector3d up = rendered.sensor_to_world.linear().transpose() * Eigen::Vector3d::UnitZ();
  EXPECT_GT(t.normal.dot(up), std::cos(0.01));
  EXPECT_NEAR(t.normal.norm(), 1.0, 1e-9);
  EXPECT_GT(t.coefficients[3], 0.0);  // the sensor origin is on the normal's side
  /* The plane passes through the world origin (on the table). */
  const Eigen::Vector3d origin = rendered.sensor_to_world.inverse() * Eigen::Vector3d::Zero();
  EXPECT_NEAR(HeightAbove(t, origin), 0.0, 0.003);
  EXPECT_NEAR(HeightAbove(t, t.centroid), 0.0, 0.003);
  EXPECT_GT(t.inlier_count, 10000);
  ASSERT_GE(t.hull.size(), 4u);
  /* Counter-clockwise about the normal, on the plane. */
  double area = 0.0;
  for (std::size_t i = 0; i < t.hull.size(); ++i) {
    area += t.hull[i].cross(t.hull[(i + 1) % t.hull.size()]).dot(t.normal);
    EXPECT_NEAR(HeightAbove(t, t.hull[i]), 0.0, 1e-4);
  }
  EXPECT_GT(area, 0.0);
  EXPECT_GE(dut.planes_found, 1);
}

TEST(TableDetectionTest, UpRequirementRejectsTiltedPlanes) {
  SceneParams scene;
  const auto rendered = RenderScene(scene);
  SegmentParams params;
  const auto small = DecimateOrganized(*rendered.cloud.xyz, params.plane_decimation);
  /* Claim "up" is the camera's x axis: no plane faces that way. */
  const TableDetection dut = DetectTable(small, Eigen::Vector3d::UnitX(), params);
  EXPECT_FALSE(dut.table.has_value());
  EXPECT_NE(dut.message.find("no upward-facing plane"), std::string::npos) << dut.message;
}

TEST(TableDetectionTest, RefusesTinyOrUnorganizedClouds) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr tiny(new pcl::PointCloud<pcl::PointXYZ>(2, 2));
  EXPECT_THROW(DetectTable(tiny, std::nullopt, SegmentParams{}), std::invalid_argument);
  pcl::PointCloud<pcl::PointXYZ>::Ptr flat(new pcl::PointCloud<pcl::PointXYZ>);
  flat->resize(100);
  EXPECT_THROW(DetectTable(flat, std::nullopt, SegmentParams{}), std::invalid_argument);
}

}  // namespace
}  // namespace sati::perception
