// The world a spec builds: what the spec says about the simulation takes effect in the model that
// the episode steps.
#include "episode/scenario.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "control/dynamic_motion.h"
#include "core/errors.h"
#include "episode/episode_runner.h"
#include "render/renderer.h"
#include "spec/spec_loader.h"
#include "spec/stage_options.h"
#include "support/finite_difference.h"
#include "world/world.h"

namespace pvsim::episode {
namespace {

TEST(ScenarioTest, SpecTimestepIsThePhysicsStepOfTheEpisode) {
  const spec::EpisodeSpec spec = spec::LoadSpec("", {"motion.timestep=0.0005"}, PVSIM_SOURCE_DIR);
  const world::World world(spec::MakeWorldOptions(spec));
  EXPECT_EQ(world.model()->opt.timestep, 0.0005);
  world::WorldState state(world);
  control::DynamicMotion motion(world, control::TwistToJointsOptions{}, control::ServoOptions{});
  motion.Reset(world.model(), state.data());
  const control::MotionReport report =
      motion.Advance(world.model(), state.data(), Vector6d::Zero(), spec.control.period);
  EXPECT_EQ(report.physics_steps, 80);  // 0.04 s of 0.5 ms steps, not the scene's 2 ms
  EXPECT_NEAR(report.time, spec.control.period, 1e-12);
}

// The straight path of thesis-2 on the UR10e against MuJoCo's kinematics: each sample's joints put
// the camera on the path (Eigen's slerp for the rotation), the least limit margin is the least over
// those joints, and the least manipulability is that of a finite-difference Jacobian, least at
// the sample reported.
TEST(ScenarioTest, StraightPathMarginsFollowThePathAndFindItsLeastMargins) {
  const spec::EpisodeSpec spec = spec::LoadSpec(
      std::string(PVSIM_SOURCE_DIR) + "/scenes/cases/thesis2-lwt-dynamic.yaml", {},
      PVSIM_SOURCE_DIR);
  const world::World world(spec::MakeWorldOptions(spec));
  world::WorldState state(world);
  const Scenario scenario = SolveScenario(spec, world, state);
  constexpr int kIntervals = 20;
  const PathMargins path = StraightPathMargins(world, state, scenario, kIntervals);
  ASSERT_TRUE(path.followed) << path.problem;
  ASSERT_EQ(path.q.size(), kIntervals + 1u);
  const Eigen::Quaterniond r0(scenario.w_T_start.linear());
  const Eigen::Quaterniond r1(scenario.w_T_desired.linear());
  double least_margin = 1e9;
  double least_manipulability = 1e9;
  double least_at = -1.0;
  for (int k = 0; k <= kIntervals; ++k) {
    const double s = static_cast<double>(k) / kIntervals;
    state.SetJointPositions(world, path.q[k]);
    const Eigen::Isometry3d camera = state.CameraPose(world);
    const Eigen::Vector3d position = (1.0 - s) * scenario.w_T_start.translation() +
                                     s * scenario.w_T_desired.translation();
    EXPECT_LT((camera.translation() - position).norm(), 1e-6) << k;
    EXPECT_LT(Eigen::AngleAxisd(Eigen::Quaterniond(camera.linear()).inverse() * r0.slerp(s, r1))
                  .angle(),
              1e-6)
        << k;
    for (int i = 0; i < world.arm_dof(); ++i) {
      least_margin = std::min({least_margin, path.q[k][i] - world.lower_limits()[i],
                               world.upper_limits()[i] - path.q[k][i]});
    }
    const world::ArmJacobian J =
        pvsim::testing::CameraJacobianByFiniteDifferences(world, state, path.q[k], 1e-6);
    const double w = std::sqrt((J * J.transpose()).determinant());
    if (w < least_manipulability) {
      least_manipulability = w;
      least_at = s;
    }
  }
  EXPECT_DOUBLE_EQ(path.limit_margin, least_margin);
  EXPECT_NEAR(path.manipulability, least_manipulability, 1e-6 * least_manipulability);
  EXPECT_DOUBLE_EQ(path.manipulability_at, least_at);
  RecordProperty("limit_margin_rad", std::to_string(path.limit_margin));
  RecordProperty("least_manipulability", std::to_string(path.manipulability));

  // A desired pose 3 m away: the path is lost part of the way, with the IK's reason.
  Scenario far = scenario;
  far.w_T_desired.translation() += Eigen::Vector3d(3.0, 0.0, 0.0);
  const PathMargins lost = StraightPathMargins(world, state, far, kIntervals);
  EXPECT_FALSE(lost.followed);
  EXPECT_GT(lost.lost_at, 0.0);
  EXPECT_LT(lost.lost_at, 1.0);
  EXPECT_FALSE(lost.problem.empty());
  EXPECT_EQ(lost.q.size(), static_cast<std::size_t>(std::lround(lost.lost_at * kIntervals)));
}

// A start the direct IK solve reaches in another posture than I*'s: the texture benchmark's trial
// 14 (seed 2612, level 3), 470 mm and 36° from the goal. From the desired joints along the straight
// camera path the forearm runs into the shoulder link; from the start's own joints the path ends at
// the desired camera pose in another posture. The thesis-1 start is on the desired's branch.
TEST(ScenarioTest, AStartReachedOnlyInAnotherPostureIsOnAnotherBranch) {
  const std::string thesis1 =
      std::string(PVSIM_SOURCE_DIR) + "/scenes/cases/thesis1-lwt-dynamic.yaml";
  {
    const spec::EpisodeSpec spec = spec::LoadSpec(thesis1, {}, PVSIM_SOURCE_DIR);
    const world::World world(spec::MakeWorldOptions(spec));
    world::WorldState state(world);
    const Scenario scenario = SolveScenario(spec, world, state);
    const StartBranchCheck branch = CheckStartBranch(world, state, scenario);
    EXPECT_TRUE(branch.reached) << branch.path_end.problem;
    EXPECT_TRUE(branch.same);
    state.SetJointPositions(world, branch.path_end.q);  // MuJoCo's kinematics of the path's end
    EXPECT_LT((state.CameraPose(world).translation() - scenario.w_T_start.translation()).norm(),
              1e-6);
  }
  const spec::EpisodeSpec spec =
      spec::LoadSpec(thesis1,
                     {"start.translation=[-0.03880021172, -0.05581621316, -0.01711388076]",
                      "start.rotation_deg=[-4.226919257, 31.44674338, -18.0260789]",
                      "start.rotation=thetau", "start.frame=object"},
                     PVSIM_SOURCE_DIR);
  const world::World world(spec::MakeWorldOptions(spec));
  world::WorldState state(world);
  const Scenario scenario = SolveScenarioPoses(spec, world, state);
  RequireReachable(spec, scenario);  // the IK's restarts find it
  const StartBranchCheck branch = CheckStartBranch(world, state, scenario);
  EXPECT_FALSE(branch.reached);
  EXPECT_FALSE(branch.same);
  EXPECT_NE(branch.path_end.problem.find("forearm"), std::string::npos) << branch.path_end.problem;
  state.SetJointPositions(world, branch.path_end.q);
  EXPECT_GT(world::CountPenetrations(world, state), 0);

  const PathMargins back = StraightPathMargins(world, state, scenario);
  ASSERT_TRUE(back.followed) << back.problem;
  state.SetJointPositions(world, back.q.back());
  const Eigen::Isometry3d reached = state.CameraPose(world);
  EXPECT_LT((reached.translation() - scenario.w_T_desired.translation()).norm(), 1e-6);
  EXPECT_LT(Eigen::AngleAxisd(reached.linear().transpose() * scenario.w_T_desired.linear()).angle(),
            1e-6);
  EXPECT_GT((back.q.back() - scenario.desired.q).cwiseAbs().maxCoeff(), 1.0);  // another posture
}

// The InputError that building `make` throws; fails the test when there is none.
template <typename Make>
InputError ErrorOf(Make make) {
  try {
    make();
  } catch (const InputError& error) {
    return error;
  }
  ADD_FAILURE() << "no InputError";
  return InputError("", "", "");
}

// Where the arm carries the camera, that start is refused as a start (naming start.translation, as
// a start out of reach is: a sweep counts it unreachable); camera mode, whose arm does not carry
// the camera, runs it.
TEST(ScenarioTest, TheArmsModesRefuseAStartReachedOnlyInAnotherPosture) {
  const std::string thesis1 =
      std::string(PVSIM_SOURCE_DIR) + "/scenes/cases/thesis1-lwt-dynamic.yaml";
  const std::vector<std::string> trial14 = {
      "start.translation=[-0.03880021172, -0.05581621316, -0.01711388076]",
      "start.rotation_deg=[-4.226919257, 31.44674338, -18.0260789]", "start.rotation=thetau",
      "start.frame=object"};
  for (const char* mode : {"dynamic", "kinematic", "camera"}) {
    std::vector<std::string> sets = trial14;
    sets.push_back(std::string("motion.mode=") + mode);
    const spec::EpisodeSpec spec = spec::LoadSpec(thesis1, sets, PVSIM_SOURCE_DIR);
    const world::World world(spec::MakeWorldOptions(spec));
    world::WorldState state(world);
    if (std::string(mode) == "camera") {
      const Scenario scenario = SolveScenario(spec, world, state);
      EXPECT_TRUE(scenario.start.converged && scenario.start.collision_free);
      continue;
    }
    const InputError error = ErrorOf([&] { SolveScenario(spec, world, state); });
    EXPECT_EQ(error.field(), "start.translation") << mode;
    EXPECT_NE(error.problem().find("another posture"), std::string::npos) << error.problem();
    EXPECT_NE(error.problem().find("forearm"), std::string::npos) << error.problem();
  }
}

// A start the IK solved in another posture, from which the straight path from the desired joints
// still reaches it: the episode starts at the path's end, I*'s posture. The other posture is the
// thesis-1 start solved from the desired joints with the elbow turned the other way; MuJoCo's
// kinematics put the camera at the start pose from both.
TEST(ScenarioTest, AStartSolvedInAnotherPostureIsTakenInTheDesiredOne) {
  const spec::EpisodeSpec spec =
      spec::LoadSpec(std::string(PVSIM_SOURCE_DIR) + "/scenes/cases/thesis1-lwt-dynamic.yaml", {},
                     PVSIM_SOURCE_DIR);
  const world::World world(spec::MakeWorldOptions(spec));
  world::WorldState state(world);
  const Scenario solved = SolveScenario(spec, world, state);
  Scenario scenario = solved;
  world::JointVector seed = solved.start.q;
  seed[2] = -seed[2];  // the elbow the other way
  scenario.start = world::SolveCameraPose(world, state, scenario.w_T_start, seed);
  ASSERT_TRUE(scenario.start.converged && scenario.start.collision_free) << scenario.start.problem;
  ASSERT_GT((scenario.start.q - solved.start.q).cwiseAbs().maxCoeff(), 0.5);  // another posture
  EXPECT_FALSE(CheckStartBranch(world, state, scenario).on_desired_branch);

  TakeStartInDesiredPosture(spec, world, scenario);
  EXPECT_LT((scenario.start.q - solved.start.q).cwiseAbs().maxCoeff(), 1e-6);
  state.SetJointPositions(world, scenario.start.q);
  const Eigen::Isometry3d reached = state.CameraPose(world);
  EXPECT_LT((reached.translation() - scenario.w_T_start.translation()).norm(), 1e-6);
  EXPECT_LT(Eigen::AngleAxisd(reached.linear().transpose() * scenario.w_T_start.linear()).angle(),
            1e-6);
}

// Errors found after loading (the scene's buffer, its lights) name where the key was given: `--set`
// when an override gave it, the spec file (or <default>) otherwise.
TEST(ScenarioTest, AnErrorFoundAfterLoadingNamesWhereTheKeyWasGiven) {
  const auto world_error = [](const std::string& path, const std::vector<std::string>& sets) {
    const spec::EpisodeSpec spec = spec::LoadSpec(path, sets, PVSIM_SOURCE_DIR);
    return ErrorOf([&] { world::World world(spec::MakeWorldOptions(spec)); });
  };
  const InputError by_set = world_error("", {"camera.width=640", "camera.height=480"});
  EXPECT_EQ(by_set.file(), "--set") << by_set.what();
  EXPECT_EQ(by_set.field(), "camera.width");
  EXPECT_NE(by_set.problem().find("exceeds the off-screen buffer"), std::string::npos);
  const InputError by_section = world_error("", {"camera={width: 640, height: 480}"});
  EXPECT_EQ(by_section.file(), "--set") << by_section.what();

  const std::string path =
      (std::filesystem::temp_directory_path() /
       ("pvsim_scenario_test_" + std::to_string(::getpid()) + ".yaml"))
          .string();
  std::ofstream(path) << "camera:\n  width: 640\n  height: 480\n";
  const InputError by_file = world_error(path, {"control.lambda=3"});
  EXPECT_EQ(by_file.file(), path) << by_file.what();
  EXPECT_EQ(world_error(path, {"camera.width=640"}).file(), "--set");
  std::filesystem::remove(path);
  // A later layer that gives the key again takes the blame back.
  const spec::EpisodeSpec overridden = spec::ApplyOverrides(
      spec::LoadSpec("", {"camera.width=640", "camera.height=480"}, PVSIM_SOURCE_DIR),
      {{"camera.width", YAML::Load("640")}}, "trial.yaml");
  EXPECT_EQ(ErrorOf([&] { world::World world(spec::MakeWorldOptions(overridden)); }).file(),
            "trial.yaml");

  // The episode's own stages (here the lighting schedule) too.
  const spec::EpisodeSpec unknown_light = spec::LoadSpec(
      "",
      {"lighting.changes=[{light: sun, field: diffuse, kind: step, start: 0, value: [1, 1, 1]}]"},
      PVSIM_SOURCE_DIR);
  const world::World world(spec::MakeWorldOptions(unknown_light));
  render::Renderer renderer(world.model());
  const InputError light = ErrorOf([&] { Episode episode(unknown_light, world, renderer); });
  EXPECT_EQ(light.file(), "--set") << light.what();
  EXPECT_NE(light.problem().find("no light 'sun'"), std::string::npos) << light.what();
}

}  // namespace
}  // namespace pvsim::episode
