#include "sati/perception/segmenter.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "synthetic_scene.h"

namespace sati::perception {
namespace {

using testing::RenderScene;
using testing::SceneBox;
using testing::SceneCylinder;
using testing::SceneParams;

constexpr double kPi = 3.14159265358979323846;

/* Yaw difference modulo the box's 180-degree symmetry, in [0, pi/2]. */
double YawError(double a, double b) {
  double e = std::fmod(std::abs(a - b), kPi);
  return std::min(e, kPi - e);
}

const DetectedObject* Nearest(const SegmentResult& r, double x, double y) {
  const DetectedObject* best = nullptr;
  double best_d = std::numeric_limits<double>::infinity();
  for (const auto& o : r.objects) {
    const double d = std::hypot(o.box.center.x() - x, o.box.center.y() - y);
    if (d < best_d) best_d = d, best = &o;
  }
  return best;
}

struct AccuracyCase {
  double yaw, distance, elevation;
};

class BoxAccuracyTest : public ::testing::TestWithParam<AccuracyCase> {};

/* Fully visible boxes (issue 3 item 6): centroid <= 1 cm in the table plane, yaw <= 3 deg
   modulo the box's symmetry, size <= 1.5 cm. */
TEST_P(BoxAccuracyTest, BoxesMatchGroundTruth) {
  const AccuracyCase c = GetParam();
  SceneParams scene;
  scene.distance = c.distance;
  scene.elevation = c.elevation;
  scene.seed = static_cast<std::uint32_t>(1000 * c.yaw + 10 * c.distance);
  scene.boxes = {SceneBox{-0.15, 0.0, c.yaw, 0.16, 0.08, 0.10}, SceneBox{0.15, 0.05, c.yaw + 0.5, 0.12, 0.07, 0.15}};
  scene.cylinders = {SceneCylinder{0.0, 0.15, 0.035, 0.12}};
  const auto rendered = RenderScene(scene);
  const SegmentResult dut = Segment(rendered.cloud, rendered.sensor_to_world, SegmentParams{});
  ASSERT_EQ(dut.status, SegmentStatus::kOk) << dut.message;
  EXPECT_EQ(dut.frame, "world");
  EXPECT_NEAR(dut.table.normal.z(), 1.0, 1e-3);
  EXPECT_NEAR(dut.table.coefficients[3], 0.0, 0.005);
  ASSERT_EQ(dut.objects.size(), 3u);
  for (const auto& b : scene.boxes) {
    const DetectedObject* o = Nearest(dut, b.x, b.y);
    ASSERT_NE(o, nullptr);
    const double yaw = std::atan2(o->box.axes(1, 0), o->box.axes(0, 0));
    SCOPED_TRACE("box at " + std::to_string(b.x) + "," + std::to_string(b.y));
    EXPECT_LE(std::hypot(o->box.center.x() - b.x, o->box.center.y() - b.y), 0.01);
    EXPECT_LE(YawError(yaw, b.yaw), 3.0 * kPi / 180.0) << "yaw " << yaw;
    EXPECT_NEAR(o->box.size.x(), b.sx, 0.015);
    EXPECT_NEAR(o->box.size.y(), b.sy, 0.015);
    EXPECT_NEAR(o->box.size.z(), b.sz, 0.015);
    EXPECT_NEAR(o->box.center.z(), b.sz / 2, 0.01);
    EXPECT_NEAR(o->box.axes.col(2).z(), 1.0, 1e-3);
    ASSERT_TRUE(o->mean_color.has_value());
    EXPECT_NEAR(o->mean_color->x(), 200.0, 1.0);
  }
  const DetectedObject* cyl = Nearest(dut, 0.0, 0.15);
  EXPECT_LE(std::hypot(cyl->box.center.x(), cyl->box.center.y() - 0.15), 0.01);
  EXPECT_NEAR(cyl->box.size.z(), 0.12, 0.015);
}

INSTANTIATE_TEST_SUITE_P(YawsAndDistances, BoxAccuracyTest,
                         ::testing::Values(AccuracyCase{0.9, 0.6, 1.1}, AccuracyCase{0.0, 0.8, 0.9},
                                           AccuracyCase{0.4, 1.0, 0.9}, AccuracyCase{1.1, 1.3, 0.8},
                                           AccuracyCase{-0.7, 1.7, 0.7}, AccuracyCase{0.2, 2.0, 0.7}));

TEST(SegmentTest, TwoObjectsTwoCentimetresApartAreTwoClusters) {
  SceneParams scene;
  scene.boxes = {SceneBox{-0.06, 0.0, 0.0, 0.10, 0.06, 0.08}, SceneBox{0.06, 0.0, 0.0, 0.10, 0.06, 0.12}};
  const auto rendered = RenderScene(scene);
  const SegmentResult dut = Segment(rendered.cloud, rendered.sensor_to_world, SegmentParams{});
  ASSERT_EQ(dut.status, SegmentStatus::kOk) << dut.message;
  ASSERT_EQ(dut.objects.size(), 2u);
  EXPECT_NEAR(Nearest(dut, -0.06, 0)->box.center.x(), -0.06, 0.01);
  EXPECT_NEAR(Nearest(dut, 0.06, 0)->box.center.x(), 0.06, 0.01);
}

TEST(SegmentTest, EmptyTableGivesZeroObjectsAndTableEdgeNoObject) {
  SceneParams scene;
  scene.distance = 1.6;  // the whole table edge is in view
  const auto rendered = RenderScene(scene);
  const SegmentResult dut = Segment(rendered.cloud, rendered.sensor_to_world, SegmentParams{});
  ASSERT_EQ(dut.status, SegmentStatus::kOk) << dut.message;
  EXPECT_TRUE(dut.objects.empty()) << dut.objects.size() << " objects, first at "
                                   << dut.objects.front().box.center.transpose();
  EXPECT_GE(dut.table.hull.size(), 4u);
  for (const auto& v : dut.table.hull) {
    EXPECT_LE(std::abs(v.x()), scene.table_half_x + 0.02);
    EXPECT_LE(std::abs(v.y()), scene.table_half_y + 0.02);
    EXPECT_NEAR(v.z(), 0.0, 0.005);
  }
}

TEST(SegmentTest, WithoutPoseResultIsInSensorFrame) {
  SceneParams scene;
  scene.boxes = {SceneBox{0.0, 0.0, 0.3, 0.12, 0.08, 0.1}};
  const auto rendered = RenderScene(scene);
  const SegmentResult dut = Segment(rendered.cloud, std::nullopt, SegmentParams{});
  ASSERT_EQ(dut.status, SegmentStatus::kOk) << dut.message;
  EXPECT_EQ(dut.frame, "sensor");
  ASSERT_EQ(dut.objects.size(), 1u);
  /* The box centre, mapped to the world, is the true one. */
  const Eigen::Vector3d world = rendered.sensor_to_world * dut.objects[0].box.center;
  EXPECT_LE(std::hypot(world.x(), world.y()), 0.01);
  /* The normal points to the sensor (the origin). */
  EXPECT_LT(dut.table.normal.dot(dut.table.centroid), 0.0);
}

TEST(SegmentTest, KdTreeAndOrganizedClusteringAgree) {
  SceneParams scene;
  scene.boxes = {SceneBox{-0.15, 0.0, 0.2, 0.16, 0.08, 0.10}, SceneBox{0.15, 0.05, 0.7, 0.12, 0.07, 0.15}};
  scene.cylinders = {SceneCylinder{0.0, 0.15, 0.035, 0.12}};
  const auto rendered = RenderScene(scene);
  SegmentParams organized;
  organized.cluster_depth_scaled = false;  // the kd-tree has one tolerance for every depth
  SegmentParams kdtree = organized;
  kdtree.clustering = ClusteringMethod::kKdTree;
  const auto a = Segment(rendered.cloud, rendered.sensor_to_world, organized);
  const auto b = Segment(rendered.cloud, rendered.sensor_to_world, kdtree);
  ASSERT_EQ(a.objects.size(), b.objects.size());
  for (std::size_t i = 0; i < a.objects.size(); ++i) {
    /* Organized components join only image neighbours: a few stray points may differ. */
    EXPECT_NEAR(a.objects[i].point_count, b.objects[i].point_count, 0.02 * b.objects[i].point_count);
    EXPECT_LE((a.objects[i].box.center - b.objects[i].box.center).norm(), 0.003);
  }
}

TEST(SegmentTest, AllNanCloudIsNoValidPoints) {
  const std::vector<float> xyz(64 * 48 * 3, std::numeric_limits<float>::quiet_NaN());
  const auto cloud = MakeOrganizedCloud(64, 48, xyz.data(), nullptr);
  const auto dut = Segment(cloud, std::nullopt, SegmentParams{});
  EXPECT_EQ(dut.status, SegmentStatus::kNoValidPoints);
  EXPECT_NE(dut.message.find("no finite point"), std::string::npos);
}

TEST(SegmentTest, CloudWithoutPlaneIsNoTable) {
  /* A sphere seen from its centre: no planar region anywhere. */
  std::vector<float> xyz;
  for (int v = 0; v < 240; ++v)
    for (int u = 0; u < 320; ++u) {
      Eigen::Vector3d d((u - 159.5) / 262.0, (v - 119.5) / 262.0, 1.0);
      d = d.normalized() * 1.5;
      xyz.insert(xyz.end(), {float(d.x()), float(d.y()), float(d.z())});
    }
  const auto cloud = MakeOrganizedCloud(320, 240, xyz.data(), nullptr);
  const auto dut = Segment(cloud, std::nullopt, SegmentParams{});
  EXPECT_EQ(dut.status, SegmentStatus::kNoTable);
  EXPECT_NE(dut.message.find("planar region"), std::string::npos) << dut.message;
}

TEST(SegmentTest, PlaneNotFacingUpIsNoTable) {
  SceneParams scene;
  const auto rendered = RenderScene(scene);
  /* Claim the camera is rolled 90 degrees: the table's normal is then horizontal. */
  Eigen::Isometry3d tilted = rendered.sensor_to_world;
  tilted.linear() = tilted.linear() * Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  tilted.linear() = Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitX()).toRotationMatrix() * rendered.sensor_to_world.linear();
  const auto dut = Segment(rendered.cloud, tilted, SegmentParams{});
  EXPECT_EQ(dut.status, SegmentStatus::kNoTable);
  EXPECT_NE(dut.message.find("no upward-facing plane"), std::string::npos) << dut.message;
}

TEST(SegmentTest, BadInputsThrowWithMessages) {
  SceneParams scene;
  scene.width = 64, scene.height = 48, scene.fx = scene.fy = 52.5, scene.cx = 31.5, scene.cy = 23.5;
  const auto rendered = RenderScene(scene);
  Eigen::Isometry3d bad = rendered.sensor_to_world;
  bad.translation().x() = std::numeric_limits<double>::quiet_NaN();
  try {
    Segment(rendered.cloud, bad, SegmentParams{});
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("sensor_to_world"), std::string::npos);
  }
  SegmentParams params;
  params.object_min_height = 0.6;
  try {
    Segment(rendered.cloud, std::nullopt, params);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("object_min_height"), std::string::npos);
  }
  OrganizedCloud empty;
  EXPECT_THROW(Segment(empty, std::nullopt, SegmentParams{}), std::invalid_argument);
}

