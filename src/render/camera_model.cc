// The camera model: Brown–Conrady distortion as a fixed remap, shot and read noise after a gain,
// 8-bit quantisation, and the ring of frames a delayed camera delivers.
#include "render/camera_model.h"

#include <algorithm>
#include <cmath>

#include "core/errors.h"

namespace pvsim::render {
namespace {

// SplitMix64: spreads one 64-bit seed over xoshiro's 256 bits of state (its authors' advice).
std::uint64_t SplitMix64(std::uint64_t& x) {
  std::uint64_t z = (x += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

std::uint64_t RotateLeft(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

// Below this mean (e⁻) the shot noise is drawn as a Poisson count; above it from the normal of the
// same mean and variance, whose skew 1/√mean is then under 0.2.
constexpr double kExactPoissonBelow = 30.0;

}  // namespace

bool CameraModelOptions::HasSensorEffects() const {
  return full_well_e > 0.0 || gain != 1.0 || read_noise_gray > 0.0 || quantize || HasAutoGain();
}

bool CameraModelOptions::HasDistortion() const {
  return std::any_of(distortion.begin(), distortion.end(), [](double c) { return c != 0.0; });
}

bool operator==(const CameraModelOptions& a, const CameraModelOptions& b) {
  return a.full_well_e == b.full_well_e && a.gain == b.gain &&
         a.read_noise_gray == b.read_noise_gray && a.quantize == b.quantize &&
         a.latency_periods == b.latency_periods &&
         a.frame_every_periods == b.frame_every_periods && a.distortion == b.distortion &&
         a.desired_frames == b.desired_frames && a.undistort == b.undistort &&
         a.auto_gain_target == b.auto_gain_target && a.auto_gain_frames == b.auto_gain_frames &&
         a.exposure_s == b.exposure_s && a.exposure_subframes == b.exposure_subframes &&
         a.readout_s == b.readout_s && a.readout_bands == b.readout_bands;
}

Eigen::Vector2d Distort(const std::array<double, 5>& c, const Eigen::Vector2d& xy) {
  const double x = xy.x();
  const double y = xy.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (c[0] + r2 * (c[1] + r2 * c[4]));
  return {x * radial + 2.0 * c[2] * x * y + c[3] * (r2 + 2.0 * x * x),
          y * radial + c[2] * (r2 + 2.0 * y * y) + 2.0 * c[3] * x * y};
}

Eigen::Vector2d Undistort(const std::array<double, 5>& c, const Eigen::Vector2d& xy_distorted) {
  Eigen::Vector2d xy = xy_distorted;
  for (int iteration = 0; iteration < 50; ++iteration) {
    const Eigen::Vector2d residual = Distort(c, xy) - xy_distorted;
    if (residual.norm() < 1e-12) break;
    // The Jacobian of Distort by central differences: the model is a polynomial, smooth enough.
    constexpr double kStep = 1e-7;
    Eigen::Matrix2d jacobian;
    for (int axis = 0; axis < 2; ++axis) {
      Eigen::Vector2d step = Eigen::Vector2d::Zero();
      step[axis] = kStep;
      jacobian.col(axis) = (Distort(c, xy + step) - Distort(c, xy - step)) / (2.0 * kStep);
    }
    xy -= jacobian.partialPivLu().solve(residual);
  }
  return xy;
}

void PixelRemap::Add(int width, int height, double u, double v) {
  u = std::clamp(u, 0.0, width - 1.0);
  v = std::clamp(v, 0.0, height - 1.0);
  const int u0 = std::min(static_cast<int>(u), width - 1);
  const int v0 = std::min(static_cast<int>(v), height - 1);
  Taps taps;
  taps.index = v0 * width + u0;
  taps.right = u0 + 1 < width ? 1 : 0;
  taps.down = v0 + 1 < height ? width : 0;
  taps.weight_u = static_cast<float>(u - u0);
  taps.weight_v = static_cast<float>(v - v0);
  taps_.push_back(taps);
}

void PixelRemap::Apply(const Image& in, Image& out) const {
  PVSIM_THROW_UNLESS(in.size() == static_cast<Eigen::Index>(taps_.size()) &&
                         out.size() == in.size() && &in != &out,
                     in.size(), out.size(), taps_.size());
  const double* source = in.data();
  double* target = out.data();
  for (std::size_t i = 0; i < taps_.size(); ++i) {
    const Taps& t = taps_[i];
    const double* p = source + t.index;
    const double top = p[0] + t.weight_u * (p[t.right] - p[0]);
    const double bottom = p[t.down] + t.weight_u * (p[t.down + t.right] - p[t.down]);
    target[i] = top + t.weight_v * (bottom - top);
  }
}

CameraModel::CameraModel(const CameraModelOptions& options, const Intrinsics& intrinsics,
                         std::uint64_t seed)
    : options_(options), intrinsics_(intrinsics) {
  PVSIM_THROW_UNLESS(options.full_well_e >= 0.0 && options.gain > 0.0 &&
                         options.read_noise_gray >= 0.0 && options.latency_periods >= 0 &&
                         options.frame_every_periods >= 1 && options.desired_frames >= 0 &&
                         options.auto_gain_target >= 0.0 && options.auto_gain_frames > 0.0,
                     options.full_well_e, options.gain, options.read_noise_gray,
                     options.latency_periods, options.frame_every_periods);
  std::uint64_t mix = seed ^ 0x63616D6572614E5AULL;  // a stream of its own ("cameraNZ")
  for (std::uint64_t& word : rng_state_) word = SplitMix64(mix);
  restart_state_ = rng_state_;
  if (!options.HasDistortion()) return;
  const Intrinsics& k = intrinsics;
  const auto& c = options.distortion;
  distort_ = PixelRemap(k.width, k.height, [&](int u, int v) {
    const Eigen::Vector2d xy = Undistort(c, {(u - k.cx) / k.fx, (v - k.cy) / k.fy});
    return Eigen::Vector2d(k.fx * xy.x() + k.cx, k.fy * xy.y() + k.cy);
  });
  if (options.undistort) {
    undistort_ = PixelRemap(k.width, k.height, [&](int u, int v) {
      const Eigen::Vector2d xy = Distort(c, {(u - k.cx) / k.fx, (v - k.cy) / k.fy});
      return Eigen::Vector2d(k.fx * xy.x() + k.cx, k.fy * xy.y() + k.cy);
    });
  }
  scratch_ = Image::Zero(k.height, k.width);
}

void CameraModel::Expose(GrayImage& gray, DepthImage* depth) {
  if (!distort_.empty()) {
    scratch_ = gray;
    distort_.Apply(scratch_, gray);
    if (depth && depth->size() == gray.size()) {
      scratch_ = *depth;
      distort_.Apply(scratch_, *depth);
    }
  }
  if (options_.HasSensorEffects()) ApplySensor(gray);
}

void CameraModel::ExposeMean(int frames, GrayImage& gray, DepthImage* depth) {
  PVSIM_THROW_UNLESS(frames >= 1, frames);
  // I* is taken once the loop has settled on the desired view, and leaves it there.
  const double settled = SettledAutoGain(gray);
  auto_gain_ = settled;
  if (frames == 1) {
    Expose(gray, depth);
    auto_gain_ = settled;
    return;
  }
  const GrayImage rendered = gray;
  GrayImage exposure = rendered;
  Expose(gray, depth);
  for (int frame = 1; frame < frames; ++frame) {
    exposure = rendered;
    Expose(exposure);
    gray += exposure;
  }
  gray /= frames;
  auto_gain_ = settled;
}

double CameraModel::SettledAutoGain(const GrayImage& gray) const {
  if (!options_.HasAutoGain()) return 1.0;
  // The clipped mean grows with the gain, so the fixed point of G ← G·target/mean(G) is found by
  // that iteration itself; 50 steps bring it to rounding where no pixel clips, and close where some do.
  double factor = 1.0;
  for (int step = 0; step < 50; ++step) {
    const double scale = options_.gain * factor;
    const double mean =
        (scale * gray.array().max(0.0).min(255.0)).min(255.0).mean();
    if (!(mean > 0.0)) return factor;
    factor *= options_.auto_gain_target / mean;
  }
  return factor;
}

void CameraModel::MeterAutoGain(const GrayImage& gray) {
  const double mean = gray.array().max(0.0).min(255.0).mean();
  if (!(mean > 0.0)) return;
  const double step = 1.0 - std::exp(-1.0 / options_.auto_gain_frames);
  auto_gain_ *= std::pow(options_.auto_gain_target / mean, step);
}

void CameraModel::UndistortImage(const GrayImage& gray, GrayImage& out) const {
  if (undistort_.empty()) {
    out = gray;
  } else {
    undistort_.Apply(gray, out);
  }
}

void CameraModel::Restart() {
  rng_state_ = restart_state_;
  auto_gain_ = restart_auto_gain_;
  has_spare_normal_ = false;
}

double CameraModel::OutputVariance(double g) const {
  const double electrons_per_gray =
      options_.full_well_e > 0.0 ? options_.full_well_e / 255.0 : 0.0;
  const double shot = electrons_per_gray > 0.0 ? std::max(g, 0.0) / electrons_per_gray : 0.0;
  return gain() * gain() * shot +
         options_.read_noise_gray * options_.read_noise_gray;
}

std::uint64_t CameraModel::NextBits() {
  // xoshiro256** (Blackman and Vigna).
  std::array<std::uint64_t, 4>& s = rng_state_;
  const std::uint64_t result = RotateLeft(s[1] * 5, 7) * 9;
  const std::uint64_t t = s[1] << 17;
  s[2] ^= s[0];
  s[3] ^= s[1];
  s[1] ^= s[2];
  s[0] ^= s[3];
  s[2] ^= t;
  s[3] = RotateLeft(s[3], 45);
  return result;
}

double CameraModel::NextUniform() { return static_cast<double>(NextBits() >> 11) * 0x1.0p-53; }

double CameraModel::NextNormal() {
  // Marsaglia's polar method: two normals per accepted pair.
  if (has_spare_normal_) {
    has_spare_normal_ = false;
    return spare_normal_;
  }
  double a = 0.0;
  double b = 0.0;
  double r2 = 0.0;
  do {
    a = 2.0 * NextUniform() - 1.0;
    b = 2.0 * NextUniform() - 1.0;
    r2 = a * a + b * b;
  } while (r2 >= 1.0 || r2 == 0.0);
  const double scale = std::sqrt(-2.0 * std::log(r2) / r2);
  spare_normal_ = b * scale;
  has_spare_normal_ = true;
  return a * scale;
}

double CameraModel::NextElectrons(double mean) {
  if (mean <= 0.0) return 0.0;
  // Knuth's product of uniforms: the count of draws before the product falls below e^-mean.
  const double limit = std::exp(-mean);
  double product = NextUniform();
  int count = 0;
  while (product > limit) {
    product *= NextUniform();
    ++count;
  }
  return count;
}

void CameraModel::ApplySensor(GrayImage& gray) {
  const double electrons_per_gray =
      options_.full_well_e > 0.0 ? options_.full_well_e / 255.0 : 0.0;
  const double gain = this->gain();
  const double read_variance = options_.read_noise_gray * options_.read_noise_gray;
  // Above kExactPoissonBelow e⁻ the shot noise is normal, so shot and read noise are one normal
  // draw of their summed variance: gain²·g/(e⁻ per gray) + read².
  const double shot_variance_per_gray =
      electrons_per_gray > 0.0 ? gain * gain / electrons_per_gray : 0.0;
  const double exact_below_gray =
      electrons_per_gray > 0.0 ? kExactPoissonBelow / electrons_per_gray : 0.0;
  const bool noisy = electrons_per_gray > 0.0 || read_variance > 0.0;
  double* pixels = gray.data();
  for (Eigen::Index i = 0; i < gray.size(); ++i) {
    // The signal cannot exceed the full well, nor be negative (a blur's ringing is not light).
    const double signal = std::clamp(pixels[i], 0.0, 255.0);
    double value = gain * signal;
    if (signal < exact_below_gray) {
      value = gain * NextElectrons(signal * electrons_per_gray) / electrons_per_gray;
      if (read_variance > 0.0) value += options_.read_noise_gray * NextNormal();
    } else if (noisy) {
      value += std::sqrt(shot_variance_per_gray * signal + read_variance) * NextNormal();
    }
    if (options_.quantize) value = std::clamp(std::nearbyint(value), 0.0, 255.0);
    pixels[i] = value;
  }
  if (options_.HasAutoGain()) MeterAutoGain(gray);
}

FrameDelay::FrameDelay(const CameraModelOptions& options, int width, int height)
    : latency_(options.latency_periods), every_(options.frame_every_periods) {
  PVSIM_THROW_UNLESS(latency_ >= 0 && every_ >= 1, latency_, every_);
  // Iteration k holds captures floor((k − L)/m)·m … floor(k/m)·m: at most L/m + 2 of them.
  const int count = latency_ / every_ + 2;
  slots_.reserve(count);
  for (int i = 0; i < count; ++i) slots_.emplace_back(width, height);
}

RenderedImages& FrameDelay::CaptureSlot(int k) {
  PVSIM_THROW_UNLESS(CapturesAt(k), k, every_);
  return slots_[(k / every_) % slots_.size()];
}

int FrameDelay::CaptureIterationFor(int k) const {
  return std::max(0, k - latency_) / every_ * every_;
}

const RenderedImages& FrameDelay::FrameFor(int k) const {
  return slots_[(CaptureIterationFor(k) / every_) % slots_.size()];
}

}  // namespace pvsim::render
