// The Gaussian scale space of the wide-basin schedule: a low-pass of the gray image whose σ is
// annealed from coarse to fine during one episode (docs/wide-basin.md).
#pragma once

#include <vector>

#include "core/types.h"

namespace pvsim::vision {

/// Blurs gray images with a Gaussian of standard deviation σ (px), replicated borders. Small σ use
/// the sampled Gaussian; from kBoxCascadeSigmaPx on, three box filters whose widths give exactly
/// the variance σ² (Wells 1986), O(1) work per pixel whatever σ. Any linear, shift-invariant
/// low-pass keeps brightness constancy (d(G∗I)/dt = G∗dI/dt), so the interaction matrix of the
/// blurred image stays that of its own gradient; the Gaussian shape only sets how fast detail goes.
/// Both directions run as passes down the columns (whole rows at a time, which vectorise), the
/// second on the transposed image. Sized at construction; Apply allocates nothing.
class ScaleSpaceBlur {
 public:
  static constexpr double kBoxCascadeSigmaPx = 3.0;
  /// The least σ a blur may take the cascade from: below it the boxes are one to three px wide, far
  /// from a Gaussian.
  static constexpr double kMinBoxCascadeSigmaPx = 1.5;
  static constexpr double kMaxSigmaPx = 64.0;

  /// @param box_cascade_from_px the σ from which the box cascade replaces the sampled Gaussian; a
  /// blur whose exact shape matters less (a surround) may take it from lower σ, where it is
  /// cheaper.
  ScaleSpaceBlur(int width, int height, double box_cascade_from_px = kBoxCascadeSigmaPx);

  /// out = G_σ ∗ in (in and out H×W of the constructor, distinct); σ = 0 copies.
  /// @throws InternalError for σ outside [0, kMaxSigmaPx] or a size mismatch.
  void Apply(const Eigen::Ref<const Image>& in, double sigma_px, Eigen::Ref<Image> out);

  /// The radii of the box passes for σ (px), empty below kBoxCascadeSigmaPx; their variances
  /// Σ ((2r+1)² − 1)/12 add up to σ² within the rounding of the one mixed pass count.
  static std::vector<int> BoxRadii(double sigma_px,
                                   double box_cascade_from_px = kBoxCascadeSigmaPx);

 private:
  void Prepare(double sigma_px);
  using ConstView = Eigen::Ref<const Image>;
  using View = Eigen::Ref<Image>;
  // Blurs down the columns of `in` with every pass; the result lands in `a` or `b`: returns true
  // for `a`.
  bool ColumnPasses(const ConstView& in, View a, View b);
  void BoxColumns(const ConstView& in, int radius, View out);
  void GaussianColumns(const ConstView& in, View out);

  int width_;
  int height_;
  double box_cascade_from_px_;
  double sigma_px_ = -1.0;        // the σ the passes below are prepared for
  std::vector<int> box_radii_;    // box cascade: the radius of each pass
  std::vector<double> gaussian_;  // sampled Gaussian: 2r+1 normalised taps, else empty
  Image scratch_;                 // H×W
  Image transposed_;              // W×H
  Image transposed_a_;            // W×H
  Image transposed_b_;            // W×H
  Eigen::RowVectorXd sum_;        // the running sum of one box pass, max(W, H)
};

}  // namespace pvsim::vision
