// Free-flying camera: exponential-map integration, the arm following by IK, and the camera
// placement.
#include "control/camera_motion.h"

#include "core/errors.h"

namespace pvsim::control {

CameraMotion::CameraMotion(const world::World& world, const TwistToJointsOptions& mapping,
                           int arm_follow_iterations)
    : world_(world), mapping_(world, mapping), arm_follow_iterations_(arm_follow_iterations) {
  PVSIM_THROW_UNLESS(arm_follow_iterations_ >= 0, arm_follow_iterations_);
}

void CameraMotion::Reset(const mjModel* model, mjData* data) {
  UpdateKinematics(model, data);
  mapping_.SetRestPosture(world::ArmJointPositions(world_, data));
  w_T_cam_ = world::CvCameraPose(data, world_.camera_id());
  Trace(data, w_T_cam_);
}

MotionReport CameraMotion::Advance(const mjModel* model, mjData* data, const Vector6d& v_c,
                                   double period) {
  PVSIM_THROW_UNLESS(period > 0.0, period);
  MotionReport report;
  w_T_cam_ = w_T_cam_ * ExpMap(v_c, period);

  // cam_xpos/cam_xmat hold the free camera since the last PrepareRender: recompute the arm's own
  // camera.
  UpdateKinematics(model, data);
  const int n = world_.arm_dof();
  const JointVector q_start = world::ArmJointPositions(world_, data);
  JointVector step;
  for (int iteration = 0; iteration < arm_follow_iterations_; ++iteration) {
    // The pose error as a world-frame "twist over one second", mapped by the same DLS machinery.
    const Eigen::Isometry3d arm_pose = world::CvCameraPose(data, world_.camera_id());
    Vector6d error_c;
    error_c.head<3>().noalias() =
        arm_pose.linear().transpose() * (w_T_cam_.translation() - arm_pose.translation());
    error_c.tail<3>() = ThetaUFromRotation(arm_pose.linear().transpose() * w_T_cam_.linear());
    if (error_c.norm() < 1e-12) break;
    const MappingReport mapping = mapping_.Map(model, data, error_c, step);
    if (iteration == 0) report.mapping = mapping;
    for (int i = 0; i < n; ++i) {
      const int qadr = world_.qpos_addresses()[i];
      data->qpos[qadr] = std::clamp(data->qpos[qadr] + step[i], world_.lower_limits()[i],
                                    world_.upper_limits()[i]);
    }
    UpdateKinematics(model, data);
  }
  for (int i = 0; i < n; ++i) {
    const double q = data->qpos[world_.qpos_addresses()[i]];
    data->qvel[world_.dof_addresses()[i]] = (q - q_start[i]) / period;
  }
  UpdateKinematics(model, data);
  const Eigen::Isometry3d arm_pose = world::CvCameraPose(data, world_.camera_id());
  report.camera_offset_position = (arm_pose.translation() - w_T_cam_.translation()).norm();
  report.camera_offset_rotation =
      ThetaUFromRotation(arm_pose.linear().transpose() * w_T_cam_.linear()).norm();
  report.commanded_qdot.setZero(n);
  report.time = period;
  data->time += period;
  Trace(data, w_T_cam_, v_c);
  PrepareRender(data);
  return report;
}

void CameraMotion::PrepareRender(mjData* data) const { PlaceCameraForRender(data, w_T_cam_); }

void CameraMotion::PlaceCameraForRender(mjData* data, const Eigen::Isometry3d& w_T_cam) const {
  const int id = world_.camera_id();
  Eigen::Map<Eigen::Vector3d>(data->cam_xpos + 3 * id) = w_T_cam.translation();
  // docs/conventions.md#frames: R_w_mjcam = R_w_cam · diag(1, −1, −1) (its own inverse).
  Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(data->cam_xmat + 9 * id) =
      w_T_cam.linear() * Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
}

}  // namespace pvsim::control
