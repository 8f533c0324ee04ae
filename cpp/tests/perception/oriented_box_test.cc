#include "sati/perception/oriented_box.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <vector>

#include <gtest/gtest.h>

/* The box fit's internal passes, checked against their scalar definitions to the bit. */
#include "../../src/perception/box_passes.h"
#include "../../src/perception/tail_selection.h"

namespace sati::perception {
namespace {

constexpr double kPi = 3.14159265358979323846;

/* Points on the top face and two side faces of a box on the plane z = 0, densest at one
   corner: the uneven sampling a sensor produces. */
pcl::PointCloud<pcl::PointXYZ> BoxSurface(double cx, double cy, double yaw, double sx, double sy, double sz) {
  pcl::PointCloud<pcl::PointXYZ> cloud;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const Eigen::Matrix3d r = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  auto add = [&](const Eigen::Vector3d& local) {
    const Eigen::Vector3d p = r * local + Eigen::Vector3d(cx, cy, 0);
    cloud.push_back(pcl::PointXYZ(float(p.x()), float(p.y()), float(p.z())));
  };
  for (int i = 0; i < 3000; ++i) {
    const double a = std::pow(u01(rng), 2.0), b = u01(rng);  // uneven along x
    add(Eigen::Vector3d((a - 0.5) * sx, (b - 0.5) * sy, sz));
  }
  for (int i = 0; i < 2000; ++i) add(Eigen::Vector3d((u01(rng) - 0.5) * sx, -0.5 * sy, u01(rng) * sz));
  for (int i = 0; i < 2000; ++i) add(Eigen::Vector3d(0.5 * sx, (u01(rng) - 0.5) * sy, u01(rng) * sz));
  return cloud;
}

std::vector<int> All(const pcl::PointCloud<pcl::PointXYZ>& c) {
  std::vector<int> idx(c.size());
  for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = static_cast<int>(i);
  return idx;
}

TEST(OrientedBoxTest, RecoversPoseAndSizeOfUnevenlySampledBox) {
  const auto cloud = BoxSurface(0.3, -0.2, 0.6, 0.2, 0.1, 0.15);
  const OrientedBox dut = FitPseudo2dBox(cloud, All(cloud), Eigen::Vector4d(0, 0, 1, 0), Eigen::Vector3d::UnitX(),
                                         0.005, 0.0, 0.01);
  EXPECT_NEAR(dut.center.x(), 0.3, 2e-3);
  EXPECT_NEAR(dut.center.y(), -0.2, 2e-3);
  EXPECT_NEAR(dut.center.z(), 0.075, 1e-6);  // reaches down to the plane
  EXPECT_NEAR(dut.size.x(), 0.2, 2e-3);
  EXPECT_NEAR(dut.size.y(), 0.1, 2e-3);
  EXPECT_NEAR(dut.size.z(), 0.15, 1e-6);
  EXPECT_NEAR(std::atan2(dut.axes(1, 0), dut.axes(0, 0)), 0.6, 1.0 * kPi / 180);
  EXPECT_NEAR(dut.axes.determinant(), 1.0, 1e-9);
  EXPECT_TRUE(dut.axes.col(2).isApprox(Eigen::Vector3d::UnitZ()));
}

TEST(OrientedBoxTest, PlainPcaIsTiltedByUnevenSampling) {
  /* Why the grid exists: the plain PCA of the same points is several degrees off. */
  const auto cloud = BoxSurface(0.0, 0.0, 0.6, 0.2, 0.1, 0.15);
  const OrientedBox plain = FitPseudo2dBox(cloud, All(cloud), Eigen::Vector4d(0, 0, 1, 0), Eigen::Vector3d::UnitX());
  EXPECT_GT(std::abs(std::atan2(plain.axes(1, 0), plain.axes(0, 0)) - 0.6), 2.0 * kPi / 180);
}

TEST(OrientedBoxTest, SignConventionFollowsReferenceAxis) {
  /* Yaw 2.8 rad and -0.34 rad describe the same box; x must point along +reference. */
  for (double yaw : {2.8, -0.34}) {
    const auto cloud = BoxSurface(0.0, 0.0, yaw, 0.2, 0.1, 0.1);
    const OrientedBox dut = FitPseudo2dBox(cloud, All(cloud), Eigen::Vector4d(0, 0, 1, 0), Eigen::Vector3d::UnitX(),
                                           0.005);
    EXPECT_GT(dut.axes.col(0).x(), 0.0);
    EXPECT_NEAR(std::atan2(dut.axes(1, 0), dut.axes(0, 0)), -0.34, 1.5 * kPi / 180);
    const Eigen::Quaterniond q = dut.orientation();
    EXPECT_NEAR(q.norm(), 1.0, 1e-12);
  }
}

TEST(OrientedBoxTest, TiltedPlaneGivesNormalAsZAxis) {
  /* The same box on a plane tilted 30 degrees about x, offset 0.5 m from the origin. */
  const auto flat = BoxSurface(0.0, 0.0, 0.3, 0.2, 0.1, 0.1);
  const Eigen::Isometry3d pose = Eigen::Translation3d(0, 0, 0.5) * Eigen::AngleAxisd(kPi / 6, Eigen::Vector3d::UnitX());
  pcl::PointCloud<pcl::PointXYZ> cloud;
  for (const auto& p : flat.points) {
    const Eigen::Vector3d q = pose * p.getVector3fMap().cast<double>();
    cloud.push_back(pcl::PointXYZ(float(q.x()), float(q.y()), float(q.z())));
  }
  const Eigen::Vector3d n = pose.linear() * Eigen::Vector3d::UnitZ();
  const Eigen::Vector4d plane(n.x(), n.y(), n.z(), -n.dot(pose.translation()));
  const OrientedBox dut = FitPseudo2dBox(cloud, All(cloud), plane, Eigen::Vector3d::UnitX(), 0.005, 0.0, 0.01);
  EXPECT_TRUE(dut.axes.col(2).isApprox(n, 1e-9));
  EXPECT_LE((dut.center - pose * Eigen::Vector3d(0, 0, 0.05)).norm(), 3e-3);
  EXPECT_NEAR(dut.size.z(), 0.1, 1e-5);
}

TEST(OrientedBoxTest, RefusesDegenerateInput) {
  pcl::PointCloud<pcl::PointXYZ> cloud;
  cloud.push_back(pcl::PointXYZ(0, 0, 0));
  cloud.push_back(pcl::PointXYZ(1, 0, 0));
  try {
    FitPseudo2dBox(cloud, {0, 1}, Eigen::Vector4d(0, 0, 1, 0), Eigen::Vector3d::UnitX());
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("at least 3 points"), std::string::npos);
  }
  cloud.push_back(pcl::PointXYZ(0, 1, 0));
  EXPECT_THROW(FitPseudo2dBox(cloud, {0, 1, 2}, Eigen::Vector4d(0, 0, 1, 0), Eigen::Vector3d::UnitZ()),
               std::invalid_argument);
}

/* The order statistic of rank k (0 = minimum) of values. */
double ExactQuantileRank(std::vector<double> values, std::size_t k) {
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
  return values[k];
}

/* The q-quantile (0 = minimum) of values as the box defines it: the order statistic of rank
   round(q (n - 1)). */
double ExactQuantile(const std::vector<double>& values, double q) {
  return ExactQuantileRank(values, static_cast<std::size_t>(std::lround(q * static_cast<double>(values.size() - 1))));
}

TEST(OrientedBoxTest, TrimmedExtentsAreTheExactQuantilesOfTheCoordinates) {
  /* M and N are the q- and (1 - q)-quantiles of the points' coordinates along the box's own
     axes (the top: of the heights), whatever the order of the points: sorted along x, reversed,
     shuffled, or with the extremes first. Neighbouring order statistics are ~1e-5 m apart, so a
     wrong rank shows. */
  const auto cloud = BoxSurface(0.1, 0.2, 0.4, 0.3, 0.12, 0.2);
  std::vector<int> sorted = All(cloud);
  std::sort(sorted.begin(), sorted.end(), [&](int a, int b) { return cloud[a].x < cloud[b].x; });
  std::vector<int> reversed(sorted.rbegin(), sorted.rend()), shuffled = sorted, extremes_first;
  std::shuffle(shuffled.begin(), shuffled.end(), std::mt19937(5));
  for (std::size_t i = 0; i < sorted.size() / 2; ++i) extremes_first.push_back(sorted[i]), extremes_first.push_back(sorted[sorted.size() - 1 - i]);
  for (const double q : {0.0, 0.01, 0.05, 0.3}) {
    for (const auto& order : {sorted, reversed, shuffled, extremes_first}) {
      const OrientedBox dut = FitPseudo2dBox(cloud, order, Eigen::Vector4d(0, 0, 1, 0), Eigen::Vector3d::UnitX(), 0.005, q, 0.01);
      for (int axis = 0; axis < 3; ++axis) {
        std::vector<double> coords;
        for (const auto& p : cloud.points) coords.push_back(p.getVector3fMap().cast<double>().dot(dut.axes.col(axis)));
        const double centre = dut.center.dot(dut.axes.col(axis)), half = dut.size[axis] / 2;
        if (axis < 2) EXPECT_NEAR(centre - half, ExactQuantile(coords, q), 1e-9) << "q " << q << " axis " << axis;
        EXPECT_NEAR(centre + half, ExactQuantile(coords, 1.0 - q), 1e-9) << "q " << q << " axis " << axis;
      }
    }
  }
}

TEST(OrientedBoxTest, TailSelectionGivesTheOrderStatisticsOfEveryValue) {
  /* Against nth_element over all values, to the bit: good samples, a sample of the smallest
     values only (its cuts keep too little: Finish refuses and the open pass selects over all),
     ties, and the upper rank alone. */
  std::mt19937 rng(11);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (const std::size_t n : {std::size_t{70}, std::size_t{1000}, std::size_t{40000}}) {
    std::vector<double> values(n);
    for (double& x : values) x = normal(rng);
    for (int kind = 0; kind < 3; ++kind) {
      if (kind == 2)
        for (double& x : values) x = std::round(x * 2) / 2;  // heavy ties
      std::vector<double> sample;
      for (std::size_t i = 0; i < n; i += 37) sample.push_back(values[i]);
      if (kind == 1) {  // misleading: the smallest and largest values only
        std::vector<double> sorted = values;
        std::sort(sorted.begin(), sorted.end());
        sample.assign(sorted.begin(), sorted.begin() + 30);
        sample.insert(sample.end(), sorted.end() - 30, sorted.end());
      }
      for (const double q : {0.0, 0.01, 0.2}) {
        const auto lo = static_cast<std::size_t>(std::lround(q * (n - 1))), hi = static_cast<std::size_t>(std::lround((1 - q) * (n - 1)));
        internal::TailSelection dut;
        std::vector<double> plan_sample = sample;
        dut.Plan(n, lo, hi, plan_sample);
        for (double x : values) dut.Add(x);
        double low = std::numeric_limits<double>::quiet_NaN(), high = low;
        const bool short_tail = !dut.Finish(&low, &high);
        if (kind == 1 && q > 0 && n == 40000) EXPECT_TRUE(short_tail) << "the misleading sample's cut keeps too few";
        if (short_tail) {
          EXPECT_EQ(kind, 1) << "only the misleading sample may fall short (n " << n << ", q " << q << ")";
          dut.Open();
          for (double x : values) dut.Add(x);
          ASSERT_TRUE(dut.Finish(&low, &high));
        }
        EXPECT_EQ(low, ExactQuantile(values, q)) << "n " << n << " kind " << kind << " q " << q;
        EXPECT_EQ(high, ExactQuantile(values, 1 - q)) << "n " << n << " kind " << kind << " q " << q;
        internal::TailSelection upper;
        plan_sample = sample;
        upper.Plan(n, internal::TailSelection::kNone, hi, plan_sample);
        for (double x : values) upper.Add(x);
        double unused = 0.0, top = 0.0;
        if (!upper.Finish(&unused, &top)) {
          upper.Open();
          for (double x : values) upper.Add(x);
          ASSERT_TRUE(upper.Finish(&unused, &top));
        }
        EXPECT_EQ(top, ExactQuantile(values, 1 - q));
      }
    }
  }
}

TEST(OrientedBoxTest, SelectRankGivesEveryOrderStatistic) {
  /* Every rank of orders that trouble a quickselect (sorted, reversed, all equal, two values,
     an organ pipe) and of random values, against a sorted copy, to the bit. */
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  for (const std::size_t n : {std::size_t{1}, std::size_t{33}, std::size_t{100}, std::size_t{1001}}) {
    std::vector<std::vector<double>> inputs(6, std::vector<double>(n));
    for (std::size_t i = 0; i < n; ++i) {
      inputs[0][i] = static_cast<double>(i), inputs[1][i] = -static_cast<double>(i), inputs[2][i] = 0.25;
      inputs[3][i] = static_cast<double>(i % 2), inputs[4][i] = static_cast<double>(std::min(i, n - 1 - i));
      inputs[5][i] = u01(rng);
    }
    for (const auto& values : inputs) {
      std::vector<double> sorted = values;
      std::sort(sorted.begin(), sorted.end());
      for (std::size_t k = 0; k < n; ++k) {
        std::vector<double> a = values, tmp(n);
        ASSERT_EQ(internal::SelectRank(a.data(), n, k, tmp.data()), sorted[k]) << "n " << n << " k " << k;
      }
    }
  }
}

/* Project, MarkCells and FeedExtents on cloud[indices] against their scalar definitions, to
   the bit (the path is the caller's BoxSimdLimit). */
void ExpectPassesGiveTheDefinitionsBits(const PointView& cloud, const std::vector<int>& indices, double cell) {
  const Eigen::Vector3d n = Eigen::Vector3d(0.1, -0.2, 1.0).normalized();
  const Eigen::Vector3d u = (Eigen::Vector3d::UnitX() - n.x() * n).normalized(), v = n.cross(u);
  const internal::PlaneFrame frame{u, v, n, 0.013};
  const std::size_t count = indices.size();
  std::vector<double> pu(count), pv(count), ph(count);
  internal::Projection dut{pu.data(), pv.data(), ph.data()};
  internal::Project(cloud, indices, frame, 0.01, dut);
  std::size_t raised = 0;
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e300), hi = -lo;
  for (std::size_t k = 0; k < count; ++k) {
    const Eigen::Vector3d p = cloud[indices[k]].cast<double>();
    ASSERT_EQ(pu[k], p.dot(u)) << k;
    ASSERT_EQ(pv[k], p.dot(v)) << k;
    ASSERT_EQ(ph[k], n.dot(p) + 0.013) << k;
    if (ph[k] >= 0.01) ++raised, lo = lo.cwiseMin(Eigen::Vector2d(pu[k], pv[k])), hi = hi.cwiseMax(Eigen::Vector2d(pu[k], pv[k]));
  }
  EXPECT_EQ(dut.raised_count, raised);
  EXPECT_EQ(dut.raised_lo, lo);
  EXPECT_EQ(dut.raised_hi, hi);

