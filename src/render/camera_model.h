// The camera between the rendered irradiance and the image the servo gets: lens distortion, sensor
// noise and 8-bit quantisation, and the delay and rate at which frames reach the control law.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "core/types.h"
#include "render/renderer.h"

namespace pvsim::render {

/// How the camera turns the rendered (pinhole, noise-free, real-valued) gray image into the one
/// the servo sees; the spec's `camera.*` keys after `camera.psf_sigma_px`. Every part is off by
/// default, which leaves the rendered image as it is.
struct CameraModelOptions {
  /// Electrons of a full pixel (gray 255): the rendered gray level g in [0, 255] is the mean
  /// signal g·full_well_e/255 e⁻, drawn with Poisson (shot) noise. 0: no shot noise.
  double full_well_e = 0.0;
  /// Gray levels per gray level of signal (the analogue gain): the output's mean is gain·g.
  double gain = 1.0;
  /// Standard deviation of the read noise, added after the gain (gray levels).
  double read_noise_gray = 0.0;
  /// Rounds the output to integer gray levels in [0, 255], as an 8-bit sensor does; without it
  /// the output stays real-valued and unclipped.
  bool quantize = false;
  /// Control periods between a frame's capture and the control update that first uses it.
  int latency_periods = 0;
  /// Control periods between two captures: the camera's frame period is this multiple of
  /// control.period, and between captures the law reuses the last frame delivered.
  int frame_every_periods = 1;
  /// Brown–Conrady lens distortion (k1, k2, p1, p2, k3), OpenCV's order and model, on the
  /// normalised coordinates of the spec's pinhole intrinsics. All 0: a pinhole lens.
  std::array<double, 5> distortion = {0.0, 0.0, 0.0, 0.0, 0.0};
  /// I* is the mean of this many exposures of the desired view (each with its own noise), as a
  /// reference image is often taught: its noise variance is the sensor's over this number. 0:
  /// kAutoDesiredFrames when the sensor adds noise, else one.
  int desired_frames = 0;
  static constexpr int kAutoDesiredFrames = 16;
  /// The exposures I* is the mean of.
  int DesiredExposures() const {
    if (desired_frames > 0) return desired_frames;
    return AddsNoise() ? kAutoDesiredFrames : 1;
  }
  /// Resamples each distorted image back onto the pinhole grid before the features (the
  /// undistortion a calibrated pipeline applies); false: features on the image as the lens gives it.
  bool undistort = false;
  /// The mean gray level an auto-gain loop holds the frames at, as webcams and industrial cameras
  /// do (0: off, the gain stays `gain`). The loop meters each frame's output and sets the next
  /// frame's gain; I* is taken at the gain it settles at on the desired view.
  double auto_gain_target = 0.0;
  /// The loop's time constant, in frames: after each frame its gain moves the fraction
  /// 1 − exp(−1/auto_gain_frames) of the way, in log, to the gain that would have given that frame
  /// the target mean.
  double auto_gain_frames = 10.0;
  /// Exposure time (s): each frame integrates the scene over this long before its capture, so a
  /// camera that moves meanwhile blurs it (render::ShutterSchedule). 0: an instant.
  double exposure_s = 0.0;
  /// Renders averaged over the exposure, at the midpoints of equal parts of it.
  int exposure_subframes = 8;
  /// Rolling shutter: the time (s) from the top row's exposure to the bottom row's, the rows in
  /// between evenly spaced; the bottom row's ends at the capture. 0: a global shutter.
  double readout_s = 0.0;
  /// Bands of rows the rolling shutter is rendered in, each at the time of its middle row.
  int readout_bands = 8;

  /// The auto-gain loop is on.
  bool HasAutoGain() const { return auto_gain_target > 0.0; }
  /// True when the sensor changes gray levels (noise, gain, auto gain or quantisation).
  bool HasSensorEffects() const;
  bool HasDistortion() const;
  /// Shot or read noise: the images vary from one frame to the next.
  bool AddsNoise() const { return full_well_e > 0.0 || read_noise_gray > 0.0; }
  bool DelaysFrames() const { return latency_periods > 0 || frame_every_periods > 1; }
  /// A frame is made of renders at more than its capture instant (motion blur, rolling shutter).
  bool SpansTime() const { return exposure_s > 0.0 || readout_s > 0.0; }
  /// True when any part is on.
  bool Enabled() const {
    return HasSensorEffects() || HasDistortion() || DelaysFrames() || SpansTime();
  }
};
bool operator==(const CameraModelOptions& a, const CameraModelOptions& b);
inline bool operator!=(const CameraModelOptions& a, const CameraModelOptions& b) {
  return !(a == b);
}

/// The normalised image point (x_d, y_d) that the lens's distortion makes of the pinhole point
/// (x, y): OpenCV's radial-tangential model.
Eigen::Vector2d Distort(const std::array<double, 5>& coefficients, const Eigen::Vector2d& xy);
/// The pinhole point that Distort maps onto `xy_distorted`, by Newton's method (to 1e-12).
Eigen::Vector2d Undistort(const std::array<double, 5>& coefficients,
                          const Eigen::Vector2d& xy_distorted);

/// A fixed bilinear resampling of one W×H image into another: output pixel i reads the input at a
/// position chosen once. Positions outside the input read its nearest edge pixel.
class PixelRemap {
 public:
  PixelRemap() = default;
  /// `source(u, v)` gives the input position (px) that output pixel (u, v) reads.
  template <typename SourceOf>
  PixelRemap(int width, int height, SourceOf source);

