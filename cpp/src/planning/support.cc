#include "support.h"

#include <algorithm>
#include <cmath>

namespace sati::planning::internal {

Support Support::Points(const std::vector<Eigen::Vector3d>& points, const Eigen::Isometry3d& pose,
                        const std::vector<Eigen::Vector3i>& hull_triangles) {
  Support s;
  if (points.empty()) return s;
  s.kind_ = Kind::kPoints;
  s.x_.reserve(points.size());
  s.y_.reserve(points.size());
  s.z_.reserve(points.size());
  for (const auto& p : points) {
    const Eigen::Vector3d q = pose * p;
    s.x_.push_back(q.x());
    s.y_.push_back(q.y());
    s.z_.push_back(q.z());
  }
  if (hull_triangles.empty()) return s;
  const int n = static_cast<int>(points.size());
  std::vector<std::vector<int>> around(n);
  for (const auto& t : hull_triangles) {
    for (int e = 0; e < 3; ++e) {
      const int u = t[e], v = t[(e + 1) % 3];
      if (u < 0 || v < 0 || u >= n || v >= n) return s;  // not this point set's hull: scan
      around[u].push_back(v);
      around[v].push_back(u);
    }
  }
  s.first_.push_back(0);
  for (auto& list : around) {
    std::sort(list.begin(), list.end());
    list.erase(std::unique(list.begin(), list.end()), list.end());
    if (list.empty()) {  // a point off the hull's surface: a walk could miss it
      s.first_.clear();
      s.next_.clear();
      return s;
    }
    s.next_.insert(s.next_.end(), list.begin(), list.end());
    s.first_.push_back(static_cast<int>(s.next_.size()));
  }
  return s;
}

Support Support::Box(const Eigen::Vector3d& size, const Eigen::Isometry3d& pose) {
  Support s;
  s.kind_ = Kind::kBox;
  s.axes_ = pose.linear();
  s.centre_ = pose.translation();
  s.half_ = 0.5 * size.cwiseAbs();
  return s;
}

Support Support::Sphere(double radius, const Eigen::Isometry3d& pose) {
  return Capsule(radius, 0.0, pose);
}

Support Support::Cylinder(double radius, double length, const Eigen::Isometry3d& pose) {
  Support s = Capsule(0.0, length, pose);
  s.disc_ = radius;
  return s;
}

Support Support::Capsule(double radius, double length, const Eigen::Isometry3d& pose) {
  Support s;
  s.kind_ = Kind::kRound;
  s.axes_ = pose.linear();
  s.centre_ = pose.translation();
  s.half_ = Eigen::Vector3d(0, 0, 0.5 * std::abs(length));
  s.radius_ = std::abs(radius);
  return s;
}

Support Support::Of(const SceneBox& shape) {
  switch (shape.shape) {
    case ShapeType::kBox:
      return Box(shape.size, shape.pose);
    case ShapeType::kSphere:
      return Sphere(shape.radius, shape.pose);
    case ShapeType::kCylinder:
      return Cylinder(shape.radius, shape.length, shape.pose);
    case ShapeType::kCapsule:
      return Capsule(shape.radius, shape.length, shape.pose);
    case ShapeType::kConvexMesh:
    case ShapeType::kMesh:
      return Points(shape.vertices, shape.pose);
    case ShapeType::kPoints:
      break;
  }
  return {};
}

double Support::operator()(const Eigen::Vector3d& d, int* hint) const {
  switch (kind_) {
    case Kind::kNone:
      return INFINITY;
    case Kind::kPoints: {
      const double dx = d.x(), dy = d.y(), dz = d.z();
      const std::size_t n = x_.size();
      if (!first_.empty()) {
        // On a convex polytope a vertex no neighbour of which is strictly better is an extreme
        // one (the edges at a vertex span the cone holding the polytope), ties or not; the
        // values only rise, so the walk ends.
        int at = hint != nullptr && *hint >= 0 && static_cast<std::size_t>(*hint) < n ? *hint : 0;
        double best = dx * x_[at] + dy * y_[at] + dz * z_[at];
        for (bool moved = true; moved;) {
          moved = false;
          for (int k = first_[at]; k < first_[at + 1]; ++k) {
            const int v = next_[k];
            const double value = dx * x_[v] + dy * y_[v] + dz * z_[v];
            if (value > best) {
              best = value;
              at = v;
              moved = true;
              break;
            }
          }
        }
        if (hint != nullptr) *hint = at;
        return best;
      }
      double best = -INFINITY;
      for (std::size_t i = 0; i < n; ++i) best = std::max(best, dx * x_[i] + dy * y_[i] + dz * z_[i]);
      return best;
    }
    case Kind::kBox: {
      const Eigen::Vector3d l = axes_.transpose() * d;
      return centre_.dot(d) + l.cwiseAbs().dot(half_);
    }
    case Kind::kRound: {
      const Eigen::Vector3d l = axes_.transpose() * d;
      return centre_.dot(d) + half_.z() * std::abs(l.z()) +
             disc_ * std::sqrt(l.x() * l.x() + l.y() * l.y()) + radius_ * d.norm();
    }
  }
  return INFINITY;
}

double SeparationAlong(const Eigen::Vector3d& n, const Support& sa, const Eigen::Isometry3d& pa,
                       const Support& sb, const Eigen::Isometry3d& pb, int* hint_a,
                       int* hint_b) {
  const double top_a = n.dot(pa.translation()) + sa(pa.linear().transpose() * n, hint_a);
  const double bottom_b = n.dot(pb.translation()) - sb(-(pb.linear().transpose() * n), hint_b);
  return bottom_b - top_a;
}

}  // namespace sati::planning::internal