  const Eigen::Vector2d origin(std::floor(lo.x() / cell) * cell, std::floor(lo.y() / cell) * cell);
  const auto nx = static_cast<std::size_t>((hi.x() - origin.x()) / cell) + 1;
  const auto ny = static_cast<std::size_t>((hi.y() - origin.y()) / cell) + 1;
  std::vector<std::uint8_t> grid(nx * ny + 1, 0), expected(nx * ny + 1, 0);
  internal::MarkCells(dut, count, 0.01, internal::CellGrid{origin, cell, nx, ny, grid.data()});
  for (std::size_t k = 0; k < count; ++k)
    if (ph[k] >= 0.01)
      expected[std::min(nx - 1, static_cast<std::size_t>((pu[k] - origin.x()) / cell)) * ny +
               std::min(ny - 1, static_cast<std::size_t>((pv[k] - origin.y()) / cell))] = 1;
  grid.back() = expected.back() = 0;  // the spare byte
  EXPECT_EQ(grid, expected);

  const Eigen::Vector2d major = Eigen::Vector2d(0.8, 0.6), minor(-major.y(), major.x());
  std::vector<double> a, b;
  for (std::size_t k = 0; k < count; ++k) {
    a.push_back(Eigen::Vector2d(pu[k], pv[k]).dot(major)), b.push_back(Eigen::Vector2d(pu[k], pv[k]).dot(minor));
  }
  const std::size_t lo_rank = 40, hi_rank = count - 41;
  /* Open cuts (every value kept), then cuts from a sample: the tails hold exactly the values
     at or beyond their cuts. */
  for (const bool sampled : {false, true}) {
    internal::ExtentSelections s;
    std::vector<double> sample_a, sample_b, sample_h;
    for (std::size_t k = 0; sampled && k < count; k += 7) sample_a.push_back(a[k]), sample_b.push_back(b[k]), sample_h.push_back(ph[k]);
    s.along_major.Plan(count, lo_rank, hi_rank, sample_a), s.along_minor.Plan(count, lo_rank, hi_rank, sample_b);
    s.up.Plan(count, internal::TailSelection::kNone, hi_rank, sample_h);
    internal::FeedExtents(dut, count, major, minor, s);
    const auto expect_tail = [](const internal::Tail& tail, const std::vector<double>& values, bool low) {
      std::vector<double> kept(tail.buf, tail.buf + tail.kept), beyond;
      for (double x : values)
        if (low ? x <= tail.cut : x >= tail.cut) beyond.push_back(x);
      std::sort(kept.begin(), kept.end()), std::sort(beyond.begin(), beyond.end());
      EXPECT_EQ(kept, beyond) << "cut " << tail.cut;
    };
    expect_tail(s.along_major.low(), a, true), expect_tail(s.along_major.high(), a, false);
    expect_tail(s.along_minor.low(), b, true), expect_tail(s.along_minor.high(), b, false);
    expect_tail(s.up.high(), ph, false);
    if (sampled) EXPECT_LT(s.along_major.low().kept, count / 2) << "the sample's cut keeps a tail only";
    double a_lo, a_hi, b_lo, b_hi, unused, h_hi;
    ASSERT_TRUE(s.along_major.Finish(&a_lo, &a_hi) && s.along_minor.Finish(&b_lo, &b_hi) && s.up.Finish(&unused, &h_hi));
    EXPECT_EQ(a_lo, ExactQuantileRank(a, lo_rank));
    EXPECT_EQ(a_hi, ExactQuantileRank(a, hi_rank));
    EXPECT_EQ(b_lo, ExactQuantileRank(b, lo_rank));
    EXPECT_EQ(b_hi, ExactQuantileRank(b, hi_rank));
    EXPECT_EQ(h_hi, ExactQuantileRank(ph, hi_rank));
  }
}

