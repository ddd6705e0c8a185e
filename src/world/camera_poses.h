// The desired and start camera poses of docs/conventions.md#start-offsets, built from the target's
// pose and a start offset.
#pragma once

#include "core/enum_names.h"
#include "core/types.h"

namespace pvsim::world {

/// How a start offset is expressed (docs/conventions.md#start-offsets): the target in the start
/// camera, or the start camera in c*.
enum class OffsetFrame { kObject, kCamera };
/// How the offset's rotation is read: Rx·Ry·Rz Euler angles or a θu vector.
enum class RotationConvention { kRxyz, kThetaU };

}  // namespace pvsim::world

/// The frames as specs name them (start.frame).
template <>
struct pvsim::EnumNames<pvsim::world::OffsetFrame> {
  static constexpr std::array<const char*, 2> kNames = {"object", "camera"};
};
/// The conventions as specs name them (start.rotation).
template <>
struct pvsim::EnumNames<pvsim::world::RotationConvention> {
  static constexpr std::array<const char*, 2> kNames = {"rxyz", "thetau"};
};

namespace pvsim::world {

/// A start-pose offset (the spec's `start` block): translation t and rotation r, read per
/// `rotation`, in `frame`.
struct StartOffset {
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();   // m
  Eigen::Vector3d rotation_deg = Eigen::Vector3d::Zero();  // deg
  OffsetFrame frame = OffsetFrame::kObject;
  RotationConvention rotation = RotationConvention::kRxyz;
};

/// w_T_c* for a camera looking straight at the target centre from depth `depth` (c*To = [I |
/// (0,0,Z*)]).
Eigen::Isometry3d DesiredCameraPose(const Eigen::Isometry3d& w_T_o, double depth);

/// w_T_c0, the start camera pose: `frame: object` places the target at c0To = [R(r) | (tx, ty, Z* +
/// tz)]; `frame: camera` places the camera at c*Tc0 = [R(r) | t].
Eigen::Isometry3d StartCameraPose(const Eigen::Isometry3d& w_T_o, double depth,
                                  const StartOffset& offset);

/// The straight camera path from one pose to another: the translation linear, the rotation along
/// the θu of the turn between them.
class StraightCameraPath {
 public:
  StraightCameraPath(const Eigen::Isometry3d& w_T_from, const Eigen::Isometry3d& w_T_to);
  /// The pose a share `s` of the way (0: from, 1: to).
  Eigen::Isometry3d At(double s) const;

 private:
  Eigen::Vector3d from_position_;
  Eigen::Vector3d to_position_;
  Eigen::Matrix3d from_rotation_;
  Eigen::Vector3d turn_;  // θu of from_rotation_ᵀ · the final rotation
};

/// The pose error c*Tc = c*Tw · wTc (docs/conventions.md#pose-error).
Eigen::Isometry3d PoseError(const Eigen::Isometry3d& w_T_desired,
                            const Eigen::Isometry3d& w_T_current);

}  // namespace pvsim::world
