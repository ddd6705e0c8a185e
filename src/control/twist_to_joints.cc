// Damped-least-squares twist mapping with manipulability-raised damping, limit blocking and speed
// scaling.
#include "control/twist_to_joints.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <cmath>

#include "core/errors.h"

namespace pvsim::control {

double Manipulability(const Eigen::Matrix<double, 6, kArmDof>& J) {
  return std::abs(J.determinant());
}

TwistToJoints::TwistToJoints(const world::World& world, const TwistToJointsOptions& options)
    : world_(world), options_(options), scratch_(6, world.model()->nv) {
  PVSIM_THROW_UNLESS(options_.manipulability_threshold > 0.0, options_.manipulability_threshold);
  PVSIM_THROW_UNLESS(options_.min_damping >= 0.0 && options_.max_damping >= options_.min_damping,
                     options_.min_damping, options_.max_damping);
  PVSIM_THROW_UNLESS(options_.velocity_limit_fraction > 0.0, options_.velocity_limit_fraction);
  velocity_limits_ = options_.velocity_limit_fraction * world.velocity_limits();
  J_.setZero();
}

MappingReport TwistToJoints::Map(const mjModel* model, const mjData* data, const Vector6d& v_c,
                                 JointVector& qdot) {
  MappingReport report;
  J_ = world::CameraJacobian(world_, model, data, scratch_);
  const Eigen::Isometry3d w_T_cam = world::CvCameraPose(data, world_.camera_id());
  const Eigen::Matrix3d& R_w_cam = w_T_cam.linear();
  Vector6d v_w;
  v_w.head<3>().noalias() = R_w_cam * v_c.head<3>();
  v_w.tail<3>().noalias() = R_w_cam * v_c.tail<3>();

  report.manipulability = Manipulability(J_);
  const double w0 = options_.manipulability_threshold;
  double rho = options_.min_damping;
  if (report.manipulability < w0) {
    const double closeness = 1.0 - report.manipulability / w0;
    rho += (options_.max_damping - options_.min_damping) * closeness * closeness;
  }
  report.damping = rho;
  const double rho2 = rho * rho;

  JointVector q;
  for (int i = 0; i < kArmDof; ++i) q[i] = data->qpos[world_.qpos_addresses()[i]];
  const JointVector& lower = world_.lower_limits();
  const JointVector& upper = world_.upper_limits();

  // The spec's task-space form while every joint is free.
  Matrix6d A;
  A.noalias() = J_ * J_.transpose();
  A.diagonal().array() += rho2;
  qdot.noalias() = J_.transpose() * A.ldlt().solve(v_w);

  std::array<bool, kArmDof>& blocked = report.at_limit;
  for (int pass = 0; pass < kArmDof; ++pass) {
    bool changed = false;
    for (int i = 0; i < kArmDof; ++i) {
      if (blocked[i]) continue;
      const bool towards_lower = q[i] <= lower[i] + options_.limit_margin && qdot[i] < 0.0;
      const bool towards_upper = q[i] >= upper[i] - options_.limit_margin && qdot[i] > 0.0;
      if (towards_lower || towards_upper) {
        blocked[i] = true;
        changed = true;
      }
    }
    if (!changed) break;
    // Joint-space form over the free joints: blocked rows and columns become identity, right side
    // 0.
    Matrix6d B;
    B.noalias() = J_.transpose() * J_;
    B.diagonal().array() += rho2;
    JointVector rhs;
    rhs.noalias() = J_.transpose() * v_w;
    for (int i = 0; i < kArmDof; ++i) {
      if (!blocked[i]) continue;
      B.row(i).setZero();
      B.col(i).setZero();
      B(i, i) = 1.0;
      rhs[i] = 0.0;
    }
    qdot = B.ldlt().solve(rhs);
  }

  Vector6d achieved;
  achieved.noalias() = J_ * qdot;
  report.twist_residual = (achieved - v_w).norm();

  double scale = 1.0;
  for (int i = 0; i < kArmDof; ++i) {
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
