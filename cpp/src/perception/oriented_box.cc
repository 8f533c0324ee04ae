#include "sati/perception/oriented_box.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <stdexcept>
#include <utility>

#include <Eigen/Eigenvalues>

#include "box_passes.h"
#include "sati/perception/convex_outline.h"
#include "tail_selection.h"

namespace sati::perception {
namespace {

Eigen::Matrix2d PointCovariance(const Eigen::Vector2d* pts, std::size_t count) {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (std::size_t k = 0; k < count; ++k) mean += pts[k];
  mean /= static_cast<double>(count);
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (std::size_t k = 0; k < count; ++k) cov += (pts[k] - mean) * (pts[k] - mean).transpose();
  return cov / static_cast<double>(count);
}

/* The centres of g's occupied cells, row by row, into out (room for nx * ny); returns their
   count. Each cell's centre is written and the count advanced by its byte, with no branch
   (which cells are occupied is too irregular to predict), and eight empty cells are skipped
   at once. */
std::size_t OccupiedCentres(const internal::CellGrid& g, Eigen::Vector2d* out) {
  std::size_t n = 0;
  for (std::size_t i = 0; i < g.nx; ++i) {
    const double x = g.origin.x() + (i + 0.5) * g.cell;
    const std::uint8_t* const row = g.occupied + i * g.ny;
    const auto add = [&](std::size_t j) {
      out[n] = Eigen::Vector2d(x, g.origin.y() + (j + 0.5) * g.cell);
      n += row[j];
    };
    std::size_t j = 0;
    for (; j + 8 <= g.ny; j += 8) {
      std::uint64_t eight;
      std::memcpy(&eight, row + j, sizeof eight);
      if (eight != 0)
        for (std::size_t b = 0; b < 8; ++b) add(j + b);
    }
    for (; j < g.ny; ++j) add(j);
  }
  return n;
}

/* Covariance of the centres of the occupied cells of the points of p at least min_height
   high, whose bounding rectangle is [lo, hi] (pts: the same points, packed; called for only
   when the cells are tiny). The sensor samples the faces it sees unevenly (dense near, sparse
   far; side faces project onto thin lines along the footprint's edges), which tilts a plain PCA
   by several degrees; occupancy weights the footprint evenly. The cells are marked in a dense
   grid over the bounding rectangle (one pass, no sort) unless that grid would be much larger
   than the points (a tiny cell: sorted cell keys). */
template <class Packed>
Eigen::Matrix2d CellCovariance(const internal::Projection& p, std::size_t count, double min_height, std::size_t pca_count,
                               const Eigen::Vector2d& lo, const Eigen::Vector2d& hi, double cell, Packed&& pts) {
  const Eigen::Vector2d origin((std::floor(lo.x() / cell)) * cell, (std::floor(lo.y() / cell)) * cell);
  const auto nx = static_cast<std::size_t>((hi.x() - origin.x()) / cell) + 1;
  const auto ny = static_cast<std::size_t>((hi.y() - origin.y()) / cell) + 1;
  thread_local std::vector<Eigen::Vector2d> centres;
  centres.clear();
  if (nx > (std::size_t{1} << 20) || ny > (std::size_t{1} << 20) || nx * ny > 16 * pca_count + 65536 ||
      nx * ny >= (std::size_t{1} << 31) - 1) {  // MarkCells' 32-bit cell indices
    /* Cells much smaller than the points spacing: the distinct cells by sorting. */
    const std::vector<Eigen::Vector2d>& packed = pts();
    centres.assign(packed.begin(), packed.end());
    std::sort(centres.begin(), centres.end(), [cell](const auto& a, const auto& b) {
      const double ax = std::floor(a.x() / cell), bx = std::floor(b.x() / cell);
      return ax < bx || (ax == bx && std::floor(a.y() / cell) < std::floor(b.y() / cell));
    });
    const auto same = [cell](const auto& a, const auto& b) {
      return std::floor(a.x() / cell) == std::floor(b.x() / cell) && std::floor(a.y() / cell) == std::floor(b.y() / cell);
    };
    centres.erase(std::unique(centres.begin(), centres.end(), same), centres.end());
    for (auto& c : centres) c = Eigen::Vector2d((std::floor(c.x() / cell) + 0.5) * cell, (std::floor(c.y() / cell) + 0.5) * cell);
    return PointCovariance(centres.data(), centres.size());
  }
  thread_local std::vector<std::uint8_t> occupied;  // kept between calls
  occupied.assign(nx * ny + 1, 0);                  // + the grid's spare byte
  const internal::CellGrid grid{origin, cell, nx, ny, occupied.data()};
  internal::MarkCells(p, count, min_height, grid);
  thread_local internal::Scratch<Eigen::Vector2d> cell_centres;
  Eigen::Vector2d* const out = cell_centres.Get(nx * ny);
  return PointCovariance(out, OccupiedCentres(grid, out));
}

/* Values sampled for the quantiles' cuts from n: about 0.7 n^(2/3), at least 128 (all of them
   below that), which balanced the work on the sample against that on the tails its cuts keep
   (4 standard deviations of the sample's count wide: about 4 n sqrt(q / m)) on the bench's
   objects (0.5 n^(2/3) measured the same; the floor of 256 cost small objects more once the
   tails' selection was cheap); none below 64 (the plain selection). */
std::size_t SampleSize(std::size_t n) {
  if (n < 64) return 0;
  return std::min(n, std::max<std::size_t>(128, static_cast<std::size_t>(0.7 * std::cbrt(static_cast<double>(n) * n))));
}

/* The rank of the q-quantile (0 = minimum, 1 = maximum) of n values. */
std::size_t QuantileRank(std::size_t n, double q) {
  return static_cast<std::size_t>(std::lround(q * static_cast<double>(n - 1)));
}

/* The extents of the points along the box's axes and up: the q- and (1 - q)-quantiles of the
   coordinates along major and minor, the (1 - q)-quantile of the heights. The cuts come from a
   sample of points at fractions 0.5 + i phi (mod 1) of the list (the golden-ratio sequence:
   spread evenly, with no stride for the image's rows to beat with). */
void SelectExtents(const internal::Projection& p, std::size_t count, const Eigen::Vector2d& major,
                   const Eigen::Vector2d& minor, double q, Eigen::Vector3d* lo, Eigen::Vector3d* hi) {
  const std::size_t lo_rank = QuantileRank(count, q), hi_rank = QuantileRank(count, 1.0 - q);
  thread_local internal::ExtentSelections s;
  thread_local std::vector<double> sample_a, sample_b, sample_h;
  const std::size_t m = SampleSize(count);
  sample_a.resize(m), sample_b.resize(m), sample_h.resize(m);
  double t = 0.5;
  for (std::size_t i = 0; i < m; ++i) {
    const auto k = std::min(count - 1, static_cast<std::size_t>(t * static_cast<double>(count)));
    const Eigen::Vector2d uv(p.u[k], p.v[k]);
    sample_a[i] = uv.dot(major), sample_b[i] = uv.dot(minor), sample_h[i] = p.h[k];
    t += 0.6180339887498949;
    if (t >= 1.0) t -= 1.0;
  }
  s.along_major.Plan(count, lo_rank, hi_rank, sample_a);
  s.along_minor.Plan(count, lo_rank, hi_rank, sample_b);
  s.up.Plan(count, internal::TailSelection::kNone, hi_rank, sample_h);
  internal::FeedExtents(p, count, major, minor, s);
  double unused;
  if (!s.along_major.Finish(&lo->x(), &hi->x()) || !s.along_minor.Finish(&lo->y(), &hi->y()) ||
      !s.up.Finish(&unused, &hi->z())) {
    s.along_major.Open(), s.along_minor.Open(), s.up.Open();
    internal::FeedExtents(p, count, major, minor, s);
    s.along_major.Finish(&lo->x(), &hi->x()), s.along_minor.Finish(&lo->y(), &hi->y()), s.up.Finish(&unused, &hi->z());
  }
  lo->z() = 0.0;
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

  /* One pass over the points: their plane coordinates (u, v) and heights above the plane. */
  const std::size_t count = indices.size();
  thread_local internal::Scratch<double> u_scratch, v_scratch, h_scratch;
  internal::Projection p{u_scratch.Get(count), v_scratch.Get(count), h_scratch.Get(count)};
  internal::Project(cloud, indices, internal::PlaneFrame{u, v, n, d}, pca_min_height, p);
  /* 2D PCA of the projected points, each occupied grid cell counted once (cell_size > 0):
     those at least pca_min_height high, or all when fewer than 3 are. */
  const bool all = p.raised_count < 3;
  const double pca_floor = all ? -std::numeric_limits<double>::infinity() : pca_min_height;
  const std::size_t pca_count = all ? count : p.raised_count;
  /* The PCA's points packed (u, v), in order, made only when a step needs them. */
  thread_local std::vector<Eigen::Vector2d> packed;
  bool have_packed = false;
  const auto pca_points = [&]() -> const std::vector<Eigen::Vector2d>& {
    if (!have_packed) {
      packed.clear();
      for (std::size_t k = 0; k < count; ++k)
        if (p.h[k] >= pca_floor) packed.emplace_back(p.u[k], p.v[k]);
      have_packed = true;
    }
    return packed;
  };
  Eigen::Vector2d pca_lo = p.raised_lo, pca_hi = p.raised_hi;
  if (all) {
    pca_lo = pca_hi = pca_points().front();
    for (const auto& q : pca_points()) pca_lo = pca_lo.cwiseMin(q), pca_hi = pca_hi.cwiseMax(q);
  }
  const Eigen::Matrix2d cov =
      cell_size > 0 ? CellCovariance(p, count, pca_floor, pca_count, pca_lo, pca_hi, cell_size, pca_points)
                    : PointCovariance(pca_points().data(), pca_count);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
  Eigen::Vector2d major = eig.eigenvectors().col(1);  // eigenvalues ascend
  /* A near-square footprint has two nearly equal eigenvalues and PCA's axes are then set by
     noise; its sides are found as the minimum-area rectangle instead. */
  if (eig.eigenvalues()(0) > kNearIsotropic * eig.eigenvalues()(1)) major = MinAreaDirection(HullPoints(pca_points()));
  /* The sign convention: x . u > 0, or x . v > 0 when x is perpendicular to u. */
  if (major.x() < 0 || (major.x() == 0 && major.y() < 0)) major = -major;
  const Eigen::Vector2d minor(-major.y(), major.x());  // z x x in the (u, v) plane

  /* M and N along the box axes and the top (trimmed by extent_quantile); the bottom is the
     plane. */
  /* NaN unless selected (only points that break the precondition, non-finite ones, leave a
     selection short even over all values). */
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN()), hi = lo;
  SelectExtents(p, count, major, minor, extent_quantile, &lo, &hi);
  hi.z() = std::max(0.0, hi.z());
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
