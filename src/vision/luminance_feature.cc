// Luminance feature: gradient, L_I rows and the fused per-row accumulation of the normal equations.
#include "vision/luminance_feature.h"

#include <cmath>
#include <cstring>

#include "core/errors.h"
#include "vision/normal_equations.h"

namespace pvsim::vision {

namespace {

PixelRegion BorderRegion(const Intrinsics& intrinsics, int border) {
  return PixelRegion{border, border, intrinsics.height - 2 * border, intrinsics.width - 2 * border};
}

void CheckFrameSizes(const Frame& frame, const Intrinsics& intrinsics, DepthMode depth) {
  PVSIM_THROW_UNLESS(frame.gray != nullptr, "frame without a gray image");
  PVSIM_THROW_UNLESS(
      frame.gray->rows() == intrinsics.height && frame.gray->cols() == intrinsics.width,
      frame.gray->rows(), frame.gray->cols(), intrinsics.height, intrinsics.width);
  if (depth == DepthMode::kRendered) {
    PVSIM_THROW_UNLESS(frame.depth != nullptr, "rendered depth mode needs the frame's depth");
    PVSIM_THROW_UNLESS(
        frame.depth->rows() == intrinsics.height && frame.depth->cols() == intrinsics.width,
        frame.depth->rows(), frame.depth->cols());
  }
}

}  // namespace

bool FusesMeanMode(const LuminanceOptions& options) {
  return options.interaction == InteractionMode::kMean && options.depth == DepthMode::kConstant;
}

LuminanceInteraction::LuminanceInteraction(const Intrinsics& intrinsics, const PixelRegion& region,
                                           GradientFilter gradient, DepthMode depth,
                                           double desired_depth, bool keeps_desired_gradient)
    : intrinsics_(intrinsics),
      region_(region),
      gradient_(gradient),
      depth_(depth),
      inverse_desired_depth_(1.0 / desired_depth),
      x_(region.cols > 0 ? region.cols : 0),
      x2_(x_.size()),
      x3_(x_.size()),
      x4_(x_.size()),
      ix_(x_.size()),
      iy_(x_.size()),
      inverse_depth_(depth == DepthMode::kRendered ? x_.size() : 0),
      desired_ix_(keeps_desired_gradient && region.size() > 0 ? region.size() : 0),
      desired_iy_(desired_ix_.size()) {
  const int radius = GradientRadius(gradient);
  PVSIM_THROW_UNLESS(region.rows > 0 && region.cols > 0, region.rows, region.cols);
  PVSIM_THROW_UNLESS(region.row >= radius && region.col >= radius &&
                         region.row + region.rows + radius <= intrinsics.height &&
                         region.col + region.cols + radius <= intrinsics.width,
                     region.row, region.col, region.rows, region.cols, radius);
  PVSIM_THROW_UNLESS(desired_depth > 0.0, desired_depth);
  PVSIM_THROW_UNLESS(intrinsics.fx > 0.0 && intrinsics.fy > 0.0, intrinsics.fx, intrinsics.fy);
  for (int i = 0; i < region.cols; ++i) {
    const double x = (region.col + i - intrinsics.cx) / intrinsics.fx;
    x_[i] = x;
    x2_[i] = x * x;
    x3_[i] = x * x * x;
    x4_[i] = (x * x) * (x * x);
  }
}

void LuminanceInteraction::CheckFrame(const Frame& frame) const {
  CheckFrameSizes(frame, intrinsics_, depth_);
}

void LuminanceInteraction::LoadRow(const Frame& frame, int r) {
  const int v = region_.row + r;
  const int cols = region_.cols;
  y_ = (v - intrinsics_.cy) / intrinsics_.fy;
  const double fx = intrinsics_.fx, fy = intrinsics_.fy;
  if (gradient_ == GradientFilter::kVisp7) {
    const GrayImage& image = *frame.gray;
    kernels::Visp7GradientRow(image.data() + v * image.outerStride() + region_.col,
                              image.outerStride(), cols, fx, fy, ix_.data(), iy_.data());
  } else {
    ComputeGradientRow(*frame.gray, gradient_, v, region_.col, cols, ix_.data(), iy_.data());
    double* __restrict ix = ix_.data();
    double* __restrict iy = iy_.data();
    for (int i = 0; i < cols; ++i) {
      ix[i] *= fx;
      iy[i] *= fy;
    }
  }
  if (depth_ == DepthMode::kRendered) {
    const double* depth = frame.depth->data() + v * frame.depth->outerStride() + region_.col;
    for (int i = 0; i < cols; ++i) {
      const double z = depth[i];
      inverse_depth_[i] = z > 0.0 && std::isfinite(z) ? 1.0 / z : inverse_desired_depth_;
    }
  }
}

void LuminanceInteraction::KeepDesiredGradient(const Frame& desired) {
  PVSIM_THROW_UNLESS(depth_ == DepthMode::kConstant, "the mean gradient needs constant depth");
  PVSIM_THROW_UNLESS(desired_ix_.size() == static_cast<std::size_t>(region_.size()),
                     desired_ix_.size(), region_.size());
  CheckFrame(desired);
  const std::size_t cols = region_.cols;
  for (int r = 0; r < region_.rows; ++r) {
    LoadRow(desired, r);
    std::memcpy(desired_ix_.data() + r * cols, ix_.data(), sizeof(double) * cols);
    std::memcpy(desired_iy_.data() + r * cols, iy_.data(), sizeof(double) * cols);
  }
}

void LuminanceInteraction::LoadMeanRow(const Frame& frame, int r) {
  LoadRow(frame, r);
  const int cols = region_.cols;
  const double* __restrict desired_ix = desired_ix_.data() + static_cast<std::size_t>(r) * cols;
  const double* __restrict desired_iy = desired_iy_.data() + static_cast<std::size_t>(r) * cols;
  double* __restrict ix = ix_.data();
  double* __restrict iy = iy_.data();
  for (int i = 0; i < cols; ++i) {
    ix[i] = 0.5 * (ix[i] + desired_ix[i]);
    iy[i] = 0.5 * (iy[i] + desired_iy[i]);
  }
}

void LuminanceInteraction::WriteLoadedRow(double* out, Eigen::Index pixel_stride,
                                          Eigen::Index column_stride) const {
  kernels::LuminanceRows(ix_.data(), iy_.data(), x_.data(), inverse_depth(), inverse_desired_depth_,
                         y_, region_.cols, out, pixel_stride, column_stride);
}

void LuminanceInteraction::ComputeRows(const Frame& frame, int first, int count, double* out,
                                       Eigen::Index pixel_stride, Eigen::Index column_stride) {
  CheckFrame(frame);
  PVSIM_THROW_UNLESS(first >= 0 && count >= 0 && first + count <= region_.rows, first, count);
  const int cols = region_.cols;
  for (int r = first; r < first + count; ++r) {
    LoadRow(frame, r);
    WriteLoadedRow(out + static_cast<Eigen::Index>(r - first) * cols * pixel_stride, pixel_stride,
                   column_stride);
  }
}

LuminanceFeature::LuminanceFeature(const Intrinsics& intrinsics, const LuminanceOptions& options)
    : Feature(BorderRegion(intrinsics, options.border).size() > 0
                  ? BorderRegion(intrinsics, options.border).size()
                  : 0,
              options.interaction),
      options_(options),
      intrinsics_(intrinsics),
      rows_(intrinsics, BorderRegion(intrinsics, options.border), options.gradient, options.depth,
            options.desired_depth, FusesMeanMode(options)),
      planes_(options.depth == DepthMode::kRendered ? 6 * static_cast<std::size_t>(region().cols)
                                                    : 0) {}

void LuminanceFeature::ComputeFeatures(const GrayImage& image, Eigen::Ref<Eigen::VectorXd> s) {
  PVSIM_THROW_UNLESS(image.rows() == intrinsics_.height && image.cols() == intrinsics_.width,
                     image.rows(), image.cols());
  PVSIM_THROW_UNLESS(s.size() == dimension_, s.size(), dimension_);
  const PixelRegion& region = rows_.region();
  for (int r = 0; r < region.rows; ++r) {
    std::memcpy(s.data() + static_cast<Eigen::Index>(r) * region.cols,
                image.data() + (region.row + r) * image.outerStride() + region.col,
                sizeof(double) * region.cols);
  }
}

void LuminanceFeature::ComputeInteraction(const Frame& frame, Eigen::Ref<InteractionMatrix> L) {
  PVSIM_THROW_UNLESS(L.rows() == dimension_, L.rows(), dimension_);
  if (L.outerStride() == 6) {
    rows_.ComputeRows(frame, 0, rows_.region().rows, L.data(), 6, 1);
  } else {
    rows_.ComputeRows(frame, 0, rows_.region().rows, L.data(), L.outerStride(), 1);
  }
}

void LuminanceFeature::KeepDesired(const Frame& desired) {
  if (FusesMeanMode(options_)) rows_.KeepDesiredGradient(desired);
}

void LuminanceFeature::UpdateCurrentMode(const Frame& current) { UpdateFused(current, false); }

void LuminanceFeature::UpdateMeanMode(const Frame& current) {
  if (!FusesMeanMode(options_)) {
    Feature::UpdateMeanMode(current);
    return;
  }
  UpdateFused(current, true);
}

void LuminanceFeature::UpdateFused(const Frame& current, bool mean) {
  rows_.CheckFrame(current);
  const PixelRegion& region = rows_.region();
  const GrayImage& image = *current.gray;
  const bool constant_depth = rows_.depth_mode() == DepthMode::kConstant;
  const Eigen::Index plane = region.cols;
  double H_upper[21] = {}, g[6] = {};
  for (int r = 0; r < region.rows; ++r) {
    const Eigen::Index first = static_cast<Eigen::Index>(r) * region.cols;
    const double* pixels = image.data() + (region.row + r) * image.outerStride() + region.col;
    double* __restrict s = s_.data() + first;
    double* __restrict e = e_.data() + first;
    const double* s_star = s_star_.data() + first;
    for (int i = 0; i < region.cols; ++i) {
      s[i] = pixels[i];
      e[i] = pixels[i] - s_star[i];
    }
    if (mean) {
      rows_.LoadMeanRow(current, r);
    } else {
      rows_.LoadRow(current, r);
    }
    if (!defers_interaction()) rows_.WriteLoadedRow(L_.data() + 6 * first, 6, 1);
    if (constant_depth) {
      kernels::RowMoments moments;
      kernels::LuminanceRowMoments(rows_.ix(), rows_.iy(), e, rows_.powers(), region.cols,
                                   &moments);
      kernels::AddRowMoments(moments, rows_.loaded_y(), rows_.inverse_desired_depth(), H_upper, g);
    } else {
      rows_.WriteLoadedRow(planes_.data(), 1, plane);
      kernels::AccumulatePlanes(planes_.data(), plane, e, region.cols, H_upper, g);
    }
  }
  kernels::Unpack(H_upper, g, &H_, &g_);
  if (defers_interaction()) DeferredInteraction(current);
}

}  // namespace pvsim::vision
