// `pvsim info SPEC`: the model, the joint limits, the intrinsics and whether the spec's poses are
// reachable.
#include <cstdio>
#include <memory>

#include "cli/commands.h"
#include "core/errors.h"
#include "episode/scenario.h"
#include "spec/spec_loader.h"
#include "spec/stage_options.h"

namespace pvsim::cli {
namespace {

struct InfoArguments {
  std::string spec_path;
  std::vector<std::string> sets;
};

void PrintReachability(const char* label, const world::IkResult& result) {
  if (result.converged && result.collision_free) {
    std::printf("  %-8s reachable: residual %.2g mm, %.2g deg after %d IK iterations\n", label,
                result.position_error * 1e3, result.rotation_error * 180.0 / M_PI,
                result.iterations);
  } else {
    std::printf("  %-8s NOT reachable: %s\n", label, result.problem.c_str());
  }
}

void PrintPathMargins(const world::World& world, const episode::PathMargins& path,
                      double manipulability_threshold) {
  const mjModel* m = world.model();
  std::printf("path     the straight path from the start to the desired pose, by IK at %zu poses:\n",
              path.q.size());
  if (!path.followed) {
    std::printf("         lost at %.0f %% of the way: %s\n", 100.0 * path.lost_at,
                path.problem.c_str());
  }
  if (path.limit_joint >= 0) {
    std::printf("         nearest joint limit %.1f deg (%s, at %.0f %%)\n",
                path.limit_margin * 180.0 / M_PI,
                mj_id2name(m, mjOBJ_JOINT, world.joint_ids()[path.limit_joint]),
                100.0 * path.limit_at);
    std::printf("         least manipulability %.3g (at %.0f %%; the mapping damps below %g)\n",
                path.manipulability, 100.0 * path.manipulability_at, manipulability_threshold);
  }
}

void PrintStartBranch(const episode::StartBranchCheck& branch, int arm_dof,
                      control::MotionMode mode) {
  // The wording follows CheckStartBranch's verdict (on_desired_branch) case by case.
  if (branch.same) {
    std::printf(
        "branch   the start is on the desired pose's branch (the straight path from the "
        "desired joints ends at the start's)\n");
    return;
  }
  if (branch.on_desired_branch) {  // a redundant arm, reached at other joints
    std::printf(
        "branch   the straight path from the desired joints reaches the start, at other "
        "joints than the start's\n         (%d joints: the postures of one pose are not "
        "isolated)\n",
        arm_dof);
    return;
  }
  const bool arm_carries = mode != control::MotionMode::kCamera;
  std::printf("branch   the IK's start joints are in another posture than the desired's: ");
  if (branch.reached) {
    std::printf(
        "the straight path\n         from the desired joints reaches the start in I*'s "
        "posture%s\n",
        arm_carries ? ", where the episode starts" : "");
    return;
  }
  std::printf("the straight path\n         from the desired joints does not reach the start (%s)",
              branch.path_end.problem.c_str());
  if (arm_carries) {
    std::printf(
        ";\n         run and sweep refuse it in the arm's modes (camera mode has no arm)\n");
  } else {
    std::printf("\n");
  }
}

int RunInfo(const InfoArguments& arguments, const CommandContext& context) {
  const spec::EpisodeSpec spec =
      spec::LoadSpec(arguments.spec_path, arguments.sets, context.data_dir);
  const world::World world(spec::MakeWorldOptions(spec));
  const mjModel* m = world.model();
  std::printf("scene    %s\n", spec.scene.c_str());
  if (!spec.arm.empty())
    std::printf("arm      %s (in place of the scene's own)\n", spec.arm.c_str());
  if (spec.arm_base.moves()) {
    const Eigen::Vector3d& t = spec.arm_base.translation;
    const Eigen::Vector3d& rpy = spec.arm_base.rpy_deg;
    std::printf("base     moved by [%g, %g, %g] m and turned by roll, pitch, yaw [%g, %g, %g] deg "
                "(arm_base)\n",
                t.x(), t.y(), t.z(), rpy.x(), rpy.y(), rpy.z());
  }
  std::printf(
      "model    %d bodies, %d joints, %d actuators, %d geoms, %d lights, %d cameras; timestep %g "
      "s\n",
      m->nbody, m->njnt, m->nu, m->ngeom, m->nlight, m->ncam, m->opt.timestep);
  std::printf("joints   %-22s %9s %9s %10s %9s\n", "name", "min deg", "max deg", "max deg/s",
              "max N·m");
  for (int i = 0; i < world.arm_dof(); ++i) {
    const int joint = world.joint_ids()[i];
    const int actuator = world.actuator_ids()[i];
    const double effort = actuator >= 0 ? m->actuator_forcerange[2 * actuator + 1] : 0.0;
    std::printf("         %-22s %9.1f %9.1f %10.1f %9.1f\n", mj_id2name(m, mjOBJ_JOINT, joint),
                world.lower_limits()[i] * 180.0 / M_PI, world.upper_limits()[i] * 180.0 / M_PI,
                world.velocity_limits()[i] * 180.0 / M_PI, effort);
  }
  const Intrinsics& k = world.intrinsics();
  std::printf("camera   %s: %d×%d px, fovy %.4f deg, fx = fy = %.3f px, cx = %.1f, cy = %.1f\n",
              spec.camera.name.c_str(), k.width, k.height, m->cam_fovy[world.camera_id()], k.fx,
              k.cx, k.cy);
  std::printf("lights  ");
  for (const std::string& name : world.LightNames()) std::printf(" %s", name.c_str());
  std::printf("\n");

  world::WorldState state(world);
  const Eigen::Isometry3d w_T_target = state.TargetPose(world);
  const Eigen::Isometry3d w_T_desired = world::DesiredCameraPose(w_T_target, spec.target.depth);
  const Eigen::Isometry3d w_T_start =
      world::StartCameraPose(w_T_target, spec.target.depth, spec.start);
  std::printf("poses    (target depth Z* = %.3f m)\n", spec.target.depth);
  const world::IkResult desired = world::SolveCameraPose(world, state, w_T_desired, world.home());
  PrintReachability("desired", desired);
  const world::IkResult start = world::SolveCameraPose(world, state, w_T_start, desired.q);
  PrintReachability("start", start);
  const bool reachable =
      desired.converged && desired.collision_free && start.converged && start.collision_free;
  if (reachable) {
    episode::Scenario scenario;
    scenario.w_T_start = w_T_start;
    scenario.w_T_desired = w_T_desired;
    scenario.start = start;
    scenario.desired = desired;
    const episode::StartBranchCheck branch = episode::CheckStartBranch(world, state, scenario);
    // The path's margins from where the episode starts (TakeStartInDesiredPosture's choice).
    bool starts = true;
    try {
      episode::TakeStartInDesiredPosture(spec, branch, scenario);
    } catch (const InputError&) {
      starts = false;  // as run refuses it: an input error
    }
    PrintPathMargins(world, episode::StraightPathMargins(world, state, scenario),
                     spec.motion.mapping.manipulability_threshold);
    PrintStartBranch(branch, world.arm_dof(), spec.motion.mode);
    return starts ? 0 : 2;
  }
  return 2;  // as run and render refuse it
}

}  // namespace

void AddInfoCommand(CLI::App& app, CommandContext& context) {
  auto arguments = std::make_shared<InfoArguments>();
  CLI::App* command =
      app.add_subcommand("info", "Model summary, joint limits, intrinsics and pose reachability");
  command->add_option("spec", arguments->spec_path,
                      "Episode spec (YAML); default: the embedded one");
  command->add_option("--set", arguments->sets, "Override a spec key: key=value (YAML value)");
  command->callback([arguments, &context] { context.exit_code = RunInfo(*arguments, context); });
}

}  // namespace pvsim::cli
