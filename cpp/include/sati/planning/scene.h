#pragma once
/// \file
/// The collision scene around the robot: world boxes (the table and perceived objects, as
/// perception reports them) and boxes attached to robot links (a grasped object, a tool).
/// Updated incrementally by id; every change bumps revision() so checkers resync cheaply.

#include <Eigen/Geometry>
#include <map>
#include <string>
#include <vector>

namespace sati::planning {

/// The shape of a world object. Cylinders and capsules have their axis along the local z.
/// kPoints is an occupancy obstacle from a point cloud: every cube of the resolution's edge
/// (an octree leaf) that holds a point is occupied (MoveIt's octomap role).
/// kConvexMesh is the convex hull of its vertices; kMesh is the triangle surface as given
/// (concave allowed; like any triangle mesh it has no inside). Neither is grown by the clearance.
enum class ShapeType { kBox, kCylinder, kSphere, kCapsule, kPoints, kConvexMesh, kMesh };

/// A shape fixed in the world (the name is historical: boxes came first).
struct SceneBox {
  std::string id;
  Eigen::Vector3d size = Eigen::Vector3d::Zero();          ///< box: full edge lengths, m
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  ///< shape centre in the world frame
  ShapeType shape = ShapeType::kBox;
  double radius = 0.0;  ///< cylinder, sphere, capsule, m
  double length = 0.0;  ///< cylinder, capsule: along local z (capsule: without the caps), m
  std::vector<Eigen::Vector3d> points;  ///< kPoints: in the object's frame (pose), m
  double resolution = 0.02;             ///< kPoints: voxel edge, m (> 0)
  /// kConvexMesh, kMesh: vertices in the object's frame (m) and triangles (vertex indices; a
  /// convex mesh may have none). When mesh_file is set, Scene::Upsert loads it (scaled by
  /// mesh_scale) into them.
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> triangles;
  std::string mesh_file;
  Eigen::Vector3d mesh_scale = Eigen::Vector3d::Ones();
};

/// An object that moves with a robot link (the name is historical: boxes came first). Any
/// world shape but a point cloud.
struct AttachedBox {
  std::string id;
  int link = -1;  ///< robot link it is attached to
  /// The shape, with its pose in the link frame (shape.id is ignored).
  SceneBox shape;
  /// Robot links the object may touch (the fingers holding it); the attach link is always
  /// allowed.
  std::vector<int> touch_links;
};

class Scene {
 public:
  /// Adds a world shape or moves / resizes the one with the same id. An attached box of that id
  /// is detached first. \throws std::invalid_argument if a size, radius or length is negative
  /// or not finite.
  void Upsert(const SceneBox& box);
  /// Removes the world or attached box id. \returns false if there was none.
  bool Remove(const std::string& id);
  /// Attaches box (new, or replacing any world / attached box of that id).
  /// \throws std::invalid_argument as Upsert does, or for a point cloud.
  void Attach(const AttachedBox& box);
  /// Turns attached box id back into a world box at world_pose. \returns false if not attached.
  bool Detach(const std::string& id, const Eigen::Isometry3d& world_pose);
  void Clear();

  /// Extra distance every world and attached box is grown by on each side, m (default 0.01).
  /// \throws std::invalid_argument if negative or not finite.
  void set_padding(double padding);
  double padding() const { return padding_; }

  const std::map<std::string, SceneBox>& boxes() const { return boxes_; }
  const std::map<std::string, AttachedBox>& attached() const { return attached_; }
  /// Increases on every change.
  std::uint64_t revision() const { return revision_; }

 private:
  std::map<std::string, SceneBox> boxes_;
  std::map<std::string, AttachedBox> attached_;
  double padding_ = 0.01;
  std::uint64_t revision_ = 1;
};

}  // namespace sati::planning
