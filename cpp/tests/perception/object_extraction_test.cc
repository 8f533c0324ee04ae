#include "sati/perception/object_extraction.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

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

/* DropCutByImageEdge's rule pixel by pixel: the valid region's bounding rows and columns, each
   side an edge when its margin outermost lines are finite along a third of it, and a cluster
   dropped when one of its pixels is within margin of an edge side. */
std::vector<std::vector<int>> ReferenceDropCut(const PointView& cloud, const std::vector<std::vector<int>>& clusters,
                                               int margin) {
  if (margin <= 0 || clusters.empty() || !cloud.isOrganized()) return clusters;
  const int width = static_cast<int>(cloud.width()), height = static_cast<int>(cloud.height());
  auto finite = [&](int r, int c) { return cloud.Finite(static_cast<std::size_t>(r) * width + c); };
  auto row_has = [&](int r) {
    for (int c = 0; c < width; ++c)
      if (finite(r, c)) return true;
    return false;
  };
  auto col_has = [&](int c, int lo, int hi) {
    for (int r = lo; r <= hi; ++r)
      if (finite(r, c)) return true;
    return false;
  };
  int r0 = 0, r1 = height - 1, c0 = 0, c1 = width - 1;
  while (r0 < r1 && !row_has(r0)) ++r0;
  while (r1 > r0 && !row_has(r1)) --r1;
  while (c0 < c1 && !col_has(c0, r0, r1)) ++c0;
  while (c1 > c0 && !col_has(c1, r0, r1)) --c1;
  auto covered = [&](bool rows, int first, int step) {
    const int lo = rows ? c0 : r0, hi = rows ? c1 : r1;
    int hits = 0;
    for (int k = lo; k <= hi; ++k) {
      bool any = false;
      for (int m = 0; m < margin && !any; ++m) {
        const int line = first + step * m;
        if (line < (rows ? r0 : c0) || line > (rows ? r1 : c1)) break;
        any = rows ? finite(line, k) : finite(k, line);
      }
      hits += any;
    }
    return 3 * hits >= hi - lo + 1;
  };
  const bool top = covered(true, r0, 1), bottom = covered(true, r1, -1);
  const bool left = covered(false, c0, 1), right = covered(false, c1, -1);
  std::vector<std::vector<int>> out;
  for (const auto& cluster : clusters) {
    bool cut = cluster.empty() && (top || bottom || left || right);
    for (int i : cluster) {
      const int r = i / width, c = i % width;
      cut = cut || (top && r - r0 < margin) || (bottom && r1 - r < margin) || (left && c - c0 < margin) ||
            (right && c1 - c < margin);
    }
    if (!cut) out.push_back(cluster);
  }
  return out;
}

