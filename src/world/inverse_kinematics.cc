// Camera-pose IK: Gauss–Newton steps with damped least squares, joint clamping and seeded restarts.
#include "world/inverse_kinematics.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>
#include <string>

#include "core/errors.h"
#include "world/camera_poses.h"

namespace pvsim::world {
namespace {

Vector6d PoseError(const Eigen::Isometry3d& current, const Eigen::Isometry3d& desired) {
  Vector6d error;
  error.head<3>() = desired.translation() - current.translation();
  error.tail<3>() = ThetaUFromRotation(desired.linear() * current.linear().transpose());
  return error;
}

// The damped least-squares step Jᵀ(JJᵀ + ρ²I)⁻¹·error (the minimum-norm one of a redundant arm); a
// square J in fixed sizes.
JointVector DampedStep(const ArmJacobian& J, const Vector6d& error, double rho) {
  if (J.cols() == 6) {
    const Matrix6d square = J;
    const Matrix6d JJt = square * square.transpose() + rho * rho * Matrix6d::Identity();
    const Vector6d step = square.transpose() * JJt.ldlt().solve(error);
    return step;
  }
  const Matrix6d JJt = J * J.transpose() + rho * rho * Matrix6d::Identity();
  return J.transpose() * JJt.ldlt().solve(error);
}

IkResult SolveFrom(const World& world, WorldState& state, const Eigen::Isometry3d& w_T_cam,
                   const JointVector& q_start, const IkOptions& options, JacobianScratch& scratch) {
  const JointVector lower = world.lower_limits().array() + options.limit_margin;
  const JointVector upper = world.upper_limits().array() - options.limit_margin;
  IkResult result;
  JointVector q = q_start.cwiseMax(lower).cwiseMin(upper);
  for (result.iterations = 0; result.iterations < options.max_iterations; ++result.iterations) {
    state.SetJointPositions(world, q);
    const Vector6d error = PoseError(state.CameraPose(world), w_T_cam);
    result.position_error = error.head<3>().norm();
    result.rotation_error = error.tail<3>().norm();
    if (result.position_error <= options.position_tolerance &&
        result.rotation_error <= options.rotation_tolerance) {
      result.converged = true;
      break;
    }
    const ArmJacobian J = CameraJacobian(world, world.model(), state.data(), scratch);
    // Damping only far from the solution keeps the final iterations quadratic.
    const double rho = error.norm() > 1e-4 ? options.damping : 0.0;
    JointVector step = DampedStep(J, error, rho);
    const double largest = step.cwiseAbs().maxCoeff();
    if (largest > 0.3) step *= 0.3 / largest;
    q = (q + step).cwiseMax(lower).cwiseMin(upper);
  }
  result.q = q;
  if (!result.converged) {
    std::ostringstream problem;
    problem << "camera pose not reached: " << result.position_error * 1e3 << " mm, "
            << result.rotation_error * 180.0 / M_PI << " deg left after " << result.iterations
            << " iterations";
    result.problem = problem.str();
  }
  return result;
}

}  // namespace

ArmJacobian CameraJacobian(const World& world, const mjModel* model, const mjData* data,
                           JacobianScratch& scratch) {
  // MuJoCo writes jacp and jacr as 3 × nv row-major blocks, i.e. one 6 × nv row-major matrix.
  if (scratch.cols() != model->nv) scratch.resize(6, model->nv);
  mj_jac(model, data, scratch.data(), scratch.data() + 3 * model->nv,
         data->cam_xpos + 3 * world.camera_id(), world.camera_body_id());
  ArmJacobian J(6, world.arm_dof());
  for (int i = 0; i < world.arm_dof(); ++i) J.col(i) = scratch.col(world.dof_addresses()[i]);
  return J;
}

int CountPenetrations(const World& world, WorldState& state, std::string* first_pair) {
  mjData* d = state.data();
  mj_fwdPosition(world.collision_check_model(), d);
  int count = 0;
  for (int i = 0; i < d->ncon; ++i) {
    const mjContact& contact = d->contact[i];
    if (contact.dist >= 0.0) continue;
    if (count == 0 && first_pair) {
      const char* a = mj_id2name(world.model(), mjOBJ_GEOM, contact.geom1);
      const char* b = mj_id2name(world.model(), mjOBJ_GEOM, contact.geom2);
      *first_pair = std::string(a ? a : "?") + " / " + (b ? b : "?");
    }
    ++count;
  }
  return count;
}

IkResult SolveCameraPose(const World& world, WorldState& state, const Eigen::Isometry3d& w_T_cam,
                         const JointVector& q_start, const IkOptions& options) {
  JacobianScratch scratch;
  // A solve is good when it converged without collision; the restarts go on until one is.
  const auto checked = [&](IkResult result) {
    if (result.converged) {
      state.SetJointPositions(world, result.q);
      result.collision_free = CountPenetrations(world, state) == 0;
    }
    return result;
  };
  const auto good = [](const IkResult& result) {
    return result.converged && result.collision_free;
  };
  IkResult best = checked(SolveFrom(world, state, w_T_cam, q_start, options, scratch));
  std::mt19937 rng(12345);
  std::normal_distribution<double> perturbation(0.0, 0.4);
  const auto keep_better = [&](const IkResult& solved) {
    const IkResult candidate = checked(solved);
    const bool closer = candidate.position_error + candidate.rotation_error <
                        best.position_error + best.rotation_error;
    if (good(candidate) || (candidate.converged && !best.converged) ||
        (!best.converged && closer)) {
      best = candidate;
    }
  };
  for (int attempt = 0; attempt < options.restarts && !good(best); ++attempt) {
    JointVector start = q_start;
    for (int i = 0; i < world.arm_dof(); ++i) start[i] += perturbation(rng);
    keep_better(SolveFrom(world, state, w_T_cam, start, options, scratch));
  }
  // Far from q_start (another arm's posture that merely has as many joints, a tool frame turned
  // another way): starts drawn over the arm's own range, continuous joints within ±π.
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int attempt = 0; attempt < options.range_restarts && !good(best); ++attempt) {
    JointVector start(world.arm_dof());
    for (int i = 0; i < world.arm_dof(); ++i) {
      const double low = std::max(world.lower_limits()[i], -M_PI);
      const double high = std::min(world.upper_limits()[i], M_PI);
      start[i] = low + (high - low) * unit(rng);
    }
    keep_better(SolveFrom(world, state, w_T_cam, start, options, scratch));
  }
  state.SetJointPositions(world, best.q);
  std::string pair;
  best.collision_free = CountPenetrations(world, state, &pair) == 0;
  if (best.converged && !best.collision_free) best.problem = "collision at the solution: " + pair;
  state.SetJointPositions(world, best.q);
  return best;
}

