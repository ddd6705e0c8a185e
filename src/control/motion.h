// The motion interface (how a commanded camera twist moves the camera), its options and its
// factory.
#pragma once

#include <mujoco/mujoco.h>

#include <memory>
#include <string>
#include <vector>

#include "control/twist_to_joints.h"
#include "core/types.h"
#include "world/world.h"

namespace pvsim::control {

/// What the factory builds and how: the mode, the twist mapping, and the servo of the dynamic mode.
/// Kinds are spec strings so that the factory is the only place that lists them.
struct MotionOptions {
  std::string mode = "dynamic";  // camera | kinematic | dynamic
  TwistToJointsOptions mapping;  // the arm modes' twist-to-joints mapping
  // dynamic mode
  std::string servo = "position";    // position: PD on the integrated reference; velocity: D only
  bool gravity_compensation = true;  // qfrc_applied = gravity torques from the model
  bool velocity_feedforward =
      true;  // kv·q̇_cmd in the servo and joint damping·q̇_cmd (friction comp.)
  bool remap_every_step = true;  // re-map the twist at each physics step (a Cartesian speed servo)
  double max_following_error =
      0.2;  // rad: |q_ref − q| is kept below this (a servo's following limit)
  // camera mode
  int arm_follow_iterations =
      2;  // IK iterations per period that move the arm under the free camera
  std::string spec_file = "motion spec";  // named in input errors
};

/// What one Advance did, for logs and outcomes.
struct MotionReport {
  MappingReport mapping;       // the first mapping of the period (arm modes)
  JointVector commanded_qdot;  // N, rad/s, q̇ of that mapping (the motions size it; empty before)
  double time = 0.0;           // s advanced (whole physics steps in dynamic mode)
  int physics_steps = 0;       // mj_step1/mj_step2 pairs (dynamic mode)
  bool joint_limit = false;    // a joint was blocked or clamped at a position limit
  double min_velocity_scale = 1.0;      // smallest joint-velocity scale factor over the period
  double following_error = 0.0;         // rad, largest |q_ref − q| over the period (dynamic mode)
  bool force_saturated = false;         // an actuator reached its force limit (dynamic mode)
  double camera_offset_position = 0.0;  // m, free camera vs the arm's camera (camera mode)
  double camera_offset_rotation = 0.0;  // rad, likewise
};

/// Moves the camera for one control period under a constant commanded twist.
class Motion {
 public:
  virtual ~Motion() = default;

  /// Starts from the state in `data` (kinematics current): a free camera takes the arm camera's
  /// pose, a servo takes the current joints as its reference.
  virtual void Reset(const mjModel* model, mjData* data) = 0;

  /// Advances `period` seconds under v_c = (v m/s, ω rad/s, camera frame). `model` is the episode's
  /// model (possibly a copy with edited lights). Leaves the kinematics, lights and the camera
  /// current, ready for rendering. Allocates nothing.
  virtual MotionReport Advance(const mjModel* model, mjData* data, const Vector6d& v_c,
                               double period) = 0;

  /// Re-applies what rendering needs after anything recomputed the kinematics or mj_camlight (the
  /// free camera overwrites cam_xpos/cam_xmat); a no-op for the arm modes.
  virtual void PrepareRender(mjData* data) const { (void)data; }

  /// The world pose of the camera this motion moves (CV convention).
  virtual Eigen::Isometry3d CameraPose(const mjData* data) const = 0;

  /// The mode's spec string.
  virtual const char* name() const = 0;
};

/// Recomputes what rendering and the Jacobian need from qpos: mj_kinematics, mj_comPos,
/// mj_camlight.
void UpdateKinematics(const mjModel* model, mjData* data);

/// The valid `mode` and `servo` strings.
const std::vector<std::string>& MotionModeNames();
const std::vector<std::string>& ServoModeNames();

/// Builds the motion that `options.mode` names for `world` (which must outlive it).
/// @throws InputError naming motion.mode / motion.servo and the valid kinds, or the scene and its
/// actuators or timestep when the dynamic mode cannot run on them.
std::unique_ptr<Motion> MakeMotion(const MotionOptions& options, const world::World& world);

}  // namespace pvsim::control
