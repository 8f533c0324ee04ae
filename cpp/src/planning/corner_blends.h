#pragma once
/* internal: which corners of a path are passed at speed on a blend, and how far each blend
   may leave the path, so that the blended motion stays collision-free. */

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "blended_path.h"
#include "sati/planning/trajectory.h"

namespace sati::planning::internal {

/* The blend at interior vertex k of path for a corner deviation `deviation`: the arc keeps 90 %
   of it, the chords that replace the arc the other 10 % (their sagitta), so the chords stay
   within `deviation` of the path. nullopt when the corner needs or allows none. */
std::optional<Blend> CornerBlend(const std::vector<Eigen::VectorXd>& path, std::size_t k,
                                 double deviation);

/* The points whose chords the trajectory follows along that blend (start and end included). */
std::vector<Eigen::VectorXd> CornerChords(const Blend& blend, double deviation);

/* The deviation of each vertex of path (0 at both ends and wherever the trajectory stops):
   max_deviation, halved while a chord of the blend fails motion_free (at most four times),
   then 0. Without motion_free every turning corner gets max_deviation. */
std::vector<double> CornerDeviations(const std::vector<Eigen::VectorXd>& path, double max_deviation,
                                     const MotionCheck& motion_free);

}  // namespace sati::planning::internal
