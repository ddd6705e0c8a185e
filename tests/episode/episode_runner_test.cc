// Closed-loop episodes on the real scene: the small cases pass their criteria in camera and dynamic
// mode, forced failures end with the right outcome, and equal specs give byte-identical logs.
#include "episode/episode_runner.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "control/levenberg_marquardt_law.h"
#include "core/errors.h"
#include "episode/scenario.h"
#include "spec/spec_loader.h"
#include "spec/stage_options.h"
#include "support/loaded_episode.h"
#include "support/scene.h"

namespace pvsim::episode {
namespace {

struct RunOutput {
  EpisodeResult result;
  std::string log_csv;
};

RunOutput RunSpec(const std::string& spec_path, const std::vector<std::string>& sets = {}) {
  const spec::EpisodeSpec spec = spec::LoadSpec(
      spec_path.empty() ? "" : testing::SourcePath(spec_path), sets, PVSIM_SOURCE_DIR);
  const world::World world(spec::MakeWorldOptions(spec));
  render::Renderer renderer(world.model());
  Episode episode(spec, world, renderer);
  RunOutput output;
  output.result = episode.Run();
  output.log_csv = episode.log().ToCsv();
  return output;
}

using testing::LoadedEpisode;

void ExpectPassedWithin(const EpisodeResult& result, double translation_mm, double rotation_deg) {
  EXPECT_TRUE(result.passed) << ToString(result.outcome) << ": " << result.detail;
  EXPECT_EQ(result.outcome, Outcome::kConverged) << result.detail;
  for (int i = 0; i < 3; ++i) {
    EXPECT_LE(std::abs(result.final_error.translation_mm[i]), translation_mm) << "axis " << i;
    EXPECT_LE(std::abs(result.final_error.rotation_deg[i]), rotation_deg) << "axis " << i;
  }
  // The start really was away from the goal: about 100 mm and 9 degrees.
  EXPECT_GT(result.initial_error.translation_norm_mm, 50.0);
  EXPECT_GT(result.initial_error.rotation_norm_deg, 5.0);
}

// The log's columns come from one table (episode/log_schema.h, unit-tested there): in a real
// episode every column must hold what its name says, checked against the result and each other.
TEST(EpisodeRunnerTest, LogColumnsHoldWhatTheirNamesSay) {
  // The stages alone, so that the law acts from the first update (during a registered start's
  // move λ and μ are 0: ARegisteredStartBringsABrickWallHomeWhereTheStagesStall).
  LoadedEpisode loaded("scenes/cases/small-lwt-dynamic.yaml",
                       {"stop.max_iterations=30", "schedule.registration=false"});
  const EpisodeResult result = loaded.episode.Run();
  const EpisodeLog& log = loaded.episode.log();
  ASSERT_EQ(log.rows(), result.iterations + 1);
  const auto at = [&](int row, const std::string& name) {
    return log.value(row, log.Column(name));
  };
  const auto norm3 = [&](int row, const char* a, const char* b, const char* c) {
    return Eigen::Vector3d(at(row, a), at(row, b), at(row, c)).norm();
  };
  const int last = log.rows() - 1;
  for (int row = 0; row < log.rows(); ++row) {
    EXPECT_EQ(at(row, "iteration"), row);
    EXPECT_NEAR(at(row, "time_s"), row * loaded.spec.control.period, 1e-9) << row;
    EXPECT_NEAR(at(row, "cost"), 0.5 * std::pow(at(row, "error_norm"), 2),
                1e-9 * (1 + at(row, "cost")));
    EXPECT_NEAR(at(row, "t_norm_mm"), norm3(row, "t_x_mm", "t_y_mm", "t_z_mm"), 1e-9) << row;
    EXPECT_NEAR(at(row, "r_norm_deg"), norm3(row, "r_x_deg", "r_y_deg", "r_z_deg"), 1e-9) << row;
    EXPECT_LE(norm3(row, "v_x", "v_y", "v_z"), loaded.spec.control.max_linear_speed + 1e-12) << row;
    EXPECT_GE(at(row, "coverage"), 0.0);
    EXPECT_LE(at(row, "coverage"), 1.0);
    EXPECT_GT(at(row, "manipulability"), 0.0);
    EXPECT_GT(at(row, "error_norm"), at(row, "error_rms"));
  }
  // The first 30 updates are the schedule's first stage, with ViSP's first μ and the spec's λ.
  EXPECT_EQ(at(0, "blur_sigma_px"), loaded.spec.schedule.blur_sigma_px.front());
  EXPECT_EQ(at(1, "lambda"), loaded.spec.control.lambda);
  EXPECT_EQ(at(1, "mu"), loaded.spec.control.mu);
  for (int axis = 0; axis < 3; ++axis) {
    const std::string t = std::string("t_") + "xyz"[axis] + "_mm";
    const std::string r = std::string("r_") + "xyz"[axis] + "_deg";
    EXPECT_NEAR(at(0, t), result.initial_error.translation_mm[axis], 1e-9) << t;
    EXPECT_NEAR(at(0, r), result.initial_error.rotation_deg[axis], 1e-9) << r;
    EXPECT_NEAR(at(last, t), result.final_error.translation_mm[axis], 1e-9) << t;
    EXPECT_NEAR(at(last, r), result.final_error.rotation_deg[axis], 1e-9) << r;
  }
  EXPECT_NEAR(at(0, "error_norm"), result.initial_error_norm, 1e-9);
  EXPECT_NEAR(at(last, "error_norm"), result.final_error_norm, 1e-9);
  // Joint positions and velocities: the arm moved, and the commanded joint speeds are what the
  // measured ones follow (the position servos track them within a few percent after start-up).
  double moved = 0.0, commanded = 0.0, measured = 0.0;
  for (int joint = 1; joint <= 6; ++joint) {
    const std::string index = std::to_string(joint);
    moved += std::abs(at(last, "q_" + index) - at(0, "q_" + index));
    commanded += std::abs(at(last - 1, "qdot_cmd_" + index));
    measured += std::abs(at(last, "qdot_" + index));
  }
  EXPECT_GT(moved, 1e-3);
  EXPECT_GT(commanded, 0.0);
  EXPECT_NEAR(measured, commanded, 0.5 * commanded);
}

TEST(EpisodeRunnerTest, SpecDefaultCameraBlurIsTheRenderersServoDefault) {
  EXPECT_EQ(world::CameraOptions{}.psf_sigma_px, render::kDefaultCameraPsfSigmaPx);
}

TEST(EpisodeRunnerTest, SmallPvsCameraWithVispGainsConverges) {
  ExpectPassedWithin(RunSpec("scenes/cases/small-pvs-camera.yaml").result, 0.1, 0.01);
}

TEST(EpisodeRunnerTest, SmallLwtCameraConverges) {
  ExpectPassedWithin(RunSpec("scenes/cases/small-lwt-camera.yaml").result, 0.1, 0.01);
}

TEST(EpisodeRunnerTest, SmallPvsDynamicConverges) {
  ExpectPassedWithin(RunSpec("scenes/cases/small-pvs-dynamic.yaml").result, 0.5, 0.05);
}

TEST(EpisodeRunnerTest, SmallLwtDynamicConverges) {
  ExpectPassedWithin(RunSpec("scenes/cases/small-lwt-dynamic.yaml").result, 0.5, 0.05);
}

// The thesis's lighting variation (key ×1.3, a moving spot) with pvsim's illumination compensation.
TEST(EpisodeRunnerTest, SmallLwtCameraVaryingPasses) {
  const EpisodeResult result = RunSpec("scenes/cases/small-lwt-camera-varying.yaml").result;
  EXPECT_TRUE(result.passed) << ToString(result.outcome) << ": " << result.detail;
  EXPECT_LE(result.final_error.translation_mm.cwiseAbs().maxCoeff(), 0.5);
  EXPECT_LE(result.final_error.rotation_deg.cwiseAbs().maxCoeff(), 0.05);
}

TEST(EpisodeRunnerTest, SmallCasesUnderVaryingLightPassWithCompensation) {
  for (const char* name :
       {"small-pvs-camera-varying", "small-lwt-dynamic-varying", "small-pvs-dynamic-varying"}) {
    const EpisodeResult result = RunSpec(std::string("scenes/cases/") + name + ".yaml").result;
    EXPECT_TRUE(result.passed) << name << ": " << ToString(result.outcome) << ": " << result.detail;
  }
}

// Under the moving spot a cubic gain field leaves a smooth misfit that correlates with the image's
// gradients, and the camera settles off the goal along the weakly observed direction (0.34 mm
// here); the case's quintic field fits the spot down to the rendering's quantisation, and thesis-1
// ends within the nominal tolerance. The stages alone: the bias left depends on where the spot is
// when the camera settles, and so on the path's length (the registered default ends at 5.6 s,
// 0.14 mm off, within the varying light's tolerance).
TEST(EpisodeRunnerTest, AQuinticGainFieldRemovesTheSpotsBiasFromThesis1) {
  const std::string spec = "scenes/cases/thesis1-lwt-camera-varying.yaml";
  const EpisodeResult quintic = RunSpec(spec, {"schedule.registration=false"}).result;
  ExpectPassedWithin(quintic, 0.1, 0.01);
  const EpisodeResult cubic =
      RunSpec(spec, {"schedule.registration=false", "features.illumination=cubic"}).result;
  EXPECT_GT(cubic.final_error.translation_mm.cwiseAbs().maxCoeff(), 0.2);
}

TEST(EpisodeRunnerTest, VaryingLightWithoutCompensationFails) {
  const EpisodeResult result =
      RunSpec("scenes/cases/small-lwt-camera-varying.yaml", {"features.illumination=none"}).result;
  EXPECT_FALSE(result.passed) << "the lighting change no longer matters: the test lost its meaning";
}

// A start 0.5 mm / 0.2° away that the image barely sees: a y translation and an x rotation that
// nearly cancel at Z*. LM's damping slows the camera to a crawl along that direction, so its steps
// fall below the step minima long before it arrives; only the Gauss–Newton check keeps it going.
TEST(EpisodeRunnerTest, CrawlingCameraIsNotSettled) {
  const std::vector<std::string> start = {
      "start.translation=[-0.000224165, -0.000456858, 0.0000605167]",
      "start.rotation_deg=[-0.175685, -0.0710567, 0.0647597]", "start.rotation=thetau",
      "features.type=pvs", "control.gains=visp"};
  const EpisodeResult guarded = RunSpec("scenes/sweeps/convergence.yaml", start).result;
  EXPECT_TRUE(guarded.passed) << ToString(guarded.outcome) << ": " << guarded.detail;
  EXPECT_EQ(guarded.outcome, Outcome::kConverged);
  EXPECT_LE(guarded.final_error.translation_norm_mm, 0.1);
  // Without the check (bounds no correction can exceed), the same start stops early and far off.
  std::vector<std::string> unguarded_sets = start;
  unguarded_sets.push_back("stop.settle_correction_mm=1e12");
  unguarded_sets.push_back("stop.settle_correction_deg=1e12");
  const EpisodeResult unguarded = RunSpec("scenes/sweeps/convergence.yaml", unguarded_sets).result;
  EXPECT_FALSE(unguarded.passed);
  EXPECT_EQ(unguarded.outcome, Outcome::kConverged);
  EXPECT_LT(unguarded.iterations, guarded.iterations / 2);
  EXPECT_GT(unguarded.final_error.translation_norm_mm, 1.0);
}

// The thesis-1 start (3, 3, 10 cm / -30, -25, 20 deg in the object frame: 566 mm and 46 deg seen
// from the camera): the default LWT-PVS (a registered start, then the fine stages) converges to
// the thesis's precision in at most 300 iterations, and so does its scale space alone, annealed
// from the coarsest stage within the one episode; the thesis's plain LWT-PVS (sharp image, L at
// the current one) from the same start does not.
TEST(EpisodeRunnerTest, Thesis1LwtCameraConvergesThroughTheScaleSpace) {
  const EpisodeResult result = RunSpec("scenes/cases/thesis1-lwt-camera.yaml").result;
  ExpectPassedWithin(result, 0.1, 0.01);
  EXPECT_GT(result.initial_error.translation_norm_mm, 500.0);
  EXPECT_LE(result.iterations, 300);
  ExpectPassedWithin(
      RunSpec("scenes/cases/thesis1-lwt-camera.yaml", {"schedule.registration=false"}).result, 0.1,
      0.01);
  const EpisodeResult plain =
      RunSpec("scenes/cases/thesis1-lwt-camera.yaml",
              {"schedule.blur_sigma_px=[0]", "features.interaction=current",
               "schedule.registration=false"})
          .result;
  EXPECT_FALSE(plain.passed) << "plain LWT-PVS converged: the test lost its meaning";
}

// A brick wall from a level-4 start of the texture benchmark's draws (74 mm, 33°; the camera 378 mm
// and 33° from its goal): the stages' blur leaves nothing of the pattern, and alone
// (schedule.registration false) they stall hundreds of millimetres away. Registered first (the
// default), the camera moves to the registered pose, and the stages take over from σ = 4 px: the
// log's blur goes from the first stage's straight to 4 and 0, and during the move the law is idle
// (λ and μ 0 in the log).
TEST(EpisodeRunnerTest, ARegisteredStartBringsABrickWallHomeWhereTheStagesStall) {
  const std::vector<std::string> start = {
      "target.texture=textures/brick.png", "start.translation=[-0.03035, 0.01758, -0.06562]",
      "start.rotation_deg=[-16.81, 21.72, 18.43]", "start.rotation=thetau"};
  LoadedEpisode loaded("scenes/sweeps/convergence.yaml", start);
  const EpisodeResult registered = loaded.episode.Run();
  ExpectPassedWithin(registered, 0.1, 0.01);
  EXPECT_GT(registered.initial_error.translation_norm_mm, 350.0);
  EXPECT_LT(registered.iterations, 150);
  const EpisodeLog& log = loaded.episode.log();
  std::vector<double> blurs;
  for (int row = 0; row < log.rows(); ++row) {
    const double blur = log.value(row, log.Column("blur_sigma_px"));
    if (blurs.empty() || blurs.back() != blur) blurs.push_back(blur);
    if (blur == 48.0) {
      EXPECT_EQ(log.value(row, log.Column("lambda")), 0.0) << row;
      EXPECT_EQ(log.value(row, log.Column("mu")), 0.0) << row;
    }
  }
  EXPECT_EQ(blurs, (std::vector<double>{48.0, 4.0, 0.0}));
  std::vector<std::string> staged_sets = start;
  staged_sets.emplace_back("schedule.registration=false");
  const EpisodeResult staged = RunSpec("scenes/sweeps/convergence.yaml", staged_sets).result;
  EXPECT_FALSE(staged.passed) << "the stages converged alone: the test lost its meaning";
  EXPECT_GT(staged.final_error.translation_norm_mm, 100.0);
}

// Astronaut from a level-4 start of the same draws (106 mm, 45.5°): the first registration is wrong
// (0.86 ZNCC over 59 % of I*, above the following threshold) and following it to the end took the
// target out of view. Refined on the move, that goal no longer holds; the search from there finds
// the right pose and the episode converges.
TEST(EpisodeRunnerTest, AWrongFirstRegistrationIsCaughtOnTheMove) {
  LoadedEpisode loaded("scenes/sweeps/convergence.yaml",
                       {"target.texture=textures/astronaut.png",
                        "start.translation=[0.020955, 0.093275, -0.045798]",
                        "start.rotation_deg=[35.5225, 27.4980, 7.3093]", "start.rotation=thetau"});
  const EpisodeResult result = loaded.episode.Run();
  ExpectPassedWithin(result, 0.1, 0.01);
  EXPECT_GE(loaded.episode.servo().registrations(), 2);
}

// Where the arm carries the camera, the episode records that it starts on the branch of I*'s
// posture, the only one it starts in there. Camera mode hides the arm and checks nothing, and runs
// the texture benchmark's trial 14 (seed 2612), which the IK reaches only with the shoulder the
// other way.
TEST(EpisodeRunnerTest, TheStartPostureIsRecordedInTheArmModes) {
  const std::vector<std::string> trial14 = {
      "start.translation=[-0.03880021172, -0.05581621316, -0.01711388076]",
      "start.rotation_deg=[-4.226919257, 31.44674338, -18.0260789]", "start.rotation=thetau"};
  const auto start_branch = [](const std::string& spec, std::vector<std::string> sets,
                               const std::string& mode) {
    sets.push_back("motion.mode=" + mode);
    LoadedEpisode loaded(spec, sets);
    loaded.episode.Reset();
    return loaded.episode.result().start_branch;
  };
  EXPECT_EQ(start_branch("scenes/cases/thesis1-lwt-dynamic.yaml", {}, "dynamic"),
            StartBranch::kDesired);
  EXPECT_EQ(start_branch("scenes/cases/thesis1-lwt-dynamic.yaml", {}, "kinematic"),
            StartBranch::kDesired);
  // Reached only in another posture: the arm's modes refuse it (ScenarioTest), camera mode runs it.
  EXPECT_EQ(start_branch("scenes/cases/thesis1-lwt-dynamic.yaml", trial14, "camera"),
            StartBranch::kUnchecked);
}

// Thesis-2 (5, -5, 30 cm / -40, 35, 30 deg: 864 mm and 54 deg seen from the camera) needs the
// coarsest stages: from sigma = 24 px its coarse stages ended 477 mm away and the sharp one
// stalled.
TEST(EpisodeRunnerTest, Thesis2LwtCameraConvergesFromTheCoarsestStage) {
  const EpisodeResult result = RunSpec("scenes/cases/thesis2-lwt-camera.yaml").result;
  ExpectPassedWithin(result, 0.1, 0.01);
  EXPECT_GT(result.initial_error.translation_norm_mm, 800.0);
}

// With ViSP's gains and schedule.late_gains_when_sharp the sharp stage skips ViSP's damped phase
// (μ = 1e-4 from its first update), and the small case converges as precisely in far fewer updates.
TEST(EpisodeRunnerTest, LateGainsWhenSharpSkipTheSharpStagesCrawl) {
  const EpisodeResult damped = RunSpec("scenes/cases/small-lwt-camera.yaml",
                                       {"control.gains=visp", "schedule.registration=false"})
                                   .result;
  LoadedEpisode loaded("scenes/cases/small-lwt-camera.yaml",
                       {"control.gains=visp", "schedule.late_gains_when_sharp=true",
                        "schedule.registration=false"});
  const EpisodeResult late = loaded.episode.Run();
  ExpectPassedWithin(late, 0.1, 0.01);
  EXPECT_LT(late.iterations + 50, damped.iterations);
  const EpisodeLog& log = loaded.episode.log();
  int sharp_rows = 0;
  for (int row = 1; row + 1 < log.rows(); ++row) {  // the last row commands nothing
    const bool sharp = log.value(row, log.Column("blur_sigma_px")) == 0.0;
    if (sharp) {
      EXPECT_EQ(log.value(row, log.Column("mu")), control::VispGains::kLateMu) << row;
    }
    sharp_rows += sharp;
  }
  EXPECT_GT(sharp_rows, 10);
  EXPECT_EQ(log.value(1, log.Column("mu")), loaded.spec.control.mu);  // the coarse stages' damping
}

// The blurred stages' surround (schedule.surround_ratio) acts only where the spec compensates the
// light: under constant light it would only take signal away.
TEST(EpisodeRunnerTest, SurroundFollowsTheIlluminationCompensation) {
  const std::string spec = "scenes/cases/small-lwt-camera-varying.yaml";
  const auto log_with = [&](const std::string& illumination, const std::string& ratio) {
    return RunSpec(spec, {"stop.max_iterations=4", "features.illumination=" + illumination,
                          "schedule.surround_ratio=" + ratio})
        .log_csv;
  };
  EXPECT_EQ(log_with("none", "0"), log_with("none", "3"));
  EXPECT_NE(log_with("gain", "0"), log_with("gain", "3"));
}

// The stop rules wait through ViSP's damped phase: classical PVS from the thesis-1 start crawls for
// tens of updates before its error moves, and converges if it is not stopped.
TEST(EpisodeRunnerTest, Thesis1PvsCameraConvergesWithTheDefaultStopRules) {
  ExpectPassedWithin(RunSpec("scenes/cases/thesis1-pvs-camera.yaml").result, 0.1, 0.01);
}

TEST(EpisodeRunnerTest, TooFewIterationsFailsAsMaxIterations) {
  const EpisodeResult result =
      RunSpec("scenes/cases/small-lwt-dynamic.yaml", {"stop.max_iterations=5"}).result;
  EXPECT_FALSE(result.passed);
  EXPECT_EQ(result.outcome, Outcome::kMaxIterations);
  EXPECT_EQ(result.iterations, 5);
}

TEST(EpisodeRunnerTest, StartLookingPastTheTargetIsTargetLost) {
  // The camera starts 0.35 m to the side of the desired pose: most of its view misses the target.
  const EpisodeResult result =
      RunSpec("", {"start.frame=camera", "start.translation=[0.35, 0, 0]",
                   "start.rotation_deg=[0, 0, 0]", "motion.mode=kinematic"})
          .result;
  EXPECT_FALSE(result.passed);
  EXPECT_EQ(result.outcome, Outcome::kTargetLost);
  EXPECT_EQ(result.iterations, 0);
}

// The outcomes that only a world going wrong gives, each reached by a real episode (the stop-rule
// unit tests check the rules themselves).

// A flash of light that saturates the image: without illumination compensation ‖e‖ leaps to 1.9
// times its start value (5986 to 11136), past a stop.divergence_factor of 1.5.
TEST(EpisodeRunnerTest, AFlashOfLightWithoutCompensationDiverges) {
  const EpisodeResult result =
      RunSpec("scenes/cases/small-pvs-camera.yaml",
              {"lighting.changes=[{light: key, field: diffuse, kind: step, start: 0.2, value: [4, "
               "4, 4]}]",
               "stop.divergence_factor=1.5"})
          .result;
  EXPECT_EQ(result.outcome, Outcome::kDiverged)
      << ToString(result.outcome) << ": " << result.detail;
  EXPECT_FALSE(result.passed);
  EXPECT_EQ(result.iterations, 5);  // the first image after the flash, at 0.2 s
  EXPECT_GT(result.final_error_norm, 1.5 * result.initial_error_norm);
}

// An outside law (the Python API's user) that returns NaN: the episode ends there with the camera
// where it was, and nothing non-finite reaches the simulation or the log's pose.
TEST(EpisodeRunnerTest, ANonFiniteTwistFromOutsideIsANumericalFailure) {
  LoadedEpisode loaded("scenes/cases/small-pvs-dynamic.yaml", {});
  Episode& episode = loaded.episode;
  episode.Reset();
  const Vector6d finite = Vector6d::Constant(1e-3);
  EXPECT_FALSE(episode.Step(&finite));
  const Eigen::Isometry3d before = episode.CameraPose();
  Vector6d twist = finite;
  twist[4] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(episode.Step(&twist));
  const EpisodeResult& result = episode.result();
  EXPECT_EQ(result.outcome, Outcome::kNumericalFailure) << ToString(result.outcome);
  EXPECT_EQ(result.detail, "the twist given was not finite");
  EXPECT_EQ(result.iterations, 1);
  EXPECT_FALSE(result.passed);
  EXPECT_TRUE(episode.CameraPose().isApprox(before, 1e-12));
  EXPECT_TRUE(std::isfinite(result.final_error.translation_norm_mm));
}

// A joint range that the servo's path leaves: from the thesis-1 start in kinematic mode the camera
// converges, but on its way the servo swings some joint far past both its start and goal angles.
// With that joint's range ending 0.1 rad past the farther of the two (the IK keeps 0.05 rad from
// each limit, so both poses stay reachable), the servo drives the joint into the limit and keeps
// pushing it there for 12 iterations: with stop.joint_limit_window at 10 the episode ends as
// joint_limit (at the default 100 it runs on and stalls 300 mm from the goal).
TEST(EpisodeRunnerTest, AJointRangeTheServoSwingsPastEndsAtTheJointLimit) {
  const std::string case_path = "scenes/cases/thesis1-pvs-camera.yaml";
  std::vector<std::string> sets = {"motion.mode=kinematic"};
  LoadedEpisode free(case_path, sets);
  const EpisodeResult free_result = free.episode.Run();
  ASSERT_EQ(free_result.outcome, Outcome::kConverged) << free_result.detail;
  const EpisodeLog& log = free.episode.log();
  const int last = log.rows() - 1;
  int joint = -1;
  double swing = 0.0;  // rad beyond [min, max] of the start and final angles
  double edge = 0.0;   // the new limit
  for (int j = 0; j < free.world.arm_dof(); ++j) {
    const int column = log.Column("q_" + std::to_string(j + 1));
    const double first = log.value(0, column);
    const double final = log.value(last, column);
    for (int row = 0; row <= last; ++row) {
      const double q = log.value(row, column);
      const double beyond = std::max(q - std::max(first, final), std::min(first, final) - q);
      if (beyond > swing) {
        joint = j;
        swing = beyond;
        edge = q > final ? std::max(first, final) + 0.1 : std::min(first, final) - 0.1;
      }
    }
  }
  ASSERT_GT(swing, 0.15) << "no joint swings far enough past its start and goal: the test lost its "
                            "meaning";

  const std::string name = mj_id2name(free.world.model(), mjOBJ_JOINT, joint);
  std::ifstream in(testing::SourcePath("models/ur10e/ur10e.xml"));
  std::stringstream text;
  text << in.rdbuf();
  std::string arm = text.str();
  const std::size_t at = arm.find("<joint name=\"" + name + "\"");
  ASSERT_NE(at, std::string::npos) << name;
  const std::size_t range = arm.find("range=\"", at) + 7;
  const std::size_t range_end = arm.find('"', range);
  const bool upper = edge > log.value(last, log.Column("q_" + std::to_string(joint + 1)));
  std::ostringstream limits;
  limits.precision(17);
  limits << (upper ? free.world.lower_limits()[joint] : edge) << " "
         << (upper ? edge : free.world.upper_limits()[joint]);
  arm.replace(range, range_end - range, limits.str());
  const std::filesystem::path folder =
      std::filesystem::temp_directory_path() / ("pvsim_joint_limit_" + std::to_string(::getpid()));
  std::filesystem::create_directories(folder);
  std::ofstream(folder / "ur10e.xml") << arm;

  sets.push_back("arm=" + (folder / "ur10e.xml").string());
  sets.push_back("stop.joint_limit_window=10");
  const EpisodeResult result = RunSpec(case_path, sets).result;
  std::filesystem::remove_all(folder);
  EXPECT_EQ(result.outcome, Outcome::kJointLimit)
      << name << " limited to " << limits.str() << ": " << ToString(result.outcome) << ": "
      << result.detail;
  EXPECT_EQ(result.detail, "a joint stayed blocked at a position limit");
  EXPECT_FALSE(result.passed);
}

// A joint held at its limit is not an end in itself: from thesis-2's start under the varying
// light the UR10e, driven by the stages alone (the registered default's straighter move does not
// fold it), folds its elbow onto its 180° limit and, with the elbow held there, swings its
// shoulder over to the other side of the fold before unfolding to the goal. The episode must run
// through that (a window of 10 blocked iterations ends it as joint_limit) and converge, with every
// joint inside its range throughout (MuJoCo's limit constraint is soft: it lets a joint past by
// 2e-5 rad here, within the mapping's 1e-3 rad limit margin).
TEST(EpisodeRunnerTest, AnElbowHeldAtItsLimitWhileTheShoulderSwingsOverStillConverges) {
  LoadedEpisode loaded("scenes/cases/thesis2-lwt-dynamic-varying.yaml",
                       {"schedule.registration=false"});
  const EpisodeResult result = loaded.episode.Run();
  EXPECT_EQ(result.outcome, Outcome::kConverged) << result.detail;
  EXPECT_TRUE(result.passed) << result.final_error.translation_norm_mm << " mm";
  const EpisodeLog& log = loaded.episode.log();
  const world::World& world = loaded.world;
  const double elbow_limit = world.upper_limits()[2];
  int longest = 0;
  int run = 0;
  int run_start = 0;
  double shoulder_swing = 0.0;  // rad the shoulder lift turns during the longest stretch
  for (int row = 0; row < log.rows(); ++row) {
    for (int j = 0; j < world.arm_dof(); ++j) {
      const double q = log.value(row, log.Column("q_" + std::to_string(j + 1)));
      EXPECT_GE(q, world.lower_limits()[j] - 1e-4) << "joint " << j + 1 << " row " << row;
      EXPECT_LE(q, world.upper_limits()[j] + 1e-4) << "joint " << j + 1 << " row " << row;
    }
    const bool at_limit = log.value(row, log.Column("q_3")) >= elbow_limit - 1e-3;
    run = at_limit ? run + 1 : 0;
    if (run == 1) run_start = row;
    if (run > longest) {
      longest = run;
      shoulder_swing = std::abs(log.value(row, log.Column("q_2")) -
                                log.value(run_start, log.Column("q_2")));
    }
  }
  // Held for longer than a stagnation window, shorter than the joint-limit window, and the shoulder
  // turned over by more than a radian meanwhile.
  EXPECT_GT(longest, loaded.spec.stop.stagnation_window);
  EXPECT_LT(longest, loaded.spec.stop.joint_limit_window);
  EXPECT_GT(shoulder_swing, 1.0);
}

TEST(EpisodeRunnerTest, UnreachableStartIsAnInputError) {
  try {
    RunSpec("", {"start.frame=camera", "start.translation=[0, 0, -1.5]"});
    FAIL() << "no error";
  } catch (const InputError& error) {
    EXPECT_EQ(error.field(), "start.translation");
    EXPECT_NE(std::string(error.what()).find("start pose unreachable"), std::string::npos)
        << error.what();
  }
}

TEST(EpisodeRunnerTest, SameSpecAndSeedGiveByteIdenticalLogs) {
  const std::vector<std::string> sets = {"stop.max_iterations=25"};
  const RunOutput first = RunSpec("scenes/cases/small-lwt-dynamic.yaml", sets);
  const RunOutput second = RunSpec("scenes/cases/small-lwt-dynamic.yaml", sets);
  EXPECT_EQ(first.log_csv, second.log_csv);
  EXPECT_GT(std::count(first.log_csv.begin(), first.log_csv.end(), '\n'), 25);
}

TEST(EpisodeRunnerTest, LogRowsHoldTheTwistJointsAndPoseError) {
  const RunOutput output =
      RunSpec("scenes/cases/small-pvs-dynamic.yaml", {"stop.max_iterations=3"});
  const std::string header = output.log_csv.substr(0, output.log_csv.find('\n'));
  for (const char* column : {"time_s", "error_norm", "cost", "v_x", "w_z", "q_1", "qdot_cmd_6",
                             "qdot_6", "t_x_mm", "r_z_deg", "coverage"}) {
    EXPECT_NE(header.find(column), std::string::npos) << column;
  }
}

TEST(EpisodeRunnerTest, SteppingWithAnOutsideLawRepeatsRun) {
  // Classical PVS (one phase, so the law is never reset) in dynamic mode.
  LoadedEpisode loaded("scenes/cases/small-pvs-dynamic.yaml", {"stop.max_iterations=20"});
  Episode& episode = loaded.episode;
  const EpisodeResult run = episode.Run();
  const EpisodeLog run_log = episode.log();

  // The same law outside, fed from the public accessors alone: the same episode.
  const std::unique_ptr<control::ControlLaw> law = control::MakeControlLaw(loaded.spec.control);
  episode.Reset();
  EXPECT_EQ(episode.iteration_record().servo.iteration, 0);
  int steps = 0;
  Vector6d v_c;
  do {
    const vision::Feature& feature = episode.servo().feature();
    v_c = law->ComputeTwist(feature.hessian(), feature.gradient(), feature.error().norm(),
                            episode.servo().law_iteration());
    ++steps;
  } while (!episode.Step(&v_c));
  EXPECT_EQ(steps, run.iterations);
  EXPECT_EQ(episode.result().outcome, Outcome::kMaxIterations);
  // Every logged value but the gains, which log the built-in law's (0: it never ran).
  const EpisodeLog& log = episode.log();
  ASSERT_EQ(log.rows(), run_log.rows());
  for (int row = 0; row < log.rows(); ++row) {
    for (int column = 0; column < static_cast<int>(log.columns().size()); ++column) {
      if (log.columns()[column] == "lambda" || log.columns()[column] == "mu") {
        EXPECT_EQ(log.value(row, column), 0.0);
        continue;
      }
      EXPECT_EQ(log.value(row, column), run_log.value(row, column))
          << "row " << row << ", " << log.columns()[column];
    }
  }
  EXPECT_THROW(episode.Step(), InternalError);
}

TEST(EpisodeRunnerTest, AZeroTwistFromOutsideLeavesTheCameraStill) {
  LoadedEpisode loaded("scenes/cases/small-pvs-camera.yaml", {"stop.max_iterations=5"});
  Episode& episode = loaded.episode;
  episode.Reset();
  const Eigen::Isometry3d start = episode.CameraPose();
  const Vector6d zero = Vector6d::Zero();
  EXPECT_FALSE(episode.Step(&zero));
  EXPECT_EQ(episode.iteration_record().servo.iteration, 1);
  EXPECT_DOUBLE_EQ(episode.iteration_record().time_s, loaded.spec.control.period);
  EXPECT_TRUE(episode.CameraPose().isApprox(start, 1e-12));
  EXPECT_EQ(episode.iteration_record().pose_error.translation_mm,
            episode.result().initial_error.translation_mm);
}

}  // namespace
}  // namespace pvsim::episode
