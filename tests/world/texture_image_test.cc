// Tests of the texture reader: its pixels are OpenCV's for every kind of PNG OpenCV writes and for
// a JPEG (an independent decoder of the same files).
#include "world/texture_image.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace pvsim::world {
namespace {

std::string TemporaryImage(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("pvsim_texture_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

// OpenCV's reading of `path` in the texture's RGB order.
cv::Mat OpenCvRgb(const std::string& path) {
  cv::Mat rgb;
  cv::cvtColor(cv::imread(path, cv::IMREAD_COLOR), rgb, cv::COLOR_BGR2RGB);
  return rgb;
}

TEST(TextureImageTest, EveryKindOfPngAndAJpegReadAsOpenCvReadsThem) {
  cv::Mat pattern(37, 53, CV_8UC4);
  cv::randu(pattern, 0, 256);
  cv::Mat gray;
  cv::cvtColor(pattern, gray, cv::COLOR_BGRA2GRAY);
  cv::Mat bgr;
  cv::cvtColor(pattern, bgr, cv::COLOR_BGRA2BGR);
  cv::Mat bgr16;
  bgr.convertTo(bgr16, CV_16U, 257.0, 3.0);
  cv::Mat gray16;
  gray.convertTo(gray16, CV_16U, 251.0);
  struct Case {
    std::string name;
    cv::Mat image;
    std::vector<int> parameters;
  };
  const std::vector<Case> cases = {
      {"gray.png", gray, {}},          {"rgb.png", bgr, {}},
      {"rgba.png", pattern, {}},       {"rgb16.png", bgr16, {}},
      {"gray16.png", gray16, {}},      {"bilevel.png", gray, {cv::IMWRITE_PNG_BILEVEL, 1}},
      {"rgb.jpg", bgr, {cv::IMWRITE_JPEG_QUALITY, 80}},
  };
  for (const Case& kind : cases) {
    SCOPED_TRACE(kind.name);
    const std::string path = TemporaryImage(kind.name);
    ASSERT_TRUE(cv::imwrite(path, kind.image, kind.parameters));
    const cv::Mat expected = OpenCvRgb(path);
    const cv::Mat read = ReadTextureImage(path, "run.yaml");
    std::filesystem::remove(path);
    ASSERT_EQ(read.type(), CV_8UC3);
    ASSERT_EQ(read.size(), expected.size());
    EXPECT_EQ(cv::norm(read, expected, cv::NORM_INF), 0.0);
  }
}

}  // namespace
}  // namespace pvsim::world
