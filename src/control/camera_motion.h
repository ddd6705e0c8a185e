// Free-flying camera: the thesis's and ViSP's set-up, integrated with the exponential map.
#pragma once

#include "control/motion.h"

namespace pvsim::control {

/// Holds w_T_cam and integrates it as w_T_cam ← w_T_cam · ExpMap(v_c, Δt) (ViSP's simulated
/// camera). Rendering: the scene's camera (same id, hence the same intrinsics and clip planes) is
/// placed at w_T_cam by writing data->cam_xpos / cam_xmat after the kinematics; mjv_updateScene
/// reads exactly those. The arm follows the free camera with a few damped IK iterations per period
/// so that the scene (outside views, the camera's own body) stays consistent; the gap is reported,
/// never fed back.
class CameraMotion : public Motion {
 public:
  CameraMotion(const world::World& world, const TwistToJointsOptions& mapping,
               int arm_follow_iterations);

  void Reset(const mjModel* model, mjData* data) override;
  MotionReport Advance(const mjModel* model, mjData* data, const Vector6d& v_c,
                       double period) override;
  void PrepareRender(mjData* data) const override;
  void PlaceCameraForRender(mjData* data, const Eigen::Isometry3d& w_T_cam) const override;
  /// The free camera's pose (not the arm's camera).
  Eigen::Isometry3d CameraPose(const mjData*) const override { return w_T_cam_; }
  const char* name() const override { return "camera"; }

 private:
  const world::World& world_;
  TwistToJoints mapping_;
  int arm_follow_iterations_;
  Eigen::Isometry3d w_T_cam_ = Eigen::Isometry3d::Identity();  // the free camera, CV convention
};

}  // namespace pvsim::control
