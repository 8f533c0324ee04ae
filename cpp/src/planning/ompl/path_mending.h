#pragma once
/* internal: mending a lazily searched path whose edges slip past an obstacle.

   RRTConnect's first search checks sampled states only. An edge of its path can pass every
   checked state and still fail the certification in between (a corner of an obstacle between
   two states motion_resolution apart). Such an edge usually needs only a small detour: a free
   state near its midpoint whose two halves certify. */

#include <Eigen/Geometry>
#include <chrono>
#include <optional>
#include <vector>

#include "sati/planning/collision_checker.h"

namespace sati::planning::internal {

struct MendParams {
  double resolution = 0.12;  // of the motion checks (MotionInCollision)
  bool clearance = false;    // the new states and halves keep the scene's clearance
  unsigned seed = 1;         // of the random middle states: a seed repeats the mended path
  int tries = 24;            // middle states tried per edge, at offsets growing to half its length
  Eigen::VectorXd lower, upper;  // the group's joint limits
  std::chrono::steady_clock::time_point deadline = std::chrono::steady_clock::time_point::max();
};

/* path (the group's variables, base supplying the rest) with every edge that fails its
   certification replaced by two through a free middle state; the edges must have passed the
   quick check (MotionInCollision without certify), and the first `certified` of them are known
   to certify (they are kept as they are). Every edge of the result is certified free. Empty
   when an edge cannot be mended within the tries or the deadline. mended: the number of edges
   replaced. */
std::optional<std::vector<Eigen::VectorXd>> MendPath(const CollisionChecker& checker,
                                                     const Group& group,
                                                     const Eigen::VectorXd& base,
                                                     const std::vector<Eigen::VectorXd>& path,
                                                     std::size_t certified,
                                                     const MendParams& params, int* mended);

}  // namespace sati::planning::internal
