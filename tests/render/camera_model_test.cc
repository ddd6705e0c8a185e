// The camera model against independent checks: the noise's sample mean and variance against the
// sensor model's, the shot noise's zero counts against Poisson's, the lens's remap against
// OpenCV's projectPoints, the delayed frames' order, and no allocation once sized.
#define EIGEN_RUNTIME_NO_MALLOC
#include "support/allocation_guard.h"

#include "render/camera_model.h"
#include "render/shutter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <vector>

PVSIM_INSTALL_ALLOCATION_COUNTER();

namespace pvsim::render {
namespace {

Intrinsics ThesisIntrinsics() {
  return Intrinsics::FromFovy(320, 240, 2.0 * std::atan(120.0 / 870.0));
}

struct SampleMoments {
  double mean = 0.0;
  double variance = 0.0;
};

SampleMoments Moments(const GrayImage& image) {
  SampleMoments moments;
  moments.mean = image.mean();
  moments.variance = (image.array() - moments.mean).square().sum() / (image.size() - 1.0);
  return moments;
}

// A uniform patch of `gray` levels through the sensor: the sample moments of its 76 800 pixels
// against the model's, within five standard errors (the variance's is var·√(2/(N−1))).
// With `frames` > 1, of the mean of that many exposures: the variance over their number.
void ExpectUniformPatchMatchesModel(const CameraModelOptions& options, double gray,
                                    double quantisation_variance, int frames = 1) {
  const Intrinsics k = ThesisIntrinsics();
  CameraModel camera(options, k, 7);
  GrayImage image = GrayImage::Constant(k.height, k.width, gray);
  camera.ExposeMean(frames, image);
  const SampleMoments moments = Moments(image);
  const double n = static_cast<double>(image.size());
  const double variance = (camera.OutputVariance(gray) + quantisation_variance) / frames;
  EXPECT_NEAR(moments.mean, camera.OutputMean(gray), 5.0 * std::sqrt(variance / n))
      << "gray " << gray;
  EXPECT_NEAR(moments.variance, variance, 5.0 * variance * std::sqrt(2.0 / (n - 1.0)))
      << "gray " << gray;
}

TEST(CameraModelTest, ShotAndReadNoiseHaveTheModelsMeanAndVariance) {
  CameraModelOptions options;
  options.full_well_e = 10000.0;
  options.read_noise_gray = 2.0;
  // Var = gain²·g·255/full_well + read²: 128 levels → 3.26 + 4 gray levels².
  for (const double gray : {5.0, 64.0, 128.0, 230.0}) {
    ExpectUniformPatchMatchesModel(options, gray, 0.0);
  }
  options.gain = 1.5;
  ExpectUniformPatchMatchesModel(options, 100.0, 0.0);
  options.gain = 1.0;
  options.full_well_e = 0.0;
  ExpectUniformPatchMatchesModel(options, 100.0, 0.0);  // read noise alone
}

TEST(CameraModelTest, QuantisationAddsAQuantumsUniformVariance) {
  // With noise of a few levels the rounding error is nearly uniform: Sheppard's 1/12.
  CameraModelOptions options;
  options.full_well_e = 10000.0;
  options.read_noise_gray = 2.0;
  options.quantize = true;
  ExpectUniformPatchMatchesModel(options, 100.3, 1.0 / 12.0);
  const Intrinsics k = ThesisIntrinsics();
  CameraModel camera(options, k, 3);
  GrayImage image = GrayImage::Constant(k.height, k.width, 100.3);
  camera.Expose(image);
  EXPECT_TRUE((image.array() == image.array().round()).all());
  // Saturation: a bright patch clips at 255, a dark one at 0.
  image.setConstant(254.0);
  camera.Expose(image);
  EXPECT_EQ(image.maxCoeff(), 255.0);
  image.setConstant(0.5);
  camera.Expose(image);
  EXPECT_EQ(image.minCoeff(), 0.0);
}

TEST(CameraModelTest, FewElectronsArePoissonCounts) {
  // 255 e⁻ at full well: gray 2 is a mean of 2 e⁻, drawn exactly. A Poisson count is 0 with
  // probability e^-2 and is a whole number; a normal draw would give neither.
  CameraModelOptions options;
  options.full_well_e = 255.0;
  const Intrinsics k = ThesisIntrinsics();
  CameraModel camera(options, k, 11);
  GrayImage image = GrayImage::Constant(k.height, k.width, 2.0);
  camera.Expose(image);
  const SampleMoments moments = Moments(image);  // 1 gray level per electron
  const double n = static_cast<double>(image.size());
  EXPECT_NEAR(moments.mean, 2.0, 5.0 * std::sqrt(2.0 / n));
  EXPECT_NEAR(moments.variance, 2.0, 5.0 * 2.0 * std::sqrt(2.0 / n));
  EXPECT_TRUE((image.array() == image.array().round()).all());
  const double zeros = (image.array() == 0.0).cast<double>().sum() / n;
  EXPECT_NEAR(zeros, std::exp(-2.0), 5.0 * std::sqrt(std::exp(-2.0) / n));
}

TEST(CameraModelTest, RepeatedFramesOfARampHaveEachPixelsVariance) {
  // 200 frames of a ramp from 0 to 255: at each pixel, its own variance (pooled as the mean ratio
  // of sample to model variance over the pixels of each column).
  CameraModelOptions options;
  options.full_well_e = 10000.0;
  options.read_noise_gray = 2.0;
  const Intrinsics k = ThesisIntrinsics();
  CameraModel camera(options, k, 5);
  GrayImage ramp(k.height, k.width);
  for (int u = 0; u < k.width; ++u) ramp.col(u).setConstant(255.0 * u / (k.width - 1));
  GrayImage sum = GrayImage::Zero(k.height, k.width);
  GrayImage sum_squares = GrayImage::Zero(k.height, k.width);
  GrayImage frame(k.height, k.width);
  constexpr int kFrames = 200;
  for (int f = 0; f < kFrames; ++f) {
    frame = ramp;
    camera.Expose(frame);
    sum += frame;
    sum_squares.array() += frame.array().square();
  }
  for (int u = 0; u < k.width; u += 40) {
    const auto mean = sum.col(u).array() / kFrames;
    const auto variance = (sum_squares.col(u).array() - kFrames * mean.square()) / (kFrames - 1);
    const double model = camera.OutputVariance(ramp(0, u));
    EXPECT_NEAR(mean.mean(), ramp(0, u), 0.05) << "column " << u;
    // 240 pixels × 199 degrees of freedom: the pooled ratio's standard error is √(2/47 760).
    EXPECT_NEAR(variance.mean() / model, 1.0, 5.0 * std::sqrt(2.0 / (240.0 * 199.0)))
        << "column " << u;
  }
}

TEST(CameraModelTest, TheMeanOfFramesHasTheVarianceOverTheirNumber) {
  CameraModelOptions options;
  options.full_well_e = 10000.0;
  options.read_noise_gray = 2.0;
  ExpectUniformPatchMatchesModel(options, 128.0, 0.0, 16);
}

TEST(CameraModelTest, TheSeedFixesTheNoise) {
  CameraModelOptions options;
  options.read_noise_gray = 2.0;
  options.full_well_e = 10000.0;
  const Intrinsics k = ThesisIntrinsics();
  GrayImage a = GrayImage::Constant(k.height, k.width, 90.0);
  GrayImage b = a;
  GrayImage c = a;
  CameraModel(options, k, 42).Expose(a);
  CameraModel(options, k, 42).Expose(b);
  CameraModel(options, k, 43).Expose(c);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  // Restart returns to the marked position of the stream.
  CameraModel camera(options, k, 42);
  GrayImage first = GrayImage::Constant(k.height, k.width, 90.0);
  camera.Expose(first);
  camera.MarkRestart();
  GrayImage second = GrayImage::Constant(k.height, k.width, 90.0);
  GrayImage again = second;
  camera.Expose(second);
  EXPECT_EQ(first, a);
  camera.Restart();
  camera.Expose(again);
  EXPECT_EQ(again, second);
  EXPECT_NE(second, first);
}

TEST(CameraModelTest, OffLeavesTheImageAsItIs) {
  const Intrinsics k = ThesisIntrinsics();
  CameraModel camera(CameraModelOptions{}, k, 1);
  EXPECT_FALSE(CameraModelOptions{}.Enabled());
  GrayImage image = GrayImage::Random(k.height, k.width) * 300.0;
  const GrayImage before = image;
  camera.Expose(image);
  EXPECT_EQ(image, before);
}

// OpenCV's projection of the pinhole point through the lens, in pixels.
Eigen::Vector2d ProjectWithOpenCv(const Intrinsics& k, const std::array<double, 5>& distortion,
                                  const Eigen::Vector2d& xy) {
  const std::vector<cv::Point3d> points = {cv::Point3d(xy.x(), xy.y(), 1.0)};
  const cv::Matx33d K(k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0);
  const std::vector<double> coefficients(distortion.begin(), distortion.end());
  std::vector<cv::Point2d> pixels;
  cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, coefficients, pixels);
  return {pixels[0].x, pixels[0].y};
}

constexpr std::array<double, 5> kLens = {-0.35, 0.4, 0.002, -0.0015, -0.2};

TEST(CameraModelTest, DistortionIsOpenCvsModel) {
  const Intrinsics k = ThesisIntrinsics();
  for (const Eigen::Vector2d& xy : {Eigen::Vector2d(0.18, 0.13), Eigen::Vector2d(-0.1, 0.05),
                                   Eigen::Vector2d(0.02, -0.16), Eigen::Vector2d(0.0, 0.0)}) {
    const Eigen::Vector2d distorted = Distort(kLens, xy);
    const Eigen::Vector2d pixel(k.fx * distorted.x() + k.cx, k.fy * distorted.y() + k.cy);
    EXPECT_LT((pixel - ProjectWithOpenCv(k, kLens, xy)).norm(), 1e-9);
    EXPECT_LT((Undistort(kLens, distorted) - xy).norm(), 1e-11);
  }
}

TEST(CameraModelTest, TheDistortedImageIsWhereProjectPointsPutsEachPoint) {
  // Two ramps, u and v of each pinhole pixel: bilinear resampling reproduces a linear ramp, so the
  // distorted images say which pinhole point each distorted pixel shows. OpenCV must project that
  // point onto the pixel itself.
  const Intrinsics k = ThesisIntrinsics();
  CameraModelOptions options;
  options.distortion = kLens;
  CameraModel camera(options, k, 1);
  GrayImage u_ramp(k.height, k.width);
  GrayImage v_ramp(k.height, k.width);
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      u_ramp(v, u) = u;
      v_ramp(v, u) = v;
    }
  }
  camera.Expose(u_ramp);
  camera.Expose(v_ramp);
  double worst_px = 0.0;
  int checked = 0;
  double largest_shift_px = 0.0;
  for (int v = 0; v < k.height; v += 7) {
    for (int u = 0; u < k.width; u += 7) {
      const Eigen::Vector2d source(u_ramp(v, u), v_ramp(v, u));
      // Points the lens brings in from outside the rendered view read its edge: not compared.
      if (source.x() <= 0.0 || source.x() >= k.width - 1 || source.y() <= 0.0 ||
          source.y() >= k.height - 1)
        continue;
      const Eigen::Vector2d xy((source.x() - k.cx) / k.fx, (source.y() - k.cy) / k.fy);
      const Eigen::Vector2d projected = ProjectWithOpenCv(k, kLens, xy);
      worst_px = std::max(worst_px, (projected - Eigen::Vector2d(u, v)).norm());
      largest_shift_px = std::max(largest_shift_px, (source - Eigen::Vector2d(u, v)).norm());
      ++checked;
    }
  }
  EXPECT_GT(checked, 1000);
  EXPECT_GT(largest_shift_px, 3.0);  // the lens moves points by pixels, not by rounding
  EXPECT_LT(worst_px, 1e-4);
}

