// Tests of the MP4 encoder: FFmpeg decodes its file frame for frame, in order, and failures name
// the file.
#include "outputs/mp4_encoder.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <opencv2/videoio.hpp>

#include <filesystem>
#include <string>
#include <vector>

#include "core/errors.h"

namespace pvsim::outputs {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

constexpr int kWidth = 320;
constexpr int kHeight = 240;

// Frame k: a uniform gray of 20 + 20 k with a white square whose place moves with k.
cv::Mat NumberedFrame(int k) {
  cv::Mat frame(kHeight, kWidth, CV_8UC3, cv::Scalar::all(20 + 20 * k));
  frame(cv::Rect(10 + 20 * k, 100, 32, 32)).setTo(cv::Scalar::all(255));
  return frame;
}

class Mp4EncoderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    directory_ = fs::temp_directory_path() /
                 ("pvsim_mp4_test_" + std::to_string(::getpid()) + "_" +
                  ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(directory_);
    path_ = (directory_ / "video.mp4").string();
  }
  void TearDown() override {
    std::error_code error;
    fs::remove_all(directory_, error);
  }
  fs::path directory_;
  std::string path_;
};

TEST_F(Mp4EncoderTest, FfmpegDecodesEveryFrameInOrder) {
  constexpr int kFrames = 9;
  {
    Mp4Encoder encoder(path_, kWidth, kHeight, 10);
    EXPECT_EQ(encoder.codec(), "h264");  // Debian's FFmpeg has libx264
    for (int k = 0; k < kFrames; ++k) encoder.Write(NumberedFrame(k));
    encoder.Finish();
    EXPECT_EQ(encoder.frames(), kFrames);
  }
  cv::VideoCapture capture(path_, cv::CAP_FFMPEG);
  ASSERT_TRUE(capture.isOpened());
  EXPECT_EQ(capture.get(cv::CAP_PROP_FRAME_WIDTH), kWidth);
  EXPECT_EQ(capture.get(cv::CAP_PROP_FRAME_HEIGHT), kHeight);
  EXPECT_NEAR(capture.get(cv::CAP_PROP_FPS), 10.0, 1e-6);
  std::vector<cv::Mat> frames;
  for (cv::Mat frame; capture.read(frame);) frames.push_back(frame.clone());
  ASSERT_EQ(frames.size(), static_cast<std::size_t>(kFrames));
  for (int k = 0; k < kFrames; ++k) {
    SCOPED_TRACE(k);
    cv::Mat difference;
    cv::absdiff(frames[k], NumberedFrame(k), difference);
    EXPECT_LT(cv::mean(difference)[0], 2.0);  // this frame, not a neighbour (20 levels apart)
  }
}

TEST_F(Mp4EncoderTest, AFolderThatDoesNotExistIsAnErrorNamingTheFile) {
  const std::string path = (directory_ / "missing" / "video.mp4").string();
  try {
    Mp4Encoder encoder(path, kWidth, kHeight, 25);
    FAIL() << "expected InternalError";
  } catch (const InternalError& error) {
    EXPECT_THAT(error.what(), HasSubstr("video " + path + ": creating the file failed"));
  }
}

TEST_F(Mp4EncoderTest, AFullDiskIsAnErrorNamingTheFile) {
  // /dev/full accepts the open and fails every write with ENOSPC.
  try {
    Mp4Encoder encoder("/dev/full", kWidth, kHeight, 25);
    for (int k = 0; k < 60; ++k) encoder.Write(NumberedFrame(k % 10));
    encoder.Finish();
    FAIL() << "expected InternalError";
  } catch (const InternalError& error) {
    EXPECT_THAT(error.what(), HasSubstr("video /dev/full: "));
    EXPECT_THAT(error.what(), HasSubstr("No space left on device"));
  }
}

}  // namespace
}  // namespace pvsim::outputs
