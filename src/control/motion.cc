// The factory of motions, the only place that lists the modes, and the shared kinematics update.
#include "control/motion.h"

#include "control/camera_motion.h"
#include "control/dynamic_motion.h"
#include "control/kinematic_motion.h"
#include "core/errors.h"

namespace pvsim::control {
namespace {

std::string JoinNames(const std::vector<std::string>& names) {
  std::string joined;
  for (const std::string& name : names) joined += (joined.empty() ? "" : ", ") + name;
  return joined;
}

}  // namespace

void UpdateKinematics(const mjModel* model, mjData* data) {
  mj_kinematics(model, data);
  mj_comPos(model, data);
  mj_camlight(model, data);
}

const std::vector<std::string>& MotionModeNames() {
  static const std::vector<std::string> names = {"camera", "kinematic", "dynamic"};
  return names;
}

const std::vector<std::string>& ServoModeNames() {
  static const std::vector<std::string> names = {"position", "velocity"};
  return names;
}

std::unique_ptr<Motion> MakeMotion(const MotionOptions& options, const world::World& world) {
  const std::string& file = options.spec_file;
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
  if (options.mode == "camera") {
    PVSIM_THROW_UNLESS(options.arm_follow_iterations >= 0, options.arm_follow_iterations);
    return std::make_unique<CameraMotion>(world, mapping, options.arm_follow_iterations);
  }
  if (options.mode == "kinematic") return std::make_unique<KinematicMotion>(world, mapping);
  if (options.mode == "dynamic") {
    if (options.servo != "position" && options.servo != "velocity") {
      throw InputError(
          file, "motion.servo",
          "unknown servo '" + options.servo + "' (valid: " + JoinNames(ServoModeNames()) + ")");
    }
    PVSIM_THROW_UNLESS(options.max_following_error > 0.0, options.max_following_error);
    ServoOptions servo;
    servo.velocity_servo = options.servo == "velocity";
    servo.gravity_compensation = options.gravity_compensation;
    servo.velocity_feedforward = options.velocity_feedforward;
    servo.remap_every_step = options.remap_every_step;
    servo.max_following_error = options.max_following_error;
    return std::make_unique<DynamicMotion>(world, mapping, servo);
  }
  throw InputError(
      file, "motion.mode",
      "unknown mode '" + options.mode + "' (valid: " + JoinNames(MotionModeNames()) + ")");
}

}  // namespace pvsim::control
