// The camera Jacobian against finite differences, and the DLS twist mapping on the UR10e scene and
// on the 7-joint Panda-like arm (minimum norm, null-space posture term, blocked joints).
#include "control/twist_to_joints.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "arm_setup.h"
#include "control/kinematic_motion.h"
#include "support/finite_difference.h"
#include "support/redundant_arm.h"

namespace pvsim::control {
namespace {

using Jacobian = world::ArmJacobian;

class TwistToJointsTest : public ::testing::Test {
 protected:
  TwistToJointsTest() : world_(testing::ArmWorldOptions()), state_(world_) {
    working_ = testing::WorkingConfiguration(world_, state_);
  }

  Jacobian MapperJacobian(const JointVector& q) {
    state_.SetJointPositions(world_, q);
    TwistToJoints mapper(world_);
    JointVector qdot;
    mapper.Map(world_.model(), state_.data(), Vector6d::Zero(), qdot);
    return mapper.jacobian();
  }

  world::World world_;
  world::WorldState state_;
  JointVector working_;
};

// Central differences of MuJoCo's camera position and orientation (θu of R(q+h)·R(q−h)ᵀ, world
// frame).
TEST_F(TwistToJointsTest, JacobianMatchesFiniteDifferencesAtRandomConfigurations) {
  std::mt19937 rng(2024);
  const double h = 1e-6;
  double worst = 0.0;
  for (int trial = 0; trial < 60; ++trial) {
    const JointVector q = testing::RandomConfiguration(world_, rng);
    const Jacobian J = MapperJacobian(q);
    const Jacobian numeric =
        pvsim::testing::CameraJacobianByFiniteDifferences(world_, state_, q, h);
    for (int i = 0; i < world_.arm_dof(); ++i) {
      const Vector6d column = numeric.col(i);
      // Every column has a unit angular part (a hinge axis), so its norm is a safe scale.
      const double relative = (column - J.col(i)).norm() / J.col(i).norm();
      worst = std::max(worst, relative);
      EXPECT_LE(relative, 1e-6) << "trial " << trial << " joint " << i << " q " << q.transpose();
    }
  }
  RecordProperty("worst_relative_error", testing::Format(worst));
}

TEST_F(TwistToJointsTest, WorkingPoseIsWellConditionedAndExact) {
  state_.SetJointPositions(world_, working_);
  TwistToJoints mapper(world_);
  JointVector qdot;
  Vector6d v_c;
  v_c << 0.02, -0.01, 0.03, 0.1, -0.05, 0.2;
  const MappingReport report = mapper.Map(world_.model(), state_.data(), v_c, qdot);
  RecordProperty("manipulability_at_desired_pose", testing::Format(report.manipulability));
  EXPECT_GT(report.manipulability, 2.0 * mapper.options().manipulability_threshold);
  EXPECT_EQ(report.damping, 0.0);
  EXPECT_EQ(report.velocity_scale, 1.0);
  EXPECT_EQ(report.blocked_joints, 0);
  // Exact inverse: J·q̇ = [R·v; R·ω].
  const Eigen::Matrix3d R_w_cam = state_.CameraPose(world_).linear();
  Vector6d v_w;
  v_w << R_w_cam * v_c.head<3>(), R_w_cam * v_c.tail<3>();
  EXPECT_LT((mapper.jacobian() * qdot - v_w).norm(), 1e-12);
  EXPECT_LT(report.twist_residual, 1e-12);
}

// q += q̇·dt with a constant twist: the camera moves by ExpMap(v_c, dt) in its own frame, to first
// order.
TEST_F(TwistToJointsTest, KinematicStepMovesCameraByTheTwist) {
  std::mt19937 rng(7);
  std::normal_distribution<double> normal(0.0, 1.0);
  KinematicMotion motion(world_, TwistToJointsOptions{});
  double worst = 0.0;
  for (int trial = 0; trial < 20; ++trial) {
    const JointVector q = testing::NearbyConfiguration(working_, 0.3, rng);
    Vector6d v_c;
    for (int k = 0; k < 6; ++k) v_c[k] = normal(rng) * (k < 3 ? 0.05 : 0.2);
    double errors[2];
    const double steps[2] = {1e-3, 5e-4};
    for (int s = 0; s < 2; ++s) {
      state_.SetJointPositions(world_, q);
      const Eigen::Isometry3d before = state_.CameraPose(world_);
      motion.Advance(world_.model(), state_.data(), v_c, steps[s]);
      const Eigen::Isometry3d after = state_.CameraPose(world_);
      const Eigen::Isometry3d expected = before * ExpMap(v_c, steps[s]);
      const Eigen::Isometry3d difference = expected.inverse() * after;
      const double translation = difference.translation().norm();
      const double rotation = ThetaUFromRotation(difference.linear()).norm();
      EXPECT_LE(translation, 1e-6) << trial << " dt " << steps[s];
      EXPECT_LE(rotation, 1e-6) << trial << " dt " << steps[s];
      errors[s] = translation + rotation;
      worst = std::max({worst, translation, rotation});
    }
    // The residual is the second-order term: halving dt divides it by about four.
    EXPECT_GT(errors[0] / errors[1], 3.0) << trial;
    EXPECT_LT(errors[0] / errors[1], 5.0) << trial;
  }
  RecordProperty("worst_step_error_at_1ms", testing::Format(worst));
}

TEST_F(TwistToJointsTest, JointVelocityLimitsScaleUniformly) {
  state_.SetJointPositions(world_, working_);
  TwistToJoints mapper(world_);
  Vector6d v_c;
  v_c << 0.8, 0.5, -0.6, 2.0, -1.5, 3.0;
  JointVector fast, slow;
  const MappingReport fast_report = mapper.Map(world_.model(), state_.data(), v_c, fast);
  const double k = 1e-3;
  const MappingReport slow_report = mapper.Map(world_.model(), state_.data(), k * v_c, slow);
  ASSERT_EQ(slow_report.velocity_scale, 1.0);
  ASSERT_LT(fast_report.velocity_scale, 1.0);
  // fast = scale·(slow / k): same direction, and the limiting joint exactly at its limit.
  EXPECT_LT((fast - fast_report.velocity_scale / k * slow).norm(), 1e-9 * fast.norm());
  const JointVector usage = fast.cwiseAbs().cwiseQuotient(world_.velocity_limits());
  EXPECT_NEAR(usage.maxCoeff(), 1.0, 1e-12);
}

TEST_F(TwistToJointsTest, NearWristSingularityDampingRisesAndKeepsSpeedsBounded) {
  TwistToJoints mapper(world_);
  const int wrist_2 = 4;
  Vector6d v_c;
  v_c << 0.05, 0.05, 0.0, 0.1, 0.1, 0.1;
  double previous_rho = -1.0;
  for (const double angle : {0.3, 0.1, 0.03, 0.01, 1e-3, 1e-5, 0.0}) {
    JointVector q = working_;
    q[wrist_2] = angle;
    state_.SetJointPositions(world_, q);
    JointVector qdot;
    const MappingReport report = mapper.Map(world_.model(), state_.data(), v_c, qdot);
    EXPECT_GE(report.damping, previous_rho) << angle;
    previous_rho = report.damping;
    ASSERT_TRUE(qdot.allFinite()) << angle;
    // DLS bound: ‖Jᵀ(JJᵀ + ρ²I)⁻¹‖ ≤ 1/(2ρ).
    if (report.damping > 0.0) {
      EXPECT_LE(qdot.norm(), v_c.norm() / (2.0 * report.damping) * (1.0 + 1e-9)) << angle;
    }
    EXPECT_LE(qdot.cwiseAbs().cwiseQuotient(world_.velocity_limits()).maxCoeff(), 1.0 + 1e-12);
    if (angle <= 1e-3) {
      EXPECT_LT(report.manipulability, 0.05 * mapper.options().manipulability_threshold) << angle;
      EXPECT_GT(report.damping, 0.9 * mapper.options().max_damping) << angle;
      EXPECT_LT(qdot.norm(), 5.0) << angle;
    }
  }
  // The undamped inverse at the same pose would command a far larger motion.
  JointVector q = working_;
  q[wrist_2] = 1e-3;
  state_.SetJointPositions(world_, q);
  TwistToJointsOptions undamped;
  undamped.max_damping = 0.0;
  undamped.velocity_limit_fraction = 1e6;
  TwistToJoints exact(world_, undamped);
  JointVector qdot_exact, qdot_damped;
  exact.Map(world_.model(), state_.data(), v_c, qdot_exact);
  mapper.Map(world_.model(), state_.data(), v_c, qdot_damped);
  EXPECT_GT(qdot_exact.norm(), 10.0 * qdot_damped.norm());
}

TEST_F(TwistToJointsTest, JointAtLimitIsBlockedAndOthersResolved) {
  // wrist_3 at its upper limit (2π is the same pose as 0), then a roll about the optical axis that
  // wrist_3 alone would realise with q̇ > 0 (or q̇ < 0: both signs are tried).
  const int wrist_3 = 5;
  JointVector q = working_;
  q[wrist_3] = world_.upper_limits()[wrist_3] - 1e-4;
  state_.SetJointPositions(world_, q);
  TwistToJoints mapper(world_);
  int blocked_cases = 0;
  for (const double sign : {1.0, -1.0}) {
    Vector6d v_c = Vector6d::Zero();
    v_c[5] = 0.3 * sign;
    JointVector qdot;
    const MappingReport report = mapper.Map(world_.model(), state_.data(), v_c, qdot);
    EXPECT_TRUE(report.near_limit[wrist_3]);
    TwistToJointsOptions free_options;
    free_options.limit_margin = 0.0;
    TwistToJoints unconstrained(world_, free_options);
    JointVector qdot_free;
    unconstrained.Map(world_.model(), state_.data(), v_c, qdot_free);
    if (qdot_free[wrist_3] > 0.0) {
      ++blocked_cases;
      EXPECT_TRUE(report.at_limit[wrist_3]) << sign;
      EXPECT_EQ(report.blocked_joints, 1);
      EXPECT_EQ(qdot[wrist_3], 0.0);
      EXPECT_GT(report.twist_residual, 1e-3);
      // Least squares over the free joints: the residual is orthogonal to their columns.
      const Eigen::Matrix3d R_w_cam = state_.CameraPose(world_).linear();
      Vector6d v_w;
      v_w << R_w_cam * v_c.head<3>(), R_w_cam * v_c.tail<3>();
      const Vector6d residual = mapper.jacobian() * qdot - v_w;
      for (int i = 0; i < wrist_3; ++i) {
        EXPECT_LT(std::abs(mapper.jacobian().col(i).dot(residual)), 1e-9) << i;
      }
    } else {
      EXPECT_FALSE(report.at_limit[wrist_3]) << sign;
      EXPECT_LT((qdot - qdot_free).norm(), 1e-12);
    }
  }
  EXPECT_EQ(blocked_cases, 1);
}

// The 7-joint arm at the desired pose: redundancy resolved by minimum norm plus the posture term.
// The least distance (m) between the pedestal and any arm link at q, by MuJoCo's collision
// detection on a copy of the model whose geoms all have a 0.2 m margin (the mapper's own scratch
// model is not used).
double PedestalDistance(const world::World& world, const JointVector& q) {
  world::UniqueMjModel model(mj_copyModel(nullptr, world.model()));
  for (int g = 0; g < model->ngeom; ++g) model->geom_margin[g] = 0.2;
  world::UniqueMjData data(mj_makeData(model.get()));
  for (int i = 0; i < world.arm_dof(); ++i) data->qpos[world.qpos_addresses()[i]] = q[i];
  mj_forward(model.get(), data.get());
  const int pedestal = mj_name2id(model.get(), mjOBJ_GEOM, "pedestal");
  double least = 1.0;
  for (int c = 0; c < data->ncon; ++c) {
    const mjContact& contact = data->contact[c];
    if (contact.geom1 == pedestal || contact.geom2 == pedestal)
      least = std::min(least, static_cast<double>(contact.dist));
  }
  return least;
}

// The camera's twist (camera frame) realised by moving the joints at qdot for h seconds.
Vector6d RealisedTwist(const world::World& world, world::WorldState& state, const JointVector& q,
                       const JointVector& qdot, double h) {
  state.SetJointPositions(world, q);
  const Eigen::Isometry3d before = state.CameraPose(world);
  state.SetJointPositions(world, q + h * qdot);
  const Eigen::Isometry3d step = before.inverse() * state.CameraPose(world);
  Vector6d twist;
  twist << step.translation() / h, ThetaUFromRotation(step.linear()) / h;
  return twist;
}

// Update 35 of thesis-2 in dynamic mode without clearance keeping: the forearm is 3.1 cm above
// the pedestal's rim.
JointVector PostureNearThePedestal() {
  JointVector q(6);
  q << 1.132492228, -0.5416703745, 2.84891547, -3.919022468, -2.477078094, 2.619520906;
  return q;
}

// An error gradient along which the logged twists descend (gᵀv < 0), turned off their direction.
Vector6d ErrorGradient() {
  Vector6d g;
  g << -200.0, 150.0, -900.0, 40.0, -60.0, -300.0;
  return g;
}

TwistToJointsOptions WithoutClearance() {
  TwistToJointsOptions options;
  options.clearance = 0.0;
  return options;
}

// Two postures of thesis-2's start in dynamic mode without clearance keeping, updates 35 and 37:
// the forearm is 3.1 and 0.7 cm above the pedestal's rim, and the law's twist there (logged)
// drives it into the pedestal at 0.29 and 0.30 m/s.
TEST_F(TwistToJointsTest, LinkNearThePedestalIsPushedOffWhileTheErrorNormFallsAsCommanded) {
  JointVector postures[2] = {PostureNearThePedestal(), JointVector(6)};
  postures[1] << 1.072787656, -0.4098946621, 2.838986944, -4.117134573, -2.470459271, 2.522453111;
  Vector6d twists[2];
  twists[0] << 0.01677960871, -0.01940508078, 0.2486802919, 0.005867845973, 0.01818520825,
      0.1050101154;
  twists[1] << 0.03518716516, -0.02246893392, 0.2464893718, -0.02987941314, 0.01809540743,
      -0.09955899493;
  const Vector6d g = ErrorGradient();
  TwistToJoints plain(world_, WithoutClearance());
  TwistToJoints keeping(world_);
  keeping.SetErrorGradient(g);
  const double h = 1e-5;
  for (int k = 0; k < 2; ++k) {
    const JointVector& q = postures[k];
    const Vector6d& v_c = twists[k];
    ASSERT_LT(g.dot(v_c), 0.0);
    state_.SetJointPositions(world_, q);
    JointVector qdot_plain, qdot_kept;
    plain.Map(world_.model(), state_.data(), v_c, qdot_plain);
    const MappingReport report = keeping.Map(world_.model(), state_.data(), v_c, qdot_kept);
    const double d0 = PedestalDistance(world_, q);
    ASSERT_GT(d0, 0.0) << k;
    ASSERT_LT(d0, keeping.options().clearance) << k;
    // MuJoCo's convex distance differs by ~0.3 mm between the two margins.
    EXPECT_NEAR(report.clearance_activation, 1.0 - d0 / keeping.options().clearance, 0.01) << k;
    const double rate_plain = (PedestalDistance(world_, q + h * qdot_plain) - d0) / h;
    const double rate_kept = (PedestalDistance(world_, q + h * qdot_kept) - d0) / h;
    RecordProperty("distance_rate_plain_" + std::to_string(k), testing::Format(rate_plain));
    RecordProperty("distance_rate_kept_" + std::to_string(k), testing::Format(rate_kept));
    EXPECT_LT(rate_plain, -0.25) << k;  // the law alone runs the arm into the pedestal
    // Kept: the approach slows at 3.1 cm and turns into a retreat at 0.7 cm.
    EXPECT_GT(rate_kept, rate_plain + 0.15) << k;
    if (k == 1) {
      EXPECT_GT(rate_kept, 0.0);
    }
    // ½‖e‖² falls at the law's rate gᵀv either way (finite differences of MuJoCo's camera pose).
    const double law_rate = g.dot(RealisedTwist(world_, state_, q, qdot_plain, h));
    const double kept_rate = g.dot(RealisedTwist(world_, state_, q, qdot_kept, h));
    EXPECT_NEAR(kept_rate, law_rate, 1e-3 * std::abs(law_rate)) << k;
    // The twist itself is not met: the other five directions went to the pedestal.
    EXPECT_GT((RealisedTwist(world_, state_, q, qdot_kept, h) - v_c).norm(), 0.01) << k;
  }
}

TEST_F(TwistToJointsTest, ClearanceKeepingIsOffWithoutAGradientOrAnObstacleNear) {
  Vector6d v_c;
  v_c << 0.02, -0.02, 0.25, 0.01, 0.02, 0.1;
  TwistToJoints plain(world_, WithoutClearance());
  TwistToJoints keeping(world_);
  JointVector expected, qdot;
  for (const JointVector& posture : {PostureNearThePedestal(), working_}) {
    state_.SetJointPositions(world_, posture);
    plain.Map(world_.model(), state_.data(), v_c, expected);
    keeping.SetErrorGradient(Vector6d::Zero());  // a caller's own twist: no task to keep
    keeping.Map(world_.model(), state_.data(), v_c, qdot);
    EXPECT_EQ(qdot, expected);
  }
  // With the gradient, far from every static geom (the desired pose): unchanged too.
  keeping.SetErrorGradient(ErrorGradient());
  state_.SetJointPositions(world_, working_);
  plain.Map(world_.model(), state_.data(), v_c, expected);
  EXPECT_EQ(keeping.Map(world_.model(), state_.data(), v_c, qdot).clearance_activation, 0.0);
  EXPECT_EQ(qdot, expected);
}

class RedundantTwistToJointsTest : public ::testing::Test {
 protected:
  RedundantTwistToJointsTest() : world_(panda_.In(testing::ArmWorldOptions())), state_(world_) {
    working_ = testing::WorkingConfiguration(world_, state_);
    state_.SetJointPositions(world_, working_);
  }

