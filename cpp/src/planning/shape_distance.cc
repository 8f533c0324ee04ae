#include "shape_distance.h"

#include <algorithm>
#include <cmath>

namespace sati::planning::internal {

namespace {

/* Signed distance from p to the box of half sizes h at the origin. */
double BoxDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& h) {
  const Eigen::Vector3d q = p.cwiseAbs() - h;
  return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
}

}  // namespace

ShapeDistance::ShapeDistance(const SceneBox& shape, const Eigen::Vector3d& lo,
                             const Eigen::Vector3d& hi) {
  to_local_ = shape.pose.inverse();
  radius_ = shape.radius;
  half_length_ = 0.5 * shape.length;
  switch (shape.shape) {
    case ShapeType::kBox:
      kind_ = Kind::kBox;
      half_ = 0.5 * shape.size;
      return;
    case ShapeType::kSphere:
      kind_ = Kind::kSphere;
      return;
    case ShapeType::kCylinder:
      kind_ = Kind::kCylinder;
      return;
    case ShapeType::kCapsule:
      kind_ = Kind::kCapsule;
      return;
    default:
      kind_ = Kind::kBounds;
      to_local_ = Eigen::Translation3d(-0.5 * (lo + hi)) * Eigen::Isometry3d::Identity();
      half_ = 0.5 * (hi - lo);
  }
}

double ShapeDistance::operator()(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d l = to_local_ * p;
  switch (kind_) {
    case Kind::kBox:
    case Kind::kBounds:
      return BoxDistance(l, half_);
    case Kind::kSphere:
      return l.norm() - radius_;
    case Kind::kCylinder: {
      // std::hypot is several times slower than the plain root and its care is not needed here.
      const double dr = std::sqrt(l.x() * l.x() + l.y() * l.y()) - radius_;
      const double dz = std::abs(l.z()) - half_length_;
      const double er = std::max(dr, 0.0), ez = std::max(dz, 0.0);
      return std::sqrt(er * er + ez * ez) + std::min(std::max(dr, dz), 0.0);
    }
    case Kind::kCapsule: {
      const double z = std::clamp(l.z(), -half_length_, half_length_);
      return (l - Eigen::Vector3d(0, 0, z)).norm() - radius_;
    }
  }
  return 0.0;
}

}  // namespace sati::planning::internal
