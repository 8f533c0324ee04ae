/* PlaneConvexHull (monotone chain) against ProjectedHull (PCL's qhull) on random and degenerate
   inputs: the same polygon (each vertex of one on the other's border, equal areas, both
   counter-clockwise about the normal), every projected point inside it. */
#include "sati/perception/convex_outline.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <random>

#include <gtest/gtest.h>
#include <pcl/surface/convex_hull.h>

namespace sati::perception {
namespace {

double SignedArea(const std::vector<Eigen::Vector3d>& hull, const Eigen::Vector3d& n) {
  double area = 0.0;
  for (std::size_t i = 0; i < hull.size(); ++i) area += hull[i].cross(hull[(i + 1) % hull.size()]).dot(n);
  return 0.5 * area;
}

/* The reference: qhull (pcl::ConvexHull in 2D) of the points projected onto plane,
   counter-clockwise about its normal, as the organized table's hull was taken before
   PlaneConvexHull; fewer than 3 vertices when the points are degenerate. */
std::vector<Eigen::Vector3d> ProjectedHull(const pcl::PointCloud<pcl::PointXYZ>& points, const Eigen::Vector4d& plane) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr projected(new pcl::PointCloud<pcl::PointXYZ>);
  const Eigen::Vector3d n = plane.head<3>();
  for (const auto& pt : points.points) {
    const Eigen::Vector3d p = pt.getVector3fMap().cast<double>();
    const Eigen::Vector3d q = p - (n.dot(p) + plane[3]) * n;
    projected->push_back(pcl::PointXYZ(static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(q.z())));
  }
  std::vector<Eigen::Vector3d> hull;
  if (projected->size() < 3) return hull;
  pcl::ConvexHull<pcl::PointXYZ> chull;
  chull.setDimension(2);
  chull.setInputCloud(projected);
  pcl::PointCloud<pcl::PointXYZ> vertices;
  chull.reconstruct(vertices);
  for (const auto& v : vertices.points) hull.emplace_back(v.x, v.y, v.z);
  if (hull.size() >= 3 && SignedArea(hull, n) < 0) std::reverse(hull.begin(), hull.end());
  return hull;
}

double DistanceToBorder(const Eigen::Vector3d& p, const std::vector<Eigen::Vector3d>& hull) {
  double best = 1e300;
  for (std::size_t i = 0; i < hull.size(); ++i) {
    const Eigen::Vector3d a = hull[i], ab = hull[(i + 1) % hull.size()] - a;
    const double t = std::clamp((p - a).dot(ab) / std::max(ab.squaredNorm(), 1e-300), 0.0, 1.0);
    best = std::min(best, (p - (a + t * ab)).norm());
  }
  return best;
}

Eigen::Vector4d RandomPlane(std::mt19937& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  const Eigen::Vector3d n = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
  return Eigen::Vector4d(n.x(), n.y(), n.z(), g(rng));
}

/* Points near the plane (up to 2 cm off it): a disc, a square with a dense border, or a blob. */
pcl::PointCloud<pcl::PointXYZ> RandomPoints(std::mt19937& rng, const Eigen::Vector4d& plane, int count, int shape,
                                            double offset) {
  const Eigen::Vector3d n = plane.head<3>(), u = n.unitOrthogonal(), v = n.cross(u);
  const Eigen::Vector3d origin = -plane[3] * n + offset * u;
  std::uniform_real_distribution<double> unit(-1.0, 1.0), off(-0.02, 0.02);
  std::normal_distribution<double> g(0.0, 0.3);
  pcl::PointCloud<pcl::PointXYZ> out;
  for (int i = 0; i < count; ++i) {
    double a = unit(rng), b = unit(rng);
    if (shape == 0) {
      while (a * a + b * b > 1.0) a = unit(rng), b = unit(rng);
    } else if (shape == 1) {
      if (i % 2 == 0) (i % 4 == 0 ? a : b) = i % 8 < 4 ? 1.0 : -1.0;  // on the square's sides
    } else {
      a = g(rng), b = g(rng);
    }
    const Eigen::Vector3f p = (origin + a * u + 0.6 * b * v + off(rng) * n).cast<float>();
    out.push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  }
  return out;
}

void ExpectSamePolygon(const pcl::PointCloud<pcl::PointXYZ>& points, const Eigen::Vector4d& plane) {
  const std::vector<Eigen::Vector3d> dut = PlaneConvexHull(points, plane);
  const std::vector<Eigen::Vector3d> pcl_hull = ProjectedHull(points, plane);
  ASSERT_GE(pcl_hull.size(), 3u);
  ASSERT_GE(dut.size(), 3u);
  const Eigen::Vector3d n = plane.head<3>();
  const double area = SignedArea(pcl_hull, n);
  EXPECT_GT(SignedArea(dut, n), 0.0);  // counter-clockwise about the normal
  double magnitude = 0.0;
  for (const auto& v : pcl_hull) magnitude = std::max(magnitude, v.cwiseAbs().maxCoeff());
  const double kOnBorder = 1e-9 + 8 * std::numeric_limits<float>::epsilon() * magnitude;  // float rounding
  double perimeter = 0.0;
  for (std::size_t i = 0; i < pcl_hull.size(); ++i) perimeter += (pcl_hull[(i + 1) % pcl_hull.size()] - pcl_hull[i]).norm();
  EXPECT_NEAR(SignedArea(dut, n), area, kOnBorder * perimeter);
  for (const auto& v : dut) EXPECT_LT(DistanceToBorder(v, pcl_hull), kOnBorder);
  for (const auto& v : pcl_hull) EXPECT_LT(DistanceToBorder(v, dut), kOnBorder);
  /* Convex: no turn to the right beyond rounding. */
  for (std::size_t i = 0; i < dut.size(); ++i) {
    const Eigen::Vector3d& a = dut[i];
    const Eigen::Vector3d& b = dut[(i + 1) % dut.size()];
    const Eigen::Vector3d& c = dut[(i + 2) % dut.size()];
    EXPECT_GT((b - a).cross(c - b).dot(n), -kOnBorder * (c - a).norm());
  }
  /* Every projected point inside or on the border. */
  const ConvexOutline outline(dut, n);
  for (const auto& pt : points.points) {
    const Eigen::Vector3d p = pt.getVector3fMap().cast<double>();
    const Eigen::Vector3d q = p - (n.dot(p) + plane[3]) * n;
    if (!outline.Contains(q)) EXPECT_LT(DistanceToBorder(q, dut), kOnBorder);
  }
}

TEST(ConvexOutlineTest, PlaneHullIsQhullsPolygonOnRandomClouds) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 60; ++trial) {
    const Eigen::Vector4d plane = RandomPlane(rng);
    const int count = trial % 5 == 0 ? 4 + trial % 7 : 50 + 97 * trial;
    SCOPED_TRACE("trial " + std::to_string(trial));
    ExpectSamePolygon(RandomPoints(rng, plane, count, trial % 3, trial % 4 == 0 ? 50.0 : 0.0), plane);
  }
}

