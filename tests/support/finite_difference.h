// Test helper: the camera Jacobian by central finite differences of MuJoCo's kinematics.
#pragma once

#include "core/types.h"
#include "world/world.h"

namespace pvsim::testing {

/// An independent estimate of [jacp; jacr] at q (6 × N for an arm of N joints): column i is
/// (p(q + h·eᵢ) − p(q − h·eᵢ)) / 2h for the camera position and θu(R(q + h·eᵢ)·R(q − h·eᵢ)ᵀ) / 2h
/// for its orientation, world frame. Uses `state`.
inline world::ArmJacobian CameraJacobianByFiniteDifferences(const world::World& world,
                                                            world::WorldState& state,
                                                            const world::JointVector& q, double h) {
  world::ArmJacobian J(6, world.arm_dof());
  for (int i = 0; i < world.arm_dof(); ++i) {
    world::JointVector plus = q, minus = q;
    plus[i] += h;
    minus[i] -= h;
    state.SetJointPositions(world, plus);
    const Eigen::Isometry3d pose_plus = state.CameraPose(world);
    state.SetJointPositions(world, minus);
    const Eigen::Isometry3d pose_minus = state.CameraPose(world);
    J.col(i).head<3>() = (pose_plus.translation() - pose_minus.translation()) / (2.0 * h);
    J.col(i).tail<3>() =
        ThetaUFromRotation(pose_plus.linear() * pose_minus.linear().transpose()) / (2.0 * h);
  }
  return J;
}

}  // namespace pvsim::testing