TEST(SegmentTest, TimingListsEveryStageEndingWithTotal) {
  SceneParams scene;
  scene.boxes = {SceneBox{}};
  const auto rendered = RenderScene(scene);
  const auto dut = Segment(rendered.cloud, rendered.sensor_to_world, SegmentParams{});
  std::vector<std::string> names;
  for (const auto& [name, ms] : dut.timing_ms) {
    names.push_back(name);
    EXPECT_GE(ms, 0.0);
  }
  EXPECT_EQ(names, (std::vector<std::string>{"decimate", "normals", "planes", "hull", "band", "clustering",
                                             "boxes", "total"}));
}

/* The organized cloud's finite points as one row: the unorganized path. */
OrganizedCloud Flatten(const OrganizedCloud& in) {
  std::vector<float> xyz;
  for (const auto& p : in.xyz->points)
    if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z)) xyz.insert(xyz.end(), {p.x, p.y, p.z});
  return MakeOrganizedCloud(static_cast<int>(xyz.size() / 3), 1, xyz.data(), nullptr);
}

TEST(SegmentTest, UnorganizedCloudGivesTheSameBoxes) {
  SceneParams scene;
  scene.distance = 1.1;
  scene.boxes = {SceneBox{-0.15, 0.0, 0.3, 0.16, 0.08, 0.10}, SceneBox{0.15, 0.05, -0.6, 0.12, 0.07, 0.15}};
  const auto rendered = RenderScene(scene);
  const SegmentResult dut = Segment(Flatten(rendered.cloud), rendered.sensor_to_world, SegmentParams{});
  ASSERT_EQ(dut.status, SegmentStatus::kOk) << dut.message;
  EXPECT_EQ(dut.method, "unorganized");
  EXPECT_NEAR(dut.table.normal.z(), 1.0, 2e-3);
  EXPECT_NEAR(dut.table.coefficients[3], 0.0, 0.005);
  ASSERT_EQ(dut.objects.size(), 2u);
  for (const auto& b : scene.boxes) {
    const DetectedObject* o = Nearest(dut, b.x, b.y);
    ASSERT_NE(o, nullptr);
    EXPECT_LE(std::hypot(o->box.center.x() - b.x, o->box.center.y() - b.y), 0.01);
    EXPECT_NEAR(o->box.size.z(), b.sz, 0.015);
  }
  std::vector<std::string> names;
  for (const auto& [name, ms] : dut.timing_ms) names.push_back(name);
  EXPECT_EQ(names.front(), "sample");
}

