// Luminance feature (classical PVS): border-cropped gray levels and their interaction matrix L_I.
#pragma once

#include <vector>

#include "core/types.h"
#include "vision/feature.h"
#include "vision/image_gradient.h"

namespace pvsim::vision {

/// Where the depth Z of each pixel's L_I row comes from.
enum class DepthMode {
  kConstant,  ///< Z = Z* everywhere (thesis eq. 3.63)
  kRendered,  ///< the frame's per-pixel metric depth; pixels without a valid depth (≤ 0, not
              ///< finite) use Z*
};

/// Options of the luminance interaction rows.
struct LuminanceOptions {
  int border = 10;  // px cut from each side
  GradientFilter gradient = GradientFilter::kVisp7;
  DepthMode depth = DepthMode::kConstant;
  double desired_depth = 0.8;  // Z* (m)
  InteractionMode interaction = InteractionMode::kCurrent;
};

/// A rectangle of pixels: rows [row, row + rows), columns [col, col + cols).
struct PixelRegion {
  int row = 0;
  int col = 0;
  int rows = 0;
  int cols = 0;
  int size() const { return rows * cols; }
};

/// Computes the rows of L_I (SPEC §3) for the pixels of a region, row by row, into any layout:
/// L_I = [Ix/Z, Iy/Z, −(x·Ix + y·Iy)/Z, −x·y·Ix − (1+y²)·Iy, (1+x²)·Ix + x·y·Iy, x·Iy − y·Ix] with
/// Ix = fx·∂I/∂u, Iy = fy·∂I/∂v and normalised coordinates x = (u − cx)/fx, y = (v − cy)/fy.
class LuminanceInteraction {
 public:
  /// @throws InternalError if the region is empty or closer to the image edge than the filter's
  /// radius.
  LuminanceInteraction(const Intrinsics& intrinsics, const PixelRegion& region,
                       GradientFilter gradient, DepthMode depth, double desired_depth);

  const PixelRegion& region() const { return region_; }

  /// Writes the rows of region rows [first, first + count) of `frame`: entry (pixel p, column k),
  /// with p counted row-major from the region's first pixel, goes to out[p·pixel_stride +
  /// k·column_stride].
  /// @throws InternalError if the frame's sizes do not match or rendered depth is missing.
  void ComputeRows(const Frame& frame, int first, int count, double* out, Eigen::Index pixel_stride,
                   Eigen::Index column_stride);

 private:
  Intrinsics intrinsics_;
  PixelRegion region_;
  GradientFilter gradient_;
  DepthMode depth_;
  double inverse_desired_depth_;  // 1/Z* (1/m)
  std::vector<double> x_;         // region.cols: normalised x of each column
  std::vector<double> du_;        // region.cols: ∂I/∂u of the current row (gray levels/px)
  std::vector<double> dv_;        // region.cols: ∂I/∂v of the current row (gray levels/px)
};

/// Classical photometric feature: s = I over the image minus a border of b pixels (row-major), N =
/// (H − 2b)(W − 2b), e = I − I*, and L_I per pixel.
class LuminanceFeature : public Feature {
 public:
  /// Sizes every buffer for images of the given intrinsics.
  /// @throws InternalError if the border leaves no pixel or is smaller than the gradient filter's
  /// radius.
  LuminanceFeature(const Intrinsics& intrinsics, const LuminanceOptions& options);

  const LuminanceOptions& options() const { return options_; }
  const PixelRegion& region() const { return rows_.region(); }

  void ComputeFeatures(const GrayImage& image, Eigen::Ref<Eigen::VectorXd> s) override;
  void ComputeInteraction(const Frame& frame, Eigen::Ref<InteractionMatrix> L) override;

 protected:
  /// One pass over the image rows: s, e, L of a row, then its contribution to H and g while in
  /// cache.
  void UpdateCurrentMode(const Frame& current) override;

 private:
  LuminanceOptions options_;
  Intrinsics intrinsics_;
  LuminanceInteraction rows_;
};

}  // namespace pvsim::vision
