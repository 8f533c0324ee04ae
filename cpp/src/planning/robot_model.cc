#include "sati/planning/robot_model.h"

#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <filesystem>

namespace sati::planning {
namespace fs = std::filesystem;

namespace {

Eigen::Isometry3d ToIsometry(const urdf::Pose& p) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  t.linear() = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z)
                   .normalized()
                   .toRotationMatrix();
  return t;
}

/* Resolves a URDF mesh file name against the URDF's folder. package://pkg/rest is tried as
   <dir>/rest, <dir>/pkg/rest and the same under each parent folder, since there is no ROS
   package index here. */
std::string ResolveMesh(const std::string& filename, const fs::path& urdf_dir) {
  std::string name = filename;
  if (name.rfind("file://", 0) == 0) name = name.substr(7);
  if (name.rfind("package://", 0) == 0) {
    const std::string rest = name.substr(10);
    const auto slash = rest.find('/');
    std::vector<std::string> candidates = {rest};
    if (slash != std::string::npos) candidates.push_back(rest.substr(slash + 1));
    for (fs::path dir = urdf_dir; !dir.empty(); dir = dir.parent_path()) {
      for (const auto& c : candidates) {
        if (fs::exists(dir / c)) return (dir / c).lexically_normal().string();
      }
      if (dir == dir.parent_path()) break;
    }
    throw RobotLoadError("mesh '" + filename + "' not found under " + urdf_dir.string() +
                         " or its parent folders");
  }
  fs::path p(name);
  if (p.is_relative()) p = urdf_dir / p;
  if (!fs::exists(p)) throw RobotLoadError("mesh file '" + p.string() + "' does not exist");
  return p.lexically_normal().string();
}

CollisionGeometry ToGeometry(const urdf::Collision& c, const fs::path& urdf_dir,
                             const std::string& link) {
  CollisionGeometry g;
  g.origin = ToIsometry(c.origin);
  if (!c.geometry) throw RobotLoadError("link '" + link + "' has a <collision> without geometry");
  switch (c.geometry->type) {
    case urdf::Geometry::BOX: {
      const auto& b = static_cast<const urdf::Box&>(*c.geometry);
      g.type = GeometryType::kBox;
      g.size = Eigen::Vector3d(b.dim.x, b.dim.y, b.dim.z);
      break;
    }
    case urdf::Geometry::SPHERE:
      g.type = GeometryType::kSphere;
      g.size.x() = static_cast<const urdf::Sphere&>(*c.geometry).radius;
      break;
    case urdf::Geometry::CYLINDER: {
      const auto& cy = static_cast<const urdf::Cylinder&>(*c.geometry);
      g.type = GeometryType::kCylinder;
      g.size = Eigen::Vector3d(cy.radius, cy.length, 0.0);
      break;
    }
    case urdf::Geometry::MESH: {
      const auto& m = static_cast<const urdf::Mesh&>(*c.geometry);
      g.type = GeometryType::kMesh;
      g.mesh_path = ResolveMesh(m.filename, urdf_dir);
      g.mesh_scale = Eigen::Vector3d(m.scale.x, m.scale.y, m.scale.z);
      break;
    }
  }
  return g;
}

JointType ToJointType(int type, const std::string& name) {
  switch (type) {
    case urdf::Joint::FIXED:
      return JointType::kFixed;
    case urdf::Joint::REVOLUTE:
      return JointType::kRevolute;
    case urdf::Joint::CONTINUOUS:
      return JointType::kContinuous;
    case urdf::Joint::PRISMATIC:
      return JointType::kPrismatic;
    default:
      throw RobotLoadError("joint '" + name +
                           "' is floating or planar; only fixed, revolute, continuous and "
                           "prismatic joints are supported");
  }
}

}  // namespace

/* Internal: turns the urdfdom tree and the SRDF into RobotModel's flat arrays. */
class RobotModelBuilder {
 public:
  static void Build(const urdf::ModelInterface& urdf, const fs::path& dir, RobotModel& m);
  static void AddGroups(const Srdf& srdf, RobotModel& m, const std::string& where);
};

