// Building the world options of a spec and solving its desired and start poses by IK.
#include "episode/scenario.h"

#include <sstream>

#include "core/errors.h"
#include "spec/stage_options.h"

namespace pvsim::episode {

Scenario SolveScenarioPoses(const spec::EpisodeSpec& spec, const world::World& world,
                            world::WorldState& scratch) {
  Scenario scenario;
  scenario.w_T_target = scratch.TargetPose(world);
  scenario.w_T_desired = world::DesiredCameraPose(scenario.w_T_target, spec.target.depth);
  scenario.w_T_start = world::StartCameraPose(scenario.w_T_target, spec.target.depth, spec.start);
  scenario.desired = world::SolveCameraPose(world, scratch, scenario.w_T_desired, world.home());
  scenario.start = world::SolveCameraPose(world, scratch, scenario.w_T_start, scenario.desired.q);
  return scenario;
}

void RequireReachable(const spec::EpisodeSpec& spec, const Scenario& scenario) {
  if (!scenario.desired.converged || !scenario.desired.collision_free) {
    // An imported arm is what changed: name it and where it was given, the scene's target stays
    // where it was authored.
    if (!spec.arm.empty()) {
      throw InputError(spec.arm, "arm (given in " + spec.source.FileOf("arm") + ")",
                       "does not reach the desired pose " + std::to_string(spec.target.depth) +
                           " m above the scene's target: " + scenario.desired.problem +
                           " (arm_home sets where the IK starts)");
    }
    throw InputError(spec.source.FileOf("target.depth"), "target.depth",
                     "desired pose unreachable: " + scenario.desired.problem);
  }
  if (!scenario.start.converged || !scenario.start.collision_free) {
    throw InputError(spec.source.FileOf("start.translation"), "start.translation",
                     "start pose unreachable: " + scenario.start.problem);
  }
}

Scenario SolveScenario(const spec::EpisodeSpec& spec, const world::World& world,
                       world::WorldState& scratch) {
  Scenario scenario = SolveScenarioPoses(spec, world, scratch);
  RequireReachable(spec, scenario);
  return scenario;
}

}  // namespace pvsim::episode
