#pragma once
/// \file
/// Planar regions of an organized cloud with normals: the regions of
/// pcl::OrganizedMultiPlaneSegmentation::segmentAndRefine (plane-coefficient connected
/// components, a plane fit per large flat component, one refinement sweep each way), the same
/// regions with the same numbers, without the per-label index lists, the virtual comparator
/// calls and the region outlines PCL builds and SATI does not use.

#include <vector>

#include <Eigen/Core>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

namespace sati::perception {

/// The settings, as pcl::OrganizedMultiPlaneSegmentation names them.
struct PlaneRegionParams {
  unsigned min_inliers = 1000;       ///< a component needs more points than this
  double angular_threshold = 0.05;   ///< largest angle between neighbours' normals, radians
  double distance_threshold = 0.02;  ///< largest difference of neighbours' plane offsets at 1 m, m (scaled by z^2)
  double maximum_curvature = 0.001;  ///< largest curvature of a region's fit
};

/// One planar region.
struct PlaneRegion {
  /// Unit normal and offset, the normal facing the origin (the sensor): PCL's fit to the
  /// component before refinement.
  Eigen::Vector4f coefficients;
  Eigen::Vector3f centroid;  ///< of the component before refinement
  std::vector<int> inliers;  ///< the refined region's pixels: the component's, ascending, then the grown ones
};

/// The planar regions of cloud (organized, at least 2 x 2) with normals (same size; NaN where
/// there is none), in PCL's order.
/// \throws std::invalid_argument if the sizes differ or the cloud is not organized.
std::vector<PlaneRegion> SegmentPlaneRegions(const pcl::PointCloud<pcl::PointXYZ>& cloud,
                                             const pcl::PointCloud<pcl::Normal>& normals,
                                             const PlaneRegionParams& params);

}  // namespace sati::perception
