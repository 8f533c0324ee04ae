#pragma once
/// \file
/// The table: the dominant plane of an organized cloud.

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "sati/perception/segment_params.h"

namespace sati::perception {

/// The supporting plane, in the cloud's frame.
struct Table {
  /// (a, b, c, d) with a*x + b*y + c*z + d = 0 and (a, b, c) the unit normal below.
  Eigen::Vector4d coefficients = Eigen::Vector4d::Zero();
  /// Unit normal pointing to the sensor's side of the plane (up for a camera above it).
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  /// Convex hull of the plane's points, on the plane, counter-clockwise about normal.
  std::vector<Eigen::Vector3d> hull;
  /// Points of the planar region in the cloud the planes were found in (decimated).
  int inlier_count = 0;
};

/// The outcome of DetectTable: the table, or why there is none.
struct TableDetection {
  std::optional<Table> table;
  std::string message;  ///< why table is empty, for a person
  int planes_found = 0;
  double normals_ms = 0.0;
  double planes_ms = 0.0;
  double hull_ms = 0.0;
};

/// Finds the table in an organized cloud: normals by integral images, planar regions by
/// pcl::OrganizedMultiPlaneSegmentation::segmentAndRefine, then the largest region (among
/// those whose normal lies within params.up_max_angle of up when up is given) and its convex
/// hull.
/// \param[in] cloud organized cloud, already decimated as wanted (see DecimateOrganized).
/// \param[in] up unit "up" direction in the cloud's frame, when the sensor pose is known.
/// \param[in] params plane settings; pixel counts are scaled by params.plane_decimation.
/// \throws std::invalid_argument if the cloud is not organized or smaller than 3x3.
TableDetection DetectTable(const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& cloud,
                           const std::optional<Eigen::Vector3d>& up, const SegmentParams& params);

/// Signed height of p above the table plane (positive on the normal's side), metres.
inline double HeightAbove(const Table& table, const Eigen::Vector3d& p) {
  return table.coefficients.head<3>().dot(p) + table.coefficients[3];
}

}  // namespace sati::perception
