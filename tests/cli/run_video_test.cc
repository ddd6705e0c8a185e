// `pvsim run --video` as a user meets it: a playable MP4 of the requested size, rate and frame
// count, and the same episode (log.csv) as without --video.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <opencv2/videoio.hpp>

#include <filesystem>
#include <map>
#include <memory>
#include <sstream>
#include <string>

#include "cli/command_runner.h"
#include "outputs/video_writer.h"
#include "spec/episode_spec.h"

namespace pvsim::cli {
namespace {

namespace fs = std::filesystem;
using testing::CommandOutput;
using testing::PvsimBinary;
using testing::ReadFileText;
using testing::RunCommand;
using testing::TemporaryFolder;

constexpr int kIterations = 12;
constexpr int kEvery = 2;
constexpr int kFps = 10;
constexpr int kWidth = 480;

class RunVideoTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    folder_ = std::make_unique<TemporaryFolder>("run_video_test");
    const std::string common =
        " --quiet --set stop.max_iterations=" + std::to_string(kIterations) + " --out ";
    plain_ = RunCommand(PvsimBinary() + " run" + common + (*folder_ / "plain"));
    filmed_ =
        RunCommand(PvsimBinary() + " run --video --set video.every=" + std::to_string(kEvery) +
                   " --set video.fps=" + std::to_string(kFps) +
                   " --set video.width=" + std::to_string(kWidth) + common + (*folder_ / "filmed"));
  }
  static void TearDownTestSuite() { folder_.reset(); }

  void SetUp() override {
    // Both ran (0: passed, 1: failed its pass criteria); 2 would be an error.
    ASSERT_TRUE(plain_.exit_code == 0 || plain_.exit_code == 1) << plain_.err;
    ASSERT_TRUE(filmed_.exit_code == 0 || filmed_.exit_code == 1) << filmed_.err;
  }

  static std::string Path(const std::string& run, const std::string& file) {
    return (folder_->path() / run / file).string();
  }

  // Frames of the filmed run: every kEvery-th iteration and always the last one.
  static int ExpectedFrames() {
    const int iterations = nlohmann::json::parse(ReadFileText(Path("filmed", "summary.json")))
                               .at("iterations")
                               .get<int>();
    return iterations / kEvery + 1 + (iterations % kEvery != 0 ? 1 : 0);
  }

  static int ExpectedHeight() {
    spec::VideoSpec video;
    video.width = kWidth;
    return outputs::MakeVideoLayout(video, 320, 240).frame_height;
  }

  static std::unique_ptr<TemporaryFolder> folder_;
  static CommandOutput plain_;
  static CommandOutput filmed_;
};

std::unique_ptr<TemporaryFolder> RunVideoTest::folder_;
CommandOutput RunVideoTest::plain_;
CommandOutput RunVideoTest::filmed_;

TEST_F(RunVideoTest, VideoOpensWithTheRequestedFramesSizeAndRate) {
  ASSERT_TRUE(fs::is_regular_file(Path("filmed", "video.mp4")));
  EXPECT_FALSE(fs::exists(Path("plain", "video.mp4")));
  cv::VideoCapture capture(Path("filmed", "video.mp4"), cv::CAP_FFMPEG);
  ASSERT_TRUE(capture.isOpened());
  EXPECT_EQ(capture.get(cv::CAP_PROP_FRAME_WIDTH), kWidth);
  EXPECT_EQ(capture.get(cv::CAP_PROP_FRAME_HEIGHT), ExpectedHeight());
  EXPECT_NEAR(capture.get(cv::CAP_PROP_FPS), kFps, 1e-6);
  int frames = 0;
  for (cv::Mat frame; capture.read(frame);) {
    EXPECT_EQ(frame.cols, kWidth);
    ++frames;
  }
  EXPECT_EQ(frames, ExpectedFrames());
}

