// Camera twist to joint velocities: world-aligned camera Jacobian, damped least squares, joint
// limits.
#pragma once

#include <mujoco/mujoco.h>

#include <array>

#include "core/types.h"
#include "world/inverse_kinematics.h"
#include "world/world.h"

namespace pvsim::control {

using world::JointVector;
using world::kArmDof;

/// Damping, limit margins and speed fraction of the mapping.
struct TwistToJointsOptions {
  /// Manipulability w = √det(JJᵀ) (m³ for an arm with three position rows) below which ρ is raised.
  double manipulability_threshold = 0.02;
  double min_damping = 0.0;        // ρ far from singularities (m or rad): 0 is the exact inverse
  double max_damping = 0.05;       // ρ reached at w = 0
  double limit_margin = 1e-3;      // rad: a joint this close to a limit may not move towards it
  double near_limit_margin = 0.1;  // rad: reported as near a limit
  double velocity_limit_fraction =
      1.0;  // share of the model's joint-velocity limits that may be used
};

/// What one mapping did.
struct MappingReport {
  double manipulability = 0.0;  // √det(JJᵀ) at the current configuration
  double damping = 0.0;         // ρ used
  double velocity_scale =
      1.0;  // uniform factor applied to q̇ for the joint-velocity limits, in (0, 1]
  double twist_residual = 0.0;  // ‖J·q̇ − v_w‖ before velocity scaling (m/s and rad/s together)
  std::array<bool, kArmDof> at_limit{};    // blocked: within limit_margin and commanded towards it
  std::array<bool, kArmDof> near_limit{};  // within near_limit_margin of a limit
  int blocked_joints = 0;                  // count of at_limit
};

/// Maps a camera twist (camera frame) to arm joint velocities with damped least squares:
///   v_w = [R_w_cam·v; R_w_cam·ω],  q̇ = Jᵀ(JJᵀ + ρ²I)⁻¹ v_w,
/// J = [jacp; jacr] of mj_jac at the optical centre (world-aligned). ρ rises as the manipulability
/// w falls below w₀: ρ = ρ_min + (ρ_max − ρ_min)(1 − w/w₀)² (Nakamura's rule). A joint within
/// `limit_margin` of a position limit that the solution drives further towards it is blocked: its
/// column is removed and the others re-solved ((J_fᵀJ_f + ρ²I) q̇_f = J_fᵀ v_w), so the twist is met
/// as well as the free joints allow (reported in twist_residual and at_limit). Last, q̇ is scaled
/// uniformly into the velocity limits.
class TwistToJoints {
 public:
  /// Keeps a reference to `world` (which must outlive this) and sizes the Jacobian scratch.
  explicit TwistToJoints(const world::World& world, const TwistToJointsOptions& options = {});

  /// Joint velocities (rad/s, arm order) realising v_c = (v m/s, ω rad/s, camera frame) at the
  /// state in `data`, whose kinematics must be current (mj_kinematics, mj_comPos). Allocates
  /// nothing.
  MappingReport Map(const mjModel* model, const mjData* data, const Vector6d& v_c,
                    JointVector& qdot);

  /// The last Jacobian (6×6, world-aligned [jacp; jacr]) computed by Map.
  const Eigen::Matrix<double, 6, kArmDof>& jacobian() const { return J_; }
  const TwistToJointsOptions& options() const { return options_; }

 private:
  const world::World& world_;
  TwistToJointsOptions options_;
  JointVector velocity_limits_;          // rad/s, the usable share of the model's limits
  world::JacobianScratch scratch_;       // 6 x nv, mj_jac output
  Eigen::Matrix<double, 6, kArmDof> J_;  // 6 x 6, camera Jacobian over the arm joints
};

/// Manipulability √det(JJᵀ) of a 6×6 Jacobian (= |det J|).
double Manipulability(const Eigen::Matrix<double, 6, kArmDof>& J);

}  // namespace pvsim::control
