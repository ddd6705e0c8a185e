// The geometry an episode starts from: its desired and start poses, solved by IK.
#pragma once

#include "spec/episode_spec.h"
#include "world/camera_poses.h"
#include "world/inverse_kinematics.h"
#include "world/world.h"

namespace pvsim::episode {

/// The desired and start camera poses of a spec and the joint angles that reach them.
struct Scenario {
  Eigen::Isometry3d w_T_target = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d w_T_desired = Eigen::Isometry3d::Identity();  // CV camera frame
  Eigen::Isometry3d w_T_start = Eigen::Isometry3d::Identity();    // CV camera frame
  world::IkResult desired;
  world::IkResult start;
};

/// Solves the desired and start poses by IK (the start from the desired solution), reached or not.
Scenario SolveScenarioPoses(const spec::EpisodeSpec& spec, const world::World& world,
                            world::WorldState& scratch);

/// @throws InputError naming target.depth, start.* or the arm when a pose of `scenario` is
/// unreachable or in collision.
void RequireReachable(const spec::EpisodeSpec& spec, const Scenario& scenario);

/// Solves the desired and start poses by IK (the start from the desired solution).
/// @throws InputError naming target.depth or start.* when a pose is unreachable or in collision.
Scenario SolveScenario(const spec::EpisodeSpec& spec, const world::World& world,
                       world::WorldState& scratch);

/// The fraction of the image that shows the target, seen from `w_T_cam` (a coarse grid of rays
/// intersected with the target's plane): the true geometry, which the stop rules' target_lost
/// reads.
double TargetCoverage(const world::World& world, const Scenario& scenario,
                      const Eigen::Isometry3d& w_T_cam);

}  // namespace pvsim::episode
