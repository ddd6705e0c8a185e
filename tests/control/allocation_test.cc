// Steady-state control calls allocate nothing: the law, the mapping and every motion mode.
#define EIGEN_RUNTIME_NO_MALLOC
#include "support/allocation_guard.h"

#include <gtest/gtest.h>

#include "arm_setup.h"
#include "control/control_law.h"
#include "control/motion.h"
#include "control/twist_to_joints.h"
#include "support/redundant_arm.h"

PVSIM_INSTALL_ALLOCATION_COUNTER();

namespace pvsim::control {
namespace {

TEST(ControlAllocationTest, CounterIsInstalled) {
  EXPECT_TRUE(pvsim::testing::AllocationGuard::counter_installed());
}

/// The law and the mapping in steady state, on `world`.
void ExpectLawAndMappingDoNotAllocate(const world::World& world) {
  const auto law = MakeControlLaw(ControlSpec{});
  world::WorldState state(world);
  state.SetJointPositions(world, testing::WorkingConfiguration(world, state));
  TwistToJoints mapper(world);
  Matrix6d H = Matrix6d::Identity();
  H(0, 1) = H(1, 0) = 0.3;
  Vector6d g = Vector6d::Constant(0.01);
  JointVector qdot;
  law->ComputeTwist(H, g, 100.0, 0);
  mapper.Map(world.model(), state.data(), g, qdot);
  pvsim::testing::AllocationGuard guard;
  for (int k = 0; k < 10; ++k) {
    const Vector6d v_c = law->ComputeTwist(H, g, 100.0, k);
    mapper.Map(world.model(), state.data(), v_c, qdot);
  }
  EXPECT_EQ(guard.allocations(), 0) << world.arm_dof() << " joints";
}

TEST(ControlAllocationTest, LawAndMappingDoNotAllocate) {
  const world::World world(testing::ArmWorldOptions());
  ExpectLawAndMappingDoNotAllocate(world);
}

TEST(ControlAllocationTest, LawAndMappingDoNotAllocateForSevenJoints) {
  const pvsim::testing::PandaLikeArm panda;
  const world::World world(panda.In(testing::ArmWorldOptions()));
  ASSERT_EQ(world.arm_dof(), 7);
  ExpectLawAndMappingDoNotAllocate(world);
}

/// Every motion mode's Advance in steady state, on `world`.
void ExpectAdvanceDoesNotAllocate(const world::World& world, MotionMode mode) {
  world::WorldState state(world);
  state.SetJointPositions(world, testing::WorkingConfiguration(world, state));
  MotionOptions options;
  options.mode = mode;
  const auto motion = MakeMotion(options, world);
  motion->Reset(world.model(), state.data());
  Vector6d v_c;
  v_c << 0.01, 0.0, 0.02, 0.0, 0.05, 0.1;
  motion->Advance(world.model(), state.data(), v_c, 0.04);
  pvsim::testing::AllocationGuard guard;
  for (int k = 0; k < 5; ++k) motion->Advance(world.model(), state.data(), v_c, 0.04);
  motion->PrepareRender(state.data());
  EXPECT_EQ(guard.allocations(), 0) << ToString(mode) << ", " << world.arm_dof() << " joints";
}

class MotionAllocationTest : public ::testing::TestWithParam<MotionMode> {};

TEST_P(MotionAllocationTest, AdvanceDoesNotAllocate) {
  const world::World world(testing::ArmWorldOptions());
  ExpectAdvanceDoesNotAllocate(world, GetParam());
}

TEST_P(MotionAllocationTest, AdvanceDoesNotAllocateForSevenJoints) {
  const pvsim::testing::PandaLikeArm panda;
  const world::World world(panda.In(testing::ArmWorldOptions()));
  ExpectAdvanceDoesNotAllocate(world, GetParam());
}

INSTANTIATE_TEST_SUITE_P(EveryMode, MotionAllocationTest,
                         ::testing::ValuesIn(EnumValues<MotionMode>()),
                         [](const auto& info) { return std::string(ToString(info.param)); });

}  // namespace
}  // namespace pvsim::control