void RobotModelBuilder::Build(const urdf::ModelInterface& urdf, const fs::path& dir,
                              RobotModel& m) {
  m.name_ = urdf.getName();
  auto root = urdf.getRoot();
  if (!root) throw RobotLoadError("the URDF has no root link");
  std::deque<urdf::LinkConstSharedPtr> queue = {root};
  std::map<std::string, std::string> mimic_of;
  while (!queue.empty()) {  // breadth first: parents before children
    auto ul = queue.front();
    queue.pop_front();
    Link link;
    link.name = ul->name;
    for (const auto& c : ul->collision_array)
      link.collision.push_back(ToGeometry(*c, dir, ul->name));
    if (ul->collision_array.empty() && ul->collision) {
      link.collision.push_back(ToGeometry(*ul->collision, dir, ul->name));
    }
    const int index = static_cast<int>(m.links_.size());
    if (auto uj = ul->parent_joint) {
      Joint j;
      j.name = uj->name;
      j.type = ToJointType(uj->type, uj->name);
      j.parent_link = m.link_index_.at(uj->parent_link_name);
      j.child_link = index;
      j.origin = ToIsometry(uj->parent_to_joint_origin_transform);
      j.axis = Eigen::Vector3d(uj->axis.x, uj->axis.y, uj->axis.z);
      if (j.type != JointType::kFixed) {
        if (j.axis.norm() < 1e-9) throw RobotLoadError("joint '" + j.name + "' has a zero axis");
        j.axis.normalize();
      }
      if (uj->mimic) mimic_of[j.name] = uj->mimic->joint_name;
      if (uj->mimic) {
        j.mimic_multiplier = uj->mimic->multiplier;
        j.mimic_offset = uj->mimic->offset;
      }
      link.parent_joint = static_cast<int>(m.joints_.size());
      link.parent_link = j.parent_link;
      if (j.type != JointType::kFixed && !uj->mimic) {
        Variable v;
        v.name = j.name;
        v.joint = link.parent_joint;
        const bool continuous = j.type == JointType::kContinuous || !uj->limits;
        v.lower = continuous ? -M_PI : uj->limits->lower;
        v.upper = continuous ? M_PI : uj->limits->upper;
        v.max_velocity = (uj->limits && uj->limits->velocity > 0) ? uj->limits->velocity : 1.0;
        if (!(v.lower <= v.upper)) {
          throw RobotLoadError("joint '" + j.name + "' has lower limit above its upper limit");
        }
        j.variable = static_cast<int>(m.variables_.size());
        m.variables_.push_back(v);
      }
      m.joints_.push_back(j);
    }
    m.link_index_[link.name] = index;
    m.links_.push_back(std::move(link));
    for (const auto& child : ul->child_links) queue.push_back(child);
  }
  for (auto& j : m.joints_) {
    auto it = mimic_of.find(j.name);
    if (it == mimic_of.end()) continue;
    if (j.type == JointType::kFixed) {  // MoveIt and pybullet ignore a mimic tag on a fixed joint
      j.mimic_offset = 0.0;
      continue;
    }
    j.mimic_variable = m.FindVariable(it->second);
    if (j.mimic_variable >= 0) continue;
    const bool leader_exists = std::any_of(m.joints_.begin(), m.joints_.end(),
                                           [&](const Joint& o) { return o.name == it->second; });
    if (!leader_exists) {
      throw RobotLoadError("joint '" + j.name + "' mimics '" + it->second +
                           "', which the URDF does not have");
    }
    // The leader is fixed (at 0): the follower stays at its offset.
  }
}

