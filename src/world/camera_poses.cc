// Desired and start camera poses from the target pose and the offset conventions of
// docs/conventions.md#start-offsets.
#include "world/camera_poses.h"

#include <cmath>

namespace pvsim::world {
namespace {

Eigen::Matrix3d OffsetRotation(const StartOffset& offset) {
  const Eigen::Vector3d r = offset.rotation_deg * (M_PI / 180.0);
  return offset.rotation == RotationConvention::kRxyz ? RotationFromRxyz(r) : RotationFromThetaU(r);
}

}  // namespace

Eigen::Isometry3d DesiredCameraPose(const Eigen::Isometry3d& w_T_o, double depth) {
  Eigen::Isometry3d c_T_o = Eigen::Isometry3d::Identity();
  c_T_o.translation() = Eigen::Vector3d(0.0, 0.0, depth);
  return w_T_o * c_T_o.inverse();
}

Eigen::Isometry3d StartCameraPose(const Eigen::Isometry3d& w_T_o, double depth,
                                  const StartOffset& offset) {
  Eigen::Isometry3d transform = Eigen::Isometry3d::Identity();
  transform.linear() = OffsetRotation(offset);
  if (offset.frame == OffsetFrame::kObject) {
    transform.translation() = offset.translation + Eigen::Vector3d(0.0, 0.0, depth);
    return w_T_o * transform.inverse();  // transform is c0To
  }
  transform.translation() = offset.translation;
  return DesiredCameraPose(w_T_o, depth) * transform;  // transform is c*Tc0
}

Eigen::Isometry3d PoseError(const Eigen::Isometry3d& w_T_desired,
                            const Eigen::Isometry3d& w_T_current) {
  return w_T_desired.inverse() * w_T_current;
}

StraightCameraPath::StraightCameraPath(const Eigen::Isometry3d& w_T_from,
                                       const Eigen::Isometry3d& w_T_to)
    : from_position_(w_T_from.translation()),
      to_position_(w_T_to.translation()),
      from_rotation_(w_T_from.linear()),
      turn_(ThetaUFromRotation(w_T_from.linear().transpose() * w_T_to.linear())) {}

Eigen::Isometry3d StraightCameraPath::At(double s) const {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = from_position_ + s * (to_position_ - from_position_);
  pose.linear() = from_rotation_ * RotationFromThetaU(s * turn_);
  return pose;
}

}  // namespace pvsim::world
