#pragma once
/// \file
/// Whether a point lies over a plane's convex outline (its hull, seen along the normal).

#include <vector>

#include <Eigen/Core>

namespace sati::perception {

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