TEST(ConvexOutlineTest, PlaneHullHandlesDuplicatesAndCollinearPoints) {
  std::mt19937 rng(5);
  const Eigen::Vector4d plane(0.0, -0.6, -0.8, 1.2);
  const Eigen::Vector3d n = plane.head<3>(), u = n.unitOrthogonal(), v = n.cross(u);
  auto at = [&](double a, double b) {
    const Eigen::Vector3f p = (-plane[3] * n + a * u + b * v).cast<float>();
    return pcl::PointXYZ(p.x(), p.y(), p.z());
  };
  /* Every point repeated, and points along the edges of a triangle. */
  pcl::PointCloud<pcl::PointXYZ> repeated = RandomPoints(rng, plane, 200, 0, 0.0);
  repeated += repeated;
  ExpectSamePolygon(repeated, plane);
  pcl::PointCloud<pcl::PointXYZ> triangle;
  for (int i = 0; i <= 20; ++i) {
    const double t = i / 20.0;
    triangle.push_back(at(t, 0.0));
    triangle.push_back(at(1.0 - t, t));
    triangle.push_back(at(0.0, 1.0 - t));
  }
  ExpectSamePolygon(triangle, plane);

  /* Degenerate sets: no polygon. */
  pcl::PointCloud<pcl::PointXYZ> line, same, two;
  for (int i = 0; i < 30; ++i) line.push_back(at(0.01 * i, 0.02 * i));
  for (int i = 0; i < 5; ++i) same.push_back(at(0.3, 0.4));
  two.push_back(at(0.0, 0.0));
  two.push_back(at(1.0, 0.0));
  for (const auto* cloud : {&line, &same, &two}) {
    EXPECT_LT(PlaneConvexHull(*cloud, plane).size(), 3u);
  }
  EXPECT_TRUE(PlaneConvexHull(pcl::PointCloud<pcl::PointXYZ>(), plane).empty());
}

TEST(ConvexOutlineTest, Hull2dKeepsEveryPointInside) {
  std::mt19937 rng(9);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<Eigen::Vector2d> pts;
    for (int i = 0; i < 20 + 300 * trial; ++i) pts.emplace_back(g(rng), trial % 2 ? g(rng) : std::round(4 * g(rng)) / 4);
    const std::vector<std::size_t> hull = ConvexHull2d(pts);
    ASSERT_GE(hull.size(), 3u);
    for (std::size_t i = 0; i < hull.size(); ++i) {
      const Eigen::Vector2d a = pts[hull[i]], ab = pts[hull[(i + 1) % hull.size()]] - a;
      for (const auto& p : pts) EXPECT_GE(ab.x() * (p - a).y() - ab.y() * (p - a).x(), -1e-12);
    }
  }
}


/* ConvexHull2d to the bit against the plain form it speeds up: the octagon of the first
   extremes along x, x + y, y, y - x (largest then smallest) as one scalar scan, the points not
   strictly inside it (Cross <= 0 on some edge) sorted by (x, y, index), Andrew's monotone
   chain. Same indices in the same order. */
