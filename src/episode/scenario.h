// The geometry an episode starts from: the world options of a spec and its desired and start poses.
#pragma once

#include "episode/episode_spec.h"
#include "world/camera_poses.h"
#include "world/inverse_kinematics.h"
#include "world/world.h"

namespace pvsim::episode {

/// The world options a spec asks for; `min_offscreen_*` grow the buffer for extra views (px).
world::WorldOptions MakeWorldOptions(const EpisodeSpec& spec, int min_offscreen_width = 0,
                                     int min_offscreen_height = 0);

/// The SPEC §2 start offset of a spec (rotation converted to radians).
world::StartOffset MakeStartOffset(const StartSpec& start);

/// The desired and start camera poses of a spec and the joint angles that reach them.
struct Scenario {
  Eigen::Isometry3d w_T_target = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d w_T_desired = Eigen::Isometry3d::Identity();  // CV camera frame
  Eigen::Isometry3d w_T_start = Eigen::Isometry3d::Identity();    // CV camera frame
  world::IkResult desired;
  world::IkResult start;
};

/// Solves the desired and start poses by IK (the start from the desired solution).
/// @throws InputError naming target.depth or start.* when a pose is unreachable or in collision.
Scenario SolveScenario(const EpisodeSpec& spec, const world::World& world,
                       world::WorldState& scratch);

}  // namespace pvsim::episode
