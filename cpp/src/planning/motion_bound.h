#pragma once
/* internal: bounds on how fast a point of a link moves when the joints move, used to certify
   that a straight joint-space motion is collision-free between checked states. */

#include <utility>
#include <vector>

#include "sati/planning/robot_model.h"

namespace sati::planning::internal {

/* Coefficients (variable, c) such that, along a straight joint-space motion dq, every point
   of a body on link that lies within radius of the link frame's origin moves at most
   sum(c * |dq[variable]|) metres. A revolute joint contributes the largest possible distance
   of the body from its axis (its frame origin lies on the axis): the sum of the joint
   offsets (and prismatic travels) between the joint and the link, plus radius. A prismatic
   joint contributes 1. Mimic joints count with |multiplier| on their leader. */
std::vector<std::pair<int, double>> MotionArms(const RobotModel& model, int link, double radius);

}  // namespace sati::planning::internal
