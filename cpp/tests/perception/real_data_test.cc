/* The real recorded cloud of PCL's test data: a mug on a table, stereo with holes. */
#include <filesystem>

#include <gtest/gtest.h>
#include <pcl/io/pcd_io.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>

#include "sati/perception/object_extraction.h"
#include "sati/perception/organized_cloud.h"
#include "sati/perception/segmenter.h"
#include "sati/perception/table_detection.h"

namespace sati::perception {
namespace {

const char* kMugScene = SATI_SHARED_DATA_DIR "/table_scene_mug_stereo_textured.pcd";
const char* kFloorFrame = SATI_SHARED_DATA_DIR "/frame_20121214T142256.068683.pcd";

OrganizedCloud LoadColoredPcd(const std::string& path) {
  pcl::PointCloud<pcl::PointXYZRGBA> in;
  if (pcl::io::loadPCDFile(path, in) != 0) throw std::runtime_error("cannot read " + path);
  OrganizedCloud out;
  out.xyz.reset(new pcl::PointCloud<pcl::PointXYZ>(in.width, in.height));
  out.xyz->is_dense = false;
  out.rgb.resize(3 * in.size());
  for (std::size_t i = 0; i < in.size(); ++i) {
    out.xyz->points[i].getVector3fMap() = in.points[i].getVector3fMap();
    out.rgb[3 * i] = in.points[i].r, out.rgb[3 * i + 1] = in.points[i].g, out.rgb[3 * i + 2] = in.points[i].b;
  }
  return out;
}

TEST(RealDataTest, MugSceneHasOneTableAndOneMugSizedObject) {
  if (!std::filesystem::exists(kMugScene))
    GTEST_SKIP() << "shared data file " << kMugScene << " is absent (../shared/data is not mounted)";
  const OrganizedCloud cloud = LoadColoredPcd(kMugScene);
  ASSERT_EQ(cloud.width(), 640);
  ASSERT_EQ(cloud.height(), 480);
  for (ClusteringMethod method : {ClusteringMethod::kOrganized, ClusteringMethod::kKdTree}) {
    SCOPED_TRACE(ToString(method));
    SegmentParams params;
    params.clustering = method;
    const SegmentResult dut = Segment(cloud, std::nullopt, params);
    ASSERT_EQ(dut.status, SegmentStatus::kOk) << dut.message;
    EXPECT_EQ(dut.frame, "sensor");
    EXPECT_GE(dut.table.hull.size(), 3u);
    /* The table covers more than 100k of the 307k pixels (inliers count decimated pixels). */
    EXPECT_GT(dut.table.inlier_count * params.plane_decimation * params.plane_decimation, 100000);
    ASSERT_EQ(dut.objects.size(), 1u);
    /* A mug: about 8-10 cm across (handle included: up to ~13 cm) and ~10 cm tall. */
    const Eigen::Vector3d size = dut.objects[0].box.size;
    EXPECT_GT(size.x(), 0.06);
    EXPECT_LT(size.x(), 0.16);
    EXPECT_GT(size.y(), 0.04);
    EXPECT_LT(size.y(), 0.14);
    EXPECT_GT(size.z(), 0.06);
    EXPECT_LT(size.z(), 0.16);
    /* The box stands on the table. */
    const double base = HeightAbove(dut.table, dut.objects[0].box.center) - size.z() / 2;
    EXPECT_NEAR(base, 0.0, 0.005);
    EXPECT_TRUE(dut.objects[0].mean_color.has_value());
  }
}

TEST(RealDataTest, GridClusteringMatchesPclEuclideanClusterExtraction) {
  /* The unorganized path's clustering (a voxel hash grid with union-find) against the
     reference it replaces, pcl::EuclideanClusterExtraction over a kd-tree, on the object band
     of a real Kinect floor frame (the laptop, the box, the cabinet, a wall: ~7 * 10^4 points).
     Same tolerance and size limits (no depth scaling: PCL's has one tolerance). */
  if (!std::filesystem::exists(kFloorFrame))
    GTEST_SKIP() << "shared data file " << kFloorFrame << " is absent (../shared/data is not mounted)";
  const OrganizedCloud cloud = LoadColoredPcd(kFloorFrame);
  SegmentParams params;
  params.cluster_depth_scaled = false;
  params.clustering = ClusteringMethod::kKdTree;
  const auto small = DecimateOrganized(*cloud.xyz, params.plane_decimation);
  const TableDetection det = DetectTable(small, std::nullopt, params);
  ASSERT_TRUE(det.table.has_value()) << det.message;
  const std::vector<int> band = ExtractBandPoints(*cloud.xyz, *det.table, params);
  ASSERT_GT(band.size(), 20000u);
  const auto dut = ClusterObjects(*cloud.xyz, band, params);

  pcl::EuclideanClusterExtraction<pcl::PointXYZ> reference;
  pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
  pcl::IndicesPtr indices(new pcl::Indices(band.begin(), band.end()));
  tree->setInputCloud(cloud.xyz, indices);
  reference.setSearchMethod(tree);
  reference.setClusterTolerance(params.cluster_tolerance);
  reference.setMinClusterSize(params.min_cluster_size);
  reference.setMaxClusterSize(params.max_cluster_size);
  reference.setInputCloud(cloud.xyz);
  reference.setIndices(indices);
  std::vector<pcl::PointIndices> expected;
  reference.extract(expected);
  ASSERT_GE(expected.size(), 3u);  // the laptop, the box and more
  /* As many clusters; every reference cluster of at least 1000 points (an object, not a
     fringe near the size limit) is one of ours with >= 99.5 % of the points in common, and the
     clusters hold the same points within 0.1 % (measured: 7 of 71 168 points differ, where two
     voxels' centroids fall either side of the tolerance while two of their points do not). */
  EXPECT_EQ(dut.size(), expected.size());
  std::size_t ours = 0, theirs = 0;
  for (const auto& c : dut) ours += c.size();
  for (const auto& e : expected) theirs += e.indices.size();
  EXPECT_NEAR(static_cast<double>(ours), static_cast<double>(theirs), 0.001 * theirs);
  for (const auto& e : expected) {
    if (e.indices.size() < 1000) continue;
    std::vector<int> want(e.indices.begin(), e.indices.end());
    std::sort(want.begin(), want.end());
    std::size_t best = 0, best_size = 0;
    for (const auto& c : dut) {
      std::vector<int> common;
      std::set_intersection(want.begin(), want.end(), c.begin(), c.end(), std::back_inserter(common));
      if (common.size() > best) best = common.size(), best_size = c.size();
    }
    EXPECT_GE(best, 0.995 * std::max(want.size(), best_size)) << "a reference cluster of " << want.size() << " points";
  }
}

}  // namespace
}  // namespace sati::perception
