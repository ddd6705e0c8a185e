// Test helper for the CLI tests that make figures: a PNG file that decodes to a real picture.
#pragma once

#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <filesystem>
#include <string>

#include "cli/command_runner.h"

namespace pvsim::testing {

/// Expects a PNG (by its signature) that decodes to a picture of at least 300×200 px with some
/// content: axes, lines and text on a white background, not one flat colour.
inline void ExpectValidPng(const std::filesystem::path& path) {
  SCOPED_TRACE(path.string());
  ASSERT_TRUE(std::filesystem::is_regular_file(path));
  const std::string bytes = ReadFileText(path);
  ASSERT_GT(bytes.size(), 8u);
  EXPECT_EQ(bytes.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  const cv::Mat image = cv::imread(path.string(), cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(image.empty());
  EXPECT_GE(image.cols, 300);
  EXPECT_GE(image.rows, 200);
  cv::Scalar mean, deviation;
  cv::meanStdDev(image, mean, deviation);
  EXPECT_GT(deviation[0], 5.0);
}

}  // namespace pvsim::testing
