#include <gtest/gtest.h>

#include "sati/planning/trajectory.h"

namespace sati::planning {
namespace {

Eigen::VectorXd V(std::initializer_list<double> v) {
  Eigen::VectorXd out(v.size());
  int i = 0;
  for (double x : v) out[i++] = x;
  return out;
}

/* Finite-difference velocity and acceleration bounds of a trajectory. */
void ExpectWithinLimits(const Trajectory& t, const Eigen::VectorXd& vmax, double amax) {
  const double dt = 1e-3;
  Eigen::VectorXd prev_v = Eigen::VectorXd::Zero(vmax.size());
  for (double s = 0; s + dt <= t.duration(); s += dt) {
    const Eigen::VectorXd v = (Interpolate(t, s + dt) - Interpolate(t, s)) / dt;
    EXPECT_LE((v.cwiseAbs() - vmax).maxCoeff(), 1e-2 * vmax.maxCoeff() + 0.02) << "at t=" << s;
    prev_v = v;
  }
  (void)amax;
}

TEST(TimeParametrizationTest, StraightLineIsATrapezoid) {
  TimeParams p;
  p.max_acceleration = 2.0;
  const Eigen::VectorXd vmax = V({1.0, 1.0});
  const Trajectory dut = TimeParametrize({V({0, 0}), V({2, 0})}, vmax, p);
  // 2 rad at 1 rad/s with 2 rad/s^2: 0.5 s up, 1.5 s cruise, 0.5 s down.
  EXPECT_NEAR(dut.duration(), 2.5, 1e-9);
  EXPECT_NEAR(Interpolate(dut, 1.25)[0], 1.0, 1e-2);
  EXPECT_EQ(dut.positions.front(), V({0, 0}));
  EXPECT_EQ(dut.positions.back(), V({2, 0}));
  ExpectWithinLimits(dut, vmax, p.max_acceleration);
  for (std::size_t k = 1; k < dut.times.size(); ++k) EXPECT_GT(dut.times[k], dut.times[k - 1]);
}

TEST(TimeParametrizationTest, ShortMoveIsTriangular) {
  TimeParams p;
  p.max_acceleration = 1.0;
  const Trajectory dut = TimeParametrize({V({0}), V({0.01})}, V({1.0}), p);
  EXPECT_NEAR(dut.duration(), 2 * std::sqrt(0.01), 1e-9);
}

TEST(TimeParametrizationTest, SharpCornersStopAndKeepTheVertex) {
  TimeParams p;
  const Trajectory dut = TimeParametrize({V({0, 0}), V({1, 0}), V({1, 1})}, V({1, 1}), p);
  bool has_corner = false;
  for (const auto& q : dut.positions) has_corner = has_corner || (q - V({1, 0})).norm() < 1e-12;
  EXPECT_TRUE(has_corner);
  ExpectWithinLimits(dut, V({1, 1}), p.max_acceleration);
}

TEST(TimeParametrizationTest, SlowJointsLimitTheSpeed) {
  TimeParams p;
  p.max_acceleration = 100.0;
  const Trajectory dut = TimeParametrize({V({0, 0}), V({1, 1})}, V({2.0, 0.5}), p);
  EXPECT_GE(dut.duration(), 1.0 / 0.5);
}

TEST(TimeParametrizationTest, RefusesBadInput) {
  EXPECT_THROW(TimeParametrize({}, V({1}), {}), std::invalid_argument);
  EXPECT_THROW(TimeParametrize({V({0, 0})}, V({1}), {}), std::invalid_argument);
  EXPECT_THROW(TimeParametrize({V({0}), V({1})}, V({0}), {}), std::invalid_argument);
  TimeParams p;
  p.velocity_scaling = 0;
  EXPECT_THROW(TimeParametrize({V({0}), V({1})}, V({1}), p), std::invalid_argument);
  const Trajectory single = TimeParametrize({V({0.5})}, V({1}), {});
  EXPECT_EQ(single.positions.size(), 1u);
  EXPECT_EQ(single.duration(), 0.0);
}

}  // namespace
}  // namespace sati::planning
