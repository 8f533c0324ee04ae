#pragma once
/// \file
/// Choosing the support plane among candidate planes with the gravity prior.

#include <string>
#include <vector>

#include <Eigen/Core>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "sati/perception/segment_params.h"
#include "sati/perception/up_prior.h"

namespace sati::perception {

/// One planar region found in the cloud.
struct PlaneCandidate {
  /// (a, b, c, d), unit normal, either sign (the cloud's origin must be the viewpoint: the
  /// plane's sensor side, where the origin lies, is the side that must face up).
  Eigen::Vector4d coefficients = Eigen::Vector4d::Zero();
  int support = 0;  ///< inlier points (in the cloud the planes were found in)
  /// Points of the same cloud between object_min_height and object_max_height above the plane
  /// (on its up side): what would stand on it. A floor under a table has none of the table's
  /// objects in its band; the table does.
  int above = 0;
  /// A point of the plane's region (its centroid), to measure one plane's height above another.
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  /// Points of the same cloud in the object band above the plane that project inside the
  /// plane's own outline: the objects it carries (CountPointsOver). Only read for the
  /// candidates RaisedCandidates names.
  int carried = 0;
};

/// Two support candidates are parallel (one can stand over the other) within this angle.
inline constexpr double kParallelMaxAngle = 0.1745;  // 10 deg

/// A support less than this far above a lower parallel support is on the lower one's level
/// (a rug, a tray, a floor seen twice through noise), metres.
inline constexpr double kSupportMinRise = 0.10;

/// The chosen plane, or why none qualifies.
struct PlaneChoice {
  int index = -1;  ///< into the candidates, -1 when none qualifies
  /// The chosen coefficients with the normal on the sensor's side (which faces up).
  Eigen::Vector4d coefficients = Eigen::Vector4d::Zero();
  double angle_to_up = 0.0;  ///< radians
  /// 1 - (runner-up score / chosen score): 1 when no other plane qualifies, near 0 when
  /// another plane was almost as good a support (two tables, a table beside a floor).
  double confidence = 0.0;
  std::string message;  ///< why index is -1, for a person
};

/// Returns the support plane among the qualifying candidates: those whose sensor-side normal
/// lies within prior.max_angle of up and whose support is at least params.table_min_support x
/// valid_points and min_support.
/// A qualifying plane raised over another qualifying one (parallel within kParallelMaxAngle,
/// its centroid more than kSupportMinRise above the other plane) is the work surface - a table,
/// a counter, a low coffee table - rather than something standing on the lower plane when
/// either no object could be that tall (more than params.object_max_height above it) or it
/// carries objects itself: at least the smallest object's points (params.min_cluster_size /
/// max(1, z^2) at its centroid's depth z with cluster_depth_scaled, times point_share) stand
/// over its outline. A raised plane carrying nothing (a crate's top, a bare stool) stays on
/// the lower plane's level. The planes of the highest level compete by the score
/// (support + above) x cos(angle to up); confidence compares the winner with the runner-up of
/// its own level.
/// \param[in] candidates planes with unit normals; `carried` set for RaisedCandidates.
/// \param[in] valid_points finite points of the cloud the planes were found in.
/// \param[in] min_support the smallest support in absolute points (>= 0).
/// \param[in] point_share full-resolution points per point of the candidates' counts (1 /
///   plane_decimation^2 when the planes were found on a decimated cloud, else 1).
PlaneChoice ChooseSupportPlane(const std::vector<PlaneCandidate>& candidates, const UpPrior& prior,
                               int valid_points, int min_support, double point_share,
                               const SegmentParams& params);

/// The indices of the qualifying candidates (as in ChooseSupportPlane) raised more than
/// kSupportMinRise over another qualifying parallel one: the only ones whose `carried` count
/// ChooseSupportPlane reads (usually none or one, so callers count it only for them).
std::vector<int> RaisedCandidates(const std::vector<PlaneCandidate>& candidates, const UpPrior& prior,
                                  int valid_points, int min_support, const SegmentParams& params);

/// The `carried` count of PlaneCandidate: points of cloud in the object band above plane (as
/// CountPointsAbove) that project inside hull (counter-clockwise about the plane's up normal).
/// \returns 0 when the hull has fewer than 3 vertices.
int CountPointsOver(const pcl::PointCloud<pcl::PointXYZ>& cloud, const Eigen::Vector4d& plane,
                    const std::vector<Eigen::Vector3d>& hull, const SegmentParams& params);

/// The `above` count of PlaneCandidate: points of cloud whose height above plane (on its
/// sensor side) lies in [params.object_min_height, params.object_max_height].
int CountPointsAbove(const pcl::PointCloud<pcl::PointXYZ>& cloud, const Eigen::Vector4d& plane,
                     const SegmentParams& params);

}  // namespace sati::perception
