// Least-squares fit of a polynomial gain field between two images, and its division.
#include "vision/illumination_compensation.h"

#include <Eigen/Cholesky>

#include <algorithm>

#include "core/errors.h"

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
                                                   int border)
    : intrinsics_(intrinsics), terms_(TermsOfDegree(degree)), border_(border) {
  PVSIM_THROW_UNLESS(2 * border < intrinsics.width && 2 * border < intrinsics.height, border);
  coefficients_[0] = 1.0;
}

void IlluminationCompensation::Compensate(const GrayImage& current, const GrayImage& desired,
                                          GrayImage& compensated) {
  PVSIM_THROW_UNLESS(current.rows() == desired.rows() && current.cols() == desired.cols(),
                     current.rows(), desired.rows(), current.cols(), desired.cols());
  PVSIM_THROW_UNLESS(compensated.rows() == current.rows() && compensated.cols() == current.cols(),
                     compensated.rows(), compensated.cols());
  const Intrinsics& k = intrinsics_;
  GainMatrix A = GainMatrix::Zero();
  GainVector b = GainVector::Zero();
  double phi[kMaxTerms];
  for (Eigen::Index v = border_; v < current.rows() - border_; ++v) {
    const double y = (v - k.cy) / k.fy;
    for (Eigen::Index u = border_; u < current.cols() - border_; ++u) {
      Basis((u - k.cx) / k.fx, y, phi);
      const double reference = desired(v, u);
      for (int i = 0; i < terms_; ++i) {
        const double a_i = phi[i] * reference;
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
  // Gains below this are not lighting but a fit gone wrong (e.g. a dark image); they are clamped.
  constexpr double kMinimumGain = 0.2;
  for (Eigen::Index v = 0; v < current.rows(); ++v) {
    const double y = (v - k.cy) / k.fy;
    for (Eigen::Index u = 0; u < current.cols(); ++u) {
      Basis((u - k.cx) / k.fx, y, phi);
      double gain = 0.0;
      for (int i = 0; i < terms_; ++i) gain += coefficients_[i] * phi[i];
      compensated(v, u) = current(v, u) / std::max(gain, kMinimumGain);
    }
  }
}

}  // namespace pvsim::vision
