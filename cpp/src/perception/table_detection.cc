#include "sati/perception/table_detection.h"

#include "sati/perception/convex_outline.h"
#include "sati/perception/covariance_normals.h"
#include "sati/perception/organized_cloud.h"
#include "sati/perception/plane_choice.h"
#include "sati/perception/plane_regions.h"
#include "reused_cloud.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include <pcl/features/integral_image_normal.h>

namespace sati::perception {
namespace {

using Clock = std::chrono::steady_clock;

/* A support's image is cut into fragments by the objects on it and their shadows (a table
   2.3 m away with two boxes fell apart into pieces each below plane_min_inliers, and the floor
   won); pieces down to plane_min_inliers / kFragmentsPerPlane are found and grouped
   (CoplanarGroups), and a group must still hold plane_min_inliers to be a support. */
constexpr int kFragmentsPerPlane = 4;
double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

using PclNormalEstimation = pcl::IntegralImageNormalEstimation<pcl::PointXYZ, pcl::Normal>;

PclNormalEstimation::NormalEstimationMethod ToPcl(NormalMethod m) {
  switch (m) {
    case NormalMethod::kAverage3dGradient: return PclNormalEstimation::AVERAGE_3D_GRADIENT;
    case NormalMethod::kCovarianceMatrix: return PclNormalEstimation::COVARIANCE_MATRIX;
    case NormalMethod::kSimple3dGradient: return PclNormalEstimation::SIMPLE_3D_GRADIENT;
    case NormalMethod::kAverageDepthChange: return PclNormalEstimation::AVERAGE_DEPTH_CHANGE;
  }
  return PclNormalEstimation::AVERAGE_3D_GRADIENT;
}

/* The covariance method (the default) is SATI's own EstimateCovarianceNormals, PCL's
   computation with a cheaper eigen solver; the other methods are PCL's. */
pcl::PointCloud<pcl::Normal>::Ptr EstimateNormals(const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& cloud,
                                                  const SegmentParams& params) {
  const float smoothing = std::max(2.0f, static_cast<float>(params.normal_smoothing_size / params.plane_decimation));
  /* The last frame's normals when nobody holds them any more. */
  thread_local pcl::PointCloud<pcl::Normal>::Ptr kept;
  pcl::PointCloud<pcl::Normal>::Ptr normals = internal::ReusedCloud<pcl::Normal>(kept);
  if (params.normal_method == NormalMethod::kCovarianceMatrix) {
    EstimateCovarianceNormals(*cloud, smoothing, static_cast<float>(params.max_depth_change_factor), *normals);
    return normals;
  }
  PclNormalEstimation ne;
  ne.setNormalEstimationMethod(ToPcl(params.normal_method));
  ne.setMaxDepthChangeFactor(static_cast<float>(params.max_depth_change_factor));
  ne.setNormalSmoothingSize(smoothing);
  ne.setDepthDependentSmoothing(true);
  ne.setInputCloud(cloud);
  ne.compute(*normals);
  return normals;
}

/* Convex hull of the region, projected onto the plane (PlaneConvexHull: the polygon qhull
   gives, without qhull's set-up). Only the leftmost and rightmost inlier of each image row can
   be a hull vertex (the image of a plane is a projective map of it, which keeps convexity), so
   the hull sees two points per row. */
std::vector<Eigen::Vector3d> PlaneHull(const pcl::PointCloud<pcl::PointXYZ>& cloud, const std::vector<int>& inliers,
                                       const Eigen::Vector4d& plane) {
  const int width = static_cast<int>(cloud.width);
  std::vector<int> left(cloud.height, -1), right(cloud.height, -1);
  for (int idx : inliers) {
    const int r = idx / width;
    if (left[r] < 0 || idx < left[r]) left[r] = idx;
    if (idx > right[r]) right[r] = idx;
  }
  pcl::PointCloud<pcl::PointXYZ> extremes;
  for (std::size_t r = 0; r < left.size(); ++r) {
    if (left[r] < 0) continue;
    extremes.push_back(cloud.points[left[r]]);
    if (right[r] != left[r]) extremes.push_back(cloud.points[right[r]]);
  }
  return PlaneConvexHull(extremes, plane);
}

/* Unit plane coefficients with the cloud's origin (the sensor) on the positive side. */
Eigen::Vector4d UnitSensorSide(const Eigen::Vector4f& raw) {
  Eigen::Vector4d c = raw.cast<double>();
  c /= c.head<3>().norm();
  return c[3] < 0 ? Eigen::Vector4d(-c) : c;
}

/* The regions grouped by the plane they lie in, each group largest region first. Objects
   standing on a table cut its image into several regions (their shadows and their edges'
   smoothed normals), and each piece alone is smaller than the table and its hull misses the
   objects beyond the cut. A region joins a group when its normal is within
   plane_angular_threshold of the group's plane and its centroid within
   plane_distance_threshold of it. */
std::vector<std::vector<int>> CoplanarGroups(const std::vector<PlaneRegion>& regions, const SegmentParams& params) {
  std::vector<int> order(regions.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::stable_sort(order.begin(), order.end(),
                   [&regions](int a, int b) { return regions[a].inliers.size() > regions[b].inliers.size(); });
  const double min_cos = std::cos(params.plane_angular_threshold);
  std::vector<std::vector<int>> groups;
  for (int r : order) {
    const Eigen::Vector4d c = UnitSensorSide(regions[r].coefficients);
    const Eigen::Vector3d centroid = regions[r].centroid.cast<double>();
    auto joins = [&](const std::vector<int>& g) {
      const Eigen::Vector4d p = UnitSensorSide(regions[g.front()].coefficients);
      return p.head<3>().dot(c.head<3>()) >= min_cos &&
             std::abs(p.head<3>().dot(centroid) + p[3]) <= params.plane_distance_threshold;
    };
    const auto it = std::find_if(groups.begin(), groups.end(), joins);
    if (it == groups.end()) groups.push_back({r});
    else it->push_back(r);
  }
  return groups;
}

/* The inliers of a group's regions. */
std::vector<int> GroupInliers(const std::vector<int>& group, const std::vector<PlaneRegion>& regions) {
  std::vector<int> members;
  for (int r : group) members.insert(members.end(), regions[r].inliers.begin(), regions[r].inliers.end());
  return members;
}

}  // namespace

TableDetection DetectTable(const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& cloud,
                           const std::optional<Eigen::Vector3d>& up, const SegmentParams& params) {
  return DetectTable(cloud, ResolveUp(std::nullopt, up, params), params);
}

TableDetection DetectTable(const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& cloud, const UpPrior& prior,
                           const SegmentParams& params) {
  if (!cloud || !cloud->isOrganized() || cloud->width < 3 || cloud->height < 3)
    throw std::invalid_argument("DetectTable needs an organized cloud of at least 3x3 points");
  TableDetection out;

  auto t0 = Clock::now();
  const auto normals = EstimateNormals(cloud, params);
  out.normals_ms = MsSince(t0);

  t0 = Clock::now();
  const int k2 = params.plane_decimation * params.plane_decimation;
  PlaneRegionParams region_params;
  region_params.min_inliers = static_cast<unsigned>(std::max(3, params.plane_min_inliers / k2 / kFragmentsPerPlane));
  region_params.angular_threshold = params.plane_angular_threshold;
  region_params.distance_threshold = params.plane_distance_threshold;
  region_params.maximum_curvature = params.plane_max_curvature;
  const std::vector<PlaneRegion> regions = SegmentPlaneRegions(*cloud, *normals, region_params);
  out.planes_found = static_cast<int>(regions.size());
  out.planes_ms = MsSince(t0);

  t0 = Clock::now();
  out.prior = prior;
  const std::vector<std::vector<int>> groups = CoplanarGroups(regions, params);
  std::vector<PlaneCandidate> candidates;
  const double min_cos = std::cos(prior.max_angle);
  for (const auto& group : groups) {
    /* The group's plane is its largest region's; its support is every member's. */
    PlaneCandidate c{UnitSensorSide(regions[group.front()].coefficients), 0, 0, Eigen::Vector3d::Zero()};
    for (int r : group) {
      const auto count = static_cast<int>(regions[r].inliers.size());
      c.support += count;
      c.centroid += regions[r].centroid.cast<double>() * static_cast<double>(count);
    }
    c.centroid /= std::max(1, c.support);
    /* Only a plane inside the cone can win; counting what stands on it is one pass over the
       decimated cloud. */
    if (c.coefficients.head<3>().dot(prior.up) >= min_cos) c.above = CountPointsAbove(*cloud, c.coefficients, params);
    candidates.push_back(c);
  }
  const int valid = static_cast<int>(CountFinitePoints(*cloud));
  const int min_support = std::max(3, params.plane_min_inliers / k2);
  /* What a raised plane carries decides whether it is the work surface (ChooseSupportPlane). */
  for (int i : RaisedCandidates(candidates, prior, valid, min_support, params)) {
    PlaneCandidate& c = candidates[static_cast<std::size_t>(i)];
    const std::vector<int> members = GroupInliers(groups[static_cast<std::size_t>(i)], regions);
    c.carried = CountPointsOver(*cloud, c.coefficients, PlaneHull(*cloud, members, c.coefficients), params);
  }
  const PlaneChoice choice = ChooseSupportPlane(candidates, prior, valid, min_support, 1.0 / k2, params);
  if (choice.index < 0) {
    out.message = choice.message;
    out.hull_ms = MsSince(t0);
    return out;
  }
  const std::vector<int>& best = groups[static_cast<std::size_t>(choice.index)];
  Table table;
  table.coefficients = choice.coefficients;
  table.angle_to_up = choice.angle_to_up;
  table.confidence = choice.confidence;
  table.normal = table.coefficients.head<3>();
  const PlaneCandidate& chosen = candidates[static_cast<std::size_t>(choice.index)];
  table.inlier_count = chosen.support;
  table.centroid = chosen.centroid;  // the support-weighted centroid of the group's regions
  table.hull = PlaneHull(*cloud, GroupInliers(best, regions), table.coefficients);
  out.hull_ms = MsSince(t0);
  if (table.hull.size() < 3) {
    out.message = "the largest plane has a degenerate outline";
    return out;
  }
  out.table = std::move(table);
  return out;
}

}  // namespace sati::perception
