#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "rest_to_rest_profile.h"
#include "sati/planning/trajectory.h"
#include "test_vectors.h"

namespace sati::planning {
namespace {

using testing::V;

/* Velocity of each waypoint-to-waypoint piece, and the acceleration between neighbouring
   pieces (their velocity change over the time between their midpoints): the average velocity
   and acceleration of the motion, which stay within any bound that the motion keeps. */
struct Rates {
  double velocity = 0.0, acceleration = 0.0;  // largest ratio to the limit over joints
};

Rates PeakRates(const Trajectory& t, const Eigen::VectorXd& vmax, const Eigen::VectorXd& amax) {
  Rates r;
  Eigen::VectorXd prev;
  double prev_mid = 0.0;
  for (std::size_t k = 1; k < t.times.size(); ++k) {
    const double dt = t.times[k] - t.times[k - 1];
    const Eigen::VectorXd v = (t.positions[k] - t.positions[k - 1]) / dt;
    const double mid = 0.5 * (t.times[k] + t.times[k - 1]);
    r.velocity = std::max(r.velocity, v.cwiseAbs().cwiseQuotient(vmax).maxCoeff());
    const Eigen::VectorXd a = prev.size() ? Eigen::VectorXd((v - prev) / (mid - prev_mid))
                                          : Eigen::VectorXd(v / (dt / 2));  // from rest
    r.acceleration = std::max(r.acceleration, a.cwiseAbs().cwiseQuotient(amax).maxCoeff());
    prev = v;
    prev_mid = mid;
  }
  const Eigen::VectorXd last = prev / (0.5 * (t.times.back() - t.times[t.times.size() - 2]));
  r.acceleration = std::max(r.acceleration, last.cwiseAbs().cwiseQuotient(amax).maxCoeff());
  return r;
}

/* Largest distance of the trajectory (waypoints and the middle of each piece) from the path. */
double Deviation(const Trajectory& t, const std::vector<Eigen::VectorXd>& path) {
  auto to_path = [&](const Eigen::VectorXd& q) {
    double best = 1e300;
    for (std::size_t k = 1; k < path.size(); ++k) {
      const Eigen::VectorXd ab = path[k] - path[k - 1];
      const double f = std::clamp((q - path[k - 1]).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
      best = std::min(best, (q - (path[k - 1] + f * ab)).norm());
    }
    return best;
  };
  double worst = 0.0;
  for (std::size_t k = 0; k < t.positions.size(); ++k) {
    worst = std::max(worst, to_path(t.positions[k]));
    if (k > 0) worst = std::max(worst, to_path(0.5 * (t.positions[k] + t.positions[k - 1])));
  }
  return worst;
}

/* The old profile: rest to rest along every segment. */
double RestToRestDuration(const std::vector<Eigen::VectorXd>& path, const Eigen::VectorXd& vmax,
                          const Eigen::VectorXd& amax) {
  double total = 0.0;
  for (std::size_t k = 1; k < path.size(); ++k) {
    const Eigen::VectorXd d = path[k] - path[k - 1];
    const Eigen::VectorXd u = d.normalized();
    double v = 1e300, a = 1e300;
    for (int j = 0; j < u.size(); ++j) {
      if (std::abs(u[j]) < 1e-12) continue;
      v = std::min(v, vmax[j] / std::abs(u[j]));
      a = std::min(a, amax[j] / std::abs(u[j]));
    }
    total += internal::RestToRestProfile(d.norm(), v, a).duration();
  }
  return total;
}

/* Smallest joint-space speed over the waypoint pieces whose middle is within `window` of
   `vertex` — the speed at which the trajectory passes that corner. */
double SpeedNear(const Trajectory& t, const Eigen::VectorXd& vertex, double window) {
  double slowest = 1e300;
  for (std::size_t k = 1; k < t.times.size(); ++k) {
    const Eigen::VectorXd mid = 0.5 * (t.positions[k] + t.positions[k - 1]);
    if ((mid - vertex).norm() > window) continue;
    slowest = std::min(slowest, (t.positions[k] - t.positions[k - 1]).norm() /
                                    (t.times[k] - t.times[k - 1]));
  }
  return slowest;
}

std::vector<Eigen::VectorXd> RandomPath(std::mt19937& rng, int n) {
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  std::vector<Eigen::VectorXd> path;
  for (int k = 0; k < n; ++k) {
    Eigen::VectorXd q(7);
    for (int i = 0; i < 7; ++i) q[i] = u(rng);
    path.push_back(q);
  }
  return path;
}

const Eigen::VectorXd kPandaVelocity = V({2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61});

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
  for (std::size_t k = 1; k < dut.times.size(); ++k) {
    EXPECT_GT(dut.times[k], dut.times[k - 1]);
    EXPECT_LE(dut.times[k] - dut.times[k - 1], p.sample_dt + 1e-9);
  }
}

TEST(TimeParametrizationTest, ShortMoveIsTriangular) {
  TimeParams p;
  p.max_acceleration = 1.0;
  const Trajectory dut = TimeParametrize({V({0}), V({0.01})}, V({1.0}), p);
  EXPECT_NEAR(dut.duration(), 2 * std::sqrt(0.01), 1e-9);
}

TEST(TimeParametrizationTest, CornersArePassedAtSpeed) {
  TimeParams p;
  const std::vector<Eigen::VectorXd> path = {V({0, 0}), V({1, 0}), V({1, 1}), V({2, 1.5})};
  const Trajectory dut = TimeParametrize(path, V({1, 1}), p);
  EXPECT_EQ(dut.stops, 0);
  EXPECT_DOUBLE_EQ(dut.max_deviation, p.max_deviation);
  for (std::size_t k = 1; k + 1 < path.size(); ++k) {
    EXPECT_GT(SpeedNear(dut, path[k], 0.2), 0.3) << "corner " << k;
    for (const auto& q : dut.positions) EXPECT_GT((q - path[k]).norm(), 0.5 * p.max_deviation);
  }
  EXPECT_LE(Deviation(dut, path), p.max_deviation + 1e-9);
  EXPECT_LT(dut.duration(), RestToRestDuration(path, V({1, 1}), V({3, 3})));
}

TEST(TimeParametrizationTest, RandomPathsKeepTheLimitsAndTheDeviation) {
  std::mt19937 rng(5);
  TimeParams p;
  p.joint_accelerations = V({3, 3, 3, 3, 6, 6, 6});
  int corners = 0, stops = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const auto path = RandomPath(rng, 2 + trial % 8);
    p.max_deviation = 0.02 + 0.05 * (trial % 4);
    const Trajectory dut = TimeParametrize(path, kPandaVelocity, p);
    const Rates rates = PeakRates(dut, kPandaVelocity, p.joint_accelerations);
    // Tolerance: 0.5 % on velocities and 2 % on accelerations (1 ms integration steps).
    EXPECT_LE(rates.velocity, 1.005) << "trial " << trial;
    EXPECT_LE(rates.acceleration, 1.02) << "trial " << trial;
    EXPECT_LE(Deviation(dut, path), p.max_deviation + 1e-9) << "trial " << trial;
    EXPECT_LE(dut.duration(), RestToRestDuration(path, kPandaVelocity, p.joint_accelerations) + 1e-6)
        << "trial " << trial << " n " << path.size() << " dev " << p.max_deviation;
    corners += static_cast<int>(path.size()) - 2;
    stops += dut.stops;
    EXPECT_EQ(dut.positions.front(), path.front());
    EXPECT_EQ(dut.positions.back(), path.back());
  }
  // These paths turn by 70-165 degrees; stopping is faster only at a few of the sharpest.
  EXPECT_LE(stops, corners / 20) << stops << " stops at " << corners << " corners";
}

TEST(TimeParametrizationTest, PlannerLikePathsNeverStop) {
  // Random walks turning by up to 90 degrees at each vertex, as shortcut RRT paths do.
  std::mt19937 rng(8);
  std::normal_distribution<double> n(0.0, 1.0);
  TimeParams p;
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<Eigen::VectorXd> path = {Eigen::VectorXd::Zero(7)};
    Eigen::VectorXd dir = Eigen::VectorXd::Zero(7);
    for (int k = 0; k < 2 + trial % 6; ++k) {
      Eigen::VectorXd d(7);
      do {
        for (int i = 0; i < 7; ++i) d[i] = n(rng);
        d.normalize();
      } while (k > 0 && d.dot(dir) < 0.0);
      dir = d;
      path.push_back(path.back() + (0.3 + 0.5 * (k % 3)) * d);
    }
    const Trajectory dut = TimeParametrize(path, kPandaVelocity, p);
    EXPECT_EQ(dut.stops, 0) << "trial " << trial;
    for (std::size_t k = 1; k + 1 < path.size(); ++k) {
      EXPECT_GT(SpeedNear(dut, path[k], 0.15), 0.1) << "trial " << trial << " corner " << k;
    }
    EXPECT_LE(dut.duration(), RestToRestDuration(path, kPandaVelocity, V({3, 3, 3, 3, 3, 3, 3})));
  }
}

