// The features of a Gaussian-blurred image (or a difference of two Gaussians), with the
// interaction matrix that is exact for them: the scale space of the wide-basin schedule.
#pragma once

#include <memory>

#include "core/types.h"
#include "vision/feature.h"
#include "vision/luminance_feature.h"
#include "vision/scale_space.h"

namespace pvsim::vision {

/// Where a blurred stage samples its image. A blur of σ px leaves nothing finer than σ, so the
/// stage need not look at every pixel: the L_I region (the image minus the gradient filter's
/// radius) is averaged in blocks of d×d pixels, a box of variance (d² − 1)/12 px², and a Gaussian
/// on that coarse grid supplies the rest of σ².
struct BlurredGrid {
  /// The coarse grid never gets fewer samples than this across its shorter side.
  static constexpr int kMinCoarseSamples = 24;
  /// Blocks σ wide: the grid samples the blurred image at its own scale, and what aliases is below
  /// 1 % of the signal. The Jacobian stays exact whatever the grid.
  static constexpr double kBlockPerSigma = 1.0;

  PixelRegion region;            // full-resolution pixels where L_I exists
  int block_px = 1;              // d
  int coarse_rows = 0;           // ⌊region rows / d⌋
  int coarse_cols = 0;           // ⌊region cols / d⌋
  int coarse_border = 1;         // f's border on the coarse grid, coarse px
  double coarse_sigma_px = 0.0;  // the Gaussian on the coarse grid, coarse px
  Intrinsics coarse_intrinsics;  // the pinhole that the coarse grid's samples sit on

  /// d = ⌊block_per_sigma·σ⌋ (at least 1), lowered until, inside f's border (`border_px`
  /// full-resolution pixels beyond the region, rounded up to coarse samples, at least one), the
  /// coarse grid keeps kMinCoarseSamples and `min_coarse_px` (a transform's 2^J, say) across its
  /// shorter side.
  static BlurredGrid For(const Intrinsics& intrinsics, const PixelRegion& region, double sigma_px,
                         int border_px, int min_coarse_px, double block_per_sigma = kBlockPerSigma);
};

/// s = f(A·I) and L = f(A·L_I) for a feature f that is linear in the image (PVS, or LWT without
/// normalisation) and A = G_σc ∘ (d×d block average) ∘ (L_I region): under brightness constancy
/// d(A·I)/dt = A·(L_I·v), so taking the six L_I columns through the same A gives the exact
/// Jacobian of the blurred features. The gradient of the blurred image would not: near the image
/// edge the blur sees replicated pixels that do not move with the scene, and the x, y factors of
/// L_I do not commute with the blur. f is built for the coarse grid (BlurredGrid); its dimension is
/// the feature's. Sized at construction; nothing allocates per frame.
///
/// With a surround (ratio k > 1) A is the difference of Gaussians G_σ − G_kσ (still linear, so L
/// stays exact): what a light change adds is a gain field smoother than the image, and at coarse σ
/// its product with the image's mean brightness is larger than the pose signal left by the blur,
/// while its product with the band-passed texture is a few percent of it (docs/wide-basin.md).
///
/// With contrast normalisation the stage's features are s̃ = P·s / r, P the centring and r the RMS of
/// P·s, and L̃ = (I − ĉĉᵀ)·P·L / r with ĉ = P·s / ‖P·s‖, the exact Jacobian of that map: ½‖s̃ − s̃*‖²
/// is N(1 − ρ) for ρ the zero-mean normalised correlation of s and s*, which a light gain or offset
/// (for PVS; a gain for LWT) and a loss of contrast leave alone.
class BlurredFeature : public Feature {
 public:
  /// No surround: a plain Gaussian stage.
  static constexpr double kNoSurround = 0.0;

  /// @param inner f on the coarse grid of `grid`; @param luminance the full-resolution gradient
  /// filter, depth mode, Z* and interaction mode; @param sigma_px the blur, px; @param
  /// surround_ratio k of the subtracted G_kσ, kNoSurround or above 1.
  /// @throws InternalError if the grid's region is not that of the gradient filter or the ratio is
  /// neither; a surround wider than ScaleSpaceBlur allows throws at the first frame (the factory
  /// refuses it as an input error).
  BlurredFeature(std::unique_ptr<Feature> inner, const Intrinsics& intrinsics,
                 const LuminanceOptions& luminance, double sigma_px, const BlurredGrid& grid,
                 double surround_ratio = kNoSurround, bool normalise_contrast = false);

  /// The surround's σ on the coarse grid (coarse px) for a stage of σ px on `grid`; 0 without one.
  static double CoarseSurroundSigma(const BlurredGrid& grid, double sigma_px,
                                    double surround_ratio);

  double sigma_px() const { return sigma_px_; }
  const BlurredGrid& grid() const { return grid_; }

  void ComputeFeatures(const GrayImage& image, Eigen::Ref<Eigen::VectorXd> s) override;
  void ComputeInteraction(const Frame& frame, Eigen::Ref<InteractionMatrix> L) override;

 protected:
  void ComputeFeaturesAndInteraction(const Frame& frame, Eigen::Ref<Eigen::VectorXd> s,
                                     Eigen::Ref<InteractionMatrix> L) override;

 private:
  // s and L of A·I and A·L_I, before any normalisation.
  void ComputeBlurredFeatures(const GrayImage& image, Eigen::Ref<Eigen::VectorXd> s);
  void ComputeBlurredInteraction(const Frame& frame, Eigen::Ref<InteractionMatrix> L);
  // L ← (I − ĉĉᵀ)·P·L / r for the blurred features s (not yet normalised).
  static void NormaliseInteraction(const Eigen::Ref<const Eigen::VectorXd>& s,
                                   Eigen::Ref<InteractionMatrix> L);
  // s ← P·s / r.
  static void NormaliseFeatures(Eigen::Ref<Eigen::VectorXd> s);

  // block_sums_ = the d×d block averages of one plane of full-resolution values.
  void AverageBlocks(const Eigen::Ref<const Image>& plane);
  // coarse_ = G_σc ∗ blocks (− G_kσc ∗ blocks with a surround).
  void Filter(const Eigen::Ref<const Image>& blocks);

  std::unique_ptr<Feature> inner_;
  LuminanceInteraction interaction_rows_;
  double sigma_px_;
  double coarse_surround_sigma_px_;
  bool normalise_contrast_;
  BlurredGrid grid_;
  ScaleSpaceBlur blur_;
  ScaleSpaceBlur surround_blur_;  // its own, so neither re-prepares its passes per call
  Image row_planes_;              // 6 × region cols: the L_I columns of one region row
  Image row_sums_;                // 6 × region cols: those of the d rows of one block row, summed
  Image block_columns_;     // 6·coarse rows × coarse cols: the block averages of the L_I columns
  Image block_sums_;        // coarse rows × coarse cols
  GrayImage coarse_;        // coarse rows × coarse cols: what f sees
  GrayImage surround_;      // coarse rows × coarse cols: G_kσc ∗ blocks
  Eigen::VectorXd column_;  // N: f of one column of A·L_I
  Eigen::VectorXd raw_;     // N: s of the frame whose L̃ alone is asked for
};

}  // namespace pvsim::vision
