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

void CheckFrame(const Frame& frame, const Intrinsics& intrinsics, DepthMode depth) {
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

// The six entries of L_I for one pixel; c = 1/Z.
template <bool kRowMajor>
inline void WriteRow(double* out, Eigen::Index column_stride, double Ix, double Iy, double x,
                     double y, double c) {
  const double xy = x * y;
  const double l0 = Ix * c;
  const double l1 = Iy * c;
  const double l2 = -(x * Ix + y * Iy) * c;
  const double l3 = -xy * Ix - (1.0 + y * y) * Iy;
  const double l4 = (1.0 + x * x) * Ix + xy * Iy;
  const double l5 = x * Iy - y * Ix;
  const Eigen::Index s = kRowMajor ? 1 : column_stride;
  out[0] = l0;
  out[s] = l1;
  out[2 * s] = l2;
  out[3 * s] = l3;
  out[4 * s] = l4;
  out[5 * s] = l5;
}

}  // namespace

LuminanceInteraction::LuminanceInteraction(const Intrinsics& intrinsics, const PixelRegion& region,
                                           GradientFilter gradient, DepthMode depth,
                                           double desired_depth)
    : intrinsics_(intrinsics),
      region_(region),
      gradient_(gradient),
      depth_(depth),
      inverse_desired_depth_(1.0 / desired_depth),
      x_(region.cols > 0 ? region.cols : 0),
      du_(x_.size()),
      dv_(x_.size()) {
  const int radius = GradientRadius(gradient);
  PVSIM_THROW_UNLESS(region.rows > 0 && region.cols > 0, region.rows, region.cols);
  PVSIM_THROW_UNLESS(region.row >= radius && region.col >= radius &&
                         region.row + region.rows + radius <= intrinsics.height &&
                         region.col + region.cols + radius <= intrinsics.width,
                     region.row, region.col, region.rows, region.cols, radius);
  PVSIM_THROW_UNLESS(desired_depth > 0.0, desired_depth);
  PVSIM_THROW_UNLESS(intrinsics.fx > 0.0 && intrinsics.fy > 0.0, intrinsics.fx, intrinsics.fy);
  for (int i = 0; i < region.cols; ++i) x_[i] = (region.col + i - intrinsics.cx) / intrinsics.fx;
}

void LuminanceInteraction::ComputeRows(const Frame& frame, int first, int count, double* out,
                                       Eigen::Index pixel_stride, Eigen::Index column_stride) {
  CheckFrame(frame, intrinsics_, depth_);
  PVSIM_THROW_UNLESS(first >= 0 && count >= 0 && first + count <= region_.rows, first, count);
  const bool row_major = pixel_stride == 6 && column_stride == 1;
  const double fx = intrinsics_.fx, fy = intrinsics_.fy;
  const int cols = region_.cols;
  for (int r = first; r < first + count; ++r) {
    const int v = region_.row + r;
    const double y = (v - intrinsics_.cy) / fy;
    ComputeGradientRow(*frame.gray, gradient_, v, region_.col, cols, du_.data(), dv_.data());
    double* row_out = out + static_cast<Eigen::Index>(r - first) * cols * pixel_stride;
    const double* depth = depth_ == DepthMode::kRendered
                              ? frame.depth->data() + v * frame.depth->outerStride() + region_.col
                              : nullptr;
    for (int i = 0; i < cols; ++i) {
      double c = inverse_desired_depth_;
      if (depth != nullptr) {
        const double z = depth[i];
        if (z > 0.0 && std::isfinite(z)) c = 1.0 / z;
      }
      double* o = row_out + i * pixel_stride;
      if (row_major) {
        WriteRow<true>(o, 1, fx * du_[i], fy * dv_[i], x_[i], y, c);
      } else {
        WriteRow<false>(o, column_stride, fx * du_[i], fy * dv_[i], x_[i], y, c);
      }
    }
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
            options.desired_depth) {}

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

void LuminanceFeature::UpdateCurrentMode(const Frame& current) {
  CheckFrame(current, intrinsics_, options_.depth);
  const PixelRegion& region = rows_.region();
  const GrayImage& image = *current.gray;
  NormalEquationsAccumulator accumulator;
  for (int r = 0; r < region.rows; ++r) {
    const Eigen::Index first = static_cast<Eigen::Index>(r) * region.cols;
    const double* pixels = image.data() + (region.row + r) * image.outerStride() + region.col;
    double* s = s_.data() + first;
    double* e = e_.data() + first;
    const double* s_star = s_star_.data() + first;
    for (int i = 0; i < region.cols; ++i) {
      s[i] = pixels[i];
      e[i] = pixels[i] - s_star[i];
    }
    double* L_rows = L_.data() + 6 * first;
    rows_.ComputeRows(current, r, 1, L_rows, 6, 1);
    accumulator.AddRows(L_rows, e, region.cols);
  }
  accumulator.Finish(&H_, &g_);
}

}  // namespace pvsim::vision