TEST(CameraModelTest, UndistortingGivesThePinholeImageBack) {
  // A smooth image through the lens and back: equal up to the two bilinear resamplings, inside the
  // region the lens keeps in view.
  const Intrinsics k = ThesisIntrinsics();
  CameraModelOptions options;
  options.distortion = kLens;
  options.undistort = true;
  CameraModel camera(options, k, 1);
  GrayImage pinhole(k.height, k.width);
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      pinhole(v, u) = 128.0 + 60.0 * std::sin(u / 9.0) * std::cos(v / 11.0);
    }
  }
  GrayImage distorted = pinhole;
  camera.Expose(distorted);
  GrayImage undistorted(k.height, k.width);
  camera.UndistortImage(distorted, undistorted);
  EXPECT_GT((distorted - pinhole).cwiseAbs().maxCoeff(), 10.0);
  const auto centre = [](const GrayImage& image) { return image.block(40, 40, 160, 240); };
  EXPECT_LT((centre(undistorted) - centre(pinhole)).cwiseAbs().maxCoeff(), 0.6);
}

TEST(FrameDelayTest, EachIterationGetsTheNewestFrameOldEnough) {
  CameraModelOptions options;
  options.latency_periods = 3;
  options.frame_every_periods = 2;
  FrameDelay delay(options, 4, 3);
  for (int k = 0; k < 20; ++k) {
    if (delay.CapturesAt(k)) delay.CaptureSlot(k).gray.setConstant(k);
    const int expected = std::max(0, k - 3) / 2 * 2;
    EXPECT_EQ(delay.CaptureIterationFor(k), expected) << k;
    EXPECT_EQ(delay.FrameFor(k).gray(0, 0), expected) << k;
  }
  EXPECT_TRUE(delay.CapturesAt(4));
  EXPECT_FALSE(delay.CapturesAt(5));
}

