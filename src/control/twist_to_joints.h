// Camera twist to joint velocities: world-aligned camera Jacobian, damped least squares, joint
// limits.
#pragma once

#include <mujoco/mujoco.h>

#include <array>
#include <memory>

#include "core/types.h"
#include "world/inverse_kinematics.h"
#include "world/world.h"

namespace pvsim::control {

using world::ArmJacobian;
using world::JointVector;
using world::kMaxArmDof;

/// Damping, limit margins and speed fraction of the mapping.
struct TwistToJointsOptions {
  /// Manipulability w = √det(JJᵀ) (m³ for an arm with three position rows) below which ρ is raised
  /// (motion.manipulability_threshold).
  double manipulability_threshold = 0.01;
  double min_damping = 0.0;        // ρ far from singularities (m or rad): 0 is the exact inverse
  double max_damping = 0.01;       // ρ reached at w = 0 (motion.dls_damping)
  double limit_margin = 1e-3;      // rad: a joint this close to a limit may not move towards it
  double near_limit_margin = 0.1;  // rad: reported as near a limit
  double velocity_limit_fraction =
      1.0;  // share of the model's joint-velocity limits that may be used
  /// k (1/s) of the null-space term of an arm with more than 6 joints: the posture error
  /// q_rest − q decays as e^(−k·t) inside the null space of J, 2 s at the default (50 control
  /// periods of 0.04 s: slow beside the servo, so it never competes with the camera's motion).
  double posture_gain = 0.5;
  /// Joint-limit avoidance of an arm with more than 6 joints (Chaumette & Marchand's activation
  /// zones): a joint deeper than limit_zone·(its range) into an end of its range is driven back
  /// at limit_gain·(depth) (1/s) inside the null space of J, beside the posture term. 0.1 is their
  /// zone; at 5/s a joint leaves it ten times faster than the posture term acts (2 s), and one
  /// control period of 0.04 s moves it back by a fifth of its depth (well inside stability).
  double limit_zone = 0.1;
  double limit_gain = 5.0;
  /// Clearance keeping of a 6-joint arm (motion.clearance, m; 0 turns it off): an arm link nearer
  /// than this to a static geom (a pedestal, a table) is pushed away along the contact normal at
  /// clearance_gain·(clearance − d) (m/s), inside the null space of the error norm's Jacobian, so
  /// that ‖e‖ still falls as the law commands while the link keeps off the obstacle (Marey and
  /// Chaumette's large projection operator). 6 cm is about one link radius of margin.
  double clearance = 0.06;
  /// k (1/s) of the clearance keeping (motion.clearance_gain): a link at half the clearance is
  /// pushed back at 6 cm/s at the defaults, a fifth of the period's reach at 0.25 m/s.
  double clearance_gain = 2.0;
};

/// What one mapping did.
struct MappingReport {
  double manipulability = 0.0;  // √det(JJᵀ) at the current configuration
  double damping = 0.0;         // ρ used
  double velocity_scale =
      1.0;  // uniform factor applied to q̇ for the joint-velocity limits, in (0, 1]
  double twist_residual = 0.0;  // ‖J·q̇ − v_w‖ before velocity scaling (m/s and rad/s together)
  std::array<bool, kMaxArmDof> at_limit{};  // blocked: within limit_margin and commanded towards it
  std::array<bool, kMaxArmDof> near_limit{};  // within near_limit_margin of a limit
  int blocked_joints = 0;                     // count of at_limit
  double clearance_activation = 0.0;  // a of the clearance keeping: 0 none near, 1 in contact
};

/// Maps a camera twist (camera frame) to arm joint velocities with damped least squares:
///   v_w = [R_w_cam·v; R_w_cam·ω],  q̇ = Jᵀ(JJᵀ + ρ²I)⁻¹ v_w,
/// J = [jacp; jacr] of mj_jac at the optical centre (world-aligned), 6 × N for an arm of N joints.
/// ρ rises as the manipulability w falls below w₀: ρ = ρ_min + (ρ_max − ρ_min)(1 − w/w₀)²
/// (Nakamura's rule). A joint within `limit_margin` of a position limit that the solution drives
/// further towards it is blocked: its column is removed and the others re-solved, so the twist is
/// met as well as the free joints allow (reported in twist_residual and at_limit). Last, q̇ is
/// scaled uniformly into the velocity limits.
///
/// N = 6 (square J): the blocked re-solve is the joint-space form (J_fᵀJ_f + ρ²I) q̇_f = J_fᵀ v_w.
/// N > 6 (redundant): J_f is J with the blocked columns zeroed, J_f⁺ = J_fᵀ(J_fJ_fᵀ + ρ²I)⁻¹ (the
/// minimum-norm solution over the free joints), and the null space of J_f pulls the arm towards
/// its rest posture (the posture at the last SetRestPosture, by default home) and out of the ends
/// of its joint ranges (Liégeois's gradient projection with Chaumette and Marchand's activation
/// zones, IEEE T-RA 2001):
///   q̇ = J_f⁺ v_w + (I − J_f⁺J_f) z,  0 on blocked joints,
///   z_i = posture_gain·(clamp(q_rest,i, ℓ_i, u_i) − q_i) + limit_gain·(ℓ_i − q_i)⁺ − limit_gain·(q_i − u_i)⁺,
/// with ℓ_i = lower_i + limit_zone·range_i and u_i = upper_i − limit_zone·range_i: the twist is
/// met as without it.
///
/// N = 6, with the task's error gradient g = Lᵀe given (SetErrorGradient) and clearance > 0: each
/// arm link nearer than `clearance` to a static geom adds the least-norm joint velocity z_c that
/// moves its nearest point away at clearance_gain·(clearance − d) along the contact normal. With
/// J_n = Jᵀ R_w_cam g, the joint-space gradient of ½‖e‖², and a = (clearance − d)/clearance of
/// the nearest link (in [0, 1]), the solution becomes (Marey & Chaumette, IROS 2010)
///   q̇ ← P_n q̇ + (1 − a)(q̇ − P_n q̇) + (I − J_n J_nᵀ/‖J_n‖²) Σ z_c,  P_n = J_n J_nᵀ/‖J_n‖²,
/// so the rate at which ½‖e‖² falls is the law's, the twist's other components fade out as the
/// link nears the obstacle, and the obstacle term uses the five directions left.
class TwistToJoints {
 public:
  /// Keeps a reference to `world` (which must outlive this) and sizes the Jacobian scratch.
  explicit TwistToJoints(const world::World& world, const TwistToJointsOptions& options = {});

