// Kinematic motion: one mapping per period, joint integration with clamping at the position limits.
#include "control/kinematic_motion.h"

#include "core/errors.h"

namespace pvsim::control {

KinematicMotion::KinematicMotion(const world::World& world, const TwistToJointsOptions& mapping)
    : world_(world), mapping_(world, mapping) {}

void KinematicMotion::Reset(const mjModel*, mjData* data) {
  mapping_.SetRestPosture(world::ArmJointPositions(world_, data));
  Trace(data);
}

MotionReport KinematicMotion::Advance(const mjModel* model, mjData* data, const Vector6d& v_c,
                                      double period) {
  PVSIM_THROW_UNLESS(period > 0.0, period);
  MotionReport report;
  report.mapping = mapping_.Map(model, data, v_c, report.commanded_qdot);
  report.min_velocity_scale = report.mapping.velocity_scale;
  report.joint_limit = report.mapping.blocked_joints > 0;
  for (int i = 0; i < world_.arm_dof(); ++i) {
    const int qadr = world_.qpos_addresses()[i];
    const double q = data->qpos[qadr];
    double q_new = q + report.commanded_qdot[i] * period;
    if (q_new < world_.lower_limits()[i] || q_new > world_.upper_limits()[i]) {
      q_new = std::clamp(q_new, world_.lower_limits()[i], world_.upper_limits()[i]);
      report.joint_limit = true;
    }
    data->qpos[qadr] = q_new;
    data->qvel[world_.dof_addresses()[i]] = (q_new - q) / period;
  }
  data->time += period;
  report.time = period;
  Trace(data);
  UpdateKinematics(model, data);
  return report;
}

Eigen::Isometry3d KinematicMotion::CameraPose(const mjData* data) const {
  return world::CvCameraPose(data, world_.camera_id());
}

}  // namespace pvsim::control
