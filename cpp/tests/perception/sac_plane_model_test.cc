/* CountingPlaneModel against PCL's own perpendicular-plane model: the same inlier count and
   selection for every hypothesis (points on both sides of the threshold, every tail length,
   planes in and out of the cone) and hence the same RANSAC plane and inliers. */
#include <random>

#include <gtest/gtest.h>
#include <pcl/sample_consensus/ransac.h>

#include "sac_plane_model.h"

namespace sati::perception::internal {
namespace {

using Cloud = pcl::PointCloud<pcl::PointXYZ>;
using Reference = pcl::SampleConsensusModelPerpendicularPlane<pcl::PointXYZ>;

/* n points: most within a few thresholds of the plane z = 0.8 - 0.3 y, some anywhere. */
Cloud::Ptr NoisyPlane(std::mt19937& rng, std::size_t n, float noise) {
  Cloud::Ptr cloud(new Cloud);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::normal_distribution<float> e(0.0f, noise);
  for (std::size_t i = 0; i < n; ++i) {
    const float x = u(rng), y = u(rng);
    const float z = i % 5 == 4 ? 1.5f + u(rng) : 0.8f - 0.3f * y + e(rng);
    cloud->push_back(pcl::PointXYZ(x, y, z));
  }
  return cloud;
}

Reference::Ptr Pcl(const Cloud::Ptr& cloud) {
  pcl::Indices all(cloud->size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  return Reference::Ptr(new Reference(cloud, all, false));
}

/* PCL's distances of the selected points (SampleConsensusModel keeps them, protected). */
struct Distances : Reference {
  static const std::vector<double>& Of(const Reference& model) { return model.*(&Distances::error_sqr_dists_); }
};

TEST(SacPlaneModelTest, CountsAndSelectsTheSamePointsAsPcl) {
  std::mt19937 rng(11);
  std::normal_distribution<float> g(0.0f, 1.0f);
  for (std::size_t n : {0u, 1u, 3u, 7u, 8u, 9u, 15u, 17u, 100u, 5003u}) {
    const Cloud::Ptr cloud = NoisyPlane(rng, n, 0.01f);
    CountingPlaneModel dut(cloud);
    const Reference::Ptr reference = Pcl(cloud);
    for (auto* m : {static_cast<Reference*>(&dut), reference.get()}) m->setAxis(Eigen::Vector3f(0, -0.3f, -1).normalized()), m->setEpsAngle(0.6);
    for (int trial = 0; trial < 200; ++trial) {
      Eigen::Vector3f normal(0.02f * g(rng), -0.3f + 0.05f * g(rng), -1.0f + 0.05f * g(rng));
      const bool anywhere = trial % 10 == 9;  // often outside the cone
      if (anywhere) normal = Eigen::Vector3f(g(rng), g(rng), g(rng));
      normal.normalize();
      Eigen::VectorXf c(4);
      c << normal, -normal.dot(Eigen::Vector3f(0, 0, 0.8f + 0.01f * g(rng)));
      for (double threshold : {0.015, 0.01, 0.0031}) {
        EXPECT_EQ(dut.countWithinDistance(c, threshold), reference->countWithinDistance(c, threshold))
            << "n " << n << " trial " << trial << " threshold " << threshold;
        if (anywhere) continue;  // PCL selects only for a valid model (RANSAC's best)
        pcl::Indices got{42}, want;
        dut.selectWithinDistance(c, threshold, got);
        reference->selectWithinDistance(c, threshold, want);
        ASSERT_EQ(got, want) << "n " << n << " trial " << trial << " threshold " << threshold;
        ASSERT_EQ(Distances::Of(dut), Distances::Of(*reference)) << "n " << n << " trial " << trial;
      }
    }
  }
}

TEST(SacPlaneModelTest, HeightsAreEigensFourFloatDotProductBitForBit) {
  /* PCL's loop computes |c . (x, y, z, 1)| with Eigen (a VectorXf times a Vector4f); the count
     sums (a x + c z) + (b y + d). Equal heights to the bit, so equal counts at any threshold. */
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-3.0f, 3.0f);
  for (int trial = 0; trial < 200000; ++trial) {
    Eigen::VectorXf c(4);
    c << u(rng), u(rng), u(rng), u(rng);
    const Eigen::Vector4f p(u(rng), u(rng), u(rng), 1.0f);
    const float want = c.dot(p);
    const float got = (c[0] * p[0] + c[2] * p[2]) + (c[1] * p[1] + c[3]);
    ASSERT_EQ(got, want) << "trial " << trial;
    std::vector<float> x{p[0]}, y{p[1]}, z{p[2]};
    const float plane[4] = {c[0], c[1], c[2], c[3]};
    ASSERT_EQ(CountNearPlane(x, y, z, plane, std::abs(static_cast<double>(want))), 0u);
    ASSERT_EQ(CountNearPlane(x, y, z, plane, std::nextafter(std::abs(static_cast<double>(want)), 1e9)), 1u) << "trial " << trial;
  }
}

TEST(SacPlaneModelTest, PointsAtTheThresholdCountAsPclCountsThem) {
  /* Heights at and one float either side of the threshold: PCL compares |h| < t in double. */
  const float t = static_cast<float>(0.015);
  std::vector<float> x, y, z;
  for (float h : {t, std::nextafter(t, 0.0f), std::nextafter(t, 1.0f), -t, std::nextafter(-t, 0.0f), 0.0f})
    for (int k = 0; k < 9; ++k) x.push_back(0.0f), y.push_back(0.0f), z.push_back(h);
  Cloud::Ptr cloud(new Cloud);
  for (std::size_t i = 0; i < x.size(); ++i) cloud->push_back(pcl::PointXYZ(x[i], y[i], z[i]));
  const float plane[4] = {0.0f, 0.0f, 1.0f, 0.0f};
  Eigen::VectorXf c(4);
  c << 0.0f, 0.0f, 1.0f, 0.0f;
  EXPECT_EQ(CountNearPlane(x, y, z, plane, 0.015), Pcl(cloud)->countWithinDistance(c, 0.015));
  EXPECT_EQ(CountNearPlane(x, y, z, plane, static_cast<double>(t)), Pcl(cloud)->countWithinDistance(c, static_cast<double>(t)));
}

TEST(SacPlaneModelTest, RansacFindsTheSamePlaneAsWithPclsModel) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 5; ++trial) {
    const Cloud::Ptr cloud = NoisyPlane(rng, 5000, 0.004f + 0.004f * trial);
    Eigen::VectorXf got, want;
    pcl::Indices got_inliers, want_inliers;
    auto dut = std::make_shared<CountingPlaneModel>(cloud);
    const Reference::Ptr reference = Pcl(cloud);
    for (auto* m : {static_cast<Reference*>(dut.get()), reference.get()}) m->setAxis(Eigen::Vector3f(0, -0.3f, -1).normalized()), m->setEpsAngle(0.5);
    pcl::RandomSampleConsensus<pcl::PointXYZ> a(dut, 0.015), b(reference, 0.015);
    a.setMaxIterations(200), b.setMaxIterations(200);
    ASSERT_TRUE(a.computeModel());
    ASSERT_TRUE(b.computeModel());
    a.getModelCoefficients(got), b.getModelCoefficients(want);
    a.getInliers(got_inliers), b.getInliers(want_inliers);
    EXPECT_EQ(got, want);
    EXPECT_EQ(got_inliers, want_inliers);
  }
}

}  // namespace
}  // namespace sati::perception::internal
