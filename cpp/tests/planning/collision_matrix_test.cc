#include "sati/planning/collision_matrix.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "test_robot.h"

namespace sati::planning {
namespace {

namespace fs = std::filesystem;

TEST(CollisionMatrixTest, DisablesAdjacentNeverAndKeepsArmsAgainstEachOther) {
  auto& r = testing::Dual();
  const AllowedCollisions& dut = r.checker->allowed_collisions();
  const RobotModel& m = *r.model;
  auto disabled = [&](const char* a, const char* b) {
    return dut.disabled(m.FindLink(a), m.FindLink(b));
  };
  EXPECT_TRUE(disabled("left_panda_link1", "left_panda_link2"));
  EXPECT_TRUE(disabled("left_panda_link7", "left_panda_hand"));  // through geometry-less link8
  EXPECT_TRUE(disabled("left_panda_link0", "base_link"));
  // The two hands can meet in the middle: that pair must stay checked.
  EXPECT_FALSE(disabled("left_panda_hand", "right_panda_hand"));
  EXPECT_FALSE(disabled("left_panda_link7", "base_link"));
  // Rare in random samples, but the hands meet over the table: MoveIt would disable these.
  EXPECT_FALSE(disabled("left_panda_link7", "right_panda_leftfinger"));
  EXPECT_FALSE(disabled("left_panda_leftfinger", "right_panda_rightfinger"));
  EXPECT_GT(dut.Count("Never"), 0);
  EXPECT_GT(dut.Count("Adjacent"), 0);
}

TEST(CollisionMatrixTest, CachesNextToTheUrdfAndFallsBack) {
  const fs::path dir = fs::path(::testing::TempDir()) / "sati_acm_cache";
  fs::remove_all(dir);
  fs::create_directories(dir);
  fs::copy_file(testing::RobotPath("panda.urdf"), dir / "panda.urdf");
  fs::copy_file(testing::RobotPath("panda.srdf"), dir / "panda.srdf");
  fs::create_directory_symlink(testing::RobotPath("meshes"), dir / "meshes");
  auto model = std::make_shared<RobotModel>(
      RobotModel::Load((dir / "panda.urdf").string(), (dir / "panda.srdf").string()));
  CollisionChecker checker(model, {});
  CollisionMatrixParams params;
  params.samples = 300;
  const fs::path fallback = fs::path(::testing::TempDir()) / "sati_acm_fallback";
  fs::remove_all(fallback);
  params.fallback_cache_dir = fallback.string();
  const auto first =
      ComputeCollisionMatrix(*model, checker, (dir / "panda.srdf").string(), {}, params);
  EXPECT_EQ(first.source, "computed");
  EXPECT_EQ(fs::path(first.cache_path).parent_path(), dir);
  const auto second =
      ComputeCollisionMatrix(*model, checker, (dir / "panda.srdf").string(), {}, params);
  EXPECT_EQ(second.source, "cache");
  EXPECT_EQ(second.allowed.pairs().size(), first.allowed.pairs().size());
  // Another sample count is another key.
  params.samples = 301;
  EXPECT_EQ(
      ComputeCollisionMatrix(*model, checker, (dir / "panda.srdf").string(), {}, params).source,
      "computed");
  // A read-only URDF folder: the fallback folder takes the cache.
  fs::permissions(dir, fs::perms::owner_write | fs::perms::group_write | fs::perms::others_write,
                  fs::perm_options::remove);
  params.samples = 302;
  const auto third =
      ComputeCollisionMatrix(*model, checker, (dir / "panda.srdf").string(), {}, params);
  fs::permissions(dir, fs::perms::owner_write, fs::perm_options::add);
  if (::geteuid() != 0) {  // root writes anyway
    EXPECT_EQ(fs::path(third.cache_path).parent_path(), fallback);
  }
  fs::remove_all(dir);
  fs::remove_all(fallback);
}

}  // namespace
}  // namespace sati::planning
