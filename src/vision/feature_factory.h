// FeatureSpec (the features.* block of a spec, typed) and MakeFeature, the one place that lists
// feature kinds.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/types.h"
#include "vision/blurred_feature.h"
#include "vision/feature.h"
#include "vision/illumination_compensation.h"
#include "vision/image_gradient.h"
#include "vision/lifting_transform.h"
#include "vision/luminance_feature.h"
#include "vision/robust_weighting.h"

namespace pvsim::vision {

/// The visual feature kind: raw luminance (PVS) or lifting-wavelet coefficients (LWT-PVS).
enum class FeatureType { kPvs, kLwt };

}  // namespace pvsim::vision

/// The kinds as specs name them (features.type).
template <>
struct pvsim::EnumNames<pvsim::vision::FeatureType> {
  static constexpr std::array<const char*, 2> kNames = {"pvs", "lwt"};
};

namespace pvsim::vision {

/// The feature of a spec and its interaction matrix (docs/method.md#features): the features.* keys
/// bind to these members, and the defaults are the ones users run.
struct FeatureSpec {
  FeatureType type = FeatureType::kLwt;
  int border = 10;  // px cropped on each side
  GradientFilter gradient = GradientFilter::kVisp7;
  DepthMode depth = DepthMode::kConstant;
  // The mean of L(I) and L(I*): from far starts the scale space lands in the goal's basin more
  // often with it (docs/wide-basin.md); ViSP's classical PVS uses the current image's.
  InteractionMode interaction = InteractionMode::kMean;
  int levels = 2;  // J, 1–5 (lwt)
  LiftingFilter filter = LiftingFilter::kCdf53;
  std::vector<Subband> subbands = AllSubbands(2);  // lwt, feature order; empty: all of `levels`
  std::vector<double> weights = std::vector<double>(7, 1.0);  // one per subband (> 0)
  bool normalize = false;                                     // z-score each subband (lwt)
  IlluminationModel illumination = IlluminationModel::kNone;  // gain field divided out first
  // The servo's M-estimator weighting of e in H and g (vision/robust_weighting.h); none by default.
  RobustEstimator robust = RobustEstimator::kNone;
  // The weighting's least scale σ, in the features' units (gray levels for pvs and lwt), and how
  // often it reweighs the residual e − L x̂ after the weights of e (docs/camera.md#robust-features).
  double robust_min_scale = 0.1;
  int robust_refits = 0;
};

/// Checks every field of the spec against the camera it will see.
/// @throws InputError("spec", "features.<field>", problem) naming the violated constraint.
void ValidateFeatureSpec(const FeatureSpec& spec, const Intrinsics& intrinsics);

/// Builds the feature the spec names for images of the given intrinsics, with the target at
/// `desired_depth` (Z*, m) in the desired camera.
/// @throws InputError as ValidateFeatureSpec does, or for Z* not > 0 (target.depth).
std::unique_ptr<Feature> MakeFeature(const FeatureSpec& spec, const Intrinsics& intrinsics,
                                     double desired_depth);

/// The same feature of images blurred by σ px (> 0), on the coarse grid that σ allows, with its
/// exact interaction matrix (BlurredFeature): one stage of the wide-basin schedule's scale space.
/// With a surround ratio k (> 1) the stage sees G_σ − G_kσ of the image; with `normalise_contrast`
/// its features are centred and scaled to unit RMS.
/// @throws InputError as ValidateFeatureSpec does, for normalised LWT (not linear in the image), a
/// border below the gradient filter's radius, or a surround ratio neither 0 nor above 1 or too
/// wide for the grid (schedule.surround_ratio).
std::unique_ptr<BlurredFeature> MakeBlurredFeature(
    const FeatureSpec& spec, const Intrinsics& intrinsics, double desired_depth, double sigma_px,
    double block_per_sigma = BlurredGrid::kBlockPerSigma,
    double surround_ratio = BlurredFeature::kNoSurround, bool normalise_contrast = false);

}  // namespace pvsim::vision