TEST(SegmentTest, LowStepsAreNotObjectsButTheMinimumIsAParameter) {
  /* A 1.2 cm high mat (a rug edge, a floor step) and a 10 cm box. */
  SceneParams scene;
  scene.noise = false;
  scene.boxes = {SceneBox{-0.2, 0.0, 0.0, 0.3, 0.2, 0.012}, SceneBox{0.2, 0.0, 0.0, 0.1, 0.08, 0.10}};
  const auto rendered = RenderScene(scene);
  const SegmentResult dut = Segment(rendered.cloud, rendered.sensor_to_world, SegmentParams{});
  ASSERT_EQ(dut.status, SegmentStatus::kOk) << dut.message;
  ASSERT_EQ(dut.objects.size(), 1u);
  EXPECT_NEAR(dut.objects[0].box.size.z(), 0.10, 0.01);
  SegmentParams low;
  low.object_min_height = 0.005;
  EXPECT_EQ(Segment(rendered.cloud, rendered.sensor_to_world, low).objects.size(), 2u);
}

TEST(SegmentTest, ObjectPartlyOutsideTheHullIsWhole) {
  /* A box overhanging the table's back edge by half its length: its points beyond the edge
     hang over the floor but still belong to it. */
  SceneParams scene;
  scene.distance = 1.2;
  scene.boxes = {SceneBox{0.0, 0.5, 0.0, 0.12, 0.16, 0.10}};
  const auto rendered = RenderScene(scene);
  const SegmentResult dut = Segment(rendered.cloud, rendered.sensor_to_world, SegmentParams{});
  ASSERT_EQ(dut.status, SegmentStatus::kOk) << dut.message;
  ASSERT_EQ(dut.objects.size(), 1u);
  EXPECT_NEAR(dut.objects[0].box.size.y(), 0.12, 0.02);
  EXPECT_NEAR(std::max(dut.objects[0].box.size.x(), dut.objects[0].box.size.y()), 0.16, 0.02);
  EXPECT_NEAR(dut.objects[0].box.center.y(), 0.5, 0.02);
}

}  // namespace
}  // namespace sati::perception
