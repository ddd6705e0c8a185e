// Robust weighting of the feature error: an M-estimator (Tukey's biweight on a MAD scale) that
// lets features the model cannot explain (an occluder, a specular patch) drop out of the normal
// equations, as robust visual servoing does.
#pragma once

#include <Eigen/Core>

#include "core/enum_names.h"
#include "core/types.h"

namespace pvsim::vision {

/// Which M-estimator weights the error (features.robust).
enum class RobustEstimator {
  kNone,   ///< every feature weighs 1: H = LᵀL, g = Lᵀe
  kTukey,  ///< Tukey's biweight on the median-centred error, MAD scale: H = LᵀWL, g = LᵀWe
};

}  // namespace pvsim::vision

/// The estimators as specs name them (features.robust).
template <>
struct pvsim::EnumNames<pvsim::vision::RobustEstimator> {
  static constexpr std::array<const char*, 2> kNames = {"none", "tukey"};
};

namespace pvsim::vision {

/// Tukey's biweight weights of an error vector and the weighted normal equations, for vectors of
/// up to `max_dimension` entries; sized at construction, Compute and the normal equations then
/// allocate nothing.
///
/// With m = median(e), rᵢ = eᵢ − m, the scale σ = 1.4826 · median|rᵢ| (the MAD, a consistent
/// estimate of a normal's σ) and u = rᵢ / (c σ), c = 4.6851 (95 % efficiency at the normal):
///     wᵢ = (1 − u²)²  for |u| < 1,  0 otherwise.
/// When more than half the residuals are 0 (the MAD is 0), σ is the mean absolute residual times
/// √(π/2) instead; when every residual is 0, every weight is 1. σ is at least `min_scale`: near the
/// goal of a noise-free render the residuals of the features the model explains are only its
/// linearisation error (a MAD of about 10⁻³ gray levels was measured), and a scale that small
/// rejects the features with the steepest gradients, the most informative ones, which biases the
/// correction towards 0 and slows the servo down (docs/camera.md#robust-features).
class TukeyWeighting {
 public:
  static constexpr double kTuning = 4.6851;      // c
  static constexpr double kMadToSigma = 1.4826;  // 1 / Φ⁻¹(3/4)

  explicit TukeyWeighting(Eigen::Index max_dimension, double min_scale = 0.0);

  /// The weights of `e` (at most max_dimension entries); weights() then has e.size() entries.
  void Compute(const Eigen::Ref<const Eigen::VectorXd>& e);

  /// w (the size of the last Compute's e).
  Eigen::Ref<const Eigen::VectorXd> weights() const { return weights_.head(size_); }
  /// σ of the last Compute.
  double scale() const { return scale_; }
  /// The median m of the last Compute's e.
  double centre() const { return centre_; }

  /// H = LᵀWL and g = LᵀWe of the last Compute's weights, for L (N×6) and the same e.
  void NormalEquations(const Eigen::Ref<const InteractionMatrix>& L,
                       const Eigen::Ref<const Eigen::VectorXd>& e, Matrix6d* H,
                       Vector6d* g) const;

  /// The M-estimate of the linear model e ≈ L x by iteratively reweighted least squares: weights
  /// of e itself, then `refits` times the weights of the residual e − L x̂ of the weighted
  /// solution x̂ = (LᵀWL)⁻¹LᵀWe. Leaves the last weights in weights() and their H = LᵀWL, g = LᵀWe.
  /// The residual, not e, tells the features the model cannot explain from the ones it can: near
  /// the goal the explained features' e shrinks with the pose error, and weights of e would reject
  /// the steepest of them (a selection on the response, which biases x̂ towards 0).
  void Fit(const Eigen::Ref<const InteractionMatrix>& L, const Eigen::Ref<const Eigen::VectorXd>& e,
           int refits, Matrix6d* H, Vector6d* g);

  /// √(Σ wᵢ eᵢ²): the error norm of the weighted problem.
  double WeightedNorm(const Eigen::Ref<const Eigen::VectorXd>& e) const;

 private:
  // The median of scratch_'s first n entries, which it reorders.
  double MedianOfScratch(Eigen::Index n);

  Eigen::VectorXd weights_;  // max_dimension, the first size_ in use
  Eigen::VectorXd scratch_;  // max_dimension
  Eigen::VectorXd residual_;  // max_dimension, e − L x̂ in Fit
  Eigen::Index size_ = 0;
  double min_scale_ = 0.0;
  double scale_ = 0.0;
  double centre_ = 0.0;
};

}  // namespace pvsim::vision
