/* ClusterObjects' organized method against the pixel graph it stands for: two candidates that
   are image neighbours are one object when the later one is within the (depth-scaled)
   tolerance of the other; the components of that graph, searched pixel by pixel here. */
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "sati/perception/object_extraction.h"

namespace sati::perception {
namespace {

bool Near(const pcl::PointXYZ& later, const pcl::PointXYZ& other, const SegmentParams& params) {
  float tol = static_cast<float>(params.cluster_tolerance);
  if (params.cluster_depth_scaled && later.z > 1.0f) tol *= later.z * later.z;
  const float dx = later.x - other.x, dy = later.y - other.y, dz = later.z - other.z;
  return dx * dx + dy * dy + dz * dz < tol * tol;
}

/* Whether a component of these depths is kept: at least 3 and at most max_cluster_size
   pixels, and at least min_cluster_size, or with cluster_depth_scaled min_cluster_size / z^2 at
   its mean depth z > 1 m. */
bool Kept(const std::vector<float>& depths, const SegmentParams& params) {
  const double n = static_cast<double>(depths.size());
  if (n < 3 || n > params.max_cluster_size) return false;
  double sum = 0.0;
  for (float z : depths) sum += z;
  const double z = sum / n;
  return n >= params.min_cluster_size / (params.cluster_depth_scaled && z > 1.0 ? z * z : 1.0);
}

/* The components kept (Kept), each sorted, sorted by size (descending) then first pixel:
   ClusterObjects' order. */
std::vector<std::vector<int>> ReferenceComponents(const pcl::PointCloud<pcl::PointXYZ>& cloud,
                                                  const std::vector<bool>& candidate, const SegmentParams& params) {
  const int w = static_cast<int>(cloud.width), h = static_cast<int>(cloud.height);
  std::vector<int> label(cloud.size(), -1);
  std::vector<std::vector<int>> out;
  for (int start = 0; start < w * h; ++start) {
    if (!candidate[start] || label[start] >= 0) continue;
    std::vector<int> members{start}, stack{start};
    label[start] = start;
    while (!stack.empty()) {
      const int i = stack.back();
      stack.pop_back();
      const int r = i / w, c = i % w;
      const int next[4][2] = {{r, c - 1}, {r, c + 1}, {r - 1, c}, {r + 1, c}};
      for (const auto& rc : next) {
        if (rc[0] < 0 || rc[0] >= h || rc[1] < 0 || rc[1] >= w) continue;
        const int j = rc[0] * w + rc[1];
        if (!candidate[j] || label[j] >= 0) continue;
        const bool near = j > i ? Near(cloud[j], cloud[i], params) : Near(cloud[i], cloud[j], params);
        if (!near) continue;
        label[j] = start;
        members.push_back(j), stack.push_back(j);
      }
    }
    std::vector<float> depths;
    for (int i : members) depths.push_back(cloud[i].z);
    if (!Kept(depths, params)) continue;
    std::sort(members.begin(), members.end());
    out.push_back(members);
  }
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) {
    return a.size() != b.size() ? a.size() > b.size() : a.front() < b.front();
  });
  return out;
}

/* A depth image of smooth patches with steps between them and speckle, so that near and far
   neighbours are both common, seen from depth 0.6 to 2.2 m (the tolerance scales beyond 1 m). */
pcl::PointCloud<pcl::PointXYZ> PatchCloud(int w, int h, std::mt19937& rng) {
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  pcl::PointCloud<pcl::PointXYZ> cloud(w, h);
  const float base = 0.6f + 1.6f * unit(rng);
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c) {
      const float step = ((c / 7 + r / 5) % 3) * 0.03f;
      const float speckle = unit(rng) < 0.05f ? 0.05f * unit(rng) : 0.002f * unit(rng);
      const float z = base + step + speckle + 0.002f * static_cast<float>(c);
      cloud(c, r) = pcl::PointXYZ(0.004f * static_cast<float>(c) * z, 0.004f * static_cast<float>(r) * z, z);
    }
  return cloud;
}

/* Each pixel a candidate with probability density: the mask and the candidates' indices. */
struct Candidates {
  std::vector<bool> mask;
  std::vector<int> indices;
};
Candidates RandomCandidates(const pcl::PointCloud<pcl::PointXYZ>& cloud, float density, std::mt19937& rng) {
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  Candidates out{std::vector<bool>(cloud.size()), {}};
  for (int i = 0; i < static_cast<int>(cloud.size()); ++i)
    if ((out.mask[i] = unit(rng) < density)) out.indices.push_back(i);
  return out;
}

TEST(OrganizedClusteringTest, ComponentsAreThoseOfTheNearNeighbourGraph) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  SegmentParams params;
  params.min_cluster_size = 3;
  int compared = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const int w = 20 + trial % 37, h = 10 + trial % 23;
    const auto cloud = PatchCloud(w, h, rng);
    params.cluster_depth_scaled = trial % 2 == 0;
    params.cluster_tolerance = trial % 3 == 0 ? 0.004 : 0.01;
    const Candidates c = RandomCandidates(cloud, 0.4f + 0.55f * unit(rng), rng);
    const std::vector<int>& indices = c.indices;
    const auto expected = ReferenceComponents(cloud, c.mask, params);
    EXPECT_EQ(ClusterObjects(cloud, indices, params), expected) << "trial " << trial;
    /* The same candidates shuffled, with repeats, give the same objects. */
    std::vector<int> shuffled = indices;
    shuffled.insert(shuffled.end(), indices.begin(), indices.begin() + static_cast<std::ptrdiff_t>(indices.size() / 3));
    std::shuffle(shuffled.begin(), shuffled.end(), rng);
    EXPECT_EQ(ClusterObjects(cloud, shuffled, params), expected) << "trial " << trial;
    compared += static_cast<int>(expected.size());
  }
  EXPECT_GT(compared, 200);  // the scenes hold many components of many shapes
}

TEST(OrganizedClusteringTest, SmallComponentsAreKeptByTheirMeanDepth) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  SegmentParams params;
  params.cluster_depth_scaled = true;
  params.cluster_tolerance = 0.004;
  int compared = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const int w = 30 + trial % 29, h = 12 + trial % 17;
    const auto cloud = PatchCloud(w, h, rng);
    params.min_cluster_size = 6 + trial % 15;
    params.max_cluster_size = trial % 4 == 0 ? 40 : 1000000;
    const Candidates c = RandomCandidates(cloud, 0.3f + 0.6f * unit(rng), rng);
    const std::vector<int>& indices = c.indices;
    const auto expected = ReferenceComponents(cloud, c.mask, params);
    EXPECT_EQ(ClusterObjects(cloud, indices, params), expected) << "trial " << trial;
    compared += static_cast<int>(expected.size());
  }
  EXPECT_GT(compared, 100);
}

}  // namespace
}  // namespace sati::perception
