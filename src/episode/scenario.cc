// Building the world options of a spec and solving its desired and start poses by IK.
#include "episode/scenario.h"

#include <sstream>

#include "core/errors.h"
#include "spec/stage_options.h"

namespace pvsim::episode {

Scenario SolveScenario(const EpisodeSpec& spec, const world::World& world,
                       world::WorldState& scratch) {
  Scenario scenario;
  scenario.w_T_target = scratch.TargetPose(world);
  scenario.w_T_desired = world::DesiredCameraPose(scenario.w_T_target, spec.target.depth);
  scenario.w_T_start = world::StartCameraPose(scenario.w_T_target, spec.target.depth, spec.start);
  scenario.desired = world::SolveCameraPose(world, scratch, scenario.w_T_desired, world.home());
  if (!scenario.desired.converged || !scenario.desired.collision_free) {
    // An imported arm is what changed: name it, the scene's target stays where it was authored.
    if (!spec.arm.empty()) {
      throw InputError(spec.source.FileOf("arm"), "arm",
                       "the arm " + spec.arm + " does not reach the desired pose " +
                           std::to_string(spec.target.depth) +
                           " m above the scene's target: " + scenario.desired.problem);
    }
    throw InputError(spec.source.FileOf("target.depth"), "target.depth",
                     "desired pose unreachable: " + scenario.desired.problem);
  }
  scenario.start = world::SolveCameraPose(world, scratch, scenario.w_T_start, scenario.desired.q);
  if (!scenario.start.converged || !scenario.start.collision_free) {
    throw InputError(spec.source.FileOf("start.translation"), "start.translation",
                     "start pose unreachable: " + scenario.start.problem);
  }
  return scenario;
}

}  // namespace pvsim::episode
