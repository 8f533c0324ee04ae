/* SATI's planar regions against pcl::OrganizedMultiPlaneSegmentation::segmentAndRefine, whose
   regions they repeat: the same regions, in the same order, with the same planes, centroids
   and inliers. */
#include <cmath>
#include <filesystem>
#include <random>

#include <gtest/gtest.h>
#include <pcl/io/pcd_io.h>
#include <pcl/segmentation/organized_multi_plane_segmentation.h>

#include "sati/perception/covariance_normals.h"
#include "sati/perception/organized_cloud.h"
#include "sati/perception/plane_regions.h"
#include "synthetic_scene.h"

namespace sati::perception {
namespace {

using testing::RenderScene;
using testing::SceneBox;
using testing::SceneParams;

struct Reference {
  std::vector<pcl::PlanarRegion<pcl::PointXYZ>, Eigen::aligned_allocator<pcl::PlanarRegion<pcl::PointXYZ>>> regions;
  std::vector<pcl::PointIndices> inliers;
};

Reference PclRegions(const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& cloud,
                     const pcl::PointCloud<pcl::Normal>::ConstPtr& normals, const PlaneRegionParams& p) {
  pcl::OrganizedMultiPlaneSegmentation<pcl::PointXYZ, pcl::Normal, pcl::Label> mps;
  mps.setMinInliers(p.min_inliers);
  mps.setAngularThreshold(p.angular_threshold);
  mps.setDistanceThreshold(p.distance_threshold);
  mps.setMaximumCurvature(p.maximum_curvature);
  mps.setInputNormals(normals);
  mps.setInputCloud(cloud);
  Reference ref;
  std::vector<pcl::ModelCoefficients> coefficients;
  std::vector<pcl::PointIndices> label_indices, contours;
  pcl::PointCloud<pcl::Label>::Ptr labels(new pcl::PointCloud<pcl::Label>);
  mps.segmentAndRefine(ref.regions, coefficients, ref.inliers, labels, label_indices, contours);
  return ref;
}

/* Returns the number of regions compared. */
std::size_t ExpectSameRegions(const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& cloud, const PlaneRegionParams& p) {
  pcl::PointCloud<pcl::Normal>::Ptr normals(new pcl::PointCloud<pcl::Normal>);
  EstimateCovarianceNormals(*cloud, 5.0f, 0.02f, *normals);
  const Reference ref = PclRegions(cloud, normals, p);
  const std::vector<PlaneRegion> dut = SegmentPlaneRegions(*cloud, *normals, p);
  EXPECT_EQ(dut.size(), ref.regions.size());
  for (std::size_t i = 0; i < std::min(dut.size(), ref.regions.size()); ++i) {
    EXPECT_EQ(dut[i].coefficients, ref.regions[i].getCoefficients()) << "region " << i;
    EXPECT_EQ(dut[i].centroid, ref.regions[i].getCentroid()) << "region " << i;
    EXPECT_EQ(dut[i].inliers.size(), ref.regions[i].getCount()) << "region " << i;
    EXPECT_EQ(dut[i].inliers, ref.inliers[i].indices) << "region " << i;
  }
  return ref.regions.size();
}

PlaneRegionParams SatiSettings() {
  PlaneRegionParams p;
  p.min_inliers = 62;
  p.angular_threshold = 0.07;
  p.distance_threshold = 0.02;
  p.maximum_curvature = 0.01;
  return p;
}

TEST(PlaneRegionsTest, SameAsPclOnSyntheticTabletops) {
  std::size_t regions = 0;
  for (std::uint32_t seed = 1; seed <= 3; ++seed) {
    SceneParams scene;
    scene.seed = seed;
    scene.dropout = 0.03 * seed;
    scene.boxes = {SceneBox{0.1, 0.05, 0.4, 0.12, 0.08, 0.1}, SceneBox{-0.2, -0.1, -0.3, 0.06, 0.06, 0.15}};
    const auto rendered = RenderScene(scene);
    regions += ExpectSameRegions(DecimateOrganized(*rendered.cloud.xyz, 4), SatiSettings());
    PlaneRegionParams loose = SatiSettings();  // more, smaller regions: the refinement grows several
    loose.min_inliers = 5;
    loose.maximum_curvature = 0.05;
    regions += ExpectSameRegions(DecimateOrganized(*rendered.cloud.xyz, 4), loose);
  }
  EXPECT_GE(regions, 6u);
}

TEST(PlaneRegionsTest, SameAsPclOnTheRealFrames) {
  std::size_t regions = 0;
  for (const char* name : {"frame_20121214T142256.068683.pcd", "table_scene_mug_stereo_textured.pcd"}) {
    const std::string path = std::string(SATI_SHARED_DATA_DIR) + "/" + name;
    if (!std::filesystem::exists(path))
      GTEST_SKIP() << "shared data file " << path << " is absent (../shared/data is not mounted)";
    pcl::PointCloud<pcl::PointXYZ> cloud;
    ASSERT_EQ(pcl::io::loadPCDFile(path, cloud), 0);
    for (int k : {2, 4, 5}) regions += ExpectSameRegions(DecimateOrganized(cloud, k), SatiSettings());
  }
  EXPECT_GE(regions, 6u);
}

/* Noise only, and a cloud of 2 x 2: few or no regions, the same as PCL's. */
TEST(PlaneRegionsTest, SameAsPclOnNoiseAndTinyClouds) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr noise(new pcl::PointCloud<pcl::PointXYZ>(64, 48));
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-0.5f, 0.5f);
  for (auto& p : noise->points) p.x = u(rng), p.y = u(rng), p.z = 1.5f + u(rng);
  PlaneRegionParams p = SatiSettings();
  p.min_inliers = 3;
  ExpectSameRegions(noise, p);
  pcl::PointCloud<pcl::PointXYZ>::Ptr tiny(new pcl::PointCloud<pcl::PointXYZ>(2, 2));
  for (auto& q : tiny->points) q.x = u(rng), q.y = u(rng), q.z = 1.0f;
  pcl::PointCloud<pcl::Normal> normals(2, 2);
  EXPECT_TRUE(SegmentPlaneRegions(*tiny, normals, p).empty());
  pcl::PointCloud<pcl::PointXYZ> unorganized;
  unorganized.resize(4);
  EXPECT_THROW(SegmentPlaneRegions(unorganized, normals, p), std::invalid_argument);
}

}  // namespace
}  // namespace sati::perception
