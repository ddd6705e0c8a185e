// FeatureSpec (the features.* block of a spec) and MakeFeature, the one place that lists feature
// kinds.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/types.h"
#include "vision/blurred_feature.h"
#include "vision/feature.h"

namespace pvsim::vision {

/// One entry of features.subbands: a subband name ("A2", "H1", "V1", "D2", …) and its weight.
struct SubbandSpec {
  std::string name;
  double weight = 1.0;
};

/// The features.* keys of a spec, as plain values with their defaults.
struct FeatureSpec {
  std::string type = "pvs";        // features.type: "pvs" | "lwt"
  int border = 10;                 // features.border (px)
  std::string gradient = "visp";   // features.gradient: "visp" | "central" | "sobel" | "central8"
  std::string depth = "constant";  // features.depth: "constant" (Z*) | "rendered"
  std::string interaction = "current";  // features.interaction: "desired" | "current" | "mean"
  double desired_depth = 0.8;           // Z* (m); the episode fills it from target.depth
  int levels = 2;                       // features.levels: J, 1–5 (lwt)
  std::string filter = "cdf53";  // features.filter: "haar" | "cdf53" | "cdf97" | "thesis" (lwt)
  std::vector<SubbandSpec> subbands;  // features.subbands (lwt); empty: every subband, weight 1
  bool normalise = false;             // features.normalise (lwt): per-subband z-scores
};

/// The valid values of features.type, in the order listed in error messages.
std::vector<std::string> FeatureTypes();

/// Checks every field of the spec against the camera it will see.
/// @throws InputError("spec", "features.<field>", problem) naming the valid values.
void ValidateFeatureSpec(const FeatureSpec& spec, const Intrinsics& intrinsics);

/// Builds the feature the spec names for images of the given intrinsics.
/// @throws InputError as ValidateFeatureSpec does, e.g. for an unknown features.type.
std::unique_ptr<Feature> MakeFeature(const FeatureSpec& spec, const Intrinsics& intrinsics);

/// The same feature of images blurred by σ px (> 0), on the coarse grid that σ allows, with its
/// exact interaction matrix (BlurredFeature): one stage of the wide-basin schedule's scale space.
/// With a surround ratio k (> 1) the stage sees G_σ − G_kσ of the image.
/// @throws InputError as ValidateFeatureSpec does, for normalised LWT (not linear in the image), a
/// border below the gradient filter's radius, or a surround ratio neither 0 nor above 1 or too
/// wide for the grid (schedule.surround_ratio).
std::unique_ptr<BlurredFeature> MakeBlurredFeature(
    const FeatureSpec& spec, const Intrinsics& intrinsics, double sigma_px,
    double block_per_sigma = BlurredGrid::kBlockPerSigma,
    double surround_ratio = BlurredFeature::kNoSurround);

}  // namespace pvsim::vision
