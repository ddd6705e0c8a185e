// PlaneDepthEstimator: the depth of a planar target estimated online from the image motion that
// the commanded camera steps cause, for the interaction matrix of poses far from the goal.
#pragma once

#include <Eigen/Core>

#include "core/types.h"
#include "vision/scale_space.h"

namespace pvsim::vision {

/// The target's plane n·X = d in the current camera frame, kept as θ = n/d (1/m), so that the
/// inverse depth of the normalised image point (x, y) is θ·(x, y, 1).
///
/// It starts at the desired pose's plane, fronto-parallel at Z* (θ = (0, 0, 1/Z*): the constant
/// depth of the thesis's interaction matrix), and learns from every pair of consecutive images and
/// the camera step commanded between them. On a blurred coarse grid, brightness constancy
/// I_k − I_{k−1} = −∇I·(ρ f_t + f_r) is linear in θ (ρ = θ·x̄; the rotation's flow f_r does not
/// depend on the depth), so each pair adds a 3×3 block of normal equations. The information of
/// earlier pairs is transported with the step (θ_k = Rᵀθ / (1 − θ·t)) and discounted by
/// kForgetting, so the estimate follows the camera; a pure rotation adds nothing and leaves it.
/// Sized at construction; Update and FillDepth allocate nothing.
class PlaneDepthEstimator {
 public:
  /// The coarse grid: blocks of kBlockPx px, then a Gaussian of kGridSigma samples (about 16 px in
  /// all: wide enough that one update's image motion, up to about 10 px at the default twist
  /// limits, stays within the linear range of the blurred image).
  static constexpr int kBlockPx = 4;
  static constexpr double kGridSigma = 4.0;
  /// The share of the information kept from one pair to the next (about five pairs' memory: the
  /// linearisation of each pair is only good near the pose it was taken at).
  static constexpr double kForgetting = 0.8;
  /// The inverse depth of every pixel stays within this factor of 1/Z* (a bad pair cannot put the
  /// plane behind the camera or at the lens).
  static constexpr double kInverseDepthRange = 4.0;

  PlaneDepthEstimator(const Intrinsics& intrinsics, double desired_depth);

  /// Back to the desired pose's plane, no image kept (a new episode).
  void Reset();
  /// The image of a new iteration (H×W gray levels) and the camera step commanded since the
  /// previous image (v·T in m, ω·T in rad, in the camera frame of the previous image). The first
  /// image after construction or Reset is only kept.
  void Update(const GrayImage& image, const Vector6d& step);
  /// The depth along the optical axis (m) that the plane gives every pixel (H×W).
  void FillDepth(DepthImage& depth) const;
  /// θ = n/d (1/m).
  const Eigen::Vector3d& plane() const { return plane_; }

 private:
  // The coarse, blurred image of `image` into grid_.
  void Coarsen(const GrayImage& image);
  // The normal equations of the pair (previous_grid_, grid_) for `step`; false when they hold no
  // information (no translation, or no texture).
  bool PairEquations(const Vector6d& step, Eigen::Matrix3d& information, Eigen::Vector3d& moment,
                     double& residual_variance) const;
  // θ moved into the camera frame after `step`.
  static Eigen::Vector3d Transport(const Eigen::Vector3d& plane, const Vector6d& step);
  // θ limited so that every pixel's inverse depth stays within kInverseDepthRange of 1/Z*.
  Eigen::Vector3d Limited(const Eigen::Vector3d& plane) const;

  Intrinsics intrinsics_;
  double inverse_desired_depth_;
  int grid_width_;
  int grid_height_;
  ScaleSpaceBlur blur_;
  Image block_sums_;     // grid_height × grid_width: block means of the image
  Image grid_;           // the blurred coarse image of the last Update
  Image previous_grid_;  // of the Update before
  bool has_previous_ = false;
  Eigen::Vector3d plane_;
  Eigen::Matrix3d information_;
};

}  // namespace pvsim::vision
