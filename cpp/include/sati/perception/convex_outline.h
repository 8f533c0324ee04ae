#pragma once
/// \file
/// Convex hulls in the plane and on a plane, and whether a point lies over a plane's convex
/// outline (its hull, seen along the normal).

#include <cstddef>
#include <vector>

#include <Eigen/Core>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

namespace sati::perception {

/// The convex hull of pts: indices of its vertices, counter-clockwise, without points on its
/// edges or repeated vertices (Andrew's monotone chain, exact up to the orientation test's
/// rounding; the points strictly inside the octagon of the extremes along x, y, x + y and
/// x - y are dropped first, so a large set sorts only its few hundred outer points).
/// \returns fewer than 3 indices when pts are collinear or fewer than 3 distinct points.
std::vector<std::size_t> ConvexHull2d(const std::vector<Eigen::Vector2d>& pts);

/// Convex hull of points projected onto plane, counter-clockwise about its normal: the
/// polygon qhull (pcl::ConvexHull in 2D) gives, by ConvexHull2d in the plane's coordinates. Each
/// vertex is a point's projection, meant rounded to float as qhull's input was (as built here,
/// GCC 12 with Eigen 3.4 rounds only its z: the chained casts of x and y stay double); nearly collinear
/// vertices that qhull merges may stay (they lie on the polygon's border within the float
/// rounding of the points), and a polygon no wider than a few of those roundings (the
/// projections of collinear points) is degenerate (where qhull returns a sliver or fails).
/// \param[in] plane (a, b, c, d) with unit normal (a, b, c).
/// \returns the vertices, or fewer than 3 when the projections are degenerate.
std::vector<Eigen::Vector3d> PlaneConvexHull(const pcl::PointCloud<pcl::PointXYZ>& points, const Eigen::Vector4d& plane);

/// A convex polygon on a plane, tested against points anywhere in space by their projection
/// along the plane's normal.
class ConvexOutline {
 public:
  /// \param[in] hull vertices in order, either winding about normal.
  /// \param[in] normal unit normal of the hull's plane.
  /// \throws std::invalid_argument if hull has fewer than 3 vertices.
  ConvexOutline(const std::vector<Eigen::Vector3d>& hull, const Eigen::Vector3d& normal);

  /// True when p projects inside the outline or onto its border.
  bool Contains(const Eigen::Vector3d& p) const;

 private:
  /* A point projects inside iff it lies left of every edge (a, b): ((b - a) x (p - a)) . n >= 0,
     i.e. (n x (b - a)) . (p - a) >= 0. */
  std::vector<Eigen::Vector3d> inward_;  // n x (b - a), per edge
  std::vector<Eigen::Vector3d> origin_;  // a, per edge
};

}  // namespace sati::perception
