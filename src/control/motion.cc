// The factory of motions, the only place that lists the modes, and the shared kinematics update.
#include "control/motion.h"

#include "control/camera_motion.h"
#include "control/dynamic_motion.h"
#include "control/kinematic_motion.h"
#include "core/errors.h"

namespace pvsim::control {

void UpdateKinematics(const mjModel* model, mjData* data) {
  mj_kinematics(model, data);
  mj_comPos(model, data);
  mj_camlight(model, data);
}

std::unique_ptr<Motion> MakeMotion(const MotionOptions& options, const world::World& world,
                                   const std::string& file) {
  const TwistToJointsOptions& mapping = options.mapping;
  if (!(mapping.manipulability_threshold > 0.0)) {
    throw InputError(file, "motion.manipulability_threshold", "must be > 0");
  }
  if (!(mapping.min_damping >= 0.0 && mapping.max_damping >= mapping.min_damping)) {
    throw InputError(file, "motion.dls_damping",
                     "must be >= the mapping's least damping " +
                         std::to_string(mapping.min_damping) + ", got " +
                         std::to_string(mapping.max_damping));
  }
  // No spec key sets these: out of range, they are a programming error, not an input error.
  PVSIM_THROW_UNLESS(
      mapping.velocity_limit_fraction > 0.0 && mapping.velocity_limit_fraction <= 1.0,
      mapping.velocity_limit_fraction);
  switch (options.mode) {
    case MotionMode::kCamera:
      PVSIM_THROW_UNLESS(options.arm_follow_iterations >= 0, options.arm_follow_iterations);
      return std::make_unique<CameraMotion>(world, mapping, options.arm_follow_iterations);
    case MotionMode::kKinematic:
      return std::make_unique<KinematicMotion>(world, mapping);
    case MotionMode::kDynamic:
      break;
  }
  PVSIM_THROW_UNLESS(options.mode == MotionMode::kDynamic, static_cast<int>(options.mode));
  PVSIM_THROW_UNLESS(options.joint_servo.max_following_error > 0.0,
                     options.joint_servo.max_following_error);
  return std::make_unique<DynamicMotion>(world, mapping, options.joint_servo);
}

}  // namespace pvsim::control
