#include "sphere_model.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "fcl/convex_hull.h"

namespace sati::planning::internal {

namespace {

/* The smallest sphere about the centre of the points' bounding box (in the frame axes) that
   holds them all. */
Sphere Enclose(const std::vector<Eigen::Vector3d>& points, const Eigen::Matrix3d& axes) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
  for (const auto& p : points) {
    const Eigen::Vector3d l = axes.transpose() * p;
    lo = lo.cwiseMin(l);
    hi = hi.cwiseMax(l);
  }
  Sphere s;
  s.centre = axes * (0.5 * (lo + hi));
  for (const auto& p : points) s.radius = std::max(s.radius, (p - s.centre).norm());
  return s;
}

}  // namespace

std::vector<Sphere> CoverPoints(const std::vector<Eigen::Vector3d>& vertices) {
  if (vertices.empty()) return {};
  return {Enclose(vertices, Eigen::Matrix3d::Identity())};
}

std::vector<Sphere> CoverConvex(const std::vector<Eigen::Vector3d>& vertices,
                                const std::vector<std::pair<int, int>>& edges, int max_spheres) {
  if (vertices.size() < 2) return CoverPoints(vertices);
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& v : vertices) mean += v;
  mean /= static_cast<double>(vertices.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& v : vertices) cov += (v - mean) * (v - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  Eigen::Matrix3d axes = eig.eigenvectors();  // ascending eigenvalues: column 2 is the longest
  if (axes.determinant() < 0) axes.col(0) *= -1.0;
  const Eigen::Vector3d axis = axes.col(2);
  std::vector<double> t(vertices.size());
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    const Eigen::Vector3d l = axes.transpose() * vertices[i];
    lo = lo.cwiseMin(l);
    hi = hi.cwiseMax(l);
    t[i] = l.z();
  }
  const Eigen::Vector3d extent = hi - lo;
  const double length = extent.z(), width = std::max(extent.x(), extent.y());
  int slabs = 1;
  if (width > 0) slabs = static_cast<int>(std::ceil(4.0 * length / width));
  slabs = std::clamp(slabs, 1, std::max(1, max_spheres));
  std::vector<Sphere> spheres;
  for (int k = 0; k < slabs; ++k) {
    const double t0 = lo.z() + length * k / slabs;
    const double t1 = k + 1 == slabs ? hi.z() : lo.z() + length * (k + 1) / slabs;
    std::vector<Eigen::Vector3d> piece;
    for (std::size_t i = 0; i < vertices.size(); ++i) {
      if (t[i] >= t0 && t[i] <= t1) piece.push_back(vertices[i]);
    }
    for (const auto& [a, b] : edges) {
      for (double plane : {t0, t1}) {
        if ((t[a] < plane) == (t[b] < plane) || t[a] == t[b]) continue;
        const double s = (plane - t[a]) / (t[b] - t[a]);
        piece.push_back(vertices[a] + s * (vertices[b] - vertices[a]));
      }
    }
    if (piece.empty()) continue;
    Sphere s = Enclose(piece, axes);
    s.radius *= 1.0 + 1e-9;
    s.radius += 1e-9;  // rounding of the crossing points
    spheres.push_back(s);
  }
  return spheres;
}

namespace {

std::vector<std::pair<int, int>> Edges(const TriangleMesh& hull) {
  std::vector<std::pair<int, int>> edges;
  edges.reserve(hull.triangles.size() * 3);
  for (const auto& tri : hull.triangles) {
    for (int e = 0; e < 3; ++e) {
      const int a = tri[e], b = tri[(e + 1) % 3];
      edges.emplace_back(std::min(a, b), std::max(a, b));
    }
  }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  return edges;
}

}  // namespace

std::vector<Sphere> CoverHull(const TriangleMesh& hull, int max_spheres) {
  return CoverConvex(hull.vertices, Edges(hull), max_spheres);
}

std::vector<Sphere> CoverBox(const Eigen::Vector3d& size, int max_spheres) {
  std::vector<Eigen::Vector3d> corners;
  for (int c = 0; c < 8; ++c) {
    corners.emplace_back(((c & 1) ? 0.5 : -0.5) * size.x(), ((c & 2) ? 0.5 : -0.5) * size.y(),
                         ((c & 4) ? 0.5 : -0.5) * size.z());
  }
  std::vector<std::pair<int, int>> edges;  // corners differing in one bit
  for (int a = 0; a < 8; ++a) {
    for (int bit : {1, 2, 4}) {
      if ((a & bit) == 0) edges.emplace_back(a, a | bit);
    }
  }
  return CoverConvex(corners, edges, max_spheres);
}

std::vector<Sphere> CoverCylinder(double radius, double length, int max_spheres) {
  constexpr int kSides = 16;
  const double r = radius / std::cos(M_PI / kSides);  // the prism contains the cylinder
  std::vector<Eigen::Vector3d> v;
  std::vector<std::pair<int, int>> edges;
  for (int i = 0; i < kSides; ++i) {
    const double a = 2.0 * M_PI * i / kSides;
    for (double z : {-0.5 * length, 0.5 * length}) v.emplace_back(r * std::cos(a), r * std::sin(a), z);
    const int j = (i + 1) % kSides;
    edges.emplace_back(2 * i, 2 * i + 1);
    edges.emplace_back(2 * i, 2 * j);
    edges.emplace_back(2 * i + 1, 2 * j + 1);
  }
  return CoverConvex(v, edges, max_spheres);
}

std::vector<Sphere> CoverShape(const SceneBox& shape) {
  switch (shape.shape) {
    case ShapeType::kBox:
      return CoverBox(shape.size);
    case ShapeType::kSphere:
      return {{Eigen::Vector3d::Zero(), shape.radius}};
    case ShapeType::kCylinder:
      return CoverCylinder(shape.radius, shape.length);
    case ShapeType::kCapsule: {
      auto spheres = CoverCylinder(shape.radius, shape.length);
      for (double z : {-0.5, 0.5}) spheres.push_back({{0, 0, z * shape.length}, shape.radius});
      return spheres;
    }
    case ShapeType::kConvexMesh:
    case ShapeType::kMesh:
      try {
        return CoverHull(ConvexHull(TriangleMesh{shape.vertices, shape.triangles}));
      } catch (const std::runtime_error&) {
        return CoverPoints(shape.vertices);  // flat or tiny
      }
    case ShapeType::kPoints:
      break;
  }
  return {};
}

Sphere Enclosing(const std::vector<Sphere>& spheres) {
  if (spheres.empty()) return {};
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
  for (const auto& s : spheres) {
    lo = lo.cwiseMin(s.centre - Eigen::Vector3d::Constant(s.radius));
    hi = hi.cwiseMax(s.centre + Eigen::Vector3d::Constant(s.radius));
  }
  Sphere out;
  out.centre = 0.5 * (lo + hi);
  for (const auto& s : spheres) {
    out.radius = std::max(out.radius, (s.centre - out.centre).norm() + s.radius);
  }
  return out;
}

std::vector<Sphere> Transformed(const std::vector<Sphere>& spheres, const Eigen::Isometry3d& pose) {
  std::vector<Sphere> out = spheres;
  for (auto& s : out) s.centre = pose * s.centre;
  return out;
}

}  // namespace sati::planning::internal