// The auto-gain loop against its first-order response: a uniform view of gray 64, a target of 128
// and a time constant of τ frames. With a = 1 − exp(−1/τ), the gain factor G_k of frame k obeys
// log G_{k+1} = log G_k + a·log(128 / (64 G_k)), so G_k = 2^(1 − (1 − a)^k): the frame means
// 64·G_k rise to 128 with the lag of τ frames, 63 % of the way (in log) after τ frames.
TEST(CameraModelTest, AutoGainFollowsItsFirstOrderLag) {
  const Intrinsics k = ThesisIntrinsics();
  CameraModelOptions options;
  options.auto_gain_target = 128.0;
  options.auto_gain_frames = 5.0;
  CameraModel camera(options, k, 1);
  const double a = 1.0 - std::exp(-1.0 / 5.0);
  for (int frame = 0; frame < 30; ++frame) {
    GrayImage image = GrayImage::Constant(k.height, k.width, 64.0);
    camera.Expose(image);
    EXPECT_NEAR(image.mean(), 64.0 * std::pow(2.0, 1.0 - std::pow(1.0 - a, frame)), 1e-9) << frame;
  }
  // After τ frames, 1 − 1/e of the way in log.
  CameraModel fresh(options, k, 1);
  GrayImage image;
  for (int frame = 0; frame <= 5; ++frame) {
    image = GrayImage::Constant(k.height, k.width, 64.0);
    fresh.Expose(image);
  }
  EXPECT_NEAR(std::log2(image.mean() / 64.0), 1.0 - std::exp(-1.0), 1e-9);
}

