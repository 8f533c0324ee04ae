#include "sati/perception/plane_choice.h"

#include <cmath>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

namespace sati::perception {
namespace {

UpPrior Up(double max_angle_deg) {
  UpPrior prior;
  prior.up = -Eigen::Vector3d::UnitY();
  prior.max_angle = max_angle_deg * M_PI / 180.0;
  prior.source = "optical_convention";
  return prior;
}

PlaneCandidate Plane(const Eigen::Vector3d& normal, double d, int support) {
  PlaneCandidate c;
  c.coefficients << normal.normalized(), d;
  c.support = support;
  c.centroid = -d * normal.normalized();  // the plane's point nearest the sensor
  return c;
}

TEST(PlaneChoiceTest, LargerWallLosesToTheTable) {
  /* A camera pitched down 50 deg: the table 50 deg from -y; a wall ahead (its seen side faces
     the camera, 90 + 50 deg from -y; the other side, 40 deg, is never seen) with three times
     the table's points, given with either sign. */
  const double pitch = 50.0 * M_PI / 180.0;
  const Eigen::Vector3d wall(0, std::sin(pitch), -std::cos(pitch));
  const std::vector<PlaneCandidate> candidates = {
      Plane(-wall, -2.0, 30000), Plane(Eigen::Vector3d(0, -std::cos(pitch), -std::sin(pitch)), 1.0, 10000),
      Plane(wall, 2.0, 30000)};
  const PlaneChoice dut = ChooseSupportPlane(candidates, Up(70), 50000, 100, 1.0, SegmentParams{});
  ASSERT_EQ(dut.index, 1) << dut.message;
  EXPECT_NEAR(dut.angle_to_up, pitch, 1e-9);
  EXPECT_DOUBLE_EQ(dut.confidence, 1.0);  // the wall never qualified
  EXPECT_GT(dut.coefficients.head<3>().dot(-Eigen::Vector3d::UnitY()), 0.0);
}

TEST(PlaneChoiceTest, FloorQualifiesWithEitherSignButCeilingNever) {
  /* y = 0.5 is 0.5 m below the camera: seen from above. */
  const PlaneChoice floor = ChooseSupportPlane({Plane(Eigen::Vector3d(0, 1, 0), -0.5, 1000)}, Up(45), 2000, 10, 1.0, SegmentParams{});
  ASSERT_EQ(floor.index, 0);
  EXPECT_TRUE(floor.coefficients.isApprox(Eigen::Vector4d(0, -1, 0, 0.5)));
  /* y = -0.5 is above the camera: seen from below, whatever the sign it is given with. */
  for (double sign : {1.0, -1.0}) {
    const PlaneChoice ceiling =
        ChooseSupportPlane({Plane(sign * Eigen::Vector3d(0, 1, 0), sign * 0.5, 1000)}, Up(45), 2000, 10, 1.0, SegmentParams{});
    EXPECT_EQ(ceiling.index, -1);
    EXPECT_NE(ceiling.message.find("at 180 deg from up"), std::string::npos) << ceiling.message;
  }
}

TEST(PlaneChoiceTest, ConfidenceDropsWhenTwoPlanesAreAlike) {
  /* Two level surfaces 20 cm apart (a bench beside a table): neither is furniture over the
     other, the score decides. */
  const std::vector<PlaneCandidate> candidates = {Plane(Eigen::Vector3d(0, -1, 0), 1.0, 10000),
                                                  Plane(Eigen::Vector3d(0, -1, 0), 0.8, 9000)};
  const PlaneChoice dut = ChooseSupportPlane(candidates, Up(45), 40000, 10, 1.0, SegmentParams{});
  ASSERT_EQ(dut.index, 0);
  EXPECT_NEAR(dut.confidence, 0.1, 1e-9);
}

TEST(PlaneChoiceTest, BareTableAboveALargerFloorWins) {
  /* The floor 1.5 m below the camera with five times the points of a bare table 0.72 m above
     it (its centroid beside the floor's, not over it), tilted 5 deg from it by noise: the table
     is higher above the floor than any object is tall, so it is the work surface. A third,
     smaller floor piece does not change that; without the table the floor wins. */
  const Eigen::Vector3d up(0, -1, 0);
  PlaneCandidate table = Plane(Eigen::AngleAxisd(0.087, Eigen::Vector3d::UnitZ()) * up, 0.78, 6000);
  table.centroid = Eigen::Vector3d(0.3, 0.78, 1.2);
  const std::vector<PlaneCandidate> candidates = {Plane(up, 1.5, 30000), table, Plane(up, 1.52, 4000)};
  const PlaneChoice dut = ChooseSupportPlane(candidates, Up(45), 60000, 10, 1.0, SegmentParams{});
  ASSERT_EQ(dut.index, 1) << dut.message;
  EXPECT_DOUBLE_EQ(dut.confidence, 1.0);  // no other plane at the table's level
  const PlaneChoice floor = ChooseSupportPlane({candidates[0], candidates[2]}, Up(45), 60000, 10, 1.0, SegmentParams{});
  EXPECT_EQ(floor.index, 0);
}

TEST(PlaneChoiceTest, BoxTopOverTheFloorIsNotATable) {
  /* A crate's top 30 cm above the floor, i.e. inside the floor's object band, with more points
     than the floor (a crop): no level above the floor, the score decides between them, and
     the points standing on the floor (the crate's sides) count for the floor. A plane that
     is not parallel (a 30 deg ramp) is not above the floor either. */
  const Eigen::Vector3d up(0, -1, 0);
  PlaneCandidate floor = Plane(up, 1.2, 9000);
  floor.above = 5000;
  const PlaneCandidate crate = Plane(up, 0.9, 10000);
  const PlaneCandidate ramp = Plane(Eigen::AngleAxisd(0.52, Eigen::Vector3d::UnitX()) * up, 0.2, 3000);
  const PlaneChoice dut = ChooseSupportPlane({floor, crate, ramp}, Up(45), 30000, 10, 1.0, SegmentParams{});
  EXPECT_EQ(dut.index, 0) << dut.message;
  EXPECT_LT(dut.confidence, 0.5);  // the crate and the ramp share the floor's level
}

TEST(PlaneChoiceTest, LowTableCarryingObjectsWinsOverTheFloor) {
  /* Tables 30, 40 and 45 cm above a floor with five times their points, the floor's band full
     of the table (it stands in the floor's object band): a raised plane that carries objects
     (a mug's points over its outline) is the work surface; the same table carrying nothing is
     a crate top and the floor wins; 5 cm above the floor (a tray) is the floor's level even
     when it carries objects. Counts on a 4x decimated cloud: a 300-point object is 19. */
  const Eigen::Vector3d up(0, -1, 0);
  PlaneCandidate floor = Plane(up, 1.5, 30000);
  floor.above = 9000;
  for (double rise : {0.30, 0.40, 0.45}) {
    PlaneCandidate table = Plane(up, 1.5 - rise, 6000);
    table.carried = 40;
    const PlaneChoice dut = ChooseSupportPlane({floor, table}, Up(45), 60000, 10, 1.0 / 16, SegmentParams{});
    EXPECT_EQ(dut.index, 1) << rise << ": " << dut.message;
    EXPECT_DOUBLE_EQ(dut.confidence, 1.0);
    EXPECT_EQ(RaisedCandidates({floor, table}, Up(45), 60000, 10, SegmentParams{}), std::vector<int>{1});
    table.carried = 5;  // veils, noise: less than the smallest object
    EXPECT_EQ(ChooseSupportPlane({floor, table}, Up(45), 60000, 10, 1.0 / 16, SegmentParams{}).index, 0) << rise;
  }
  PlaneCandidate tray = Plane(up, 1.45, 6000);
  tray.carried = 400;
  EXPECT_TRUE(RaisedCandidates({floor, tray}, Up(45), 60000, 10, SegmentParams{}).empty());
  EXPECT_EQ(ChooseSupportPlane({floor, tray}, Up(45), 60000, 10, 1.0 / 16, SegmentParams{}).index, 0);
}

TEST(PlaneChoiceTest, CountPointsOverCountsOnlyTheBandOverTheOutline) {
  /* A 1 x 1 m square plane y = 1 (up -y) and points at heights 0.01 (below the band), 0.1
     (inside, and one outside the outline) and 0.6 (above the band) and a NaN. */
  const Eigen::Vector4d plane(0, -1, 0, 1);
  const std::vector<Eigen::Vector3d> hull = {{-0.5, 1, -0.5}, {-0.5, 1, 0.5}, {0.5, 1, 0.5}, {0.5, 1, -0.5}};
  pcl::PointCloud<pcl::PointXYZ> cloud;
  cloud.push_back(pcl::PointXYZ(0.0f, 0.99f, 0.0f));
  cloud.push_back(pcl::PointXYZ(0.1f, 0.9f, 0.1f));
  cloud.push_back(pcl::PointXYZ(-0.4f, 0.9f, 0.3f));
  cloud.push_back(pcl::PointXYZ(0.9f, 0.9f, 0.0f));
  cloud.push_back(pcl::PointXYZ(0.0f, 0.4f, 0.0f));
  cloud.push_back(pcl::PointXYZ(NAN, NAN, NAN));
  /* Either winding: the outline follows the plane's up side. */
  std::vector<Eigen::Vector3d> other(hull.rbegin(), hull.rend());
  const int a = CountPointsOver(cloud, plane, hull, SegmentParams{});
  const int b = CountPointsOver(cloud, plane, other, SegmentParams{});
  EXPECT_EQ(a, 2);
  EXPECT_EQ(b, 2);
  EXPECT_EQ(CountPointsOver(cloud, plane, {}, SegmentParams{}), 0);
}

TEST(PlaneChoiceTest, NoneQualifiesSaysWhy) {
  const std::vector<PlaneCandidate> candidates = {Plane(Eigen::Vector3d(-1, 0, 0), 1.0, 30000),
                                                  Plane(Eigen::Vector3d(0, -1, 0), 1.0, 100)};
  const PlaneChoice dut = ChooseSupportPlane(candidates, Up(45), 40000, 10, 1.0, SegmentParams{});
  EXPECT_EQ(dut.index, -1);
  EXPECT_EQ(dut.message,
            "no upward-facing plane larger than 5 % of the valid points (2000 points) within 45 deg of up "
            "(optical_convention); the largest of 2 planes has 30000 points at 90 deg from up");
  const PlaneChoice empty = ChooseSupportPlane({}, Up(45), 40000, 10, 1.0, SegmentParams{});
  EXPECT_EQ(empty.index, -1);
  EXPECT_NE(empty.message.find("no planar region was found"), std::string::npos);
}

}  // namespace
}  // namespace sati::perception