IkResult SolveCameraPoseAlongPath(const World& world, WorldState& state,
                                  const Eigen::Isometry3d& w_T_cam, const JointVector& q_from,
                                  int intervals, double largest_joint_step,
                                  const IkOptions& options) {
  PVSIM_THROW_UNLESS(intervals >= 1 && largest_joint_step > 0.0, intervals, largest_joint_step);
  JacobianScratch scratch;
  state.SetJointPositions(world, q_from);
  const StraightCameraPath path(state.CameraPose(world), w_T_cam);
  IkResult result;
  result.q = q_from;
  for (int k = 1; k <= intervals; ++k) {
    const double s = static_cast<double>(k) / intervals;
    IkResult step = SolveFrom(world, state, path.At(s), result.q, options, scratch);
    const double jump = (step.q - result.q).cwiseAbs().maxCoeff();
    if (!step.converged || jump > largest_joint_step) {
      std::ostringstream problem;
      problem << "lost at " << 100.0 * s << " % of the way: ";
      if (step.converged) {
        problem << "a joint moves " << jump << " rad in one step (another branch)";
      } else {
        problem << step.problem;
      }
      step.converged = false;
      step.problem = problem.str();
      return step;
    }
    step.iterations += result.iterations;
    result = step;
  }
  std::string pair;
  result.collision_free = CountPenetrations(world, state, &pair) == 0;
  if (!result.collision_free) result.problem = "collision at the end: " + pair;
  state.SetJointPositions(world, result.q);
  return result;
}

}  // namespace pvsim::world
