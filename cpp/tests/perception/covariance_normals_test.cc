/* SATI's covariance normals against pcl::IntegralImageNormalEstimation, whose computation
   they repeat with another eigen solver. */
#include <cmath>
#include <cstring>
#include <filesystem>
#include <random>

#include <gtest/gtest.h>
#include <pcl/features/integral_image_normal.h>
#include <pcl/io/pcd_io.h>

#include "sati/perception/covariance_normals.h"
#include "../../src/perception/covariance_windows.h"
#include "sati/perception/organized_cloud.h"
#include "synthetic_scene.h"

namespace sati::perception {
namespace {

using testing::RenderScene;
using testing::SceneBox;
using testing::SceneParams;

pcl::PointCloud<pcl::Normal> PclNormals(const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& cloud, float smoothing,
                                        float factor) {
  pcl::IntegralImageNormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
  ne.setNormalEstimationMethod(ne.COVARIANCE_MATRIX);
  ne.setMaxDepthChangeFactor(factor);
  ne.setNormalSmoothingSize(smoothing);
  ne.setDepthDependentSmoothing(true);
  ne.setInputCloud(cloud);
  pcl::PointCloud<pcl::Normal> out;
  ne.compute(out);
  return out;
}

/* The same points have a normal, the normals agree within 0.5 deg on 99.5 % of them (the
   rest: windows whose two smallest eigenvalues nearly tie, where PCL's float roots are
   imprecise), and the curvatures within 1e-3 on 99.5 %. */
void ExpectAgreement(const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& cloud) {
  pcl::PointCloud<pcl::Normal> dut;
  EstimateCovarianceNormals(*cloud, 5.0f, 0.02f, dut);
  const pcl::PointCloud<pcl::Normal> ref = PclNormals(cloud, 5.0f, 0.02f);
  ASSERT_EQ(dut.size(), ref.size());
  EXPECT_EQ(dut.width, cloud->width);
  EXPECT_EQ(dut.height, cloud->height);
  std::size_t valid = 0, close = 0, curvature_close = 0, mismatched = 0;
  for (std::size_t i = 0; i < ref.size(); ++i) {
    const bool has_ref = std::isfinite(ref[i].normal_x), has_dut = std::isfinite(dut[i].normal_x);
    if (has_ref != has_dut) {
      ++mismatched;
      continue;
    }
    if (!has_ref) continue;
    ++valid;
    const double cos = dut[i].getNormalVector3fMap().dot(ref[i].getNormalVector3fMap());
    close += cos >= std::cos(0.5 * M_PI / 180.0);
    curvature_close += std::abs(dut[i].curvature - ref[i].curvature) <= 1e-3;
  }
  ASSERT_GT(valid, ref.size() / 2);
  EXPECT_LE(mismatched, valid / 1000);
  EXPECT_GE(close, 0.995 * valid);
  EXPECT_GE(curvature_close, 0.995 * valid);
}

TEST(CovarianceNormalsTest, AgreesWithPclOnASyntheticTabletop) {
  SceneParams scene;
  scene.boxes = {SceneBox{0.1, 0.05, 0.4, 0.12, 0.08, 0.1}, SceneBox{-0.2, -0.1, -0.3, 0.06, 0.06, 0.15}};
  const auto rendered = RenderScene(scene);
  ExpectAgreement(DecimateOrganized(*rendered.cloud.xyz, 4));
}

TEST(CovarianceNormalsTest, AgreesWithPclOnTheRealFloorFrame) {
  const char* path = SATI_SHARED_DATA_DIR "/frame_20121214T142256.068683.pcd";
  if (!std::filesystem::exists(path))
    GTEST_SKIP() << "shared data file " << path << " is absent (../shared/data is not mounted)";
  pcl::PointCloud<pcl::PointXYZ> cloud;
  ASSERT_EQ(pcl::io::loadPCDFile(path, cloud), 0);
  ExpectAgreement(DecimateOrganized(cloud, 4));
}

TEST(CovarianceNormalsTest, BorderMissingReturnsAndTinyCloudsHaveNoNormal) {
  pcl::PointCloud<pcl::PointXYZ> cloud(20, 20);
  for (std::size_t r = 0; r < 20; ++r)
    for (std::size_t c = 0; c < 20; ++c) cloud.points[r * 20 + c] = pcl::PointXYZ(0.01f * c, 0.01f * r, 1.0f);
  cloud.points[10 * 20 + 10].z = std::numeric_limits<float>::quiet_NaN();
  pcl::PointCloud<pcl::Normal> dut;
  EstimateCovarianceNormals(cloud, 5.0f, 0.02f, dut);
  EXPECT_FALSE(std::isfinite(dut.points[2 * 20 + 10].normal_x));   // border
  EXPECT_FALSE(std::isfinite(dut.points[10 * 20 + 10].normal_x));  // missing return
  ASSERT_TRUE(std::isfinite(dut.points[7 * 20 + 14].normal_z));
  EXPECT_NEAR(dut.points[7 * 20 + 14].normal_z, -1.0, 1e-5);       // a plane facing the sensor
  EXPECT_NEAR(dut.points[7 * 20 + 14].curvature, 0.0, 1e-6);
  pcl::PointCloud<pcl::PointXYZ> tiny(3, 3, pcl::PointXYZ(0, 0, 1));
  EstimateCovarianceNormals(tiny, 5.0f, 0.02f, dut);
  ASSERT_EQ(dut.size(), 9u);
  for (const auto& n : dut.points) EXPECT_FALSE(std::isfinite(n.normal_x));
}

/* The vectorised path (AVX2, when the CPU has it) gives the scalar path's normals to the bit:
   on the synthetic tabletop and the real floor frame at decimations 2 and 4, with 0, 5 and 30 %
   of the returns missing (windows of every size near the holes) and two smoothing sizes. */
TEST(CovarianceNormalsTest, VectorisedAndScalarPathsAgreeToTheBit) {
  std::vector<pcl::PointCloud<pcl::PointXYZ>::ConstPtr> clouds;
  SceneParams scene;
  scene.boxes = {SceneBox{0.1, 0.05, 0.4, 0.12, 0.08, 0.1}, SceneBox{-0.2, -0.1, -0.3, 0.06, 0.06, 0.15}};
  const auto rendered = RenderScene(scene);
  std::vector<pcl::PointCloud<pcl::PointXYZ>> full{*rendered.cloud.xyz};
  pcl::PointCloud<pcl::PointXYZ> floor;
  const char* path = SATI_SHARED_DATA_DIR "/frame_20121214T142256.068683.pcd";
  if (std::filesystem::exists(path) && pcl::io::loadPCDFile(path, floor) == 0) full.push_back(floor);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  for (const auto& cloud : full)
    for (int decimation : {2, 4})
      for (float missing : {0.0f, 0.05f, 0.3f}) {
        pcl::PointCloud<pcl::PointXYZ> holed = cloud;
        for (auto& p : holed.points)
          if (unit(rng) < missing) p.z = std::numeric_limits<float>::quiet_NaN();
        clouds.push_back(DecimateOrganized(holed, decimation));
      }
  std::size_t compared = 0;
  for (const auto& cloud : clouds)
    for (float smoothing : {5.0f, 7.5f}) {
      pcl::PointCloud<pcl::Normal> vectorised, scalar;
      internal::EstimateCovarianceNormals(*cloud, smoothing, 0.02f, vectorised, true);
      internal::EstimateCovarianceNormals(*cloud, smoothing, 0.02f, scalar, false);
      ASSERT_EQ(vectorised.size(), scalar.size());
      for (std::size_t i = 0; i < scalar.size(); ++i) {
        const pcl::Normal &v = vectorised.points[i], &s = scalar.points[i];
        const float got[4] = {v.normal_x, v.normal_y, v.normal_z, v.curvature};
        const float want[4] = {s.normal_x, s.normal_y, s.normal_z, s.curvature};
        ASSERT_EQ(std::memcmp(got, want, sizeof got), 0)
            << "point " << i << " of a " << cloud->width << " x " << cloud->height << " cloud: " << got[0] << " "
            << got[1] << " " << got[2] << " " << got[3] << " vs " << want[0] << " " << want[1] << " " << want[2]
            << " " << want[3];
        compared += std::isfinite(scalar.points[i].normal_x);
      }
    }
  EXPECT_GT(compared, 100000u);
}

}  // namespace
}  // namespace sati::perception
