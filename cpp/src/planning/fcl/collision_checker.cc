#include "sati/planning/collision_checker.h"

#include <fcl/fcl.h>

#include <algorithm>
#include <map>
#include <set>

#include "fcl/convex_hull.h"
#include "fcl/mesh_loader.h"

namespace sati::planning {

namespace {

using GeometryPtr = std::shared_ptr<fcl::CollisionGeometryd>;

/* One FCL object: a link geometry, a world box or an attached box. */
struct Body {
  int link = -1;  // robot link (or the attach link); -1 for world boxes
  Eigen::Isometry3d local = Eigen::Isometry3d::Identity();  // in the link frame
  std::unique_ptr<fcl::CollisionObjectd> obj;
  std::string name;
  std::vector<int> touch_links;  // attached boxes only
};

/* The pairs to test for one group (or for the whole robot). Indices into the body arrays. */
struct PairLists {
  std::vector<std::pair<int, int>> self;            // robot, robot
  std::vector<std::pair<int, int>> robot_world;     // robot, world
  std::vector<std::pair<int, int>> attached_world;  // attached, world
  std::vector<std::pair<int, int>> attached_robot;  // attached, robot
};

GeometryPtr MakeConvex(const internal::TriangleMesh& mesh) {
  auto vertices =
      std::make_shared<std::vector<fcl::Vector3d>>(mesh.vertices.begin(), mesh.vertices.end());
  auto faces = std::make_shared<std::vector<int>>();
  faces->reserve(mesh.triangles.size() * 4);
  for (const auto& t : mesh.triangles) {
    faces->insert(faces->end(), {3, t[0], t[1], t[2]});
  }
  // GJK only queries the support function, so a non-convex input acts as its convex hull.
  // Given a proper hull, fcl::Convex finds support points by walking its vertex graph.
  return std::make_shared<fcl::Convexd>(vertices, static_cast<int>(mesh.triangles.size()), faces);
}

GeometryPtr MakeBvh(const internal::TriangleMesh& mesh) {
  auto model = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
  std::vector<fcl::Vector3d> vertices(mesh.vertices.begin(), mesh.vertices.end());
  std::vector<fcl::Triangle> triangles;
  triangles.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles) triangles.emplace_back(t[0], t[1], t[2]);
  model->beginModel();
  model->addSubModel(vertices, triangles);
  model->endModel();
  return model;
}

bool Overlap(const fcl::CollisionObjectd& a, const fcl::CollisionObjectd& b) {
  return a.getAABB().overlap(b.getAABB());
}

}  // namespace

struct CollisionChecker::Impl {
  std::shared_ptr<const RobotModel> model;
  CollisionParams params;
  AllowedCollisions acm;
  std::vector<Body> robot;
  std::vector<Body> world;
  std::vector<Body> attached;
  std::vector<bool> has_geometry;
  std::uint64_t scene_revision = 0;
  fcl::CollisionRequestd request{1, false};
  mutable std::map<const Group*, PairLists> pair_cache;
  mutable std::vector<Eigen::Isometry3d> poses;
  mutable std::uint64_t narrowphase_calls = 0;

  GeometryPtr MakeGeometry(const CollisionGeometry& g, std::map<std::string, GeometryPtr>& meshes);
  const PairLists& Pairs(const Group* group) const;
  void Update(const Eigen::VectorXd& q) const;
  bool Collide(const Body& a, const Body& b) const {
    if (!Overlap(*a.obj, *b.obj)) return false;
    ++narrowphase_calls;
    fcl::CollisionResultd result;
    fcl::collide(a.obj.get(), b.obj.get(), request, result);
    return result.isCollision();
  }
};

GeometryPtr CollisionChecker::Impl::MakeGeometry(const CollisionGeometry& g,
                                                 std::map<std::string, GeometryPtr>& meshes) {
  switch (g.type) {
    case GeometryType::kBox:
      return std::make_shared<fcl::Boxd>(g.size);
    case GeometryType::kSphere:
      return std::make_shared<fcl::Sphered>(g.size.x());
    case GeometryType::kCylinder:
      return std::make_shared<fcl::Cylinderd>(g.size.x(), g.size.y());
    case GeometryType::kMesh:
      break;
  }
  std::ostringstream key;
  key << g.mesh_path << '|' << g.mesh_scale.transpose();
  auto it = meshes.find(key.str());
  if (it != meshes.end()) return it->second;
  internal::TriangleMesh mesh;
  try {
    mesh = internal::LoadTriangleMesh(g.mesh_path, g.mesh_scale);
  } catch (const std::exception& e) {
    throw RobotLoadError(e.what());
  }
  GeometryPtr geometry;
  if (params.shape == CollisionShape::kConvex) {
    try {
      geometry = MakeConvex(internal::ConvexHull(mesh));
    } catch (const std::runtime_error&) {
      geometry = MakeConvex(mesh);  // flat or tiny mesh: GJK on the raw vertices is still exact
    }
  } else {
    geometry = MakeBvh(mesh);
  }
  meshes[key.str()] = geometry;
  return geometry;
}

