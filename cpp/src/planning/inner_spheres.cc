#include "inner_spheres.h"

#include <algorithm>
#include <cmath>

#include "shape_distance.h"

namespace sati::planning::internal {

namespace {

/* A sphere of the largest radius inside the boundary at centre (depth: the centre's distance
   inside), shrunk so that rounding cannot put it outside; false when it is too small. */
bool Keep(const Eigen::Vector3d& centre, double depth, double min_radius,
          std::vector<Sphere>& out) {
  const double radius = depth * (1.0 - 1e-9) - 1e-9;
  if (!(radius >= min_radius)) return false;
  out.push_back({centre, radius});
  return true;
}

}  // namespace

std::vector<Sphere> InsideHull(const TriangleMesh& hull,
                               const std::vector<Eigen::Vector3d>& centres, double min_radius) {
  std::vector<Sphere> out;
  if (hull.vertices.size() < 4 || hull.triangles.empty()) return out;
  Eigen::Vector3d inside = Eigen::Vector3d::Zero();  // the vertices' mean: inside a solid hull
  for (const auto& v : hull.vertices) inside += v;
  inside /= static_cast<double>(hull.vertices.size());
  // Each face as an outward unit normal n and offset d: the polytope is n.x <= d for all.
  std::vector<Eigen::Vector3d> normals;
  std::vector<double> offsets;
  for (const auto& t : hull.triangles) {
    const Eigen::Vector3d& a = hull.vertices[t[0]];
    Eigen::Vector3d n = (hull.vertices[t[1]] - a).cross(hull.vertices[t[2]] - a);
    const double area = n.norm();
    if (area < 1e-12) continue;  // no plane; the faces around it bound the polytope
    n /= area;
    if (n.dot(inside - a) > 0) n = -n;
    normals.push_back(n);
    offsets.push_back(n.dot(a));
  }
  if (normals.size() < 4) return out;
  for (const auto& c : centres) {
    double depth = INFINITY;
    for (std::size_t f = 0; f < normals.size(); ++f) {
      depth = std::min(depth, offsets[f] - normals[f].dot(c));
    }
    Keep(c, depth, min_radius, out);
  }
  return out;
}

std::vector<Sphere> InsideShape(const SceneBox& shape,
                                const std::vector<Eigen::Vector3d>& centres, double min_radius) {
  std::vector<Sphere> out;
  const ShapeDistance distance(shape, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  if (!distance.exact()) return out;
  for (const auto& c : centres) Keep(c, -distance(c), min_radius, out);
  return out;
}

std::vector<Eigen::Vector3d> Centres(const std::vector<Sphere>& spheres) {
  std::vector<Eigen::Vector3d> out;
  out.reserve(spheres.size());
  for (const auto& s : spheres) out.push_back(s.centre);
  return out;
}

}  // namespace sati::planning::internal
