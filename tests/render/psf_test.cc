// The PSF's blur and the luma against plain loops written from their definitions and against
// OpenCV's Gaussian, for every vector-instruction variant this CPU runs, at image sizes that are
// not whole vectors and narrower than the kernel.
#include "render/psf.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

#include "core/errors.h"

namespace pvsim::render {
namespace {

std::vector<std::uint8_t> RandomRgba(int width, int height, unsigned seed) {
  std::mt19937 random(seed);
  std::uniform_int_distribution<int> byte(0, 255);
  std::vector<std::uint8_t> rgba(static_cast<std::size_t>(4) * width * height);
  for (std::uint8_t& value : rgba) value = static_cast<std::uint8_t>(byte(random));
  return rgba;
}

// The luma of GL's bottom-up rows, top row first, one pixel at a time.
std::vector<double> PlainLuma(const std::vector<std::uint8_t>& rgba, int width, int height) {
  std::vector<double> gray(static_cast<std::size_t>(width) * height);
  for (int row = 0; row < height; ++row) {
    for (int u = 0; u < width; ++u) {
      const std::uint8_t* pixel =
          &rgba[4 * (static_cast<std::size_t>(height - 1 - row) * width + u)];
      gray[static_cast<std::size_t>(row) * width + u] =
          0.299 * pixel[0] + 0.587 * pixel[1] + 0.114 * pixel[2];
    }
  }
  return gray;
}

int ReflectIndex(int i, int n) {
  if (n == 1) return 0;
  while (i < 0 || i >= n) i = i < 0 ? -i : 2 * (n - 1) - i;
  return i;
}

// The separable Gaussian as its definition reads: taps from -r to r, rows then columns.
std::vector<double> PlainBlur(const std::vector<double>& image, int width, int height,
                              double sigma) {
  const int radius = static_cast<int>(std::ceil(3.0 * sigma));
  std::vector<double> kernel(2 * radius + 1);
  double total = 0.0;
  for (int i = -radius; i <= radius; ++i)
    total += kernel[i + radius] = std::exp(-0.5 * i * i / (sigma * sigma));
  for (double& tap : kernel) tap /= total;
  std::vector<double> rows(image.size()), out(image.size());
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      double sum = 0.0;
      for (int i = -radius; i <= radius; ++i)
        sum += kernel[i + radius] *
               image[static_cast<std::size_t>(v) * width + ReflectIndex(u + i, width)];
      rows[static_cast<std::size_t>(v) * width + u] = sum;
    }
  }
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      double sum = 0.0;
      for (int i = -radius; i <= radius; ++i)
        sum += kernel[i + radius] *
               rows[static_cast<std::size_t>(ReflectIndex(v + i, height)) * width + u];
      out[static_cast<std::size_t>(v) * width + u] = sum;
    }
  }
  return out;
}

std::vector<VectorInstructions> SupportedVariants() {
  std::vector<VectorInstructions> variants;
  for (VectorInstructions instructions :
       {VectorInstructions::kBaseline, VectorInstructions::kAvx2, VectorInstructions::kAvx512}) {
    if (Supports(instructions)) variants.push_back(instructions);
  }
  return variants;
}

struct Size {
  int width;
  int height;
};

TEST(GaussianPsfTest, EveryVariantGivesThePlainLoopsBits) {
  const Size sizes[] = {{320, 240}, {77, 41}, {8, 9}, {5, 3}, {1, 1}, {1, 30}, {30, 1}};
  for (VectorInstructions instructions : SupportedVariants()) {
    GaussianPsf psf(instructions);
    for (double sigma : {0.7, 2.0, 2.5, 5.0}) {
      for (const Size& size : sizes) {
        SCOPED_TRACE(testing::Message() << "variant " << static_cast<int>(instructions) << " sigma "
                                        << sigma << " " << size.width << " x " << size.height);
        const std::vector<std::uint8_t> rgba = RandomRgba(size.width, size.height, 7);
        const std::vector<double> expected =
            PlainBlur(PlainLuma(rgba, size.width, size.height), size.width, size.height, sigma);
        psf.Prepare(sigma, size.width);
        std::vector<double> image(expected.size(), -1.0);
        psf.BlurLuma(rgba.data(), size.width, size.height, image.data());
        EXPECT_EQ(image, expected) << "the luma and the blur in one pass";
        std::vector<double> in_place = PlainLuma(rgba, size.width, size.height);
        psf.BlurInPlace(in_place.data(), size.width, size.height);
        EXPECT_EQ(in_place, expected) << "the gray image blurred where it is";
      }
    }
  }
}

