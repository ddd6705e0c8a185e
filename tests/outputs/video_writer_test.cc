// Tests of the episode video: layout, frame count and timing, and that each panel shows what was
// rendered.
#include "outputs/video_writer.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <cmath>
#include <csignal>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "core/errors.h"
#include "episode/episode_runner.h"
#include "spec/spec_loader.h"
#include "spec/stage_options.h"

namespace pvsim::outputs {
namespace {

namespace fs = std::filesystem;

// Peak signal-to-noise ratio of two 8-bit images of one size, dB (infinite when equal).
double Psnr(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat a64, b64;
  a.convertTo(a64, CV_64F);
  b.convertTo(b64, CV_64F);
  const cv::Mat difference = a64 - b64;
  const double mse = cv::mean(difference.mul(difference))[0];
  return mse == 0.0 ? INFINITY : 10.0 * std::log10(255.0 * 255.0 / mse);
}

cv::Mat ToMat8(const GrayImage& image) {
  cv::Mat out;
  cv::Mat(static_cast<int>(image.rows()), static_cast<int>(image.cols()), CV_64F,
          const_cast<double*>(image.data()))
      .convertTo(out, CV_8U);
  return out;
}

// One panel of a decoded BGR frame, as the gray level (the blue channel of a gray panel) or BGR.
cv::Mat Panel(const cv::Mat& frame, const VideoLayout& layout, int index) {
  return frame(
             cv::Rect(layout.PanelOrigin(index), cv::Size(layout.panel_width, layout.panel_height)))
      .clone();
}

cv::Mat GrayPanel(const cv::Mat& frame, const VideoLayout& layout, int index) {
  cv::Mat gray;
  cv::cvtColor(Panel(frame, layout, index), gray, cv::COLOR_BGR2GRAY);
  return gray;
}

// While it lives, writes past `bytes` of a file fail with EFBIG (SIGXFSZ ignored) in this process.
class FileSizeLimit {
 public:
  explicit FileSizeLimit(rlim_t bytes) {
    getrlimit(RLIMIT_FSIZE, &saved_);
    previous_handler_ = std::signal(SIGXFSZ, SIG_IGN);
    rlimit limit = saved_;
    limit.rlim_cur = bytes;
    setrlimit(RLIMIT_FSIZE, &limit);
  }
  ~FileSizeLimit() {
    setrlimit(RLIMIT_FSIZE, &saved_);
    std::signal(SIGXFSZ, previous_handler_);
  }
  FileSizeLimit(const FileSizeLimit&) = delete;
  FileSizeLimit& operator=(const FileSizeLimit&) = delete;

 private:
  rlimit saved_{};
  void (*previous_handler_)(int) = nullptr;
};

// Records what the episode shows each observer, then passes the view on to the video writer.
class RecordingObserver : public episode::EpisodeObserver {
 public:
  RecordingObserver(const world::World& world, episode::EpisodeObserver& next)
      : world_(world), next_(next) {}
  void OnIteration(const episode::IterationView& view) override {
    const world::JointVector q = world::ArmJointPositions(world_, view.data);
    joints.push_back(q);
    images.push_back(view.current->gray);
    next_.OnIteration(view);
  }
  std::vector<world::JointVector> joints;  // the arm as each observer call saw it
  std::vector<GrayImage> images;           // I of each iteration