TEST(TimeParametrizationTest, ABlendThatIsNotFreeShrinksThenStops) {
  const std::vector<Eigen::VectorXd> path = {V({0, 0}), V({1, 0}), V({1, 1})};
  // An obstacle inside the corner: states more than 0.03 rad from the path collide.
  auto near_path = [&](const Eigen::VectorXd& q) {
    return std::min(std::abs(q[1]), std::abs(q[0] - 1.0)) <= 0.03;
  };
  const MotionCheck obstacle = [&](const Eigen::VectorXd& a, const Eigen::VectorXd& b, bool) {
    for (double f = 0; f <= 1.0; f += 0.01) {
      if (!near_path(a + f * (b - a))) return false;
    }
    return true;
  };
  TimeParams p;
  const Trajectory shrunk = TimeParametrize(path, V({1, 1}), p, obstacle);
  EXPECT_EQ(shrunk.stops, 0);
  EXPECT_GT(shrunk.max_deviation, 0.0);
  EXPECT_LE(shrunk.max_deviation, 0.03);
  for (const auto& q : shrunk.positions) EXPECT_TRUE(near_path(q));
  const MotionCheck wall = [](const Eigen::VectorXd&, const Eigen::VectorXd&, bool) { return false; };
  const Trajectory stopped = TimeParametrize(path, V({1, 1}), p, wall);
  EXPECT_EQ(stopped.stops, 1);
  EXPECT_EQ(stopped.max_deviation, 0.0);
  bool has_corner = false;
  for (const auto& q : stopped.positions) has_corner = has_corner || (q - path[1]).norm() < 1e-12;
  EXPECT_TRUE(has_corner);
  EXPECT_NEAR(stopped.duration(), RestToRestDuration(path, V({1, 1}), V({3, 3})), 1e-9);
}

