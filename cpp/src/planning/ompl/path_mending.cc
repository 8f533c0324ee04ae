#include "path_mending.h"

#include <algorithm>
#include <cmath>
#include <random>

namespace sati::planning::internal {

namespace {

using Clock = std::chrono::steady_clock;

class Mender {
 public:
  Mender(const CollisionChecker& checker, const Group& group, const Eigen::VectorXd& base,
         const MendParams& params)
      : checker_(checker), group_(group), base_(base), params_(params), rng_(params.seed) {}

  /* Appends the states after a that lead to b along certified motions: b alone when a to b
     certifies, else a free middle state and b. quick_checked: a to b passed the quick check. */
  bool Edge(const Eigen::VectorXd& a, const Eigen::VectorXd& b, bool quick_checked,
            std::vector<Eigen::VectorXd>& out, int& mended) {
    if (Free(a, b, quick_checked)) {
      out.push_back(b);
      return true;
    }
    const Eigen::VectorXd mid = 0.5 * (a + b);
    const double length = (b - a).norm();
    const double per_joint = 1.0 / std::sqrt(static_cast<double>(mid.size()));
    Eigen::VectorXd middle(mid.size());
    for (int t = 0; t < params_.tries && Clock::now() < params_.deadline; ++t) {
      const double spread = 0.5 * length * per_joint * (t + 1) / params_.tries;
      std::normal_distribution<double> offset(0.0, spread);
      for (int i = 0; i < mid.size(); ++i) {
        middle[i] = std::clamp(mid[i] + offset(rng_), params_.lower[i], params_.upper[i]);
      }
      if (checker_.InCollision(WithGroup(base_, group_, middle), &group_, params_.clearance) ||
          !Free(a, middle, false) || !Free(middle, b, false)) {
        continue;
      }
      out.push_back(middle);
      out.push_back(b);
      ++mended;
      return true;
    }
    return false;
  }

 private:
  /* The motion from a (free) to b is certified free; quick_checked: its states at the
     resolution passed already, so only the certification runs. */
  bool Free(const Eigen::VectorXd& a, const Eigen::VectorXd& b, bool quick_checked) const {
    if (quick_checked) {
      return !MotionCollidesBetween(checker_, group_, base_, a, b, params_.resolution,
                                    params_.deadline);
    }
    return !MotionInCollision(checker_, group_, base_, a, b, params_.resolution, params_.clearance,
                              true, params_.deadline, KnownFree::kStart);
  }

  const CollisionChecker& checker_;
  const Group& group_;
  const Eigen::VectorXd& base_;
  const MendParams& params_;
  std::mt19937 rng_;
};

}  // namespace

std::optional<std::vector<Eigen::VectorXd>> MendPath(const CollisionChecker& checker,
                                                     const Group& group,
                                                     const Eigen::VectorXd& base,
                                                     const std::vector<Eigen::VectorXd>& path,
                                                     std::size_t certified,
                                                     const MendParams& params, int* mended) {
  if (path.empty()) return path;
  Mender mender(checker, group, base, params);
  const std::size_t kept = std::min(path.size(), certified + 1);  // the certified edges' states
  std::vector<Eigen::VectorXd> out(path.begin(), path.begin() + static_cast<std::ptrdiff_t>(kept));
  int count = 0;
  for (std::size_t k = kept; k < path.size(); ++k) {
    if (!mender.Edge(out.back(), path[k], true, out, count)) return std::nullopt;
  }
  if (mended != nullptr) *mended = count;
  return out;
}

}  // namespace sati::planning::internal
