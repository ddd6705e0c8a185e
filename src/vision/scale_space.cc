#include "vision/scale_space.h"

#include <algorithm>
#include <cmath>

#include "core/errors.h"

namespace pvsim::vision {

ScaleSpaceBlur::ScaleSpaceBlur(int width, int height, double box_cascade_from_px)
    : width_(width),
      height_(height),
      box_cascade_from_px_(box_cascade_from_px),
      scratch_(height, width),
      transposed_(width, height),
      transposed_a_(width, height),
      transposed_b_(width, height),
      sum_(std::max(width, height)) {
  PVSIM_THROW_UNLESS(width > 0 && height > 0 && box_cascade_from_px >= kMinBoxCascadeSigmaPx, width,
                     height, box_cascade_from_px);
}

std::vector<int> ScaleSpaceBlur::BoxRadii(double sigma_px, double box_cascade_from_px) {
  if (sigma_px < box_cascade_from_px) return {};
  // n boxes of odd widths w_l and w_l + 2 (Kovesi's construction of Wells' cascade): m of them
  // narrow, the rest wide, m chosen so that the variances sum to σ².
  constexpr int kPasses = 3;
  const double variance = sigma_px * sigma_px;
  const double ideal = std::sqrt(12.0 * variance / kPasses + 1.0);
  int narrow = static_cast<int>(std::floor(ideal));
  if (narrow % 2 == 0) --narrow;
  const double m =
      (12.0 * variance - kPasses * narrow * narrow - 4.0 * kPasses * narrow - 3.0 * kPasses) /
      (-4.0 * narrow - 4.0);
  const int narrow_count = std::clamp(static_cast<int>(std::lround(m)), 0, kPasses);
  std::vector<int> radii;
  for (int pass = 0; pass < kPasses; ++pass) {
    const int box_width = pass < narrow_count ? narrow : narrow + 2;
    radii.push_back((box_width - 1) / 2);
  }
  return radii;
}

void ScaleSpaceBlur::Prepare(double sigma_px) {
  if (sigma_px == sigma_px_) return;
  box_radii_ = BoxRadii(sigma_px, box_cascade_from_px_);
  gaussian_.clear();
  if (box_radii_.empty() && sigma_px > 0.0) {
    const int radius = static_cast<int>(std::ceil(3.0 * sigma_px));
    double total = 0.0;
    for (int i = -radius; i <= radius; ++i) {
      gaussian_.push_back(std::exp(-0.5 * i * i / (sigma_px * sigma_px)));
      total += gaussian_.back();
    }
    for (double& tap : gaussian_) tap /= total;
  }
  sigma_px_ = sigma_px;
}

void ScaleSpaceBlur::BoxColumns(const ConstView& in, int radius, View out) {
  const int rows = static_cast<int>(in.rows());
  const int last = rows - 1;
  auto sum = sum_.head(in.cols());
  sum = (radius + 1) * in.row(0);
  for (int j = 1; j <= radius; ++j) sum += in.row(std::min(j, last));
  const double scale = 1.0 / (2 * radius + 1);
  for (int i = 0; i < rows; ++i) {
    out.row(i) = scale * sum;
    sum += in.row(std::min(i + radius + 1, last)) - in.row(std::max(i - radius, 0));
  }
}

void ScaleSpaceBlur::GaussianColumns(const ConstView& in, View out) {
  // Raw rows: the coarse grids of the wide-basin stages are a few dozen samples wide, where an
  // expression per tap and row costs more than its arithmetic.
  const int rows = static_cast<int>(in.rows());
  const Eigen::Index cols = in.cols();
  const int radius = static_cast<int>(gaussian_.size() / 2);
  const auto row_of = [&](int i) { return in.data() + i * in.outerStride(); };
  for (int i = 0; i < rows; ++i) {
    double* target = out.data() + i * out.outerStride();
    const double* centre = row_of(i);
    const double centre_tap = gaussian_[radius];
    for (Eigen::Index j = 0; j < cols; ++j) target[j] = centre_tap * centre[j];
    for (int t = 1; t <= radius; ++t) {
      const double* above = row_of(std::max(i - t, 0));
      const double* below = row_of(std::min(i + t, rows - 1));
      const double tap = gaussian_[radius + t];
      for (Eigen::Index j = 0; j < cols; ++j) target[j] += tap * (above[j] + below[j]);
    }
  }
}

bool ScaleSpaceBlur::ColumnPasses(const ConstView& in, View a, View b) {
  if (!gaussian_.empty()) {
    GaussianColumns(in, a);
    return true;
  }
  // Ping-pong: pass 0 reads `in` and writes `a`, pass 1 reads `a` and writes `b`, ...
  bool in_a = false;
  for (std::size_t pass = 0; pass < box_radii_.size(); ++pass) {
    if (pass == 0) {
      BoxColumns(in, box_radii_[pass], a);
      in_a = true;
    } else if (in_a) {
      BoxColumns(a, box_radii_[pass], b);
      in_a = false;
    } else {
      BoxColumns(b, box_radii_[pass], a);
      in_a = true;
    }
  }
  return in_a;
}

void ScaleSpaceBlur::Apply(const Eigen::Ref<const Image>& in, double sigma_px,
                           Eigen::Ref<Image> out) {
  PVSIM_THROW_UNLESS(sigma_px >= 0.0 && sigma_px <= kMaxSigmaPx, sigma_px);
  PVSIM_THROW_UNLESS(in.rows() == height_ && in.cols() == width_ && out.rows() == height_ &&
                         out.cols() == width_ && in.data() != out.data(),
                     in.rows(), in.cols(), out.rows(), out.cols());
  if (sigma_px == 0.0) {
    out = in;
    return;
  }
  Prepare(sigma_px);
  if (ColumnPasses(in, out, scratch_)) {
    transposed_.noalias() = out.transpose();
  } else {
    transposed_.noalias() = scratch_.transpose();
  }
  if (ColumnPasses(transposed_, transposed_a_, transposed_b_)) {
    out.noalias() = transposed_a_.transpose();
  } else {
    out.noalias() = transposed_b_.transpose();
  }
}

}  // namespace pvsim::vision
