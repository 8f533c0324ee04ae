#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "rest_to_rest_profile.h"
#include "time_optimal_profile.h"

namespace sati::planning::internal {
namespace {

/* Largest ratio of a joint's velocity or acceleration to its limit along the profile,
   sampled every dt from the profile's own (s, v) steps (exact derivatives of the path). */
struct Peaks {
  double velocity = 0.0, acceleration = 0.0;
};

Peaks PeakRatios(const BlendedPath& path, const TimeOptimalProfile& dut,
                 const Eigen::VectorXd& vmax, const Eigen::VectorXd& amax) {
  Peaks p;
  Eigen::VectorXd dq, ddq;
  const auto& steps = dut.steps();
  for (std::size_t k = 0; k + 1 < steps.size(); ++k) {
    const PhaseStep& a = steps[k];
    const PhaseStep& b = steps[k + 1];
    if (b.t - a.t <= 0) continue;
    const double sdd = (b.v - a.v) / (b.t - a.t);
    path.Evaluate(a.s, nullptr, &dq, &ddq);
    p.velocity = std::max(p.velocity, (dq.cwiseAbs() * a.v).cwiseQuotient(vmax).maxCoeff());
    const Eigen::VectorXd acc = dq * sdd + ddq * a.v * a.v;
    p.acceleration = std::max(p.acceleration, acc.cwiseAbs().cwiseQuotient(amax).maxCoeff());
  }
  return p;
}

std::vector<Eigen::VectorXd> RandomPath(std::mt19937& rng, int dims, int n, double scale = 1.5) {
  std::uniform_real_distribution<double> u(-scale, scale);
  std::vector<Eigen::VectorXd> w;
  for (int k = 0; k < n; ++k) {
    Eigen::VectorXd q(dims);
    for (int i = 0; i < dims; ++i) q[i] = u(rng);
    w.push_back(q);
  }
  return w;
}

TEST(TimeOptimalProfileTest, StraightSegmentMatchesTheTrapezoid) {
  Eigen::VectorXd a(2), b(2);
  a << 0, 0;
  b << 2, 0;
  const BlendedPath path({a, b}, {});
  const auto dut = TimeOptimalProfile::Compute(path, Eigen::Vector2d(1, 1), Eigen::Vector2d(2, 2), 1e-3);
  ASSERT_TRUE(dut.has_value());
  // Integrated at 99 % of the acceleration limits, to within a step.
  EXPECT_NEAR(dut->duration(), RestToRestProfile(2.0, 1.0, 0.99 * 2.0).duration(), 2e-3);
  EXPECT_NEAR(dut->ArcAt(dut->TimeAt(0.7)), 0.7, 1e-6);
}

TEST(TimeOptimalProfileTest, RandomBlendedPathsKeepTheLimits) {
  std::mt19937 rng(11);
  Eigen::VectorXd vmax(7), amax(7);
  vmax << 2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61;
  amax << 3, 3, 3, 3, 5, 5, 5;
  for (int trial = 0; trial < 60; ++trial) {
    // Every other path is small: its blends use whole segments and meet, arc against arc,
    // where the curvature jumps (an MBM path first showed a backward step across one).
    const auto w = RandomPath(rng, 7, 2 + trial % 6, trial % 2 ? 0.15 : 1.5);
    std::vector<std::optional<Blend>> blends;
    for (std::size_t k = 1; k + 1 < w.size(); ++k) blends.push_back(MakeBlend(w[k - 1], w[k], w[k + 1], 0.1));
    const BlendedPath path(w, blends);
    const auto dut = TimeOptimalProfile::Compute(path, vmax, amax, 1e-3);
    ASSERT_TRUE(dut.has_value()) << "trial " << trial;
    const Peaks peaks = PeakRatios(path, *dut, vmax, amax);
    EXPECT_LE(peaks.velocity, 1.0 + 1e-3) << "trial " << trial;
    // Tolerance: 0.5 % of the limit (1 ms steps, each taking the bounds at its start).
    EXPECT_LE(peaks.acceleration, 1.005) << "trial " << trial;
    if (trial % 2 == 0) EXPECT_GT(peaks.velocity, 0.3) << "trial " << trial;  // not needlessly slow
    EXPECT_EQ(dut->steps().front().v, 0.0);
    EXPECT_EQ(dut->steps().back().v, 0.0);
    EXPECT_NEAR(dut->steps().back().s, path.length(), 1e-9);
  }
}

}  // namespace
}  // namespace sati::planning::internal
