// Building the world options of a spec and solving its desired and start poses by IK.
#include "episode/scenario.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "control/twist_to_joints.h"
#include "core/errors.h"
#include "spec/stage_options.h"

namespace pvsim::episode {
namespace {

// The most a joint may move between two samples of a path before the IK is taken to have changed
// branch, rad.
constexpr double kLargestJointStepRad = 0.5;

}  // namespace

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

namespace {

// "[x, y, z]" for a message.
std::string Bracketed(const Eigen::Vector3d& v) {
  std::ostringstream text;
  text << '[' << v.x() << ", " << v.y() << ", " << v.z() << ']';
  return text.str();
}

}  // namespace

void RequireReachable(const spec::EpisodeSpec& spec, const Scenario& scenario) {
  const world::ArmBaseOptions& base = spec.arm_base;
  if ((!scenario.desired.converged || !scenario.desired.collision_free) && base.moves()) {
    throw InputError(spec.source.FileOf("arm_base.translation"), "arm_base",
                     "the arm with its base moved by " + Bracketed(base.translation) +
                         " m and turned by " + Bracketed(base.rpy_deg) +
                         " deg does not reach the desired pose " +
                         std::to_string(spec.target.depth) +
                         " m above the scene's target: " + scenario.desired.problem);
  }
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
    // An arm of shorter reach than the scene's may reach it from elsewhere.
    const bool other_arm = !spec.arm.empty() || base.moves();
    throw InputError(spec.source.FileOf("start.translation"), "start.translation",
                     "start pose unreachable: " + scenario.start.problem +
                         (other_arm ? " (arm_base.translation moves the arm's base)" : ""));
  }
}

void TakeStartInDesiredPosture(const spec::EpisodeSpec& spec, const StartBranchCheck& branch,
                               Scenario& scenario) {
  if (spec.motion.mode == control::MotionMode::kCamera) return;  // no arm carries the camera
  // From a start in another posture the servo reaches the goal, if at all, with the arm placed
  // otherwise, and there its links can fill the view (73 % of it on a benchmark start): no image
  // servo matches I* there.
  if (branch.on_desired_branch) return;
  if (!branch.reached) {
    throw InputError(spec.source.FileOf("start.translation"), "start.translation",
                     "start pose reached only in another posture than I*'s: from the desired "
                     "joints along the straight camera path, " +
                         branch.path_end.problem +
                         " (the arm would reach the goal, if at all, placed otherwise)");
  }
  scenario.start = branch.path_end;
}

void TakeStartInDesiredPosture(const spec::EpisodeSpec& spec, const world::World& world,
                               Scenario& scenario) {
  if (spec.motion.mode == control::MotionMode::kCamera) return;
  world::WorldState scratch(world);  // its own: the caller's state stays as the IK left it
  TakeStartInDesiredPosture(spec, CheckStartBranch(world, scratch, scenario), scenario);
}

Scenario SolveScenario(const spec::EpisodeSpec& spec, const world::World& world,
                       world::WorldState& scratch) {
  Scenario scenario = SolveScenarioPoses(spec, world, scratch);
  RequireReachable(spec, scenario);
  TakeStartInDesiredPosture(spec, world, scenario);
  return scenario;
}

PathMargins StraightPathMargins(const world::World& world, world::WorldState& state,
                                const Scenario& scenario, int intervals) {
  PVSIM_THROW_UNLESS(intervals >= 1 && scenario.start.converged, intervals);
  PathMargins margins;
  const world::StraightCameraPath path(scenario.w_T_start, scenario.w_T_desired);
  world::JacobianScratch scratch;
  margins.limit_margin = std::numeric_limits<double>::infinity();
  margins.manipulability = std::numeric_limits<double>::infinity();
  world::JointVector q = scenario.start.q;
  for (int k = 0; k <= intervals; ++k) {
    const double s = static_cast<double>(k) / intervals;
    if (k > 0) {
      const world::IkResult step = world::SolveCameraPose(world, state, path.At(s), q);
      const double jump = step.converged ? (step.q - q).cwiseAbs().maxCoeff() : 0.0;
      if (!step.converged || !step.collision_free || jump > kLargestJointStepRad) {
        margins.lost_at = s;
        std::ostringstream why;
        if (step.converged && step.collision_free) {
          why << "the IK's nearest solution is in another branch (a joint moves " << jump
              << " rad in one step of the path)";
        } else {
          why << step.problem;
        }
        margins.problem = why.str();
        return margins;
      }
      q = step.q;
    }
    margins.q.push_back(q);
    for (int i = 0; i < world.arm_dof(); ++i) {
      const double margin =
          std::min(q[i] - world.lower_limits()[i], world.upper_limits()[i] - q[i]);
      if (margin < margins.limit_margin) {
        margins.limit_margin = margin;
        margins.limit_joint = i;
        margins.limit_at = s;
      }
    }
    state.SetJointPositions(world, q);
    const double w =
        control::Manipulability(world::CameraJacobian(world, world.model(), state.data(), scratch));
    if (w < margins.manipulability) {
      margins.manipulability = w;
      margins.manipulability_at = s;
    }
  }
  margins.followed = true;
  return margins;
}

StartBranchCheck CheckStartBranch(const world::World& world, world::WorldState& state,
                                  const Scenario& scenario, int intervals) {
  PVSIM_THROW_UNLESS(scenario.desired.converged && scenario.start.converged, intervals);
  const world::IkResult along = world::SolveCameraPoseAlongPath(
      world, state, scenario.w_T_start, scenario.desired.q, intervals, kLargestJointStepRad);
  StartBranchCheck branch;
  branch.reached = along.converged && along.collision_free;
  constexpr double kSameJointsRad = 1e-6;
  branch.same =
      branch.reached && (along.q - scenario.start.q).cwiseAbs().maxCoeff() <= kSameJointsRad;
  branch.path_end = along;
  const bool redundant = world.arm_dof() > 6;  // other joints need not be another branch
  branch.on_desired_branch = branch.same || (branch.reached && redundant);
  state.SetJointPositions(world, scenario.start.q);
  return branch;
}

double TargetCoverage(const world::World& world, const Scenario& scenario,
                      const Eigen::Isometry3d& w_T_cam) {
  // Rays through a coarse pixel grid, intersected with the target plane (target z = its normal).
  const Eigen::Isometry3d o_T_c = scenario.w_T_target.inverse() * w_T_cam;
  const Intrinsics& k = world.intrinsics();
  const Eigen::Vector2d& half = world.target_half_size();
  constexpr int kColumns = 32;
  constexpr int kRows = 24;
  int hits = 0;
  for (int row = 0; row < kRows; ++row) {
    for (int column = 0; column < kColumns; ++column) {
      const double u = (column + 0.5) * k.width / kColumns - 0.5;
      const double v = (row + 0.5) * k.height / kRows - 0.5;
      const Eigen::Vector3d ray =
          o_T_c.linear() * Eigen::Vector3d((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
      const Eigen::Vector3d& origin = o_T_c.translation();
      if (std::abs(ray.z()) < 1e-12) continue;
      const double distance = -origin.z() / ray.z();
      if (distance <= 0.0) continue;
      const Eigen::Vector3d hit = origin + distance * ray;
      if (std::abs(hit.x()) <= half.x() && std::abs(hit.y()) <= half.y()) ++hits;
    }
  }
  return static_cast<double>(hits) / (kColumns * kRows);
}

}  // namespace pvsim::episode