// I* is taken at the gain the loop settles at on the desired view, which a Restart returns to; a
// view of another brightness then moves the gain away, frame by frame, and a saturating view
// settles where its clipped mean reaches the target.
TEST(CameraModelTest, AutoGainTakesTheDesiredViewSettled) {
  const Intrinsics k = ThesisIntrinsics();
  CameraModelOptions options;
  options.auto_gain_target = 100.0;
  CameraModel camera(options, k, 1);
  GrayImage ramp(k.height, k.width);
  for (int u = 0; u < k.width; ++u) ramp.col(u).setConstant(40.0 + 0.5 * u);  // mean 119.75
  GrayImage desired = ramp;
  camera.ExposeMean(1, desired);
  EXPECT_NEAR(desired.mean(), 100.0, 1e-9);
  EXPECT_NEAR(camera.gain(), 100.0 / 119.75, 1e-12);
  camera.MarkRestart();
  GrayImage darker = ramp * 0.5;
  camera.Expose(darker);
  EXPECT_NEAR(darker.mean(), 50.0, 1e-9);  // the lag: this frame still has I*'s gain
  EXPECT_GT(camera.gain(), 100.0 / 119.75);
  camera.Restart();
  EXPECT_NEAR(camera.gain(), 100.0 / 119.75, 1e-12);
  // Half the pixels at 250 and half at 10, target 200: the bright half clips, so the settled gain
  // puts the dark half at 145 (mean (255 + 145)/2 = 200), not the unclipped 200/130.
  GrayImage halves(k.height, k.width);
  halves.leftCols(k.width / 2).setConstant(250.0);
  halves.rightCols(k.width / 2).setConstant(10.0);
  options.auto_gain_target = 200.0;
  CameraModel saturating(options, k, 1);
  EXPECT_NEAR(saturating.SettledAutoGain(halves), 14.5, 1e-6);
}

TEST(CameraModelTest, ExposingAndDelayingAllocateNothing) {
  ASSERT_TRUE(pvsim::testing::AllocationGuard::counter_installed());
  const Intrinsics k = ThesisIntrinsics();
  CameraModelOptions options;
  options.full_well_e = 10000.0;
  options.read_noise_gray = 2.0;
  options.quantize = true;
  options.distortion = kLens;
  options.undistort = true;
  options.latency_periods = 1;
  options.auto_gain_target = 120.0;
  CameraModel camera(options, k, 1);
  FrameDelay delay(options, k.width, k.height);
  GrayImage undistorted = GrayImage::Zero(k.height, k.width);
  pvsim::testing::AllocationGuard guard;
  for (int i = 0; i < 3; ++i) {
    RenderedImages& slot = delay.CaptureSlot(i);
    slot.gray.setConstant(100.0);
    camera.Expose(slot.gray, &slot.depth);
    camera.UndistortImage(delay.FrameFor(i).gray, undistorted);
  }
  EXPECT_EQ(guard.allocations(), 0);
}

