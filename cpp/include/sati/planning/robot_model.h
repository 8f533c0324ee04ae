#pragma once
/// \file
/// A robot read from a URDF (urdfdom) plus an SRDF beside it: links with their collision
/// geometry, joints, joint-position variables with limits, planning groups, named states and
/// forward kinematics. Immutable after Load; safe to share between threads.

#include <Eigen/Geometry>
#include <map>
#include <string>
#include <vector>

#include "sati/planning/srdf.h"

namespace sati::planning {

enum class GeometryType { kMesh, kBox, kSphere, kCylinder };

/// One <collision> element of a link.
struct CollisionGeometry {
  GeometryType type = GeometryType::kBox;
  Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();  ///< in the link frame
  /// Box: full edge lengths (m). Sphere: radius in x. Cylinder: radius in x, length in y.
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
  std::string mesh_path;  ///< resolved absolute path of the mesh file
  Eigen::Vector3d mesh_scale = Eigen::Vector3d::Ones();
};

struct Link {
  std::string name;
  int parent_joint = -1;  ///< -1 for the root link
  int parent_link = -1;
  std::vector<CollisionGeometry> collision;
};

enum class JointType { kFixed, kRevolute, kContinuous, kPrismatic };

struct Joint {
  std::string name;
  JointType type = JointType::kFixed;
  int parent_link = -1;
  int child_link = -1;
  Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();  ///< child frame in parent frame
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();           ///< unit axis in the child frame
  /// Index into the state vector, or -1 for fixed and mimic joints.
  int variable = -1;
  /// For a mimic joint: position = multiplier * state[mimic_variable] + offset. A mimic tag on a
  /// fixed joint is ignored; a joint mimicking a fixed joint stays at offset.
  int mimic_variable = -1;
  double mimic_multiplier = 1.0;
  double mimic_offset = 0.0;
};

/// A joint-position variable (one per moving, non-mimic joint).
struct Variable {
  std::string name;
  int joint = -1;
  double lower = 0.0;         ///< rad or m
  double upper = 0.0;         ///< rad or m
  double max_velocity = 0.0;  ///< rad/s or m/s, from the URDF <limit velocity>
};

/// A planning group resolved against the URDF: its variables in base -> tip order.
struct Group {
  std::string name;
  int base_link = -1;  ///< -1 when the SRDF gives no chain
  int tip_link = -1;   ///< the default tool frame for IK; -1 when the SRDF gives no chain
  std::vector<int> variables;
  /// For each link: true when its pose depends on one of the group's variables.
  std::vector<bool> moves_link;
};

struct NamedState {
  std::string name;
  std::string group;
  std::map<int, double> positions;  ///< variable index -> position
};

/// Thrown by RobotModel::Load when the URDF, the SRDF or their references are unusable.
class RobotLoadError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class RobotModel {
 public:
  /// Reads a URDF and its SRDF.
  /// \param[in] urdf_path the URDF file. Mesh file names may be absolute, relative to the URDF's
  ///   folder, file:// or package:// (resolved against the URDF's folder and its parents).
  /// \param[in] srdf_path the SRDF file; empty means none (no groups, no named states).
  /// \throws RobotLoadError naming the file and the element at fault.
  static RobotModel Load(const std::string& urdf_path, const std::string& srdf_path);

  const std::string& name() const { return name_; }
  const std::string& urdf_path() const { return urdf_path_; }
  const std::vector<Link>& links() const { return links_; }
  const std::vector<Joint>& joints() const { return joints_; }
  const std::vector<Variable>& variables() const { return variables_; }
  const std::vector<Group>& groups() const { return groups_; }
  const std::vector<NamedState>& named_states() const { return named_states_; }
  /// SRDF <disable_collisions> pairs as link indices (links missing from the URDF dropped).
  const std::vector<std::pair<int, int>>& srdf_disabled_pairs() const { return srdf_disabled_; }
  int num_variables() const { return static_cast<int>(variables_.size()); }

  /// Index of the link / variable / group of that name, or -1.
  int FindLink(const std::string& name) const;
  int FindVariable(const std::string& name) const;
  const Group* FindGroup(const std::string& name) const;
  const NamedState* FindNamedState(const std::string& name) const;

  /// Mid-range of every variable (0 when 0 is within limits), then every named state called
  /// "ready" or "home" applied on top.
  Eigen::VectorXd DefaultState() const;
  /// Clamps every variable into its limits.
  Eigen::VectorXd Clamp(const Eigen::VectorXd& q) const;
  bool WithinLimits(const Eigen::VectorXd& q, double tolerance = 1e-9) const;

  /// World pose of every link (links are stored parents-first, so one pass suffices).
  /// \param[in] q a full state vector (num_variables()).
  /// \param[out] poses resized to links().size().
  void ComputeLinkPoses(const Eigen::VectorXd& q, std::vector<Eigen::Isometry3d>* poses) const;
  /// World pose of one link.
  Eigen::Isometry3d LinkPose(const Eigen::VectorXd& q, int link) const;

  /// Links whose pose a joint's motion changes (the joint's child and its descendants).
  std::vector<bool> Descendants(int link) const;

 private:
  std::string name_;
  std::string urdf_path_;
  std::vector<Link> links_;
  std::vector<Joint> joints_;
  std::vector<Variable> variables_;
  std::vector<Group> groups_;
  std::vector<NamedState> named_states_;
  std::vector<std::pair<int, int>> srdf_disabled_;
  std::map<std::string, int> link_index_;

  friend class RobotModelBuilder;
};

/// The pose of joint j at position value, relative to its parent link.
Eigen::Isometry3d JointTransform(const Joint& j, double value);

}  // namespace sati::planning
