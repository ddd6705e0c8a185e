// Least-squares fit of a polynomial gain field between two images, and its division.
#include "vision/illumination_compensation.h"

#include <Eigen/Cholesky>

#include <algorithm>

#include "core/errors.h"
#include "vision/robust_weighting.h"

namespace pvsim::vision {
namespace {

// The monomials of degree ≤ 3 in x, y at one point, by degree; only the first `terms` are used.
inline void Basis(double x, double y, double* phi) {
  phi[0] = 1.0;
  phi[1] = x;
  phi[2] = y;
  phi[3] = x * x;
  phi[4] = x * y;
  phi[5] = y * y;
  phi[6] = x * x * x;
  phi[7] = x * x * y;
  phi[8] = x * y * y;
  phi[9] = y * y * y;
}

// The refits sample every kRefitStride-th pixel of every kRefitStride-th row of the region: a
// field of at most ten terms needs far fewer pixels than the region has, and the weighting's
// medians are the refits' main cost (a full-resolution refit took about 3 ms a frame).
constexpr int kRefitStride = 4;

Eigen::Index RefitSamples(int extent) { return (extent + kRefitStride - 1) / kRefitStride; }

int TermsOfDegree(int degree) {
  PVSIM_THROW_UNLESS(degree >= 0 && degree <= 3, degree);
  return (degree + 1) * (degree + 2) / 2;
}

}  // namespace

int GainFieldDegree(IlluminationModel model) {
  // The enum lists the models by polynomial degree, none first.
  PVSIM_THROW_UNLESS(model != IlluminationModel::kNone, static_cast<int>(model));
  return static_cast<int>(model) - 1;
}

IlluminationCompensation::IlluminationCompensation(const Intrinsics& intrinsics, int degree,
                                                   int border, int robust_refits,
                                                   double min_scale)
    : intrinsics_(intrinsics),
      terms_(TermsOfDegree(degree)),
      border_(border),
      robust_refits_(robust_refits) {
  PVSIM_THROW_UNLESS(2 * border < intrinsics.width && 2 * border < intrinsics.height, border);
  PVSIM_THROW_UNLESS(robust_refits >= 0, robust_refits);
  coefficients_[0] = 1.0;
  if (robust_refits_ > 0) {
    const Eigen::Index pixels = RefitSamples(intrinsics.width - 2 * border) *
                                RefitSamples(intrinsics.height - 2 * border);
    weighting_ = std::make_unique<TukeyWeighting>(pixels, min_scale);
    residual_ = Eigen::VectorXd::Zero(pixels);
  }
}

IlluminationCompensation::~IlluminationCompensation() = default;

double IlluminationCompensation::GainAt(double x, double y) const {
  double phi[kMaxTerms];
  Basis(x, y, phi);
  double gain = 0.0;
  for (int i = 0; i < terms_; ++i) gain += coefficients_[i] * phi[i];
  return gain;
}

void IlluminationCompensation::FitGainField(const GrayImage& current, const GrayImage& desired,
                                            const TukeyWeighting* weighting) {
  const Intrinsics& k = intrinsics_;
  GainMatrix A = GainMatrix::Zero();
  GainVector b = GainVector::Zero();
  double phi[kMaxTerms];
  const double* weights = weighting ? weighting->weights().data() : nullptr;
  const int stride = weighting ? kRefitStride : 1;
  Eigen::Index pixel = 0;
  for (Eigen::Index v = border_; v < current.rows() - border_; v += stride) {
    const double y = (v - k.cy) / k.fy;
    for (Eigen::Index u = border_; u < current.cols() - border_; u += stride, ++pixel) {
      const double weight = weights ? weights[pixel] : 1.0;
      if (weight == 0.0) continue;
      Basis((u - k.cx) / k.fx, y, phi);
      const double reference = desired(v, u);
      for (int i = 0; i < terms_; ++i) {
        const double a_i = weight * phi[i] * reference;
        b[i] += a_i * current(v, u);
        for (int j = 0; j <= i; ++j) A(i, j) += a_i * phi[j] * reference;
      }
    }
  }
  A = A.selfadjointView<Eigen::Lower>();
  // Unused terms get an identity row so that one fixed-size solve serves every degree.
  for (int i = terms_; i < kMaxTerms; ++i) {
    A.row(i).setZero();
    A.col(i).setZero();
    A(i, i) = 1.0;
    b[i] = 0.0;
  }
  const Eigen::LDLT<GainMatrix> solver(A);
  if (solver.info() == Eigen::Success && A(0, 0) > 0.0) {
    coefficients_ = solver.solve(b);
  } else {
    coefficients_.setZero();
    coefficients_[0] = 1.0;
  }
}

void IlluminationCompensation::ComputeResidual(const GrayImage& current,
                                               const GrayImage& desired) {
  const Intrinsics& k = intrinsics_;
  Eigen::Index pixel = 0;
  for (Eigen::Index v = border_; v < current.rows() - border_; v += kRefitStride) {
    const double y = (v - k.cy) / k.fy;
    for (Eigen::Index u = border_; u < current.cols() - border_; u += kRefitStride, ++pixel) {
      residual_[pixel] = current(v, u) - GainAt((u - k.cx) / k.fx, y) * desired(v, u);
    }
  }
}

void IlluminationCompensation::Compensate(const GrayImage& current, const GrayImage& desired,
                                          GrayImage& compensated) {
  PVSIM_THROW_UNLESS(current.rows() == desired.rows() && current.cols() == desired.cols(),
                     current.rows(), desired.rows(), current.cols(), desired.cols());
  PVSIM_THROW_UNLESS(compensated.rows() == current.rows() && compensated.cols() == current.cols(),
                     compensated.rows(), compensated.cols());
  PVSIM_THROW_UNLESS(!weighting_ || (current.rows() == intrinsics_.height &&
                                      current.cols() == intrinsics_.width),
                     current.rows(), current.cols());
  FitGainField(current, desired, nullptr);
  // The refits stop early once the field no longer moves.
  constexpr double kSettledChange = 1e-7;
  for (int refit = 0; refit < robust_refits_; ++refit) {
    const GainVector previous = coefficients_;
    ComputeResidual(current, desired);
    weighting_->Compute(residual_);
    FitGainField(current, desired, weighting_.get());
    if ((coefficients_ - previous).cwiseAbs().maxCoeff() < kSettledChange) break;
  }
  // Gains below this are not lighting but a fit gone wrong (e.g. a dark image); they are clamped.
  constexpr double kMinimumGain = 0.2;
  const Intrinsics& k = intrinsics_;
  for (Eigen::Index v = 0; v < current.rows(); ++v) {
    const double y = (v - k.cy) / k.fy;
    for (Eigen::Index u = 0; u < current.cols(); ++u) {
      compensated(v, u) = current(v, u) / std::max(GainAt((u - k.cx) / k.fx, y), kMinimumGain);
    }
  }
}

}  // namespace pvsim::vision