TEST(TimeParametrizationTest, ZeroDeviationStopsAtEveryCorner) {
  TimeParams p;
  p.max_deviation = 0.0;
  const std::vector<Eigen::VectorXd> path = {V({0, 0}), V({1, 0}), V({1, 1}), V({0, 1})};
  const Trajectory dut = TimeParametrize(path, V({1, 1}), p);
  EXPECT_EQ(dut.stops, 2);
  EXPECT_NEAR(dut.duration(), RestToRestDuration(path, V({1, 1}), V({3, 3})), 1e-9);
  EXPECT_LT(SpeedNear(dut, path[1], 0.01), 0.2);
}

TEST(TimeParametrizationTest, StraightThroughAndReversedVertices) {
  TimeParams p;
  const Trajectory straight = TimeParametrize({V({0, 0}), V({1, 0}), V({2, 0})}, V({1, 1}), p);
  EXPECT_EQ(straight.stops, 0);
  EXPECT_NEAR(straight.duration(), internal::RestToRestProfile(2.0, 1.0, 3.0).duration(), 5e-3);
  const Trajectory reversed = TimeParametrize({V({0, 0}), V({1, 0}), V({0, 0})}, V({1, 1}), p);
  EXPECT_EQ(reversed.stops, 1);
  EXPECT_NEAR(reversed.duration(), 2 * internal::RestToRestProfile(1.0, 1.0, 3.0).duration(), 1e-9);
}

TEST(TimeParametrizationTest, NearlyStraightVerticesAreBlendedToo) {
  // A 1 mrad turn passed straight would be a velocity step (RRT paths have many).
  TimeParams p;
  p.sample_dt = 0.01;
  const std::vector<Eigen::VectorXd> path = {V({0, 0}), V({1, 0}), V({2, 0.001}), V({3, 0.001})};
  const Trajectory dut = TimeParametrize(path, V({2, 2}), p);
  EXPECT_EQ(dut.stops, 0);
  const Rates rates = PeakRates(dut, V({2, 2}), V({3, 3}));
  EXPECT_LE(rates.acceleration, 1.01);
  EXPECT_LE(Deviation(dut, path), p.max_deviation);
}

TEST(TimeParametrizationTest, SlowJointsLimitTheSpeed) {
  TimeParams p;
  p.max_acceleration = 100.0;
  const Trajectory dut = TimeParametrize({V({0, 0}), V({1, 1})}, V({2.0, 0.5}), p);
  EXPECT_GE(dut.duration(), 1.0 / 0.5);
}

TEST(TimeParametrizationTest, RefusesBadInputNamingTheParameter) {
  auto message = [](const std::vector<Eigen::VectorXd>& path, const Eigen::VectorXd& vmax,
                    const TimeParams& p) {
    try {
      TimeParametrize(path, vmax, p);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::vector<Eigen::VectorXd> line = {V({0}), V({1})};
  EXPECT_EQ(message({}, V({1}), {}), "TimeParametrize: the path is empty");
  EXPECT_EQ(message({V({0, 0})}, V({1}), {}),
            "TimeParametrize: a waypoint's size differs from the joint count");
  EXPECT_EQ(message({V({NAN})}, V({1}), {}), "TimeParametrize: a waypoint is not finite");
  EXPECT_EQ(message(line, V({0}), {}), "TimeParametrize: every velocity limit must be > 0");
  TimeParams p;
  p.velocity_scaling = 0;
  EXPECT_EQ(message(line, V({1}), p), "TimeParametrize: velocity_scaling must be in (0, 1]");
  p = {};
  p.max_acceleration = -1;
  EXPECT_EQ(message(line, V({1}), p), "TimeParametrize: max_acceleration must be > 0");
  p = {};
  p.max_deviation = NAN;
  EXPECT_EQ(message(line, V({1}), p), "TimeParametrize: max_deviation must be >= 0");
  p = {};
  p.joint_accelerations = V({1, 2});
  EXPECT_EQ(message(line, V({1}), p), "TimeParametrize: joint_accelerations must have one limit per joint");
  p.joint_accelerations = V({0});
  EXPECT_EQ(message(line, V({1}), p), "TimeParametrize: every joint acceleration limit must be > 0");
  const Trajectory single = TimeParametrize({V({0.5})}, V({1}), {});
  EXPECT_EQ(single.positions.size(), 1u);
  EXPECT_EQ(single.duration(), 0.0);
}

}  // namespace
}  // namespace sati::planning
