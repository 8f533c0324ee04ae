#include "sati/perception/oriented_box.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <utility>

#include <Eigen/Eigenvalues>

#include "sati/perception/convex_outline.h"

namespace sati::perception {
namespace {

Eigen::Matrix2d PointCovariance(const std::vector<Eigen::Vector2d>& pts) {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& q : pts) mean += q;
  mean /= static_cast<double>(pts.size());
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (const auto& q : pts) cov += (q - mean) * (q - mean).transpose();
  return cov / static_cast<double>(pts.size());
}

/* Covariance of the centres of the occupied cells. The sensor samples the faces it sees
   unevenly (dense near, sparse far; side faces project onto thin lines along the footprint's
   edges), which tilts a plain PCA by several degrees; occupancy weights the footprint evenly.
   The cells are marked in a dense grid over the points' bounding rectangle (one pass, no sort)
   unless that grid would be much larger than the points (a tiny cell: sorted cell keys). */
Eigen::Matrix2d CellCovariance(const std::vector<Eigen::Vector2d>& pts, double cell) {
  Eigen::Vector2d lo = pts.front(), hi = pts.front();
  for (const auto& q : pts) lo = lo.cwiseMin(q), hi = hi.cwiseMax(q);
  const Eigen::Vector2d origin((std::floor(lo.x() / cell)) * cell, (std::floor(lo.y() / cell)) * cell);
  const auto nx = static_cast<std::size_t>((hi.x() - origin.x()) / cell) + 1;
  const auto ny = static_cast<std::size_t>((hi.y() - origin.y()) / cell) + 1;
  std::vector<Eigen::Vector2d> centres;
  if (nx > (std::size_t{1} << 20) || ny > (std::size_t{1} << 20) || nx * ny > 16 * pts.size() + 65536) {
    /* Cells much smaller than the points spacing: the distinct cells by sorting. */
    centres = pts;
    std::sort(centres.begin(), centres.end(), [cell](const auto& a, const auto& b) {
      const double ax = std::floor(a.x() / cell), bx = std::floor(b.x() / cell);
      return ax < bx || (ax == bx && std::floor(a.y() / cell) < std::floor(b.y() / cell));
    });
    const auto same = [cell](const auto& a, const auto& b) {
      return std::floor(a.x() / cell) == std::floor(b.x() / cell) && std::floor(a.y() / cell) == std::floor(b.y() / cell);
    };
    centres.erase(std::unique(centres.begin(), centres.end(), same), centres.end());
    for (auto& c : centres) c = Eigen::Vector2d((std::floor(c.x() / cell) + 0.5) * cell, (std::floor(c.y() / cell) + 0.5) * cell);
    return PointCovariance(centres);
  }
  thread_local std::vector<std::uint8_t> occupied;  // kept between calls
  occupied.assign(nx * ny, 0);
  for (const auto& q : pts) {
    const auto i = std::min(nx - 1, static_cast<std::size_t>((q.x() - origin.x()) / cell));
    const auto j = std::min(ny - 1, static_cast<std::size_t>((q.y() - origin.y()) / cell));
    occupied[i * ny + j] = 1;
  }
  for (std::size_t i = 0; i < nx; ++i)
    for (std::size_t j = 0; j < ny; ++j)
      if (occupied[i * ny + j]) centres.emplace_back(origin.x() + (i + 0.5) * cell, origin.y() + (j + 0.5) * cell);
  return PointCovariance(centres);
}

/* The q- and (1 - q)-quantiles (0 = minimum, 1 = maximum), q <= 0.5, by selection: the second
   one runs only over the values the first left above its pick. Reorders values. */
std::pair<double, double> QuantilePair(std::vector<double>& values, double q) {
  const auto lo = static_cast<std::size_t>(std::lround(q * static_cast<double>(values.size() - 1)));
  const auto hi = static_cast<std::size_t>(std::lround((1.0 - q) * static_cast<double>(values.size() - 1)));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(lo), values.end());
  const double low = values[lo];
  if (hi > lo)
    std::nth_element(values.begin() + static_cast<std::ptrdiff_t>(lo) + 1, values.begin() + static_cast<std::ptrdiff_t>(hi),
                     values.end());
  return {low, values[hi]};
}

/* The q-quantile (0 = minimum, 1 = maximum) by selection; reorders values. */
double Quantile(std::vector<double>& values, double q) {
  const auto k = static_cast<std::size_t>(std::lround(q * static_cast<double>(values.size() - 1)));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
  return values[k];
}

/* The convex hull's vertices of pts, counter-clockwise. */
std::vector<Eigen::Vector2d> HullPoints(const std::vector<Eigen::Vector2d>& pts) {
  std::vector<Eigen::Vector2d> hull;
  for (std::size_t i : ConvexHull2d(pts)) hull.push_back(pts[i]);
  return hull;
}

/* Eigenvalue ratio (minor / major) above which the PCA axes are not trusted. */
constexpr double kNearIsotropic = 0.7;

/* The in-plane direction whose bounding rectangle of pts has the least area, searched over
   [0, 90) degrees in 1-degree steps and refined to 0.1 degree; the result is the rectangle's
   longer side. Used when the footprint is near-square, where PCA's axes are arbitrary; the
   extents depend only on the convex hull, so pts is the hull's vertices. */
