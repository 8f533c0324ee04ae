#include "sati/perception/point_view.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "sati/perception/object_extraction.h"
#include "sati/perception/segmenter.h"
#include "synthetic_scene.h"

namespace sati::perception {
namespace {

using testing::RenderScene;
using testing::SceneBox;
using testing::SceneParams;

/* The cloud as the wire sends it: packed float triples, one byte off alignment (a msgpack bin
   starts anywhere), with every missing return spelled differently (NaN, +inf, -inf in any
   coordinate): the view must treat them as PCL's all-NaN points. */
std::vector<unsigned char> WireBytes(const pcl::PointCloud<pcl::PointXYZ>& cloud) {
  std::vector<unsigned char> bytes(1 + 12 * cloud.size());
  const float inf = std::numeric_limits<float>::infinity();
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    float p[3] = {cloud.points[i].x, cloud.points[i].y, cloud.points[i].z};
    if (!std::isfinite(p[2])) {
      p[0] = p[1] = p[2] = 1.0f;
      p[i % 3] = i % 2 == 0 ? inf : (i % 5 == 0 ? -inf : std::numeric_limits<float>::quiet_NaN());
    }
    std::memcpy(&bytes[1 + 12 * i], p, sizeof p);
  }
  return bytes;
}

SceneParams TwoBoxes() {
  SceneParams scene;
  scene.boxes = {SceneBox{-0.15, 0.0, 0.3, 0.16, 0.08, 0.10}, SceneBox{0.15, 0.05, 0.8, 0.12, 0.07, 0.15}};
  return scene;
}

TEST(PointViewTest, ReadsPackedUnalignedTriplesAndPclClouds) {
  const float xyz[7] = {0.0f, 1.0f, 2.0f, 3.0f, 4.0f, std::numeric_limits<float>::infinity(), 6.0f};
  unsigned char bytes[1 + sizeof xyz];
  std::memcpy(bytes + 1, xyz, sizeof xyz);
  const PointView dut(bytes + 1, 12, 2, 1);
  EXPECT_EQ(dut.size(), 2u);
  EXPECT_FALSE(dut.isOrganized());
  EXPECT_FLOAT_EQ(dut[0].y(), 1.0f);
  EXPECT_FLOAT_EQ(dut.z(1), std::numeric_limits<float>::infinity());
  EXPECT_TRUE(dut.Finite(0));
  EXPECT_FALSE(dut.Finite(1));
  pcl::PointCloud<pcl::PointXYZ> cloud(3, 2);
  cloud.at(2, 1).z = 7.0f;
  const PointView view(cloud);
  EXPECT_TRUE(view.isOrganized());
  EXPECT_EQ(view.width(), 3u);
  EXPECT_FLOAT_EQ(view[5].z(), 7.0f);
}

/* The band of a wire buffer (the vectorised loops, 8 and 4 points at a time, and the scalar
   tail) is exactly the points whose float height n . p + d, computed in that order, lies in
   the band: heights spread around both limits, missing returns spelled as NaN and +-inf in
   any coordinate, sizes that leave every tail length, one byte off alignment. */
TEST(PointViewTest, BandOfTheWireBufferIsExactlyThePointsInTheBand) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  Table table;
  table.coefficients << 0.2, -0.6, -0.7745967, 0.9;
  table.coefficients.head<3>().normalize();
  const Eigen::Vector3f n = table.coefficients.head<3>().cast<float>();
  const auto d = static_cast<float>(table.coefficients[3]);
  SegmentParams params;
  const auto lo = static_cast<float>(params.object_min_height), hi = static_cast<float>(params.object_max_height);
  const float bad[3] = {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity(),
                        -std::numeric_limits<float>::infinity()};
  std::size_t in_band = 0;
  for (std::size_t size : {1u, 7u, 8u, 9u, 15u, 1003u, 4096u, 30001u}) {
    std::vector<unsigned char> bytes(1 + 12 * size);
    std::vector<int> expected;
    for (std::size_t i = 0; i < size; ++i) {
      /* A point at a chosen height above the plane: around lo, around hi, or anywhere. */
      const float target = i % 3 == 0 ? lo + 1e-3f * u(rng) : (i % 3 == 1 ? hi + 1e-3f * u(rng) : u(rng));
      Eigen::Vector3f p(u(rng), u(rng), 1.5f + u(rng));
      p += (target - (n.dot(p) + d)) * n;
      if (i % 17 == 5) p[static_cast<int>(i % 3)] = bad[i % 3];
      std::memcpy(&bytes[1 + 12 * i], p.data(), 12);
      const float h = n.x() * p.x() + n.y() * p.y() + n.z() * p.z() + d;
      if (h >= lo && h <= hi) expected.push_back(static_cast<int>(i));
    }
    const PointView view(bytes.data() + 1, 12, static_cast<std::uint32_t>(size), 1);
    EXPECT_EQ(ExtractBandPoints(view, table, params), expected) << size << " points";
    in_band += expected.size();
  }
  EXPECT_GT(in_band, 10000u);
}

