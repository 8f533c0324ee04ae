#include "sati/planning/collision_checker.h"

#include <gtest/gtest.h>

#include <chrono>
#include <random>

#include "test_robot.h"

namespace sati::planning {
namespace {

using testing::Box;
using testing::Dual;
using testing::Panda;

TEST(CollisionCheckerTest, ReadyStateIsFree) {
  auto& r = Dual();
  EXPECT_FALSE(r.checker->InCollision(r.model->DefaultState()));
  EXPECT_TRUE(r.checker->CollidingPairs(r.model->DefaultState()).empty());
}

TEST(CollisionCheckerTest, BoxAroundTheHandCollides) {
  auto& r = Dual();
  const Eigen::VectorXd q = r.model->DefaultState();
  const Eigen::Vector3d hand = r.model->LinkPose(q, r.model->FindLink("left_hand")).translation();
  Scene scene;
  scene.Upsert(Box("block", hand, Eigen::Vector3d::Constant(0.05)));
  r.checker->SetScene(scene);
  EXPECT_TRUE(r.checker->InCollision(q));
  EXPECT_TRUE(r.checker->InCollision(q, r.model->FindGroup("left_arm")));
  // The right arm does not move the left hand: nothing it can change collides.
  EXPECT_FALSE(r.checker->InCollision(q, r.model->FindGroup("right_arm")));
  const auto pairs = r.checker->CollidingPairs(q);
  ASSERT_FALSE(pairs.empty());
  EXPECT_EQ(pairs[0].second, "object 'block'");
  // Moving the box away by id clears the collision.
  scene.Upsert(Box("block", hand + Eigen::Vector3d(0, 0, 0.5), Eigen::Vector3d::Constant(0.05)));
  r.checker->SetScene(scene);
  EXPECT_FALSE(r.checker->InCollision(q));
  r.checker->SetScene(Scene());
}

TEST(CollisionCheckerTest, ClearanceGrowsBoxesOnlyWhenAskedFor) {
  auto& r = Dual();
  const Eigen::VectorXd q = r.model->DefaultState();
  const Eigen::Vector3d hand = r.model->LinkPose(q, r.model->FindLink("left_hand")).translation();
  Scene scene;
  // A 2 cm cube 25 cm beside the left hand (outwards): free exactly, hit with 25 cm clearance.
  scene.Upsert(Box("cube", hand + Eigen::Vector3d(0, 0.25, 0), Eigen::Vector3d::Constant(0.02)));
  scene.set_padding(0.0);
  r.checker->SetScene(scene);
  EXPECT_FALSE(r.checker->InCollision(q, nullptr, true));
  EXPECT_FALSE(r.checker->HasClearance());
  scene.set_padding(0.25);
  r.checker->SetScene(scene);
  EXPECT_TRUE(r.checker->HasClearance());
  EXPECT_TRUE(r.checker->InCollision(q, nullptr, true));
  EXPECT_FALSE(r.checker->InCollision(q));  // the exact verdict ignores the clearance
  EXPECT_TRUE(r.checker->CollidingPairs(q).empty());
  EXPECT_THROW(scene.set_padding(-1.0), std::invalid_argument);
  EXPECT_THROW(scene.set_padding(std::nan("")), std::invalid_argument);
  r.checker->SetScene(Scene());
}

/* A 2 mm plate crossed by the hand between two checked states: sampled at the endpoints only
   the motion looks free; the certification finds the plate. */
TEST(CollisionCheckerTest, MotionCertificationFindsAThinPlateBetweenStates) {
  auto& r = Panda();
  const Group& arm = *r.model->FindGroup("panda_arm");
  const Eigen::VectorXd q = r.model->DefaultState();
  Eigen::VectorXd a = q, b = q;
  a[arm.variables[0]] -= 0.4;
  b[arm.variables[0]] += 0.4;
  const int hand = r.model->FindLink("panda_hand");
  const Eigen::Vector3d mid = r.model->LinkPose(q, hand) * Eigen::Vector3d(0, 0, 0.03);
  Scene scene;
  scene.set_padding(0.0);
  scene.Upsert(Box("plate", mid, {0.3, 0.002, 0.02}));  // thin in y, across the hand's arc
  r.checker->SetScene(scene);
  ASSERT_TRUE(r.checker->InCollision(q));  // the plate cuts the hand halfway
  ASSERT_FALSE(r.checker->InCollision(a));
  ASSERT_FALSE(r.checker->InCollision(b));
  EXPECT_TRUE(r.checker->MotionCollides(a, b, &arm));
  EXPECT_TRUE(MotionInCollision(*r.checker, arm, q, GroupValues(a, arm), GroupValues(b, arm), 1.0));
  // The same plate 30 cm above the hand's path: certified free.
  scene.Upsert(Box("plate", mid + Eigen::Vector3d(0, 0, 0.3), {0.3, 0.002, 0.02}));
  r.checker->SetScene(scene);
  EXPECT_FALSE(r.checker->MotionCollides(a, b, &arm));
  EXPECT_FALSE(MotionInCollision(*r.checker, arm, q, GroupValues(a, arm), GroupValues(b, arm), 1.0));
  r.checker->SetScene(Scene());
}

/* Self-collision pairs approach only through the joints between them: random straight motions
   of one arm that the certification calls free are free at 400 states along them, and the
   certification does find motions through the robot itself. */
TEST(CollisionCheckerTest, CertifiedArmMotionsAreFreeOfTheRobotItself) {
  auto& r = Dual();
  r.checker->SetScene(Scene());
  const Group& arm = *r.model->FindGroup("left_arm");
  std::mt19937 rng(11);
  const Eigen::VectorXd base = r.model->DefaultState();
  auto random_state = [&] {
    Eigen::VectorXd q = base;
    for (int v : arm.variables) {
      const auto& var = r.model->variables()[v];
      q[v] = std::uniform_real_distribution<double>(var.lower, var.upper)(rng);
    }
    return q;
  };
  int free = 0, colliding = 0, tried = 0;
  while ((free < 20 || colliding < 5) && tried < 5000) {
    ++tried;
    const Eigen::VectorXd a = random_state();
    Eigen::VectorXd b = a;
    // A radian in a random direction: short enough to often stay free, long enough to cross
    // the robot now and then.
    Eigen::VectorXd step = Eigen::VectorXd::Zero(base.size());
    for (int v : arm.variables) step[v] = std::normal_distribution<double>()(rng);
    b = r.model->Clamp(a + step / step.norm());
    if (r.checker->InCollision(a, &arm) || r.checker->InCollision(b, &arm)) continue;
    bool sampled_hit = false;
    for (int k = 1; k < 400 && !sampled_hit; ++k) {
      sampled_hit = r.checker->InCollision(a + (b - a) * (k / 400.0), &arm);
    }
    if (r.checker->MotionCollides(a, b, &arm)) {
      colliding += sampled_hit;
    } else {
      ++free;
      EXPECT_FALSE(sampled_hit) << "certified free, yet a sampled state collides";
    }
  }
  EXPECT_GE(free, 20);
  EXPECT_GE(colliding, 5);
}

TEST(CollisionCheckerTest, AttachedBoxMovesWithTheHand) {
  auto& r = Dual();
  const Eigen::VectorXd q = r.model->DefaultState();
  const int hand = r.model->FindLink("left_hand");
  const Eigen::Vector3d p = r.model->LinkPose(q, hand).translation();
  Scene scene;
  // An obstacle 25 cm in front of the hand (along the tool axis) ...
  const Eigen::Isometry3d tool = r.model->LinkPose(q, hand);
  scene.Upsert(Box("wall", tool * Eigen::Vector3d(0, 0, 0.25), Eigen::Vector3d::Constant(0.1)));
  r.checker->SetScene(scene);
  EXPECT_FALSE(r.checker->InCollision(q));
  // ... is reached by a 30 cm stick held in the hand.
  AttachedBox stick;
  stick.id = "stick";
  stick.link = hand;
  stick.shape.size = Eigen::Vector3d(0.02, 0.02, 0.4);
  stick.shape.pose.translation() = Eigen::Vector3d(0, 0, 0.1);
  stick.touch_links = {r.model->FindLink("left_panda_leftfinger"),
                       r.model->FindLink("left_panda_rightfinger"),
                       r.model->FindLink("left_panda_hand")};
  scene.Attach(stick);
  r.checker->SetScene(scene);
  EXPECT_TRUE(r.checker->InCollision(q, r.model->FindGroup("left_arm")));
  // Detached where it is, it is a world box; removing it clears the collision.
  ASSERT_TRUE(scene.Detach("stick", tool * stick.shape.pose));
  EXPECT_EQ(scene.boxes().count("stick"), 1u);
  EXPECT_TRUE(scene.Remove("stick"));
  EXPECT_FALSE(scene.Remove("stick"));
  r.checker->SetScene(scene);
  EXPECT_FALSE(r.checker->InCollision(q));
  (void)p;
  r.checker->SetScene(Scene());
}

TEST(CollisionCheckerTest, SelfCollisionOfFoldedArm) {
  auto& r = Panda();
  Eigen::VectorXd q = r.model->DefaultState();
  EXPECT_FALSE(r.checker->InCollision(q));
  // Elbow folded fully with the wrist turned back into the base.
  q << 0, 1.2, 0, -3.0, 0, 3.7, 0, 0.02, 0.02;
  EXPECT_TRUE(r.checker->InCollision(r.model->Clamp(q)));
}

TEST(CollisionCheckerTest, ConvexAndMeshAgreeOnRandomStates) {
  auto mesh = testing::MakeRobot("panda", CollisionShape::kMesh, 500);
  auto& convex = Panda();
  Scene scene;
  scene.Upsert(Box("table", {0.5, 0, 0.2}, {0.6, 1.0, 0.05}));
  scene.Upsert(Box("post", {0.4, 0.2, 0.5}, {0.06, 0.06, 0.6}));
  mesh.checker->SetScene(scene);
  convex.checker->SetScene(scene);
  std::mt19937 rng(3);
  int agree = 0, n = 300;
  double t_mesh = 0, t_convex = 0;
  for (int i = 0; i < n; ++i) {
    Eigen::VectorXd q(convex.model->num_variables());
    for (int v = 0; v < q.size(); ++v) {
      const auto& var = convex.model->variables()[v];
      q[v] = std::uniform_real_distribution<double>(var.lower, var.upper)(rng);
    }
    auto t0 = std::chrono::steady_clock::now();
    const bool a = mesh.checker->InCollision(q);
    auto t1 = std::chrono::steady_clock::now();
    const bool b = convex.checker->InCollision(q);
    auto t2 = std::chrono::steady_clock::now();
    t_mesh += std::chrono::duration<double>(t1 - t0).count();
    t_convex += std::chrono::duration<double>(t2 - t1).count();
    agree += a == b;
  }
  // The Panda's collision meshes are convex, so both representations agree.
  EXPECT_GE(agree, n * 97 / 100);
  std::printf("per check: mesh (BVH) %.1f us, convex %.1f us, agreement %d/%d\n", 1e6 * t_mesh / n,
              1e6 * t_convex / n, agree, n);
  convex.checker->SetScene(Scene());
}

}  // namespace
}  // namespace sati::planning