CollisionChecker::CollisionChecker(std::shared_ptr<const RobotModel> model,
                                   const CollisionParams& params)
    : impl_(std::make_unique<Impl>()) {
  impl_->model = std::move(model);
  impl_->params = params;
  const auto& links = impl_->model->links();
  impl_->acm = AllowedCollisions(static_cast<int>(links.size()));
  impl_->has_geometry.assign(links.size(), false);
  impl_->request.gjk_solver_type =
      params.gjk == GjkSolver::kLibccd ? fcl::GST_LIBCCD : fcl::GST_INDEP;
  std::map<std::string, GeometryPtr> meshes;
  for (std::size_t l = 0; l < links.size(); ++l) {
    for (const auto& g : links[l].collision) {
      Body body;
      body.link = static_cast<int>(l);
      body.local = g.origin;
      body.obj = std::make_unique<fcl::CollisionObjectd>(impl_->MakeGeometry(g, meshes));
      body.name = links[l].name;
      impl_->robot.push_back(std::move(body));
      impl_->has_geometry[l] = true;
    }
  }
}

CollisionChecker::~CollisionChecker() = default;

const RobotModel& CollisionChecker::model() const { return *impl_->model; }

void CollisionChecker::SetAllowedCollisions(const AllowedCollisions& acm) {
  if (acm.num_links() != static_cast<int>(impl_->model->links().size())) {
    throw std::invalid_argument("SetAllowedCollisions: the matrix is for another robot");
  }
  impl_->acm = acm;
  impl_->pair_cache.clear();
}

const AllowedCollisions& CollisionChecker::allowed_collisions() const { return impl_->acm; }

void CollisionChecker::SetScene(const Scene& scene) {
  if (scene.revision() == impl_->scene_revision) return;
  impl_->scene_revision = scene.revision();
  impl_->pair_cache.clear();
  impl_->world.clear();
  impl_->attached.clear();
  const Eigen::Vector3d pad = Eigen::Vector3d::Constant(2.0 * scene.padding());
  for (const auto& [id, box] : scene.boxes()) {
    Body body;
    body.obj = std::make_unique<fcl::CollisionObjectd>(std::make_shared<fcl::Boxd>(box.size + pad));
    body.obj->setTransform(box.pose);
    body.obj->computeAABB();
    body.local = box.pose;
    body.name = "object '" + id + "'";
    impl_->world.push_back(std::move(body));
  }
  for (const auto& [id, box] : scene.attached()) {
    Body body;
    body.link = box.link;
    body.local = box.pose_in_link;
    body.obj = std::make_unique<fcl::CollisionObjectd>(std::make_shared<fcl::Boxd>(box.size + pad));
    body.name = "attached '" + id + "'";
    body.touch_links = box.touch_links;
    impl_->attached.push_back(std::move(body));
  }
}

const PairLists& CollisionChecker::Impl::Pairs(const Group* group) const {
  auto it = pair_cache.find(group);
  if (it != pair_cache.end()) return it->second;
  auto moves = [&](int link) { return group == nullptr || group->moves_link[link]; };
  PairLists lists;
  for (int i = 0; i < static_cast<int>(robot.size()); ++i) {
    for (int j = i + 1; j < static_cast<int>(robot.size()); ++j) {
      const int a = robot[i].link, b = robot[j].link;
      if (a == b || acm.disabled(a, b) || !(moves(a) || moves(b))) continue;
      lists.self.emplace_back(i, j);
    }
    if (!moves(robot[i].link)) continue;
    for (int w = 0; w < static_cast<int>(world.size()); ++w) lists.robot_world.emplace_back(i, w);
  }
  for (int a = 0; a < static_cast<int>(attached.size()); ++a) {
    const Body& box = attached[a];
    const bool box_moves = moves(box.link);
    if (box_moves) {
      for (int w = 0; w < static_cast<int>(world.size()); ++w)
        lists.attached_world.emplace_back(a, w);
    }
    for (int r = 0; r < static_cast<int>(robot.size()); ++r) {
      const int link = robot[r].link;
      if (link == box.link) continue;
      if (std::find(box.touch_links.begin(), box.touch_links.end(), link) !=
          box.touch_links.end()) {
        continue;
      }
      if (box_moves || moves(link)) lists.attached_robot.emplace_back(a, r);
    }
  }
  return pair_cache.emplace(group, std::move(lists)).first->second;
}

void CollisionChecker::Impl::Update(const Eigen::VectorXd& q) const {
  model->ComputeLinkPoses(q, &poses);
  for (const auto* bodies : {&robot, &attached}) {
    for (const Body& b : *bodies) {
      b.obj->setTransform(poses[b.link] * b.local);
      b.obj->computeAABB();
    }
  }
}

