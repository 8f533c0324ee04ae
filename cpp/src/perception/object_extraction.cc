#include "sati/perception/object_extraction.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <cstdint>
#include <stdexcept>
#include <unordered_map>

#include <pcl/search/kdtree.h>
#include <pcl/segmentation/euclidean_cluster_comparator.h>
#include <pcl/segmentation/extract_clusters.h>
#include <pcl/segmentation/organized_connected_component_segmentation.h>

namespace sati::perception {
namespace {

pcl::IndicesPtr HeightBand(const pcl::PointCloud<pcl::PointXYZ>& cloud, const Table& table, double lo,
                           double hi) {
  pcl::IndicesPtr band(new pcl::Indices);
  const Eigen::Vector3f n = table.coefficients.head<3>().cast<float>();
  const float d = static_cast<float>(table.coefficients[3]);
  const float flo = static_cast<float>(lo), fhi = static_cast<float>(hi);
  const std::size_t size = cloud.size();
  for (std::size_t i = 0; i < size; ++i) {
    const auto& p = cloud.points[i];
    const float h = n.x() * p.x + n.y() * p.y + n.z() * p.z + d;  // NaN fails both tests
    if (h >= flo && h <= fhi) band->push_back(static_cast<int>(i));
  }
  return band;
}

/* pcl::EuclideanClusterComparator with a tolerance that grows as depth^2 beyond 1 m only
   (PCL's own depth-dependent mode also shrinks it below 1 m, which splits steep faces seen up
   close), and without its per-comparison label look-ups: the crop holds only candidates. */
class DepthScaledComparator : public pcl::EuclideanClusterComparator<pcl::PointXYZ, pcl::Label> {
 public:
  DepthScaledComparator(float tolerance, bool depth_scaled) : tolerance_(tolerance), scaled_(depth_scaled) {}
  bool compare(int a, int b) const override {
    const auto& p = (*input_)[a];
    const auto& q = (*input_)[b];
    float tol = tolerance_;
    if (scaled_ && p.z > 1.0f) tol *= p.z * p.z;
    const float dx = p.x - q.x, dy = p.y - q.y, dz = p.z - q.z;
    return dx * dx + dy * dy + dz * dz < tol * tol;
  }

