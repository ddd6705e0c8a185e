// Dynamic motion: MuJoCo physics with force-limited joint servos tracking the commanded joint
// velocities.
#pragma once

#include <vector>

#include "control/motion.h"

namespace pvsim::control {

/// The most physics steps one control period may take (control.period / motion.timestep): far above
/// any realistic spec (the default is 0.04 s / 2 ms = 20; 1 s at 0.1 ms is 10 000), and small
/// enough that one iteration stays within seconds and the count within an int.
inline constexpr int kMaxPhysicsStepsPerPeriod = 10000;

/// Steps MuJoCo at the model's timestep (≤ 2 ms) for one control period. Each arm joint's actuator
/// is a
/// `<general>` position servo, force = kp·ctrl − kp·q − kv·q̇, clamped to its force range (the URDF
/// effort). Per physics step, after mj_step1 (kinematics at the current state):
///   q̇_cmd  = TwistToJoints(v_c) (every step, or once per period),
///   q_ref  ← clamp(q_ref + q̇_cmd·Δt, limits, q ± max_following_error),
///   ctrl   = q_ref + (kv/kp)·q̇_cmd        (position servo; the second term is the feed-forward),
///   ctrl   = q + (kv/kp)·q̇_cmd            (velocity servo),
///   qfrc_applied = g(q) + damping·q̇_cmd   (gravity compensation, friction feed-forward)
///                  + s·M(q)·(q̇_cmd − q̇_fed)/Δt, q̇_fed += s·(q̇_cmd − q̇_fed)   (inertia
///                  feed-forward; s ≤ 1 keeps every joint's part within its effort),
/// then mj_step2. With the feed-forward the servo has no steady-state lag at constant velocity;
/// without it the lag is (kv + damping)·q̇/kp.
class DynamicMotion : public Motion {
 public:
  /// @throws InputError (scene file, field `actuator` or `option.timestep`) when an arm joint lacks
  /// a gear-1 `<general>` position servo or the timestep exceeds 2 ms.
  DynamicMotion(const world::World& world, const TwistToJointsOptions& mapping,
                const ServoOptions& servo);

  void Reset(const mjModel* model, mjData* data) override;
  MotionReport Advance(const mjModel* model, mjData* data, const Vector6d& v_c,
                       double period) override;
  Eigen::Isometry3d CameraPose(const mjData* data) const override;
  void SetErrorGradient(const Vector6d& gradient) override {
    mapping_.SetErrorGradient(gradient);
  }
  const char* name() const override { return "dynamic"; }

  /// Advances `period` s commanding the joint velocities `qdot_cmd` (rad/s) directly, bypassing the
  /// twist mapping (tests, joint-space moves).
  MotionReport AdvanceJoints(const mjModel* model, mjData* data, const JointVector& qdot_cmd,
                             double period);

  /// Gravity torques of the arm joints at the kinematics in `data` (N·m): the generalised force
  /// that holds the arm still, −Σ_subtree m·(axis × (com − anchor))·g.
  JointVector GravityTorques(const mjModel* model, const mjData* data) const;

  /// The servo's joint reference q_ref (rad).
  const JointVector& reference() const { return q_ref_; }
  /// Position gains kp (N·m/rad) and velocity gains kv (N·m·s/rad) read from the actuators.
  const JointVector& kp() const { return kp_; }
  const JointVector& kv() const { return kv_; }

 private:
  MotionReport Run(const mjModel* model, mjData* data, const Vector6d* v_c,
                   const JointVector* qdot_cmd, double period);
  /// Adds M(q)·(q̇_cmd − q̇_fed)/Δt to `torques` (the arm joints' applied torques), scaled down
  /// so that no joint's part exceeds its effort, and advances q̇_fed by the part fed.
  void AddInertiaFeedforward(const mjModel* model, const mjData* data, double dt,
                             JointVector& torques);
  /// Whether an arm joint's actuator is at its force limit after the step.
  bool ForceSaturated(const mjModel* model, const mjData* data) const;

  const world::World& world_;
  TwistToJoints mapping_;
  ServoOptions servo_;
  std::vector<int> actuators_;  // N, the servo of each arm joint
  JointVector kp_;              // N, N·m/rad
  JointVector kv_;              // N, N·m·s/rad
  JointVector q_ref_;           // N, rad, integrated reference
  JointVector qdot_cmd_;        // N, rad/s, the current command
  JointVector fed_qdot_cmd_;            // N, rad/s, the command the inertia feed-forward has fed
  std::vector<mjtNum> command_change_;  // nv, (q̇_cmd − fed)/Δt on the arm's dofs, else 0
  std::vector<mjtNum> inertia_torque_;  // nv, M(q)·command_change_
};

}  // namespace pvsim::control