TEST(GaussianPsfTest, IsOpenCvsGaussian) {
  const int width = 97, height = 64;
  const std::vector<std::uint8_t> rgba = RandomRgba(width, height, 11);
  std::vector<double> gray = PlainLuma(rgba, width, height);
  for (double sigma : {0.7, 2.0, 3.3}) {
    GaussianPsf psf;
    psf.Prepare(sigma, width);
    std::vector<double> image(gray.size());
    psf.BlurLuma(rgba.data(), width, height, image.data());
    const int ksize = 2 * static_cast<int>(std::ceil(3.0 * sigma)) + 1;
    std::vector<double> expected(gray.size());
    const cv::Mat source(height, width, CV_64F, gray.data());
    cv::Mat target(height, width, CV_64F, expected.data());
    cv::GaussianBlur(source, target, cv::Size(ksize, ksize), sigma, sigma, cv::BORDER_REFLECT_101);
    double worst = 0.0;
    for (std::size_t i = 0; i < image.size(); ++i)
      worst = std::max(worst, std::abs(image[i] - expected[i]));
    EXPECT_LT(worst, 1e-9) << "sigma " << sigma;
  }
}

TEST(GaussianPsfTest, LumaIsBt601OfTheFlippedRows) {
  const int width = 13, height = 4;
  const std::vector<std::uint8_t> rgba = RandomRgba(width, height, 3);
  std::vector<double> gray(static_cast<std::size_t>(width) * height);
  LumaOfRgbaRows(rgba.data(), width, height, gray.data());
  EXPECT_EQ(gray, PlainLuma(rgba, width, height));
  // The top row is GL's last: its first pixel's bytes start at 4 * width * (height - 1).
  const std::uint8_t* top_left = &rgba[4 * width * (height - 1)];
  EXPECT_DOUBLE_EQ(gray[0], 0.299 * top_left[0] + 0.587 * top_left[1] + 0.114 * top_left[2]);
}

TEST(GaussianPsfTest, ChangingSigmaAndWidthKeepsTheBits) {
  // One PSF object through a sequence of sigmas and sizes gives what a fresh one gives each time.
  GaussianPsf reused;
  const Size sizes[] = {{40, 30}, {200, 20}, {17, 50}};
  for (double sigma : {2.0, 4.5, 1.0}) {
    for (const Size& size : sizes) {
      const std::vector<std::uint8_t> rgba = RandomRgba(size.width, size.height, 5);
      reused.Prepare(sigma, size.width);
      GaussianPsf fresh;
      fresh.Prepare(sigma, size.width);
      std::vector<double> a(static_cast<std::size_t>(size.width) * size.height), b(a.size());
      reused.BlurLuma(rgba.data(), size.width, size.height, a.data());
      fresh.BlurLuma(rgba.data(), size.width, size.height, b.data());
      EXPECT_EQ(a, b) << "sigma " << sigma << " width " << size.width;
    }
  }
}

TEST(GaussianPsfTest, RefusesWhatItCannotBlur) {
  GaussianPsf psf;
  std::vector<double> image(100, 0.0);
  EXPECT_THROW(psf.BlurInPlace(image.data(), 10, 10), InternalError) << "before Prepare";
  EXPECT_THROW(psf.Prepare(22.0, 10), InternalError) << "more taps than kMaxRadius";
  EXPECT_THROW(psf.Prepare(0.0, 10), InternalError);
  EXPECT_THROW(psf.Prepare(1e300, 10), InternalError)
      << "refused before its radius overflows an int";
  EXPECT_THROW(psf.Prepare(std::nan(""), 10), InternalError);
  psf.Prepare(1.0, 10);
  std::vector<double> wide(200, 0.0);
  EXPECT_THROW(psf.BlurInPlace(wide.data(), 20, 10), InternalError) << "wider than prepared";
}

}  // namespace
}  // namespace pvsim::render
