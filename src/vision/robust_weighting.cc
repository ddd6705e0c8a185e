#include "vision/robust_weighting.h"

#include <algorithm>
#include <cmath>

#include "core/errors.h"
#include "vision/normal_equations.h"

namespace pvsim::vision {
namespace {

// Rows of L scaled by √w at a time, on the stack.
constexpr Eigen::Index kBlockRows = 64;

}  // namespace

TukeyWeighting::TukeyWeighting(Eigen::Index max_dimension, double min_scale)
    : weights_(Eigen::VectorXd::Ones(max_dimension)),
      scratch_(Eigen::VectorXd::Zero(max_dimension)),
      residual_(Eigen::VectorXd::Zero(max_dimension)),
      min_scale_(min_scale) {}

double TukeyWeighting::MedianOfScratch(Eigen::Index n) {
  double* begin = scratch_.data();
  double* middle = begin + n / 2;
  std::nth_element(begin, middle, begin + n);
  if (n % 2 == 1) return *middle;
  // Even n: the mean of the two middle values, the larger of the lower half being the other.
  return 0.5 * (*middle + *std::max_element(begin, middle));
}

void TukeyWeighting::Compute(const Eigen::Ref<const Eigen::VectorXd>& e) {
  const Eigen::Index n = e.size();
  PVSIM_THROW_UNLESS(n > 0 && n <= weights_.size(), n, weights_.size());
  size_ = n;
  scratch_.head(n) = e;
  centre_ = MedianOfScratch(n);
  scratch_.head(n) = (e.array() - centre_).abs();
  const double mean_absolute = scratch_.head(n).mean();
  const double mad = MedianOfScratch(n);
  scale_ = std::max(min_scale_,
                    mad > 0.0 ? kMadToSigma * mad : std::sqrt(M_PI / 2.0) * mean_absolute);
  if (!(scale_ > 0.0)) {
    weights_.head(n).setOnes();
    return;
  }
  const double inverse = 1.0 / (kTuning * scale_);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double u = (e[i] - centre_) * inverse;
    const double v = 1.0 - u * u;
    weights_[i] = v > 0.0 ? v * v : 0.0;
  }
}

void TukeyWeighting::NormalEquations(const Eigen::Ref<const InteractionMatrix>& L,
                                     const Eigen::Ref<const Eigen::VectorXd>& e, Matrix6d* H,
                                     Vector6d* g) const {
  PVSIM_THROW_UNLESS(L.rows() == size_ && e.size() == size_, L.rows(), e.size(), size_);
  NormalEquationsAccumulator accumulator;
  alignas(16) double rows[6 * kBlockRows];
  alignas(16) double errors[kBlockRows];
  for (Eigen::Index first = 0; first < size_; first += kBlockRows) {
    const Eigen::Index count = std::min(kBlockRows, size_ - first);
    for (Eigen::Index i = 0; i < count; ++i) {
      const double root = std::sqrt(weights_[first + i]);
      for (int j = 0; j < 6; ++j) rows[6 * i + j] = root * L(first + i, j);
      errors[i] = root * e[first + i];
    }
    accumulator.AddRows(rows, errors, count);
  }
  accumulator.Finish(H, g);
}

void TukeyWeighting::Fit(const Eigen::Ref<const InteractionMatrix>& L,
                         const Eigen::Ref<const Eigen::VectorXd>& e, int refits, Matrix6d* H,
                         Vector6d* g) {
  const Eigen::Index n = e.size();
  Compute(e);
  NormalEquations(L, e, H, g);
  for (int refit = 0; refit < refits; ++refit) {
    const Vector6d x = H->ldlt().solve(*g);
    residual_.head(n).noalias() = e - L * x;
    Compute(residual_.head(n));
    NormalEquations(L, e, H, g);
  }
}

double TukeyWeighting::WeightedNorm(const Eigen::Ref<const Eigen::VectorXd>& e) const {
  PVSIM_THROW_UNLESS(e.size() == size_, e.size(), size_);
  return std::sqrt((weights_.head(size_).array() * e.array().square()).sum());
}

}  // namespace pvsim::vision
