// Tests of the shared value types: intrinsics of docs/conventions.md and the rotation and twist
// parameterisations.
#include "core/types.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace pvsim {
namespace {

TEST(IntrinsicsTest, ThesisCameraHasFocal870) {
  const double fovy = 2.0 * std::atan(120.0 / 870.0);
  const Intrinsics k = Intrinsics::FromFovy(320, 240, fovy);
  EXPECT_NEAR(k.fx, 870.0, 1e-9);
  EXPECT_NEAR(k.fy, 870.0, 1e-9);
  EXPECT_DOUBLE_EQ(k.cx, 159.5);
  EXPECT_DOUBLE_EQ(k.cy, 119.5);
  EXPECT_NEAR(fovy * 180.0 / M_PI, 15.71, 0.01);
}

TEST(RotationTest, ThetaURoundTrips) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uniform(-2.0, 2.0);
  for (int trial = 0; trial < 100; ++trial) {
    const Eigen::Vector3d theta_u(uniform(rng), uniform(rng), uniform(rng));
    if (theta_u.norm() >= M_PI) continue;
    EXPECT_LT((ThetaUFromRotation(RotationFromThetaU(theta_u)) - theta_u).norm(), 1e-12);
  }
}

TEST(RotationTest, RxyzComposesInOrder) {
  const Eigen::Vector3d r(0.3, -0.2, 0.5);
  const Eigen::Matrix3d expected = RotationFromThetaU(Eigen::Vector3d(r.x(), 0, 0)) *
                                   RotationFromThetaU(Eigen::Vector3d(0, r.y(), 0)) *
                                   RotationFromThetaU(Eigen::Vector3d(0, 0, r.z()));
  EXPECT_LT((RotationFromRxyz(r) - expected).norm(), 1e-14);
}

TEST(ExpMapTest, MatchesFineIntegrationOfConstantTwist) {
  Vector6d twist;
  twist << 0.1, -0.2, 0.05, 0.4, -0.3, 0.7;
  Eigen::Isometry3d integrated = Eigen::Isometry3d::Identity();
  const int steps = 100000;
  for (int i = 0; i < steps; ++i) {
    // First-order body-frame steps converge to the exact screw motion.
    Eigen::Isometry3d step = Eigen::Isometry3d::Identity();
    step.linear() = RotationFromThetaU(twist.tail<3>() / steps);
    step.translation() = twist.head<3>() / steps;
    integrated = integrated * step;
  }
  const Eigen::Isometry3d exact = ExpMap(twist, 1.0);
  EXPECT_LT((exact.translation() - integrated.translation()).norm(), 1e-5);
  EXPECT_LT((exact.linear() - integrated.linear()).norm(), 1e-5);
}

}  // namespace
}  // namespace pvsim
