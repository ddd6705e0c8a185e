// Luminance feature (classical PVS): border-cropped gray levels and their interaction matrix L_I.
#pragma once

#include <vector>

#include "core/types.h"
#include "vision/feature.h"
#include "vision/image_gradient.h"
#include "vision/kernels.h"

namespace pvsim::vision {

/// Where the depth Z of each pixel's L_I row comes from.
enum class DepthMode {
  kConstant,  ///< Z = Z* everywhere (thesis eq. 3.63)
  kRendered,  ///< the frame's per-pixel metric depth; pixels without a valid depth (≤ 0, not
              ///< finite) use Z*
  kEstimated,  ///< a plane estimated online from the image motion of the commanded steps
               ///< (PlaneDepthEstimator, run by the servo), starting at Z*; the features read it
               ///< as the frame's depth
};

}  // namespace pvsim::vision

/// The modes as specs name them (features.depth).
template <>
struct pvsim::EnumNames<pvsim::vision::DepthMode> {
  static constexpr std::array<const char*, 3> kNames = {"constant", "rendered", "estimated"};
};

namespace pvsim::vision {

/// Options of the luminance interaction rows.
struct LuminanceOptions {
  int border = 10;  // px cut from each side
  GradientFilter gradient = GradientFilter::kVisp7;
  DepthMode depth = DepthMode::kConstant;
  double desired_depth = 0.8;  // Z* (m)
  InteractionMode interaction = InteractionMode::kCurrent;
};

/// True when the mean mode's L can be taken from the mean of the current and the desired gradient
/// (constant depth), which the fused updates do.
bool FusesMeanMode(const LuminanceOptions& options);

/// A rectangle of pixels: rows [row, row + rows), columns [col, col + cols).
struct PixelRegion {
  int row = 0;
  int col = 0;
  int rows = 0;
  int cols = 0;
  int size() const { return rows * cols; }
};

/// Computes the rows of L_I (docs/method.md#features) for the pixels of a region, row by row, into
/// any layout: L_I = [Ix/Z, Iy/Z, −(x·Ix + y·Iy)/Z, −x·y·Ix − (1+y²)·Iy, (1+x²)·Ix + x·y·Iy, x·Iy −
/// y·Ix] with Ix = fx·∂I/∂u, Iy = fy·∂I/∂v and normalised coordinates x = (u − cx)/fx, y = (v −
/// cy)/fy.
class LuminanceInteraction {
 public:
  /// @param keeps_desired_gradient sizes the store of I*'s gradient that LoadMeanRow needs.
  /// @throws InternalError if the region is empty or closer to the image edge than the filter's
  /// radius.
  LuminanceInteraction(const Intrinsics& intrinsics, const PixelRegion& region,
                       GradientFilter gradient, DepthMode depth, double desired_depth,
                       bool keeps_desired_gradient = false);

  const PixelRegion& region() const { return region_; }

  /// Writes the rows of region rows [first, first + count) of `frame`: entry (pixel p, column k),
  /// with p counted row-major from the region's first pixel, goes to out[p·pixel_stride +
  /// k·column_stride].
  /// @throws InternalError if the frame's sizes do not match or rendered depth is missing.
  void ComputeRows(const Frame& frame, int first, int count, double* out, Eigen::Index pixel_stride,
                   Eigen::Index column_stride);

  /// Checks the frame's sizes and depth for this region.
  /// @throws InternalError as ComputeRows does.
  void CheckFrame(const Frame& frame) const;

  /// Loads region row r of a checked frame into the row buffers: ix(), iy() and, with rendered
  /// depth, inverse_depth(). Per-pixel work only; no checks beyond debug asserts.
  void LoadRow(const Frame& frame, int r);

  /// Stores Ix*, Iy* of every region row of `desired` for LoadMeanRow (constant depth only).
  /// @throws InternalError as CheckFrame does, or if the store was not sized at construction.
  void KeepDesiredGradient(const Frame& desired);

  /// Loads region row r of a checked frame as LoadRow does, then replaces its Ix, Iy by their means
  /// with the stored Ix*, Iy*. L_I is linear in (Ix, Iy) at a fixed pixel and depth, so with
  /// constant depth the rows written from that mean are ½(L_I(I) + L_I(I*)), the mean mode's. Call
  /// only after KeepDesiredGradient.
  void LoadMeanRow(const Frame& frame, int r);

  /// Writes the L_I rows of the loaded row (region.cols of them) to out, laid out as in
  /// ComputeRows.
  void WriteLoadedRow(double* out, Eigen::Index pixel_stride, Eigen::Index column_stride) const;

  /// Ix = fx·∂I/∂u of the loaded row (region.cols, gray levels).
  const double* ix() const { return ix_.data(); }
  /// Iy = fy·∂I/∂v of the loaded row (region.cols, gray levels).
  const double* iy() const { return iy_.data(); }
  /// 1/Z of each pixel of the loaded row (region.cols, 1/m) with rendered depth; null with constant
  /// depth, where every pixel has inverse_desired_depth().
  const double* inverse_depth() const {
    return depth_ == DepthMode::kRendered ? inverse_depth_.data() : nullptr;
  }
  /// 1/Z* (1/m).
  double inverse_desired_depth() const { return inverse_desired_depth_; }
  /// Normalised y of the loaded row.
  double loaded_y() const { return y_; }
  /// Powers x, x², x³, x⁴ of each region column's normalised x.
  kernels::ColumnPowers powers() const { return {x_.data(), x2_.data(), x3_.data(), x4_.data()}; }
  /// The depth mode.
  DepthMode depth_mode() const { return depth_; }

 private:
  Intrinsics intrinsics_;
  PixelRegion region_;
  GradientFilter gradient_;
  DepthMode depth_;
  double inverse_desired_depth_;       // 1/Z* (1/m)
  double y_ = 0.0;                     // normalised y of the loaded row
  std::vector<double> x_;              // region.cols: normalised x of each column
  std::vector<double> x2_;             // region.cols: x²
  std::vector<double> x3_;             // region.cols: x³
  std::vector<double> x4_;             // region.cols: x⁴
  std::vector<double> ix_;             // region.cols: fx·∂I/∂u of the loaded row (gray levels)
  std::vector<double> iy_;             // region.cols: fy·∂I/∂v of the loaded row (gray levels)
  std::vector<double> inverse_depth_;  // region.cols: 1/Z of the loaded row (1/m), rendered depth
  std::vector<double> desired_ix_;     // region.size(): Ix* row-major, when kept
  std::vector<double> desired_iy_;     // region.size(): Iy* row-major, when kept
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
  /// One pass over the image rows: s, e, the L_I rows of an image row, then its contribution to H
  /// and g while in cache (in closed form from row moments with constant depth, from the row's L_I
  /// with rendered depth).
  void UpdateCurrentMode(const Frame& current) override;

  /// With constant depth the same pass on the mean of the current and the desired gradient (whose
  /// L_I is the mean of L_I and L_I*); with rendered depth the general path of Feature.
  void UpdateMeanMode(const Frame& current) override;

  /// Keeps I*'s gradient for the fused mean mode.
  void KeepDesired(const Frame& desired) override;

 private:
  // The pass of UpdateCurrentMode, on the mean gradient when `mean`.
  void UpdateFused(const Frame& current, bool mean);

  LuminanceOptions options_;
  Intrinsics intrinsics_;
  LuminanceInteraction rows_;
  std::vector<double> planes_;  // 6·region.cols: the L_I columns of one row (rendered depth)
};

}  // namespace pvsim::vision
