#pragma once
/// \file
/// The table: the dominant plane of an organized cloud.

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "sati/perception/point_view.h"
#include "sati/perception/segment_params.h"
#include "sati/perception/up_prior.h"

namespace sati::perception {

/// The supporting plane, in the cloud's frame.
struct Table {
  /// (a, b, c, d) with a*x + b*y + c*z + d = 0 and (a, b, c) the unit normal below.
  Eigen::Vector4d coefficients = Eigen::Vector4d::Zero();
  /// Unit normal on the up side of the plane (see UpPrior).
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  /// Convex hull of the plane's points, on the plane, counter-clockwise about normal.
  std::vector<Eigen::Vector3d> hull;
  /// Points of the planar region in the cloud the planes were found in (decimated).
  int inlier_count = 0;
  /// Angle between normal and up, radians.
  double angle_to_up = 0.0;
  /// 1 - runner-up score / this plane's score (PlaneChoice::confidence), in [0, 1].
  double confidence = 0.0;
};

/// The outcome of DetectTable: the table, or why there is none.
struct TableDetection {
  std::optional<Table> table;
  std::string message;  ///< why table is empty, for a person
  int planes_found = 0;
  UpPrior prior;  ///< the up the planes were judged against
  double normals_ms = 0.0;
  double planes_ms = 0.0;
  double hull_ms = 0.0;
};

/// Finds the table in an organized cloud: normals by integral images, planar regions by
/// SegmentPlaneRegions (pcl::OrganizedMultiPlaneSegmentation::segmentAndRefine's regions), then the region ChooseSupportPlane
/// picks with the prior, and its convex hull.
/// \param[in] cloud organized cloud, already decimated as wanted (see DecimateOrganized).
/// \param[in] prior which way is up, in the cloud's frame (ResolveUp).
/// \param[in] params plane settings; pixel counts are scaled by params.plane_decimation.
/// \throws std::invalid_argument if the cloud is not organized or smaller than 3x3.
TableDetection DetectTable(const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& cloud, const UpPrior& prior,
                           const SegmentParams& params);

/// As above with the prior ResolveUp(nullopt, up, params): the given up, or the optical
/// convention when up is empty.
TableDetection DetectTable(const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& cloud,
                           const std::optional<Eigen::Vector3d>& up, const SegmentParams& params);

/// Finds the table in an unorganized cloud (any layout): pcl::RandomSampleConsensus on PCL's
/// plane model perpendicular to prior.up within prior.max_angle (what pcl::SACSegmentation
/// runs, with a vectorised inlier count: the same hypotheses and plane) on a seeded subset of
/// params.sac_sample_points finite points (one from each of as many consecutive blocks of the
/// cloud; a missing return is passed over as if removed), refitted to every inlier of the full
/// cloud, checked by ChooseSupportPlane, with the 2D convex hull of its inliers.
/// \throws std::invalid_argument if the cloud has fewer than 3 points.
TableDetection DetectTableUnorganized(const PointView& cloud, const UpPrior& prior, const SegmentParams& params);

/// Signed height of p above the table plane (positive on the normal's side), metres.
inline double HeightAbove(const Table& table, const Eigen::Vector3d& p) {
  return table.coefficients.head<3>().dot(p) + table.coefficients[3];
}

}  // namespace sati::perception
