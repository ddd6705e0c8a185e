// Tests of the pose conventions of docs/conventions.md: desired pose, both start-offset frames,
// both rotation conventions.
#include "world/camera_poses.h"

#include <gtest/gtest.h>

namespace pvsim::world {
namespace {

Eigen::Isometry3d SomeTargetPose() {
  Eigen::Isometry3d w_T_o = Eigen::Isometry3d::Identity();
  w_T_o.linear() = RotationFromRxyz(Eigen::Vector3d(0.2, -0.4, 1.1));
  w_T_o.translation() = Eigen::Vector3d(0.7, -0.1, -0.5);
  return w_T_o;
}

TEST(CameraPosesTest, DesiredCameraSeesTargetStraightAtDepth) {
  const Eigen::Isometry3d w_T_o = SomeTargetPose();
  const Eigen::Isometry3d c_T_o = DesiredCameraPose(w_T_o, 0.8).inverse() * w_T_o;
  EXPECT_LT((c_T_o.linear() - Eigen::Matrix3d::Identity()).norm(), 1e-15);
  EXPECT_LT((c_T_o.translation() - Eigen::Vector3d(0, 0, 0.8)).norm(), 1e-15);
}

TEST(CameraPosesTest, ObjectFrameOffsetPlacesTargetInStartCamera) {
  const Eigen::Isometry3d w_T_o = SomeTargetPose();
  StartOffset offset;
  offset.translation = Eigen::Vector3d(0.03, 0.03, 0.10);
  offset.rotation_deg = Eigen::Vector3d(-30, -25, 20);
  const Eigen::Isometry3d c0_T_o = StartCameraPose(w_T_o, 0.8, offset).inverse() * w_T_o;
  EXPECT_LT((c0_T_o.translation() - Eigen::Vector3d(0.03, 0.03, 0.9)).norm(), 1e-14);
  // rxyz is Rx·Ry·Rz: rotating Rz first leaves the z axis' image equal to Rx·Ry·ẑ.
  const Eigen::Matrix3d expected =
      Eigen::AngleAxisd(-30 * M_PI / 180, Eigen::Vector3d::UnitX()) *
      Eigen::AngleAxisd(-25 * M_PI / 180, Eigen::Vector3d::UnitY()) *
      Eigen::AngleAxisd(20 * M_PI / 180, Eigen::Vector3d::UnitZ()).matrix();
  EXPECT_LT((c0_T_o.linear() - expected).norm(), 1e-14);
}

TEST(CameraPosesTest, CameraFrameOffsetIsRelativeToDesiredCamera) {
  const Eigen::Isometry3d w_T_o = SomeTargetPose();
  StartOffset offset;
  offset.frame = OffsetFrame::kCamera;
  offset.rotation = RotationConvention::kThetaU;
  offset.translation = Eigen::Vector3d(0.01, -0.02, 0.05);
  offset.rotation_deg = Eigen::Vector3d(0.1, 0.0, -0.2) * (180.0 / M_PI);
  const Eigen::Isometry3d w_T_desired = DesiredCameraPose(w_T_o, 0.8);
  const Eigen::Isometry3d error = PoseError(w_T_desired, StartCameraPose(w_T_o, 0.8, offset));
  EXPECT_LT((error.translation() - offset.translation).norm(), 1e-14);
  EXPECT_LT((ThetaUFromRotation(error.linear()) - Eigen::Vector3d(0.1, 0.0, -0.2)).norm(), 1e-14);
}

TEST(CameraPosesTest, ZeroOffsetIsTheDesiredPose) {
  const Eigen::Isometry3d w_T_o = SomeTargetPose();
  for (OffsetFrame frame : {OffsetFrame::kObject, OffsetFrame::kCamera}) {
    StartOffset offset;
    offset.frame = frame;
    const Eigen::Isometry3d error =
        PoseError(DesiredCameraPose(w_T_o, 0.8), StartCameraPose(w_T_o, 0.8, offset));
    EXPECT_LT(error.translation().norm(), 1e-14);
    EXPECT_LT(ThetaUFromRotation(error.linear()).norm(), 1e-14);
  }
}

}  // namespace
}  // namespace pvsim::world
