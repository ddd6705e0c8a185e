// Reachability of the desired pose and the three SPEC §7 start poses by the camera IK, inside the
// limits.
#include "world/inverse_kinematics.h"

#include <gtest/gtest.h>

#include "support/finite_difference.h"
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

TEST_F(InverseKinematicsTest, CameraJacobianMatchesFiniteDifferences) {
  JacobianScratch scratch;
  const JointVector q = world_.home();
  state_.SetJointPositions(world_, q);
  const Eigen::Matrix<double, 6, kArmDof> J =
      CameraJacobian(world_, world_.model(), state_.data(), scratch);
  const Eigen::Matrix<double, 6, kArmDof> numeric =
      testing::CameraJacobianByFiniteDifferences(world_, state_, q, 1e-6);
  for (int i = 0; i < kArmDof; ++i) {
    EXPECT_LT((numeric.col(i) - J.col(i)).norm(), 1e-6 * std::max(1.0, J.col(i).norm()))
        << "joint " << i;
  }
}

}  // namespace
}  // namespace pvsim::world
