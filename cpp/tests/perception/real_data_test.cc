/* The real recorded cloud of PCL's test data: a mug on a table, stereo with holes. */
#include <filesystem>

#include <gtest/gtest.h>
#include <pcl/io/pcd_io.h>

#include "sati/perception/segmenter.h"

namespace sati::perception {
namespace {

const char* kMugScene = SATI_SHARED_DATA_DIR "/table_scene_mug_stereo_textured.pcd";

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

}  // namespace
}  // namespace sati::perception
