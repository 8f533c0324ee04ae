/* ClusterObjects with ClusteringMethod::kKdTree against a brute-force reference of its rule:
   voxels tolerance / sqrt(3) wide, their centroids joined when within the tolerance (every
   pair compared), size limits on the points. Random clouds, shuffled orders, degenerate sets
   and coordinates too far apart for packed keys. */
#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <random>
#include <tuple>

#include <gtest/gtest.h>

#include "sati/perception/object_extraction.h"

namespace sati::perception {
namespace {

using Clusters = std::vector<std::vector<int>>;

int Find(std::vector<int>& parent, int i) {
  while (parent[static_cast<std::size_t>(i)] != i) i = parent[static_cast<std::size_t>(i)];
  return i;
}

/* The rule, spelled out: O(voxels^2) comparisons, std::map voxels, no packing. */
Clusters Reference(const PointView& cloud, const std::vector<int>& indices, const SegmentParams& params) {
  const auto inv_leaf = static_cast<float>(std::sqrt(3.0) / params.cluster_tolerance);
  std::map<std::tuple<int, int, int>, int> voxel_of_cell;
  std::vector<Eigen::Vector3f> sum;
  std::vector<int> count, voxel_of(indices.size());
  for (std::size_t k = 0; k < indices.size(); ++k) {
    const Eigen::Vector3f p = cloud[static_cast<std::size_t>(indices[k])];
    const auto cell = std::make_tuple(static_cast<int>(std::floor(p.x() * inv_leaf)),
                                      static_cast<int>(std::floor(p.y() * inv_leaf)),
                                      static_cast<int>(std::floor(p.z() * inv_leaf)));
    const auto [it, fresh] = voxel_of_cell.emplace(cell, static_cast<int>(sum.size()));
    if (fresh) sum.emplace_back(Eigen::Vector3f::Zero()), count.push_back(0);
    sum[static_cast<std::size_t>(it->second)] += p;
    ++count[static_cast<std::size_t>(it->second)];
    voxel_of[k] = it->second;
  }
  const std::size_t n = sum.size();
  std::vector<Eigen::Vector3f> centroid(n);
  for (std::size_t i = 0; i < n; ++i) centroid[i] = sum[i] / static_cast<float>(count[i]);
  std::vector<int> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  const auto tol2 = static_cast<float>(params.cluster_tolerance * params.cluster_tolerance);
  for (std::size_t a = 0; a < n; ++a)
    for (std::size_t b = a + 1; b < n; ++b)
      if ((centroid[a] - centroid[b]).squaredNorm() <= tol2)
        parent[static_cast<std::size_t>(Find(parent, static_cast<int>(a)))] = Find(parent, static_cast<int>(b));
  std::map<int, std::vector<int>> members;
  for (std::size_t k = 0; k < indices.size(); ++k)
    members[Find(parent, voxel_of[k])].push_back(indices[k]);
  Clusters out;
  for (auto& [root, m] : members) {
    double z = 0.0;
    for (int i : m) z += cloud.z(static_cast<std::size_t>(i));
    z /= static_cast<double>(m.size());
    const double min_points = params.min_cluster_size / (params.cluster_depth_scaled && z > 1.0 ? z * z : 1.0);
    const auto size = static_cast<int>(m.size());
    if (size >= 3 && size >= min_points && size <= params.max_cluster_size) out.push_back(m);
  }
  return out;
}

Clusters Canonical(Clusters c) {
  for (auto& m : c) std::sort(m.begin(), m.end());
  std::sort(c.begin(), c.end());
  return c;
}

/* Blobs of points around random centres, spread a few tolerances: many joins and splits. */
std::vector<Eigen::Vector3f> Blobs(std::mt19937& rng, int blobs, int per_blob, float spread, float offset) {
  std::uniform_real_distribution<float> centre(-0.3f, 0.3f);
  std::normal_distribution<float> noise(0.0f, spread);
  std::vector<Eigen::Vector3f> pts;
  for (int b = 0; b < blobs; ++b) {
    const Eigen::Vector3f c(centre(rng) + offset, centre(rng) - offset, centre(rng) + 1.0f);
    for (int i = 0; i < per_blob; ++i) pts.emplace_back(c + Eigen::Vector3f(noise(rng), noise(rng), noise(rng)));
  }
  return pts;
}

void ExpectMatchesReference(const std::vector<Eigen::Vector3f>& pts, std::vector<int> indices,
                            const SegmentParams& params, std::mt19937& rng) {
  pcl::PointCloud<pcl::PointXYZ> cloud;
  for (const auto& p : pts) cloud.push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  SegmentParams kd = params;
  kd.clustering = ClusteringMethod::kKdTree;
  const Clusters dut = ClusterObjects(cloud, indices, kd);
  EXPECT_EQ(Canonical(dut), Canonical(Reference(cloud, indices, kd)));
  for (const auto& m : dut) EXPECT_TRUE(std::is_sorted(m.begin(), m.end()));
  for (std::size_t i = 1; i < dut.size(); ++i) EXPECT_GE(dut[i - 1].size(), dut[i].size());  // largest first
  std::shuffle(indices.begin(), indices.end(), rng);
  EXPECT_EQ(Canonical(ClusterObjects(cloud, indices, kd)), Canonical(Reference(cloud, indices, kd)));
}

std::vector<int> All(std::size_t n) {
  std::vector<int> indices(n);
  std::iota(indices.begin(), indices.end(), 0);
  return indices;
}

TEST(VoxelClusteringTest, RandomBlobsMatchTheRule) {
  std::mt19937 rng(42);
  SegmentParams params;
  params.min_cluster_size = 5;
  for (int trial = 0; trial < 30; ++trial) {
    params.cluster_tolerance = std::uniform_real_distribution<double>(0.003, 0.05)(rng);
    params.cluster_depth_scaled = trial % 2 == 0;
    const auto pts = Blobs(rng, 1 + trial % 7, 50 + 20 * trial, static_cast<float>(params.cluster_tolerance * (1 + trial % 4)),
                           trial % 3 == 0 ? -2.5f : 0.0f);
    ExpectMatchesReference(pts, All(pts.size()), params, rng);
  }
}

TEST(VoxelClusteringTest, DegenerateSetsMatchTheRule) {
  std::mt19937 rng(7);
  SegmentParams params;
  params.min_cluster_size = 1;
  /* One point, two, three; duplicates; a collinear row across voxel borders; a plane. */
  const std::vector<std::vector<Eigen::Vector3f>> sets = {
      {{0.1f, 0.2f, 0.3f}},
      {{0.1f, 0.2f, 0.3f}, {0.1f, 0.2f, 0.3f}},
      {{0.0f, 0.0f, 0.0f}, {0.0f, 0.0f, 0.0f}, {0.0f, 0.0f, 0.0f}},
      std::vector<Eigen::Vector3f>(500, Eigen::Vector3f(-0.3f, 0.7f, 1.2f)),
  };
  for (const auto& pts : sets) ExpectMatchesReference(pts, All(pts.size()), params, rng);
  std::vector<Eigen::Vector3f> line, plane;
  for (int i = 0; i < 400; ++i) line.emplace_back(-0.5f + 0.0021f * i, 0.25f, 0.8f);
  for (int i = 0; i < 40; ++i)
    for (int j = 0; j < 40; ++j) plane.emplace_back(0.004f * i, -0.004f * j, 1.5f + 0.001f * i);
  for (double tol : {0.002, 0.0045, 0.01}) {
    params.cluster_tolerance = tol;
    ExpectMatchesReference(line, All(line.size()), params, rng);
    ExpectMatchesReference(plane, All(plane.size()), params, rng);
  }
  /* A subset of the cloud, and points on both sides of 0 (floor of negatives). */
  auto subset = All(plane.size());
  subset.erase(std::remove_if(subset.begin(), subset.end(), [](int i) { return i % 3 == 1; }), subset.end());
  ExpectMatchesReference(plane, subset, params, rng);
}

TEST(VoxelClusteringTest, FarApartPointsMatchTheRule) {
  /* Kilometres apart at a centimetre tolerance: the packed keys do not fit in 64 bits; at 40
     km the coarse cells do not fit in 21-bit fields either, at 20 km they just do. */
  std::mt19937 rng(3);
  SegmentParams params;
  params.min_cluster_size = 3;
  for (const Eigen::Vector3f offset : {Eigen::Vector3f(40000.0f, -30000.0f, 20000.0f),
                                       Eigen::Vector3f(20000.0f, -20000.0f, -20000.0f)}) {
    auto pts = Blobs(rng, 3, 60, 0.01f, 0.0f);
    for (int i = 0; i < 60; ++i) pts.push_back(pts[static_cast<std::size_t>(i)] + offset);
    ExpectMatchesReference(pts, All(pts.size()), params, rng);
  }
}

TEST(VoxelClusteringTest, SizeLimitsCountPoints) {
  std::mt19937 rng(5);
  SegmentParams params;
  const auto pts = Blobs(rng, 4, 200, 0.004f, 0.0f);
  for (int min_size : {1, 150, 250, 1000}) {
    params.min_cluster_size = min_size;
    params.max_cluster_size = 400;
    ExpectMatchesReference(pts, All(pts.size()), params, rng);
  }
}

}  // namespace
}  // namespace sati::perception