bool CollisionChecker::InCollision(const Eigen::VectorXd& q, const Group* group) const {
  const Impl& m = *impl_;
  const PairLists& lists = m.Pairs(group);
  m.Update(q);
  for (const auto& [r, w] : lists.robot_world) {
    if (m.Collide(m.robot[r], m.world[w])) return true;
  }
  for (const auto& [a, w] : lists.attached_world) {
    if (m.Collide(m.attached[a], m.world[w])) return true;
  }
  for (const auto& [i, j] : lists.self) {
    if (m.Collide(m.robot[i], m.robot[j])) return true;
  }
  for (const auto& [a, r] : lists.attached_robot) {
    if (m.Collide(m.attached[a], m.robot[r])) return true;
  }
  return false;
}

std::vector<NamedPair> CollisionChecker::CollidingPairs(const Eigen::VectorXd& q,
                                                        std::size_t max_pairs) const {
  const Impl& m = *impl_;
  const PairLists& lists = m.Pairs(nullptr);
  m.Update(q);
  std::set<NamedPair> found;
  auto add = [&](const Body& a, const Body& b) {
    if (found.size() < max_pairs && m.Collide(a, b)) found.emplace(a.name, b.name);
  };
  for (const auto& [r, w] : lists.robot_world) add(m.robot[r], m.world[w]);
  for (const auto& [a, w] : lists.attached_world) add(m.attached[a], m.world[w]);
  for (const auto& [i, j] : lists.self) add(m.robot[i], m.robot[j]);
  for (const auto& [a, r] : lists.attached_robot) add(m.attached[a], m.robot[r]);
  return {found.begin(), found.end()};
}

std::vector<std::pair<int, int>> CollisionChecker::CollidingLinkPairs(
    const Eigen::VectorXd& q, std::vector<std::pair<int, int>>* near) const {
  const Impl& m = *impl_;
  m.Update(q);
  std::set<std::pair<int, int>> found, close;
  for (std::size_t i = 0; i < m.robot.size(); ++i) {
    for (std::size_t j = i + 1; j < m.robot.size(); ++j) {
      const int a = m.robot[i].link, b = m.robot[j].link;
      if (a == b) continue;
      const auto key = std::make_pair(std::min(a, b), std::max(a, b));
      if (near != nullptr && Overlap(*m.robot[i].obj, *m.robot[j].obj)) close.insert(key);
      if (found.count(key) == 0 && m.Collide(m.robot[i], m.robot[j])) found.insert(key);
    }
  }
  if (near != nullptr) near->assign(close.begin(), close.end());
  return {found.begin(), found.end()};
}

bool CollisionChecker::HasGeometry(int link) const { return impl_->has_geometry.at(link); }

std::uint64_t CollisionChecker::narrowphase_calls() const { return impl_->narrowphase_calls; }

}  // namespace sati::planning

namespace sati::planning {

Eigen::VectorXd WithGroup(const Eigen::VectorXd& base, const Group& group,
                          const Eigen::VectorXd& values) {
  Eigen::VectorXd q = base;
  for (std::size_t i = 0; i < group.variables.size(); ++i) q[group.variables[i]] = values[i];
  return q;
}

Eigen::VectorXd GroupValues(const Eigen::VectorXd& state, const Group& group) {
  Eigen::VectorXd v(group.variables.size());
  for (std::size_t i = 0; i < group.variables.size(); ++i) v[i] = state[group.variables[i]];
  return v;
}

bool MotionInCollision(const CollisionChecker& checker, const Group& group,
                       const Eigen::VectorXd& base, const Eigen::VectorXd& a,
                       const Eigen::VectorXd& b, double resolution) {
  const int steps = std::max(1, static_cast<int>(std::ceil((b - a).norm() / resolution)));
  Eigen::VectorXd q = base;
  auto collides = [&](int k) {
    const Eigen::VectorXd v = a + (b - a) * (static_cast<double>(k) / steps);
    for (std::size_t i = 0; i < group.variables.size(); ++i) q[group.variables[i]] = v[i];
    return checker.InCollision(q, &group);
  };
  if (collides(steps) || collides(0)) return true;
  // Bisection order over the interior states 1 .. steps-1.
  std::vector<std::pair<int, int>> queue = {{1, steps - 1}};
  for (std::size_t head = 0; head < queue.size(); ++head) {
    const auto [lo, hi] = queue[head];
    if (lo > hi) continue;
    const int mid = (lo + hi) / 2;
    if (collides(mid)) return true;
    queue.emplace_back(lo, mid - 1);
    queue.emplace_back(mid + 1, hi);
  }
  return false;
}

}  // namespace sati::planning
