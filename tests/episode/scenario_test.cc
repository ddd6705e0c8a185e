// The world a spec builds: what the spec says about the simulation takes effect in the model that
// the episode steps.
#include "episode/scenario.h"

#include <gtest/gtest.h>

#include "control/dynamic_motion.h"
#include "spec/spec_loader.h"
#include "spec/stage_options.h"
#include "world/world.h"

namespace pvsim::episode {
namespace {

TEST(ScenarioTest, SpecTimestepIsThePhysicsStepOfTheEpisode) {
  const EpisodeSpec spec = LoadSpec("", {"motion.timestep=0.0005"}, PVSIM_SOURCE_DIR);
  const world::World world(MakeWorldOptions(spec));
  EXPECT_EQ(world.model()->opt.timestep, 0.0005);
  world::WorldState state(world);
  control::DynamicMotion motion(world, control::TwistToJointsOptions{}, control::ServoOptions{});
  motion.Reset(world.model(), state.data());
  const control::MotionReport report =
      motion.Advance(world.model(), state.data(), Vector6d::Zero(), spec.control.period);
  EXPECT_EQ(report.physics_steps, 80);  // 0.04 s of 0.5 ms steps, not the scene's 2 ms
  EXPECT_NEAR(report.time, spec.control.period, 1e-12);
}

}  // namespace
}  // namespace pvsim::episode
