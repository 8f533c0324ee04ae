#include "sati/perception/object_extraction.h"

#include <algorithm>

#include <gtest/gtest.h>

#include "synthetic_scene.h"

namespace sati::perception {
namespace {

using testing::RenderScene;
using testing::SceneBox;
using testing::SceneParams;

struct Fixture {
  testing::RenderedScene rendered;
  Table table;
};

Fixture Prepare(const SceneParams& scene, const SegmentParams& params) {
  Fixture f{RenderScene(scene), {}};
  const auto small = DecimateOrganized(*f.rendered.cloud.xyz, params.plane_decimation);
  auto det = DetectTable(small, std::nullopt, params);
  if (!det.table) throw std::runtime_error(det.message);
  f.table = *det.table;
  return f;
}

TEST(ObjectExtractionTest, PrismKeepsOnlyPointsInHeightBandAboveHull) {
  SceneParams scene;
  scene.boxes = {SceneBox{0.0, 0.0, 0.0, 0.1, 0.1, 0.1}};
  SegmentParams params;
  const Fixture f = Prepare(scene, params);
  const std::vector<int> dut = ExtractBandPoints(*f.rendered.cloud.xyz, f.table, params);
  ASSERT_GT(dut.size(), 1000u);
  EXPECT_TRUE(std::is_sorted(dut.begin(), dut.end()));
  for (int i : dut) {
    const double h = HeightAbove(f.table, f.rendered.cloud.xyz->points[i].getVector3fMap().cast<double>());
    EXPECT_GE(h, params.object_min_height);
    EXPECT_LE(h, params.object_max_height);
  }
  /* A lower ceiling cuts the box's top off. */
  SegmentParams low = params;
  low.object_max_height = 0.05;
  EXPECT_LT(ExtractBandPoints(*f.rendered.cloud.xyz, f.table, low).size(), dut.size());
}

TEST(ObjectExtractionTest, OrganizedAndKdTreeClustersMatch) {
  SceneParams scene;
  scene.boxes = {SceneBox{-0.12, 0.0, 0.3, 0.1, 0.06, 0.08}, SceneBox{0.12, 0.05, 0.0, 0.08, 0.08, 0.12}};
  SegmentParams params;
  params.cluster_depth_scaled = false;  // the kd-tree has one tolerance for every depth
  const Fixture f = Prepare(scene, params);
  const auto candidates = ExtractBandPoints(*f.rendered.cloud.xyz, f.table, params);
  const auto organized = ClusterObjects(*f.rendered.cloud.xyz, candidates, params);
  params.clustering = ClusteringMethod::kKdTree;
  const auto kdtree = ClusterObjects(*f.rendered.cloud.xyz, candidates, params);
  ASSERT_EQ(organized.size(), 2u);
  ASSERT_EQ(kdtree.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    std::vector<int> common;
    std::set_intersection(organized[i].begin(), organized[i].end(), kdtree[i].begin(), kdtree[i].end(),
                          std::back_inserter(common));
    /* The organized components join image neighbours only, the kd-tree any close points:
       they may differ by a few stray points. */
    EXPECT_GE(common.size(), 0.98 * std::max(organized[i].size(), kdtree[i].size()));
  }
}

TEST(ObjectExtractionTest, ClusterSizeLimitsApply) {
  SceneParams scene;
  scene.boxes = {SceneBox{0.0, 0.0, 0.0, 0.1, 0.1, 0.1}};
  SegmentParams params;
  const Fixture f = Prepare(scene, params);
  const auto candidates = ExtractBandPoints(*f.rendered.cloud.xyz, f.table, params);
  params.max_cluster_size = 100;
  EXPECT_TRUE(ClusterObjects(*f.rendered.cloud.xyz, candidates, params).empty());
  EXPECT_TRUE(ClusterObjects(*f.rendered.cloud.xyz, {}, params).empty());
}

}  // namespace
}  // namespace sati::perception
