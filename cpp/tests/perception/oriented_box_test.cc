#include "sati/perception/oriented_box.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace sati::perception
