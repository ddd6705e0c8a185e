// Damped-least-squares inverse kinematics of the wrist camera's pose, on MuJoCo Jacobians.
#pragma once

#include <string>

#include "world/world.h"

namespace pvsim::world {

/// Tolerances and limits of the camera-pose IK.
struct IkOptions {
  double position_tolerance = 1e-9;  // m
  double rotation_tolerance = 1e-9;  // rad
  double limit_margin = 0.05;        // rad kept from each joint limit
  int max_iterations = 400;
  int restarts = 8;        // further seeded starts near q_start when the first one fails
  int range_restarts = 48;  // then seeded starts drawn over the joints' ranges
  double damping = 1e-3;  // DLS ρ (m or rad)
};

/// The outcome of one IK solve.
struct IkResult {
  bool converged = false;       // pose reached within tolerance, inside the limits with margin
  bool collision_free = false;  // no penetrating contact at q
  JointVector q;                // world.arm_dof() joint angles, rad
  double position_error = 0.0;  // m
  double rotation_error = 0.0;  // rad
  int iterations = 0;
  std::string problem;  // why it failed, empty on success
};

/// Finds joint angles that put the camera (CV convention) at `w_T_cam`, starting from `q_start`.
/// Uses `state` as scratch and leaves it at the solution (kinematics current).
IkResult SolveCameraPose(const World& world, WorldState& state, const Eigen::Isometry3d& w_T_cam,
                         const JointVector& q_start, const IkOptions& options = {});

/// Finds joint angles that put the camera at `w_T_cam` on the branch of `q_from`: the camera is
/// walked from its pose at `q_from` along the straight path (world::StraightCameraPath) in
/// `intervals` equal steps, each solved from the previous step's joints without restarts. Fails
/// (converged false, `problem` says where) when a step does not converge or a joint moves more than
/// `largest_joint_step` (rad) in one step, which is another branch. Collision is checked at the end
/// only. Uses `state` as scratch and leaves it at the last joints solved.
IkResult SolveCameraPoseAlongPath(const World& world, WorldState& state,
                                  const Eigen::Isometry3d& w_T_cam, const JointVector& q_from,
                                  int intervals, double largest_joint_step,
                                  const IkOptions& options = {});

/// Storage for MuJoCo's full 6 × nv camera Jacobian, kept by the caller so repeated calls allocate
/// nothing.
using JacobianScratch = Eigen::Matrix<double, 6, Eigen::Dynamic, Eigen::RowMajor>;

/// The 6 × N Jacobian [jacp; jacr] of the camera's optical centre, world-aligned, over the arm's
/// N joints. Needs current kinematics in `data` (mj_kinematics and mj_comPos). Allocates nothing
/// once `scratch` has nv columns.
ArmJacobian CameraJacobian(const World& world, const mjModel* model, const mjData* data,
                           JacobianScratch& scratch);

/// Number of penetrating contacts at the current state (runs collision detection on `state`).
int CountPenetrations(const World& world, WorldState& state, std::string* first_pair = nullptr);

}  // namespace pvsim::world