  /// The posture the null-space term of a redundant arm pulls towards (rad, arm_dof() values); the
  /// motions set it to the episode's start posture at Reset.
  void SetRestPosture(const JointVector& q_rest);

  /// g = Lᵀe (camera frame): the gradient of ½‖e‖² over the camera twist, of the task the next
  /// twists come from. The clearance keeping of a 6-joint arm acts in the null space of its
  /// joint-space form and stays off while g is zero (the default: a caller's own twists).
  void SetErrorGradient(const Vector6d& gradient) { error_gradient_ = gradient; }

  /// Joint velocities (rad/s, arm order) realising v_c = (v m/s, ω rad/s, camera frame) at the
  /// state in `data`, whose kinematics must be current (mj_kinematics, mj_comPos). Allocates
  /// nothing.
  MappingReport Map(const mjModel* model, const mjData* data, const Vector6d& v_c,
                    JointVector& qdot);

  /// The last Jacobian (6 × N, world-aligned [jacp; jacr]) computed by Map.
  const ArmJacobian& jacobian() const { return J_; }
  /// The posture (rad) the null-space term of a redundant arm pulls towards.
  const JointVector& rest_posture() const { return q_rest_; }
  const TwistToJointsOptions& options() const { return options_; }

 private:
  const world::World& world_;
  TwistToJointsOptions options_;
  JointVector velocity_limits_;     // N, rad/s, the usable share of the model's limits
  JointVector q_rest_;              // N, rad, the null-space term's target (N > 6)
  world::JacobianScratch scratch_;  // 6 x nv, mj_jac output
  ArmJacobian J_;                   // 6 x N, camera Jacobian over the arm joints
  ArmJacobian J_free_;              // 6 x N, J with the blocked joints' columns zeroed (N > 6)
  Vector6d error_gradient_ = Vector6d::Zero();  // g = Lᵀe, camera frame
  // The model with every geom's margin at `clearance`, and its collision scratch (N = 6 only).
  std::shared_ptr<mjModel> clearance_model_;
  std::shared_ptr<mjData> clearance_data_;
  world::JacobianScratch point_jacobian_;  // 3 (of 6) x nv rows, mj_jac of a link's point

  // Σ z_c over the links nearer than `clearance` to a static geom at the state in `data` (whose
  // kinematics are current); returns the activation a in [0, 1] (0: none near).
  double ClearanceVelocity(const mjModel* model, const mjData* data, Vector6d& z);
};

/// Manipulability √det(JJᵀ) of a 6 × N Jacobian (|det J| when N = 6).
double Manipulability(const ArmJacobian& J);

}  // namespace pvsim::control
