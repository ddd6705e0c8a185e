// Least-squares fit of a polynomial gain field between two images, and its division.
#include "vision/illumination_compensation.h"

#include <algorithm>
#include <cmath>

#include "core/errors.h"
#include "vision/robust_weighting.h"

namespace pvsim::vision {
namespace {

constexpr int kMaxMomentPower = 2 * IlluminationCompensation::kMaxDegree;

// The index of the monomial x^i y^j among the basis's terms: by degree i + j and, within a degree,
// by falling powers of x (1, x, y, x², xy, y², …).
constexpr int Monomial(int i, int j) { return (i + j) * (i + j + 1) / 2 + j; }

// The refits sample every kRefitStride-th pixel of every kRefitStride-th row of the region: a
// field of at most 21 terms needs far fewer pixels than the region has, and the weighting's
// medians are the refits' main cost (a full-resolution refit took about 3 ms a frame).
constexpr int kRefitStride = 4;

Eigen::Index RefitSamples(int extent) { return (extent + kRefitStride - 1) / kRefitStride; }

int TermsOfDegree(int degree) {
  PVSIM_THROW_UNLESS(degree >= 0 && degree <= IlluminationCompensation::kMaxDegree, degree);
  return (degree + 1) * (degree + 2) / 2;
}

// Rows 0 … powers of `coordinates`' powers 0 … powers - 1, one column per coordinate.
Eigen::MatrixXd Powers(const Eigen::VectorXd& coordinates, int powers) {
  Eigen::MatrixXd table(powers, coordinates.size());
  for (Eigen::Index c = 0; c < coordinates.size(); ++c) {
    table(0, c) = 1.0;
    for (int p = 1; p < powers; ++p) table(p, c) = table(p - 1, c) * coordinates[c];
  }
  return table;
}

// Unused terms get a unit diagonal so that one fixed-size solve serves every degree; their rows
// and columns of A, and their entries of b, are left at 0 by the fits, so they solve to 0.
void PadUnusedTerms(int terms, IlluminationCompensation::GainMatrix& A) {
  A.diagonal().tail(IlluminationCompensation::kMaxTerms - terms).setOnes();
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
      degree_(degree),
      terms_(TermsOfDegree(degree)),
      border_(border),
      robust_refits_(robust_refits),
      scale_(std::max(0.5 * intrinsics.width / intrinsics.fx,
                      0.5 * intrinsics.height / intrinsics.fy)),
      desired_(GrayImage::Zero(intrinsics.height, intrinsics.width)),
      row_moments_(Eigen::VectorXd::Zero(degree + 1)),
      row_gain_(Eigen::VectorXd::Zero(degree + 1)) {
  PVSIM_THROW_UNLESS(2 * border < intrinsics.width && 2 * border < intrinsics.height, border);
  PVSIM_THROW_UNLESS(robust_refits >= 0, robust_refits);
  const Intrinsics& k = intrinsics_;
  Eigen::VectorXd x(k.width), y(k.height);
  for (int u = 0; u < k.width; ++u) x[u] = (u - k.cx) / k.fx / scale_;
  for (int v = 0; v < k.height; ++v) y[v] = (v - k.cy) / k.fy / scale_;
  x_powers_ = Powers(x, 2 * degree + 1);
  y_powers_ = Powers(y, 2 * degree + 1);
  SetUnitGain();
  if (robust_refits_ > 0) {
    const Eigen::Index pixels = RefitSamples(intrinsics.width - 2 * border) *
                                RefitSamples(intrinsics.height - 2 * border);
    weighting_ = std::make_unique<TukeyWeighting>(pixels, min_scale);
    residual_ = Eigen::VectorXd::Zero(pixels);
  }
}

IlluminationCompensation::~IlluminationCompensation() = default;

IlluminationCompensation::GainVector IlluminationCompensation::coefficients() const {
  GainVector normalised = coefficients_;
  for (int i = 0; i <= degree_; ++i) {
    for (int j = 0; i + j <= degree_; ++j) normalised[Monomial(i, j)] /= std::pow(scale_, i + j);
  }
  return normalised;
}

void IlluminationCompensation::PrepareDesired(const GrayImage& desired) {
  // Compensate has checked that desired is of the camera's size, as desired_ is.
  if (desired_ == desired) return;
  desired_ = desired;
  // Σ I*² x^p y^q over the region for p, q ≤ 2·degree, through each row's moments in x.
  Eigen::Matrix<double, kMaxMomentPower + 1, kMaxMomentPower + 1> moments;
  moments.setZero();
  Eigen::Matrix<double, kMaxMomentPower + 1, 1> row;
  const int powers = 2 * degree_ + 1;
  for (Eigen::Index v = border_; v < desired.rows() - border_; ++v) {
    row.setZero();
    for (Eigen::Index u = border_; u < desired.cols() - border_; ++u) {
      const double weight = desired(v, u) * desired(v, u);
      for (int p = 0; p < powers; ++p) row[p] += x_powers_(p, u) * weight;
    }
    for (int p = 0; p < powers; ++p) {
      for (int q = 0; q < powers; ++q) moments(p, q) += y_powers_(q, v) * row[p];
    }
  }
  GainMatrix A = GainMatrix::Zero();
  for (int i = 0; i <= degree_; ++i) {
    for (int j = 0; i + j <= degree_; ++j) {
      for (int k = 0; k <= degree_; ++k) {
        for (int l = 0; k + l <= degree_; ++l) A(Monomial(i, j), Monomial(k, l)) = moments(i + k, j + l);
      }
    }
  }
  PadUnusedTerms(terms_, A);
  plain_solver_.compute(A);
  plain_fit_ok_ = plain_solver_.info() == Eigen::Success && A(0, 0) > 0.0;
}

void IlluminationCompensation::FitGainField(const GrayImage& current) {
  GainVector b = GainVector::Zero();
  for (Eigen::Index v = border_; v < current.rows() - border_; ++v) {
    row_moments_.setZero();
    for (Eigen::Index u = border_; u < current.cols() - border_; ++u) {
      const double product = desired_(v, u) * current(v, u);
      for (int i = 0; i <= degree_; ++i) row_moments_[i] += x_powers_(i, u) * product;
    }
    for (int i = 0; i <= degree_; ++i) {
      for (int j = 0; i + j <= degree_; ++j) b[Monomial(i, j)] += y_powers_(j, v) * row_moments_[i];
    }
  }
  if (plain_fit_ok_) {
    coefficients_ = plain_solver_.solve(b);
  } else {
    SetUnitGain();
  }
}

void IlluminationCompensation::RefitGainField(const GrayImage& current,
                                              const TukeyWeighting& weighting) {
  GainMatrix A = GainMatrix::Zero();
  GainVector b = GainVector::Zero();
  double phi[kMaxTerms] = {};  // the first terms_ are set at each sample
  const double* weights = weighting.weights().data();
  Eigen::Index pixel = 0;
  for (Eigen::Index v = border_; v < current.rows() - border_; v += kRefitStride) {
    for (Eigen::Index u = border_; u < current.cols() - border_; u += kRefitStride, ++pixel) {
      const double weight = weights[pixel];
      if (weight == 0.0) continue;
      for (int i = 0; i <= degree_; ++i) {
        for (int j = 0; i + j <= degree_; ++j) phi[Monomial(i, j)] = x_powers_(i, u) * y_powers_(j, v);
      }
      const double reference = desired_(v, u);
      for (int i = 0; i < terms_; ++i) {
        const double a_i = weight * phi[i] * reference;
        b[i] += a_i * current(v, u);
        for (int j = 0; j <= i; ++j) A(i, j) += a_i * phi[j] * reference;
      }
    }
  }
  A = A.selfadjointView<Eigen::Lower>();
  PadUnusedTerms(terms_, A);
  const Eigen::LDLT<GainMatrix> solver(A);
  if (solver.info() == Eigen::Success && A(0, 0) > 0.0) {
    coefficients_ = solver.solve(b);
  } else {
    SetUnitGain();
  }
}

void IlluminationCompensation::SetUnitGain() {
  coefficients_.setZero();
  coefficients_[0] = 1.0;
}

void IlluminationCompensation::RowPolynomial(Eigen::Index v) {
  for (int i = 0; i <= degree_; ++i) {
    double sum = 0.0;
    for (int j = 0; i + j <= degree_; ++j) sum += coefficients_[Monomial(i, j)] * y_powers_(j, v);
    row_gain_[i] = sum;
  }
}

double IlluminationCompensation::RowGainAt(Eigen::Index u) const {
  if (degree_ == 0) return row_gain_[0];
  const double x = x_powers_(1, u);
  double gain = row_gain_[degree_];
  for (int i = degree_ - 1; i >= 0; --i) gain = gain * x + row_gain_[i];
  return gain;
}

void IlluminationCompensation::ComputeResidual(const GrayImage& current) {
  Eigen::Index pixel = 0;
  for (Eigen::Index v = border_; v < current.rows() - border_; v += kRefitStride) {
    RowPolynomial(v);
    for (Eigen::Index u = border_; u < current.cols() - border_; u += kRefitStride, ++pixel) {
      residual_[pixel] = current(v, u) - RowGainAt(u) * desired_(v, u);
    }
  }
}

void IlluminationCompensation::Compensate(const GrayImage& current, const GrayImage& desired,
                                          GrayImage& compensated) {
  PVSIM_THROW_UNLESS(current.rows() == desired.rows() && current.cols() == desired.cols(),
                     current.rows(), desired.rows(), current.cols(), desired.cols());
  PVSIM_THROW_UNLESS(compensated.rows() == current.rows() && compensated.cols() == current.cols(),
                     compensated.rows(), compensated.cols());
  PVSIM_THROW_UNLESS(current.rows() == intrinsics_.height && current.cols() == intrinsics_.width,
                     current.rows(), current.cols());
  PrepareDesired(desired);
  FitGainField(current);
  // The refits stop early once the field no longer moves.
  constexpr double kSettledChange = 1e-7;
  for (int refit = 0; refit < robust_refits_; ++refit) {
    const GainVector previous = coefficients_;
    ComputeResidual(current);
    weighting_->Compute(residual_);
    RefitGainField(current, *weighting_);
    if ((coefficients_ - previous).cwiseAbs().maxCoeff() < kSettledChange) break;
  }
  // Gains below this are not lighting but a fit gone wrong (e.g. a dark image); they are clamped.
  constexpr double kMinimumGain = 0.2;
  for (Eigen::Index v = 0; v < current.rows(); ++v) {
    RowPolynomial(v);
    for (Eigen::Index u = 0; u < current.cols(); ++u) {
      compensated(v, u) = current(v, u) / std::max(RowGainAt(u), kMinimumGain);
    }
  }
}

}  // namespace pvsim::vision
