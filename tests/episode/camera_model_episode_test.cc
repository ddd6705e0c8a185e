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
  const std::vector<std::string> noise = {"camera.full_well_e=10000", "camera.read_noise_gray=2",
                                          "camera.quantize=true"};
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
  // A camera that captures every other period renders half as often: fewer, never more.
  EXPECT_LT(AllocationsOfFourSteps({"camera.frame_every_periods=2"}), plain);
}

}  // namespace
}  // namespace pvsim::episode
