#pragma once
/// \file
/// Surface normals of an organized cloud from the covariance of an integral-image window.

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

namespace sati::perception {

/// The normals pcl::IntegralImageNormalEstimation computes with COVARIANCE_MATRIX,
/// depth-dependent smoothing, the default border policy (ignore) and the viewpoint at the
/// origin: the same depth-change and distance maps, window sizes and integral sums (double),
/// but the smallest eigenpair of each 3x3 covariance by Newton's method on its characteristic
/// polynomial instead of PCL's trigonometric roots (half of PCL's cost on a 160 x 120 image).
/// Normals agree with PCL's to float rounding where the smallest eigenvalue is separated from
/// the others (planes); a point without a normal (border, missing return, depth edge) is NaN.
/// \param[in] cloud organized (width, height >= 1).
/// \param[in] smoothing_size the window side in pixels (PCL's normal smoothing size), > 0.
/// \param[in] max_depth_change_factor relative depth jump that marks an edge (PCL's factor).
/// \param[out] normals resized to the cloud's size and shape.
void EstimateCovarianceNormals(const pcl::PointCloud<pcl::PointXYZ>& cloud, float smoothing_size,
                               float max_depth_change_factor, pcl::PointCloud<pcl::Normal>& normals);

}  // namespace sati::perception
