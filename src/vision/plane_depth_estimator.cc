#include "vision/plane_depth_estimator.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "core/errors.h"

namespace pvsim::vision {
namespace {

// A weak pull towards the plane in force, which keeps the solve well posed when the pairs see
// a direction poorly (a step along the optical axis alone says little about the tilt); in units of
// the information, (gray level² per (1/m)²) / residual variance.
constexpr double kRegularisation = 1.0;
// The margin of the coarse grid left out of the equations: the blur replicates the border samples,
// which do not move with the scene, and new content enters there.
constexpr int kMarginSamples = 2 * static_cast<int>(PlaneDepthEstimator::kGridSigma);

}  // namespace

PlaneDepthEstimator::PlaneDepthEstimator(const Intrinsics& intrinsics, double desired_depth)
    : intrinsics_(intrinsics),
      inverse_desired_depth_(1.0 / desired_depth),
      grid_width_(intrinsics.width / kBlockPx),
      grid_height_(intrinsics.height / kBlockPx),
      blur_(grid_width_, grid_height_),
      block_sums_(Image::Zero(grid_height_, grid_width_)),
      grid_(Image::Zero(grid_height_, grid_width_)),
      previous_grid_(Image::Zero(grid_height_, grid_width_)) {
  PVSIM_THROW_UNLESS(desired_depth > 0.0, desired_depth);
  PVSIM_THROW_UNLESS(grid_width_ > 2 * kMarginSamples + 2 && grid_height_ > 2 * kMarginSamples + 2,
                     intrinsics.width, intrinsics.height);
  Reset();
}

void PlaneDepthEstimator::Reset() {
  plane_ = Eigen::Vector3d(0.0, 0.0, inverse_desired_depth_);
  information_.setZero();
  has_previous_ = false;
}

void PlaneDepthEstimator::Coarsen(const GrayImage& image) {
  PVSIM_THROW_UNLESS(image.rows() == intrinsics_.height && image.cols() == intrinsics_.width,
                     image.rows(), image.cols());
  constexpr double kBlockArea = kBlockPx * kBlockPx;
  for (int i = 0; i < grid_height_; ++i) {
    for (int j = 0; j < grid_width_; ++j) {
      block_sums_(i, j) = image.block<kBlockPx, kBlockPx>(i * kBlockPx, j * kBlockPx).sum() /
                          kBlockArea;
    }
  }
  blur_.Apply(block_sums_, kGridSigma, grid_);
}

bool PlaneDepthEstimator::PairEquations(const Vector6d& step, Eigen::Matrix3d& information,
                                        Eigen::Vector3d& moment, double& residual_variance) const {
  const double vx = step[0], vy = step[1], vz = step[2];
  const double wx = step[3], wy = step[4], wz = step[5];
  // Gray levels per unit of normalised image coordinate, from differences per grid sample.
  const double gx = intrinsics_.fx / (2.0 * kBlockPx);
  const double gy = intrinsics_.fy / (2.0 * kBlockPx);
  const double centre = 0.5 * (kBlockPx - 1);
  information.setZero();
  moment.setZero();
  double residual_sum = 0.0;
  int samples = 0;
  for (int i = kMarginSamples; i < grid_height_ - kMarginSamples; ++i) {
    const double y = (i * kBlockPx + centre - intrinsics_.cy) / intrinsics_.fy;
    for (int j = kMarginSamples; j < grid_width_ - kMarginSamples; ++j) {
      const double x = (j * kBlockPx + centre - intrinsics_.cx) / intrinsics_.fx;
      // The mean of both images' gradients (second order in the motion, as in ESM).
      const double ix = 0.5 * gx *
                        (grid_(i, j + 1) - grid_(i, j - 1) + previous_grid_(i, j + 1) -
                         previous_grid_(i, j - 1));
      const double iy = 0.5 * gy *
                        (grid_(i + 1, j) - grid_(i - 1, j) + previous_grid_(i + 1, j) -
                         previous_grid_(i - 1, j));
      const double rotation_flow_x = x * y * wx - (1.0 + x * x) * wy + y * wz;
      const double rotation_flow_y = (1.0 + y * y) * wx - x * y * wy - x * wz;
      const double translation_term = ix * (x * vz - vx) + iy * (y * vz - vy);
      const double b = grid_(i, j) - previous_grid_(i, j) + ix * rotation_flow_x +
                       iy * rotation_flow_y;
      const Eigen::Vector3d row = -translation_term * Eigen::Vector3d(x, y, 1.0);
      information.noalias() += row * row.transpose();
      moment.noalias() += row * b;
      const double residual = b - row.dot(plane_);
      residual_sum += residual * residual;
      ++samples;
    }
  }
  residual_variance = residual_sum / samples;
  return information.trace() > 0.0;
}

Eigen::Vector3d PlaneDepthEstimator::Transport(const Eigen::Vector3d& plane,
                                               const Vector6d& step) {
  const Eigen::Vector3d rotation_vector = step.tail<3>();
  const double angle = rotation_vector.norm();
  const Eigen::Matrix3d rotation =
      angle > 0.0 ? Eigen::AngleAxisd(angle, rotation_vector / angle).toRotationMatrix()
                  : Eigen::Matrix3d::Identity();
  // A point X of the previous camera frame is R·X' + t in the new one's coordinates X', so the
  // plane θ·X = 1 becomes (Rᵀθ)·X' = 1 − θ·t.
  const double distance_left = 1.0 - plane.dot(step.head<3>());
  if (distance_left <= 0.1) return plane;  // a step through the plane: keep the estimate
  return rotation.transpose() * plane / distance_left;
}

Eigen::Vector3d PlaneDepthEstimator::Limited(const Eigen::Vector3d& plane) const {
  // The inverse depth is affine in (x, y), so its extremes over the image are at the corners.
  const double x_max = std::max(intrinsics_.cx, intrinsics_.width - intrinsics_.cx) / intrinsics_.fx;
  const double y_max =
      std::max(intrinsics_.cy, intrinsics_.height - intrinsics_.cy) / intrinsics_.fy;
  const double low = inverse_desired_depth_ / kInverseDepthRange;
  const double high = inverse_desired_depth_ * kInverseDepthRange;
  Eigen::Vector3d limited = plane;
  limited.z() = std::clamp(limited.z(), low, high);
  // The tilt may take the corners no further than the range allows from the centre's value.
  const double spread = std::abs(limited.x()) * x_max + std::abs(limited.y()) * y_max;
  const double room = std::min(limited.z() - low, high - limited.z());
  if (spread > room && spread > 0.0) {
    limited.x() *= room / spread;
    limited.y() *= room / spread;
  }
  return limited;
}

void PlaneDepthEstimator::Update(const GrayImage& image, const Vector6d& step) {
  previous_grid_.swap(grid_);
  Coarsen(image);
  if (!has_previous_) {
    has_previous_ = true;
    return;
  }
  Eigen::Matrix3d pair_information;
  Eigen::Vector3d pair_moment;
  double residual_variance = 0.0;
  // The pair's equations use the plane of the previous image's frame (the one the step starts
  // from); the estimate then moves into the new frame.
  if (PairEquations(step, pair_information, pair_moment, residual_variance)) {
    const double weight = 1.0 / std::max(residual_variance, 1e-6);
    const Eigen::Matrix3d prior = kForgetting * information_ +
                                  kRegularisation * Eigen::Matrix3d::Identity();
    const Eigen::Matrix3d posterior = prior + weight * pair_information;
    const Eigen::Vector3d estimate =
        posterior.ldlt().solve(prior * plane_ + weight * pair_moment);
    plane_ = Limited(estimate);
    information_ = kForgetting * information_ + weight * pair_information;
  }
  plane_ = Limited(Transport(plane_, step));
}

void PlaneDepthEstimator::FillDepth(DepthImage& depth) const {
  PVSIM_THROW_UNLESS(depth.rows() == intrinsics_.height && depth.cols() == intrinsics_.width,
                     depth.rows(), depth.cols());
  for (int v = 0; v < intrinsics_.height; ++v) {
    const double y = (v - intrinsics_.cy) / intrinsics_.fy;
    const double row_inverse_depth = plane_.y() * y + plane_.z();
    for (int u = 0; u < intrinsics_.width; ++u) {
      const double x = (u - intrinsics_.cx) / intrinsics_.fx;
      depth(v, u) = 1.0 / (plane_.x() * x + row_inverse_depth);
    }
  }
}

}  // namespace pvsim::vision
