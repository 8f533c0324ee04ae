#pragma once
/* internal: the distance from a point to a world shape, for the sphere tests of the collision
   checker. Exact for boxes, spheres, cylinders and capsules; for the other shapes (meshes,
   point-cloud occupancy) the distance to their world bounding box, a lower bound. */

#include <Eigen/Geometry>

#include "sati/planning/scene.h"

namespace sati::planning::internal {

class ShapeDistance {
 public:
  /* shape: the world shape; lo, hi: its world axis-aligned bounding box (used for the shapes
     without a closed form). */
  ShapeDistance(const SceneBox& shape, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi);

  /* A lower bound on the distance from the world point p to the shape: exact where the shape
     has a closed form, zero or negative when p is inside. */
  double operator()(const Eigen::Vector3d& p) const;
  /* True when the distance is exact (the shape has a closed form), not a lower bound. */
  bool exact() const { return kind_ != Kind::kBounds; }

 private:
  enum class Kind { kBox, kSphere, kCylinder, kCapsule, kBounds };
  Kind kind_ = Kind::kBounds;
  Eigen::Isometry3d to_local_ = Eigen::Isometry3d::Identity();
  Eigen::Vector3d half_ = Eigen::Vector3d::Zero();  // box half sizes; bounds: half extent
  double radius_ = 0.0;
  double half_length_ = 0.0;
};

}  // namespace sati::planning::internal
