// The feature registry: spec validation and construction of every kind (pvs, lwt).
#include "vision/feature_factory.h"

#include <algorithm>
#include <sstream>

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

std::string Quoted(const std::string& value) { return "'" + value + "'"; }

InteractionMode ParseInteraction(const std::string& name) {
  if (name == "desired") return InteractionMode::kDesired;
  if (name == "current") return InteractionMode::kCurrent;
  if (name == "mean") return InteractionMode::kMean;
  Fail("interaction", "unknown value " + Quoted(name) + "; valid: desired, current, mean");
}

DepthMode ParseDepth(const std::string& name) {
  if (name == "constant") return DepthMode::kConstant;
  if (name == "rendered") return DepthMode::kRendered;
  Fail("depth", "unknown value " + Quoted(name) + "; valid: constant, rendered");
}

LuminanceOptions ParseLuminance(const FeatureSpec& spec, const Intrinsics& intrinsics) {
  LuminanceOptions options;
  if (!ParseGradientFilter(spec.gradient, &options.gradient)) {
    Fail("gradient",
         "unknown filter " + Quoted(spec.gradient) + "; valid: visp, central, sobel, central8");
  }
  options.depth = ParseDepth(spec.depth);
  options.interaction = ParseInteraction(spec.interaction);
  const int radius = GradientRadius(options.gradient);
  if (spec.border < radius) {
    Fail("border", "must be >= " + std::to_string(radius) + " for the " + spec.gradient +
                       " gradient, got " + std::to_string(spec.border));
  }
  if (intrinsics.width - 2 * spec.border < 1 || intrinsics.height - 2 * spec.border < 1) {
    Fail("border", "leaves no pixel of the " + std::to_string(intrinsics.width) + "x" +
                       std::to_string(intrinsics.height) + " image, got " +
                       std::to_string(spec.border));
  }
  options.border = spec.border;
  if (!(spec.desired_depth > 0.0)) {
    std::ostringstream value;
    value << spec.desired_depth;
    throw InputError(kSpecFile, "target.depth", "must be > 0, got " + value.str());
  }
  options.desired_depth = spec.desired_depth;
  return options;
}

LwtOptions ParseLwt(const FeatureSpec& spec, const Intrinsics& intrinsics) {
  LwtOptions options;
  options.luminance = ParseLuminance(spec, intrinsics);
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
  if (!ParseLiftingFilter(spec.filter, &options.filter)) {
    Fail("filter", "unknown filter " + Quoted(spec.filter) + "; valid: haar, cdf53, cdf97, thesis");
  }
  for (const SubbandSpec& entry : spec.subbands) {
    SubbandSelection selection;
    if (!ParseSubband(entry.name, &selection.subband)) {
      Fail("subbands", "unknown subband " + Quoted(entry.name) +
                           "; valid: A<J>, H<j>, V<j>, D<j> with 1 <= j <= J");
    }
    if (selection.subband.level > spec.levels ||
        (selection.subband.kind == SubbandKind::kA && selection.subband.level != spec.levels)) {
      Fail("subbands", "subband " + Quoted(entry.name) + " does not exist with levels = " +
                           std::to_string(spec.levels) + " (A only at level J)");
    }
    if (!(entry.weight > 0.0)) {
      std::ostringstream value;
      value << entry.weight;
      Fail("subbands", "weight of " + entry.name + " must be > 0, got " + value.str());
    }
    selection.weight = entry.weight;
    options.subbands.push_back(selection);
  }
  options.normalise = spec.normalise;
  return options;
}

}  // namespace

std::vector<std::string> FeatureTypes() { return {"pvs", "lwt"}; }

void ValidateFeatureSpec(const FeatureSpec& spec, const Intrinsics& intrinsics) {
  if (spec.type == "pvs") {
    ParseLuminance(spec, intrinsics);
  } else if (spec.type == "lwt") {
    ParseLwt(spec, intrinsics);
  } else {
    std::string valid;
    for (const std::string& type : FeatureTypes()) valid += (valid.empty() ? "" : ", ") + type;
    throw InputError(kSpecFile, "features.type",
                     "unknown feature type " + Quoted(spec.type) + "; valid: " + valid);
  }
}

std::unique_ptr<Feature> MakeFeature(const FeatureSpec& spec, const Intrinsics& intrinsics) {
  ValidateFeatureSpec(spec, intrinsics);
  if (spec.type == "pvs") {
    return std::make_unique<LuminanceFeature>(intrinsics, ParseLuminance(spec, intrinsics));
  }
  return std::make_unique<LwtFeature>(intrinsics, ParseLwt(spec, intrinsics));
}

std::unique_ptr<BlurredFeature> MakeBlurredFeature(const FeatureSpec& spec,
                                                   const Intrinsics& intrinsics, double sigma_px,
                                                   double block_per_sigma, double surround_ratio) {
  ValidateFeatureSpec(spec, intrinsics);
  if (spec.normalise) {
    throw InputError(kSpecFile, "features.normalise",
                     "a scale space (schedule.blur_sigma_px) needs features linear in the image; "
                     "normalised subbands are not");
  }
  const LuminanceOptions luminance = ParseLuminance(spec, intrinsics);
  const int radius = GradientRadius(luminance.gradient);
  if (luminance.border < radius) {
    throw InputError(kSpecFile, "features.border",
                     "a scale space (schedule.blur_sigma_px) needs a border of at least the "
                     "gradient filter's radius, " +
                         std::to_string(radius) + " px");
  }
  const PixelRegion region{radius, radius, intrinsics.height - 2 * radius,
                           intrinsics.width - 2 * radius};
  const int min_coarse = spec.type == "lwt" ? 1 << spec.levels : 1;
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
  // ParseLuminance takes) satisfies its check.
  FeatureSpec coarse = spec;
  coarse.gradient = "central";
  coarse.border = grid.coarse_border;
  return std::make_unique<BlurredFeature>(MakeFeature(coarse, grid.coarse_intrinsics), intrinsics,
                                          luminance, sigma_px, grid, surround_ratio);
}

}  // namespace pvsim::vision
