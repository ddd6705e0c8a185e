// Step responses of the UR10e joint servos on the real model: the numbers in docs/actuators.md.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "arm_setup.h"
#include "control/dynamic_motion.h"

namespace pvsim::control {
namespace {

struct StepResponse {
  double rise_time = 0.0;      // s, 10 % → 90 %
  double overshoot = 0.0;      // fraction of the step
  double settling_time = 0.0;  // s, last time outside ±2 %
  double peak_torque = 0.0;    // N·m, largest |actuator force|
};

// Steps joint `joint`'s reference by `step` rad at the working pose, every other joint held,
// gravity compensated, and records the response for `duration` s.
StepResponse MeasureStep(const world::World& world, world::WorldState& state, const JointVector& q0,
                         int joint, double step, double duration) {
  const mjModel* m = world.model();
  mjData* d = state.data();
  state.SetJointPositions(world, q0);
  DynamicMotion motion(world, TwistToJointsOptions{}, ServoOptions{});
  motion.Reset(m, d);
  const double dt = m->opt.timestep;
  const int steps = static_cast<int>(std::lround(duration / dt));
  std::vector<double> response(steps + 1, 0.0);
  StepResponse result;
  for (int k = 0; k < steps; ++k) {
    mj_step1(m, d);
    const JointVector gravity = motion.GravityTorques(m, d);
    for (int i = 0; i < world.arm_dof(); ++i) {
      d->ctrl[world.actuator_ids()[i]] = q0[i] + (i == joint ? step : 0.0);
      d->qfrc_applied[world.dof_addresses()[i]] = gravity[i];
    }
    mj_step2(m, d);
    result.peak_torque =
        std::max(result.peak_torque, std::abs(d->actuator_force[world.actuator_ids()[joint]]));
    response[k + 1] = (d->qpos[world.qpos_addresses()[joint]] - q0[joint]) / step;
  }
  double t10 = -1.0, t90 = -1.0, peak = 0.0;
  for (int k = 0; k <= steps; ++k) {
    if (t10 < 0.0 && response[k] >= 0.1) t10 = k * dt;
    if (t90 < 0.0 && response[k] >= 0.9) t90 = k * dt;
    peak = std::max(peak, response[k]);
    if (std::abs(response[k] - 1.0) > 0.02) result.settling_time = (k + 1) * dt;
  }
  result.rise_time = t90 - t10;
  result.overshoot = std::max(0.0, peak - 1.0);
  return result;
}

// Commands a joint-velocity step of `speed` rad/s on joint `joint` (servo with feed-forward) and
// returns the time at which the joint velocity first reaches 90 % of it.
double MeasureVelocityStep(const world::World& world, world::WorldState& state,
                           const JointVector& q0, int joint, double speed) {
  const mjModel* m = world.model();
  state.SetJointPositions(world, q0);
  DynamicMotion motion(world, TwistToJointsOptions{}, ServoOptions{});
  motion.Reset(m, state.data());
  JointVector qdot_cmd = JointVector::Zero(world.arm_dof());
  qdot_cmd[joint] = speed;
  const double dt = m->opt.timestep;
  for (int k = 1; k <= 500; ++k) {
    motion.AdvanceJoints(m, state.data(), qdot_cmd, dt);
    if (state.data()->qvel[world.dof_addresses()[joint]] >= 0.9 * speed) return k * dt;
  }
  return 1.0;
}

TEST(ServoStepTest, ServosAreWellDampedAndFollowVelocityWithinAPeriod) {
  const world::World world(testing::ArmWorldOptions());
  world::WorldState state(world);
  const JointVector q0 = testing::WorkingConfiguration(world, state);
  state.SetJointPositions(world, q0);
  mj_forward(world.model(), state.data());
  std::vector<double> M(world.model()->nv * world.model()->nv);
  mj_fullM(world.model(), M.data(), state.data()->qM);
  DynamicMotion probe(world, TwistToJointsOptions{}, ServoOptions{});

  std::printf("timestep %.4f s, integrator %d (2 = implicit)\n", world.model()->opt.timestep,
              world.model()->opt.integrator);
  std::printf("%-20s %9s %8s %7s %9s %8s %6s %6s | %9s %7s %9s %8s\n", "joint", "kp", "kv", "damp",
              "armature", "I_eff", "f_n", "zeta", "rise(ms)", "over%", "settle(ms)", "peak Nm");
  for (int i = 0; i < world.arm_dof(); ++i) {
    const int dof = world.dof_addresses()[i];
    const double inertia = M[dof * world.model()->nv + dof];  // includes the armature
    const double damping = world.model()->dof_damping[dof];
    const double kp = probe.kp()[i], kv = probe.kv()[i];
    const double omega = std::sqrt(kp / inertia);
    const double zeta = (kv + damping) / (2.0 * std::sqrt(kp * inertia));
    // Small signal: 20 % of the linear range, where kp·step reaches the force limit.
    const double limit = world.model()->actuator_forcerange[2 * world.actuator_ids()[i] + 1];
    const double small_step = 0.2 * limit / kp;
    const StepResponse small = MeasureStep(world, state, q0, i, small_step, 1.0);
    const double velocity_t90 = MeasureVelocityStep(world, state, q0, i, 0.1);
    std::printf("%-20s %9.1f %8.2f %7.3f %9.4f %8.4f %6.2f %6.2f | %9.1f %7.2f %9.1f %8.2f\n",
                mj_id2name(world.model(), mjOBJ_JOINT, world.joint_ids()[i]), kp, kv, damping,
                world.model()->dof_armature[dof], inertia, omega / (2.0 * M_PI), zeta,
                1e3 * small.rise_time, 100.0 * small.overshoot, 1e3 * small.settling_time,
                small.peak_torque);
    std::printf(
        "%-20s linear range ±%.2f mrad; small step %.2f mrad; 0.1 rad/s velocity step (with "
        "feed-forward) reaches 90 %% in %.1f ms\n",
        "", 1e3 * limit / kp, 1e3 * small_step, 1e3 * velocity_t90);
    // A critically damped (or overdamped) second-order servo: no more than a few % overshoot,
    // settled well within a few control periods.
    EXPECT_LT(small.overshoot, 0.05) << i;
    EXPECT_LT(small.settling_time, 0.25) << i;
    EXPECT_GT(small.rise_time, 0.0) << i;
    EXPECT_LT(small.peak_torque, limit) << i << ": a small step must not saturate";
    EXPECT_LT(velocity_t90, 0.04) << i << ": the velocity must follow within a control period";
    // A large step saturates at the URDF effort.
    const StepResponse large = MeasureStep(world, state, q0, i, 0.3, 1.5);
    std::printf(
        "%-20s 0.3 rad step: rise %.1f ms, overshoot %.2f %%, settle %.1f ms, peak %.1f N·m (limit "
        "%.0f)\n",
        "", 1e3 * large.rise_time, 100.0 * large.overshoot, 1e3 * large.settling_time,
        large.peak_torque, limit);
    EXPECT_NEAR(large.peak_torque, limit, 1e-6 * limit) << i;
  }
}

}  // namespace
}  // namespace pvsim::control