void RobotModelBuilder::AddGroups(const Srdf& srdf, RobotModel& m, const std::string& where) {
  for (const auto& sg : srdf.groups) {
    Group g;
    g.name = sg.name;
    if (!sg.tip_link.empty()) {
      g.base_link = m.FindLink(sg.base_link);
      g.tip_link = m.FindLink(sg.tip_link);
      if (g.base_link < 0 || g.tip_link < 0) {
        throw RobotLoadError(where + ": group '" + sg.name + "' names a link the URDF lacks ('" +
                             sg.base_link + "' or '" + sg.tip_link + "')");
      }
      std::vector<int> vars;
      int link = g.tip_link;
      while (link != g.base_link) {
        const int pj = m.links_[link].parent_joint;
        if (pj < 0) {
          throw RobotLoadError(where + ": group '" + sg.name + "': '" + sg.base_link +
                               "' is not an ancestor of '" + sg.tip_link + "'");
        }
        if (m.joints_[pj].variable >= 0) vars.push_back(m.joints_[pj].variable);
        link = m.links_[link].parent_link;
      }
      g.variables.assign(vars.rbegin(), vars.rend());
    }
    for (const auto& name : sg.subgroups) {
      const Group* sub = m.FindGroup(name);
      if (sub == nullptr) {
        throw RobotLoadError(where + ": group '" + sg.name + "' includes group '" + name +
                             "', which is not declared before it");
      }
      for (int v : sub->variables) {
        if (std::find(g.variables.begin(), g.variables.end(), v) == g.variables.end()) {
          g.variables.push_back(v);
        }
      }
    }
    for (const auto& jn : sg.joints) {
      const int v = m.FindVariable(jn);
      if (v >= 0 && std::find(g.variables.begin(), g.variables.end(), v) == g.variables.end()) {
        g.variables.push_back(v);
      }
    }
    g.moves_link.assign(m.links_.size(), false);
    for (std::size_t l = 0; l < m.links_.size(); ++l) {
      const int pj = m.links_[l].parent_joint;
      if (pj < 0) continue;
      const Joint& j = m.joints_[pj];
      const int driver = j.variable >= 0 ? j.variable : j.mimic_variable;
      const bool own = driver >= 0 && std::find(g.variables.begin(), g.variables.end(), driver) !=
                                          g.variables.end();
      g.moves_link[l] = own || g.moves_link[j.parent_link];
    }
    m.groups_.push_back(std::move(g));
  }
  for (const auto& ss : srdf.group_states) {
    NamedState s;
    s.name = ss.name;
    s.group = ss.group;
    for (const auto& [jn, value] : ss.positions) {
      const int v = m.FindVariable(jn);
      if (v >= 0) s.positions[v] = value;
    }
    m.named_states_.push_back(std::move(s));
  }
  for (const auto& p : srdf.disabled_pairs) {
    const int a = m.FindLink(p.link1);
    const int b = m.FindLink(p.link2);
    if (a >= 0 && b >= 0 && a != b) m.srdf_disabled_.emplace_back(std::min(a, b), std::max(a, b));
  }
}

RobotModel RobotModel::Load(const std::string& urdf_path, const std::string& srdf_path) {
  if (!fs::exists(urdf_path))
    throw RobotLoadError("the URDF file " + urdf_path + " does not exist");
  urdf::ModelInterfaceSharedPtr urdf;
  try {
    urdf = urdf::parseURDFFile(urdf_path);
  } catch (const std::exception& e) {
    throw RobotLoadError("cannot parse the URDF " + urdf_path + ": " + e.what());
  }
  if (!urdf) throw RobotLoadError("cannot parse the URDF " + urdf_path + " (urdfdom refused it)");
  RobotModel m;
  m.urdf_path_ = fs::absolute(urdf_path).lexically_normal().string();
  try {
    RobotModelBuilder::Build(*urdf, fs::path(m.urdf_path_).parent_path(), m);
  } catch (const RobotLoadError& e) {
    throw RobotLoadError(urdf_path + ": " + e.what());
  }
  if (!srdf_path.empty()) {
    Srdf srdf;
    try {
      srdf = LoadSrdfFile(srdf_path);
    } catch (const std::exception& e) {
      throw RobotLoadError(e.what());
    }
    RobotModelBuilder::AddGroups(srdf, m, srdf_path);
  }
  return m;
}

int RobotModel::FindLink(const std::string& name) const {
  auto it = link_index_.find(name);
  return it == link_index_.end() ? -1 : it->second;
}

