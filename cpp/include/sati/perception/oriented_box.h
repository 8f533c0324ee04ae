#pragma once
/// \file
/// The oriented box of an object on a table, by the pseudo-2D PCA of the SATI paper.

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "sati/perception/point_view.h"

namespace sati::perception {

/// A box resting on the table.
struct OrientedBox {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  /// Columns: the box's x (major in-plane axis), y, z (= table normal) axes.
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();
  /// Edge lengths along x, y, z; size.x() >= size.y() up to the PCA's choice of major axis.
  Eigen::Vector3d size = Eigen::Vector3d::Zero();

  Eigen::Quaterniond orientation() const { return Eigen::Quaterniond(axes).normalized(); }
};

/// Fits the box of the paper: the points are projected onto the table plane, PCA in 2D gives
/// the major axis x; z is the plane normal, y = z x x. With M and N the minimum and maximum
/// of the points' coordinates along (x, y, z), centre C = M + (N - M) / 2 and size S = N - M
/// (paper eq. 1), except that the box reaches down to the plane (the sensor cannot see an
/// object's underside): M.z = 0 in plane coordinates. extent_quantile > 0 trims M and N.
///
/// The PCA counts each occupied cell of a grid of cell_size on the plane once, instead of
/// each point: the sensor samples an object unevenly (its near side densely, its side faces
/// as thin lines along the footprint's edges), which would tilt the axes by several degrees.
/// cell_size = 0 gives the plain PCA of all points.
///
/// Sign convention (deterministic): x points along the side of reference_x, i.e.
/// x . reference_x > 0 (when x is perpendicular to it, x . (normal x reference_x) > 0).
///
/// \param[in] cloud the points; \param[in] indices the object's points, at least 3, finite.
/// \param[in] plane (a, b, c, d) with unit normal (a, b, c) pointing up (towards the object).
/// \param[in] reference_x any direction not parallel to the normal (e.g. world x).
/// \param[in] cell_size metres, >= 0.
/// \param[in] pca_min_height metres: only points at least this high above the plane enter
///   the PCA (unless fewer than 3 are); the extents use every point.
/// \param[in] extent_quantile in [0, 0.5): M and N are this quantile and its complement of
///   the coordinates instead of the strict minimum and maximum (0), which depth noise inflates.
/// \throws std::invalid_argument on fewer than 3 indices or a reference_x parallel to normal.
OrientedBox FitPseudo2dBox(const PointView& cloud, const std::vector<int>& indices,
                           const Eigen::Vector4d& plane, const Eigen::Vector3d& reference_x,
                           double cell_size = 0.0, double extent_quantile = 0.0,
                           double pca_min_height = 0.0);

}  // namespace sati::perception
