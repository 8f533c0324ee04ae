#include "sati/perception/object_extraction.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <pcl/search/kdtree.h>
#include <pcl/segmentation/euclidean_cluster_comparator.h>
#include <pcl/segmentation/extract_clusters.h>
#include <pcl/segmentation/extract_polygonal_prism_data.h>
#include <pcl/segmentation/organized_connected_component_segmentation.h>

namespace sati::perception {
namespace {

/* The linear pre-pass: ExtractPolygonalPrismData projects every input point before it tests
   heights, so handing it only the height band saves most of its time. */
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

std::vector<std::vector<int>> ClusterKdTree(const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& cloud,
                                            const std::vector<int>& indices, const SegmentParams& params) {
  pcl::IndicesPtr candidates(new pcl::Indices(indices.begin(), indices.end()));
  auto tree = std::make_shared<pcl::search::KdTree<pcl::PointXYZ>>();
  tree->setInputCloud(cloud, candidates);
  pcl::EuclideanClusterExtraction<pcl::PointXYZ> ec;
  ec.setClusterTolerance(params.cluster_tolerance);
  ec.setMinClusterSize(params.min_cluster_size);
  ec.setMaxClusterSize(params.max_cluster_size);
  ec.setSearchMethod(tree);
  ec.setInputCloud(cloud);
  ec.setIndices(candidates);
  std::vector<pcl::PointIndices> found;
  ec.extract(found);
  std::vector<std::vector<int>> clusters;
  for (const auto& f : found) clusters.emplace_back(f.indices.begin(), f.indices.end());
  return clusters;
}

}  // namespace

std::vector<int> ExtractPrismPoints(const pcl::PointCloud<pcl::PointXYZ>& cloud, const Table& table,
                                    const SegmentParams& params) {
  if (table.hull.size() < 3) throw std::invalid_argument("ExtractPrismPoints needs a hull of >= 3 vertices");
  const pcl::IndicesPtr band = HeightBand(cloud, table, params.object_min_height, params.object_max_height);
  if (band->empty()) return {};
  pcl::PointCloud<pcl::PointXYZ>::Ptr hull(new pcl::PointCloud<pcl::PointXYZ>);
  for (const auto& v : table.hull)
    hull->push_back(pcl::PointXYZ(static_cast<float>(v.x()), static_cast<float>(v.y()),
                                  static_cast<float>(v.z())));
  /* The prism takes a shared pointer; the cloud is only read and outlives the call. */
  pcl::PointCloud<pcl::PointXYZ>::ConstPtr input(&cloud, [](const pcl::PointCloud<pcl::PointXYZ>*) {});
  pcl::ExtractPolygonalPrismData<pcl::PointXYZ> prism;
  prism.setInputCloud(input);
  prism.setIndices(band);
  prism.setInputPlanarHull(hull);
  prism.setHeightLimits(params.object_min_height, params.object_max_height);
  /* Heights are measured towards the viewpoint; table.normal points to the sensor origin. */
  prism.setViewPoint(0.0f, 0.0f, 0.0f);
  pcl::PointIndices inside;
  prism.segment(inside);
  std::vector<int> out(inside.indices.begin(), inside.indices.end());
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<std::vector<int>> ClusterObjects(const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& cloud,
                                             const std::vector<int>& indices,
                                             const SegmentParams& params) {
  if (indices.empty()) return {};
  std::vector<std::vector<int>> clusters = params.clustering == ClusteringMethod::kOrganized
                                               ? ClusterOrganized(*cloud, indices, params)
                                               : ClusterKdTree(cloud, indices, params);
  SortClusters(clusters);
  return clusters;
}

}  // namespace sati::perception
