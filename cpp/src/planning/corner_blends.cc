#include "corner_blends.h"

namespace sati::planning::internal {

namespace {

/* Share of a corner's deviation left to the chords that replace its arc. */
constexpr double kChordShare = 0.1;
/* Longest chord along a blend, rad. Every chord is collision-checked, so they are few: a
   blend of 0.1 rad deviation turning by 30-60 degrees gets 3-4 (the sagitta decides). */
constexpr double kMaxChord = 0.5;
/* Times a blend that is not free is halved before the corner becomes a stop. */
constexpr int kShrinkSteps = 4;

/* Every chord quickly first (a blend into an obstacle usually fails there), then certified. */
bool ChordsFree(const std::vector<Eigen::VectorXd>& points, const MotionCheck& motion_free) {
  for (bool certify : {false, true}) {
    for (std::size_t i = 1; i < points.size(); ++i) {
      if (!motion_free(points[i - 1], points[i], certify)) return false;
    }
  }
  return true;
}

}  // namespace

std::optional<Blend> CornerBlend(const std::vector<Eigen::VectorXd>& path, std::size_t k,
                                 double deviation) {
  return MakeBlend(path[k - 1], path[k], path[k + 1], (1.0 - kChordShare) * deviation);
}

std::vector<Eigen::VectorXd> CornerChords(const Blend& blend, double deviation) {
  return BlendPoints(blend, kChordShare * deviation, kMaxChord);
}

std::vector<double> CornerDeviations(const std::vector<Eigen::VectorXd>& path, double max_deviation,
                                     const MotionCheck& motion_free) {
  std::vector<double> deviation(path.size(), 0.0);
  for (std::size_t k = 1; k + 1 < path.size(); ++k) {
    double d = max_deviation;
    for (int shrink = 0; d > 0 && motion_free; ++shrink) {
      const auto blend = CornerBlend(path, k, d);
      if (!blend || ChordsFree(CornerChords(*blend, d), motion_free)) break;
      d = shrink < kShrinkSteps ? 0.5 * d : 0.0;
    }
    deviation[k] = d;
  }
  return deviation;
}

}  // namespace sati::planning::internal
