// The feature registry: spec validation and construction of every kind (pvs, lwt).
#include "vision/feature_factory.h"

#include <algorithm>

#include "core/errors.h"
#include "vision/image_gradient.h"
#include "vision/lifting_transform.h"
#include "vision/luminance_feature.h"
#include "vision/lwt_feature.h"

namespace pvsim::vision {

namespace {

constexpr const char* kSpecFile = "spec";

[[noreturn]] void Fail(const std::string& field, const std::string& problem) {
  throw InputError(kSpecFile, "features." + field, problem);
}

LuminanceOptions LuminanceOf(const FeatureSpec& spec, const Intrinsics& intrinsics) {
  LuminanceOptions options;
  options.gradient = spec.gradient;
  // An estimated depth reaches the features as the frame's depth image, which the servo fills.
  options.depth = spec.depth == DepthMode::kEstimated ? DepthMode::kRendered : spec.depth;
  options.interaction = spec.interaction;
  const int radius = GradientRadius(options.gradient);
  if (spec.border < radius) {
    Fail("border", "must be >= " + std::to_string(radius) + " for the " + ToString(spec.gradient) +
                       " gradient, got " + std::to_string(spec.border));
  }
  if (intrinsics.width - 2 * spec.border < 1 || intrinsics.height - 2 * spec.border < 1) {
    Fail("border", "leaves no pixel of the " + std::to_string(intrinsics.width) + "x" +
                       std::to_string(intrinsics.height) + " image, got " +
                       std::to_string(spec.border));
  }
  options.border = spec.border;
  return options;
}

void CheckSubbands(const FeatureSpec& spec) {
  if (spec.weights.size() != spec.subbands.size() && !spec.subbands.empty()) {
    Fail("weights", "has " + std::to_string(spec.weights.size()) +
                        " entries but features.subbands has " +
                        std::to_string(spec.subbands.size()));
  }
  for (std::size_t i = 0; i < spec.subbands.size(); ++i) {
    const Subband& subband = spec.subbands[i];
    if (subband.level < 1 || subband.level > spec.levels ||
        (subband.kind == SubbandKind::kA && subband.level != spec.levels)) {
      Fail("subbands", "subband '" + SubbandName(subband) + "' does not exist with levels = " +
                           std::to_string(spec.levels) + " (A only at level J)");
    }
    if (!(spec.weights[i] > 0.0)) {
      Fail("subbands", "weight of " + SubbandName(subband) + " must be > 0, got " +
                           RefusedValueText(spec.weights[i]));
    }
  }
}

LwtOptions LwtOf(const FeatureSpec& spec, const Intrinsics& intrinsics) {
  LwtOptions options;
  options.luminance = LuminanceOf(spec, intrinsics);
  if (spec.levels < 1 || spec.levels > 5) {
    Fail("levels", "must be in 1..5, got " + std::to_string(spec.levels));
  }
  options.levels = spec.levels;
  const int multiple = 1 << spec.levels;
  const int rows = intrinsics.height - 2 * spec.border, cols = intrinsics.width - 2 * spec.border;
  if (rows < multiple || cols < multiple) {
    Fail("levels", std::to_string(spec.levels) + " levels need a region of at least " +
                       std::to_string(multiple) + " px each way, the border leaves " +
                       std::to_string(cols) + "x" + std::to_string(rows));
  }
  options.filter = spec.filter;
  CheckSubbands(spec);
  for (std::size_t i = 0; i < spec.subbands.size(); ++i) {
    options.subbands.push_back({spec.subbands[i], spec.weights[i]});
  }
  options.normalise = spec.normalize;
  return options;
}

// Z* is the target's, not the feature's, but every kind's interaction matrix needs it.
double DesiredDepth(double desired_depth) {
  if (!(desired_depth > 0.0)) {
    throw InputError(kSpecFile, "target.depth",
                     "must be > 0, got " + RefusedValueText(desired_depth));
  }
  return desired_depth;
}

}  // namespace

void ValidateFeatureSpec(const FeatureSpec& spec, const Intrinsics& intrinsics) {
  if (spec.type == FeatureType::kPvs) {
    LuminanceOf(spec, intrinsics);
  } else {
    LwtOf(spec, intrinsics);
  }
}

std::unique_ptr<Feature> MakeFeature(const FeatureSpec& spec, const Intrinsics& intrinsics,
                                     double desired_depth) {
  if (spec.type == FeatureType::kPvs) {
    LuminanceOptions options = LuminanceOf(spec, intrinsics);
    options.desired_depth = DesiredDepth(desired_depth);
    return std::make_unique<LuminanceFeature>(intrinsics, options);
  }
  LwtOptions options = LwtOf(spec, intrinsics);
  options.luminance.desired_depth = DesiredDepth(desired_depth);
  return std::make_unique<LwtFeature>(intrinsics, options);
}

std::unique_ptr<BlurredFeature> MakeBlurredFeature(const FeatureSpec& spec,
                                                   const Intrinsics& intrinsics,
                                                   double desired_depth, double sigma_px,
                                                   double block_per_sigma, double surround_ratio,
                                                   bool normalise_contrast) {
  ValidateFeatureSpec(spec, intrinsics);
  if (spec.normalize) {
    throw InputError(kSpecFile, "features.normalize",
                     "a scale space (schedule.blur_sigma_px) needs features linear in the image; "
                     "normalised subbands are not");
  }
  LuminanceOptions luminance = LuminanceOf(spec, intrinsics);
  luminance.desired_depth = DesiredDepth(desired_depth);
  const int radius = GradientRadius(luminance.gradient);
  if (luminance.border < radius) {
    throw InputError(kSpecFile, "features.border",
                     "a scale space (schedule.blur_sigma_px) needs a border of at least the "
                     "gradient filter's radius, " +
                         std::to_string(radius) + " px");
  }
  const PixelRegion region{radius, radius, intrinsics.height - 2 * radius,
                           intrinsics.width - 2 * radius};
  const int min_coarse = spec.type == FeatureType::kLwt ? 1 << spec.levels : 1;
  const BlurredGrid grid = BlurredGrid::For(intrinsics, region, sigma_px, luminance.border - radius,
                                            min_coarse, block_per_sigma);
  if (surround_ratio != BlurredFeature::kNoSurround && !(surround_ratio > 1.0)) {
    throw InputError(kSpecFile, "schedule.surround_ratio",
                     "must be 0 (no surround) or above 1, got " + std::to_string(surround_ratio));
  }
  if (BlurredFeature::CoarseSurroundSigma(grid, sigma_px, surround_ratio) >
      ScaleSpaceBlur::kMaxSigmaPx) {
    throw InputError(kSpecFile, "schedule.surround_ratio",
                     "the surround of the " + std::to_string(sigma_px) +
                         " px stage is wider than the blur supports on its grid");
  }
  // f never differentiates the coarse grid, so the central filter (radius 1, the least border
  // LuminanceOf takes) satisfies its check.
  FeatureSpec coarse = spec;
  coarse.gradient = GradientFilter::kCentral;
  coarse.border = grid.coarse_border;
  return std::make_unique<BlurredFeature>(
      MakeFeature(coarse, grid.coarse_intrinsics, desired_depth), intrinsics, luminance, sigma_px,
      grid, surround_ratio, normalise_contrast);
}

}  // namespace pvsim::vision
