// The geometry an episode starts from: its desired and start poses, solved by IK.
#pragma once

#include <string>
#include <vector>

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

/// Solves the desired and start poses by IK (the start from the desired solution), then
/// TakeStartInDesiredPosture.
/// @throws InputError naming target.depth or start.* when a pose is unreachable or in collision,
/// or reached only in another posture than I*'s where the arm carries the camera.
Scenario SolveScenario(const spec::EpisodeSpec& spec, const world::World& world,
                       world::WorldState& scratch);

/// How close the straight camera path from the start to the desired pose comes to the arm's joint
/// limits and to a singularity. The path (translation linear, rotation along its θu) is sampled at
/// evenly spaced poses, each solved by IK from the previous sample's joints, the start's solution
/// first. What the servo's own path does is another matter: this is the geometry between the two
/// poses, for `pvsim info`.
struct PathMargins {
  std::vector<world::JointVector> q;  // the joints of each sample reached, start first
  bool followed = false;  // every sample reached, none by a jump of more than 0.5 rad in a joint
  double lost_at = 1.0;   // fraction of the path where the IK first failed or jumped
  std::string problem;    // why, when not followed
  double limit_margin = 0.0;      // rad, the least distance of a joint to its nearer limit
  int limit_joint = -1;           // that joint's index
  double limit_at = 0.0;          // fraction of the path where it is least
  double manipulability = 0.0;    // the least √det(JJᵀ) of the camera Jacobian
  double manipulability_at = 0.0;  // fraction of the path where it is least
};

/// The margins of the path from `scenario`'s start to its desired pose at `intervals` + 1 poses;
/// the scenario's start must be reached. Uses `state`.
PathMargins StraightPathMargins(const world::World& world, world::WorldState& state,
                                const Scenario& scenario, int intervals = 50);

/// Whether the start's joints are on the desired joints' branch. The start pose is solved again
/// from the desired joints along the straight camera path (world::SolveCameraPoseAlongPath): the
/// posture the arm has when it moved there from I*'s posture without changing branch. A start the
/// IK reached only in another posture (the shoulder or elbow the other way) is one the servo cannot
/// bring back to I*'s posture: it reaches the desired camera pose, if at all, with the arm placed
/// otherwise, where its own links may be in view. An arm of more than six joints has a continuum of
/// postures for one pose, so `same` is rarely true of it; `reached` tells there.
struct StartBranchCheck {
  bool reached = false;  // the path from the desired joints reached the start, collision-free
  bool same = false;     // and at the start's joints (within 1e-6 rad)
  // The start is in I*'s posture: `same`, or for an arm of more than six joints `reached`.
  bool on_desired_branch = false;
  // The path's end: its joints (where it was lost when not reached) and why it did not reach.
  world::IkResult path_end;
};

/// The start's branch against the desired's, by `intervals` steps from the desired joints; both
/// poses must be reached. Uses `state` and leaves it at the start's joints.
StartBranchCheck CheckStartBranch(const world::World& world, world::WorldState& state,
                                  const Scenario& scenario, int intervals = 50);

/// Where the arm carries the camera (the kinematic and dynamic modes), takes the start in I*'s
/// posture, as on a real arm jogged there from the goal: when `branch` (CheckStartBranch of
/// `scenario`) finds the IK's start joints another posture's, the joints the straight camera path
/// from the desired joints ends at.
/// @throws InputError naming start.translation, in those modes, when the start is reached only in
/// another posture than I*'s.
void TakeStartInDesiredPosture(const spec::EpisodeSpec& spec, const StartBranchCheck& branch,
                               Scenario& scenario);

/// The same, checking the branch on a state of its own; both poses must be reached.
void TakeStartInDesiredPosture(const spec::EpisodeSpec& spec, const world::World& world,
                               Scenario& scenario);

/// The fraction of the image that shows the target, seen from `w_T_cam` (a coarse grid of rays
/// intersected with the target's plane): the true geometry, which the stop rules' target_lost
/// reads.
double TargetCoverage(const world::World& world, const Scenario& scenario,
                      const Eigen::Isometry3d& w_T_cam);

}  // namespace pvsim::episode
