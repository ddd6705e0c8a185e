// LWT feature: region cropping, seven transforms per frame, subband gathering and normalisation.
#include "vision/lwt_feature.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "core/errors.h"
#include "vision/kernels.h"
#include "vision/simd.h"

namespace pvsim::vision {

namespace {

constexpr double kMinSigma = 1e-12;

// The image minus the border, with its size cut down to a multiple of 2^J (right and bottom
// cropped).
PixelRegion LwtRegion(const Intrinsics& intrinsics, int border, int levels) {
  const int multiple = 1 << std::clamp(levels, 0, 5);
  const int rows = std::max(intrinsics.height - 2 * border, 0);
  const int cols = std::max(intrinsics.width - 2 * border, 0);
  return PixelRegion{border, border, rows - rows % multiple, cols - cols % multiple};
}

std::vector<SubbandSelection> ChosenSubbands(const LwtOptions& options) {
  if (!options.subbands.empty()) return options.subbands;
  std::vector<SubbandSelection> all;
  for (const Subband& subband : AllSubbands(options.levels)) all.push_back({subband, 1.0});
  return all;
}

Eigen::Index TotalSize(const LiftingTransform& transform,
                       const std::vector<SubbandSelection>& subbands) {
  Eigen::Index total = 0;
  for (const SubbandSelection& selection : subbands) {
    const SubbandBlock block = transform.Block(selection.subband);
    total += static_cast<Eigen::Index>(block.rows) * block.cols;
  }
  return total;
}

// N: the sizes of the chosen subbands added up.
int LwtDimension(const Intrinsics& intrinsics, const LwtOptions& options) {
  const PixelRegion region = LwtRegion(intrinsics, options.luminance.border, options.levels);
  PVSIM_THROW_UNLESS(region.rows > 0 && region.cols > 0, region.rows, region.cols, options.levels);
  const LiftingTransform transform(region.rows, region.cols, options.levels, options.filter);
  return static_cast<int>(TotalSize(transform, ChosenSubbands(options)));
}

// Writes src[0..n) with the approximation channel of the first lifting level first (the even
// samples, or the odd ones when `approx_is_odd`), then the other channel: ForwardSplit's order.
PVSIM_CLONES_AVX2 void Deinterleave(const double* __restrict src, int n, bool approx_is_odd,
                                    double* __restrict dst) {
  const int ne = (n + 1) / 2, no = n / 2;
  double* __restrict even = dst + (approx_is_odd ? no : 0);
  double* __restrict odd = dst + (approx_is_odd ? 0 : ne);
  for (int k = 0; k < no; ++k) {
    even[k] = src[2 * k];
    odd[k] = src[2 * k + 1];
  }
  if (ne > no) even[ne - 1] = src[n - 1];
}

}  // namespace

LwtFeature::LwtFeature(const Intrinsics& intrinsics, const LwtOptions& options)
    : Feature(LwtDimension(intrinsics, options), options.luminance.interaction),
      options_(options),
      intrinsics_(intrinsics),
      rows_(intrinsics, LwtRegion(intrinsics, options.luminance.border, options.levels),
            options.luminance.gradient, options.luminance.depth, options.luminance.desired_depth,
            FusesMeanMode(options.luminance) && !options.normalise),
      transform_(rows_.region().rows, rows_.region().cols, options.levels, options.filter),
      subbands_(ChosenSubbands(options)),
      stream_(rows_.region().rows, rows_.region().cols, options.levels, options.filter, 7) {
  const PixelRegion& region = rows_.region();
  offsets_.push_back(0);
  for (const SubbandSelection& selection : subbands_) {
    blocks_.push_back(transform_.Block(selection.subband));
    offsets_.push_back(offsets_.back() +
                       static_cast<Eigen::Index>(blocks_.back().rows) * blocks_.back().cols);
  }
  image_coefficients_ = Image::Zero(region.rows, region.cols);
  column_coefficients_ = Image::Zero(6 * region.rows, region.cols);
  if (options.normalise) raw_features_ = Eigen::VectorXd::Zero(dimension_);
  split_row_.resize(region.rows);
  for (int r = 0; r < region.rows; ++r) split_row_[r] = transform_.SplitPosition(r, region.rows);
  split_x_.resize(region.cols);
  Deinterleave(rows_.powers().x, region.cols, options.filter == LiftingFilter::kThesis,
               split_x_.data());
  split_ix_.resize(region.cols);
  split_iy_.resize(region.cols);
  if (options.luminance.depth == DepthMode::kRendered) split_inverse_depth_.resize(region.cols);
  row_subbands_.resize(2 * static_cast<std::size_t>(options.levels));
  for (std::size_t b = 0; b < subbands_.size(); ++b) {
    const Subband& subband = subbands_[b].subband;
    const bool detail = subband.kind == SubbandKind::kH || subband.kind == SubbandKind::kD;
    row_subbands_[2 * (subband.level - 1) + (detail ? 1 : 0)].push_back(static_cast<int>(b));
  }
  sums_.assign(27 * subbands_.size(), 0.0);
  scaled_row_.assign(7 * static_cast<std::size_t>(region.cols), 0.0);
}

void LwtFeature::TransformImage(const GrayImage& image) {
  PVSIM_THROW_UNLESS(image.rows() == intrinsics_.height && image.cols() == intrinsics_.width,
                     image.rows(), image.cols());
  const PixelRegion& region = rows_.region();
  const bool approx_is_odd = options_.filter == LiftingFilter::kThesis;
  int sweep_time = 0;
  for (int r = 0; r < region.rows; ++r) {
    double* row = image_coefficients_.data() + split_row_[r] * region.cols;
    Deinterleave(image.data() + (region.row + r) * image.outerStride() + region.col, region.cols,
                 approx_is_odd, row);
    transform_.LiftSplitRow(row);
    transform_.AdvanceSplitColumns(image_coefficients_.data(), region.cols, r + 1, &sweep_time);
  }
  transform_.FinishSplit(image_coefficients_.data(), region.cols);
}

void LwtFeature::WriteSplitInteractionRow(const Frame& frame, int r, bool mean, double* out,
                                          Eigen::Index column_stride) {
  const int cols = rows_.region().cols;
  const bool approx_is_odd = options_.filter == LiftingFilter::kThesis;
  const bool rendered = rows_.inverse_depth() != nullptr;
  if (mean) {
    rows_.LoadMeanRow(frame, r);
  } else {
    rows_.LoadRow(frame, r);
  }
  Deinterleave(rows_.ix(), cols, approx_is_odd, split_ix_.data());
  Deinterleave(rows_.iy(), cols, approx_is_odd, split_iy_.data());
  if (rendered)
    Deinterleave(rows_.inverse_depth(), cols, approx_is_odd, split_inverse_depth_.data());
  kernels::LuminanceRows(split_ix_.data(), split_iy_.data(), split_x_.data(),
                         rendered ? split_inverse_depth_.data() : nullptr,
                         rows_.inverse_desired_depth(), rows_.loaded_y(), cols, out, 1,
                         column_stride);
}

void LwtFeature::TransformInteraction(const Frame& frame) {
  rows_.CheckFrame(frame);
  const PixelRegion& region = rows_.region();
  const Eigen::Index plane = static_cast<Eigen::Index>(region.rows) * region.cols;
  // L_I is written straight into the split layout of ForwardSplit, so its first level copies
  // nothing, and is lifted (its row, then the column sweep) while the rows are in cache.
  int sweep_times[6] = {0, 0, 0, 0, 0, 0};
  for (int r = 0; r < region.rows; ++r) {
    WriteSplitInteractionRow(frame, r, false,
                             column_coefficients_.data() + split_row_[r] * region.cols, plane);
    for (int k = 0; k < 6; ++k) {
      double* column = column_coefficients_.data() + k * plane;
      transform_.LiftSplitRow(column + split_row_[r] * region.cols);
      transform_.AdvanceSplitColumns(column, region.cols, r + 1, &sweep_times[k]);
    }
  }
  for (int k = 0; k < 6; ++k) {
    transform_.FinishSplit(column_coefficients_.data() + k * plane, region.cols);
  }
}

void LwtFeature::GatherFeatures(Eigen::Ref<Eigen::VectorXd> s) const {
  const Eigen::Index stride = image_coefficients_.cols();
  for (std::size_t b = 0; b < blocks_.size(); ++b) {
    const SubbandBlock& block = blocks_[b];
    double* out = s.data() + offsets_[b];
    for (int r = 0; r < block.rows; ++r) {
      std::memcpy(out + static_cast<Eigen::Index>(r) * block.cols,
                  image_coefficients_.data() + (block.row + r) * stride + block.col,
                  sizeof(double) * block.cols);
    }
  }
}

void LwtFeature::GatherInteraction(Eigen::Ref<InteractionMatrix> L, bool weighted) const {
  const Eigen::Index stride = column_coefficients_.cols();
  const Eigen::Index plane = static_cast<Eigen::Index>(rows_.region().rows) * stride;
  const Eigen::Index L_stride = L.outerStride();
  for (std::size_t b = 0; b < blocks_.size(); ++b) {
    const SubbandBlock& block = blocks_[b];
    const double weight = weighted ? subbands_[b].weight : 1.0;
    double* out = L.data() + offsets_[b] * L_stride;
    for (int r = 0; r < block.rows; ++r) {
      const double* in = column_coefficients_.data() + (block.row + r) * stride + block.col;
      if (L_stride == 6) {
        kernels::GatherPlanes(in, plane, block.cols, weight, out);
        out += 6 * block.cols;
        continue;
      }
      for (int c = 0; c < block.cols; ++c) {
        for (int k = 0; k < 6; ++k) out[k] = weight * in[k * plane + c];
        out += L_stride;
      }
    }
  }
}

void LwtFeature::NormaliseAndWeigh(Eigen::Ref<Eigen::VectorXd> s, Eigen::Ref<InteractionMatrix> L,
                                   bool with_L) const {
  for (std::size_t b = 0; b < blocks_.size(); ++b) {
    const Eigen::Index first = offsets_[b];
    const Eigen::Index n = offsets_[b + 1] - first;
    const double weight = subbands_[b].weight;
    auto w = s.segment(first, n);
    if (!options_.normalise) {
      w *= weight;
      if (with_L) L.middleRows(first, n) *= weight;
      continue;
    }
    const double mean = w.mean();
    w.array() -= mean;
    const double sigma = std::max(std::sqrt(w.squaredNorm() / n), kMinSigma);
    w /= sigma;  // now z
    if (with_L) {
      auto L_w = L.middleRows(first, n);
      // L_z = (L_w − 1·mean_rows(L_w) − z·(zᵀL_w)/n)/σ, with 1 × 6 fixed-size intermediates.
      const Eigen::Matrix<double, 1, 6> column_mean = L_w.colwise().sum() / static_cast<double>(n);
      const Eigen::Matrix<double, 1, 6> z_L = (w.transpose() * L_w) / static_cast<double>(n);
      for (Eigen::Index i = 0; i < n; ++i) {
        L_w.row(i) = (L_w.row(i) - column_mean - w(i) * z_L) * (weight / sigma);
      }
    }
    w *= weight;
  }
}

void LwtFeature::ComputeFeatures(const GrayImage& image, Eigen::Ref<Eigen::VectorXd> s) {
  PVSIM_THROW_UNLESS(s.size() == dimension_, s.size(), dimension_);
  TransformImage(image);
  GatherFeatures(s);
  NormaliseAndWeigh(s, Eigen::Ref<InteractionMatrix>(L_), false);
}

void LwtFeature::ComputeInteraction(const Frame& frame, Eigen::Ref<InteractionMatrix> L) {
  PVSIM_THROW_UNLESS(L.rows() == dimension_, L.rows(), dimension_);
  PVSIM_THROW_UNLESS(frame.gray != nullptr, "frame without a gray image");
  TransformInteraction(frame);
  GatherInteraction(L, !options_.normalise);
  if (options_.normalise) {
    TransformImage(*frame.gray);
    GatherFeatures(raw_features_);
    NormaliseAndWeigh(raw_features_, L, true);
  }
}

void LwtFeature::ComputeFeaturesAndInteraction(const Frame& frame, Eigen::Ref<Eigen::VectorXd> s,
                                               Eigen::Ref<InteractionMatrix> L) {
  PVSIM_THROW_UNLESS(s.size() == dimension_ && L.rows() == dimension_, s.size(), L.rows(),
                     dimension_);
  PVSIM_THROW_UNLESS(frame.gray != nullptr, "frame without a gray image");
  TransformImage(*frame.gray);
  GatherFeatures(s);
  TransformInteraction(frame);
  GatherInteraction(L, false);
  NormaliseAndWeigh(s, L, true);
}

bool LwtFeature::FusesMean() const { return FusesMeanMode(options_.luminance) && !options_.normalise; }

void LwtFeature::KeepDesired(const Frame& desired) {
  if (FusesMean()) rows_.KeepDesiredGradient(desired);
}

void LwtFeature::UpdateCurrentMode(const Frame& current) {
  if (options_.normalise) {
    Feature::UpdateCurrentMode(current);
    return;
  }
  UpdateStreaming(current, false);
}

void LwtFeature::UpdateMeanMode(const Frame& current) {
  if (!FusesMean()) {
    Feature::UpdateMeanMode(current);
    return;
  }
  UpdateStreaming(current, true);
}

void LwtFeature::UpdateStreaming(const Frame& current, bool mean) {
  PVSIM_THROW_UNLESS(current.gray != nullptr, "frame without a gray image");
  const GrayImage& image = *current.gray;
  PVSIM_THROW_UNLESS(image.rows() == intrinsics_.height && image.cols() == intrinsics_.width,
                     image.rows(), image.cols());
  rows_.CheckFrame(current);
  const PixelRegion& region = rows_.region();
  const bool approx_is_odd = options_.filter == LiftingFilter::kThesis;
  std::fill(sums_.begin(), sums_.end(), 0.0);
  stream_.Begin();
  for (int r = 0; r < region.rows; ++r) {
    double* in = stream_.InputRow();
    Deinterleave(image.data() + (region.row + r) * image.outerStride() + region.col, region.cols,
                 approx_is_odd, in);
    WriteSplitInteractionRow(current, r, mean, in + region.cols, region.cols);
    stream_.PushRow(this);
  }
  if (defers_interaction()) DeferredInteraction(current);
  // Rows of L are weight·c, so H gains weight²·Σcᵀc and g gains weight·Σcᵀe, subband by subband.
  double H_upper[21] = {}, g[6] = {};
  for (std::size_t b = 0; b < subbands_.size(); ++b) {
    const double weight = subbands_[b].weight;
    const double* sums = sums_.data() + 27 * b;
    for (int k = 0; k < 21; ++k) H_upper[k] += weight * weight * sums[k];
    for (int k = 0; k < 6; ++k) g[k] += weight * sums[21 + k];
  }
  kernels::Unpack(H_upper, g, &H_, &g_);
}

void LwtFeature::OnRow(int level, bool detail, int index, const double* row, int width,
                       double scale) {
  const std::vector<int>& chosen = row_subbands_[2 * (level - 1) + (detail ? 1 : 0)];
  if (chosen.empty()) return;
  if (scale != 1.0) {
    for (int i = 0; i < 7 * width; ++i) scaled_row_[i] = row[i] * scale;
    row = scaled_row_.data();
  }
  for (const int b : chosen) {
    const SubbandBlock& block = blocks_[b];
    if (index >= block.rows) continue;
    const double weight = subbands_[b].weight;
    const Eigen::Index first = offsets_[b] + static_cast<Eigen::Index>(index) * block.cols;
    const double* coefficients = row + block.col;
    double* __restrict s = s_.data() + first;
    double* __restrict e = e_.data() + first;
    const double* s_star = s_star_.data() + first;
    for (int c = 0; c < block.cols; ++c) {
      s[c] = weight * coefficients[c];
      e[c] = s[c] - s_star[c];
    }
    const double* columns = row + width + block.col;
    double* sums = sums_.data() + 27 * b;
    if (!defers_interaction()) {
      kernels::GatherPlanes(columns, width, block.cols, weight, L_.data() + 6 * first);
    }
    kernels::AccumulatePlanes(columns, width, e, block.cols, sums, sums + 21);
  }
}

}  // namespace pvsim::vision
