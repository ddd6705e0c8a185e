#include "servo/pose_filter.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

namespace pvsim::servo {
namespace {

// q = K²/(1 − K) gives the steady-state gain K of p ← (p + q)/(p + q + 1).
constexpr double kProcessRatio =
    PoseFilter::kSteadyGain * PoseFilter::kSteadyGain / (1.0 - PoseFilter::kSteadyGain);
// The mean of χ² with 6 degrees of freedom: an estimate no farther from 0 than its uncertainty
// typically puts it. (The 99 % point, 16.8, let the camera stop 0.5 mm from the goal along the
// weakest direction while it still moved towards it.)
constexpr double kWithinNoiseChiSquare = 6.0;

}  // namespace

PoseFilter::PoseFilter(int dimension)
    : previous_(Eigen::VectorXd::Zero(dimension)), difference_(Eigen::VectorXd::Zero(dimension)) {}

void PoseFilter::Update(const Eigen::VectorXd& features, const InteractionMatrix& L,
                        const Matrix6d& H, const Vector6d& g, double error_squared,
                        const Vector6d& previous_step) {
  const Eigen::LDLT<Matrix6d> ldlt(H);
  const double count = static_cast<double>(features.size());
  // The residual ‖e − L c‖² = ‖e‖² − gᵀH⁻¹g of the frame's own fit, per degree of freedom left.
  residual_variance_ =
      std::max(error_squared - g.dot(ldlt.solve(g)), 0.0) / std::max(1.0, count - 6.0);
  const bool comparable = has_previous_ && features.size() == previous_.size() &&
                          L.rows() == features.size();
  Vector6d decorrelated = g;
  if (comparable) {
    difference_ = features - previous_;
    const double difference = difference_.squaredNorm();
    // A frame delivered again (a frame period longer than the control period) tells nothing.
    if (difference > 0.0) {
      const double motion = previous_step.dot(H * previous_step);
      variance_ = std::max(0.0, difference - motion) / (2.0 * count);
      decorrelated = g - L.transpose() * difference_ + H * previous_step;
    }
  }
  if (features.size() == previous_.size()) {
    previous_ = features;
    has_previous_ = true;
  }
  const Vector6d correction = ldlt.solve(decorrelated);
  const bool solved = ldlt.info() == Eigen::Success && ldlt.isPositive() && correction.allFinite();
  hessian_ = H;
  const Vector6d predicted = estimate_ + previous_step;
  // The step's share of the process noise, in units of R = σ²H⁻¹: kStepShare of the step, uᵀHu/σ².
  const double step_noise =
      variance_ > 0.0
          ? kStepShare * kStepShare * previous_step.dot(H * previous_step) / variance_
          : 0.0;
  const double prior = p_ + kProcessRatio + step_noise;
  const Vector6d innovation = correction - predicted;
  const double innovation_variance = variance_ * (prior + 1.0);
  const double chi_square = innovation.dot(H * innovation) / innovation_variance;
  innovation_mean_ = started_ ? Vector6d(innovation_mean_ + kMeanWeight * (innovation - innovation_mean_))
                              : Vector6d::Zero();
  const double mean_chi_square = innovation_mean_.dot(H * innovation_mean_) /
                                 (kMeanWeight / (2.0 - kMeanWeight) * innovation_variance);
  if (!solved || !comparable || !(variance_ > 0.0) || !started_ ||
      !(chi_square <= kRestartChiSquare) || !(mean_chi_square <= kRestartChiSquare)) {
    // The frame stands alone: the first, one after a disturbance, or nothing to weigh it against.
    started_ = solved && comparable && variance_ > 0.0;
    innovation_mean_.setZero();
    if (solved) estimate_ = correction;
    gain_ = 1.0;
    p_ = 1.0;
    return;
  }
  gain_ = prior / (prior + 1.0);
  estimate_ = predicted + gain_ * innovation;
  p_ = gain_;
}

bool PoseFilter::EstimateWithinNoise() const {
  if (!started_ || !(variance_ > 0.0)) return false;
  return estimate_.dot(hessian_ * estimate_) / (variance_ * p_) < kWithinNoiseChiSquare;
}

}  // namespace pvsim::servo
