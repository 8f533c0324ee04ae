#include "sati/planning/robot_model.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "test_robot.h"

namespace sati::planning {
namespace {

using testing::RobotPath;

TEST(RobotModelTest, LoadsDualPanda) {
  const RobotModel dut =
      RobotModel::Load(RobotPath("dual_panda.urdf"), RobotPath("dual_panda.srdf"));
  EXPECT_EQ(dut.name(), "dual_panda");
  // 7 arm joints + 1 finger joint per arm (finger joint 2 mimics joint 1).
  EXPECT_EQ(dut.num_variables(), 16);
  const Group* left = dut.FindGroup("left_arm");
  ASSERT_NE(left, nullptr);
  EXPECT_EQ(left->variables.size(), 7u);
  EXPECT_EQ(dut.links()[left->tip_link].name, "left_hand");
  EXPECT_EQ(dut.FindGroup("both_arms")->variables.size(), 14u);
  EXPECT_TRUE(left->moves_link[dut.FindLink("left_panda_hand")]);
  EXPECT_FALSE(left->moves_link[dut.FindLink("right_panda_hand")]);
  EXPECT_FALSE(left->moves_link[dut.FindLink("base_link")]);
  ASSERT_NE(dut.FindNamedState("ready"), nullptr);
}

TEST(RobotModelTest, ForwardKinematicsMatchesTheReadme) {
  const RobotModel dut =
      RobotModel::Load(RobotPath("dual_panda.urdf"), RobotPath("dual_panda.srdf"));
  const Eigen::VectorXd q = dut.DefaultState();
  // README: left_panda_link0 at (0.10, 0.25, 0.82); the ready hands at ~(0.18, +-0.58, 0.99).
  const Eigen::Vector3d base = dut.LinkPose(q, dut.FindLink("left_panda_link0")).translation();
  EXPECT_NEAR((base - Eigen::Vector3d(0.10, 0.25, 0.82)).norm(), 0.0, 1e-9);
  const Eigen::Vector3d hand = dut.LinkPose(q, dut.FindLink("left_hand")).translation();
  EXPECT_NEAR((hand - Eigen::Vector3d(0.18, 0.58, 0.99)).norm(), 0.0, 0.02);
}

TEST(RobotModelTest, StockPandaLoadsWithPybulletMeshes) {
  const RobotModel dut = RobotModel::Load(RobotPath("panda.urdf"), RobotPath("panda.srdf"));
  EXPECT_GE(dut.num_variables(), 8);  // 7 arm joints + the fingers
  ASSERT_NE(dut.FindGroup("panda_arm"), nullptr);
  EXPECT_EQ(dut.FindGroup("panda_arm")->variables.size(), 7u);
  for (const auto& link : dut.links()) {
    for (const auto& g : link.collision) {
      if (g.type == GeometryType::kMesh) EXPECT_TRUE(std::filesystem::exists(g.mesh_path));
    }
  }
}

TEST(RobotModelTest, PybulletDataPandaResolvesPackageUris) {
  const std::string urdf =
      std::string(SATI_SOURCE_DIR) +
      "/.venv/lib/python3.11/site-packages/pybullet_data/franka_panda/panda.urdf";
  if (!std::filesystem::exists(urdf)) GTEST_SKIP() << "pybullet_data is not installed in .venv";
  const RobotModel dut = RobotModel::Load(urdf, RobotPath("panda.srdf"));
  int meshes = 0;
  for (const auto& link : dut.links()) {
    for (const auto& g : link.collision) meshes += std::filesystem::exists(g.mesh_path) ? 1 : 0;
  }
  EXPECT_EQ(meshes, 11);  // link0-7, hand, two fingers: package://meshes/... resolved
  EXPECT_EQ(dut.FindGroup("panda_arm")->variables.size(), 7u);
}

/* A two-link arm whose fingers carry MoveIt-style mimic tags: one on a fixed joint (ignored),
   one on a prismatic joint that follows the fixed one (stays at its offset). */
TEST(RobotModelTest, MimicOfAFixedJointIsAccepted) {
  const auto dir = std::filesystem::temp_directory_path() / "sati_mimic_test";
  std::filesystem::create_directories(dir);
  const auto urdf = (dir / "mimic.urdf").string();
  std::ofstream(urdf) << R"(<robot name="m">
  <link name="base"/><link name="arm"/><link name="f1"/><link name="f2"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="arm"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
  <joint name="finger1" type="fixed"><parent link="arm"/><child link="f1"/>
    <origin xyz="0.1 0 0"/><mimic joint="j1"/></joint>
  <joint name="finger2" type="prismatic"><parent link="arm"/><child link="f2"/>
    <axis xyz="0 1 0"/><limit lower="0" upper="0.04" velocity="1" effort="1"/>
    <mimic joint="finger1" multiplier="1" offset="0.02"/></joint>
</robot>)";
  const RobotModel dut = RobotModel::Load(urdf, "");
  ASSERT_EQ(dut.num_variables(), 1);
  EXPECT_EQ(dut.variables()[0].name, "j1");
  Eigen::VectorXd q(1);
  q << 0.0;
  EXPECT_NEAR(dut.LinkPose(q, dut.FindLink("f2")).translation().y(), 0.02, 1e-12);
  EXPECT_NEAR(dut.LinkPose(q, dut.FindLink("f1")).translation().x(), 0.1, 1e-12);
}

TEST(RobotModelTest, MissingFilesAreNamed) {
  try {
    RobotModel::Load("/nonexistent/robot.urdf", "");
    FAIL();
  } catch (const RobotLoadError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/robot.urdf"), std::string::npos);
  }
  try {
    RobotModel::Load(RobotPath("panda.urdf"), "/nonexistent/robot.srdf");
    FAIL();
  } catch (const RobotLoadError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/robot.srdf"), std::string::npos);
  }
}

TEST(RobotModelTest, SrdfErrorsNameTheElement) {
  EXPECT_THROW(ParseSrdf("<robot><group/></robot>", "x.srdf"), std::runtime_error);
  EXPECT_THROW(ParseSrdf("not xml <", "x.srdf"), std::runtime_error);
  try {
    ParseSrdf("<robot>\n<disable_collisions link1='a'/></robot>", "x.srdf");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("link2"), std::string::npos);
  }
}

TEST(RobotModelTest, ClampAndLimits) {
  const RobotModel dut = RobotModel::Load(RobotPath("panda.urdf"), RobotPath("panda.srdf"));
  Eigen::VectorXd q = Eigen::VectorXd::Constant(dut.num_variables(), 100.0);
  EXPECT_FALSE(dut.WithinLimits(q));
  EXPECT_TRUE(dut.WithinLimits(dut.Clamp(q)));
  q[0] = std::nan("");
  EXPECT_FALSE(dut.WithinLimits(q));
}

}  // namespace
}  // namespace sati::planning
