#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "blended_path.h"
#include "test_vectors.h"

namespace sati::planning::internal {
namespace {

using sati::planning::testing::V;

/* Distance from q to the segment a -> b. */
double ToSegment(const Eigen::VectorXd& q, const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  const Eigen::VectorXd ab = b - a;
  const double f = std::clamp((q - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (q - (a + f * ab)).norm();
}

TEST(BlendedPathTest, BlendIsTangentAndWithinTheDeviation) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 50; ++trial) {
    Eigen::VectorXd a(7), c(7), b(7);
    for (int i = 0; i < 7; ++i) a[i] = u(rng), c[i] = u(rng), b[i] = u(rng);
    const double dev = 0.05 + 0.1 * (trial % 3);
    const auto dut = MakeBlend(a, c, b, dev);
    ASSERT_TRUE(dut.has_value());
    // Starts on the first segment, ends on the second, both within half of each.
    EXPECT_LT(ToSegment(dut->PointAt(0), 0.5 * (a + c), c), 1e-9);
    EXPECT_LT(ToSegment(dut->PointAt(dut->angle), c, 0.5 * (c + b)), 1e-9);
    // Tangent to both segments at its ends.
    const Eigen::VectorXd t0 = dut->y, t1 = -dut->x * std::sin(dut->angle) + dut->y * std::cos(dut->angle);
    EXPECT_NEAR(t0.dot((c - a).normalized()), 1.0, 1e-9);
    EXPECT_NEAR(t1.dot((b - c).normalized()), 1.0, 1e-9);
    // Its midpoint is at most dev from the corner, exactly dev unless the segments are short.
    EXPECT_LE((dut->PointAt(0.5 * dut->angle) - c).norm(), dev + 1e-9);
  }
}

TEST(BlendedPathTest, StraightAndReversedCornersGetNoBlend) {
  EXPECT_EQ(CornerAt(V({0, 0}), V({1, 0}), V({2, 0})), Corner::kStraight);
  EXPECT_EQ(CornerAt(V({0, 0}), V({1, 0}), V({0, 0})), Corner::kReversal);
  EXPECT_EQ(CornerAt(V({0, 0}), V({1, 0}), V({1, 1})), Corner::kTurn);
  EXPECT_FALSE(MakeBlend(V({0, 0}), V({1, 0}), V({2, 0}), 0.1).has_value());
  EXPECT_FALSE(MakeBlend(V({0, 0}), V({1, 0}), V({0, 0}), 0.1).has_value());
  EXPECT_FALSE(MakeBlend(V({0, 0}), V({1, 0}), V({1, 1}), 0.0).has_value());
}

TEST(BlendedPathTest, ChordsStayCloseToTheArc) {
  const auto blend = MakeBlend(V({0, 0}), V({1, 0}), V({1, 1}), 0.2);
  ASSERT_TRUE(blend.has_value());
  const auto dut = BlendPoints(*blend, 0.002, 0.05);
  ASSERT_GE(dut.size(), 3u);
  EXPECT_LT((dut.front() - blend->PointAt(0)).norm(), 1e-12);
  EXPECT_LT((dut.back() - blend->PointAt(blend->angle)).norm(), 1e-12);
  for (std::size_t i = 1; i < dut.size(); ++i) {
    EXPECT_LE((dut[i] - dut[i - 1]).norm(), 0.05 + 1e-12);
    const Eigen::VectorXd mid = 0.5 * (dut[i] + dut[i - 1]);
    EXPECT_LE(blend->radius - (mid - blend->center).norm(), 0.002 + 1e-12);
  }
}

TEST(BlendedPathTest, EvaluatesPositionTangentAndCurvature) {
  const std::vector<Eigen::VectorXd> w = {V({0, 0}), V({1, 0}), V({1, 1})};
  const BlendedPath dut(w, {MakeBlend(w[0], w[1], w[2], 0.1)});
  ASSERT_EQ(dut.segments().size(), 3u);
  EXPECT_LT(dut.length(), 2.0);
  // Finite differences of the position agree with the tangent and curvature.
  Eigen::VectorXd q0, q1, q2, dq, ddq;
  for (double s = 0.05; s < dut.length() - 0.05; s += 0.01) {
    const double h = 1e-5;
    dut.Evaluate(s - h, &q0, nullptr, nullptr);
    dut.Evaluate(s, &q1, &dq, &ddq);
    dut.Evaluate(s + h, &q2, nullptr, nullptr);
    EXPECT_NEAR(dq.norm(), 1.0, 1e-9);
    EXPECT_LT(((q2 - q0) / (2 * h) - dq).norm(), 1e-6);
    const bool boundary = std::abs(s - dut.segments()[1].start) < 2 * h ||
                          std::abs(s - dut.segments()[2].start) < 2 * h;
    if (!boundary) EXPECT_LT(((q2 - 2 * q1 + q0) / (h * h) - ddq).norm(), 1e-3) << s;
  }
  // Boundaries of the arc are discontinuities; the tangent's x and y components cross zero
  // at the arc's ends only, so no other switching point.
  int boundaries = 0;
  for (const auto& [s, boundary] : dut.switching_points()) boundaries += boundary;
  EXPECT_EQ(boundaries, 2);
}

}  // namespace
}  // namespace sati::planning::internal
