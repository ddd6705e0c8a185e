#include "vision/blurred_feature.h"

#include <algorithm>
#include <cmath>

#include "core/errors.h"

namespace pvsim::vision {
namespace {

// The surround only has to carry the light's smooth field away, so it takes the cheaper box cascade
// from 2 coarse px on (the σ = 4 px stage's surround sits at 2.98 coarse px, just below the
// sampled Gaussian's limit, where it cost 1.3× the sharp update).
constexpr double kSurroundBoxCascadeFromPx = 2.0;

// out[j] = scale · Σ_{u<d} in[j·d + u] for j < count: a row of d summed rows into its block row.
void SumBlocks(const double* in, int block, int count, double scale, double* out) {
  for (int j = 0; j < count; ++j) {
    double sum = 0.0;
    for (int u = 0; u < block; ++u) sum += in[j * block + u];
    out[j] = scale * sum;
  }
}

}  // namespace

BlurredGrid BlurredGrid::For(const Intrinsics& intrinsics, const PixelRegion& region,
                             double sigma_px, int border_px, int min_coarse_px,
                             double block_per_sigma) {
  PVSIM_THROW_UNLESS(sigma_px > 0.0 && region.rows > 0 && region.cols > 0, sigma_px, region.rows,
                     region.cols);
  BlurredGrid grid;
  grid.region = region;
  const auto coarse_border = [&](int d) { return std::max(1, (border_px + d - 1) / d); };
  const auto fits = [&](int d) {
    const int inside = std::min(region.rows, region.cols) / d - 2 * coarse_border(d);
    return inside >= std::max(kMinCoarseSamples, min_coarse_px);
  };
  int block = std::max(1, static_cast<int>(std::floor(block_per_sigma * sigma_px)));
  while (block > 1 && !fits(block)) --block;
  grid.block_px = block;
  grid.coarse_border = coarse_border(block);
  grid.coarse_rows = region.rows / block;
  grid.coarse_cols = region.cols / block;
  const double box_variance = (block * block - 1) / 12.0;
  grid.coarse_sigma_px = std::sqrt(std::max(0.0, sigma_px * sigma_px - box_variance)) / block;
  // Coarse sample (i, j) averages the pixels from region.col + j·d to region.col + j·d + d − 1,
  // so it sits at their centre.
  Intrinsics& coarse = grid.coarse_intrinsics;
  coarse.width = grid.coarse_cols;
  coarse.height = grid.coarse_rows;
  coarse.fx = intrinsics.fx / block;
  coarse.fy = intrinsics.fy / block;
  coarse.cx = (intrinsics.cx - region.col - 0.5 * (block - 1)) / block;
  coarse.cy = (intrinsics.cy - region.row - 0.5 * (block - 1)) / block;
  return grid;
}

BlurredFeature::BlurredFeature(std::unique_ptr<Feature> inner, const Intrinsics& intrinsics,
                               const LuminanceOptions& luminance, double sigma_px,
                               const BlurredGrid& grid, double surround_ratio,
                               bool normalise_contrast)
    : Feature(inner->dimension(), inner->interaction_mode()),
      inner_(std::move(inner)),
      interaction_rows_(intrinsics, grid.region, luminance.gradient, luminance.depth,
                        luminance.desired_depth),
      sigma_px_(sigma_px),
      coarse_surround_sigma_px_(CoarseSurroundSigma(grid, sigma_px, surround_ratio)),
      normalise_contrast_(normalise_contrast),
      grid_(grid),
      blur_(grid.coarse_cols, grid.coarse_rows),
      surround_blur_(grid.coarse_cols, grid.coarse_rows, kSurroundBoxCascadeFromPx),
      row_planes_(6, grid.region.cols),
      row_sums_(6, grid.region.cols),
      block_columns_(6 * grid.coarse_rows, grid.coarse_cols),
      block_sums_(grid.coarse_rows, grid.coarse_cols),
      coarse_(GrayImage::Zero(grid.coarse_rows, grid.coarse_cols)),
      surround_(GrayImage::Zero(grid.coarse_rows, grid.coarse_cols)),
      column_(inner_->dimension()),
      raw_(normalise_contrast ? inner_->dimension() : 0) {
  const int radius = GradientRadius(luminance.gradient);
  PVSIM_THROW_UNLESS(grid.region.row == radius && grid.region.col == radius &&
                         grid.region.rows == intrinsics.height - 2 * radius &&
                         grid.region.cols == intrinsics.width - 2 * radius,
                     grid.region.row, grid.region.col, radius);
}

double BlurredFeature::CoarseSurroundSigma(const BlurredGrid& grid, double sigma_px,
                                           double surround_ratio) {
  PVSIM_THROW_UNLESS(surround_ratio == kNoSurround || surround_ratio > 1.0, surround_ratio);
  if (surround_ratio == kNoSurround) return 0.0;
  // The block average already blurred by its box's variance, as for the centre's σ.
  const double surround_px = surround_ratio * sigma_px;
  const int d = grid.block_px;
  return std::sqrt(surround_px * surround_px - (d * d - 1) / 12.0) / d;
}

void BlurredFeature::Filter(const Eigen::Ref<const Image>& blocks) {
  blur_.Apply(blocks, grid_.coarse_sigma_px, coarse_);
  if (coarse_surround_sigma_px_ > 0.0) {
    surround_blur_.Apply(blocks, coarse_surround_sigma_px_, surround_);
    coarse_ -= surround_;
  }
}

void BlurredFeature::AverageBlocks(const Eigen::Ref<const Image>& plane) {
  const int d = grid_.block_px;
  const double scale = 1.0 / (d * d);
  auto row_sum = row_sums_.row(0);
  for (int i = 0; i < grid_.coarse_rows; ++i) {
    row_sum = plane.row(i * d);
    for (int t = 1; t < d; ++t) row_sum += plane.row(i * d + t);
    SumBlocks(row_sum.data(), d, grid_.coarse_cols, scale, &block_sums_(i, 0));
  }
}

void BlurredFeature::ComputeFeatures(const GrayImage& image, Eigen::Ref<Eigen::VectorXd> s) {
  ComputeBlurredFeatures(image, s);
  if (normalise_contrast_) NormaliseFeatures(s);
}

void BlurredFeature::ComputeInteraction(const Frame& frame, Eigen::Ref<InteractionMatrix> L) {
  ComputeBlurredInteraction(frame, L);
  if (normalise_contrast_) {
    ComputeBlurredFeatures(*frame.gray, raw_);
    NormaliseInteraction(raw_, L);
  }
}

void BlurredFeature::ComputeFeaturesAndInteraction(const Frame& frame,
                                                   Eigen::Ref<Eigen::VectorXd> s,
                                                   Eigen::Ref<InteractionMatrix> L) {
  ComputeBlurredFeatures(*frame.gray, s);
  ComputeBlurredInteraction(frame, L);
  if (normalise_contrast_) {
    NormaliseInteraction(s, L);
    NormaliseFeatures(s);
  }
}

void BlurredFeature::NormaliseFeatures(Eigen::Ref<Eigen::VectorXd> s) {
  const double mean = s.mean();
  s.array() -= mean;
  const double rms = s.norm() / std::sqrt(static_cast<double>(s.size()));
  // A uniform image has no contrast to normalise: s stays 0 and L (below) 0, which the law
  // reports as an unsolvable step.
  if (rms > 0.0) s /= rms;
}

void BlurredFeature::NormaliseInteraction(const Eigen::Ref<const Eigen::VectorXd>& s,
                                          Eigen::Ref<InteractionMatrix> L) {
  const double mean = s.mean();
  const double norm = std::sqrt((s.array() - mean).square().sum());
  if (!(norm > 0.0)) {
    L.setZero();
    return;
  }
  const double rms = norm / std::sqrt(static_cast<double>(s.size()));
  const Eigen::Matrix<double, 1, 6> column_means = L.colwise().mean();
  // ĉᵀ·P·L = ĉᵀ·L, since ĉ sums to zero.
  Eigen::Matrix<double, 1, 6> projection = Eigen::Matrix<double, 1, 6>::Zero();
  for (Eigen::Index i = 0; i < L.rows(); ++i) projection += ((s(i) - mean) / norm) * L.row(i);
  for (Eigen::Index i = 0; i < L.rows(); ++i) {
    L.row(i) = (L.row(i) - column_means - ((s(i) - mean) / norm) * projection) / rms;
  }
}

void BlurredFeature::ComputeBlurredFeatures(const GrayImage& image,
                                            Eigen::Ref<Eigen::VectorXd> s) {
  const PixelRegion& region = grid_.region;
  AverageBlocks(image.block(region.row, region.col, region.rows, region.cols));
  Filter(block_sums_);
  inner_->ComputeFeatures(coarse_, s);
}

void BlurredFeature::ComputeBlurredInteraction(const Frame& frame,
                                               Eigen::Ref<InteractionMatrix> L) {
  // Row by row, so the six L_I planes never exist at full resolution: each region row's L_I
  // columns are summed into the block row they fall in.
  const int d = grid_.block_px;
  const int cols = grid_.region.cols;
  const double scale = 1.0 / (d * d);
  interaction_rows_.CheckFrame(frame);  // once: the rows below are per-pixel work only
  for (int i = 0; i < grid_.coarse_rows; ++i) {
    // The d rows of block row i summed first (whole rows, which vectorise), then grouped.
    interaction_rows_.LoadRow(frame, i * d);
    interaction_rows_.WriteLoadedRow(row_sums_.data(), 1, cols);
    for (int t = 1; t < d; ++t) {
      interaction_rows_.LoadRow(frame, i * d + t);
      interaction_rows_.WriteLoadedRow(row_planes_.data(), 1, cols);
      row_sums_ += row_planes_;
    }
    for (int k = 0; k < 6; ++k) {
      SumBlocks(&row_sums_(k, 0), d, grid_.coarse_cols, scale,
                &block_columns_(k * grid_.coarse_rows + i, 0));
    }
  }
  for (int k = 0; k < 6; ++k) {
    Filter(block_columns_.middleRows(static_cast<Eigen::Index>(k) * grid_.coarse_rows,
                                     grid_.coarse_rows));
    inner_->ComputeFeatures(coarse_, column_);
    L.col(k) = column_;
  }
}

}  // namespace pvsim::vision