 private:
  const world::World& world_;
  episode::EpisodeObserver& next_;
};

class VideoWriterTest : public ::testing::Test {
 protected:
  void Build(const std::vector<std::string>& sets) {
    spec_ = spec::LoadSpec("", sets, PVSIM_SOURCE_DIR);
    layout_ = MakeVideoLayout(spec_.video, spec_.camera.width, spec_.camera.height);
    world_ = std::make_unique<world::World>(
        spec::MakeWorldOptions(spec_, layout_.panel_width, layout_.panel_height));
    renderer_ = std::make_unique<render::Renderer>(world_->model());
    episode_ = std::make_unique<episode::Episode>(spec_, *world_, *renderer_);
    directory_ = fs::temp_directory_path() /
                 ("pvsim_video_test_" + std::to_string(::getpid()) + "_" +
                  ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(directory_);
    path_ = (directory_ / "video.mp4").string();
  }
  void TearDown() override {
    std::error_code error;
    if (!directory_.empty()) fs::remove_all(directory_, error);
  }

  // Renders camera `camera_id` with the arm at `q` under the scene's nominal lights (the wrist
  // camera with the episode's lens blur).
  render::RenderedImages RenderAt(const world::JointVector& q, int camera_id, int width, int height,
                                  bool rgb) {
    world::WorldState state(*world_);
    state.SetJointPositions(*world_, q);
    render::RenderedImages images(width, height);
    render::RenderRequest request;
    request.gray = !rgb;
    request.rgb = rgb;
    request.psf_sigma_px =
        rgb ? 0.0 : spec_.camera.psf_sigma_px;  // the episode's wrist camera; outside: sharp
    renderer_->Render(world_->model(), state.data(), camera_id, request, images);
    return images;
  }

  spec::EpisodeSpec spec_;
  VideoLayout layout_;
  std::unique_ptr<world::World> world_;
  std::unique_ptr<render::Renderer> renderer_;
  std::unique_ptr<episode::Episode> episode_;
  fs::path directory_;
  std::string path_;
};

TEST(VideoLayoutTest, PanelsKeepTheCameraAspectAndEverySizeIsEven) {
  spec::VideoSpec video;
  video.width = 640;
  const VideoLayout layout = MakeVideoLayout(video, 320, 240);
  EXPECT_EQ(layout.panel_width, 320);
  EXPECT_EQ(layout.panel_height, 240);
  EXPECT_EQ(layout.frame_width, 640);
  EXPECT_EQ(layout.frame_height,
            2 * (layout.caption_height + layout.panel_height) + layout.strip_height);
  EXPECT_EQ(layout.PanelOrigin(0), cv::Point(0, layout.caption_height));
  EXPECT_EQ(layout.PanelOrigin(3), cv::Point(320, 2 * layout.caption_height + layout.panel_height));

  video.width = 500;  // 250 × 187.5 px panels: rounded to an even height
  const VideoLayout odd = MakeVideoLayout(video, 320, 240);
  EXPECT_EQ(odd.panel_width, 250);
  EXPECT_EQ(odd.panel_height % 2, 0);
  EXPECT_NEAR(odd.panel_height, 187.5, 1.0);
  EXPECT_EQ(odd.frame_height % 2, 0);

  video.width = 641;
  EXPECT_THROW(MakeVideoLayout(video, 320, 240), InternalError);
}

TEST_F(VideoWriterTest, WritesTheRequestedFramesSizeAndRate) {
  Build({"stop.max_iterations=10", "video.every=3", "video.fps=12", "video.width=480"});
  VideoWriter writer(path_, spec_.video, *world_, *renderer_, episode_->scenario());
  const episode::EpisodeResult result = episode_->Run(&writer);
  writer.Close();
  ASSERT_EQ(result.iterations, 10);
  // Iterations 0, 3, 6, 9 and the last one, 10.
  EXPECT_EQ(writer.frames_written(), 5);

  cv::VideoCapture capture(path_, cv::CAP_FFMPEG);
  ASSERT_TRUE(capture.isOpened());
  EXPECT_EQ(capture.get(cv::CAP_PROP_FRAME_WIDTH), 480);
  EXPECT_EQ(capture.get(cv::CAP_PROP_FRAME_HEIGHT), layout_.frame_height);
  EXPECT_NEAR(capture.get(cv::CAP_PROP_FPS), 12.0, 1e-6);
  int frames = 0;
  cv::Mat frame;
  while (capture.read(frame)) ++frames;
  EXPECT_EQ(frames, 5);
  EXPECT_THAT(writer.codec(), ::testing::AnyOf("h264", "mpeg4"));
}

TEST_F(VideoWriterTest, PanelsShowTheRenderedImagesOfEachIteration) {
  Build({"stop.max_iterations=6"});
  VideoWriter writer(path_, spec_.video, *world_, *renderer_, episode_->scenario());
  RecordingObserver recorder(*world_, writer);
  const episode::EpisodeResult result = episode_->Run(&recorder);
  writer.Close();
  ASSERT_EQ(result.iterations, 6);
  ASSERT_EQ(writer.frames_written(), 7);
  const Intrinsics& k = world_->intrinsics();
  ASSERT_EQ(layout_.panel_width, k.width);  // the default video: panels at the camera's size
  ASSERT_EQ(layout_.panel_height, k.height);

  // The start image, rendered independently of the episode, and the desired image.
  const cv::Mat start = ToMat8(
      RenderAt(episode_->scenario().start.q, world_->camera_id(), k.width, k.height, false).gray);
  const cv::Mat desired = ToMat8(episode_->desired_image());
  const int outside_id = mj_name2id(world_->model(), mjOBJ_CAMERA, kOutsideCameraName);
  ASSERT_GE(outside_id, 0);

  cv::VideoCapture capture(path_, cv::CAP_FFMPEG);
  ASSERT_TRUE(capture.isOpened());
  std::vector<cv::Mat> frames;
  for (cv::Mat frame; capture.read(frame);) frames.push_back(frame.clone());
  ASSERT_EQ(frames.size(), 7u);

  EXPECT_GE(Psnr(GrayPanel(frames[0], layout_, 0), start), 35.0);
  for (int f : {0, 3, 6}) {
    SCOPED_TRACE(f);
    EXPECT_GE(Psnr(GrayPanel(frames[f], layout_, 0), ToMat8(recorder.images[f])), 35.0);
    EXPECT_GE(Psnr(GrayPanel(frames[f], layout_, 1), desired), 35.0);
    // The error panel is (I − I* + 255)/2 of that iteration.
    cv::Mat expected_error;
    cv::addWeighted(ToMat8(recorder.images[f]), 0.5, desired, -0.5, 127.5, expected_error, CV_8U);
    EXPECT_GE(Psnr(GrayPanel(frames[f], layout_, 2), expected_error), 35.0);
  }
  // The wrist image differs from the desired one at the start, so the panels are not all alike.
  EXPECT_LT(Psnr(GrayPanel(frames[0], layout_, 0), desired), 30.0);

  // Observers run after the motion advanced: the arm seen at call k − 1 renders the wrist image of
  // iteration k (VideoWriter relies on this for the outside view) ...
  for (int f = 1; f <= 6; ++f) {
    SCOPED_TRACE(f);
    const GrayImage rendered =
        RenderAt(recorder.joints[f - 1], world_->camera_id(), k.width, k.height, false).gray;
    EXPECT_LT((rendered - recorder.images[f]).cwiseAbs().maxCoeff(), 1.0);
  }
  // ... and the outside panel of frame k shows that arm (frame 0: the start joint angles).
  const auto outside_at = [&](const world::JointVector& q) {
    render::RenderedImages view =
        RenderAt(q, outside_id, layout_.panel_width, layout_.panel_height, true);
    cv::Mat rgb(view.height, view.width, CV_8UC3, view.rgb.data()), bgr;
    cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
    return bgr;
  };
  const auto outside_psnr = [&](int f, const world::JointVector& q) {
    return Psnr(Panel(frames[f], layout_, 3).reshape(1), outside_at(q).reshape(1));
  };
  // The desired-centre marker is not in these renders; it covers a few pixels only.
  EXPECT_GE(outside_psnr(0, episode_->scenario().start.q), 30.0);
  EXPECT_GE(outside_psnr(4, recorder.joints[3]), 30.0);
  EXPECT_GE(outside_psnr(6, recorder.joints[5]), 30.0);
}

TEST_F(VideoWriterTest, TheOutsideViewIsRenderedAgainOnlyWhenTheSceneMoves) {
  Build({});
  VideoWriter writer(path_, spec_.video, *world_, *renderer_, episode_->scenario());
  const Intrinsics& k = world_->intrinsics();
  world::JointVector q = episode_->scenario().start.q;
  const render::RenderedImages current = RenderAt(q, world_->camera_id(), k.width, k.height, false);
  const GrayImage desired = episode_->desired_image();
  world::UniqueMjModel lights(mj_copyModel(nullptr, world_->model()));
  world::WorldState state(*world_);
  state.SetJointPositions(*world_, q);
  episode::IterationRecord record;
  episode::IterationView view;
  view.record = &record;
  view.current = &current;
  view.desired = &desired;
  view.model = lights.get();
  view.data = state.data();
  // Each call composes a frame and takes the outside view of the next one from `state`.
  const auto frame = [&](int iteration) {
    record.servo.iteration = iteration;
    record.final = iteration == 5;
    writer.OnIteration(view);
    return writer.outside_renders();
  };
  EXPECT_EQ(frame(0), 1);  // the start state, which `state` still is
  EXPECT_EQ(frame(1), 1);
  q[0] += 0.5e-3;  // rad: the wrist, ≈ 1 m out, moves by ≈ 0.5 mm
  state.SetJointPositions(*world_, q);
  EXPECT_EQ(frame(2), 2);
  q[0] += 0.02e-3;  // ≈ 0.02 mm: the same view
  state.SetJointPositions(*world_, q);
  EXPECT_EQ(frame(3), 2);
  lights->light_diffuse[0] += 0.01f;  // a light edit (the varying presets)
  EXPECT_EQ(frame(4), 3);
  EXPECT_EQ(frame(5), 3);
  writer.Close();
  EXPECT_EQ(writer.frames_written(), 6);
}

TEST_F(VideoWriterTest, WritingTheVideoDoesNotChangeTheEpisode) {
  Build({"stop.max_iterations=8"});
  const episode::EpisodeResult plain = episode_->Run();
  const std::string plain_log = episode_->log().ToCsv();
  episode::Episode again(spec_, *world_, *renderer_);
  VideoWriter writer(path_, spec_.video, *world_, *renderer_, again.scenario());
  const episode::EpisodeResult filmed = again.Run(&writer);
  writer.Close();
  EXPECT_EQ(again.log().ToCsv(), plain_log);
  EXPECT_EQ(filmed.outcome, plain.outcome);
  EXPECT_EQ(filmed.iterations, plain.iterations);
}

TEST_F(VideoWriterTest, AnEncoderThreadFailureSurfacesAtCloseWithoutStoppingTheEpisode) {
  Build({"stop.max_iterations=40"});
  const episode::EpisodeResult plain = episode_->Run();
  episode::Episode again(spec_, *world_, *renderer_);
  // The header fits; the first 32-kB block of frames that the muxer writes does not.
  const FileSizeLimit limit(8 * 1024);
  VideoWriter writer(path_, spec_.video, *world_, *renderer_, again.scenario());
  const episode::EpisodeResult filmed = again.Run(&writer);
  EXPECT_EQ(filmed.iterations, plain.iterations);  // the loop was neither stopped nor held up
  EXPECT_EQ(writer.frames_written(), plain.iterations + 1);
  try {
    writer.Close();
    FAIL() << "expected InternalError";
  } catch (const InternalError& error) {
    // "writing failed after k frames" comes from the encoder thread (Close's flush says otherwise).
    EXPECT_THAT(error.what(), ::testing::HasSubstr("video " + path_ + ": writing failed after "));
    EXPECT_THAT(error.what(), ::testing::HasSubstr("File too large"));
  }
}

TEST_F(VideoWriterTest, RejectsABufferTooSmallForThePanels) {
  spec_ = spec::LoadSpec("", {"video.width=1280"}, PVSIM_SOURCE_DIR);
  world_ = std::make_unique<world::World>(
      spec::MakeWorldOptions(spec_));  // 320×240 buffer, 640×480 panels
  renderer_ = std::make_unique<render::Renderer>(world_->model());
  const episode::Episode episode(spec_, *world_, *renderer_);
  EXPECT_THROW(VideoWriter("/tmp/unused.mp4", spec_.video, *world_, *renderer_, episode.scenario()),
               InternalError);
}

}  // namespace
}  // namespace pvsim::outputs