namespace reference {

double Cross(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

std::vector<std::size_t> ConvexHull2d(const std::vector<Eigen::Vector2d>& pts) {
  if (pts.empty()) return {};
  std::size_t arg[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  const auto keys = [](const Eigen::Vector2d& p) { return std::array<double, 4>{p.x(), p.x() + p.y(), p.y(), p.y() - p.x()}; };
  std::array<double, 4> hi = keys(pts.front()), lo = hi;
  for (std::size_t i = 1; i < pts.size(); ++i) {
    const std::array<double, 4> k = keys(pts[i]);
    for (int d = 0; d < 4; ++d) {
      if (k[d] > hi[d]) hi[d] = k[d], arg[d] = i;
      if (k[d] < lo[d]) lo[d] = k[d], arg[d + 4] = i;
    }
  }
  std::vector<Eigen::Vector2d> poly;
  for (std::size_t e : arg)
    if (poly.empty() || (pts[e] - poly.back()).squaredNorm() > 0) poly.push_back(pts[e]);
  std::vector<std::size_t> kept;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    bool inside = poly.size() >= 3;
    for (std::size_t e = 0; inside && e < poly.size(); ++e)
      if (Cross(poly[e], poly[(e + 1) % poly.size()], pts[i]) <= 0) inside = false;
    if (!inside) kept.push_back(i);
  }
  std::sort(kept.begin(), kept.end(), [&pts](std::size_t a, std::size_t b) {
    const Eigen::Vector2d &p = pts[a], &q = pts[b];
    return p.x() < q.x() || (p.x() == q.x() && (p.y() < q.y() || (p.y() == q.y() && a < b)));
  });
  if (kept.size() < 3) return kept;
  std::vector<std::size_t> hull(2 * kept.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < kept.size(); ++i) {
    while (k >= 2 && !(Cross(pts[hull[k - 2]], pts[hull[k - 1]], pts[kept[i]]) > 0)) --k;
    hull[k++] = kept[i];
  }
  for (std::size_t i = kept.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && !(Cross(pts[hull[k - 2]], pts[hull[k - 1]], pts[kept[i - 1]]) > 0)) --k;
    hull[k++] = kept[i - 1];
  }
  hull.resize(k - 1);
  return hull;
}

}  // namespace reference

/* Point sets of many shapes: filled, ring-like outlines (most points near the hull), grids
   with duplicates, collinear lines, a single repeated point, tiny sets, and scales from 1e-300
   (squared distances underflow) to 1e300 (sums overflow), mixed with -0.0. */
std::vector<Eigen::Vector2d> RandomPointSet(std::mt19937& rng, int shape) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::uniform_int_distribution<int> count(0, 3000), few(0, 5), cell(-3, 3);
  const double scales[] = {1.0, 1e-3, 1e3, 1e-300, 1e300, 1e-160, 1e160};
  const double scale = scales[std::uniform_int_distribution<int>(0, 6)(rng)];
  const int n = shape == 5 ? few(rng) : count(rng);
  const Eigen::Vector2d c(unit(rng), unit(rng)), dir = Eigen::Vector2d(unit(rng), unit(rng)).normalized();
  std::vector<Eigen::Vector2d> pts;
  for (int i = 0; i < n; ++i) {
    Eigen::Vector2d p;
    switch (shape) {
      case 0: p = Eigen::Vector2d(unit(rng), unit(rng)); break;
      case 1: {  // a ring: an outline
        const double a = 3.14159 * unit(rng), r = 1.0 + 0.01 * unit(rng);
        p = Eigen::Vector2d(r * std::cos(a), 0.6 * r * std::sin(a));
        break;
      }
      case 2: p = Eigen::Vector2d(cell(rng), cell(rng)); break;
      case 3: p = c + unit(rng) * dir; break;
      case 4: p = c; break;
      case 5: p = Eigen::Vector2d(cell(rng), unit(rng)); break;
      default: p = Eigen::Vector2d(std::round(4 * unit(rng)) * 0.25, unit(rng) > 0 ? -0.0 : 0.0); break;
    }
    pts.push_back(scale * p);
  }
  if (!pts.empty() && shape != 4) std::shuffle(pts.begin(), pts.end(), rng);
  return pts;
}

TEST(ConvexOutlineTest, Hull2dIsTheReferenceToTheBit) {
  std::mt19937 rng(20261217);
  for (int trial = 0; trial < 3500; ++trial) {
    const int shape = trial % 7;
    const std::vector<Eigen::Vector2d> pts = RandomPointSet(rng, shape);
    const std::vector<std::size_t> expected = reference::ConvexHull2d(pts);
    ASSERT_EQ(ConvexHull2d(pts), expected) << "trial " << trial << " shape " << shape << " of " << pts.size() << " points";
  }
}

}  // namespace
}  // namespace sati::perception
