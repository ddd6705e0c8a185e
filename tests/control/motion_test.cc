// The three motion modes on the UR10e scene: free camera, kinematic arm, and servoed MuJoCo
// dynamics.
#include "control/motion.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <random>

#include "arm_setup.h"
#include "control/camera_motion.h"
#include "control/dynamic_motion.h"
#include "control/kinematic_motion.h"
#include "core/errors.h"
#include "support/redundant_arm.h"

namespace pvsim::control {
namespace {

constexpr double kPeriod = 0.04;  // s

class MotionTest : public ::testing::Test {
 protected:
  MotionTest() : world_(testing::ArmWorldOptions()), state_(world_) {
    working_ = testing::WorkingConfiguration(world_, state_);
    state_.SetJointPositions(world_, working_);
  }

  std::unique_ptr<DynamicMotion> MakeDynamic(const ServoOptions& servo = {}) {
    auto motion = std::make_unique<DynamicMotion>(world_, TwistToJointsOptions{}, servo);
    motion->Reset(world_.model(), state_.data());
    return motion;
  }

  world::World world_;
  world::WorldState state_;
  JointVector working_;
};

// DynamicMotion relies on mj_step1 + mj_step2 integrating as mj_step does (implicit integrator
// included).
TEST_F(MotionTest, SplitStepEqualsMjStep) {
  const mjModel* m = world_.model();
  world::WorldState other(world_);
  other.SetJointPositions(world_, working_);
  for (int i = 0; i < world_.arm_dof(); ++i) {
    state_.data()->ctrl[world_.actuator_ids()[i]] = working_[i] + 0.05;
    other.data()->ctrl[world_.actuator_ids()[i]] = working_[i] + 0.05;
  }
  for (int step = 0; step < 50; ++step) {
    mj_step(m, state_.data());
    mj_step1(m, other.data());
    mj_step2(m, other.data());
  }
  EXPECT_EQ(m->opt.integrator, mjINT_IMPLICIT);
  for (int i = 0; i < m->nq; ++i) EXPECT_EQ(state_.data()->qpos[i], other.data()->qpos[i]) << i;
  for (int i = 0; i < m->nv; ++i) EXPECT_EQ(state_.data()->qvel[i], other.data()->qvel[i]) << i;
}

TEST_F(MotionTest, GravityTorquesEqualMuJoCoBiasAtRest) {
  auto motion = MakeDynamic();
  std::mt19937 rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    state_.SetJointPositions(world_, testing::RandomConfiguration(world_, rng));
    mj_forward(world_.model(), state_.data());  // qvel = 0: qfrc_bias is gravity only
    const JointVector gravity = motion->GravityTorques(world_.model(), state_.data());
    for (int i = 0; i < world_.arm_dof(); ++i) {
      EXPECT_NEAR(gravity[i], state_.data()->qfrc_bias[world_.dof_addresses()[i]], 1e-9)
          << trial << " " << i;
    }
  }
}

TEST_F(MotionTest, DynamicArmHoldsStillWithGravityCompensationAndSagsWithout) {
  auto motion = MakeDynamic();
  for (int k = 0; k < 25; ++k)
    motion->Advance(world_.model(), state_.data(), Vector6d::Zero(), kPeriod);
  const double drift = (state_.JointPositions(world_) - working_).cwiseAbs().maxCoeff();
  EXPECT_LT(drift, 1e-6);

  state_.SetJointPositions(world_, working_);
  ServoOptions no_gravity;
  no_gravity.gravity_compensation = false;
  auto sagging = MakeDynamic(no_gravity);
  for (int k = 0; k < 25; ++k)
    sagging->Advance(world_.model(), state_.data(), Vector6d::Zero(), kPeriod);
  const double sag = (state_.JointPositions(world_) - working_).cwiseAbs().maxCoeff();
  RecordProperty("hold_drift_rad", testing::Format(drift));
  RecordProperty("sag_without_gravity_compensation_rad", testing::Format(sag));
  EXPECT_GT(sag, 1e-4);
}

// A constant commanded joint velocity: the servo reaches it and, with the feed-forward, has no lag.
TEST_F(MotionTest, DynamicServoTracksConstantJointVelocity) {
  JointVector qdot_cmd(6);
  qdot_cmd << 0.1, -0.1, 0.15, 0.2, -0.2, 0.3;
  struct Variant {
    const char* name;
    bool feedforward;
    bool velocity_servo;
  };
  for (const Variant& variant :
       {Variant{"position+ff", true, false}, Variant{"position", false, false},
        Variant{"velocity", true, true}}) {
    state_.SetJointPositions(world_, working_);
    ServoOptions servo;
    servo.velocity_feedforward = variant.feedforward;
    servo.mode = variant.velocity_servo ? ServoMode::kVelocity : ServoMode::kPosition;
    auto motion = MakeDynamic(servo);
    MotionReport report;
    for (int k = 0; k < 25; ++k)
      report = motion->AdvanceJoints(world_.model(), state_.data(), qdot_cmd, kPeriod);
    EXPECT_EQ(report.physics_steps, 20);
    EXPECT_FALSE(report.force_saturated) << variant.name;
    const JointVector velocity_error = state_.JointVelocities(world_) - qdot_cmd;
    const JointVector lag = motion->reference() - state_.JointPositions(world_);
    RecordProperty(std::string(variant.name) + "_velocity_error_rad_s",
                   testing::Format(velocity_error.cwiseAbs().maxCoeff()));
    RecordProperty(std::string(variant.name) + "_position_lag_rad",
                   testing::Format(lag.cwiseAbs().maxCoeff()));
    std::cout << variant.name << ": |q̇ − q̇_cmd| max " << velocity_error.cwiseAbs().maxCoeff()
              << " rad/s, q_ref − q " << lag.transpose() << " rad\n";
    EXPECT_LT(velocity_error.cwiseAbs().maxCoeff(), variant.velocity_servo ? 1e-3 : 1e-5)
        << variant.name;
    if (variant.velocity_servo) continue;
    if (variant.feedforward) {
      EXPECT_LT(lag.cwiseAbs().maxCoeff(), 2e-5) << variant.name;
    } else {
      // Without feed-forward the servo lags by (kv + damping)·q̇/kp, up to Coriolis and the inertia.
      for (int i = 0; i < world_.arm_dof(); ++i) {
        const double damping = world_.model()->dof_damping[world_.dof_addresses()[i]];
        const double predicted = (motion->kv()[i] + damping) * qdot_cmd[i] / motion->kp()[i];
        EXPECT_NEAR(lag[i], predicted, 0.1 * std::abs(predicted) + 1e-4) << i;
      }
    }
  }
}

// A commanded twist moves the physical camera along it, close to the ideal ExpMap motion.
TEST_F(MotionTest, DynamicTwistMovesCameraInCommandedDirection) {
  for (int axis = 0; axis < 6; ++axis) {
    state_.SetJointPositions(world_, working_);
    auto motion = MakeDynamic();
    Vector6d v_c = Vector6d::Zero();
    v_c[axis] = axis < 3 ? 0.05 : 0.2;
    const Eigen::Isometry3d start = state_.CameraPose(world_);
    const int periods = 10;
    for (int k = 0; k < periods; ++k) motion->Advance(world_.model(), state_.data(), v_c, kPeriod);
    const Eigen::Isometry3d moved = start.inverse() * state_.CameraPose(world_);
    const Eigen::Isometry3d ideal = ExpMap(v_c, periods * kPeriod);
    Vector6d displacement;
    displacement << moved.translation(), ThetaUFromRotation(moved.linear());
    Vector6d expected;
    expected << ideal.translation(), ThetaUFromRotation(ideal.linear());
    const double relative = (displacement - expected).norm() / expected.norm();
    std::cout << "axis " << axis << ": relative deviation from ExpMap " << relative << "\n";
    RecordProperty("twist_axis_" + std::to_string(axis) + "_relative_deviation",
                   testing::Format(relative));
    EXPECT_GT(displacement.dot(expected), 0.95 * expected.squaredNorm()) << axis;
    EXPECT_LT(relative, 5e-3) << axis;
  }
}

/// The camera's motion over one period after the commanded twist steps from `before` (held for
/// long enough to settle) to `after`, as the relative deviation of its displacement from the ideal
/// ExpMap(after, period), on `world` at its working posture.
double DeviationAfterTwistStep(const world::World& world, const ServoOptions& servo,
                               const Vector6d& before, const Vector6d& after) {
  world::WorldState state(world);
  state.SetJointPositions(world, testing::WorkingConfiguration(world, state));
  DynamicMotion motion(world, TwistToJointsOptions{}, servo);
  motion.Reset(world.model(), state.data());
  for (int k = 0; k < 10; ++k) motion.Advance(world.model(), state.data(), before, kPeriod);
  const Eigen::Isometry3d start = state.CameraPose(world);
  motion.Advance(world.model(), state.data(), after, kPeriod);
  const Eigen::Isometry3d moved = start.inverse() * state.CameraPose(world);
  const Eigen::Isometry3d ideal = ExpMap(after, kPeriod);
  Vector6d displacement;
  displacement << moved.translation(), ThetaUFromRotation(moved.linear());
  Vector6d expected;
  expected << ideal.translation(), ThetaUFromRotation(ideal.linear());
  return (displacement - expected).norm() / expected.norm();
}

// The commanded twist jumps 35 times (as at the law's switch of mu): with the inertia feed-forward
// the camera moves along the new twist from the first period on, on the UR10e and on a 7-joint arm
// whose joints are strongly coupled; without it the per-joint servos spread the change unevenly.
TEST(DynamicMotionStepTest, TwistStepMovesCameraAlongTheNewTwist) {
  Vector6d after;
  after << -0.05, 0.03, 0.0, 0.04, 0.06, 0.0015;
  const Vector6d before = after / 35.0;
  const world::World ur10e(testing::ArmWorldOptions());
  const pvsim::testing::PandaLikeArm panda;
  const world::World seven(panda.In(testing::ArmWorldOptions()));
  for (const world::World* world : {&ur10e, &seven}) {
    for (const bool feedforward : {true, false}) {
      ServoOptions servo;
      servo.inertia_feedforward = feedforward;
      const double deviation = DeviationAfterTwistStep(*world, servo, before, after);
      std::cout << world->arm_dof() << " joints, inertia feed-forward " << feedforward
                << ": relative deviation from ExpMap " << deviation << "\n";
      RecordProperty(std::to_string(world->arm_dof()) + "_joints_" +
                         (feedforward ? "feedforward" : "servos_only") + "_relative_deviation",
                     testing::Format(deviation));
      if (feedforward) {
        EXPECT_LT(deviation, 0.01) << world->arm_dof() << " joints";
      } else {
        // The step is one the servos alone do not follow: the check above can fail.
        EXPECT_GT(deviation, 0.05) << world->arm_dof() << " joints";
      }
    }
  }
}

// A joint-speed step larger than the efforts can give in one physics step: the feed-forward's
// torque stays within every joint's effort, reaches it on one joint (scaled, not cut off), and the
// rest of the step is fed at the next physics steps, so the arm reaches the new speed.
TEST_F(MotionTest, InertiaFeedforwardStaysWithinTheEffortsAndFeedsTheRest) {
  auto motion = MakeDynamic();
  const mjModel* m = world_.model();
  JointVector qdot_cmd(6);
  qdot_cmd << 1.0, -1.0, 1.5, 2.0, -2.0, 2.5;
  motion->AdvanceJoints(m, state_.data(), qdot_cmd, m->opt.timestep);
  // qfrc_applied holds the last step's g(q) + damping·q̇_cmd + the feed-forward, g(q) at the
  // positions before that step.
  double largest_fraction = 0.0;
  for (int i = 0; i < world_.arm_dof(); ++i) {
    const int dof = world_.dof_addresses()[i];
    const int a = world_.actuator_ids()[i];
    ASSERT_TRUE(m->actuator_forcelimited[a]);
    world::WorldState before(world_);
    before.SetJointPositions(world_, working_);
    const double gravity = motion->GravityTorques(m, before.data())[i];
    const double feedforward =
        state_.data()->qfrc_applied[dof] - gravity - m->dof_damping[dof] * qdot_cmd[i];
    largest_fraction =
        std::max(largest_fraction, std::abs(feedforward) / m->actuator_forcerange[2 * a + 1]);
  }
  EXPECT_LE(largest_fraction, 1.0 + 1e-9);
  EXPECT_GT(largest_fraction, 1.0 - 1e-9);
  for (int k = 0; k < 5; ++k) motion->AdvanceJoints(m, state_.data(), qdot_cmd, kPeriod);
  const JointVector velocity_error = state_.JointVelocities(world_) - qdot_cmd;
  EXPECT_LT(velocity_error.cwiseAbs().maxCoeff(), 1e-3 * qdot_cmd.cwiseAbs().maxCoeff());
}

TEST_F(MotionTest, CameraModeIntegratesExpMapAndPlacesTheRenderCamera) {
  CameraMotion motion(world_, TwistToJointsOptions{}, 2);
  motion.Reset(world_.model(), state_.data());
  Eigen::Isometry3d expected = state_.CameraPose(world_);
  Vector6d v_c;
  v_c << 0.02, -0.01, 0.05, 0.1, -0.2, 0.3;
  MotionReport report;
  for (int k = 0; k < 10; ++k) {
    report = motion.Advance(world_.model(), state_.data(), v_c, kPeriod);
    expected = expected * ExpMap(v_c, kPeriod);
  }
  const Eigen::Isometry3d free_pose = motion.CameraPose(state_.data());
  EXPECT_LT((free_pose.matrix() - expected.matrix()).norm(), 1e-12);
  // The render camera is at the free pose (cam_xpos / cam_xmat), whatever the arm did.
  EXPECT_LT((state_.CameraPose(world_).matrix() - expected.matrix()).norm(), 1e-12);
  // The arm followed closely, and the gap is what the report says.
  EXPECT_LT(report.camera_offset_position, 1e-4);
  EXPECT_LT(report.camera_offset_rotation, 1e-4);
  world::WorldState arm(world_);
  arm.SetJointPositions(world_, state_.JointPositions(world_));
  const Eigen::Isometry3d arm_pose = arm.CameraPose(world_);
  EXPECT_NEAR((arm_pose.translation() - expected.translation()).norm(),
              report.camera_offset_position, 1e-12);
  EXPECT_LT(report.camera_offset_position + report.camera_offset_rotation, 1e-6);
  // After something recomputes the cameras (e.g. a light edit's mj_camlight), PrepareRender
  // restores it.
  mj_camlight(world_.model(), state_.data());
  motion.PrepareRender(state_.data());
  EXPECT_LT((state_.CameraPose(world_).matrix() - expected.matrix()).norm(), 1e-12);
}

TEST_F(MotionTest, KinematicModeClampsAtJointLimits) {
  MotionOptions options;
  options.mode = MotionMode::kKinematic;
  options.mapping.limit_margin = 0.0;  // let the integration reach the limit
  auto motion = MakeMotion(options, world_);
  JointVector q = working_;
  q[5] = world_.upper_limits()[5] - 1e-3;
  state_.SetJointPositions(world_, q);
  Vector6d v_c = Vector6d::Zero();
  v_c[5] = 0.5;
  MotionReport first = motion->Advance(world_.model(), state_.data(), v_c, kPeriod);
  if (first.commanded_qdot[5] < 0.0) {
    v_c[5] = -0.5;
    state_.SetJointPositions(world_, q);
    first = motion->Advance(world_.model(), state_.data(), v_c, kPeriod);
  }
  EXPECT_TRUE(first.joint_limit);
  EXPECT_EQ(state_.JointPositions(world_)[5], world_.upper_limits()[5]);
}

TEST_F(MotionTest, FactoryBuildsEveryModeAndRejectsBadMappings) {
  for (const MotionMode mode : EnumValues<MotionMode>()) {
    MotionOptions options;
    options.mode = mode;
    auto motion = MakeMotion(options, world_);
    EXPECT_STREQ(motion->name(), ToString(mode));
    state_.SetJointPositions(world_, working_);
    motion->Reset(world_.model(), state_.data());
    const Eigen::Isometry3d before = motion->CameraPose(state_.data());
    Vector6d v_c = Vector6d::Zero();
    v_c[2] = 0.05;
    const MotionReport report = motion->Advance(world_.model(), state_.data(), v_c, kPeriod);
    EXPECT_NEAR(report.time, kPeriod, 1e-12) << ToString(mode);
    const Eigen::Vector3d forward =
        (before.inverse() * motion->CameraPose(state_.data())).translation();
    EXPECT_GT(forward.z(), 0.5 * 0.05 * kPeriod) << ToString(mode);
  }
  MotionOptions options;
  options.mapping.manipulability_threshold = 0.0;
  EXPECT_THAT([&] { MakeMotion(options, world_, "run.yaml"); },
              ::testing::ThrowsMessage<InputError>(
                  ::testing::HasSubstr("run.yaml: motion.manipulability_threshold: must be > 0")));
  options = MotionOptions();
  options.mapping.max_damping = -1.0;
  EXPECT_THAT([&] { MakeMotion(options, world_); },
              ::testing::ThrowsMessage<InputError>(::testing::HasSubstr(
                  "spec: motion.dls_damping: must be >= the mapping's least damping")));
}

// The trace holds every physics step's state in dynamic mode: at the steps' times it gives them
// back exactly, between two steps the joints linear in time, before the first the first, after
// the newest the newest; a look back beyond a ring that dropped samples is refused.
TEST_F(MotionTest, TheTraceRecordsEveryPhysicsStepAndInterpolatesBetween) {
  constexpr int kSteps = 20;  // 0.04 s at 2 ms
  const double dt = world_.model()->opt.timestep;
  ASSERT_DOUBLE_EQ(dt, 0.002);
  MotionTrace trace(world_, kSteps + 1);
  auto motion = std::make_unique<DynamicMotion>(world_, TwistToJointsOptions{}, ServoOptions{});
  motion->SetTrace(&trace);
  motion->Reset(world_.model(), state_.data());
  const double start = state_.data()->time;
  Vector6d v_c;
  v_c << 0.05, -0.02, 0.03, 0.2, -0.1, 0.15;
  // A twin without a trace, one physics step at a time: the states the trace must hold.
  world::WorldState twin(world_);
  twin.SetJointPositions(world_, working_);
  auto stepped = std::make_unique<DynamicMotion>(world_, TwistToJointsOptions{}, ServoOptions{});
  stepped->Reset(world_.model(), twin.data());
  std::vector<JointVector> states = {twin.JointPositions(world_)};
  for (int step = 0; step < kSteps; ++step) {
    stepped->Advance(world_.model(), twin.data(), v_c, dt);
    states.push_back(twin.JointPositions(world_));
  }
  motion->Advance(world_.model(), state_.data(), v_c, kSteps * dt);
  ASSERT_EQ(trace.size(), kSteps + 1);
  MotionTrace::Sample state;
  for (int step = 0; step <= kSteps; ++step) {
    trace.StateAt(start + step * dt, state);
    EXPECT_NEAR(trace.sample(step).time, start + step * dt, 1e-12);
    EXPECT_EQ((state.q - states[step]).cwiseAbs().maxCoeff(), 0.0) << step;
  }
  trace.StateAt(start + 4.25 * dt, state);
  EXPECT_LT((state.q - (0.75 * states[4] + 0.25 * states[5])).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_GT((states[5] - states[4]).cwiseAbs().maxCoeff(), 1e-6);  // it moved
  trace.StateAt(start - 1.0, state);
  EXPECT_EQ(state.q, states[0]);
  trace.StateAt(start + 1.0, state);
  EXPECT_EQ(state.q, states[kSteps]);
  // One step more: the start is dropped, and looking back to it is refused.
  motion->Advance(world_.model(), state_.data(), v_c, dt);
  EXPECT_THROW(trace.StateAt(start, state), InternalError);
  EXPECT_NO_THROW(trace.StateAt(start + 1.5 * dt, state));
}

// The free camera between two periods is on the twist it followed: w_T(t_a + s) = w_T_a·exp(s v).
TEST_F(MotionTest, TheTraceOfTheFreeCameraFollowsItsTwist) {
  MotionTrace trace(world_, 4);
  CameraMotion motion(world_, TwistToJointsOptions{}, 2);
  motion.SetTrace(&trace);
  motion.Reset(world_.model(), state_.data());
  const Eigen::Isometry3d start_pose = state_.CameraPose(world_);
  const double start = state_.data()->time;
  Vector6d v_c;
  v_c << 0.02, -0.01, 0.05, 0.1, -0.2, 0.3;
  motion.Advance(world_.model(), state_.data(), v_c, kPeriod);
  ASSERT_EQ(trace.size(), 2);
  MotionTrace::Sample state;
  for (const double s : {0.0, 0.01, 0.025, kPeriod}) {
    trace.StateAt(start + s, state);
    EXPECT_LT((state.w_T_cam.matrix() - (start_pose * ExpMap(v_c, s)).matrix()).norm(), 1e-14)
        << s;
  }
  trace.StateAt(start + kPeriod, state);
  EXPECT_EQ(state.w_T_cam.matrix(), motion.CameraPose(state_.data()).matrix());
  // Placed for rendering at a state of the trace, the render camera is there.
  trace.StateAt(start + 0.01, state);
  motion.PlaceCameraForRender(state_.data(), state.w_T_cam);
  EXPECT_LT((state_.CameraPose(world_).matrix() - state.w_T_cam.matrix()).norm(), 1e-12);
}

// In kinematic mode the joints move at the mapped velocity over the period: the trace holds the
// period's ends and is linear between them.
TEST_F(MotionTest, TheTraceOfTheKinematicArmIsLinearOverThePeriod) {
  MotionTrace trace(world_, 4);
  KinematicMotion motion(world_, TwistToJointsOptions{});
  motion.SetTrace(&trace);
  motion.Reset(world_.model(), state_.data());
  const double start = state_.data()->time;
  const JointVector q0 = state_.JointPositions(world_);
  Vector6d v_c;
  v_c << 0.02, -0.01, 0.05, 0.1, -0.2, 0.3;
  const MotionReport report = motion.Advance(world_.model(), state_.data(), v_c, kPeriod);
  const JointVector q1 = state_.JointPositions(world_);
  ASSERT_EQ(trace.size(), 2);
  EXPECT_LT((q1 - (q0 + kPeriod * report.commanded_qdot)).cwiseAbs().maxCoeff(), 1e-15);
  MotionTrace::Sample state;
  trace.StateAt(start + 0.25 * kPeriod, state);
  EXPECT_LT((state.q - (0.75 * q0 + 0.25 * q1)).cwiseAbs().maxCoeff(), 1e-15);
  trace.StateAt(start + kPeriod, state);
  EXPECT_EQ(state.q, q1);
}

}  // namespace
}  // namespace pvsim::control
