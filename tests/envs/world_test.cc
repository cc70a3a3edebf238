#include "envs/world.h"

#include <cmath>

#include "base/rng.h"
#include "gtest/gtest.h"

namespace rmarl::envs {
namespace {

// The reference formula, without the shortcut Softplus takes for tiny exp values.
double ReferenceSoftplus(double v) {
  if (v == 0.0) return std::log(2.0);
  if (v < 0.0) return std::log1p(std::exp(v));
  return v + std::log1p(std::exp(-v));
}

TEST(SoftplusTest, EqualsTheReferenceFormulaBitForBitOverTheContactRange) {
  // Contact arguments are -(gap)/0.001: dense over [-800, 50], plus random points.
  for (double v = -800.0; v <= 50.0; v += 1.0 / 64) {
    ASSERT_EQ(Softplus(v), ReferenceSoftplus(v)) << v;
  }
  Rng rng(11);
  for (int i = 0; i < 2'000'000; ++i) {
    const double v = rng.Uniform(-760.0, 60.0);
    ASSERT_EQ(Softplus(v), ReferenceSoftplus(v)) << v;
  }
  EXPECT_EQ(Softplus(0.0), std::log(2.0));
  EXPECT_EQ(Softplus(-800.0), 0.0);  // exp underflows: the force vanishes exactly.
  EXPECT_GT(Softplus(-700.0), 0.0);  // ...but not before.
}

World TwoDiscs(double size, bool second_movable) {
  EntitySpec disc;
  disc.size = size;
  disc.movable = true;
  EntitySpec other = disc;
  other.movable = second_movable;
  return World({disc}, {other});
}

TEST(WorldTest, ActionForceIntegratesWithDampingSemiImplicitly) {
  World w({EntitySpec{0.05, 1.0, true, false, std::nullopt, 5.0}}, {});
  w.vel[0] = Vec2(1.0, 0.0);
  w.action_u[0] = Vec2(0.0, 5.0);
  w.Step();
  EXPECT_EQ(w.vel[0].x(), 1.0 * 0.75);
  EXPECT_EQ(w.vel[0].y(), 5.0 * 0.1);
  EXPECT_EQ(w.pos[0].x(), 0.75 * 0.1);  // Uses the new velocity.
  EXPECT_EQ(w.pos[0].y(), 0.5 * 0.1);
}

TEST(WorldTest, SpeedIsClippedToMaxSpeedOnlyWhenExceeded) {
  EntitySpec s{0.05, 1.0, true, false, 1.0, 5.0};
  World w({s}, {});
  w.action_u[0] = Vec2(30.0, 40.0);  // dv = (3, 4): speed 5.
  w.Step();
  EXPECT_DOUBLE_EQ(w.vel[0].norm(), 1.0);
  EXPECT_EQ(w.vel[0].x(), (3.0 / 5.0) * 1.0);
  w.action_u[0] = Vec2::Zero();
  w.vel[0] = Vec2(0.5, 0.0);
  w.Step();
  EXPECT_EQ(w.vel[0].x(), 0.375);  // Below the limit: untouched.
}

TEST(WorldTest, ContactForcesAreEqualAndOppositeAndPushApart) {
  World w = TwoDiscs(0.15, /*second_movable=*/true);
  w.pos[0] = Vec2(0.0, 0.0);
  w.pos[1] = Vec2(0.2, 0.0);  // Overlap 0.1.
  w.Step();
  EXPECT_LT(w.force[0].x(), -1.0);
  EXPECT_EQ(w.force[1].x(), -w.force[0].x());
  EXPECT_EQ(w.force[0].y(), 0.0);
  EXPECT_LT(w.pos[0].x(), 0.0);
  EXPECT_GT(w.pos[1].x(), 0.2);
}

TEST(WorldTest, DistantBodiesStillExchangeTheTinySoftplusForce) {
  World w = TwoDiscs(0.05, /*second_movable=*/true);
  w.pos[1] = Vec2(0.6, 0.0);  // Gap 0.5: v = -500.
  w.Step();
  EXPECT_LT(w.force[0].x(), 0.0);
  EXPECT_GT(w.force[0].x(), -1e-200);
  w.pos[0] = Vec2::Zero();
  w.pos[1] = Vec2(0.9, 0.0);  // Gap 0.8: exp underflows, exactly zero.
  w.vel.assign(2, Vec2::Zero());
  w.Step();
  EXPECT_EQ(w.force[0].x(), 0.0);
}

TEST(WorldTest, ImmovableEntitiesNeitherMoveNorReceiveForce) {
  World w = TwoDiscs(0.15, /*second_movable=*/false);
  w.pos[1] = Vec2(0.1, 0.0);
  w.Step();
  EXPECT_EQ(w.pos[1], Vec2(0.1, 0.0));
  EXPECT_EQ(w.vel[1], Vec2::Zero());
  EXPECT_EQ(w.force[1], Vec2::Zero());
  EXPECT_LT(w.force[0].x(), 0.0);  // Only the movable one is pushed.
}

TEST(WorldTest, NonCollidingEntitiesPassThroughEachOther) {
  EntitySpec ghost{0.15, 1.0, true, false, std::nullopt, 5.0};
  World w({ghost, ghost}, {});
  w.pos[1] = Vec2(0.01, 0.0);
  w.Step();
  EXPECT_EQ(w.force[0], Vec2::Zero());
  EXPECT_EQ(w.pos[1], Vec2(0.01, 0.0));
}

}  // namespace
}  // namespace rmarl::envs
