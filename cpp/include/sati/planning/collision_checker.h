#pragma once
/// \file
/// Collision checking of robot states against themselves and the scene, with FCL.

#include <Eigen/Core>
#include <chrono>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "sati/planning/allowed_collisions.h"
#include "sati/planning/robot_model.h"
#include "sati/planning/scene.h"
#include "sati/planning/trajectory.h"

namespace sati::planning {

/// How link meshes are represented in FCL.
enum class CollisionShape {
  /// The convex hull of each mesh's vertices (fcl::Convex, GJK). pybullet also collides moving
  /// bodies as convex hulls; the Panda's collision meshes are convex already.
  kConvex,
  /// The triangle mesh itself (fcl::BVHModel<OBBRSS>): exact for concave meshes, slower.
  kMesh,
};

/// FCL's GJK implementation for convex shapes.
enum class GjkSolver { kLibccd, kIndep };

struct CollisionParams {
  CollisionShape shape = CollisionShape::kConvex;
  /// libccd measured 4x faster than FCL's own GJK on the Panda hulls (docs/planning.md).
  GjkSolver gjk = GjkSolver::kLibccd;
  /// Motion certification: two shapes closer than this are taken to be in contact, m.
  double contact_distance = 1e-5;
  /// Motion certification: GJK distances are scaled by this before use (GJK converges from
  /// above, so its estimate may exceed the true distance slightly).
  double distance_safety = 0.98;
  /// Motion certification: a pair needing more advancement steps than this over one motion
  /// is treated as colliding (it slides within micrometres of contact).
  int max_advance_steps = 400;
};

/// A colliding pair, named for messages: a link name, "object 'id'" or "attached 'id'".
using NamedPair = std::pair<std::string, std::string>;

/// Checks full robot states (one position per RobotModel variable) for collisions between
/// robot links (pairs the AllowedCollisions does not disable), robot links and world boxes,
/// and attached boxes and both.
///
/// Not thread-safe: a check updates internal object poses. Use one checker per thread.
class CollisionChecker {
 public:
  /// Loads every collision mesh of the model.
  /// \throws RobotLoadError naming the mesh file when one cannot be read.
  CollisionChecker(std::shared_ptr<const RobotModel> model, const CollisionParams& params);
  ~CollisionChecker();
  CollisionChecker(const CollisionChecker&) = delete;
  CollisionChecker& operator=(const CollisionChecker&) = delete;

  const RobotModel& model() const;
  /// Sets the self-collision pairs that are not checked (every pair is checked by default).
  void SetAllowedCollisions(const AllowedCollisions& acm);
  const AllowedCollisions& allowed_collisions() const;
  /// Takes the scene's boxes, attached boxes and clearance (the scene's padding; no-op if its
  /// revision is unchanged).
  void SetScene(const Scene& scene);