TEST(OrientedBoxTest, VectorPassesGiveTheScalarDefinitionsBits) {
  /* Each path the CPU has (eight points at a time with AVX-512, four with AVX2, one) against
     the scalar definitions, to the bit: Eigen's dot products, the cell by division (points
     exactly on and within 1e-12 of cell borders included), and every value beyond the cuts;
     on a PCL cloud in shuffled order, and on the wire format's packed triples with indices in
     runs, as a cluster's are, and a count that is no multiple of 8. */
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  pcl::PointCloud<pcl::PointXYZ> cloud;
  const double cell = 0.005;
  for (int i = 0; i < 4003; ++i) {
    double x = -0.2 + 0.4 * u01(rng), y = -0.1 + 0.3 * u01(rng);
    if (i % 3 == 0) x = std::round(x / cell) * cell;             // on a border
    if (i % 5 == 0) y = std::round(y / cell) * cell + 1e-12;      // just past one
    cloud.push_back(pcl::PointXYZ(float(x), float(y), float(0.3 * u01(rng) - 0.05)));
  }
  std::vector<int> shuffled(cloud.size()), runs;
  std::iota(shuffled.begin(), shuffled.end(), 0);
  std::shuffle(shuffled.begin(), shuffled.end(), rng);
  for (int i = 0; i < static_cast<int>(cloud.size()); ++i)
    if ((i / 37) % 3 != 1 || i % 11 == 0) runs.push_back(i);  // runs of 37, gaps with lone points
  std::vector<float> packed;
  for (const auto& p : cloud.points) packed.insert(packed.end(), {p.x, p.y, p.z});
  const PointView triples(packed.data(), 12, static_cast<std::uint32_t>(cloud.size()), 1);
  const internal::BoxSimd widest = internal::BoxSimdLimit();
  for (const auto simd : {internal::BoxSimd::kScalar, internal::BoxSimd::kAvx2, internal::BoxSimd::kAvx512}) {
    internal::BoxSimdLimit() = simd;
    if (!internal::BoxUses(simd)) continue;  // not on this CPU
    SCOPED_TRACE(static_cast<int>(simd));
    ExpectPassesGiveTheDefinitionsBits(cloud, shuffled, cell);
    ExpectPassesGiveTheDefinitionsBits(triples, runs, cell);
  }
  internal::BoxSimdLimit() = widest;
}

}  // namespace
}  // namespace sati::perception
