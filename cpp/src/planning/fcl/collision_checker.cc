#include "sati/planning/collision_checker.h"

#include <fcl/fcl.h>
#include <fcl/geometry/octree/octree.h>
#include <octomap/OcTree.h>

#include <algorithm>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <set>

#include "fcl/convex_hull.h"
#include "fcl/mesh_loader.h"
#include "inner_spheres.h"
#include "motion_bound.h"
#include "shape_distance.h"
#include "sphere_model.h"
#include "support.h"

namespace sati::planning {

namespace {

using GeometryPtr = std::shared_ptr<fcl::CollisionGeometryd>;

/* One FCL object: a link geometry, a world box or an attached box. */
struct Body {
  int link = -1;  // robot link (or the attach link); -1 for world boxes
  Eigen::Isometry3d local = Eigen::Isometry3d::Identity();  // in the link frame
  std::unique_ptr<fcl::CollisionObjectd> obj;
  // The shape grown by the scene's clearance (world and attached boxes; null when none).
  std::unique_ptr<fcl::CollisionObjectd> padded;
  // Speed bound: a point of the body moves at most sum(coefficient * |dq[variable]|) per unit
  // of joint motion (internal::MotionArms).
  std::vector<std::pair<int, double>> arms;
  double radius = 0.0;  // of the body about its link frame's origin (for MotionArms)
  std::string name;
  std::vector<int> touch_links;  // attached boxes only
  // Robot links and attached boxes: spheres containing the shape, in the link frame
  // (internal::CoverHull); empty when none could be made (then every test is exact).
  std::vector<internal::Sphere> spheres;
  internal::Sphere bound;  // one sphere holding all of spheres (link frame)
  // Robot links and attached shapes: spheres inside the shape, in the link frame
  // (internal::InsideHull): two bodies whose inner spheres overlap collide. Empty when none
  // (a mesh checked as triangles, whose inside FCL does not count).
  std::vector<internal::Sphere> inside;
  // The shape's support (its convex hull's), in the link frame (world shapes: the world
  // frame), for separating-plane proofs; empty when it has none.
  internal::Support support;
  // World shapes: distance from a point (the sphere tests' other side), and the shape's world
  // bounding box, a cheaper lower bound tried first.
  std::optional<internal::ShapeDistance> distance;
  Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();
  // Lazily updated for the current state (Impl::generation): world sphere centres and the
  // FCL transforms.
  mutable std::vector<Eigen::Vector3d> centres;
  mutable std::vector<Eigen::Vector3d> inside_centres;
  mutable Eigen::Vector3d bound_centre;
  mutable std::uint64_t centres_generation = 0;
  mutable std::uint64_t inside_generation = 0;
  mutable std::uint64_t bound_generation = 0;
  mutable std::uint64_t placed_generation = 0;
};

/* Inner spheres smaller than this are dropped: they would rarely prove anything. */
constexpr double kMinInsideRadius = 0.005;

/* Two bodies to test (indices into the body arrays) and the last axis that separated them:
   consecutive states of a motion are alike, so it usually separates them again. */
struct Separation {
  Eigen::Vector3d axis = Eigen::Vector3d::Zero();  // from a to b; zero when none yet
  int hint_a = 0, hint_b = 0;                       // where the support walks start
  double exact = INFINITY;  // the last exact distance found along a motion (certification)
};

using Arms = std::vector<std::pair<int, double>>;

struct Pair {
  int a = -1, b = -1;
  mutable Separation last;
  // How fast the pair can approach: sum(c * |dq[variable]|) (both bodies' motion; for two
  // bodies on the robot, relative to their common ancestor link). Points into the checker's
  // bodies or caches, or into its list's own.
  const Arms* arms = nullptr;
  Pair(int a_, int b_) : a(a_), b(b_) {}
};

/* The pairs to test for one group (or for the whole robot). */
struct PairLists {
  std::vector<Pair> self;            // robot, robot
  std::vector<Pair> robot_world;     // robot, world
  std::vector<Pair> attached_world;  // attached, world
  std::vector<Pair> attached_robot;  // attached, robot
  std::deque<Arms> owned_arms;       // the attached-robot pairs' (addresses stay put)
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

/* Distance between two world AABBs: a lower bound on the distance of the shapes inside. */
double AabbDistance(const fcl::AABBd& a, const fcl::AABBd& b) {
  const Eigen::Vector3d gap =
      (a.min_ - b.max_).cwiseMax(b.min_ - a.max_).cwiseMax(Eigen::Vector3d::Zero());
  return gap.norm();
}

/* Largest distance of the body's shape from its link frame's origin. */
double BodyRadius(const fcl::CollisionObjectd& obj, const Eigen::Isometry3d& local) {
  const fcl::AABBd& box = obj.collisionGeometry()->aabb_local;
  double r = 0.0;
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d corner((c & 1) ? box.max_.x() : box.min_.x(),
                                 (c & 2) ? box.max_.y() : box.min_.y(),
                                 (c & 4) ? box.max_.z() : box.min_.z());
    r = std::max(r, (local * corner).norm());
  }
  return r;
}

/* Squared distance from p to the axis-aligned box [lo, hi] (zero inside). */
inline double SquaredBoxGap(const Eigen::Vector3d& p, const Eigen::Vector3d& lo,
                            const Eigen::Vector3d& hi) {
  return (lo - p).cwiseMax(p - hi).cwiseMax(0.0).squaredNorm();
}

std::unique_ptr<fcl::CollisionObjectd> MakeBox(const Eigen::Vector3d& size) {
  return std::make_unique<fcl::CollisionObjectd>(std::make_shared<fcl::Boxd>(size));
}

/* Occupancy of a point cloud: an octree whose leaves of the resolution's edge hold points. */
GeometryPtr MakeOccupancy(const SceneBox& s) {
  auto tree = std::make_shared<octomap::OcTree>(s.resolution);
  // Certainly occupied (the clamping maximum), well above FCL's occupancy threshold.
  const float occupied = tree->getClampingThresMaxLog();
  for (const auto& p : s.points) {  // in the object's frame: the body's transform is s.pose
    tree->updateNode(octomap::point3d(p.x(), p.y(), p.z()), occupied, true);
  }
  tree->updateInnerOccupancy();
  return std::make_shared<fcl::OcTreed>(tree);
}

/* A world shape grown by pad on every side (a point cloud is never grown: null). */
std::unique_ptr<fcl::CollisionObjectd> MakeShape(const SceneBox& s, double pad) {
  GeometryPtr g;
  switch (s.shape) {
    case ShapeType::kBox:
      return MakeBox(s.size + Eigen::Vector3d::Constant(2 * pad));
    case ShapeType::kCylinder:
      g = std::make_shared<fcl::Cylinderd>(s.radius + pad, s.length + 2 * pad);
      break;
    case ShapeType::kSphere:
      g = std::make_shared<fcl::Sphered>(s.radius + pad);
      break;
    case ShapeType::kCapsule:
      g = std::make_shared<fcl::Capsuled>(s.radius + pad, s.length);
      break;
    case ShapeType::kPoints:
      if (pad > 0) return nullptr;
      g = MakeOccupancy(s);
      break;
    case ShapeType::kConvexMesh: {
      if (pad > 0) return nullptr;
      internal::TriangleMesh mesh{s.vertices, s.triangles};
      try {
        g = MakeConvex(internal::ConvexHull(mesh));
      } catch (const std::runtime_error&) {
        g = MakeConvex(mesh);  // flat or tiny: GJK on the raw vertices is still exact
      }
      break;
    }
    case ShapeType::kMesh:
      if (pad > 0) return nullptr;
      g = MakeBvh(internal::TriangleMesh{s.vertices, s.triangles});
      break;
  }
  return std::make_unique<fcl::CollisionObjectd>(g);
}

/* A link's box, sphere or cylinder as the world shape it is, at its origin in the link
   frame; empty for a mesh. The one mapping of link primitives to shapes (inner spheres and
   support functions take shapes). */
std::optional<SceneBox> LinkPrimitive(const CollisionGeometry& g) {
  SceneBox s;
  s.pose = g.origin;
  switch (g.type) {
    case GeometryType::kBox:
      s.shape = ShapeType::kBox;
      s.size = g.size;
      return s;
    case GeometryType::kSphere:
      s.shape = ShapeType::kSphere;
      s.radius = g.size.x();
      return s;
    case GeometryType::kCylinder:
      s.shape = ShapeType::kCylinder;
      s.radius = g.size.x();
      s.length = g.size.y();
      return s;
    case GeometryType::kMesh:
      break;
  }
  return std::nullopt;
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
  fcl::DistanceRequestd distance_request;
  mutable std::map<const Group*, PairLists> pair_cache;
  // Two robot bodies' approach rates (robot.size() squared, filled as asked): they depend on
  // the robot only, while the pair lists are made again for every scene.
  mutable std::vector<std::unique_ptr<Arms>> robot_pair_arms;
  /* The approach rate of bodies a (robot or attached) and b (robot): through the joints below
     their links' common ancestor. */
  Arms RelativeArms(const Body& a, const Body& b) const;
  mutable std::vector<Eigen::Isometry3d> poses;
  mutable std::uint64_t generation = 1;  // bumped whenever poses change
  mutable std::uint64_t narrowphase_calls = 0;
  mutable std::vector<int> near_b;  // SpheresTouch's scratch
  double padding = 0.0;  // the scene's clearance

  /* A link geometry for FCL and the spheres containing it (in the geometry's frame). */
  struct Shaped {
    GeometryPtr geometry;
    std::vector<internal::Sphere> spheres;
    std::vector<Eigen::Vector3d> hull;  // meshes: the hull's vertices (or the mesh's)
    std::vector<Eigen::Vector3i> hull_triangles;  // none when hull holds the mesh's vertices
  };
  Shaped MakeGeometry(const CollisionGeometry& g, std::map<std::string, Shaped>& meshes);
  /* Spheres inside a link geometry (in the link frame), about its covering spheres' centres. */
  std::vector<internal::Sphere> Inside(const CollisionGeometry& g, const Shaped& shaped) const;
  const PairLists& Pairs(const Group* group) const;
  void Update(const Eigen::VectorXd& q) const {
    model->ComputeLinkPoses(q, &poses);
    ++generation;
  }
  /* The centre of the body's bounding sphere at the current poses. */
  const Eigen::Vector3d& BoundCentre(const Body& b) const {
    if (b.bound_generation != generation) {
      b.bound_centre = poses[b.link] * b.bound.centre;
      b.bound_generation = generation;
    }
    return b.bound_centre;
  }
  /* The centres of spheres (in b's link frame) at the current poses, kept in world (updated
     when at is behind). */
  const std::vector<Eigen::Vector3d>& AtPoses(const Body& b,
                                              const std::vector<internal::Sphere>& spheres,
                                              std::vector<Eigen::Vector3d>& world,
                                              std::uint64_t& at) const {
    if (at != generation) {
      const Eigen::Isometry3d& pose = poses[b.link];
      world.resize(spheres.size());
      for (std::size_t k = 0; k < spheres.size(); ++k) world[k] = pose * spheres[k].centre;
      at = generation;
    }
    return world;
  }
  /* The body's covering and inner sphere centres at the current poses. */
  const std::vector<Eigen::Vector3d>& Centres(const Body& b) const {
    return AtPoses(b, b.spheres, b.centres, b.centres_generation);
  }
  const std::vector<Eigen::Vector3d>& InsideCentres(const Body& b) const {
    return AtPoses(b, b.inside, b.inside_centres, b.inside_generation);
  }
  /* True when a sphere inside a overlaps b's exact shape (a world shape with a closed-form
     distance) or a sphere inside b by more than a micrometre, margin added (each grown shape
     holds its inner spheres grown by the clearance): a and b collide. */
  bool InsidesOverlap(const Body& a, const Body& b, double margin) const {
    if (a.inside.empty()) return false;
    constexpr double kDepth = 1e-6;
    if (b.distance) {
      if (!b.distance->exact()) return false;
      const auto& ca = InsideCentres(a);
      for (std::size_t i = 0; i < ca.size(); ++i) {
        if ((*b.distance)(ca[i]) < a.inside[i].radius + margin - kDepth) return true;
      }
      return false;
    }
    if (b.inside.empty()) return false;
    const auto& ca = InsideCentres(a);
    const auto& cb = InsideCentres(b);
    for (std::size_t i = 0; i < ca.size(); ++i) {
      for (std::size_t j = 0; j < cb.size(); ++j) {
        const double reach = a.inside[i].radius + b.inside[j].radius + margin - kDepth;
        if ((ca[i] - cb[j]).squaredNorm() < reach * reach) return true;
      }
    }
    return false;
  }
  /* The body's FCL object (grown by the clearance if asked and it has one) at the current
     poses. */
  const fcl::CollisionObjectd& Placed(const Body& b, bool clearance) const {
    if (b.link >= 0 && b.placed_generation != generation) {
      const Eigen::Isometry3d pose = poses[b.link] * b.local;
      for (auto* obj : {b.obj.get(), b.padded.get()}) {
        if (obj == nullptr) continue;
        obj->setTransform(pose);
        obj->computeAABB();
      }
      b.placed_generation = generation;
    }
    return clearance && b.padded ? *b.padded : *b.obj;
  }
  /* A lower bound on the distance between a moving body a (robot link or attached box) and b
     from their spheres, or -infinity when either has none. */
  double SphereGap(const Body& a, const Body& b, double enough) const {
    if (a.spheres.empty()) return -INFINITY;
    double gap = INFINITY;
    if (b.distance) {
      const Eigen::Vector3d& c = BoundCentre(a);
      const double boxed = std::sqrt(SquaredBoxGap(c, b.lo, b.hi)) - a.bound.radius;
      if (boxed >= enough) return boxed;
      const double rough = (*b.distance)(c) - a.bound.radius;
      if (rough >= enough) return rough;
      const auto& ca = Centres(a);
      for (std::size_t i = 0; i < ca.size(); ++i) {
        // The box's gap bounds the shape's from below: a sphere it keeps past the smallest gap
        // so far cannot lower it.
        const double r = a.spheres[i].radius;
        const double reach = gap + r;
        if (reach > 0 && SquaredBoxGap(ca[i], b.lo, b.hi) >= reach * reach) continue;
        gap = std::min(gap, (*b.distance)(ca[i]) - r);
      }
      return gap;
    }
    if (b.spheres.empty()) return -INFINITY;
    const Eigen::Vector3d& bb = BoundCentre(b);
    const double rough = (BoundCentre(a) - bb).norm() - a.bound.radius - b.bound.radius;
    if (rough >= enough) return rough;
    const auto& ca = Centres(a);
    const auto& cb = Centres(b);
    for (std::size_t i = 0; i < ca.size(); ++i) {
      // Against b's bounding sphere first: a lower bound on this sphere's gaps to b's spheres.
      if ((ca[i] - bb).norm() - a.spheres[i].radius - b.bound.radius >= gap) continue;
      for (std::size_t j = 0; j < cb.size(); ++j) {
        gap = std::min(gap, (ca[i] - cb[j]).norm() - a.spheres[i].radius - b.spheres[j].radius);
      }
    }
    return gap;
  }
  /* False when the spheres prove a and b more than margin apart (a moves: a robot link or an
     attached box). */
  /* False when the bounding spheres (a world shape: its box, then the shape) prove a and b more
     than margin apart. */
  __attribute__((always_inline)) bool BoundsTouch(const Body& a, const Body& b,
                                                  double margin) const {
    if (a.spheres.empty()) return true;
    if (b.distance) {
      const Eigen::Vector3d& c = BoundCentre(a);
      const double far = a.bound.radius + margin;
      return SquaredBoxGap(c, b.lo, b.hi) <= far * far && (*b.distance)(c) <= far;
    }
    if (b.spheres.empty()) return true;
    const double far = a.bound.radius + b.bound.radius + margin;
    return (BoundCentre(a) - BoundCentre(b)).squaredNorm() <= far * far;
  }
  /* False when the spheres prove a and b more than margin apart; their bounds must touch
     (BoundsTouch). */
  bool SpheresTouch(const Body& a, const Body& b, double margin) const {
    if (a.spheres.empty()) return true;
    if (b.distance) {
      const auto& ca = Centres(a);
      for (std::size_t i = 0; i < ca.size(); ++i) {
        const double reach = a.spheres[i].radius + margin;
        if (SquaredBoxGap(ca[i], b.lo, b.hi) > reach * reach) continue;
        if ((*b.distance)(ca[i]) <= reach) return true;
      }
      return false;
    }
    if (b.spheres.empty()) return true;
    const Eigen::Vector3d& bb = BoundCentre(b);
    const auto& ca = Centres(a);
    const auto& cb = Centres(b);
    // Only b's spheres that reach a's bounding sphere can touch one of a's.
    const Eigen::Vector3d& ba = BoundCentre(a);
    near_b.clear();
    for (std::size_t j = 0; j < cb.size(); ++j) {
      const double reach = b.spheres[j].radius + a.bound.radius + margin;
      if ((cb[j] - ba).squaredNorm() <= reach * reach) near_b.push_back(static_cast<int>(j));
    }
    if (near_b.empty()) return false;
    for (std::size_t i = 0; i < ca.size(); ++i) {
      const double near = a.spheres[i].radius + b.bound.radius + margin;
      if ((ca[i] - bb).squaredNorm() > near * near) continue;
      for (const int j : near_b) {
        const double reach = a.spheres[i].radius + b.spheres[j].radius + margin;
        if ((ca[i] - cb[j]).squaredNorm() <= reach * reach) return true;
      }
    }
    return false;
  }
  /* The frame a body's support is in, at the current poses. */
  const Eigen::Isometry3d& Frame(const Body& b) const {
    static const Eigen::Isometry3d kWorld = Eigen::Isometry3d::Identity();
    return b.link >= 0 ? poses[b.link] : kWorld;
  }
  /* A point inside the body's bounds at the current poses. */
  Eigen::Vector3d Middle(const Body& b) const {
    if (!b.spheres.empty()) return BoundCentre(b);
    if (b.link < 0) return 0.5 * (b.lo + b.hi);
    return Frame(b) * b.local.translation();
  }
  /* The largest gap a separating plane proves between a and b (-infinity when none is found):
     the last axis that separated them (axis, updated), then the direction from a to b's
     nearest bound. */
  /* The gap along the last axis that separated a and b (-infinity when there is none). */
  double LastGap(const Body& a, const Body& b, Separation& s) const {
    if (s.axis.isZero() || a.support.empty() || b.support.empty()) return -INFINITY;
    return internal::SeparationAlong(s.axis, a.support, Frame(a), b.support, Frame(b), &s.hint_a,
                                     &s.hint_b);
  }
  /* The gap along the direction from a to b's nearest bound (-infinity when none); the axis is
     kept when it separates them. */
  double FreshGap(const Body& a, const Body& b, Separation& s) const {
    if (a.support.empty() || b.support.empty()) return -INFINITY;
    const Eigen::Isometry3d& fa = Frame(a);
    const Eigen::Isometry3d& fb = Frame(b);
    double best = -INFINITY;
    const Eigen::Vector3d from = Middle(a);
    Eigen::Vector3d n = (b.link < 0 ? from.cwiseMax(b.lo).cwiseMin(b.hi) : Middle(b)) - from;
    if (n.squaredNorm() < 1e-18) n = Middle(b) - from;
    const double length = n.norm();
    if (length < 1e-9) return best;
    n /= length;
    const double gap = internal::SeparationAlong(n, a.support, fa, b.support, fb, &s.hint_a, &s.hint_b);
    if (gap > best) {
      best = gap;
      if (gap > 0) s.axis = n;
    }
    return best;
  }
  /* The largest gap a separating plane proves between a and b (-infinity when none is found):
     the last axis that separated them, then a fresh one. */
  double SeparationGap(const Body& a, const Body& b, Separation* last) const {
    Separation scratch;
    Separation& s = last != nullptr ? *last : scratch;
    const double kept = LastGap(a, b, s);
    return kept > 0 ? kept : std::max(kept, FreshGap(a, b, s));
  }
  /* The clearance margin between a and b (the sum of the grown shapes' growth). */
  double Margin(const Body& a, const Body& b, bool clearance) const {
    return clearance ? padding * ((a.padded ? 1 : 0) + (b.padded ? 1 : 0)) : 0.0;
  }
  /* Most pairs are far apart: the bounds are tested inline, and only a pair whose bounds touch
     pays for the call of the rest. */
  __attribute__((always_inline)) bool Collide(const Body& a, const Body& b,
                                              bool clearance = false,
                                              Separation* last = nullptr) const {
    return BoundsTouch(a, b, Margin(a, b, clearance)) && NearCollide(a, b, clearance, last);
  }
  /* Collide for a pair whose bounds touch. Cheapest first (by instruction counts on the MBM
     cage): the covering spheres, the plane that separated the pair at the last state (states
     checked in a row are alike), the inner spheres (a deep collision), a fresh plane (kept for
     the next states), then FCL. A plane proving a micrometre is far beyond the exact
     check's tolerance: both agree. */
  __attribute__((noinline)) bool NearCollide(const Body& a, const Body& b, bool clearance,
                                             Separation* last) const {
    const double margin = Margin(a, b, clearance);
    const double proof = margin + 1e-6;
    Separation scratch;
    Separation& s = last != nullptr ? *last : scratch;
    if (!SpheresTouch(a, b, margin)) return false;
    if (LastGap(a, b, s) > proof) return false;
    if (InsidesOverlap(a, b, margin)) return true;
    if (FreshGap(a, b, s) > proof) return false;
    const auto& sa = Placed(a, clearance);
    const auto& sb = Placed(b, clearance);
    if (!Overlap(sa, sb)) return false;
    ++narrowphase_calls;
    fcl::CollisionResultd result;
    fcl::collide(&sa, &sb, request, result);
    return result.isCollision();
  }
  static double Rate(const Arms& arms, const Eigen::VectorXd& dq) {
    double rate = 0.0;
    for (const auto& [v, c] : arms) rate += c * std::abs(dq[v]);
    return rate;
  }
  double Distance(const Body& a, const Body& b, double enough, Separation* last) const;
  bool PairMotionCollides(const Body& a, const Body& b, const Arms& arms,
                          const Eigen::VectorXd& qa, const Eigen::VectorXd& qb,
                          Separation* last) const;
};

CollisionChecker::Impl::Shaped CollisionChecker::Impl::MakeGeometry(
    const CollisionGeometry& g, std::map<std::string, Shaped>& meshes) {
  switch (g.type) {
    case GeometryType::kBox:
      return {std::make_shared<fcl::Boxd>(g.size), internal::CoverBox(g.size)};
    case GeometryType::kSphere:
      return {std::make_shared<fcl::Sphered>(g.size.x()), {{Eigen::Vector3d::Zero(), g.size.x()}}};
    case GeometryType::kCylinder:
      return {std::make_shared<fcl::Cylinderd>(g.size.x(), g.size.y()),
              internal::CoverCylinder(g.size.x(), g.size.y())};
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
  Shaped shaped;
  std::optional<internal::TriangleMesh> hull;
  try {
    hull = internal::ConvexHull(mesh);
    shaped.spheres = internal::CoverHull(*hull);  // the hull contains the mesh too
    shaped.hull = hull->vertices;
    shaped.hull_triangles = hull->triangles;
  } catch (const std::runtime_error&) {
    shaped.spheres = internal::CoverPoints(mesh.vertices);  // flat or tiny mesh
    shaped.hull = mesh.vertices;
  }
  if (params.shape == CollisionShape::kConvex) {
    // A flat or tiny mesh has no hull: GJK on the raw vertices is still exact.
    shaped.geometry = MakeConvex(hull ? *hull : mesh);
  } else {
    shaped.geometry = MakeBvh(mesh);
  }
  meshes[key.str()] = shaped;
  return shaped;
}

std::vector<internal::Sphere> CollisionChecker::Impl::Inside(const CollisionGeometry& g,
                                                             const Shaped& shaped) const {
  const std::vector<Eigen::Vector3d> centres = internal::Centres(shaped.spheres);
  if (const auto primitive = LinkPrimitive(g)) {
    SceneBox local = *primitive;
    local.pose = Eigen::Isometry3d::Identity();  // the centres are in the geometry's frame
    return internal::Transformed(internal::InsideShape(local, centres, kMinInsideRadius), g.origin);
  }
  // FCL counts a mesh's inside only when it checks the mesh's convex hull.
  if (params.shape != CollisionShape::kConvex || shaped.hull_triangles.empty()) return {};
  return internal::Transformed(
      internal::InsideHull(internal::TriangleMesh{shaped.hull, shaped.hull_triangles}, centres,
                           kMinInsideRadius),
      g.origin);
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
  impl_->distance_request.gjk_solver_type = impl_->request.gjk_solver_type;
  impl_->distance_request.enable_nearest_points = true;
  std::map<std::string, Impl::Shaped> meshes;
  for (std::size_t l = 0; l < links.size(); ++l) {
    for (const auto& g : links[l].collision) {
      Body body;
      body.link = static_cast<int>(l);
      body.local = g.origin;
      Impl::Shaped shaped = impl_->MakeGeometry(g, meshes);
      body.obj = std::make_unique<fcl::CollisionObjectd>(shaped.geometry);
      body.spheres = internal::Transformed(shaped.spheres, g.origin);
      body.bound = internal::Enclosing(body.spheres);
      body.inside = impl_->Inside(g, shaped);
      const auto primitive = LinkPrimitive(g);
      body.support = primitive ? internal::Support::Of(*primitive)
                               : internal::Support::Points(shaped.hull, g.origin, shaped.hull_triangles);
      body.name = links[l].name;
      body.radius = BodyRadius(*body.obj, body.local);
      body.arms = internal::MotionArms(*impl_->model, body.link, body.radius);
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
  impl_->padding = scene.padding();
  impl_->pair_cache.clear();
  impl_->world.clear();
  impl_->attached.clear();
  for (const auto& [id, box] : scene.boxes()) {
    Body body;
    body.obj = MakeShape(box, 0.0);
    if (scene.padding() > 0) body.padded = MakeShape(box, scene.padding());
    for (auto* obj : {body.obj.get(), body.padded.get()}) {
      if (obj == nullptr) continue;
      obj->setTransform(box.pose);
      obj->computeAABB();
    }
    body.local = box.pose;
    const fcl::AABBd& bounds = body.obj->getAABB();
    body.distance.emplace(box, bounds.min_, bounds.max_);
    body.lo = bounds.min_;
    body.hi = bounds.max_;
    body.support = internal::Support::Of(box);
    body.name = "object '" + id + "'";
    impl_->world.push_back(std::move(body));
  }
  for (const auto& [id, box] : scene.attached()) {
    Body body;
    body.link = box.link;
    body.local = box.shape.pose;
    body.obj = MakeShape(box.shape, 0.0);
    if (scene.padding() > 0) body.padded = MakeShape(box.shape, scene.padding());
    body.name = "attached '" + id + "'";
    body.touch_links = box.touch_links;
    body.spheres = internal::Transformed(internal::CoverShape(box.shape), box.shape.pose);
    body.bound = internal::Enclosing(body.spheres);
    body.inside =  // none for meshes (FCL checks a mesh's triangles only)
        internal::InsideShape(box.shape, internal::Centres(body.spheres), kMinInsideRadius);
    body.support = internal::Support::Of(box.shape);  // its pose is in the link frame
    body.radius = BodyRadius(*body.obj, body.local);
    body.arms = internal::MotionArms(*impl_->model, box.link, body.radius);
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
  // Links far down the chain first: a state that collides mostly does so at the hand.
  std::stable_sort(lists.robot_world.begin(), lists.robot_world.end(),
                   [](const Pair& x, const Pair& y) { return x.a > y.a; });
  // The pairs' approach rates: a world body does not move; two bodies on the robot approach
  // only through the joints below their common ancestor.
  for (Pair& p : lists.robot_world) p.arms = &robot[p.a].arms;
  for (Pair& p : lists.attached_world) p.arms = &attached[p.a].arms;
  const std::size_t n = robot.size();
  if (robot_pair_arms.size() != n * n) {
    robot_pair_arms.clear();
    robot_pair_arms.resize(n * n);
  }
  for (Pair& p : lists.self) {
    auto& cached = robot_pair_arms[p.a * n + p.b];
    if (!cached) cached = std::make_unique<Arms>(RelativeArms(robot[p.a], robot[p.b]));
    p.arms = cached.get();
  }
  for (Pair& p : lists.attached_robot) {
    p.arms = &lists.owned_arms.emplace_back(RelativeArms(attached[p.a], robot[p.b]));
  }
  return pair_cache.emplace(group, std::move(lists)).first->second;
}

Arms CollisionChecker::Impl::RelativeArms(const Body& a, const Body& b) const {
  const int above = internal::CommonAncestor(*model, a.link, b.link);
  Arms arms = internal::MotionArms(*model, a.link, a.radius, above);
  for (const auto& arm : internal::MotionArms(*model, b.link, b.radius, above)) arms.push_back(arm);
  return arms;
}

bool CollisionChecker::InCollision(const Eigen::VectorXd& q, const Group* group,
                                   bool with_clearance) const {
  const Impl& m = *impl_;
  const PairLists& lists = m.Pairs(group);
  m.Update(q);
  const bool c = with_clearance;
  for (const Pair& p : lists.robot_world) {
    if (m.Collide(m.robot[p.a], m.world[p.b], c, &p.last)) return true;
  }
  for (const Pair& p : lists.attached_world) {
    if (m.Collide(m.attached[p.a], m.world[p.b], c, &p.last)) return true;
  }
  for (const Pair& p : lists.self) {
    if (m.Collide(m.robot[p.a], m.robot[p.b], false, &p.last)) return true;
  }
  for (const Pair& p : lists.attached_robot) {
    if (m.Collide(m.attached[p.a], m.robot[p.b], c, &p.last)) return true;
  }
  return false;
}

double CollisionChecker::Impl::Distance(const Body& a, const Body& b, double enough,
                                        Separation* last) const {
  // The spheres' and a separating plane's bounds are cheap: use them while they advance by a
  // fair share of what is left.
  // A plane's gap is also taken when it is half the last exact distance (a nearby state of the
  // same motion): at most twice the steps, each far cheaper than GJK.
  double gap = SphereGap(a, b, enough);
  if (gap > params.contact_distance && gap >= 0.2 * enough) return gap;
  gap = std::max(gap, SeparationGap(a, b, last));
  const double near_exact = last != nullptr ? 0.5 * last->exact : INFINITY;
  if (gap > params.contact_distance && (gap >= 0.2 * enough || gap >= near_exact)) return gap;
  const auto& sa = Placed(a, false);
  const auto& sb = Placed(b, false);
  const double lower = std::max(gap, AabbDistance(sa.getAABB(), sb.getAABB()));
  if (lower >= enough) return lower;
  ++narrowphase_calls;
  fcl::DistanceResultd result;
  fcl::distance(&sa, &sb, distance_request, result);
  if (last != nullptr && result.min_distance > 0) {
    // The nearest points give the best separating axis; nearby states reuse it.
    const Eigen::Vector3d n = result.nearest_points[1] - result.nearest_points[0];
    if (n.squaredNorm() > 1e-18) last->axis = n.normalized();
    last->exact = result.min_distance;
  }
  // GJK approaches the distance from above; keep a margin so the step stays conservative.
  return std::max(lower, params.distance_safety * result.min_distance - params.contact_distance);
}

bool CollisionChecker::Impl::PairMotionCollides(const Body& a, const Body& b, const Arms& arms,
                                                const Eigen::VectorXd& qa,
                                                const Eigen::VectorXd& qb,
                                                Separation* last) const {
  const Eigen::VectorXd dq = qb - qa;
  const double rate = Rate(arms, dq);  // bound on the pair's relative speed, m
  if (rate <= 1e-12) return false;                // the pair does not move relative to itself
  // Conservative advancement from both ends: at parameter t the pair is d apart, so it stays
  // free for a parameter change below d / rate.
  double lo = 0.0, hi = 1.0;
  for (int step = 0; step < params.max_advance_steps; ++step) {
    for (double* t : {&lo, &hi}) {
      Update(qa + *t * dq);
      const double d = Distance(a, b, (hi - lo) * rate, last);
      if (d <= params.contact_distance) return true;
      *t += (t == &lo ? 1.0 : -1.0) * d / rate;
      if (lo >= hi) return false;
    }
  }
  return true;  // not certified within the step budget: treated as a collision
}

bool CollisionChecker::MotionCollides(const Eigen::VectorXd& a, const Eigen::VectorXd& b,
                                      const Group* group) const {
  return MotionCollides(std::vector<Eigen::VectorXd>{a, b}, group);
}

bool CollisionChecker::MotionCollides(const std::vector<Eigen::VectorXd>& states,
                                      const Group* group,
                                      std::chrono::steady_clock::time_point deadline) const {
  const Impl& m = *impl_;
  const PairLists& lists = m.Pairs(group);
  // Each pair's separating axis starts afresh: the verdict then depends on this motion only
  // (a seed repeats a plan), not on what was checked before.
  struct Bodies {
    const Body* first;
    const Body* second;
    const Arms* arms;
    Separation last;
  };
  std::vector<Bodies> pairs;
  pairs.reserve(lists.robot_world.size() + lists.attached_world.size() + lists.self.size() +
                lists.attached_robot.size());
  for (const Pair& p : lists.robot_world) {
    pairs.push_back({&m.robot[p.a], &m.world[p.b], p.arms, {}});
  }
  for (const Pair& p : lists.attached_world) {
    pairs.push_back({&m.attached[p.a], &m.world[p.b], p.arms, {}});
  }
  for (const Pair& p : lists.self) pairs.push_back({&m.robot[p.a], &m.robot[p.b], p.arms, {}});
  for (const Pair& p : lists.attached_robot) {
    pairs.push_back({&m.attached[p.a], &m.robot[p.b], p.arms, {}});
  }
  if (pairs.empty() || states.size() < 2) return false;
  // Sphere gaps at every given state, one forward kinematics each: a pair whose gaps at both
  // ends of a step add up to more than it can close over the step is free along it. Each
  // other pair is advanced conservatively once (PairMotionCollides), over the stretch from its
  // first to its last unproven step.
  const double contact = m.params.contact_distance;
  constexpr std::size_t kNone = static_cast<std::size_t>(-1);
  std::vector<double> before(pairs.size()), after(pairs.size());
  std::vector<std::size_t> first(pairs.size(), kNone), last(pairs.size(), kNone);
  auto gaps = [&](std::size_t k, double enough, std::vector<double>& out) {
    m.Update(states[k]);
    for (std::size_t p = 0; p < pairs.size(); ++p) {
      out[p] = m.SphereGap(*pairs[p].first, *pairs[p].second, enough);
    }
  };
  // How far each pair can close over step k (its approach rate over that step); returns the
  // largest.
  auto closing = [&](std::size_t k, std::vector<double>& out) {
    const Eigen::VectorXd dq = states[k + 1] - states[k];
    double most = 0.0;
    for (std::size_t p = 0; p < pairs.size(); ++p) {
      out[p] = Impl::Rate(*pairs[p].arms, dq);
      most = std::max(most, out[p]);
    }
    return most;
  };
  std::vector<double> rate(pairs.size()), next_rate(pairs.size());
  double step_reach = closing(0, rate);
  gaps(0, step_reach + contact, before);
  for (std::size_t k = 0; k + 1 < states.size(); ++k) {
    if (std::chrono::steady_clock::now() >= deadline) return true;
    const double next_reach = k + 2 < states.size() ? closing(k + 1, next_rate) : 0.0;
    gaps(k + 1, std::max(step_reach, next_reach) + contact, after);
    for (std::size_t p = 0; p < pairs.size(); ++p) {
      if (before[p] > contact && after[p] > contact && before[p] + after[p] >= rate[p] + contact) {
        continue;
      }
      if (first[p] == kNone) first[p] = k;
      last[p] = k;
    }
    before.swap(after);
    rate.swap(next_rate);
    step_reach = next_reach;
  }
  for (std::size_t p = 0; p < pairs.size(); ++p) {
    if (first[p] == kNone) continue;
    if (std::chrono::steady_clock::now() >= deadline) return true;
    if (m.PairMotionCollides(*pairs[p].first, *pairs[p].second, *pairs[p].arms, states[first[p]],
                             states[last[p] + 1], &pairs[p].last)) {
      return true;
    }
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
  for (const Pair& p : lists.robot_world) add(m.robot[p.a], m.world[p.b]);
  for (const Pair& p : lists.attached_world) add(m.attached[p.a], m.world[p.b]);
  for (const Pair& p : lists.self) add(m.robot[p.a], m.robot[p.b]);
  for (const Pair& p : lists.attached_robot) add(m.attached[p.a], m.robot[p.b]);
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
      if (near != nullptr && Overlap(m.Placed(m.robot[i], false), m.Placed(m.robot[j], false))) {
        close.insert(key);
      }
      if (found.count(key) == 0 && m.Collide(m.robot[i], m.robot[j])) found.insert(key);
    }
  }
  if (near != nullptr) near->assign(close.begin(), close.end());
  return {found.begin(), found.end()};
}

bool CollisionChecker::HasClearance() const {
  for (const auto* bodies : {&impl_->world, &impl_->attached}) {
    for (const Body& b : *bodies) {
      if (b.padded) return true;
    }
  }
  return false;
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
                       const Eigen::VectorXd& b, double resolution, bool with_clearance,
                       bool certify, std::chrono::steady_clock::time_point deadline,
                       KnownFree known) {
  const int steps = std::max(1, static_cast<int>(std::ceil((b - a).norm() / resolution)));
  Eigen::VectorXd q = base;
  auto collides = [&](int k) {
    if (std::chrono::steady_clock::now() >= deadline) return true;
    const double t = static_cast<double>(k) / steps;
    for (std::size_t i = 0; i < group.variables.size(); ++i) {
      q[group.variables[i]] = a[i] + (b[i] - a[i]) * t;
    }
    return checker.InCollision(q, &group, with_clearance);
  };
  if ((known != KnownFree::kBoth && collides(steps)) ||
      (known == KnownFree::kNeither && collides(0))) {
    return true;
  }
  // Bisection order over the interior states 1 .. steps-1: most colliding motions end here.
  std::vector<std::pair<int, int>> queue = {{1, steps - 1}};
  for (std::size_t head = 0; head < queue.size(); ++head) {
    const auto [lo, hi] = queue[head];
    if (lo > hi) continue;
    const int mid = (lo + hi) / 2;
    if (collides(mid)) return true;
    queue.emplace_back(lo, mid - 1);
    queue.emplace_back(mid + 1, hi);
  }
  // The checked states are free; certify the motion between them.
  return certify && MotionCollidesBetween(checker, group, base, a, b, resolution, deadline);
}

MotionCheck BlendMotionCheck(const CollisionChecker& checker, const Group& group,
                             const Eigen::VectorXd& base, double resolution, bool with_clearance,
                             std::chrono::steady_clock::time_point deadline) {
  return [&checker, &group, base, resolution, with_clearance, deadline](
             const Eigen::VectorXd& a, const Eigen::VectorXd& b, bool certify) {
    return certify ? !MotionCollidesBetween(checker, group, base, a, b, resolution, deadline)
                   : !MotionInCollision(checker, group, base, a, b, resolution, with_clearance,
                                        false, deadline);
  };
}

bool MotionCollidesBetween(const CollisionChecker& checker, const Group& group,
                           const Eigen::VectorXd& base, const Eigen::VectorXd& a,
                           const Eigen::VectorXd& b, double resolution,
                           std::chrono::steady_clock::time_point deadline) {
  const int steps = std::max(1, static_cast<int>(std::ceil((b - a).norm() / resolution)));
  std::vector<Eigen::VectorXd> states(steps + 1);
  for (int k = 0; k <= steps; ++k) {
    states[k] = WithGroup(base, group, a + (b - a) * (static_cast<double>(k) / steps));
  }
  return checker.MotionCollides(states, &group, deadline);
}

}  // namespace sati::planning