  /// True when q collides under the exact shapes.
  /// \param[in] q a full state vector.
  /// \param[in] group when given, only pairs in which at least one body moves with the group's
  ///   variables are checked (the rest cannot change while planning that group).
  /// \param[in] with_clearance check world and attached boxes grown by the scene's clearance
  ///   instead (used to steer the planner away from obstacles, never to refuse a state).
  bool InCollision(const Eigen::VectorXd& q, const Group* group = nullptr,
                   bool with_clearance = false) const;
  /// True unless the straight joint-space motion between full states a and b is certified
  /// free under the exact shapes at every intermediate state, not just at sampled ones:
  /// conservative advancement per pair, stepping by the pair's distance (FCL) divided by a
  /// bound on how fast its bodies approach each other (joint offsets and link extents).
  /// Does not check a and b themselves, only the motion between them.
  bool MotionCollides(const Eigen::VectorXd& a, const Eigen::VectorXd& b,
                      const Group* group = nullptr) const;
  /// The same for one straight joint-space motion given by states along it (full states in
  /// order, first and last its ends): true unless it is certified free. Each state's sphere
  /// gaps are computed once and shared by its two steps; a pair they do not prove free is
  /// advanced conservatively once, over the stretch where they did not.
  /// Past deadline the motion is refused (true) at the next step.
  bool MotionCollides(const std::vector<Eigen::VectorXd>& states, const Group* group = nullptr,
                      std::chrono::steady_clock::time_point deadline =
                          std::chrono::steady_clock::time_point::max()) const;
  /// The colliding pairs of q (at most max_pairs), for messages and tests.
  std::vector<NamedPair> CollidingPairs(const Eigen::VectorXd& q, std::size_t max_pairs = 16) const;
  /// Every pair of robot links in contact at q, ignoring the allowed collisions and the scene
  /// (used to compute the disabled pairs). Pairs are (lower index, higher index).
  /// \param[out] near when given, receives every pair whose world bounding boxes overlap at q
  ///   (a superset of the colliding pairs: links that come within a few centimetres).
  std::vector<std::pair<int, int>> CollidingLinkPairs(
      const Eigen::VectorXd& q, std::vector<std::pair<int, int>>* near = nullptr) const;
  /// True when the scene sets a clearance (padding > 0) and has boxes it applies to.
  bool HasClearance() const;
  /// True when the link has at least one collision geometry.
  bool HasGeometry(int link) const;
  /// Number of fcl collision calls made so far (for benchmarks).
  std::uint64_t narrowphase_calls() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sati::planning

namespace sati::planning {

/// The ends of a motion already known free (MotionInCollision).
enum class KnownFree { kNeither, kStart, kBoth };

/// True when the straight joint-space motion from a to b collides under the exact shapes:
/// first checked at states spaced at most resolution apart (joint-space Euclidean distance,
/// rad), endpoints included, in bisection order (a collision in the middle is found early),
/// then certified free between them (CollisionChecker::MotionCollides).
/// \param[in] base full state that supplies every variable outside group.
/// \param[in] a,b the group's variables at both ends.
/// \param[in] with_clearance the sampled states are checked with the scene's clearance (the
///   certification always uses the exact shapes).
/// \param[in] certify false skips the certification: only the sampled states are checked
///   (a planner's lazy first pass, whose result must be certified afterwards).
/// \param[in] deadline past it the motion is refused (true) at the next checked state or step,
///   so that a planner's time limit holds within one state check.
/// \param[in] known the ends already known free (OMPL's motion validator convention: a is a
///   tree's or a path's state; b too when the planner checked it before); their quick checks
///   are skipped (the certification still covers them).
bool MotionInCollision(const CollisionChecker& checker, const Group& group,
                       const Eigen::VectorXd& base, const Eigen::VectorXd& a,
                       const Eigen::VectorXd& b, double resolution, bool with_clearance = false,
                       bool certify = true,
                       std::chrono::steady_clock::time_point deadline =
                           std::chrono::steady_clock::time_point::max(),
                       KnownFree known = KnownFree::kNeither);

/// The certification alone of MotionInCollision: true when the straight motion from a to b
/// collides anywhere under the exact shapes, its states at resolution included, without the
/// quick pass over them first. For a motion whose states already passed that pass
/// (MotionInCollision with certify false), this is the same verdict for less work.
bool MotionCollidesBetween(const CollisionChecker& checker, const Group& group,
                           const Eigen::VectorXd& base, const Eigen::VectorXd& a,
                           const Eigen::VectorXd& b, double resolution,
                           std::chrono::steady_clock::time_point deadline =
                               std::chrono::steady_clock::time_point::max());

/// The MotionCheck a path's blends are checked with (TimeParametrize): the quick pass over the
/// states at resolution (with the scene's clearance if asked), and, asked with certify (only
/// motions that passed it are), the certification alone (MotionCollidesBetween). The checker
/// and group must outlive it.
MotionCheck BlendMotionCheck(const CollisionChecker& checker, const Group& group,
                             const Eigen::VectorXd& base, double resolution,
                             bool with_clearance = false,
                             std::chrono::steady_clock::time_point deadline =
                                 std::chrono::steady_clock::time_point::max());

/// The full state: base with the group's variables replaced by values.
Eigen::VectorXd WithGroup(const Eigen::VectorXd& base, const Group& group,
                          const Eigen::VectorXd& values);
/// The group's variables of a full state.
Eigen::VectorXd GroupValues(const Eigen::VectorXd& state, const Group& group);

}  // namespace sati::planning