TEST_F(RunVideoTest, FfprobeAgreesWithTheRequest) {
  if (RunCommand("command -v ffprobe").exit_code != 0) GTEST_SKIP() << "ffprobe is not installed";
  const CommandOutput probe = RunCommand(
      "ffprobe -v error -select_streams v:0 -count_frames -show_entries "
      "stream=codec_name,width,height,r_frame_rate,nb_read_frames -of default=noprint_wrappers=1 "
      "'" +
      Path("filmed", "video.mp4") + "'");
  ASSERT_EQ(probe.exit_code, 0) << probe.err;
  std::map<std::string, std::string> fields;
  std::istringstream lines(probe.out);
  for (std::string line; std::getline(lines, line);) {
    const std::size_t equals = line.find('=');
    if (equals != std::string::npos) fields[line.substr(0, equals)] = line.substr(equals + 1);
  }
  EXPECT_TRUE(fields["codec_name"] == "h264" || fields["codec_name"] == "mpeg4")
      << fields["codec_name"];
  EXPECT_EQ(fields["width"], std::to_string(kWidth));
  EXPECT_EQ(fields["height"], std::to_string(ExpectedHeight()));
  EXPECT_EQ(fields["r_frame_rate"], std::to_string(kFps) + "/1");
  EXPECT_EQ(fields["nb_read_frames"], std::to_string(ExpectedFrames()));
}

TEST_F(RunVideoTest, VideoDoesNotChangeTheEpisode) {
  const std::string plain_log = ReadFileText(Path("plain", "log.csv"));
  ASSERT_FALSE(plain_log.empty());
  EXPECT_EQ(ReadFileText(Path("filmed", "log.csv")), plain_log);
  const nlohmann::json plain = nlohmann::json::parse(ReadFileText(Path("plain", "summary.json")));
  const nlohmann::json filmed = nlohmann::json::parse(ReadFileText(Path("filmed", "summary.json")));
  for (const char* key : {"outcome", "passed", "iterations", "final_error", "feature_error_norm"}) {
    EXPECT_EQ(filmed.at(key), plain.at(key)) << key;
  }
}

TEST_F(RunVideoTest, AnInterruptedRunPublishesAPlayableVideoOfEveryIteration) {
  if (RunCommand("command -v ffprobe").exit_code != 0) GTEST_SKIP() << "ffprobe is not installed";
  // Stop rules that never fire: only the signal ends the episode, with frames still queued.
  const fs::path out = folder_->path() / "interrupted";
  const CommandOutput result =
      RunCommand(PvsimBinary() +
                 " run --quiet --video --set motion.mode=camera --set stop.max_iterations=1000000"
                 " --set stop.error_threshold=0 --set stop.min_step_mm=0 --set stop.min_step_deg=0"
                 " --set stop.stagnation_window=1000000 --set stop.stall_window=1000000 --out " +
                 out.string() + " & pid=$!; sleep 4; kill -INT $pid; wait $pid; echo $?");
  EXPECT_EQ(result.out, "1\n") << result.err;
  const nlohmann::json summary = nlohmann::json::parse(ReadFileText(out / "summary.json"));
  ASSERT_EQ(summary.at("outcome"), "interrupted");
  const CommandOutput probe = RunCommand(
      "ffprobe -v error -select_streams v:0 -count_frames -show_entries stream=nb_read_frames "
      "-of default=noprint_wrappers=1:nokey=1 '" +
      (out / "video.mp4").string() + "'");
  ASSERT_EQ(probe.exit_code, 0) << probe.err;
  EXPECT_EQ(probe.out, std::to_string(summary.at("iterations").get<int>() + 1) + "\n");
  fs::remove_all(out);  // LeavesOnlyPublishedRunDirectories counts the suite's own two
}

TEST_F(RunVideoTest, LeavesOnlyPublishedRunDirectories) {
  int entries = 0;
  for (const fs::directory_entry& entry : fs::directory_iterator(folder_->path())) {
    EXPECT_TRUE(entry.path().filename() == "plain" || entry.path().filename() == "filmed")
        << entry.path();
    ++entries;
  }
  EXPECT_EQ(entries, 2);
}

}  // namespace
}  // namespace pvsim::cli
