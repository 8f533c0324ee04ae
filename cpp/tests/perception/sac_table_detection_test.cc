/* DetectTableUnorganized's sample: the same cloud gives the same table, missing returns are
   passed over as if removed, the valid points are counted exactly, and the order of the
   points does not decide the plane. Clouds are packed float triples (the wire format). */
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "sati/perception/table_detection.h"
#include "synthetic_scene.h"

namespace sati::perception {
namespace {

using testing::RenderScene;
using testing::SceneBox;
using testing::SceneParams;

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

/* A rendered table with two boxes (its own missing returns, 3 %, left as NaN), every point
   of the image as one row, and its prior. */
struct Scene {
  std::vector<float> xyz;
  UpPrior prior;
};

Scene TableScene() {
  SceneParams params;
  params.boxes = {SceneBox{-0.15, 0.0, 0.3, 0.16, 0.08, 0.10}, SceneBox{0.15, 0.05, -0.6, 0.12, 0.07, 0.15}};
  const auto rendered = RenderScene(params);
  Scene out;
  for (const auto& p : rendered.cloud.xyz->points) out.xyz.insert(out.xyz.end(), {p.x, p.y, p.z});
  out.prior = ResolveUp(rendered.sensor_to_world, std::nullopt, SegmentParams{});
  return out;
}

PointView Row(const std::vector<float>& xyz) {
  return PointView(xyz.data(), 12, static_cast<std::uint32_t>(xyz.size() / 3), 1);
}

bool Finite(const float* p) { return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]); }

std::vector<float> WithoutMissing(const std::vector<float>& xyz) {
  std::vector<float> out;
  for (std::size_t i = 0; i < xyz.size(); i += 3)
    if (Finite(&xyz[i])) out.insert(out.end(), xyz.begin() + i, xyz.begin() + i + 3);
  return out;
}

/* xyz with about `share` of its points (picked at random) made missing returns. */
std::vector<float> Thinned(std::vector<float> xyz, double share, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::bernoulli_distribution drop(share);
  for (std::size_t i = 0; i < xyz.size(); i += 3)
    if (drop(rng)) xyz[i] = xyz[i + 1] = xyz[i + 2] = kNaN;
  return xyz;
}

/* The planes' angle (radians) and the offset of b's centroid from a's plane (metres). */
double Angle(const Table& a, const Table& b) { return std::acos(std::clamp(a.normal.dot(b.normal), -1.0, 1.0)); }
double Offset(const Table& a, const Table& b) { return std::abs(HeightAbove(a, b.centroid)); }

void ExpectSameTable(const TableDetection& a, const TableDetection& b) {
  ASSERT_TRUE(a.table.has_value()) << a.message;
  ASSERT_TRUE(b.table.has_value()) << b.message;
  EXPECT_EQ(a.table->coefficients, b.table->coefficients);
  EXPECT_EQ(a.table->inlier_count, b.table->inlier_count);
  EXPECT_EQ(a.table->hull, b.table->hull);
  EXPECT_EQ(a.table->confidence, b.table->confidence);
}

TEST(SacTableDetectionTest, TheSameCloudGivesTheSameTable) {
  const Scene scene = TableScene();
  const std::vector<float> flat = WithoutMissing(scene.xyz);
  const TableDetection first = DetectTableUnorganized(Row(flat), scene.prior, SegmentParams{});
  ExpectSameTable(first, DetectTableUnorganized(Row(flat), scene.prior, SegmentParams{}));
  /* The table (world z = 0) seen from the sensor. */
  EXPECT_LT(AngleToUp(first.table->normal, scene.prior), 0.01);
}

TEST(SacTableDetectionTest, MissingReturnsArePassedOverAsIfRemoved) {
  const Scene scene = TableScene();
  const std::vector<float> full = WithoutMissing(scene.xyz);
  const TableDetection reference = DetectTableUnorganized(Row(full), scene.prior, SegmentParams{});
  ASSERT_TRUE(reference.table.has_value()) << reference.message;
  for (double share : {0.0, 0.3, 0.7}) {
    /* The image's own 3 % of missing returns, plus `share` of the points. */
    const std::vector<float> thinned = Thinned(scene.xyz, share, 7);
    const TableDetection with_nan = DetectTableUnorganized(Row(thinned), scene.prior, SegmentParams{});
    const TableDetection removed = DetectTableUnorganized(Row(WithoutMissing(thinned)), scene.prior, SegmentParams{});
    SCOPED_TRACE("share " + std::to_string(share));
    ExpectSameTable(with_nan, removed);
    /* Fewer points, the same plane: within 0.5 deg and 3 mm of the full cloud's. */
    EXPECT_LT(Angle(*with_nan.table, *reference.table), 0.5 * M_PI / 180);
    EXPECT_LT(Offset(*reference.table, *with_nan.table), 0.003);
  }
}