 private:
  float tolerance_;
  bool scaled_;
};

void SortClusters(std::vector<std::vector<int>>& clusters) {
  for (auto& c : clusters) std::sort(c.begin(), c.end());
  std::sort(clusters.begin(), clusters.end(), [](const auto& a, const auto& b) {
    if (a.size() != b.size()) return a.size() > b.size();
    return a.front() < b.front();
  });
}

/* Organized connected components inside the bounding box (in the image) of the candidate
   points, on a crop where every non-candidate point is NaN: the components see only the
   candidates and the scan covers only their image region. */
std::vector<std::vector<int>> ClusterOrganized(const pcl::PointCloud<pcl::PointXYZ>& cloud,
                                               const std::vector<int>& indices,
                                               const SegmentParams& params) {
  const int width = static_cast<int>(cloud.width);
  int r0 = std::numeric_limits<int>::max(), r1 = -1, c0 = std::numeric_limits<int>::max(), c1 = -1;
  for (int idx : indices) {
    const int r = idx / width, c = idx % width;
    r0 = std::min(r0, r), r1 = std::max(r1, r), c0 = std::min(c0, c), c1 = std::max(c1, c);
  }
  const int cw = c1 - c0 + 1, ch = r1 - r0 + 1;
  pcl::PointXYZ nan_point;
  nan_point.x = nan_point.y = nan_point.z = std::numeric_limits<float>::quiet_NaN();
  pcl::PointCloud<pcl::PointXYZ>::Ptr crop(
      new pcl::PointCloud<pcl::PointXYZ>(static_cast<std::uint32_t>(cw), static_cast<std::uint32_t>(ch), nan_point));
  crop->is_dense = false;
  for (int idx : indices) {
    const int r = idx / width - r0, c = idx % width - c0;
    crop->points[static_cast<std::size_t>(r) * cw + c] = cloud.points[idx];
  }
  auto comparator = std::make_shared<DepthScaledComparator>(static_cast<float>(params.cluster_tolerance),
                                                            params.cluster_depth_scaled);
  comparator->setInputCloud(crop);
  pcl::OrganizedConnectedComponentSegmentation<pcl::PointXYZ, pcl::Label> segmentation(comparator);
  segmentation.setInputCloud(crop);
  pcl::PointCloud<pcl::Label> labels;
  std::vector<pcl::PointIndices> components;
  segmentation.segment(labels, components);

  std::vector<std::vector<int>> clusters;
  for (const auto& comp : components) {
    const int n = static_cast<int>(comp.indices.size());
    if (n < params.min_cluster_size || n > params.max_cluster_size) continue;
    std::vector<int> cluster;
    cluster.reserve(comp.indices.size());
    for (int i : comp.indices) cluster.push_back((i / cw + r0) * width + (i % cw + c0));
    clusters.push_back(std::move(cluster));
  }
  return clusters;
}

/* One voxel of ClusterKdTree's reduction: the centroid of its points and their indices. */
struct Voxel {
  Eigen::Vector3f sum = Eigen::Vector3f::Zero();
  std::vector<int> points;
};

/* Packs the voxel coordinates (21 bits each, wrapping) into one hash key. */
std::uint64_t VoxelKey(const pcl::PointXYZ& p, float inv_leaf) {
  const auto cell = [inv_leaf](float v) {
    return static_cast<std::uint64_t>(static_cast<std::int64_t>(std::floor(v * inv_leaf)) & 0x1FFFFF);
  };
  return cell(p.x) << 42 | cell(p.y) << 21 | cell(p.z);
}

/* pcl::EuclideanClusterExtraction over a kd-tree of voxel centroids (leaf = tolerance / 2)
   instead of every point: the points of one voxel lie within 0.87 tolerance of each other, so
   they belong together anyway, and the kd-tree holds 10-50x fewer points. Two voxels join
   when their centroids are within the tolerance. Size limits count the original points. */
std::vector<std::vector<int>> ClusterKdTree(const pcl::PointCloud<pcl::PointXYZ>& cloud,
                                            const std::vector<int>& indices, const SegmentParams& params) {
  const float inv_leaf = static_cast<float>(2.0 / params.cluster_tolerance);
  std::unordered_map<std::uint64_t, int> slot;
  std::vector<Voxel> voxels;
  slot.reserve(indices.size() / 4 + 16);
  for (int idx : indices) {
    const auto& p = cloud.points[static_cast<std::size_t>(idx)];
    const auto [it, fresh] = slot.try_emplace(VoxelKey(p, inv_leaf), static_cast<int>(voxels.size()));
    if (fresh) voxels.emplace_back();
    Voxel& v = voxels[static_cast<std::size_t>(it->second)];
    v.sum += p.getVector3fMap();
    v.points.push_back(idx);
  }
  pcl::PointCloud<pcl::PointXYZ>::Ptr centroids(new pcl::PointCloud<pcl::PointXYZ>);
  centroids->reserve(voxels.size());
  for (const auto& v : voxels) {
    const Eigen::Vector3f c = v.sum / static_cast<float>(v.points.size());
    centroids->push_back(pcl::PointXYZ(c.x(), c.y(), c.z()));
  }
  auto tree = std::make_shared<pcl::search::KdTree<pcl::PointXYZ>>();
  tree->setInputCloud(centroids);
  pcl::EuclideanClusterExtraction<pcl::PointXYZ> ec;
  ec.setClusterTolerance(params.cluster_tolerance);
  ec.setMinClusterSize(1);
  ec.setMaxClusterSize(std::numeric_limits<int>::max());
  ec.setSearchMethod(tree);
  ec.setInputCloud(centroids);
  std::vector<pcl::PointIndices> found;
  ec.extract(found);
  std::vector<std::vector<int>> clusters;
  for (const auto& f : found) {
    std::size_t n = 0;
    for (int v : f.indices) n += voxels[static_cast<std::size_t>(v)].points.size();
    if (n < static_cast<std::size_t>(params.min_cluster_size) || n > static_cast<std::size_t>(params.max_cluster_size))
      continue;
    std::vector<int> cluster;
    cluster.reserve(n);
    for (int v : f.indices) {
      const auto& pts = voxels[static_cast<std::size_t>(v)].points;
      cluster.insert(cluster.end(), pts.begin(), pts.end());
    }
    clusters.push_back(std::move(cluster));
  }
  return clusters;
}

}  // namespace

std::vector<int> ExtractBandPoints(const pcl::PointCloud<pcl::PointXYZ>& cloud, const Table& table,
                                   const SegmentParams& params) {
  const pcl::IndicesPtr band = HeightBand(cloud, table, params.object_min_height, params.object_max_height);
  return std::vector<int>(band->begin(), band->end());
}

std::vector<std::vector<int>> KeepObjectsOnTable(const pcl::PointCloud<pcl::PointXYZ>& cloud,
                                                 std::vector<std::vector<int>> clusters, const Table& table) {
  if (table.hull.size() < 3) throw std::invalid_argument("KeepObjectsOnTable needs a hull of >= 3 vertices");
  /* A point projects inside a convex counter-clockwise hull iff it lies left of every edge:
     ((b - a) x (p - a)) . n >= 0 for each edge (a, b). */
  const Eigen::Vector3d n = table.normal;
  std::vector<Eigen::Vector3d> edge_normals, origins;
  for (std::size_t i = 0; i < table.hull.size(); ++i) {
    const Eigen::Vector3d& a = table.hull[i];
    const Eigen::Vector3d& b = table.hull[(i + 1) % table.hull.size()];
    edge_normals.push_back(n.cross(b - a));  // points into the hull
    origins.push_back(a);
  }
  auto inside = [&](const Eigen::Vector3d& p) {
    for (std::size_t e = 0; e < edge_normals.size(); ++e)
      if (edge_normals[e].dot(p - origins[e]) < 0) return false;
    return true;
  };
  std::vector<std::vector<int>> out;
  for (auto& c : clusters) {
    const bool on_table = std::any_of(c.begin(), c.end(), [&](int i) {
      return inside(cloud.points[static_cast<std::size_t>(i)].getVector3fMap().cast<double>());
    });
    if (on_table) out.push_back(std::move(c));
  }
  return out;
}

std::vector<std::vector<int>> ClusterObjects(const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& cloud,
                                             const std::vector<int>& indices,
                                             const SegmentParams& params) {
  if (indices.empty()) return {};
  std::vector<std::vector<int>> clusters = params.clustering == ClusteringMethod::kOrganized
                                               ? ClusterOrganized(*cloud, indices, params)
                                               : ClusterKdTree(*cloud, indices, params);
  SortClusters(clusters);
  return clusters;
}

}  // namespace sati::perception