  /// `out` (already W×H) := `in` resampled.
  void Apply(const Image& in, Image& out) const;
  bool empty() const { return taps_.empty(); }

 private:
  struct Taps {
    int index = 0;        // top-left input pixel, row-major
    int right = 0;        // offset to its right neighbour (0 at the last column)
    int down = 0;         // offset to the pixel below (0 at the last row)
    float weight_u = 0;   // of the right column
    float weight_v = 0;   // of the lower row
  };
  void Add(int width, int height, double u, double v);

  std::vector<Taps> taps_;  // W·H, row-major
};

/// Applies CameraModelOptions' lens and sensor to rendered gray images, and undistorts them for
/// the features when asked. Sized at construction; Expose and Undistort allocate nothing.
class CameraModel {
 public:
  /// `seed` seeds the noise (the episode's seed); the same seed gives the same noise.
  CameraModel(const CameraModelOptions& options, const Intrinsics& intrinsics, std::uint64_t seed);

  /// The image as the camera gives it, in place: distorted by the lens, then (signal, gain, shot
  /// and read noise, quantisation) by the sensor. Depth, when given and distorted, follows the
  /// lens too (nearest the bilinear mean: depth across an edge is a blend).
  void Expose(GrayImage& gray, DepthImage* depth = nullptr);
  /// The mean of `frames` exposures of the same rendered view, in place (allocates: for I*, once).
  void ExposeMean(int frames, GrayImage& gray, DepthImage* depth = nullptr);
  /// `out` := `gray` resampled onto the pinhole grid (options().undistort).
  void UndistortImage(const GrayImage& gray, GrayImage& out) const;

  /// The mean and variance (gray levels, gray levels²) of the sensor's output for a signal of g
  /// gray levels, before clipping and quantisation.
  double OutputMean(double g) const { return gain() * g; }
  double OutputVariance(double g) const;

  /// The gain of the next exposure: `gain` times the auto-gain loop's factor (1 without it).
  double gain() const { return options_.gain * auto_gain_; }
  /// The auto-gain factor at which a noise-free exposure of `gray` (the rendered image) has the
  /// target mean, output clipped at 255 (1 without the loop); ExposeMean takes I* at it.
  double SettledAutoGain(const GrayImage& gray) const;

  /// Makes the noise stream's present position and the auto gain the ones Restart returns to (an
  /// episode marks them after I*, so that each Reset sees the same noise and gain).
  void MarkRestart() {
    restart_state_ = rng_state_;
    restart_auto_gain_ = auto_gain_;
  }
  /// Returns the noise stream and the auto gain to where MarkRestart saved them (the seed's start
  /// and 1 without one).
  void Restart();

  const CameraModelOptions& options() const { return options_; }

 private:
  // Uniform in [0, 1) and standard normal draws from a xoshiro256** stream.
  std::uint64_t NextBits();
  double NextUniform();
  double NextNormal();
  // A Poisson count of mean `mean` e⁻ (small means: the loop runs about mean + 1 times).
  double NextElectrons(double mean);
  void ApplySensor(GrayImage& gray);
  // The auto-gain loop's step after a frame whose output is `gray`.
  void MeterAutoGain(const GrayImage& gray);

  CameraModelOptions options_;
  Intrinsics intrinsics_;
  std::array<std::uint64_t, 4> rng_state_{};
  std::array<std::uint64_t, 4> restart_state_{};
  double auto_gain_ = 1.0;  // the auto-gain loop's factor on options_.gain
  double restart_auto_gain_ = 1.0;
  double spare_normal_ = 0.0;
  bool has_spare_normal_ = false;
  PixelRemap distort_;    // distorted pixel ← pinhole position
  PixelRemap undistort_;  // pinhole pixel ← distorted position
  Image scratch_;         // H×W, the image before the lens's resampling
};

/// The frames a camera with latency and its own frame rate has captured, newest last: each
/// control iteration k captures when k is a multiple of frame_every_periods and gets the newest
/// frame captured at or before k − latency_periods (frame 0 before that: the arm rests before
/// the episode starts). Sized at construction; the calls allocate nothing.
class FrameDelay {
 public:
  FrameDelay(const CameraModelOptions& options, int width, int height);

  /// Whether iteration k captures a frame.
  bool CapturesAt(int k) const { return k % every_ == 0; }
  /// Where iteration k's capture goes (CapturesAt(k)).
  RenderedImages& CaptureSlot(int k);
  /// The iteration whose capture the law gets at iteration k.
  int CaptureIterationFor(int k) const;
  /// That capture's images.
  const RenderedImages& FrameFor(int k) const;

 private:
  int latency_;
  int every_;
  std::vector<RenderedImages> slots_;  // one per capture that can still be delivered
};

template <typename SourceOf>
PixelRemap::PixelRemap(int width, int height, SourceOf source) {
  taps_.reserve(static_cast<std::size_t>(width) * height);
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      const Eigen::Vector2d position = source(u, v);
      Add(width, height, position.x(), position.y());
    }
  }
}

}  // namespace pvsim::render
