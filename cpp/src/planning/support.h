#pragma once
/* internal: support functions of convex shapes, for separating-plane tests in the collision
   checker.

   The support of a shape along a direction d is the largest d·x over its points x. Two shapes
   whose supports along a unit axis n leave a gap (the smallest n·x of one exceeds the largest
   of the other) are apart by at least that gap: a cheap proof of separation, and a lower bound
   on their distance, that never claims a collision. A non-convex shape is given its convex
   hull's support (that of its vertices), which contains it, so the proof still holds. */

#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "sati/planning/scene.h"

namespace sati::planning::internal {

class Support {
 public:
  /* No support: every test is left to the exact check. */
  Support() = default;
  /* The convex hull of points, expressed in the frame by moving them by pose. Given the
     triangles of the hull whose vertices the points are, the support walks its vertex graph
     from a hint (the last extreme vertex) instead of scanning every point. */
  static Support Points(const std::vector<Eigen::Vector3d>& points,
                        const Eigen::Isometry3d& pose = Eigen::Isometry3d::Identity(),
                        const std::vector<Eigen::Vector3i>& hull_triangles = {});
  /* A box of full edge lengths size centred at pose. */
  static Support Box(const Eigen::Vector3d& size, const Eigen::Isometry3d& pose);
  /* A sphere, a cylinder (axis z of pose, full length) or a capsule (segment along z of pose of
     that length, without the caps). */
  static Support Sphere(double radius, const Eigen::Isometry3d& pose);
  static Support Cylinder(double radius, double length, const Eigen::Isometry3d& pose);
  static Support Capsule(double radius, double length, const Eigen::Isometry3d& pose);
  /* A scene shape at its pose (a point-cloud obstacle gets none). */
  static Support Of(const SceneBox& shape);

  bool empty() const { return kind_ == Kind::kNone; }
  /* The largest d·x over the shape (d in the shape's frame, any length). hint: where a walk
     over a hull's vertices starts, updated to where it ended (any value is safe). */
  double operator()(const Eigen::Vector3d& d, int* hint = nullptr) const;

 private:
  enum class Kind { kNone, kPoints, kBox, kRound };
  Kind kind_ = Kind::kNone;
  std::vector<double> x_, y_, z_;  // kPoints, structure of arrays for the vectorized scan
  std::vector<int> first_, next_;  // kPoints of a hull: vertex k's neighbours next_[first_[k]..]
  Eigen::Matrix3d axes_ = Eigen::Matrix3d::Identity();  // kBox, kRound: the shape's axes
  Eigen::Vector3d centre_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d half_ = Eigen::Vector3d::Zero();  // kBox half sizes; kRound: (0, 0, half length)
  double radius_ = 0.0;       // kRound: added along |d| (sphere, capsule)
  double disc_ = 0.0;         // kRound: a disc of this radius across z (cylinder)
};

/* The gap along the unit world axis n between shape a (support sa, frame pose pa) and shape b:
   the smallest n·x over b minus the largest over a. Positive: they are at least that far apart. */
double SeparationAlong(const Eigen::Vector3d& n, const Support& sa, const Eigen::Isometry3d& pa,
                       const Support& sb, const Eigen::Isometry3d& pb, int* hint_a = nullptr,
                       int* hint_b = nullptr);

}  // namespace sati::planning::internal
