#include "vision/blurred_feature.h"

#include "core/errors.h"
#include "vision/image_gradient.h"

namespace pvsim::vision {
namespace {

PixelRegion GradientRegion(const Intrinsics& intrinsics, const LuminanceOptions& options) {
  const int radius = GradientRadius(options.gradient);
  PVSIM_THROW_UNLESS(options.border >= radius, options.border, radius);
  return PixelRegion{radius, radius, intrinsics.height - 2 * radius, intrinsics.width - 2 * radius};
}

}  // namespace

BlurredFeature::BlurredFeature(std::unique_ptr<Feature> inner, const Intrinsics& intrinsics,
                               const LuminanceOptions& luminance)
    : Feature(inner->dimension(), inner->interaction_mode()),
      inner_(std::move(inner)),
      interaction_rows_(intrinsics, GradientRegion(intrinsics, luminance), luminance.gradient,
                        luminance.depth, luminance.desired_depth),
      blur_(interaction_rows_.region().cols, interaction_rows_.region().rows),
      columns_(6 * interaction_rows_.region().rows, interaction_rows_.region().cols),
      blurred_(GrayImage::Zero(intrinsics.height, intrinsics.width)),
      column_(inner_->dimension()) {}

void BlurredFeature::BlurImage(const GrayImage& image) {
  // Only the region is written: f's own border, at least the filter radius, never reads the margin.
  const PixelRegion& region = interaction_rows_.region();
  blur_.Apply(image.block(region.row, region.col, region.rows, region.cols), sigma_px_,
              blurred_.block(region.row, region.col, region.rows, region.cols));
}

void BlurredFeature::ComputeFeatures(const GrayImage& image, Eigen::Ref<Eigen::VectorXd> s) {
  BlurImage(image);
  inner_->ComputeFeatures(blurred_, s);
}

void BlurredFeature::ComputeInteraction(const Frame& frame, Eigen::Ref<InteractionMatrix> L) {
  const PixelRegion& region = interaction_rows_.region();
  interaction_rows_.ComputeRows(frame, 0, region.rows, columns_.data(), 1, region.size());
  for (int k = 0; k < 6; ++k) {
    blur_.Apply(columns_.middleRows(static_cast<Eigen::Index>(k) * region.rows, region.rows),
                sigma_px_, blurred_.block(region.row, region.col, region.rows, region.cols));
    inner_->ComputeFeatures(blurred_, column_);
    L.col(k) = column_;
  }
}

}  // namespace pvsim::vision