int RobotModel::FindVariable(const std::string& name) const {
  for (std::size_t i = 0; i < variables_.size(); ++i) {
    if (variables_[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

const Group* RobotModel::FindGroup(const std::string& name) const {
  for (const auto& g : groups_) {
    if (g.name == name) return &g;
  }
  return nullptr;
}

const NamedState* RobotModel::FindNamedState(const std::string& name) const {
  for (const auto& s : named_states_) {
    if (s.name == name) return &s;
  }
  return nullptr;
}

Eigen::VectorXd RobotModel::DefaultState() const {
  Eigen::VectorXd q(num_variables());
  for (int i = 0; i < num_variables(); ++i) {
    const auto& v = variables_[i];
    q[i] = (v.lower <= 0.0 && 0.0 <= v.upper) ? 0.0 : 0.5 * (v.lower + v.upper);
  }
  for (const auto& s : named_states_) {
    if (s.name != "ready" && s.name != "home") continue;
    for (const auto& [var, value] : s.positions) q[var] = value;
  }
  return Clamp(q);
}

Eigen::VectorXd RobotModel::Clamp(const Eigen::VectorXd& q) const {
  Eigen::VectorXd out = q;
  for (int i = 0; i < num_variables(); ++i) {
    out[i] = std::clamp(out[i], variables_[i].lower, variables_[i].upper);
  }
  return out;
}

bool RobotModel::WithinLimits(const Eigen::VectorXd& q, double tolerance) const {
  if (q.size() != num_variables()) return false;
  for (int i = 0; i < num_variables(); ++i) {
    if (!(q[i] >= variables_[i].lower - tolerance && q[i] <= variables_[i].upper + tolerance)) {
      return false;
    }
  }
  return true;
}

Eigen::Isometry3d JointTransform(const Joint& j, double value) {
  Eigen::Isometry3d t = j.origin;
  switch (j.type) {
    case JointType::kRevolute:
    case JointType::kContinuous: {
      // Most joints turn about a frame axis: two columns of the rotation change.
      const Eigen::Vector3d& u = j.axis;
      const int axis = std::abs(u.x()) == 1.0 ? 0 : std::abs(u.y()) == 1.0 ? 1
                       : std::abs(u.z()) == 1.0 ? 2 : -1;
      if (axis < 0) {
        t.rotate(Eigen::AngleAxisd(value, u));
        break;
      }
      const double c = std::cos(value), s = std::sin(value) * u[axis];
      const int a = (axis + 1) % 3, b = (axis + 2) % 3;  // the plane turned, right-handed
      auto m = t.linear();
      const Eigen::Vector3d ca = m.col(a), cb = m.col(b);
      m.col(a) = c * ca + s * cb;
      m.col(b) = c * cb - s * ca;
      break;
    }
    case JointType::kPrismatic:
      t.translate(value * j.axis);
      break;
    case JointType::kFixed:
      break;
  }
  return t;
}

void RobotModel::ComputeLinkPoses(const Eigen::VectorXd& q,
                                  std::vector<Eigen::Isometry3d>* poses) const {
  poses->resize(links_.size());
  (*poses)[0] = Eigen::Isometry3d::Identity();
  for (std::size_t l = 1; l < links_.size(); ++l) {
    const Joint& j = joints_[links_[l].parent_joint];
    double value = 0.0;
    if (j.variable >= 0) {
      value = q[j.variable];
    } else if (j.mimic_variable >= 0) {
      value = j.mimic_multiplier * q[j.mimic_variable] + j.mimic_offset;
    } else {
      value = j.mimic_offset;  // 0, or a follower of a fixed joint
    }
    (*poses)[l] = (*poses)[j.parent_link] * JointTransform(j, value);
  }
}

Eigen::Isometry3d RobotModel::LinkPose(const Eigen::VectorXd& q, int link) const {
  std::vector<Eigen::Isometry3d> poses;
  ComputeLinkPoses(q, &poses);
  return poses.at(link);
}

std::vector<bool> RobotModel::Descendants(int link) const {
  std::vector<bool> out(links_.size(), false);
  out[link] = true;
  for (std::size_t l = link + 1; l < links_.size(); ++l) {
    if (links_[l].parent_link >= 0 && out[links_[l].parent_link]) out[l] = true;
  }
  return out;
}

}  // namespace sati::planning
