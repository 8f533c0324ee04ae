#include "sati/perception/convex_outline.h"

#include <Eigen/Geometry>
#include <stdexcept>

namespace sati::perception {

ConvexOutline::ConvexOutline(const std::vector<Eigen::Vector3d>& hull, const Eigen::Vector3d& normal) {
  if (hull.size() < 3) throw std::invalid_argument("ConvexOutline needs a hull of >= 3 vertices");
  /* Shoelace area about the normal: negative for a clockwise hull, whose inward side is the
     other one. */
  double area = 0.0;
  for (std::size_t i = 0; i < hull.size(); ++i) area += hull[i].cross(hull[(i + 1) % hull.size()]).dot(normal);
  const double side = area < 0 ? -1.0 : 1.0;
  for (std::size_t i = 0; i < hull.size(); ++i) {
    const Eigen::Vector3d& a = hull[i];
    const Eigen::Vector3d& b = hull[(i + 1) % hull.size()];
    inward_.push_back(side * normal.cross(b - a));
    origin_.push_back(a);
  }
}

bool ConvexOutline::Contains(const Eigen::Vector3d& p) const {
  for (std::size_t e = 0; e < inward_.size(); ++e)
    if (inward_[e].dot(p - origin_[e]) < 0) return false;
  return true;
}

}  // namespace sati::perception
