// The motion interface (how a commanded camera twist moves the camera), its options and its
// factory.
#pragma once

#include <mujoco/mujoco.h>

#include <memory>
#include <string>
#include <vector>

#include "control/motion_trace.h"
#include "control/twist_to_joints.h"
#include "core/enum_names.h"
#include "core/types.h"
#include "world/world.h"

namespace pvsim::control {

/// What moves the camera: a free-flying camera, the arm's kinematics, or MuJoCo dynamics.
enum class MotionMode { kCamera, kKinematic, kDynamic };
/// What the arm's actuators track in dynamic mode: the integrated joint reference (PD) or the
/// joint velocity (D only).
enum class ServoMode { kPosition, kVelocity };

}  // namespace pvsim::control

/// The modes as specs name them (motion.mode).
template <>
struct pvsim::EnumNames<pvsim::control::MotionMode> {
  static constexpr std::array<const char*, 3> kNames = {"camera", "kinematic", "dynamic"};
};
/// The servos as specs name them (motion.servo).
template <>
struct pvsim::EnumNames<pvsim::control::ServoMode> {
  static constexpr std::array<const char*, 2> kNames = {"position", "velocity"};
};

namespace pvsim::control {

/// The joint servos of the dynamic mode (docs/actuators.md).
struct ServoOptions {
  ServoMode mode = ServoMode::kPosition;  // PD on the integrated reference, or D on q̇_cmd only
  bool gravity_compensation = true;       // qfrc_applied = gravity torques from the model
  bool velocity_feedforward =
      true;  // kv·q̇_cmd in the servo and joint damping·q̇_cmd (friction comp.)
  // M(q)·(q̇_cmd,k − q̇_cmd,k−1)/Δt added to the applied torques: the coupled torque that gives
  // every joint the change of commanded velocity together, which the per-joint servos alone
  // distribute by their own gains (an arm whose joints' inertias are strongly coupled then moves
  // the camera off the commanded direction after a step of the twist)
  bool inertia_feedforward = true;
  bool remap_every_step = true;  // re-map the twist at each physics step (a Cartesian speed servo)
  double max_following_error =
      0.2;  // rad: |q_ref − q| is kept below this (a servo's following limit)
};

/// What the factory builds and how: the mode, the twist mapping, and the servos of the dynamic
/// mode. The motion.* keys bind to these members (motion.dls_damping and
/// motion.manipulability_threshold to the mapping's max_damping and manipulability_threshold,
/// motion.servo and motion.gravity_compensation to the joint servos' mode and
/// gravity_compensation), and the defaults are the ones users run.
struct MotionOptions {
  MotionMode mode = MotionMode::kDynamic;
  // s, physics step of the dynamic mode (≤ 2 ms); the World writes it into its model, so that
  // control.period is a whole number of these steps.
  double timestep = 0.002;
  TwistToJointsOptions mapping;  // the arm modes' twist-to-joints mapping
  ServoOptions joint_servo;      // dynamic mode
  // camera mode
  int arm_follow_iterations =
      2;  // IK iterations per period that move the arm under the free camera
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

  /// The gradient Lᵀe (camera frame) of the task the next twists come from, for the arm modes'
  /// clearance keeping (TwistToJoints::SetErrorGradient); a no-op for the free camera.
  virtual void SetErrorGradient(const Vector6d& gradient) { (void)gradient; }

  /// Re-applies what rendering needs after anything recomputed the kinematics or mj_camlight (the
  /// free camera overwrites cam_xpos/cam_xmat); a no-op for the arm modes.
  virtual void PrepareRender(mjData* data) const { (void)data; }

  /// The world pose of the camera this motion moves (CV convention).
  virtual Eigen::Isometry3d CameraPose(const mjData* data) const = 0;

  /// The mode's spec string.
  virtual const char* name() const = 0;

  /// Records into `trace` (null: nowhere) every state the motion passes through from the next
  /// Reset on: the start, then each physics step (dynamic mode) or each period (the others).
  void SetTrace(MotionTrace* trace) { trace_ = trace; }
  /// Places the free camera at `w_T_cam` for rendering, as PrepareRender places it at its own
  /// pose (a state of its trace); a no-op for the arm modes, whose camera follows the joints.
  virtual void PlaceCameraForRender(mjData* data, const Eigen::Isometry3d& w_T_cam) const {
    (void)data;
    (void)w_T_cam;
  }

 protected:
  // Appends `data`'s state to the trace, if any.
  void Trace(const mjData* data, const Eigen::Isometry3d& w_T_cam = Eigen::Isometry3d::Identity(),
             const Vector6d& twist = Vector6d::Zero()) {
    if (trace_) trace_->Record(data, w_T_cam, twist);
  }

 private:
  MotionTrace* trace_ = nullptr;
};

/// Recomputes what rendering and the Jacobian need from qpos: mj_kinematics, mj_comPos,
/// mj_camlight.
void UpdateKinematics(const mjModel* model, mjData* data);

/// Builds the motion that `options.mode` names for `world` (which must outlive it).
/// @throws InputError (`file`, field motion.manipulability_threshold or motion.dls_damping) for a
/// mapping out of range, or naming the scene and its actuators or timestep when the dynamic mode
/// cannot run on them.
std::unique_ptr<Motion> MakeMotion(const MotionOptions& options, const world::World& world,
                                   const std::string& file = "spec");

}  // namespace pvsim::control
