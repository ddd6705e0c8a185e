// Dynamic motion: servo references, gravity compensation and feed-forward around mj_step1/mj_step2.
#include "control/dynamic_motion.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/errors.h"

namespace pvsim::control {
namespace {

constexpr double kMaxTimestep = 0.002;  // s (docs/method.md#motion-modes)

}  // namespace

DynamicMotion::DynamicMotion(const world::World& world, const TwistToJointsOptions& mapping,
                             const ServoOptions& servo)
    : world_(world),
      mapping_(world, mapping),
      servo_(servo),
      actuators_(world.arm_dof(), -1),
      kp_(JointVector::Zero(world.arm_dof())),
      kv_(JointVector::Zero(world.arm_dof())),
      q_ref_(JointVector::Zero(world.arm_dof())),
      qdot_cmd_(JointVector::Zero(world.arm_dof())),
      fed_qdot_cmd_(JointVector::Zero(world.arm_dof())),
      command_change_(world.model()->nv, 0.0),
      inertia_torque_(world.model()->nv, 0.0) {
  const mjModel* m = world.model();
  const std::string& scene = world.options().scene_path;
  if (m->opt.timestep > kMaxTimestep * (1.0 + 1e-9)) {
    std::ostringstream problem;
    problem << "the dynamic mode needs a physics timestep <= 0.002 s, got " << m->opt.timestep;
    throw InputError(scene, "option.timestep", problem.str());
  }
  PVSIM_THROW_UNLESS(servo_.max_following_error > 0.0, servo_.max_following_error);
  for (int i = 0; i < world.arm_dof(); ++i) {
    const int a = world.actuator_ids()[i];
    const char* joint = mj_id2name(m, mjOBJ_JOINT, world.joint_ids()[i]);
    const std::string joint_name = joint ? joint : "?";
    if (a < 0) throw InputError(scene, "actuator", "joint '" + joint_name + "' has no actuator");
    const mjtNum* gain = m->actuator_gainprm + mjNGAIN * a;
    const mjtNum* bias = m->actuator_biasprm + mjNBIAS * a;
    const bool position_servo = m->actuator_dyntype[a] == mjDYN_NONE &&
                                m->actuator_gaintype[a] == mjGAIN_FIXED &&
                                m->actuator_biastype[a] == mjBIAS_AFFINE && gain[0] > 0.0 &&
                                bias[0] == 0.0 && std::abs(bias[1] + gain[0]) <= 1e-12 * gain[0] &&
                                bias[2] <= 0.0 && m->actuator_gear[6 * a] == 1.0;
    if (!position_servo) {
      throw InputError(scene, "actuator",
                       "the actuator of joint '" + joint_name +
                           "' must be a gear-1 <general> position servo: gainprm = kp, biasprm = "
                           "(0, -kp, -kv), no dynamics");
    }
    actuators_[i] = a;
    kp_[i] = gain[0];
    kv_[i] = -bias[2];
  }
}

void DynamicMotion::Reset(const mjModel* model, mjData* data) {
  for (int i = 0; i < world_.arm_dof(); ++i) {
    q_ref_[i] = data->qpos[world_.qpos_addresses()[i]];
    data->ctrl[actuators_[i]] = q_ref_[i];
    data->qfrc_applied[world_.dof_addresses()[i]] = 0.0;
  }
  qdot_cmd_.setZero();
  fed_qdot_cmd_.setZero();
  mapping_.SetRestPosture(q_ref_);
  UpdateKinematics(model, data);
  Trace(data);
}

JointVector DynamicMotion::GravityTorques(const mjModel* model, const mjData* data) const {
  const Eigen::Map<const Eigen::Vector3d> gravity(model->opt.gravity);
  JointVector torques(world_.arm_dof());
  for (int i = 0; i < world_.arm_dof(); ++i) {
    const int j = world_.joint_ids()[i];
    const int body = model->jnt_bodyid[j];
    const Eigen::Map<const Eigen::Vector3d> axis(data->xaxis + 3 * j);
    const Eigen::Map<const Eigen::Vector3d> anchor(data->xanchor + 3 * j);
    const Eigen::Map<const Eigen::Vector3d> com(data->subtree_com + 3 * body);
    // Gravity's generalised force on a hinge is M_subtree·g·(axis × (com − anchor)); holding needs
    // −it.
    torques[i] = -model->body_subtreemass[body] * axis.dot((com - anchor).cross(gravity));
  }
  return torques;
}

void DynamicMotion::AddInertiaFeedforward(const mjModel* model, const mjData* data, double dt,
                                          JointVector& torques) {
  PVSIM_THROW_UNLESS(static_cast<int>(command_change_.size()) == model->nv, model->nv);
  // data->qM is current: mj_step1 computed it at this step's positions.
  for (int i = 0; i < world_.arm_dof(); ++i) {
    command_change_[world_.dof_addresses()[i]] = (qdot_cmd_[i] - fed_qdot_cmd_[i]) / dt;
  }
  mj_mulM(model, data, inertia_torque_.data(), command_change_.data());
  // A motor gives at most its effort: the whole torque is scaled down until no joint's exceeds
  // it, which keeps the change's direction, and the part not fed yet is fed at the next steps.
  double scale = 1.0;
  for (int i = 0; i < world_.arm_dof(); ++i) {
    const int a = actuators_[i];
    const double torque = std::abs(inertia_torque_[world_.dof_addresses()[i]]);
    const double effort = model->actuator_forcerange[2 * a + 1];
    if (model->actuator_forcelimited[a] && torque > effort) scale = std::min(scale, effort / torque);
  }
  for (int i = 0; i < world_.arm_dof(); ++i) {
    torques[i] += scale * inertia_torque_[world_.dof_addresses()[i]];
    fed_qdot_cmd_[i] += scale * (qdot_cmd_[i] - fed_qdot_cmd_[i]);
  }
}

MotionReport DynamicMotion::Advance(const mjModel* model, mjData* data, const Vector6d& v_c,
                                    double period) {
  return Run(model, data, &v_c, nullptr, period);
}

MotionReport DynamicMotion::AdvanceJoints(const mjModel* model, mjData* data,
                                          const JointVector& qdot_cmd, double period) {
  return Run(model, data, nullptr, &qdot_cmd, period);
}

MotionReport DynamicMotion::Run(const mjModel* model, mjData* data, const Vector6d* v_c,
                                const JointVector* qdot_cmd, double period) {
  PVSIM_THROW_UNLESS(period > 0.0, period);
  const double dt = model->opt.timestep;
  PVSIM_THROW_UNLESS(dt > 0.0 && dt <= kMaxTimestep * (1.0 + 1e-9), dt);
  const double whole_steps = std::max(1.0, std::round(period / dt));
  PVSIM_THROW_UNLESS(whole_steps <= kMaxPhysicsStepsPerPeriod, period, dt);
  const int steps = static_cast<int>(whole_steps);
  MotionReport report;
  report.commanded_qdot = qdot_cmd_;
  if (qdot_cmd) {
    PVSIM_THROW_UNLESS(qdot_cmd->size() == world_.arm_dof(), qdot_cmd->size(), world_.arm_dof());
    qdot_cmd_ = *qdot_cmd;
    report.commanded_qdot = qdot_cmd_;
  }
  for (int step = 0; step < steps; ++step) {
    // Position- and velocity-dependent quantities at the current state (kinematics for J and g(q)).
    mj_step1(model, data);
    if (v_c && (step == 0 || servo_.remap_every_step)) {
      const MappingReport mapping = mapping_.Map(model, data, *v_c, qdot_cmd_);
      if (step == 0) {
        report.mapping = mapping;
        report.commanded_qdot = qdot_cmd_;
      }
      report.min_velocity_scale = std::min(report.min_velocity_scale, mapping.velocity_scale);
      report.joint_limit = report.joint_limit || mapping.blocked_joints > 0;
    }
    JointVector applied = JointVector::Zero(world_.arm_dof());
    if (servo_.gravity_compensation) applied = GravityTorques(model, data);
    if (servo_.inertia_feedforward) AddInertiaFeedforward(model, data, dt, applied);
    for (int i = 0; i < world_.arm_dof(); ++i) {
      const int qadr = world_.qpos_addresses()[i];
      const int dof = world_.dof_addresses()[i];
      const double q = data->qpos[qadr];
      const double qdot = qdot_cmd_[i];
      const double lower = world_.lower_limits()[i];
      const double upper = world_.upper_limits()[i];
      double feedforward = servo_.velocity_feedforward ? kv_[i] / kp_[i] * qdot : 0.0;
      if (servo_.mode == ServoMode::kVelocity) {
        q_ref_[i] = q;
        feedforward = kv_[i] / kp_[i] * qdot;
      } else {
        // q_ref_ is the reference at this step's time: the servo acts on it now, and it is advanced
        // by q̇·Δt for the next step below (at constant velocity q then equals q_ref exactly).
        q_ref_[i] =
            std::clamp(q_ref_[i], q - servo_.max_following_error, q + servo_.max_following_error);
      }
      // At a position limit the servo must not be pushed beyond it by the feed-forward either.
      if ((q_ref_[i] >= upper && feedforward > 0.0) || (q_ref_[i] <= lower && feedforward < 0.0)) {
        feedforward = 0.0;
      }
      data->ctrl[actuators_[i]] = q_ref_[i] + feedforward;
      data->qfrc_applied[dof] =
          applied[i] + (servo_.velocity_feedforward ? model->dof_damping[dof] * qdot : 0.0);
      report.following_error = std::max(report.following_error, std::abs(q_ref_[i] - q));
      if (servo_.mode != ServoMode::kVelocity) {
        const double next = q_ref_[i] + qdot * dt;
        q_ref_[i] = std::clamp(next, lower, upper);
        if (q_ref_[i] != next) report.joint_limit = true;
      }
    }
    mj_step2(model, data);
    Trace(data);
    report.force_saturated = report.force_saturated || ForceSaturated(model, data);
  }
  report.physics_steps = steps;
  report.time = steps * dt;
  // mj_step2 integrated qpos after the last kinematics: bring positions, lights and camera up to
  // date.
  UpdateKinematics(model, data);
  return report;
}

bool DynamicMotion::ForceSaturated(const mjModel* model, const mjData* data) const {
  for (int i = 0; i < world_.arm_dof(); ++i) {
    const int a = actuators_[i];
    if (model->actuator_forcelimited[a] &&
        (data->actuator_force[a] <= model->actuator_forcerange[2 * a] * (1.0 - 1e-9) ||
         data->actuator_force[a] >= model->actuator_forcerange[2 * a + 1] * (1.0 - 1e-9))) {
      return true;
    }
  }
  return false;
}

Eigen::Isometry3d DynamicMotion::CameraPose(const mjData* data) const {
  return world::CvCameraPose(data, world_.camera_id());
}

}  // namespace pvsim::control
