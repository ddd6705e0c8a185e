// Illumination compensation: a smooth multiplicative gain field fitted between the current and the
// desired image, divided out of the current image before its features are computed.
#pragma once

#include <memory>

#include "core/enum_names.h"
#include "core/types.h"

namespace pvsim::vision {

/// The illumination model divided out of the current image before its features: none, or a gain
/// field I ≈ g ⊙ I* that is constant, planar, quadratic or cubic over the image.
enum class IlluminationModel { kNone, kGain, kPlanar, kQuadratic, kCubic };

/// The polynomial degree of a model's gain field (0 to 3); the model must not be kNone.
int GainFieldDegree(IlluminationModel model);

}  // namespace pvsim::vision

/// The models as specs name them (features.illumination).
template <>
struct pvsim::EnumNames<pvsim::vision::IlluminationModel> {
  static constexpr std::array<const char*, 5> kNames = {"none", "gain", "planar", "quadratic",
                                                        "cubic"};
};

namespace pvsim::vision {

class TukeyWeighting;

/// Fits I ≈ g ⊙ I* with g(x, y) a polynomial of normalised image coordinates (degree 0: one gain;
/// 1: planar; 2: quadratic; 3: cubic) by least squares over the region inside `border`, then writes
/// I / g. Lighting multiplies the albedo, so a brighter key light is a constant gain and a spot
/// adds a smooth gain field: both leave I / g equal to the nominal-light image at the right pose,
/// restoring brightness constancy. Sized at construction; Compensate allocates nothing.
///
/// A robust fit (robust_refits > 0) then refits the field that many times by weighted least
/// squares over every fourth pixel of every fourth row, with Tukey's biweight (TukeyWeighting) of
/// each sampled pixel's residual I − g ⊙ I* under the last field: pixels the field cannot explain
/// (an occluder, whose brightness also moves the camera's auto gain) drop out, and the field is
/// that of the rest of the view.
class IlluminationCompensation {
 public:
  static constexpr int kMaxTerms = 10;  // the monomials of degree ≤ 3
  using GainMatrix = Eigen::Matrix<double, kMaxTerms, kMaxTerms>;
  using GainVector = Eigen::Matrix<double, kMaxTerms, 1>;

  /// @param degree 0 to 3. @param border px left out of the fit on each side.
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

  /// The gain coefficients of the last fit (1 + 0·x + … when nothing changed), in the order
  /// 1, x, y, x², x·y, y², x³, x²y, xy², y³.
  const GainVector& coefficients() const { return coefficients_; }
  int terms() const { return terms_; }

 private:
  // Fits coefficients_ by least squares over the region inside border_, every pixel weighing 1;
  // with a weighting, over the refits' samples, each weighted by its weight (row-major order).
  void FitGainField(const GrayImage& current, const GrayImage& desired,
                    const TukeyWeighting* weighting);
  // residual_ = I − g ⊙ I* under coefficients_, at the refits' samples in row-major order.
  void ComputeResidual(const GrayImage& current, const GrayImage& desired);
  double GainAt(double x, double y) const;

  Intrinsics intrinsics_;
  int terms_;
  int border_;
  int robust_refits_;
  GainVector coefficients_ = GainVector::Zero();
  std::unique_ptr<TukeyWeighting> weighting_;  // null without refits
  Eigen::VectorXd residual_;                   // the region's pixels, with refits
};

}  // namespace pvsim::vision
