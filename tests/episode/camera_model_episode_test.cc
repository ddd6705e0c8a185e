// The camera model in closed-loop episodes: a delayed camera's features are those of the frame its
// log's frame_time_s names, noise is seeded, a moving occluder changes the image once it is in
// view, and the steady-state loop with every part on allocates nothing.
#define EIGEN_RUNTIME_NO_MALLOC
#include "support/allocation_guard.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "core/errors.h"
#include "episode/episode_runner.h"
#include "support/loaded_episode.h"

PVSIM_INSTALL_ALLOCATION_COUNTER();

namespace pvsim::episode {
namespace {

constexpr char kSpec[] = "scenes/cases/small-pvs-camera.yaml";

// The same outside twists for every episode, so that all of them pass through the same poses.
EpisodeLog RunWithFixedTwists(const std::vector<std::string>& sets, int steps) {
  std::vector<std::string> all = sets;
  all.push_back("stop.max_iterations=" + std::to_string(steps));
  testing::LoadedEpisode loaded(kSpec, all);
  Episode& episode = loaded.episode;
  episode.Reset();
  Vector6d v_c;
  v_c << 0.004, -0.003, 0.005, 0.01, -0.008, 0.006;
  for (int k = 0; k < steps && !episode.Step(&v_c); ++k) {
  }
  return episode.log();
}

int Column(const EpisodeLog& log, const std::string& name) {
  const auto& columns = log.columns();
  const auto found = std::find(columns.begin(), columns.end(), name);
  return found == columns.end() ? -1 : static_cast<int>(found - columns.begin());
}

TEST(CameraModelEpisodeTest, ADelayedCameraServesTheFrameItsLogNames) {
  constexpr int kSteps = 9;
  const EpisodeLog plain = RunWithFixedTwists({}, kSteps);
  EXPECT_EQ(Column(plain, "frame_time_s"), -1);  // a log without delay keeps its columns
  const double period = 0.04;
  for (const auto& [latency, every] : {std::pair{1, 1}, std::pair{2, 1}, std::pair{1, 3}}) {
    const EpisodeLog delayed = RunWithFixedTwists(
        {"camera.latency_periods=" + std::to_string(latency),
         "camera.frame_every_periods=" + std::to_string(every), "control.period=0.04"},
        kSteps);
    ASSERT_EQ(delayed.rows(), plain.rows());
    const int frame_time = Column(delayed, "frame_time_s");
    ASSERT_GE(frame_time, 0);
    const int time = Column(delayed, "time_s");
    const int error = Column(delayed, "error_norm");
    for (int k = 0; k < delayed.rows(); ++k) {
      const int captured = std::max(0, k - latency) / every * every;
      EXPECT_DOUBLE_EQ(delayed.value(k, time), k * period);
      EXPECT_DOUBLE_EQ(delayed.value(k, frame_time), captured * period)
          << "latency " << latency << ", every " << every << ", k " << k;
      // The features at k are those the undelayed camera had at the capture's iteration.
      EXPECT_EQ(delayed.value(k, error), plain.value(captured, Column(plain, "error_norm")))
          << "latency " << latency << ", every " << every << ", k " << k;
    }
  }
}

TEST(CameraModelEpisodeTest, NoiseIsSeededAndChangesTheErrorByItsVariance) {
  // I* of one exposure (with noise the default takes the mean of 16), for the variance below.
  const std::vector<std::string> noise = {"camera.full_well_e=10000", "camera.read_noise_gray=2",
                                          "camera.quantize=true", "camera.desired_frames=1"};
  const EpisodeLog plain = RunWithFixedTwists({}, 2);
  const EpisodeLog a = RunWithFixedTwists(noise, 2);
  const EpisodeLog b = RunWithFixedTwists(noise, 2);
  std::vector<std::string> reseeded = noise;
  reseeded.push_back("seed=2");
  const EpisodeLog c = RunWithFixedTwists(reseeded, 2);
  EXPECT_EQ(a.ToCsv(), b.ToCsv());
  // Run again after a Reset, the same noise.
  testing::LoadedEpisode loaded(kSpec, {"camera.read_noise_gray=2", "stop.max_iterations=5"});
  loaded.episode.Run();
  const std::string first = loaded.episode.log().ToCsv();
  loaded.episode.Run();
  EXPECT_EQ(loaded.episode.log().ToCsv(), first);
  const int error = Column(a, "error_rms");
  EXPECT_NE(a.value(0, error), c.value(0, error));
  // Independent noise in I and I* adds about twice the pixel variance (≈ 2·(3.3 + 4 + 1/12)
  // gray levels² at mid-gray) to the mean square error.
  const double added = a.value(0, error) * a.value(0, error) -
                       plain.value(0, error) * plain.value(0, error);
  EXPECT_GT(added, 8.0);
  EXPECT_LT(added, 20.0);
}

// The occluder enters at 0.2 s (iteration 5) a full view's width left of the desired view and
// is in by 0.4 s: until it reaches the view the features are those without it, to the bit; once
// in, they differ.
TEST(CameraModelEpisodeTest, AnOccluderChangesTheImageOnlyOnceItIsInView) {
  constexpr int kSteps = 14;
  const EpisodeLog plain = RunWithFixedTwists({"control.period=0.04"}, kSteps);
  const EpisodeLog occluded = RunWithFixedTwists(
      {"control.period=0.04", "occluder.share=0.3", "occluder.enter_s=0.2",
       "occluder.slide_s=0.2"},
      kSteps);
  ASSERT_EQ(occluded.rows(), plain.rows());
  const int error = Column(plain, "error_norm");
  for (int k = 0; k <= 6; ++k) EXPECT_EQ(occluded.value(k, error), plain.value(k, error)) << k;
  for (int k = 10; k < occluded.rows(); ++k) {
    EXPECT_NE(occluded.value(k, error), plain.value(k, error)) << k;
  }
}

// The wrist view of the free camera at `w_T_cam`, rendered apart from the episode: its model and
// a copy of its state, the free camera's rendering (cam_xpos/cam_xmat, the arm left out) and the
// spec's PSF.
GrayImage RenderFreeCamera(testing::LoadedEpisode& loaded, const Eigen::Isometry3d& w_T_cam) {
  const mjModel* model = loaded.episode.model();
  mjData* data = mj_copyData(nullptr, model, loaded.episode.state().data());
  const int id = loaded.world.camera_id();
  Eigen::Map<Eigen::Vector3d>(data->cam_xpos + 3 * id) = w_T_cam.translation();
  Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(data->cam_xmat + 9 * id) =
      w_T_cam.linear() * Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
  render::RenderRequest request;
  request.psf_sigma_px = loaded.spec.camera.psf_sigma_px;
  request.hidden_geoms = loaded.world.arm_geom_ids();
  render::RenderedImages images(loaded.world.intrinsics().width,
                                loaded.world.intrinsics().height);
  loaded.renderer.Render(model, data, id, request, images);
  mj_deleteData(data);
  return images.gray;
}

// Drives a free-camera episode with `sets` for `steps` steps of the twist `v_c`; returns the
// camera's pose before the last step (w_T at t_k − T).
Eigen::Isometry3d StepFreeCamera(testing::LoadedEpisode& loaded, const Vector6d& v_c, int steps) {
  Episode& episode = loaded.episode;
  episode.Reset();
  Eigen::Isometry3d before = episode.CameraPose();
  for (int k = 0; k < steps; ++k) {
    before = episode.CameraPose();
    episode.Step(&v_c);
  }
  return before;
}

Vector6d FixedTwist() {
  Vector6d v_c;
  v_c << 0.04, -0.03, 0.05, 0.1, -0.08, 0.06;  // ten times the other tests': a visible blur
  return v_c;
}

// A free camera under a constant twist v moves as w_T(t_k − a) = w_T(t_k − T)·exp((T − a) v):
// the frame exposed over 30 ms is the mean of renders made here at the four subframes' instants
// a = 30 ms·(j + ½)/4 before the capture, to the bit; and it differs from the instant's frame.
TEST(CameraModelEpisodeTest, ABlurredFrameIsTheMeanOfRendersAlongTheMotion) {
  constexpr int kSteps = 3;
  constexpr double kPeriod = 0.04;
  constexpr double kExposure = 0.03;
  constexpr int kSubframes = 4;
  testing::LoadedEpisode loaded(
      kSpec, {"control.period=0.04", "camera.exposure_s=0.03", "camera.exposure_subframes=4",
              "stop.max_iterations=10"});
  const Vector6d v_c = FixedTwist();
  const Eigen::Isometry3d before = StepFreeCamera(loaded, v_c, kSteps);
  const GrayImage& frame = loaded.episode.current_images().gray;
  GrayImage expected = GrayImage::Zero(frame.rows(), frame.cols());
  for (int j = 0; j < kSubframes; ++j) {
    const double age = kExposure * (j + 0.5) / kSubframes;
    expected += RenderFreeCamera(loaded, before * ExpMap(v_c, kPeriod - age));
  }
  expected /= static_cast<double>(kSubframes);
  EXPECT_EQ((frame - expected).cwiseAbs().maxCoeff(), 0.0);
  const GrayImage instant = RenderFreeCamera(loaded, loaded.episode.CameraPose());
  EXPECT_GT((frame - instant).cwiseAbs().mean(), 1.0);  // gray levels: the blur is visible
}

// A rolling shutter reading 240 rows in 30 ms, in six bands: each band of the frame is that band
// of a render at its middle row's time, t_k − 30 ms·(239 − m)/239, to the bit.
TEST(CameraModelEpisodeTest, ARollingShutterTakesEachBandAtItsTime) {
  constexpr int kSteps = 3;
  constexpr double kPeriod = 0.04;
  constexpr double kReadout = 0.03;
  constexpr int kBands = 6;
  testing::LoadedEpisode loaded(
      kSpec, {"control.period=0.04", "camera.readout_s=0.03", "camera.readout_bands=6",
              "stop.max_iterations=10"});
  const Vector6d v_c = FixedTwist();
  const Eigen::Isometry3d before = StepFreeCamera(loaded, v_c, kSteps);
  const GrayImage& frame = loaded.episode.current_images().gray;
  const int height = static_cast<int>(frame.rows());
  ASSERT_EQ(height % kBands, 0);
  const int rows = height / kBands;
  for (int band = 0; band < kBands; ++band) {
    const double middle_row = band * rows + 0.5 * (rows - 1);
    const double age = kReadout * (height - 1 - middle_row) / (height - 1);
    const GrayImage render = RenderFreeCamera(loaded, before * ExpMap(v_c, kPeriod - age));
    EXPECT_EQ((frame.middleRows(band * rows, rows) - render.middleRows(band * rows, rows))
                  .cwiseAbs()
                  .maxCoeff(),
              0.0)
        << "band " << band;
  }
}

// With the camera still, exposure and readout change nothing: the renders are the instant's, to
// the bit, and their mean is the instant's frame but for the rounding of the sum (8 subframes in
// 8 bands); so are the log's errors, and its poses to the bit.
TEST(CameraModelEpisodeTest, AStillCameraIsNotBlurred) {
  const Vector6d still = Vector6d::Zero();
  testing::LoadedEpisode plain(kSpec, {"stop.max_iterations=10"});
  testing::LoadedEpisode exposed(kSpec, {"camera.exposure_s=0.02", "camera.readout_s=0.03",
                                         "stop.max_iterations=10"});
  StepFreeCamera(plain, still, 3);
  StepFreeCamera(exposed, still, 3);
  EXPECT_LT((plain.episode.current_images().gray - exposed.episode.current_images().gray)
                .cwiseAbs()
                .maxCoeff(),
            1e-12);
  const EpisodeLog& a = plain.episode.log();
  const EpisodeLog& b = exposed.episode.log();
  ASSERT_EQ(a.rows(), b.rows());
  const int error = Column(a, "error_norm");
  int pose_columns = 0;
  for (const char* name : {"t_x_mm", "t_y_mm", "t_z_mm", "r_x_deg", "r_y_deg", "r_z_deg"}) {
    const int column = Column(a, name);
    if (column < 0) continue;
    ++pose_columns;
    for (int k = 0; k < a.rows(); ++k) EXPECT_EQ(b.value(k, column), a.value(k, column)) << name;
  }
  EXPECT_EQ(pose_columns, 6);
  for (int k = 0; k < a.rows(); ++k)
    EXPECT_NEAR(b.value(k, error), a.value(k, error), 1e-9 * a.value(k, error));
}

// On the arm in dynamic mode the subframes sit on the physics steps' states: with a 2-ms step and
// a 16-ms exposure in four subframes, at 2, 6, 10 and 14 ms before the capture. A twin episode
// with a control period of one physics step, driven by the same twist, renders the arm at every
// step on its own: the blurred frame is the mean of the twin's frames at those steps. Rendering
// the past leaves the motion as it was: the joints logged are those of the episode without blur.
TEST(CameraModelEpisodeTest, OnTheArmTheBlurFollowsThePhysicsSteps) {
  constexpr int kSteps = 3;
  constexpr int kStepsPerPeriod = 20;  // 0.04 s / 2 ms
  const std::vector<std::string> dynamic = {"motion.mode=dynamic", "control.period=0.04",
                                            "motion.timestep=0.002", "stop.max_iterations=10"};
  std::vector<std::string> blurred_sets = dynamic;
  blurred_sets.insert(blurred_sets.end(),
                      {"camera.exposure_s=0.016", "camera.exposure_subframes=4"});
  testing::LoadedEpisode blurred(kSpec, blurred_sets);
  testing::LoadedEpisode plain(kSpec, dynamic);
  testing::LoadedEpisode twin(kSpec, {"motion.mode=dynamic", "control.period=0.002",
                                      "motion.timestep=0.002", "stop.max_iterations=1000"});
  const Vector6d v_c = FixedTwist();
  blurred.episode.Reset();
  plain.episode.Reset();
  twin.episode.Reset();
  std::vector<GrayImage> twin_frames = {twin.episode.current_images().gray};
  for (int k = 0; k < kSteps; ++k) {
    blurred.episode.Step(&v_c);
    plain.episode.Step(&v_c);
    for (int step = 0; step < kStepsPerPeriod; ++step) {
      twin.episode.Step(&v_c);
      twin_frames.push_back(twin.episode.current_images().gray);
    }
  }
  const int now = kSteps * kStepsPerPeriod;
  GrayImage expected = GrayImage::Zero(twin_frames[0].rows(), twin_frames[0].cols());
  for (const int age_steps : {1, 3, 5, 7}) expected += twin_frames[now - age_steps];
  expected /= 4.0;
  const GrayImage& frame = blurred.episode.current_images().gray;
  EXPECT_LT((frame - expected).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_GT((frame - plain.episode.current_images().gray).cwiseAbs().mean(), 0.5);
  const EpisodeLog& with_blur = blurred.episode.log();
  const EpisodeLog& without = plain.episode.log();
  ASSERT_EQ(with_blur.rows(), without.rows());
  int compared = 0;
  for (int c = 0; c < static_cast<int>(without.columns().size()); ++c) {
    const std::string& name = without.columns()[c];
    if (name.rfind("q_", 0) != 0 && name.rfind("qdot_", 0) != 0) continue;
    ++compared;
    for (int k = 0; k < without.rows(); ++k) EXPECT_EQ(with_blur.value(k, c), without.value(k, c));
  }
  EXPECT_GE(compared, 12);
}

// The noise filter acts on the unweighted correction: `on` with the robust weighting is refused,
// naming where the key was given; `auto` leaves the filter off.
TEST(CameraModelEpisodeTest, TheNoiseFilterIsNotCombinedWithTheRobustWeighting) {
  try {
    testing::LoadedEpisode loaded(kSpec, {"features.robust=tukey", "control.noise_filter=on"});
    FAIL() << "accepted";
  } catch (const InputError& error) {
    EXPECT_EQ(error.field(), "control.noise_filter");
    EXPECT_EQ(error.file(), "--set");
  }
  EXPECT_NO_THROW(testing::LoadedEpisode(
      kSpec, {"features.robust=tukey", "control.noise_filter=auto", "camera.read_noise_gray=2"}));
}

// Frames two periods old: the law that acts on the late frame's correction as if it were now
// overshoots and rings (62 mm from the goal after 150 updates, measured); moved by the camera's
// motion since the capture, the correction brings the small case home as without latency (96
// updates, 0.023 mm). The stages alone, so that the law does the whole way (a registered start's
// move dead-reckons with the same measured motion).
TEST(CameraModelEpisodeTest, TheLawMovesALateFramesCorrectionByTheMotionSinceItsCapture) {
  const auto run = [](bool compensated) {
    testing::LoadedEpisode loaded(
        "scenes/cases/small-lwt-camera.yaml",
        {"camera.latency_periods=2", "stop.max_iterations=150", "schedule.registration=false",
         std::string("control.latency_compensation=") + (compensated ? "true" : "false")});
    return loaded.episode.Run();
  };
  const EpisodeResult compensated = run(true);
  EXPECT_TRUE(compensated.passed);
  EXPECT_EQ(compensated.outcome, Outcome::kConverged);
  const EpisodeResult uncompensated = run(false);
  EXPECT_FALSE(uncompensated.passed);
  EXPECT_GT(uncompensated.final_error.translation_mm.norm(), 10.0);
}

// The realistic camera (shot noise at 10 000 e-, read noise 2, 8 bits, one period of latency) with
// the default servo, which then filters its pose-error estimate over frames and takes I* as the
// mean of 16 exposures: the filter follows the camera's motion between the frames' captures, the
// law acts on its estimate undamped, and the stall rule waits for it to settle. The camera then
// wanders about the goal by the noise, a few tenths of a millimetre, and settles where the stall
// rule finds it: on seeds 1-20 the small case passes 0.5 mm / 0.05 deg per axis 17 times (the
// stages alone: 18), 9 of seeds 1-10 (the miss 0.71 mm); with the filter as first built,
// 1.7-3.1 mm, and without it (noise_filter off, one exposure of I*) 0.6-1.6.
TEST(CameraModelEpisodeTest, UnderRealisticNoiseAndLatencyTheDefaultServoPasses) {
  int passed = 0;
  for (int seed = 1; seed <= 10; ++seed) {
    testing::LoadedEpisode loaded(
        "scenes/cases/small-lwt-camera.yaml",
        {"seed=" + std::to_string(seed), "camera.full_well_e=10000", "camera.read_noise_gray=2",
         "camera.quantize=true", "camera.latency_periods=1", "pass.translation_mm=0.5",
         "pass.rotation_deg=0.05"});
    const EpisodeResult result = loaded.episode.Run();
    passed += result.passed;
    EXPECT_LT(result.final_error.translation_mm.cwiseAbs().maxCoeff(), 1.0)
        << seed << ": " << result.final_error.translation_mm.transpose() << " mm";
  }
  EXPECT_GE(passed, 8);
}

// The occluded small case (a plate of gray 0.3 over 30 % of the view once in, at 2 s) with the robust
// weighting and an auto-gain loop: the plate lowers the view's mean, the loop raises the gain of
// the whole frame in answer, and the rest of the view no longer matches I*. The servo that does
// not divide a global gain out ends off the goal (1.3 mm measured); the one that does reaches it
// (0.042 mm), as both do without the loop.
TEST(CameraModelEpisodeTest, OnlyAServoThatDividesOutAGainSurvivesAutoGainUnderAnOccluder) {
  const auto run = [](const std::string& illumination, const std::string& auto_gain) {
    testing::LoadedEpisode loaded("scenes/cases/small-lwt-camera-occluded.yaml",
                                  {"features.robust=tukey", "features.illumination=" + illumination,
                                   "camera.auto_gain_target=" + auto_gain});
    return loaded.episode.Run();
  };
  const auto worst_mm = [](const EpisodeResult& result) {
    return result.final_error.translation_mm.cwiseAbs().maxCoeff();
  };
  const EpisodeResult without_loop = run("none", "0");
  EXPECT_TRUE(without_loop.passed);  // the default criteria, 0.5 mm and 0.05 deg per axis
  const EpisodeResult uncompensated = run("none", "128");
  EXPECT_FALSE(uncompensated.passed);
  EXPECT_GT(worst_mm(uncompensated), 0.5);
  const EpisodeResult compensated = run("gain", "128");
  EXPECT_TRUE(compensated.passed);
  EXPECT_LT(worst_mm(compensated), 0.1);
}

// Allocations over four steady-state steps with the same outside twist.
int AllocationsOfFourSteps(const std::vector<std::string>& sets) {
  std::vector<std::string> all = sets;
  all.push_back("stop.max_iterations=20");
  testing::LoadedEpisode loaded(kSpec, all);
  Episode& episode = loaded.episode;
  episode.Reset();
  Vector6d v_c;
  v_c << 0.004, -0.003, 0.005, 0.01, -0.008, 0.006;
  for (int k = 0; k < 3; ++k) episode.Step(&v_c);
  pvsim::testing::AllocationGuard guard;
  for (int k = 0; k < 4; ++k) episode.Step(&v_c);
  return guard.allocations();
}

// What the GL driver allocates to draw one box more, over four frames of the home view: llvmpipe
// allocates inside each frame, and more inside a frame that draws an added box (how many depends
// on what the box covers: 2 a frame here).
int DriverAllocationsOfABoxInFourFrames() {
  testing::LoadedEpisode loaded(kSpec, {});
  render::RenderRequest request;
  render::RenderedImages images(loaded.world.intrinsics().width, loaded.world.intrinsics().height);
  request.boxes.reserve(1);
  world::WorldState state(loaded.world);
  int counts[2] = {0, 0};
  for (const int boxes : {0, 1}) {
    request.boxes.clear();
    if (boxes == 1) {
      render::SceneBox box;  // on the target, in the home camera's view
      box.w_T_box.translation() = state.TargetPose(loaded.world).translation();
      box.half_size = Eigen::Vector3d(0.05, 0.05, 0.05);
      request.boxes.push_back(box);
    }
    const auto render = [&] {
      loaded.renderer.Render(loaded.world.model(), state.data(), loaded.world.camera_id(),
                             request, images);
    };
    render();
    pvsim::testing::AllocationGuard guard;
    for (int frame = 0; frame < 4; ++frame) render();
    counts[boxes] = static_cast<int>(guard.allocations());
  }
  return counts[1] - counts[0];
}

// The renderer's GL driver (llvmpipe) allocates inside each frame, so the loop's count is not 0;
// the camera model and the robust weighting must add nothing to it, the occluder no more than the
// driver allocates for its box (its own part allocates nothing: OccluderRenderTest).
TEST(CameraModelEpisodeTest, TheCameraModelAddsNoAllocationToTheLoop) {
  ASSERT_TRUE(pvsim::testing::AllocationGuard::counter_installed());
  const int plain = AllocationsOfFourSteps({});
  const int with_camera = AllocationsOfFourSteps(
      {"camera.full_well_e=10000", "camera.read_noise_gray=2", "camera.quantize=true",
       "camera.latency_periods=2", "camera.distortion=[-0.2, 0.1, 0, 0, 0]",
       "camera.undistort=true", "camera.auto_gain_target=128"});
  EXPECT_EQ(with_camera, plain);
  // Nor the occluder (in the scene from the start) and the robust weighting.
  const int occluded = AllocationsOfFourSteps({"occluder.share=0.3", "occluder.enter_s=0"});
  EXPECT_GT(occluded, plain);  // it is drawn
  EXPECT_LE(occluded, plain + DriverAllocationsOfABoxInFourFrames());
  EXPECT_EQ(AllocationsOfFourSteps({"features.robust=tukey"}), plain);
  // A frame exposed over time renders 4 times (2 subframes × 2 bands): the driver allocates for
  // each render as for the plain one, and the shutter's own part adds nothing.
  const int exposed = AllocationsOfFourSteps({"camera.exposure_s=0.02", "camera.exposure_subframes=2",
                                              "camera.readout_s=0.02", "camera.readout_bands=2"});
  EXPECT_EQ(exposed, 4 * plain);
  // Nor the robust refits of a gain field.
  EXPECT_EQ(AllocationsOfFourSteps({"features.robust=tukey", "features.illumination=cubic"}),
            plain);
  // A camera that captures every other period renders half as often: fewer, never more.
  EXPECT_LT(AllocationsOfFourSteps({"camera.frame_every_periods=2"}), plain);
}

}  // namespace
}  // namespace pvsim::episode
