// The planning ops: load_robot, set_state, set_scene, ik, plan, plan_cartesian, check_state,
// fk. Their schema is python/sati/protocol/ops/planning.json. The loaded robot, its scene and
// the current state live in one PlanningService object that the handlers capture.

#include <Eigen/Geometry>
#include <chrono>
#include <filesystem>
#include <memory>

#include "sati/planning/cartesian_path.h"
#include "sati/planning/collision_checker.h"
#include "sati/planning/collision_matrix.h"
#include "sati/planning/ik_solver.h"
#include "sati/planning/motion_planner.h"
#include "sati/planning/robot_model.h"
#include "sati/planning/scene.h"
#include "sati/protocol/op_error.h"
#include "sati/service/op_registry.h"

namespace sati::service {
namespace {

namespace pl = sati::planning;
using protocol::OpError;
using protocol::Value;
using protocol::View;

/* Everything that exists once a robot is loaded. */
struct LoadedRobot {
  std::shared_ptr<const pl::RobotModel> model;
  std::unique_ptr<pl::CollisionChecker> checker;
  std::unique_ptr<pl::IkSolver> ik;
  std::unique_ptr<pl::MotionPlanner> planner;
  pl::Scene scene;
  Eigen::VectorXd state;  // the current state (set_state)
};

/* Calls fn(key, value) for every entry of a map view. */
template <typename Fn>
void ForEachEntry(const View& map, Fn fn) {
  const auto& m = map.object().via.map;
  for (std::uint32_t i = 0; i < m.size; ++i) {
    const std::string key(m.ptr[i].key.via.str.ptr, m.ptr[i].key.via.str.size);
    fn(key, View(&m.ptr[i].val, map.path() + "." + key));
  }
}

Value PoseValue(const Eigen::Isometry3d& t) {
  const Eigen::Quaterniond q(t.linear());
  const double xyzw[4] = {q.x(), q.y(), q.z(), q.w()};
  Value v = Value::MakeMap();
  v.set("frame", "world");
  v.set("position", Value::Floats(t.translation().data(), 3));
  v.set("orientation", Value::Floats(xyzw, 4));
  return v;
}

Value StateValue(const pl::RobotModel& model, const Eigen::VectorXd& q) {
  Value v = Value::MakeMap();
  for (int i = 0; i < model.num_variables(); ++i) v.set(model.variables()[i].name, q[i]);
  return v;
}

Value Names(const std::vector<std::string>& names) {
  Value v = Value::MakeArray();
  for (const auto& n : names) v.push(n);
  return v;
}

Value JointNames(const pl::RobotModel& model, const std::vector<int>& variables) {
  Value v = Value::MakeArray();
  for (int var : variables) v.push(model.variables()[var].name);
  return v;
}

Value TrajectoryValue(const pl::RobotModel& model, const pl::Trajectory& t) {
  Value positions = Value::MakeArray();
  for (const auto& p : t.positions) positions.push(Value::Floats(p.data(), p.size()));
  Value v = Value::MakeMap();
  v.set("joint_names", JointNames(model, t.variables));
  v.set("positions", std::move(positions));
  v.set("times", Value::Floats(t.times));
  return v;
}

/* load_robot's reply: the model's links, joints, groups, named states and disabled pairs. */
Value RobotInfo(const pl::RobotModel& m, const pl::CollisionMatrixResult& acm,
                const Eigen::VectorXd& state) {
  Value links = Value::MakeArray(), joints = Value::MakeArray(), groups = Value::MakeArray(),
        states = Value::MakeArray(), pairs = Value::MakeMap();
  for (const auto& l : m.links()) links.push(l.name);
  for (const auto& v : m.variables()) {
    Value j = Value::MakeMap();
    j.set("name", v.name)
        .set("lower", v.lower)
        .set("upper", v.upper)
        .set("max_velocity", v.max_velocity);
    joints.push(std::move(j));
  }
  for (const auto& g : m.groups()) {
    Value gv = Value::MakeMap();
    gv.set("name", g.name).set("joint_names", JointNames(m, g.variables));
    gv.set("base_link", g.base_link < 0 ? "" : m.links()[g.base_link].name);
    gv.set("tip_link", g.tip_link < 0 ? "" : m.links()[g.tip_link].name);
    groups.push(std::move(gv));
  }
  for (const auto& s : m.named_states()) {
    Value positions = Value::MakeMap();
    for (const auto& [var, value] : s.positions) positions.set(m.variables()[var].name, value);
    Value sv = Value::MakeMap();
    sv.set("name", s.name).set("group", s.group).set("positions", std::move(positions));
    states.push(std::move(sv));
  }
  for (const char* reason : {"User", "Adjacent", "Default", "Always", "Never"}) {
    pairs.set(reason, acm.allowed.Count(reason));
  }
  pairs.set("total", acm.allowed.pairs().size());
  Value pair_list = Value::MakeArray();
  for (const auto& dp : acm.allowed.pairs()) {
    Value pv = Value::MakeMap();
    pv.set("link1", m.links()[dp.link1].name).set("link2", m.links()[dp.link2].name);
    pv.set("reason", dp.reason);
    pair_list.push(std::move(pv));
  }
  Value out = Value::MakeMap();
  out.set("name", m.name()).set("root_link", m.links()[0].name).set("links", std::move(links));
  out.set("joints", std::move(joints)).set("groups", std::move(groups));
  out.set("named_states", std::move(states)).set("state", StateValue(m, state));
  out.set("disabled_pairs", std::move(pairs)).set("disabled_pair_list", std::move(pair_list));
  out.set("matrix_source", acm.source);
  out.set("cache_path", acm.cache_path);
  return out;
}

[[noreturn]] void ThrowStatus(const pl::Status& s) {
  throw OpError(pl::StatusCodeName(s.code), s.message);
}

class PlanningService {
 public:
  Value LoadRobot(const View& args);
  Value SetState(const View& args);
  Value SetScene(const View& args);
  Value Ik(const View& args);
  Value Plan(const View& args);
  Value PlanCartesian(const View& args);
  Value TimePath(const View& args);
  Value CheckState(const View& args);
  Value Fk(const View& args);