/* The segment op reads the request buffer in place: the same band, objects and boxes as the
   converted PCL cloud, to the bit. */
TEST(PointViewTest, SegmentOnTheWireBufferEqualsSegmentOnTheConvertedCloud) {
  const auto rendered = RenderScene(TwoBoxes());
  const auto& cloud = *rendered.cloud.xyz;
  const std::vector<unsigned char> wire = WireBytes(cloud);
  const PointView view(wire.data() + 1, 12, cloud.width, cloud.height);
  const SegmentParams params;
  const SegmentResult expected = Segment(rendered.cloud, rendered.sensor_to_world, params);
  const SegmentResult dut = Segment(view, nullptr, rendered.sensor_to_world, params);
  ASSERT_EQ(expected.status, SegmentStatus::kOk);
  ASSERT_EQ(dut.status, SegmentStatus::kOk);
  EXPECT_EQ(dut.table.coefficients, expected.table.coefficients);
  EXPECT_EQ(ExtractBandPoints(view, expected.table, params).size(), ExtractBandPoints(cloud, expected.table, params).size());
  ASSERT_EQ(dut.objects.size(), 2u);
  ASSERT_EQ(dut.objects.size(), expected.objects.size());
  for (std::size_t i = 0; i < dut.objects.size(); ++i) {
    EXPECT_EQ(dut.objects[i].point_count, expected.objects[i].point_count);
    EXPECT_EQ(dut.objects[i].box.center, expected.objects[i].box.center);
    EXPECT_EQ(dut.objects[i].box.size, expected.objects[i].box.size);
  }
}

/* The unorganized path reads the view too: the finite points as one row. */
TEST(PointViewTest, UnorganizedSegmentOnTheWireBufferEqualsTheConvertedCloud) {
  const auto rendered = RenderScene(TwoBoxes());
  pcl::PointCloud<pcl::PointXYZ>::Ptr flat(new pcl::PointCloud<pcl::PointXYZ>);
  for (const auto& p : rendered.cloud.xyz->points)
    if (std::isfinite(p.z)) flat->push_back(p);
  const std::vector<unsigned char> wire = WireBytes(*flat);
  OrganizedCloud converted;
  converted.xyz = flat;
  const SegmentResult expected = Segment(converted, rendered.sensor_to_world, SegmentParams{});
  const SegmentResult dut = Segment(PointView(wire.data() + 1, 12, flat->width, 1), nullptr,
                                    rendered.sensor_to_world, SegmentParams{});
  ASSERT_EQ(dut.status, SegmentStatus::kOk);
  EXPECT_EQ(dut.method, "unorganized");
  EXPECT_EQ(dut.table.coefficients, expected.table.coefficients);
  ASSERT_EQ(dut.objects.size(), expected.objects.size());
  for (std::size_t i = 0; i < dut.objects.size(); ++i) EXPECT_EQ(dut.objects[i].box.center, expected.objects[i].box.center);
}

}  // namespace
}  // namespace sati::perception
