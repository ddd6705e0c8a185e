// Levenberg–Marquardt step on the 6×6 normal equations, the gain schedules and the twist
// saturation.
#include "control/levenberg_marquardt_law.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

#include "core/errors.h"

namespace pvsim::control {

Gains ThesisGains::At(double error_norm, int) const {
  // Written with pow of log10 exactly as printed; Ne = 0 gives λ = μ = 0 (nothing left to correct).
  if (!(error_norm > 0.0)) return {0.0, 0.0};
  const double log_ne = std::log10(error_norm);
  return {std::pow(10.0, log_ne - 7.5), std::pow(10.0, 2.0 * log_ne - 21.0)};
}

void AdaptiveGains::Observe(const UpdateOutcome& outcome) {
  if (!std::isfinite(outcome.cost_ratio)) return;
  if (!damped_) {
    if (!returns_allowed_ || reverts_ >= kMaxReverts) return;
    // The cost over its lowest since the switch, from the ratios: a new low resets it to 1.
    rise_since_low_ = std::max(1.0, rise_since_low_ * outcome.cost_ratio);
    if (rise_since_low_ > 1.0 + kRevertRise) {
      damped_ = true;
      slow_updates_ = 0;
      ++reverts_;
    }
    return;
  }
  const bool slow = !outcome.saturated && outcome.cost_ratio > 1.0 - kStallDecrease;
  slow_updates_ = slow ? slow_updates_ + 1 : 0;
  damped_ = slow_updates_ < kStallUpdates * (1 + reverts_);
  if (!damped_) rise_since_low_ = 1.0;
}

LevenbergMarquardtLaw::LevenbergMarquardtLaw(std::unique_ptr<GainSchedule> schedule,
                                             bool gauss_newton, TwistLimits limits,
                                             bool chatter_damping)
    : schedule_(std::move(schedule)),
      gauss_newton_(gauss_newton),
      limits_(limits),
      chatter_damping_(chatter_damping) {
  PVSIM_THROW_UNLESS(schedule_ != nullptr, "no gain schedule");
  PVSIM_THROW_UNLESS(limits_.max_linear_speed > 0.0 && limits_.max_angular_speed > 0.0,
                     limits_.max_linear_speed, limits_.max_angular_speed);
}

void LevenbergMarquardtLaw::BeginUpdate(double error_norm, int iteration) {
  const double cost = 0.5 * error_norm * error_norm;
  if (schedule_->adaptive() && previous_.valid && previous_.cost > 0.0) {
    UpdateOutcome outcome;
    outcome.cost_ratio = cost / previous_.cost;
    outcome.saturated = previous_.saturated;
    schedule_->Observe(outcome);
  }
  const Gains gains = schedule_->At(error_norm, iteration);
  last_step_.lambda = gains.lambda;
  last_step_.mu = gauss_newton_ ? 0.0 : gains.mu;
}

Vector6d LevenbergMarquardtLaw::FinishUpdate(Vector6d v_c, double error_norm) {
  if (chatter_damping_) {
    gain_scale_ = v_c.dot(previous_twist_) < 0.0 ? std::max(kMinGainScale, 0.5 * gain_scale_)
                                                 : std::min(1.0, kGainRecovery * gain_scale_);
    v_c *= gain_scale_;
    last_step_.lambda *= gain_scale_;
  }
  last_step_.saturation_scale = SaturateTwist(limits_, v_c);
  previous_twist_ = v_c;
  if (schedule_->adaptive()) {
    previous_.valid = last_step_.solved;
    previous_.cost = 0.5 * error_norm * error_norm;
    previous_.saturated = last_step_.saturation_scale < 1.0;
  }
  return v_c;
}

Vector6d LevenbergMarquardtLaw::ComputeTwist(const Matrix6d& H, const Vector6d& g,
                                             double error_norm, int iteration) {
  BeginUpdate(error_norm, iteration);
  // H + μ·diag(H): only the diagonal grows, by the factor (1 + μ).
  Matrix6d damped = H;
  damped.diagonal() *= 1.0 + last_step_.mu;
  const Eigen::LDLT<Matrix6d> ldlt(damped);
  Vector6d v_c = -last_step_.lambda * ldlt.solve(g);
  // A singular or indefinite system (e.g. a texture-less image) must not command a random twist:
  // the law reports it and stands still; the episode turns repeated failures into an outcome.
  last_step_.solved = ldlt.info() == Eigen::Success && ldlt.isPositive() &&
                      (ldlt.vectorD().array() > 0.0).all() && v_c.allFinite();
  if (!last_step_.solved) v_c.setZero();
  return FinishUpdate(v_c, error_norm);
}

Vector6d LevenbergMarquardtLaw::ComputeTwistForCorrection(const Vector6d& correction,
                                                          double error_norm, int iteration) {
  BeginUpdate(error_norm, iteration);
  last_step_.mu = 0.0;
  Vector6d v_c = -last_step_.lambda * correction;
  last_step_.solved = v_c.allFinite();
  if (!last_step_.solved) v_c.setZero();
  return FinishUpdate(v_c, error_norm);
}

}  // namespace pvsim::control