Eigen::Vector2d MinAreaDirection(const std::vector<Eigen::Vector2d>& pts) {
  auto area = [&pts](double theta, double* long_side_angle) {
    const Eigen::Vector2d a(std::cos(theta), std::sin(theta)), b(-a.y(), a.x());
    double lo_a = 1e300, hi_a = -1e300, lo_b = 1e300, hi_b = -1e300;
    for (const auto& p : pts) {
      const double pa = p.dot(a), pb = p.dot(b);
      lo_a = std::min(lo_a, pa), hi_a = std::max(hi_a, pa);
      lo_b = std::min(lo_b, pb), hi_b = std::max(hi_b, pb);
    }
    *long_side_angle = (hi_a - lo_a) >= (hi_b - lo_b) ? theta : theta + M_PI / 2;
    return (hi_a - lo_a) * (hi_b - lo_b);
  };
  double best = 1e300, best_theta = 0.0, angle = 0.0;
  for (int step = 0; step < 90; ++step) {
    const double theta = step * M_PI / 180.0, value = area(theta, &angle);
    if (value < best) best = value, best_theta = theta;
  }
  const double coarse = best_theta;
  for (int step = -10; step <= 10; ++step) {
    const double theta = coarse + step * M_PI / 1800.0, value = area(theta, &angle);
    if (value < best) best = value, best_theta = theta;
  }
  area(best_theta, &angle);
  return Eigen::Vector2d(std::cos(angle), std::sin(angle));
}

}  // namespace

OrientedBox FitPseudo2dBox(const PointView& cloud, const std::vector<int>& indices,
                           const Eigen::Vector4d& plane, const Eigen::Vector3d& reference_x,
                           double cell_size, double extent_quantile, double pca_min_height) {
  if (indices.size() < 3) throw std::invalid_argument("FitPseudo2dBox needs at least 3 points");
  const Eigen::Vector3d n = plane.head<3>().normalized();
  const double d = plane[3] / plane.head<3>().norm();
  /* An in-plane basis (u, v) with u along the reference: 2D coordinates of the projections. */
  Eigen::Vector3d u = reference_x - reference_x.dot(n) * n;
  if (u.norm() < 1e-6) throw std::invalid_argument("FitPseudo2dBox: reference_x is parallel to the normal");
  u.normalize();
  const Eigen::Vector3d v = n.cross(u);

  /* 2D PCA of the projected points, each occupied grid cell counted once (cell_size > 0). */
  /* Kept between calls (a floor's big clusters are tens of thousands of points: no allocation
     and no page faults per object and frame). */
  thread_local std::vector<Eigen::Vector2d> uv, raised;
  thread_local std::vector<double> h;  // height above the plane
  uv.clear(), raised.clear(), h.clear();
  uv.reserve(indices.size()), raised.reserve(indices.size()), h.reserve(indices.size());
  for (int idx : indices) {
    const Eigen::Vector3d p = cloud[static_cast<std::size_t>(idx)].cast<double>();
    uv.emplace_back(p.dot(u), p.dot(v));
    h.push_back(n.dot(p) + d);
    if (h.back() >= pca_min_height) raised.push_back(uv.back());
  }
  const auto& pca_points = raised.size() >= 3 ? raised : uv;
  const Eigen::Matrix2d cov = cell_size > 0 ? CellCovariance(pca_points, cell_size) : PointCovariance(pca_points);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
  Eigen::Vector2d major = eig.eigenvectors().col(1);  // eigenvalues ascend
  /* A near-square footprint has two nearly equal eigenvalues and PCA's axes are then set by
     noise; its sides are found as the minimum-area rectangle instead. */
  if (eig.eigenvalues()(0) > kNearIsotropic * eig.eigenvalues()(1)) major = MinAreaDirection(HullPoints(pca_points));
  /* The sign convention: x . u > 0, or x . v > 0 when x is perpendicular to u. */
  if (major.x() < 0 || (major.x() == 0 && major.y() < 0)) major = -major;
  const Eigen::Vector2d minor(-major.y(), major.x());  // z x x in the (u, v) plane

  /* M and N along the box axes (trimmed by extent_quantile); the bottom is the plane. */
  thread_local std::vector<double> a, b;
  a.clear(), b.clear();
  a.reserve(uv.size()), b.reserve(uv.size());
  for (const auto& q : uv) {
    a.push_back(q.dot(major));
    b.push_back(q.dot(minor));
  }
  const auto [a_lo, a_hi] = QuantilePair(a, extent_quantile);
  const auto [b_lo, b_hi] = QuantilePair(b, extent_quantile);
  const Eigen::Vector3d lo(a_lo, b_lo, 0.0);
  const Eigen::Vector3d hi(a_hi, b_hi, std::max(0.0, Quantile(h, 1.0 - extent_quantile)));
  OrientedBox box;
  box.axes.col(0) = major.x() * u + major.y() * v;
  box.axes.col(1) = minor.x() * u + minor.y() * v;
  box.axes.col(2) = n;
  box.size = hi - lo;
  const Eigen::Vector3d c = lo + 0.5 * (hi - lo);  // paper eq. 1, in (x, y, height) coordinates
  /* A point with plane coordinates (a, b) and height h is a x + b y + (h - d) n. */
  box.center = c.x() * box.axes.col(0) + c.y() * box.axes.col(1) + (c.z() - d) * n;
  return box;
}

}  // namespace sati::perception
