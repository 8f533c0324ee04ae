#include "sati/perception/organized_cloud.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace sati::perception {
namespace {

constexpr float kNan = std::numeric_limits<float>::quiet_NaN();

TEST(OrganizedCloudTest, MakeFromBuffersKeepsLayoutAndColours) {
  const std::vector<float> xyz = {0, 0, 1, 1, 0, 1, 0, 1, 1, kNan, kNan, kNan, 2, 2, 2, 3, 3, 3};
  const std::vector<std::uint8_t> rgb(18, 7);
  const OrganizedCloud dut = MakeOrganizedCloud(3, 2, xyz.data(), rgb.data());
  EXPECT_EQ(dut.width(), 3);
  EXPECT_EQ(dut.height(), 2);
  EXPECT_TRUE(dut.xyz->isOrganized());
  EXPECT_FLOAT_EQ(dut.xyz->at(1, 0).x, 1.0f);  // at(column, row)
  EXPECT_FLOAT_EQ(dut.xyz->at(1, 1).z, 2.0f);
  EXPECT_TRUE(dut.has_rgb());
  EXPECT_EQ(dut.rgb.size(), 18u);
  EXPECT_EQ(CountFinitePoints(*dut.xyz), 5u);
  EXPECT_THROW(MakeOrganizedCloud(0, 2, xyz.data(), nullptr), std::invalid_argument);
}

/* CountFinitePoints counts the points whose x, y and z are all finite (a NaN or an infinity in
   any one coordinate makes a missing return), on packed wire triples and PCL points of every
   length (the vectorised blocks and their scalar tails). */
TEST(OrganizedCloudTest, CountFinitePointsCountsEveryCoordinate) {
  std::mt19937 rng(7);
  const float bad[3] = {kNan, std::numeric_limits<float>::infinity(), -std::numeric_limits<float>::infinity()};
  for (std::size_t n : {1u, 3u, 4u, 5u, 7u, 8u, 9u, 16u, 17u, 100u, 1001u}) {
    std::vector<float> packed(3 * n);
    std::size_t expected = 0;
    for (std::size_t i = 0; i < n; ++i) {
      for (int k = 0; k < 3; ++k) packed[3 * i + k] = static_cast<float>(rng() % 2000) / 100.0f - 10.0f;
      if (rng() % 3 == 0) packed[3 * i + rng() % 3] = bad[rng() % 3];
      else ++expected;
    }
    EXPECT_EQ(CountFinitePoints(PointView(packed.data(), 12, static_cast<std::uint32_t>(n), 1)), expected) << n;
    pcl::PointCloud<pcl::PointXYZ> pcl_cloud;
    for (std::size_t i = 0; i < n; ++i) pcl_cloud.push_back(pcl::PointXYZ(packed[3 * i], packed[3 * i + 1], packed[3 * i + 2]));
    EXPECT_EQ(CountFinitePoints(pcl_cloud), expected) << n;
  }
}

TEST(OrganizedCloudTest, NonFinitePointsBecomeNanAndBuffersNeedNoAlignment) {
  /* Two points at an odd byte offset; the second has an infinite coordinate. */
  const float pts[6] = {1, 2, 3, 4, std::numeric_limits<float>::infinity(), 6};
  std::vector<unsigned char> bytes(1 + sizeof pts);
  std::memcpy(bytes.data() + 1, pts, sizeof pts);
  const OrganizedCloud dut = MakeOrganizedCloud(2, 1, bytes.data() + 1, nullptr);
  EXPECT_FLOAT_EQ(dut.xyz->points[0].y, 2.0f);
  EXPECT_TRUE(std::isnan(dut.xyz->points[1].x));
  EXPECT_TRUE(std::isnan(dut.xyz->points[1].z));
  EXPECT_FALSE(dut.has_rgb());
}

TEST(OrganizedCloudTest, AssignReusesStorageAndReplacesContents) {
  const std::vector<float> a(4 * 3 * 3, 1.0f), b(2 * 2 * 3, 2.0f);
  const std::vector<std::uint8_t> rgb(4 * 3 * 3, 9);
  OrganizedCloud dut;
  AssignOrganizedCloud(4, 3, a.data(), rgb.data(), dut);
  const pcl::PointXYZ* storage = dut.xyz->points.data();
  AssignOrganizedCloud(3, 4, a.data(), nullptr, dut);  // same count, other shape
  EXPECT_EQ(dut.xyz->points.data(), storage);
  EXPECT_EQ(dut.width(), 3);
  EXPECT_EQ(dut.height(), 4);
  EXPECT_FALSE(dut.has_rgb());
  AssignOrganizedCloud(2, 2, b.data(), nullptr, dut);
  EXPECT_EQ(dut.xyz->size(), 4u);
  EXPECT_FLOAT_EQ(dut.xyz->at(1, 1).z, 2.0f);
}

TEST(OrganizedCloudTest, DecimationPicksFirstFinitePointOfEachBlock) {
  /* 5 x 3 cloud, point value = its pixel index; pixel 0 is missing. */
  std::vector<float> xyz;
  for (int i = 0; i < 15; ++i) xyz.insert(xyz.end(), {float(i), 0.f, 1.f});
  xyz[0] = xyz[1] = xyz[2] = kNan;
  const OrganizedCloud cloud = MakeOrganizedCloud(5, 3, xyz.data(), nullptr);
  const auto dut = DecimateOrganized(*cloud.xyz, 2);
  ASSERT_EQ(dut->width, 3u);
  ASSERT_EQ(dut->height, 2u);
  EXPECT_FLOAT_EQ(dut->at(0, 0).x, 1.0f);   // block (0,0): pixel 0 missing, pixel 1 next
  EXPECT_FLOAT_EQ(dut->at(1, 0).x, 2.0f);
  EXPECT_FLOAT_EQ(dut->at(2, 0).x, 4.0f);   // a 1-wide block at the right border
  EXPECT_FLOAT_EQ(dut->at(0, 1).x, 10.0f);  // a 1-tall block at the bottom border
  EXPECT_THROW(DecimateOrganized(*cloud.xyz, 0), std::invalid_argument);
}

TEST(OrganizedCloudTest, DecimationOfAnAllMissingBlockIsNan) {
  const std::vector<float> xyz(4 * 4 * 3, kNan);
  const OrganizedCloud cloud = MakeOrganizedCloud(4, 4, xyz.data(), nullptr);
  const auto dut = DecimateOrganized(*cloud.xyz, 2);
  EXPECT_EQ(CountFinitePoints(*dut), 0u);
}

}  // namespace
}  // namespace sati::perception