  // The mapping without the joint-limit avoidance (no activation zones): the working posture has
  // joints within a tenth of their range of a limit.
  static TwistToJointsOptions WithoutLimitAvoidance() {
    TwistToJointsOptions options;
    options.limit_zone = 0.0;
    return options;
  }

  Vector6d WorldTwist(const Vector6d& v_c) const {
    const Eigen::Matrix3d R_w_cam = state_.CameraPose(world_).linear();
    Vector6d v_w;
    v_w << R_w_cam * v_c.head<3>(), R_w_cam * v_c.tail<3>();
    return v_w;
  }

  pvsim::testing::PandaLikeArm panda_;
  world::World world_;
  world::WorldState state_;
  JointVector working_;
};

TEST_F(RedundantTwistToJointsTest, AtTheRestPostureTheSolutionIsTheMinimumNormOne) {
  TwistToJoints mapper(world_, WithoutLimitAvoidance());
  mapper.SetRestPosture(working_);
  Vector6d v_c;
  v_c << 0.02, -0.01, 0.03, 0.1, -0.05, 0.2;
  JointVector qdot;
  const MappingReport report = mapper.Map(world_.model(), state_.data(), v_c, qdot);
  ASSERT_EQ(qdot.size(), 7);
  EXPECT_EQ(report.damping, 0.0);
  EXPECT_GT(report.manipulability, mapper.options().manipulability_threshold);
  const Vector6d v_w = WorldTwist(v_c);
  EXPECT_LT((mapper.jacobian() * qdot - v_w).norm(), 1e-12);
  // The pseudo-inverse's solution, by an independent decomposition.
  const Eigen::MatrixXd J = mapper.jacobian();
  const Eigen::VectorXd minimum_norm = J.completeOrthogonalDecomposition().solve(v_w);
  EXPECT_LT((Eigen::VectorXd(qdot) - minimum_norm).norm(), 1e-10 * minimum_norm.norm());
}

TEST_F(RedundantTwistToJointsTest, PostureTermMovesOnlyInTheNullSpaceTowardsTheRestPosture) {
  TwistToJoints mapper(world_, WithoutLimitAvoidance());
  std::mt19937 rng(11);
  const JointVector rest = testing::NearbyConfiguration(working_, 0.2, rng);
  mapper.SetRestPosture(rest);
  JointVector qdot;
  mapper.Map(world_.model(), state_.data(), Vector6d::Zero(), qdot);
  const JointVector pull = mapper.options().posture_gain * (rest - working_);
  // The camera stays: J·q̇ = 0 (ρ = 0 here), and q̇ = (I − J⁺J)·pull, the projection of the pull.
  EXPECT_LT((mapper.jacobian() * qdot).norm(), 1e-12 * pull.norm());
  EXPECT_GT(qdot.norm(), 1e-3 * pull.norm());
  EXPECT_NEAR(qdot.dot(pull), qdot.squaredNorm(), 1e-12 * pull.squaredNorm());
  // A twist on top: realised exactly, the posture part unchanged.
  Vector6d v_c;
  v_c << 0.01, 0.02, -0.01, -0.1, 0.05, 0.1;
  JointVector qdot_both;
  mapper.Map(world_.model(), state_.data(), v_c, qdot_both);
  EXPECT_LT((mapper.jacobian() * qdot_both - WorldTwist(v_c)).norm(), 1e-12);
  TwistToJoints no_posture(world_, WithoutLimitAvoidance());
  no_posture.SetRestPosture(working_);
  JointVector qdot_twist;
  no_posture.Map(world_.model(), state_.data(), v_c, qdot_twist);
  EXPECT_LT((qdot_both - qdot_twist - qdot).norm(), 1e-12);
}

TEST_F(RedundantTwistToJointsTest, JointAtLimitIsBlockedAndTheOthersStillMeetTheTwist) {
  // Joint 1 or joint 7 just inside its upper limit, then both signs of a twist along each camera
  // axis: whenever the free solution drives it further up, it is blocked and the six free joints
  // still realise the twist exactly. (Not so the elbow, joint 4: without it the shoulder-wrist
  // distance is fixed, one twist direction is lost.)
  int blocked_cases = 0;
  for (const int joint : {0, 6}) {
    JointVector q = working_;
    q[joint] = world_.upper_limits()[joint] - 1e-4;
    state_.SetJointPositions(world_, q);
    TwistToJoints mapper(world_, WithoutLimitAvoidance());
    mapper.SetRestPosture(q);
    TwistToJointsOptions free_options = WithoutLimitAvoidance();
    free_options.limit_margin = 0.0;
    TwistToJoints unconstrained(world_, free_options);
    unconstrained.SetRestPosture(q);
    for (int axis = 0; axis < 6; ++axis) {
      for (const double sign : {1.0, -1.0}) {
        Vector6d v_c = Vector6d::Zero();
        v_c[axis] = sign * (axis < 3 ? 0.02 : 0.1);
        JointVector qdot, qdot_free;
        const MappingReport report = mapper.Map(world_.model(), state_.data(), v_c, qdot);
        unconstrained.Map(world_.model(), state_.data(), v_c, qdot_free);
        ASSERT_EQ(report.damping, 0.0);
        if (qdot_free[joint] <= 0.0) {
          EXPECT_FALSE(report.at_limit[joint]);
          EXPECT_LT((qdot - qdot_free).norm(), 1e-12);
          continue;
        }
        ++blocked_cases;
        EXPECT_TRUE(report.at_limit[joint]) << joint << " " << axis << " " << sign;
        EXPECT_EQ(report.blocked_joints, 1);
        EXPECT_EQ(qdot[joint], 0.0);
        EXPECT_LT(report.twist_residual, 1e-9) << joint << " " << axis << " " << sign;
      }
    }
  }
  EXPECT_GE(blocked_cases, 6);
}

// Depth into the activation zones (rad, summed over the joints) of `q` for `options`.
double ZoneDepth(const world::World& world, const JointVector& q,
                 const TwistToJointsOptions& options) {
  double depth = 0.0;
  for (int i = 0; i < q.size(); ++i) {
    const double width = options.limit_zone * (world.upper_limits()[i] - world.lower_limits()[i]);
    depth += std::max(0.0, world.lower_limits()[i] + width - q[i]) +
             std::max(0.0, q[i] - (world.upper_limits()[i] - width));
  }
  return depth;
}

TEST_F(RedundantTwistToJointsTest, JointsInTheirLimitZonesAreDrivenOutWhileTheTwistIsMet) {
  // Joint 7 a hundredth of its range from its upper limit, the rest posture there too: the twist
  // is realised as checked on finite differences of MuJoCo's kinematics, and the null-space term
  // moves the joint down.
  JointVector q = working_;
  const double range = world_.upper_limits()[6] - world_.lower_limits()[6];
  q[6] = world_.upper_limits()[6] - 0.01 * range;
  const TwistToJointsOptions options;
  ASSERT_GT(ZoneDepth(world_, q, options), 0.25);
  const world::ArmJacobian numeric =
      pvsim::testing::CameraJacobianByFiniteDifferences(world_, state_, q, 1e-6);
  state_.SetJointPositions(world_, q);
  TwistToJoints mapper(world_, options);
  mapper.SetRestPosture(q);
  Vector6d v_c;
  v_c << 0.01, 0.02, -0.01, -0.1, 0.05, 0.1;
  JointVector qdot, still;
  const MappingReport report = mapper.Map(world_.model(), state_.data(), v_c, qdot);
  mapper.Map(world_.model(), state_.data(), Vector6d::Zero(), still);
  ASSERT_EQ(report.damping, 0.0);
  ASSERT_EQ(report.blocked_joints, 0);
  ASSERT_EQ(report.velocity_scale, 1.0);
  const Vector6d v_w = WorldTwist(v_c);
  EXPECT_LT((numeric * qdot - v_w).norm(), 1e-6 * v_w.norm());
  EXPECT_LT((numeric * still).norm(), 1e-6 * still.norm());
  EXPECT_LT(still[6], 0.0);
  // Without the avoidance the rest posture holds the arm where it is.
  TwistToJointsOptions off = WithoutLimitAvoidance();
  TwistToJoints plain(world_, off);
  plain.SetRestPosture(q);
  JointVector plain_still;
  plain.Map(world_.model(), state_.data(), Vector6d::Zero(), plain_still);
  EXPECT_LT(plain_still.norm(), 1e-12);
}

TEST_F(RedundantTwistToJointsTest, HeldStillTheArmLeavesItsLimitZoneAndTheCameraStays) {
  // Kinematic motion with a zero twist for 2 s from joint 7 deep in its zone: the depth falls at
  // every period (the self-motion has little of joint 7 in this posture: about a tenth in 2 s);
  // the camera (MuJoCo's forward kinematics) moves only by the integration's drift, which halves
  // with the period (first order in Δt: the null-space steps are exact to first order).
  JointVector q = working_;
  const double range = world_.upper_limits()[6] - world_.lower_limits()[6];
  q[6] = world_.upper_limits()[6] - 0.01 * range;
  const TwistToJointsOptions options;
  double drift[2] = {0.0, 0.0};
  const double periods[2] = {0.04, 0.02};
  for (int run = 0; run < 2; ++run) {
    state_.SetJointPositions(world_, q);
    const Eigen::Isometry3d before = state_.CameraPose(world_);
    KinematicMotion motion(world_, options);
    motion.Reset(world_.model(), state_.data());
    double depth = ZoneDepth(world_, q, options);
    const int steps = static_cast<int>(std::lround(2.0 / periods[run]));
    for (int step = 0; step < steps; ++step) {
      motion.Advance(world_.model(), state_.data(), Vector6d::Zero(), periods[run]);
      const double now = ZoneDepth(world_, state_.JointPositions(world_), options);
      ASSERT_LT(now, depth) << run << " " << step;
      depth = now;
    }
    EXPECT_LT(depth, 0.9 * ZoneDepth(world_, q, options));
    const Eigen::Isometry3d moved = before.inverse() * state_.CameraPose(world_);
    drift[run] = moved.translation().norm();
    EXPECT_LT(moved.translation().norm(), 5e-4);
    EXPECT_LT(ThetaUFromRotation(moved.linear()).norm(), 0.05 * M_PI / 180.0);
    if (run == 0) RecordProperty("depth_after_rad", testing::Format(depth));
  }
  EXPECT_GT(drift[0] / drift[1], 1.6);
  EXPECT_LT(drift[0] / drift[1], 2.4);
  RecordProperty("depth_before_rad", testing::Format(ZoneDepth(world_, q, options)));
  RecordProperty("camera_drift_mm", testing::Format(drift[0] * 1e3));
}

}  // namespace
}  // namespace pvsim::control
