// Damped-least-squares twist mapping with manipulability-raised damping, limit blocking, speed
// scaling, a null-space posture and joint-limit avoidance term for redundant arms, and clearance
// keeping in the null space of the error norm for 6-joint arms.
#include "control/twist_to_joints.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>

#include "core/errors.h"

namespace pvsim::control {
namespace {

using BlockedJoints = std::array<bool, kMaxArmDof>;

// Marks the free joints that `qdot` drives into a limit they are within `margin` of; true when it
// marked any.
template <typename Joints>
bool BlockJointsAtLimits(const Joints& qdot, const JointVector& q, const JointVector& lower,
                         const JointVector& upper, double margin, BlockedJoints& blocked) {
  bool changed = false;
  for (int i = 0; i < q.size(); ++i) {
    if (blocked[i]) continue;
    const bool towards_lower = q[i] <= lower[i] + margin && qdot[i] < 0.0;
    const bool towards_upper = q[i] >= upper[i] - margin && qdot[i] > 0.0;
    if (towards_lower || towards_upper) {
      blocked[i] = true;
      changed = true;
    }
  }
  return changed;
}

// What both solutions of one Map call share: the joints, their limits and the damping.
struct JointProblem {
  const JointVector& q;      // N, rad
  const JointVector& lower;  // N, rad
  const JointVector& upper;  // N, rad
  double limit_margin;       // rad
  double rho2;               // ρ²
};

// N = 6: the task-space form while every joint is free, then the joint-space form over the free
// joints; `qdot` gets the solution. Returns the twist residual ‖J q̇ − v_w‖.
double MapSquare(const ArmJacobian& J_arm, const Vector6d& v_w, const JointProblem& problem,
                 BlockedJoints& blocked, JointVector& qdot) {
  const int n = 6;
  // A square Jacobian, in fixed sizes.
  const Matrix6d J = J_arm;
  // The spec's task-space form while every joint is free.
  Matrix6d A;
  A.noalias() = J * J.transpose();
  A.diagonal().array() += problem.rho2;
  Vector6d qdot_square;
  qdot_square.noalias() = J.transpose() * A.ldlt().solve(v_w);
  for (int pass = 0; pass < n; ++pass) {
    if (!BlockJointsAtLimits(qdot_square, problem.q, problem.lower, problem.upper,
                             problem.limit_margin, blocked))
      break;
    // Joint-space form over the free joints: blocked rows and columns become identity, right
    // side 0.
    Matrix6d B;
    B.noalias() = J.transpose() * J;
    B.diagonal().array() += problem.rho2;
    Vector6d rhs;
    rhs.noalias() = J.transpose() * v_w;
    for (int i = 0; i < n; ++i) {
      if (!blocked[i]) continue;
      B.row(i).setZero();
      B.col(i).setZero();
      B(i, i) = 1.0;
      rhs[i] = 0.0;
    }
    qdot_square = B.ldlt().solve(rhs);
  }
  Vector6d achieved;
  achieved.noalias() = J * qdot_square;
  qdot = qdot_square;
  return (achieved - v_w).norm();
}

// N > 6: the minimum-norm solution over the free joints plus the secondary joint velocity
// `secondary` (posture and limit avoidance) projected into their null space; `J_free` is scratch
// (6 × N). Returns the twist residual.
double MapRedundant(const ArmJacobian& J, const Vector6d& v_w, const JointProblem& problem,
                    const JointVector& secondary, ArmJacobian& J_free, BlockedJoints& blocked,
                    JointVector& qdot) {
  const int n = static_cast<int>(problem.q.size());
  // Each pass blocks at least one more joint, so n + 1 passes suffice.
  for (int pass = 0; pass <= n; ++pass) {
    J_free = J;
    for (int i = 0; i < n; ++i) {
      if (blocked[i]) J_free.col(i).setZero();
    }
    Matrix6d A;
    A.noalias() = J_free * J_free.transpose();
    A.diagonal().array() += problem.rho2;
    const Eigen::LDLT<Matrix6d> solver(A);
    qdot.noalias() = J_free.transpose() * solver.solve(v_w);
    JointVector z = secondary;
    for (int i = 0; i < n; ++i) {
      if (blocked[i]) z[i] = 0.0;
    }
    Vector6d J_z;
    J_z.noalias() = J_free * z;
    qdot += z;
    qdot.noalias() -= J_free.transpose() * solver.solve(J_z);
    if (!BlockJointsAtLimits(qdot, problem.q, problem.lower, problem.upper, problem.limit_margin,
                             blocked))
      break;
  }
  Vector6d achieved;
  achieved.noalias() = J * qdot;
  return (achieved - v_w).norm();
}

// The null-space velocity of an arm with more than 6 joints: the posture term
// posture_gain·(q_rest − q), with q_rest kept out of the activation zones (a start posture near
// a limit must not pull the arm back there), plus Chaumette and Marchand's joint-limit
// avoidance: a joint deeper than limit_zone·(range) into an end of its range is driven back at
// limit_gain·(depth), rad/s.
void NullSpaceVelocity(const JointVector& q, const JointVector& q_rest, const JointVector& lower,
                      const JointVector& upper, const TwistToJointsOptions& options,
                      JointVector& z) {
  for (int i = 0; i < q.size(); ++i) {
    const double width = options.limit_zone * (upper[i] - lower[i]);
    const double low_edge = lower[i] + width;
    const double high_edge = upper[i] - width;
    z[i] = options.posture_gain * (std::clamp(q_rest[i], low_edge, high_edge) - q[i]);
    if (q[i] < low_edge) z[i] += options.limit_gain * (low_edge - q[i]);
    if (q[i] > high_edge) z[i] += options.limit_gain * (high_edge - q[i]);
  }
}

// A camera-frame 6-vector (a twist, or the gradient Lᵀe) in world axes: both halves rotated by R.
Vector6d ToWorld(const Eigen::Matrix3d& R_w_cam, const Vector6d& v_cam) {
  Vector6d v_w;
  v_w.head<3>().noalias() = R_w_cam * v_cam.head<3>();
  v_w.tail<3>().noalias() = R_w_cam * v_cam.tail<3>();
  return v_w;
}

// The large projection operator: keeps the part of `qdot` along J_n (the law's rate of ½‖e‖²),
// fades the rest by (1 − activation), and adds `z` without its J_n component.
Vector6d ProjectOnErrorNorm(const Vector6d& qdot, const Vector6d& J_n, double activation,
                            const Vector6d& z) {
  const double norm2 = J_n.squaredNorm();
  if (norm2 <= 0.0) return qdot;
  const Vector6d along = J_n * (J_n.dot(qdot) / norm2);
  return along + (1.0 - activation) * (qdot - along) + z - J_n * (J_n.dot(z) / norm2);
}

}  // namespace

double Manipulability(const ArmJacobian& J) {
  if (J.cols() == 6) {
    const Matrix6d square = J;
    return std::abs(square.determinant());
  }
  Matrix6d JJt;
  JJt.noalias() = J * J.transpose();
  return std::sqrt(std::max(0.0, JJt.determinant()));
}

TwistToJoints::TwistToJoints(const world::World& world, const TwistToJointsOptions& options)
    : world_(world),
      options_(options),
      q_rest_(world.home()),
      scratch_(6, world.model()->nv),
      J_(ArmJacobian::Zero(6, world.arm_dof())),
      J_free_(ArmJacobian::Zero(6, world.arm_dof())) {
  PVSIM_THROW_UNLESS(options_.manipulability_threshold > 0.0, options_.manipulability_threshold);
  PVSIM_THROW_UNLESS(options_.min_damping >= 0.0 && options_.max_damping >= options_.min_damping,
                     options_.min_damping, options_.max_damping);
  PVSIM_THROW_UNLESS(options_.velocity_limit_fraction > 0.0, options_.velocity_limit_fraction);
  PVSIM_THROW_UNLESS(options_.posture_gain >= 0.0, options_.posture_gain);
  PVSIM_THROW_UNLESS(options_.limit_zone >= 0.0 && options_.limit_zone < 0.5, options_.limit_zone);
  PVSIM_THROW_UNLESS(options_.limit_gain >= 0.0, options_.limit_gain);
  PVSIM_THROW_UNLESS(options_.clearance >= 0.0 && options_.clearance_gain >= 0.0,
                     options_.clearance, options_.clearance_gain);
  velocity_limits_ = options_.velocity_limit_fraction * world.velocity_limits();
  if (options_.clearance > 0.0 && world.arm_dof() == 6) {
    clearance_model_.reset(mj_copyModel(nullptr, world.model()), mj_deleteModel);
    for (int g = 0; g < clearance_model_->ngeom; ++g)
      clearance_model_->geom_margin[g] = options_.clearance;
    clearance_data_.reset(mj_makeData(clearance_model_.get()), mj_deleteData);
    point_jacobian_.resize(6, clearance_model_->nv);
  }
}

double TwistToJoints::ClearanceVelocity(const mjModel* model, const mjData* data, Vector6d& z) {
  const mjModel* m = clearance_model_.get();
  mjData* d = clearance_data_.get();
  // The state's own placement of bodies and geoms (its kinematics are current): only the
  // collision pass runs again, with the margins.
  mju_copy(d->xpos, data->xpos, 3 * m->nbody);
  mju_copy(d->xmat, data->xmat, 9 * m->nbody);
  mju_copy(d->geom_xpos, data->geom_xpos, 3 * m->ngeom);
  mju_copy(d->geom_xmat, data->geom_xmat, 9 * m->ngeom);
  mj_collision(m, d);
  z.setZero();
  double activation = 0.0;
  for (int c = 0; c < d->ncon; ++c) {
    const mjContact& contact = d->contact[c];
    if (contact.dist >= options_.clearance) continue;
    const int body1 = m->geom_bodyid[contact.geom1];
    const int body2 = m->geom_bodyid[contact.geom2];
    const bool moving1 = m->body_weldid[body1] != 0;
    // Only a moving link against a static geom: the arm's own pairs are not obstacles here.
    if (moving1 == (m->body_weldid[body2] != 0)) continue;
    mj_jac(model, data, point_jacobian_.data(), nullptr, contact.pos, moving1 ? body1 : body2);
    // The contact normal points from geom1 to geom2: away from the obstacle when the link is geom2.
    const double sign = moving1 ? -1.0 : 1.0;
    Vector6d away;  // ∂d/∂q over the arm's joints
    for (int i = 0; i < 6; ++i) {
      const int dof = world_.dof_addresses()[i];
      away[i] = sign * (contact.frame[0] * point_jacobian_(0, dof) +
                        contact.frame[1] * point_jacobian_(1, dof) +
                        contact.frame[2] * point_jacobian_(2, dof));
    }
    const double away2 = away.squaredNorm();
    if (away2 < 1e-12) continue;  // a link the joints cannot move off (the base)
    const double depth = options_.clearance - contact.dist;
    z += away * (options_.clearance_gain * depth / away2);
    activation = std::max(activation, std::min(1.0, depth / options_.clearance));
  }
  return activation;
}

void TwistToJoints::SetRestPosture(const JointVector& q_rest) {
  PVSIM_THROW_UNLESS(q_rest.size() == world_.arm_dof(), q_rest.size(), world_.arm_dof());
  q_rest_ = q_rest;
}

MappingReport TwistToJoints::Map(const mjModel* model, const mjData* data, const Vector6d& v_c,
                                 JointVector& qdot) {
  MappingReport report;
  J_ = world::CameraJacobian(world_, model, data, scratch_);
  const Eigen::Isometry3d w_T_cam = world::CvCameraPose(data, world_.camera_id());
  const Eigen::Matrix3d& R_w_cam = w_T_cam.linear();
  const Vector6d v_w = ToWorld(R_w_cam, v_c);

  report.manipulability = Manipulability(J_);
  const double w0 = options_.manipulability_threshold;
  double rho = options_.min_damping;
  if (report.manipulability < w0) {
    const double closeness = 1.0 - report.manipulability / w0;
    rho += (options_.max_damping - options_.min_damping) * closeness * closeness;
  }
  report.damping = rho;
  const double rho2 = rho * rho;

  const int n = world_.arm_dof();
  const JointVector q = world::ArmJointPositions(world_, data);
  const JointVector& lower = world_.lower_limits();
  const JointVector& upper = world_.upper_limits();
  BlockedJoints& blocked = report.at_limit;
  const JointProblem problem{q, lower, upper, options_.limit_margin, rho2};
  if (n == 6) {
    report.twist_residual = MapSquare(J_, v_w, problem, blocked, qdot);
    Vector6d z;
    const double activation =
        clearance_model_ && !error_gradient_.isZero() ? ClearanceVelocity(model, data, z) : 0.0;
    if (activation > 0.0) {
      const Matrix6d J = J_;
      const Vector6d J_n = J.transpose() * ToWorld(R_w_cam, error_gradient_);
      Vector6d kept = ProjectOnErrorNorm(qdot, J_n, activation, z);
      BlockJointsAtLimits(kept, q, lower, upper, options_.limit_margin, blocked);
      for (int i = 0; i < n; ++i) qdot[i] = blocked[i] ? 0.0 : kept[i];
      report.clearance_activation = activation;
    }
  } else {
    JointVector secondary = JointVector::Zero(n);
    NullSpaceVelocity(q, q_rest_, lower, upper, options_, secondary);
    report.twist_residual = MapRedundant(J_, v_w, problem, secondary, J_free_, blocked, qdot);
  }

  double scale = 1.0;
  for (int i = 0; i < n; ++i) {
    const double speed = std::abs(qdot[i]);
    if (speed * scale > velocity_limits_[i]) scale = velocity_limits_[i] / speed;
    report.near_limit[i] = q[i] <= lower[i] + options_.near_limit_margin ||
                           q[i] >= upper[i] - options_.near_limit_margin;
    if (blocked[i]) ++report.blocked_joints;
  }
  qdot *= scale;
  report.velocity_scale = scale;
  return report;
}

}  // namespace pvsim::control