// The renders' instants and rows against the definitions: row r ends its exposure
// readout·(H − 1 − r)/(H − 1) before the capture, a band at its middle row's time, the subframes
// at the midpoints of the exposure's N equal parts before that.
TEST(ShutterScheduleTest, RendersAreAtTheRowsAndSubframesTimes) {
  constexpr int kHeight = 240;
  CameraModelOptions blur;
  blur.exposure_s = 0.02;
  blur.exposure_subframes = 4;
  const ShutterSchedule global(blur, kHeight);
  ASSERT_EQ(global.renders().size(), 4U);
  for (int j = 0; j < 4; ++j) {
    const ShutterSchedule::SubRender& render = global.renders()[j];
    EXPECT_DOUBLE_EQ(render.age_s, 0.005 * j + 0.0025);
    EXPECT_EQ(render.row_begin, 0);
    EXPECT_EQ(render.row_end, kHeight);
  }
  EXPECT_DOUBLE_EQ(global.span_s(), 0.0175);
  EXPECT_EQ(global.depth_subframe(), 2);

  CameraModelOptions rolling;
  rolling.readout_s = 0.03;
  rolling.readout_bands = 7;  // 240 rows: bands of 34 or 35 rows
  rolling.exposure_subframes = 5;  // no exposure: one render a band
  const ShutterSchedule bands(rolling, kHeight);
  ASSERT_EQ(bands.renders().size(), 7U);
  int next_row = 0;
  for (const ShutterSchedule::SubRender& render : bands.renders()) {
    EXPECT_EQ(render.row_begin, next_row);
    EXPECT_GE(render.row_end - render.row_begin, 34);
    EXPECT_LE(render.row_end - render.row_begin, 35);
    const double middle = 0.5 * (render.row_begin + render.row_end - 1);
    EXPECT_DOUBLE_EQ(render.age_s, 0.03 * (239.0 - middle) / 239.0);
    next_row = render.row_end;
  }
  EXPECT_EQ(next_row, kHeight);

  CameraModelOptions both = rolling;
  both.exposure_s = 0.01;
  both.exposure_subframes = 2;
  const ShutterSchedule combined(both, kHeight);
  ASSERT_EQ(combined.renders().size(), 14U);
  for (int i = 0; i < 14; ++i) {
    const ShutterSchedule::SubRender& band = bands.renders()[i / 2];
    EXPECT_DOUBLE_EQ(combined.renders()[i].age_s, band.age_s + 0.005 * (i % 2) + 0.0025);
    EXPECT_EQ(combined.renders()[i].row_begin, band.row_begin);
  }
}

// Accumulate: a band's rows are the mean of its subframes, its depth the depth subframe's, and the
// rows of other bands are left alone.
TEST(ShutterScheduleTest, ABandIsTheMeanOfItsSubframes) {
  CameraModelOptions options;
  options.exposure_s = 0.02;
  options.exposure_subframes = 3;
  options.readout_s = 0.01;
  options.readout_bands = 2;
  const ShutterSchedule schedule(options, 4);
  RenderedImages frame(3, 4);
  frame.gray.setConstant(-1.0);
  frame.depth.setConstant(-1.0);
  RenderedImages rendered(3, 4);
  const auto& renders = schedule.renders();
  for (int i = 0; i < static_cast<int>(renders.size()); ++i) {
    rendered.gray.setConstant(10.0 * (i + 1));
    rendered.depth.setConstant(0.1 * (i + 1));
    schedule.Accumulate(i, rendered, true, frame);
  }
  // Top band (rows 0–1): renders 0, 1, 2; bottom band: 3, 4, 5.
  EXPECT_DOUBLE_EQ(frame.gray(0, 0), 20.0);
  EXPECT_DOUBLE_EQ(frame.gray(1, 2), 20.0);
  EXPECT_DOUBLE_EQ(frame.gray(2, 0), 50.0);
  EXPECT_DOUBLE_EQ(frame.depth(0, 1), 0.2);  // subframe 1 of 3: the middle one
  EXPECT_DOUBLE_EQ(frame.depth(3, 1), 0.5);
  pvsim::testing::AllocationGuard guard;
  for (int i = 0; i < static_cast<int>(renders.size()); ++i)
    schedule.Accumulate(i, rendered, true, frame);
  EXPECT_EQ(guard.allocations(), 0);
}

}  // namespace
}  // namespace pvsim::render