TEST(ObjectExtractionTest, DropCutByImageEdgeFollowsItsPixelRule) {
  /* Random images with missing bands along each side (full, ragged or none), holes, and no
     finite point at all; clusters of rectangles anywhere, ascending or shuffled, single pixels
     and empty ones; margins 1 to 6; packed triples (12-byte stride, read four at a time) and
     PCL points (16 bytes). */
  std::mt19937 rng(7);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  int dropped = 0, kept = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const int width = 8 + static_cast<int>(rng() % 60), height = 6 + static_cast<int>(rng() % 40);
    const int band[4] = {static_cast<int>(rng() % 6), static_cast<int>(rng() % 6), static_cast<int>(rng() % 12),
                         static_cast<int>(rng() % 12)};  // top, bottom, left, right
    const bool ragged = rng() % 2 == 0, empty_image = trial % 50 == 49;
    pcl::PointCloud<pcl::PointXYZ> cloud(width, height);
    std::vector<float> packed;
    for (int r = 0; r < height; ++r)
      for (int c = 0; c < width; ++c) {
        bool missing = r < band[0] || r >= height - band[1] || c < band[2] || c >= width - band[3] || rng() % 10 == 0;
        if (ragged && (r == band[0] || c == band[2] || c == width - 1 - band[3])) missing = missing || rng() % 2 == 0;
        missing = missing || empty_image;
        const int coord = static_cast<int>(rng() % 3);  // a point is missing with any one coordinate non-finite
        pcl::PointXYZ p(0.01f * c, 0.01f * r, 1.0f);
        if (missing) (coord == 0 ? p.x : coord == 1 ? p.y : p.z) = rng() % 2 ? nan : std::numeric_limits<float>::infinity();
        cloud.at(c, r) = p;
        packed.insert(packed.end(), {p.x, p.y, p.z});
      }
    std::vector<std::vector<int>> clusters;
    for (int k = 0; k < 6; ++k) {
      const int r_lo = static_cast<int>(rng() % height), c_lo = static_cast<int>(rng() % width);
      const int r_hi = std::min(height - 1, r_lo + static_cast<int>(rng() % 8)), c_hi = std::min(width - 1, c_lo + static_cast<int>(rng() % 12));
      std::vector<int> cluster;
      for (int r = r_lo; r <= r_hi; ++r)
        for (int c = c_lo; c <= c_hi; ++c)
          if (rng() % 4 != 0) cluster.push_back(r * width + c);
      if (k == 4 && !cluster.empty()) std::shuffle(cluster.begin(), cluster.end(), rng);
      if (k == 5) cluster.resize(std::min<std::size_t>(cluster.size(), trial % 3));  // empty or 1 or 2 pixels
      clusters.push_back(cluster);
    }
    const int margin = 1 + trial % 6;
    const auto expected = ReferenceDropCut(cloud, clusters, margin);
    EXPECT_EQ(DropCutByImageEdge(cloud, clusters, margin), expected) << "trial " << trial;
    const PointView view(packed.data(), 12, static_cast<std::uint32_t>(width), static_cast<std::uint32_t>(height));
    EXPECT_EQ(DropCutByImageEdge(view, clusters, margin), expected) << "trial " << trial << " (packed)";
    dropped += static_cast<int>(clusters.size() - expected.size()), kept += static_cast<int>(expected.size());
  }
  EXPECT_GT(dropped, 1000);  // both outcomes are exercised
  EXPECT_GT(kept, 1000);
}

TEST(ObjectExtractionTest, KeepObjectsOnTableKeepsClustersWithAPointOverTheHull) {
  /* A square table at z = 0; clusters above it, beside it, straddling its edge (kept by its one
     point over the hull), and far below it (projected onto it: kept), in input order. */
  pcl::PointCloud<pcl::PointXYZ> cloud;
  const auto add = [&cloud](float x, float y, float z) {
    cloud.push_back(pcl::PointXYZ(x, y, z));
    return static_cast<int>(cloud.size()) - 1;
  };
  Table table;
  table.normal = Eigen::Vector3d::UnitZ();
  table.coefficients = Eigen::Vector4d(0, 0, 1, 0);
  table.hull = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  const std::vector<int> above = {add(0.5f, 0.5f, 0.1f), add(0.6f, 0.5f, 0.1f)};
  const std::vector<int> beside = {add(1.5f, 0.5f, 0.1f), add(-0.2f, 0.5f, 0.05f), add(0.5f, 1.01f, 0.1f)};
  const std::vector<int> straddling = {add(1.2f, 0.5f, 0.1f), add(1.1f, 0.5f, 0.1f), add(0.99f, 0.5f, 0.1f)};
  const std::vector<int> below = {add(0.3f, 0.3f, -2.0f)};
  const std::vector<int> on_border = {add(1.0f, 0.5f, 0.1f)};
  const auto dut = KeepObjectsOnTable(cloud, {beside, above, straddling, below, on_border}, table);
  EXPECT_EQ(dut, (std::vector<std::vector<int>>{above, straddling, below, on_border}));
  table.hull.resize(2);
  EXPECT_THROW(KeepObjectsOnTable(cloud, {above}, table), std::invalid_argument);
}

}  // namespace
}  // namespace sati::perception
