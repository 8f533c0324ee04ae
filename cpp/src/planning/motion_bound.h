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
/* With above a link on link's chain to the root, only the joints between above and link
   count: the bound then holds for the motion relative to above's frame (a pair of bodies on
   two links is as far apart as it is in the frame of their common ancestor, which the joints
   above it move rigidly with both). */
std::vector<std::pair<int, double>> MotionArms(const RobotModel& model, int link, double radius,
                                               int above = -1);
/* The nearest link that is link a or b or an ancestor of both (the root at worst). */
int CommonAncestor(const RobotModel& model, int a, int b);

}  // namespace sati::planning::internal
