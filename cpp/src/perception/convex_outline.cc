#include "sati/perception/convex_outline.h"

#include <algorithm>
#include <array>
#include <limits>
#include <stdexcept>

#include <Eigen/Geometry>

namespace sati::perception {
namespace {

double Cross(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

/* The indices of pts that can be hull vertices (Akl-Toussaint): all but those strictly inside
   the polygon of the first point of largest x, x + y, y, y - x, -x, -x - y, -y and x - y (the
   directions (1, 0), (1, 1), ... in angular order: a convex, counter-clockwise polygon), found
   in one pass (a negated direction's first maximum is the first minimum of its positive one). */
std::vector<std::size_t> HullCandidates(const std::vector<Eigen::Vector2d>& pts) {
  std::size_t arg[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  const auto keys = [](const Eigen::Vector2d& p) {
    return std::array<double, 4>{p.x(), p.x() + p.y(), p.y(), p.y() - p.x()};
  };
  std::array<double, 4> hi = keys(pts.front()), lo = hi;
  for (std::size_t i = 1; i < pts.size(); ++i) {
    const std::array<double, 4> k = keys(pts[i]);
    for (int d = 0; d < 4; ++d) {
      if (k[d] > hi[d]) hi[d] = k[d], arg[d] = i;
      if (k[d] < lo[d]) lo[d] = k[d], arg[d + 4] = i;
    }
  }
  std::vector<Eigen::Vector2d> poly;
  for (std::size_t e : arg) {
    const Eigen::Vector2d& extreme = pts[e];
    if (poly.empty() || (extreme - poly.back()).squaredNorm() > 0) poly.push_back(extreme);
  }
  auto strictly_inside = [&poly](const Eigen::Vector2d& p) {
    if (poly.size() < 3) return false;
    for (std::size_t i = 0, j = 1; i < poly.size(); ++i, j = j + 1 == poly.size() ? 0 : j + 1)
      if (Cross(poly[i], poly[j], p) <= 0) return false;
    return true;
  };
  std::vector<std::size_t> kept;
  for (std::size_t i = 0; i < pts.size(); ++i)
    if (!strictly_inside(pts[i])) kept.push_back(i);
  return kept;
}

}  // namespace

std::vector<std::size_t> ConvexHull2d(const std::vector<Eigen::Vector2d>& pts) {
  if (pts.empty()) return {};
  std::vector<std::size_t> kept = HullCandidates(pts);
  std::sort(kept.begin(), kept.end(), [&pts](std::size_t a, std::size_t b) {
    const Eigen::Vector2d &p = pts[a], &q = pts[b];
    return p.x() < q.x() || (p.x() == q.x() && (p.y() < q.y() || (p.y() == q.y() && a < b)));
  });
  if (kept.size() < 3) return kept;
  std::vector<std::size_t> hull(2 * kept.size());
  std::size_t k = 0;
  auto turns_left = [&](std::size_t c) { return Cross(pts[hull[k - 2]], pts[hull[k - 1]], pts[c]) > 0; };
  for (std::size_t i = 0; i < kept.size(); ++i) {  // lower chain
    while (k >= 2 && !turns_left(kept[i])) --k;
    hull[k++] = kept[i];
  }
  for (std::size_t i = kept.size() - 1, t = k + 1; i > 0; --i) {  // upper chain
    while (k >= t && !turns_left(kept[i - 1])) --k;
    hull[k++] = kept[i - 1];
  }
  hull.resize(k - 1);
  return hull;
}

std::vector<Eigen::Vector3d> PlaneConvexHull(const pcl::PointCloud<pcl::PointXYZ>& points, const Eigen::Vector4d& plane) {
  const Eigen::Vector3d n = plane.head<3>();
  /* An orthonormal basis (u, v) of the plane with u x v = n: counter-clockwise in (u, v) is
     counter-clockwise about n. */
  const Eigen::Vector3d u = n.unitOrthogonal(), v = n.cross(u);
  /* Kept between calls: thousands of points per call, no page faults per frame. */
  thread_local std::vector<Eigen::Vector3d> projected;
  thread_local std::vector<Eigen::Vector2d> uv;
  projected.clear(), uv.clear();
  projected.reserve(points.size()), uv.reserve(points.size());
  double magnitude = 0.0;
  for (const auto& pt : points.points) {
    const Eigen::Vector3d p = pt.getVector3fMap().cast<double>();
    const Eigen::Vector3d q = (p - (n.dot(p) + plane[3]) * n).cast<float>().cast<double>();
    projected.push_back(q);
    uv.emplace_back(q.dot(u), q.dot(v));
    magnitude = std::max(magnitude, q.cwiseAbs().maxCoeff());
  }
  std::vector<Eigen::Vector3d> hull;
  if (projected.size() < 3) return hull;
  const std::vector<std::size_t> vertices = ConvexHull2d(uv);
  /* The float projections of collinear points stray from their line by up to their rounding:
     a polygon no wider than a few roundings is a line. */
  double area = 0.0, perimeter = 0.0;
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    const Eigen::Vector2d& a = uv[vertices[i]];
    const Eigen::Vector2d& b = uv[vertices[(i + 1) % vertices.size()]];
    area += a.x() * b.y() - a.y() * b.x(), perimeter += (b - a).norm();
  }
  const double rounding = 8.0 * std::numeric_limits<float>::epsilon() * magnitude;
  if (vertices.size() < 3 || 0.5 * area <= rounding * perimeter) return hull;
  for (std::size_t i : vertices) hull.push_back(projected[i]);
  return hull;
}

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
