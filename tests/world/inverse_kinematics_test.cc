// Reachability of the desired pose and the three start poses of docs/cases.md by the camera IK,
// inside the limits.
#include "world/inverse_kinematics.h"

#include <gtest/gtest.h>

#include <random>

#include "support/finite_difference.h"
#include "support/redundant_arm.h"
#include "support/scene.h"
#include "world/camera_poses.h"

namespace pvsim::world {
namespace {

class InverseKinematicsTest : public ::testing::Test {
 protected:
  InverseKinematicsTest() : world_(testing::ThesisWorldOptions()), state_(world_) {}

  void ExpectReached(const Eigen::Isometry3d& w_T_cam, const std::string& what) {
    const IkResult result = SolveCameraPose(world_, state_, w_T_cam, world_.home());
    EXPECT_TRUE(result.converged) << what << ": " << result.problem;
    EXPECT_TRUE(result.collision_free) << what << ": " << result.problem;
    const Eigen::Isometry3d error = PoseError(w_T_cam, state_.CameraPose(world_));
    EXPECT_LT(error.translation().norm(), 1e-6) << what;
    EXPECT_LT(ThetaUFromRotation(error.linear()).norm(), 1e-6) << what;
    const JointVector q = state_.JointPositions(world_);
    // Reached with margin: at least 0.05 rad from every limit.
    EXPECT_TRUE(((q - world_.lower_limits()).array() >= 0.05 - 1e-12).all())
        << what << ": " << q.transpose();
    EXPECT_TRUE(((world_.upper_limits() - q).array() >= 0.05 - 1e-12).all())
        << what << ": " << q.transpose();
  }

  World world_;
  WorldState state_;
};

TEST_F(InverseKinematicsTest, ReachesDesiredPose) {
  ExpectReached(DesiredCameraPose(state_.TargetPose(world_), testing::kThesisDepth), "desired");
}

TEST_F(InverseKinematicsTest, ReachesEveryThesisStartPose) {
  for (const testing::NamedCase& named : testing::ThesisCases()) {
    ExpectReached(StartCameraPose(state_.TargetPose(world_), testing::kThesisDepth, named.offset),
                  named.name);
  }
}

TEST_F(InverseKinematicsTest, ReportsUnreachablePose) {
  Eigen::Isometry3d far_away = DesiredCameraPose(state_.TargetPose(world_), testing::kThesisDepth);
  far_away.translation() += Eigen::Vector3d(3.0, 0.0, 0.0);
  const IkResult result = SolveCameraPose(world_, state_, far_away, world_.home());
  EXPECT_FALSE(result.converged);
  EXPECT_NE(result.problem.find("camera pose not reached"), std::string::npos) << result.problem;
}

TEST_F(InverseKinematicsTest, StartsOverTheArmsOwnRangeWhenStartsNearTheGivenOneFail) {
  const Eigen::Isometry3d desired =
      DesiredCameraPose(state_.TargetPose(world_), testing::kThesisDepth);
  // Another arm's posture: every joint near its upper limit, the arm folded away from the target.
  const JointVector folded = world_.upper_limits().array() - 0.1;
  IkOptions near_only;
  near_only.range_restarts = 0;
  const IkResult near = SolveCameraPose(world_, state_, desired, folded, near_only);
  EXPECT_FALSE(near.converged && near.collision_free) << near.q.transpose();
  const IkResult ranged = SolveCameraPose(world_, state_, desired, folded);
  EXPECT_TRUE(ranged.converged && ranged.collision_free) << ranged.problem;
  EXPECT_LT(PoseError(desired, state_.CameraPose(world_)).translation().norm(), 1e-6);
}

TEST_F(InverseKinematicsTest, CameraJacobianMatchesFiniteDifferences) {
  JacobianScratch scratch;
  const JointVector q = world_.home();
  state_.SetJointPositions(world_, q);
  const ArmJacobian J = CameraJacobian(world_, world_.model(), state_.data(), scratch);
  const ArmJacobian numeric = testing::CameraJacobianByFiniteDifferences(world_, state_, q, 1e-6);
  for (int i = 0; i < world_.arm_dof(); ++i) {
    EXPECT_LT((numeric.col(i) - J.col(i)).norm(), 1e-6 * std::max(1.0, J.col(i).norm()))
        << "joint " << i;
  }
}

// The 7-joint Panda-like arm in the standard scene: the desired pose and the small case's start
// are reached from mid-range, and its 6 × 7 Jacobian matches finite differences of MuJoCo's
// kinematics at random configurations.
class RedundantArmKinematicsTest : public ::testing::Test {
 protected:
  RedundantArmKinematicsTest() : world_(panda_.In(testing::ThesisWorldOptions())), state_(world_) {}

  testing::PandaLikeArm panda_;
  World world_;
  WorldState state_;
};

TEST_F(RedundantArmKinematicsTest, ReachesDesiredAndSmallStartPoses) {
  const Eigen::Isometry3d w_T_target = state_.TargetPose(world_);
  const Eigen::Isometry3d desired = DesiredCameraPose(w_T_target, testing::kThesisDepth);
  const IkResult at_desired = SolveCameraPose(world_, state_, desired, world_.home());
  ASSERT_TRUE(at_desired.converged && at_desired.collision_free) << at_desired.problem;
  EXPECT_EQ(at_desired.q.size(), 7);
  const Eigen::Isometry3d start =
      StartCameraPose(w_T_target, testing::kThesisDepth, testing::ThesisCases()[0].offset);
  const IkResult at_start = SolveCameraPose(world_, state_, start, at_desired.q);
  ASSERT_TRUE(at_start.converged && at_start.collision_free) << at_start.problem;
  const Eigen::Isometry3d error = PoseError(start, state_.CameraPose(world_));
  EXPECT_LT(error.translation().norm(), 1e-6);
  EXPECT_LT(ThetaUFromRotation(error.linear()).norm(), 1e-6);
}

TEST_F(RedundantArmKinematicsTest, CameraJacobianMatchesFiniteDifferences) {
  JacobianScratch scratch;
  std::mt19937 rng(77);
  double worst = 0.0;
  for (int trial = 0; trial < 30; ++trial) {
    JointVector q(world_.arm_dof());
    for (int i = 0; i < q.size(); ++i) {
      q[i] = std::uniform_real_distribution<double>(world_.lower_limits()[i],
                                                    world_.upper_limits()[i])(rng);
    }
    state_.SetJointPositions(world_, q);
    const ArmJacobian J = CameraJacobian(world_, world_.model(), state_.data(), scratch);
    ASSERT_EQ(J.cols(), 7);
    const ArmJacobian numeric = testing::CameraJacobianByFiniteDifferences(world_, state_, q, 1e-6);
    for (int i = 0; i < world_.arm_dof(); ++i) {
      // Every column has a unit angular part (a hinge axis), so its norm is a safe scale.
      const double relative = (numeric.col(i) - J.col(i)).norm() / J.col(i).norm();
      worst = std::max(worst, relative);
      EXPECT_LE(relative, 1e-6) << "trial " << trial << " joint " << i;
    }
  }
  RecordProperty("worst_relative_error", std::to_string(worst));
}

}  // namespace
}  // namespace pvsim::world
