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
};

/// Two support candidates are parallel (one can stand over the other) within this angle.
inline constexpr double kParallelMaxAngle = 0.1745;  // 10 deg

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
/// A qualifying plane that lies more than params.object_max_height above another qualifying
/// one, parallel to it within kParallelMaxAngle (its centroid's height over the other plane),
/// is furniture over a floor - a table, a counter - and no object could stand that tall on the
/// lower plane: the higher plane wins (the work surface is the elevated one). Among the
/// planes of the highest such level the score (support + above) x cos(angle to up) wins.
/// confidence compares the winner with the runner-up of its own level.
/// \param[in] candidates planes with unit normals.
/// \param[in] valid_points finite points of the cloud the planes were found in.
/// \param[in] min_support the smallest support in absolute points (>= 0).
PlaneChoice ChooseSupportPlane(const std::vector<PlaneCandidate>& candidates, const UpPrior& prior,
                               int valid_points, int min_support, const SegmentParams& params);

/// The `above` count of PlaneCandidate: points of cloud whose height above plane (on its
/// sensor side) lies in [params.object_min_height, params.object_max_height].
int CountPointsAbove(const pcl::PointCloud<pcl::PointXYZ>& cloud, const Eigen::Vector4d& plane,
                     const SegmentParams& params);

}  // namespace sati::perception