 private:
  LoadedRobot& Robot();
  Eigen::VectorXd RequestState(const View& args);
  void ApplyState(const View& map, Eigen::VectorXd& q);
  const pl::Group& FindGroup(const View& name);
  int FindLink(const std::string& name, const std::string& field);
  int ToolLink(const View& args, const pl::Group& group);
  Eigen::Isometry3d ReadPose(const View& pose, const Eigen::VectorXd& q);
  void Attach(const View& spec);
  pl::SceneBox ReadObject(const View& o);
  pl::TimeParams ReadTiming(const View& args, const pl::Group& group, pl::TimeParams defaults);
  void ReadGoal(const View& goal, const pl::Group& group, pl::PlanRequest& req);

  std::unique_ptr<LoadedRobot> robot_;
};

LoadedRobot& PlanningService::Robot() {
  if (!robot_) throw OpError("no_robot", "no robot is loaded; call load_robot first");
  robot_->checker->SetScene(robot_->scene);
  return *robot_;
}

void PlanningService::ApplyState(const View& map, Eigen::VectorXd& q) {
  const pl::RobotModel& model = *robot_->model;
  ForEachEntry(map, [&](const std::string& name, const View& value) {
    const int v = model.FindVariable(name);
    if (v >= 0) {
      q[v] = value.as_double();
      return;
    }
    // A full joint state (MoveIt's, pybullet's) also names fixed and mimic joints: their
    // positions follow from the URDF and the moving joints, so they are ignored.
    const bool known = std::any_of(model.joints().begin(), model.joints().end(),
                                   [&](const pl::Joint& j) { return j.name == name; });
    if (!known)
      throw OpError("not_found",
                    "field '" + value.path() + "': the robot has no joint '" + name + "'");
    value.as_double();  // still a number
  });
}

Eigen::VectorXd PlanningService::RequestState(const View& args) {
  Eigen::VectorXd q = Robot().state;
  if (auto s = args.find("state")) ApplyState(*s, q);
  return q;
}

const pl::Group& PlanningService::FindGroup(const View& name) {
  const std::string n(name.as_str());
  const pl::Group* g = Robot().model->FindGroup(n);
  if (g == nullptr) {
    std::string known;
    for (const auto& group : robot_->model->groups())
      known += (known.empty() ? "" : ", ") + group.name;
    throw OpError("not_found",
                  "field '" + name.path() + "': no group '" + n + "' (groups: " + known + ")");
  }
  if (g->variables.empty()) {
    throw protocol::InvalidArgument("field '" + name.path() + "': group '" + n +
                                    "' has no moving joints (all of its joints are fixed or "
                                    "mimic joints), so it cannot be planned for");
  }
  return *g;
}

int PlanningService::FindLink(const std::string& name, const std::string& field) {
  const int link = Robot().model->FindLink(name);
  if (link < 0)
    throw OpError("not_found", "field '" + field + "': the robot has no link '" + name + "'");
  return link;
}

int PlanningService::ToolLink(const View& args, const pl::Group& group) {
  if (auto l = args.find("link")) return FindLink(std::string(l->as_str()), l->path());
  if (group.tip_link < 0) {
    throw protocol::InvalidArgument("group '" + group.name +
                                    "' has no chain in the SRDF; give 'link'");
  }
  return group.tip_link;
}

Eigen::Isometry3d PlanningService::ReadPose(const View& pose, const Eigen::VectorXd& q) {
  const auto p = pose["position"].as_fixed<3>();
  const auto o = pose["orientation"].as_fixed<4>();
  Eigen::Quaterniond quat(o[3], o[0], o[1], o[2]);
  if (quat.norm() < 1e-6)
    throw protocol::InvalidArgument("field '" + pose.path() +
                                    ".orientation' is not a rotation (zero quaternion)");
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = quat.normalized().toRotationMatrix();
  t.translation() = Eigen::Vector3d(p[0], p[1], p[2]);
  const std::string frame = pose.get_str_or("frame", "world");
  const pl::RobotModel& model = *Robot().model;
  if (frame == "world" || frame == model.links()[0].name) return t;
  return model.LinkPose(q, FindLink(frame, pose.path() + ".frame")) * t;
}

pl::TimeParams PlanningService::ReadTiming(const View& args, const pl::Group& group,
                                           pl::TimeParams p) {
  p.velocity_scaling = args.get_or("velocity_scaling", p.velocity_scaling);
  p.max_acceleration = args.get_or("max_acceleration", p.max_acceleration);
  p.max_deviation = args.get_or("max_deviation", p.max_deviation);
  p.sample_dt = args.get_or("sample_dt", p.sample_dt);
  if (auto limits = args.find("joint_accelerations")) {
    const pl::RobotModel& model = *Robot().model;
    p.joint_accelerations =
        Eigen::VectorXd::Constant(static_cast<int>(group.variables.size()), p.max_acceleration);
    ForEachEntry(*limits, [&](const std::string& name, const View& value) {
      const int v = model.FindVariable(name);
      const auto it = std::find(group.variables.begin(), group.variables.end(), v);
      if (v < 0 || it == group.variables.end()) {
        throw protocol::InvalidArgument("field '" + value.path() + "': '" + name +
                                        "' is not a moving joint of group '" + group.name + "'");
      }
      p.joint_accelerations[it - group.variables.begin()] = value.as_double();
    });
  }
  return p;
}

Value PlanningService::LoadRobot(const View& args) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::string urdf(args["urdf"].as_str());
  std::string srdf = args.get_str_or("srdf", "");
  if (srdf.empty()) {
    const auto guess = std::filesystem::path(urdf).replace_extension(".srdf");
    if (std::filesystem::exists(guess)) srdf = guess.string();
  }
  pl::CollisionParams collision;
  collision.shape = args.get_str_or("collision_shape", "convex") == "mesh"
                        ? pl::CollisionShape::kMesh
                        : pl::CollisionShape::kConvex;
  pl::CollisionMatrixParams matrix;
  matrix.samples = static_cast<int>(args.get_int_or("matrix_samples", matrix.samples));
  matrix.use_cache = args.get_bool_or("use_cache", true);
  auto robot = std::make_unique<LoadedRobot>();
  pl::CollisionMatrixResult acm;
  try {
    robot->model = std::make_shared<pl::RobotModel>(pl::RobotModel::Load(urdf, srdf));
    robot->checker = std::make_unique<pl::CollisionChecker>(robot->model, collision);
    acm = pl::ComputeCollisionMatrix(*robot->model, *robot->checker, srdf, collision, matrix);
  } catch (const pl::RobotLoadError& e) {
    throw OpError("robot_load_failed", e.what());
  }
  robot->checker->SetAllowedCollisions(acm.allowed);
  robot->ik = std::make_unique<pl::IkSolver>(robot->model);
  robot->planner =
      std::make_unique<pl::MotionPlanner>(robot->model, robot->checker.get(), robot->ik.get());
  robot->state = robot->model->DefaultState();
  robot_ = std::move(robot);
  Value out = RobotInfo(*robot_->model, acm, robot_->state);
  out.set("load_seconds",
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  return out;
}

Value PlanningService::SetState(const View& args) {
  LoadedRobot& r = Robot();
  Eigen::VectorXd q = r.state;
  if (auto named = args.find("named_state")) {
    bool found = false;
    for (const auto& s : r.model->named_states()) {
      if (s.name != named->as_str()) continue;
      found = true;
      for (const auto& [var, value] : s.positions) q[var] = value;
    }
    if (!found)
      throw OpError("not_found", "field 'args.named_state': the SRDF has no group state '" +
                                     std::string(named->as_str()) + "'");
  }
  if (auto s = args.find("state")) ApplyState(*s, q);
  if (!r.model->WithinLimits(q, 1e-3))
    throw protocol::InvalidArgument("field 'args.state' is outside the joint limits");
  r.state = r.model->Clamp(q);
  Value out = Value::MakeMap();
  out.set("state", StateValue(*r.model, r.state));
  return out;
}

pl::SceneBox PlanningService::ReadObject(const View& o) {
  pl::SceneBox obj;
  obj.id = std::string(o["id"].as_str());
  obj.pose = ReadPose(o["pose"], Robot().state);
  const std::string shape = o.get_str_or("shape", "box");
  auto positive = [&](const char* field) {
    const double v = o[field].as_double();
    if (!(v >= 0))
      throw protocol::InvalidArgument("field '" + o.path() + "." + field + "' must be >= 0");
    return v;
  };
  if (shape == "box") {
    const auto s = o["size"].as_fixed<3>();
    if (s[0] < 0 || s[1] < 0 || s[2] < 0)
      throw protocol::InvalidArgument("field '" + o.path() + ".size' must be >= 0");
    obj.size = Eigen::Vector3d(s[0], s[1], s[2]);
  } else if (shape == "points") {
    obj.shape = pl::ShapeType::kPoints;
    const auto xyz = o["points"].as_doubles();
    if (xyz.size() % 3 != 0)
      throw protocol::InvalidArgument("field '" + o.path() + ".points' needs x, y, z per point (" +
                                      std::to_string(xyz.size()) + " values)");
    for (std::size_t i = 0; i + 2 < xyz.size(); i += 3) obj.points.emplace_back(xyz[i], xyz[i + 1], xyz[i + 2]);
    obj.resolution = o.get_or("resolution", obj.resolution);
  } else if (shape == "convex_mesh" || shape == "mesh") {
    obj.shape = shape == "mesh" ? pl::ShapeType::kMesh : pl::ShapeType::kConvexMesh;
    if (auto file = o.find("file")) {
      obj.mesh_file = std::string(file->as_str());
      if (auto scale = o.find("scale")) {
        const auto k = scale->as_fixed<3>();
        obj.mesh_scale = Eigen::Vector3d(k[0], k[1], k[2]);
      }
    } else {
      const auto xyz = o["vertices"].as_doubles();
      if (xyz.size() % 3 != 0)
        throw protocol::InvalidArgument("field '" + o.path() + ".vertices' needs x, y, z per vertex (" +
                                        std::to_string(xyz.size()) + " values)");
      for (std::size_t i = 0; i + 2 < xyz.size(); i += 3) obj.vertices.emplace_back(xyz[i], xyz[i + 1], xyz[i + 2]);
      if (auto tri = o.find("triangles")) {
        if (tri->size() % 3 != 0)
          throw protocol::InvalidArgument("field '" + o.path() + ".triangles' needs 3 vertex indices per triangle (" +
                                          std::to_string(tri->size()) + " values)");
        for (std::size_t i = 0; i + 2 < tri->size(); i += 3) {
          obj.triangles.emplace_back(static_cast<int>(tri->at(i).as_int()), static_cast<int>(tri->at(i + 1).as_int()),
                                     static_cast<int>(tri->at(i + 2).as_int()));
        }
      }
    }
  } else if (shape == "sphere") {
    obj.shape = pl::ShapeType::kSphere;
    obj.radius = positive("radius");
  } else {
    obj.shape = shape == "cylinder" ? pl::ShapeType::kCylinder : pl::ShapeType::kCapsule;
    obj.radius = positive("radius");
    obj.length = positive("length");
  }
  return obj;
}

void PlanningService::Attach(const View& spec) {
  LoadedRobot& r = Robot();
  const std::string id(spec["id"].as_str());
  const int link = FindLink(std::string(spec["link"].as_str()), spec.path() + ".link");
  pl::AttachedBox box;
  box.id = id;
  box.link = link;
  const Eigen::Isometry3d link_pose = r.model->LinkPose(r.state, link);
  if (spec.has("size") || spec.has("shape")) {  // a new shape
    if (!spec.has("pose"))
      throw protocol::InvalidArgument("field '" + spec.path() + ".pose' is required with a shape");
    box.shape = ReadObject(spec);
  } else {  // the world object of that id, where it is
    auto it = r.scene.boxes().find(id);
    if (it == r.scene.boxes().end())
      throw OpError("not_found",
                    "field '" + spec.path() + ".id': no world object '" + id + "' to attach");
    box.shape = it->second;
  }
  box.shape.pose = link_pose.inverse() * box.shape.pose;
  if (auto touch = spec.find("touch_links")) {
    for (std::size_t i = 0; i < touch->size(); ++i) {
      box.touch_links.push_back(FindLink(std::string(touch->at(i).as_str()), touch->at(i).path()));
    }
  } else {  // the hand: nearest ancestor-or-self with geometry, and everything below it
    int hand = link;
    while (hand >= 0 && !r.checker->HasGeometry(hand)) hand = r.model->links()[hand].parent_link;
    if (hand < 0) hand = link;
    const auto below = r.model->Descendants(hand);
    for (std::size_t l = 0; l < below.size(); ++l) {
      if (below[l]) box.touch_links.push_back(static_cast<int>(l));
    }
  }
  try {
    r.scene.Attach(box);
  } catch (const std::invalid_argument& e) {
    throw protocol::InvalidArgument("field '" + spec.path() + "': " + e.what());
  }
}

Value PlanningService::SetScene(const View& args) {
  LoadedRobot& r = Robot();
  if (args.get_bool_or("clear", false)) r.scene.Clear();
  if (args.has("padding")) r.scene.set_padding(args["padding"].as_double());
  if (auto remove = args.find("remove")) {
    for (std::size_t i = 0; i < remove->size(); ++i) {
      if (!r.scene.Remove(std::string(remove->at(i).as_str()))) {
        throw OpError("not_found", "field '" + remove->at(i).path() + "': no box '" +
                                       std::string(remove->at(i).as_str()) + "'");
      }
    }
  }
  if (auto objects = args.find("objects")) {
    for (std::size_t i = 0; i < objects->size(); ++i) {
      try {
        r.scene.Upsert(ReadObject(objects->at(i)));
      } catch (const std::invalid_argument& e) {
        throw protocol::InvalidArgument("field '" + objects->at(i).path() + "': " + e.what());
      }
    }
  }
  if (auto attach = args.find("attach")) {
    for (std::size_t i = 0; i < attach->size(); ++i) Attach(attach->at(i));
  }
  if (auto detach = args.find("detach")) {
    for (std::size_t i = 0; i < detach->size(); ++i) {
      const std::string id(detach->at(i).as_str());
      auto it = r.scene.attached().find(id);
      if (it == r.scene.attached().end())
        throw OpError("not_found",
                      "field '" + detach->at(i).path() + "': no attached box '" + id + "'");
      r.scene.Detach(id, r.model->LinkPose(r.state, it->second.link) * it->second.shape.pose);
    }
  }
  std::vector<std::string> objects, attached;
  for (const auto& [id, b] : r.scene.boxes()) objects.push_back(id);
  for (const auto& [id, b] : r.scene.attached()) attached.push_back(id);
  Value out = Value::MakeMap();
  out.set("objects", Names(objects))
      .set("attached", Names(attached))
      .set("padding", r.scene.padding());
  return out;
}

Value PlanningService::Ik(const View& args) {
  LoadedRobot& r = Robot();
  const pl::Group& group = FindGroup(args["group"]);
  const Eigen::VectorXd start = RequestState(args);
  const int link = ToolLink(args, group);
  pl::IkParams params;
  params.timeout = args.get_or("timeout", params.timeout);
  params.check_collision = args.get_bool_or("check_collision", true);
  pl::IkResult res;
  try {
    res = r.ik->Solve(start, group, link, ReadPose(args["pose"], start), params, r.checker.get());
  } catch (const std::invalid_argument& e) {
    throw protocol::InvalidArgument(e.what());
  }
  if (!res.status.ok()) ThrowStatus(res.status);
  const Eigen::VectorXd v = pl::GroupValues(res.state, group);
  Value out = Value::MakeMap();
  out.set("joint_names", JointNames(*r.model, group.variables));
  out.set("positions", Value::Floats(v.data(), v.size()));
  out.set("position_error", res.position_error).set("orientation_error", res.orientation_error);
  out.set("attempts", res.attempts).set("seconds", res.seconds);
  return out;
}

void PlanningService::ReadGoal(const View& goal, const pl::Group& group, pl::PlanRequest& req) {
  LoadedRobot& r = Robot();
  const int kinds =
      goal.has("positions") + goal.has("joints") + goal.has("named_state") + goal.has("pose");
  if (kinds != 1)
    throw protocol::InvalidArgument(
        "field 'args.goal' needs exactly one of positions, joints, named_state or pose");
  if (auto p = goal.find("positions")) {
    const auto v = p->as_doubles();
    if (v.size() != group.variables.size()) {
      throw protocol::InvalidArgument(
          "field 'args.goal.positions' has " + std::to_string(v.size()) + " values; group '" +
          group.name + "' has " + std::to_string(group.variables.size()) + " joints");
    }
    req.joint_goal = Eigen::Map<const Eigen::VectorXd>(v.data(), v.size());
  } else if (goal.has("joints") || goal.has("named_state")) {
    Eigen::VectorXd q = req.start;
    if (auto j = goal.find("joints")) ApplyState(*j, q);
    if (auto n = goal.find("named_state")) {
      const pl::NamedState* found = nullptr;
      for (const auto& s : r.model->named_states()) {
        if (s.name == n->as_str() && s.group == group.name) found = &s;
      }
      if (!found)
        throw OpError("not_found", "field 'args.goal.named_state': group '" + group.name +
                                       "' has no state '" + std::string(n->as_str()) + "'");
      for (const auto& [var, value] : found->positions) q[var] = value;
    }
    req.joint_goal = pl::GroupValues(q, group);
  } else {
    pl::PoseGoal pg;
    pg.link = ToolLink(goal, group);
    pg.pose = ReadPose(goal["pose"], req.start);
    if (auto y = goal.find("yaw_offsets")) pg.yaw_offsets = y->as_doubles();
    req.pose_goal = pg;
  }
}

Value PlanningService::Plan(const View& args) {
  LoadedRobot& r = Robot();
  const pl::Group& group = FindGroup(args["group"]);
  pl::PlanRequest req;
  req.group = &group;
  req.start = RequestState(args);
  ReadGoal(args["goal"], group, req);
  pl::PlannerParams params;
  params.timeout = args.get_or("timeout", params.timeout);
  params.motion_resolution = args.get_or("motion_resolution", params.motion_resolution);
  params.range = args.get_or("range", params.range);
  params.goal_candidates =
      static_cast<int>(args.get_int_or("goal_candidates", params.goal_candidates));
  params.simplify = args.get_bool_or("simplify", params.simplify);
  params.try_direct = args.get_bool_or("direct", params.try_direct);
  params.seed = static_cast<unsigned>(args.get_int_or("seed", params.seed));
  params.use_clearance = args.get_bool_or("use_clearance", params.use_clearance);
  params.clearance_checks = static_cast<std::uint64_t>(
      args.get_int_or("clearance_checks", static_cast<std::int64_t>(params.clearance_checks)));
  params.time = ReadTiming(args, group, params.time);
  pl::PlanResult res;
  try {
    res = r.planner->Plan(req, params);
  } catch (const std::invalid_argument& e) {
    throw protocol::InvalidArgument(e.what());
  }
  if (!res.status.ok()) ThrowStatus(res.status);
  Value path = Value::MakeArray();
  for (const auto& p : res.path) path.push(Value::Floats(p.data(), p.size()));
  Value out = Value::MakeMap();
  out.set("trajectory", TrajectoryValue(*r.model, res.trajectory)).set("path", std::move(path));
  out.set("planning_time", res.planning_time).set("path_length", res.path_length);
  out.set("duration", res.trajectory.duration()).set("method", res.method);
  out.set("goal_candidates", res.goal_candidates);
  out.set("clearance_applied", res.clearance_applied).set("mended_edges", res.mended_edges);
  out.set("blend_deviation", res.trajectory.max_deviation);
  out.set("corner_stops", res.trajectory.stops);
  return out;
}

Value PlanningService::PlanCartesian(const View& args) {
  LoadedRobot& r = Robot();
  const pl::Group& group = FindGroup(args["group"]);
  const Eigen::VectorXd start = RequestState(args);
  const int link = ToolLink(args, group);
  std::vector<Eigen::Isometry3d> waypoints;
  const View wps = args["waypoints"];
  for (std::size_t i = 0; i < wps.size(); ++i) waypoints.push_back(ReadPose(wps.at(i), start));
  pl::CartesianParams params;
  params.max_step = args.get_or("max_step", params.max_step);
  params.max_rotation_step = args.get_or("max_rotation_step", params.max_rotation_step);
  params.jump_threshold = args.get_or("jump_threshold", params.jump_threshold);
  params.max_joint_jump = args.get_or("max_joint_jump", params.max_joint_jump);
  params.avoid_collisions = args.get_bool_or("avoid_collisions", params.avoid_collisions);
  params.motion_resolution = args.get_or("motion_resolution", params.motion_resolution);
  params.time = ReadTiming(args, group, params.time);
  pl::CartesianResult res;
  try {
    res = pl::ComputeCartesianPath(*r.model, *r.checker, *r.ik, start, group, link, waypoints,
                                   params);
  } catch (const std::invalid_argument& e) {
    throw protocol::InvalidArgument(e.what());
  }
  if (!res.status.ok()) ThrowStatus(res.status);
  Value out = Value::MakeMap();
  out.set("trajectory", TrajectoryValue(*r.model, res.trajectory)).set("fraction", res.fraction);
  out.set("max_deviation", res.max_deviation).set("planning_time", res.planning_time);
  out.set("blend_deviation", res.trajectory.max_deviation);
  out.set("corner_stops", res.trajectory.stops);
  return out;
}

Value PlanningService::TimePath(const View& args) {
  const auto t0 = std::chrono::steady_clock::now();
  LoadedRobot& r = Robot();
  const pl::Group& group = FindGroup(args["group"]);
  const Eigen::VectorXd base = RequestState(args);
  const std::size_t n = group.variables.size();
  std::vector<Eigen::VectorXd> path;
  const View rows = args["path"];
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const std::vector<double> row = rows.at(i).as_doubles();
    if (row.size() != n) {
      throw protocol::InvalidArgument("field '" + rows.at(i).path() + "' has " +
                                      std::to_string(row.size()) + " numbers; group '" +
                                      group.name + "' has " + std::to_string(n) + " joints");
    }
    path.push_back(Eigen::Map<const Eigen::VectorXd>(row.data(), static_cast<int>(n)));
  }
  const pl::TimeParams params = ReadTiming(args, group, pl::TimeParams{});
  const double resolution = args.get_or("motion_resolution", pl::PlannerParams{}.motion_resolution);
  pl::MotionCheck blend_free;
  if (args.get_bool_or("check_collisions", true)) {
    blend_free = pl::BlendMotionCheck(*r.checker, group, base, resolution);
  }
  pl::Trajectory t;
  try {
    t = pl::TimeParametrize(path, pl::VelocityLimits(*r.model, group), params, blend_free);
  } catch (const std::invalid_argument& e) {
    throw protocol::InvalidArgument(e.what());
  }
  t.variables = group.variables;
  Value out = Value::MakeMap();
  out.set("trajectory", TrajectoryValue(*r.model, t)).set("duration", t.duration());
  out.set("blend_deviation", t.max_deviation).set("corner_stops", t.stops);
  out.set("time_seconds",
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  return out;
}

Value PlanningService::CheckState(const View& args) {
  LoadedRobot& r = Robot();
  const Eigen::VectorXd q = RequestState(args);
  const pl::Group* group = args.has("group") ? &FindGroup(args["group"]) : nullptr;
  const bool limits = r.model->WithinLimits(q, 1e-9);
  Value collisions = Value::MakeArray();
  if (group == nullptr || r.checker->InCollision(q, group)) {
    for (const auto& [a, b] : r.checker->CollidingPairs(q)) {
      Value pair = Value::MakeMap();
      pair.set("a", a).set("b", b);
      collisions.push(std::move(pair));
    }
  }
  const bool free = collisions.as_array().empty();
  Value out = Value::MakeMap();
  out.set("valid", limits && free)
      .set("within_limits", limits)
      .set("collisions", std::move(collisions));
  return out;
}

Value PlanningService::Fk(const View& args) {
  LoadedRobot& r = Robot();
  const Eigen::VectorXd q = RequestState(args);
  std::vector<int> links;
  if (auto l = args.find("links")) {
    for (std::size_t i = 0; i < l->size(); ++i)
      links.push_back(FindLink(std::string(l->at(i).as_str()), l->at(i).path()));
  } else {
    for (const auto& g : r.model->groups()) {
      if (g.tip_link >= 0) links.push_back(g.tip_link);
    }
  }
  std::vector<Eigen::Isometry3d> poses;
  r.model->ComputeLinkPoses(q, &poses);
  Value map = Value::MakeMap();
  for (int l : links) map.set(r.model->links()[l].name, PoseValue(poses[l]));
  Value out = Value::MakeMap();
  out.set("poses", std::move(map));
  return out;
}

}  // namespace

void RegisterPlanningOps(OpRegistry& registry) {
  auto service = std::make_shared<PlanningService>();
  auto add = [&](const char* op, Value (PlanningService::*fn)(const View&)) {
    registry.Add(op, [service, fn](const View& args) { return ((*service).*fn)(args); });
  };
  add("load_robot", &PlanningService::LoadRobot);
  add("set_state", &PlanningService::SetState);
  add("set_scene", &PlanningService::SetScene);
  add("ik", &PlanningService::Ik);
  add("plan", &PlanningService::Plan);
  add("plan_cartesian", &PlanningService::PlanCartesian);
  add("time_path", &PlanningService::TimePath);
  add("check_state", &PlanningService::CheckState);
  add("fk", &PlanningService::Fk);
}

}  // namespace sati::service
