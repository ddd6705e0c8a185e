// The servo's pose-error estimate averaged over frames when the image is noisy
// (docs/camera.md#the-default-servo-under-realistic-noise-and-latency).
#pragma once

#include <array>

#include "core/enum_names.h"
#include "core/types.h"

namespace pvsim::servo {

/// Whether the servo filters its pose-error estimate over frames: `auto` when the camera model adds
/// noise (shot or read noise), `on`, `off`.
enum class NoiseFilterMode { kAuto, kOn, kOff };

}  // namespace pvsim::servo

/// The modes as specs name them (control.noise_filter).
template <>
struct pvsim::EnumNames<pvsim::servo::NoiseFilterMode> {
  static constexpr std::array<const char*, 3> kNames = {"auto", "on", "off"};
};

namespace pvsim::servo {

/// A Kalman filter of the Gauss–Newton correction c = H⁻¹g (the pose error the features see, m
/// and rad), for a camera whose image noise makes one frame's c scatter by more than the goal's
/// tolerance.
///
/// Model: c_k = x_k + n_k, with n_k of covariance R = σ² H⁻¹, σ² the variance per feature of the
/// image noise, measured between consecutive frames (‖s_k − s_{k−1}‖² less the step's ‖L u‖² =
/// uᵀHu is 2Nσ²; the fit's residual would count the model's error far from the goal as noise),
/// and x_{k+1} = x_k + u_k + w_k, u_k the camera's step between the two frames' captures (v·T,
/// ω·T, as the arm measures it) and w_k of covariance q·R: what the correction does that the step
/// does not say. Two parts: q₀ for the light and whatever else moves, and (kStepShare·u)'s, since
/// the correction moves by a step's worth only where the features are linear in the pose. Along
/// the weakly observed direction a few millimetres from the goal it moves by less, and a filter
/// that trusted the steps would reach x̂ = 0 before the camera reached the goal and then creep
/// the rest of the way at the steady gain. With P kept a multiple p·R of R the filter is scalar:
/// q = q₀ + kStepShare²·uᵀHu/σ², K = (p + q)/(p + q + 1), x̂ ← x̂ + u + K (c − x̂ − u), p ← K. q₀ is
/// chosen for a steady-state gain kSteadyGain, q₀ = K²/(1 − K): once the camera sits still at the
/// noise floor, x̂ averages about 1/kSteadyGain frames; while it moves, fewer.
///
/// The correction of a frame is not H⁻¹g itself but H⁻¹g̃, g̃ = g − Lᵀ(s_k − s_{k−1}) + H u =
/// Lᵀ(s_{k−1} − s*) + H u: the last frame's error seen through this frame's L, moved by the step
/// between them. The interaction matrix is made from the image's gradients, and the noise of a
/// frame's gradient is correlated with that of its own features (the wavelet coefficients of
/// neighbouring pixels), so that E[Lᵀe] ≠ 0 at the goal: averaged over frames, H⁻¹g converges
/// about a millimetre from the goal along the weakest direction. The last frame's noise is
/// independent of this frame's L. (I*'s noise enters L* and s* alike; the mean of several
/// exposures, camera.desired_frames, divides its share.)
///
/// An innovation ν = c − x̂ − u that the noise cannot explain restarts the filter at x̂ = c, p = 1:
/// far from the goal, or after a disturbance, the filter follows each frame as the servo without
/// it does. Two tests, each a χ² with 6 degrees of freedom above kRestartChiSquare: ν itself, of
/// covariance (p + q + 1)·R, and its running mean m ← m + kMeanWeight (ν − m), of covariance about
/// kMeanWeight/(2 − kMeanWeight)·(p + q + 1)·R, which catches a motion that keeps doing less than
/// the steps say (a lagging arm, a frame older than the filter knows), whose innovations are each
/// small but all of one sign.
class PoseFilter {
 public:
  static constexpr double kSteadyGain = 0.01;
  /// The share of a step the correction may not follow (docs/camera.md: of 18 realistic-camera
  /// runs, 0.25 and 0.6 passed 10, 0.4 15).
  static constexpr double kStepShare = 0.4;
  static constexpr double kRestartChiSquare = 50.0;
  static constexpr double kMeanWeight = 0.1;

  /// For features of `dimension` N (sizes the last frame's copy).
  explicit PoseFilter(int dimension = 0);

  /// Forgets the estimate and the last frame: the next Update starts from its frame alone.
  void Reset() {
    started_ = false;
    has_previous_ = false;
  }

  /// One frame's features s (N), its L (N×6), its normal equations H = LᵀL, g = Lᵀe, ‖e‖², and
  /// the camera's step since the last frame's capture.
  void Update(const Eigen::VectorXd& features, const InteractionMatrix& L, const Matrix6d& H,
              const Vector6d& g, double error_squared, const Vector6d& previous_step);

  /// x̂, the filtered correction (m, rad); valid after an Update.
  const Vector6d& estimate() const { return estimate_; }
  /// The gain K of the last Update (1: that frame alone).
  double gain() const { return gain_; }
  /// The gain has fallen to 1.5 times its steady state (about 70 frames since the start): x̂
  /// averages enough frames for its uncertainty to say where the goal is.
  bool settled() const { return started_ && gain_ <= 1.5 * kSteadyGain; }
  /// Whether x̂ is indistinguishable from 0 at its own uncertainty p·R: x̂ᵀHx̂ / (σ² p) below the
  /// mean of χ² with 6 degrees of freedom.
  bool EstimateWithinNoise() const;
  /// The image noise's variance per feature between the last two frames (0 before two).
  double frame_noise_variance() const { return variance_; }
  /// The residual variance per feature of the last Update's fit, ‖e − L c‖² / (N − 6).
  double residual_variance() const { return residual_variance_; }

 private:
  bool started_ = false;
  Vector6d estimate_ = Vector6d::Zero();
  double p_ = 1.0;  // P / R
  double gain_ = 1.0;
  double variance_ = 0.0;  // σ², per feature
  double residual_variance_ = 0.0;
  Vector6d innovation_mean_ = Vector6d::Zero();
  Matrix6d hessian_ = Matrix6d::Zero();
  Eigen::VectorXd previous_;    // s of the last frame
  Eigen::VectorXd difference_;  // s_k − s_{k−1}
  bool has_previous_ = false;
};

}  // namespace pvsim::servo