TEST(SacTableDetectionTest, TheOrderOfThePointsDoesNotDecideThePlane) {
  const Scene scene = TableScene();
  const std::vector<float> flat = WithoutMissing(scene.xyz);
  const TableDetection reference = DetectTableUnorganized(Row(flat), scene.prior, SegmentParams{});
  ASSERT_TRUE(reference.table.has_value()) << reference.message;
  for (std::uint32_t seed : {1u, 2u, 3u}) {
    /* The points shuffled, and sorted by depth (the farthest first). */
    std::vector<std::size_t> order(flat.size() / 3);
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    if (seed == 3)
      std::sort(order.begin(), order.end(),
                [&flat](std::size_t a, std::size_t b) { return flat[3 * a + 2] > flat[3 * b + 2]; });
    else
      std::shuffle(order.begin(), order.end(), std::mt19937(seed));
    std::vector<float> moved;
    for (std::size_t i : order) moved.insert(moved.end(), flat.begin() + 3 * i, flat.begin() + 3 * i + 3);
    const TableDetection dut = DetectTableUnorganized(Row(moved), scene.prior, SegmentParams{});
    ASSERT_TRUE(dut.table.has_value()) << dut.message;
    SCOPED_TRACE("order " + std::to_string(seed));
    EXPECT_LT(Angle(*dut.table, *reference.table), 0.5 * M_PI / 180);
    EXPECT_LT(Offset(*reference.table, *dut.table), 0.003);
    EXPECT_NEAR(dut.table->inlier_count, reference.table->inlier_count, 0.01 * reference.table->inlier_count);
  }
}

/* The support needed, as the no-table message states it: "... (N points) ...". */
long NeededPoints(const std::string& message) {
  const auto open = message.find(" % of the valid points (");
  if (open == std::string::npos) return -1;
  return std::stol(message.substr(open + std::string(" % of the valid points (").size()));
}

TEST(SacTableDetectionTest, ValidPointsAreCountedExactly) {
  /* A wall 2 m ahead of the camera (no upward-facing plane): the message names the support
     a table would need, 5 % of the valid points. */
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::normal_distribution<float> noise(0.0f, 0.003f);
  std::vector<float> wall;
  for (int i = 0; i < 123457; ++i) wall.insert(wall.end(), {u(rng), u(rng), 2.0f + noise(rng)});
  for (double share : {0.0, 0.3}) {
    const std::vector<float> xyz = Thinned(wall, share, 11);
    const std::size_t valid = WithoutMissing(xyz).size() / 3;
    const UpPrior optical = ResolveUp(std::nullopt, std::nullopt, SegmentParams{});
    const TableDetection dut = DetectTableUnorganized(Row(xyz), optical, SegmentParams{});
    ASSERT_FALSE(dut.table.has_value());
    EXPECT_EQ(NeededPoints(dut.message), static_cast<long>(std::ceil(0.05 * valid))) << dut.message;
  }
}

TEST(SacTableDetectionTest, ASmallCloudIsUsedWhole) {
  /* Fewer points than params.sac_sample_points, a third of them missing: every valid one is
     in the sample, the plane is the table's. */
  SceneParams params;
  params.width = 80, params.height = 60, params.fx = params.fy = 65.6, params.cx = 39.5, params.cy = 29.5;
  const auto rendered = RenderScene(params);
  std::vector<float> xyz;
  for (const auto& p : rendered.cloud.xyz->points) xyz.insert(xyz.end(), {p.x, p.y, p.z});
  xyz = Thinned(xyz, 0.3, 3);
  const UpPrior prior = ResolveUp(rendered.sensor_to_world, std::nullopt, SegmentParams{});
  const TableDetection dut = DetectTableUnorganized(Row(xyz), prior, SegmentParams{});
  ASSERT_TRUE(dut.table.has_value()) << dut.message;
  EXPECT_LT(AngleToUp(dut.table->normal, prior), 0.02);
  ExpectSameTable(dut, DetectTableUnorganized(Row(WithoutMissing(xyz)), prior, SegmentParams{}));
}

}  // namespace
}  // namespace sati::perception
