// Shared value types of every stage: images, intrinsics, poses and the six-dimensional algebra.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>

namespace pvsim {

/// Degrees per radian.
inline constexpr double kRadToDeg = 180.0 / M_PI;

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

/// A gray or depth image, row 0 at the top, (row v, column u); gray levels in [0, 255], depth in
/// metres.
using Image = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using GrayImage = Image;
using DepthImage = Image;

/// One row per feature, one column per twist component (v, ω) in the camera frame.
using InteractionMatrix = Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor>;

/// Pinhole intrinsics in pixels (docs/conventions.md#intrinsics): u = fx·x + cx, v = fy·y + cy,
/// pixel centres at integers.
struct Intrinsics {
  int width = 0;    // px
  int height = 0;   // px
  double fx = 0.0;  // px
  double fy = 0.0;  // px
  double cx = 0.0;  // px
  double cy = 0.0;  // px

  /// The intrinsics of a W×H camera with vertical field of view fovy (rad), principal point at the
  /// centre.
  static Intrinsics FromFovy(int width, int height, double fovy_rad);

  /// The 3×3 matrix K.
  Eigen::Matrix3d K() const;
};

/// Rotation matrix of a θu vector (rad).
Eigen::Matrix3d RotationFromThetaU(const Eigen::Vector3d& theta_u);

/// θu vector (rad) of a rotation matrix, |θ| in [0, π].
Eigen::Vector3d ThetaUFromRotation(const Eigen::Matrix3d& R);

/// Rx(rx)·Ry(ry)·Rz(rz) for angles in radians.
Eigen::Matrix3d RotationFromRxyz(const Eigen::Vector3d& r);

/// The rigid motion exp([v; ω]·dt) of a body moving with constant twist (v, ω) expressed in its own
/// frame.
Eigen::Isometry3d ExpMap(const Vector6d& twist, double dt);

}  // namespace pvsim
