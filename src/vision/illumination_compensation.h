// Illumination compensation: a smooth multiplicative gain field fitted between the current and the
// desired image, divided out of the current image before its features are computed.
#pragma once

#include <Eigen/Cholesky>

#include <memory>

#include "core/enum_names.h"
#include "core/types.h"

namespace pvsim::vision {

/// The illumination model divided out of the current image before its features: none, or a gain
/// field I ≈ g ⊙ I* that is a polynomial of degree 0 (one gain) to 5 over the image.
enum class IlluminationModel { kNone, kGain, kPlanar, kQuadratic, kCubic, kQuartic, kQuintic };

/// The polynomial degree of a model's gain field (0 to 5); the model must not be kNone.
int GainFieldDegree(IlluminationModel model);

}  // namespace pvsim::vision

/// The models as specs name them (features.illumination).
template <>
struct pvsim::EnumNames<pvsim::vision::IlluminationModel> {
  static constexpr std::array<const char*, 7> kNames = {"none",  "gain",    "planar", "quadratic",
                                                        "cubic", "quartic", "quintic"};
};

namespace pvsim::vision {

class TukeyWeighting;

/// Fits I ≈ g ⊙ I* with g(x, y) a polynomial of normalised image coordinates (degree 0: one gain;
/// 1: planar; … 5: quintic) by least squares over the region inside `border`, then writes I / g.
/// Lighting multiplies the albedo, so a brighter key light is a constant gain and a spot adds a
/// smooth gain field: both leave I / g equal to the nominal-light image at the right pose,
/// restoring brightness constancy. Sized at construction; Compensate allocates nothing.
///
/// The plain fit's normal matrix depends on I* alone: it is built and factored when I* changes,
/// and each frame costs one pass over the region for the right-hand side (degree + 1 products a
/// pixel, from the rows' moments) and one for the division.
///
/// A robust fit (robust_refits > 0) then refits the field that many times by weighted least
/// squares over every fourth pixel of every fourth row, with Tukey's biweight (TukeyWeighting) of
/// each sampled pixel's residual I − g ⊙ I* under the last field: pixels the field cannot explain
/// (an occluder, whose brightness also moves the camera's auto gain) drop out, and the field is
/// that of the rest of the view.
class IlluminationCompensation {
 public:
  static constexpr int kMaxDegree = 5;
  static constexpr int kMaxTerms = (kMaxDegree + 1) * (kMaxDegree + 2) / 2;
  using GainMatrix = Eigen::Matrix<double, kMaxTerms, kMaxTerms>;
  using GainVector = Eigen::Matrix<double, kMaxTerms, 1>;

  /// @param degree 0 to kMaxDegree. @param border px left out of the fit on each side.
  /// @param robust_refits at most this many weighted refits after the plain fit (0: the plain fit
  /// alone); they stop once no coefficient moves by 1e-7.
  /// @param min_scale the least scale of the refits' weighting (gray levels).
  IlluminationCompensation(const Intrinsics& intrinsics, int degree, int border,
                           int robust_refits = 0, double min_scale = 0.0);
  ~IlluminationCompensation();
  IlluminationCompensation(const IlluminationCompensation&) = delete;
  IlluminationCompensation& operator=(const IlluminationCompensation&) = delete;

  /// Writes the compensated `current` into `compensated` (same size); `desired` is I*.
  void Compensate(const GrayImage& current, const GrayImage& desired, GrayImage& compensated);

  /// The gain coefficients of the last fit in normalised image coordinates ((u − cx)/fx,
  /// (v − cy)/fy), 1 + 0·x + … when nothing changed, by degree and, within a degree, by falling
  /// powers of x: 1, x, y, x², x·y, y², x³, x²y, xy², y³, x⁴, …; the terms above the degree are 0.
  GainVector coefficients() const;
  int terms() const { return terms_; }

 private:
  // Builds and factors the plain fit's normal matrix Σ I*² φ φᵀ when `desired` is not the I* of
  // the last call, and keeps a copy of it.
  void PrepareDesired(const GrayImage& desired);
  // The plain fit: coefficients_ by least squares over the region inside border_, every pixel
  // weighing 1.
  void FitGainField(const GrayImage& current);
  // The weighted fit over the refits' samples, each weighted by its weight (row-major order).
  void RefitGainField(const GrayImage& current, const TukeyWeighting& weighting);
  // residual_ = I − g ⊙ I* under coefficients_, at the refits' samples in row-major order.
  void ComputeResidual(const GrayImage& current);
  // g = 1: the field when nothing was fitted, or when a fit has no solution (e.g. a black I*).
  void SetUnitGain();
  // row_gain_ = the field along row v as a polynomial of the column's coordinate.
  void RowPolynomial(Eigen::Index v);
  double RowGainAt(Eigen::Index u) const;

  Intrinsics intrinsics_;
  int degree_;
  int terms_;
  int border_;
  int robust_refits_;
  // The basis is evaluated at x / scale_, y / scale_ (about ±1 across the image) to keep the
  // normal matrix well conditioned; coefficients() converts back.
  double scale_;
  Eigen::MatrixXd x_powers_;  // (2·degree + 1) × width: column u holds 1, x_u, x_u², …
  Eigen::MatrixXd y_powers_;  // (2·degree + 1) × height
  GrayImage desired_;         // the I* the plain fit's factorisation belongs to (black at first)
  bool plain_fit_ok_ = false;
  Eigen::LDLT<GainMatrix> plain_solver_;
  Eigen::VectorXd row_moments_;  // degree + 1
  Eigen::VectorXd row_gain_;     // degree + 1: the field along one row, by powers of x
  GainVector coefficients_ = GainVector::Zero();
  std::unique_ptr<TukeyWeighting> weighting_;  // null without refits
  Eigen::VectorXd residual_;                   // the region's pixels, with refits
};

}  // namespace pvsim::vision
