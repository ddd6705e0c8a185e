// Tests of the online plane estimate: on the analytic planar scene, seen from a tilted camera
// that moves, the depth it gives every pixel converges to the scene's own depth.
#include "vision/plane_depth_estimator.h"

#include <gtest/gtest.h>

#include <cmath>

#include "vision/planar_texture.h"

namespace pvsim::vision {
namespace {

using testing::RenderPlanarTexture;

constexpr double kDesiredDepth = 0.8;

Intrinsics ThesisCamera() { return Intrinsics::FromFovy(320, 240, 15.70662660395644 * M_PI / 180.0); }

// The largest |estimated − true| / true depth over the image.
double WorstRelativeDepthError(const DepthImage& estimated, const DepthImage& truth) {
  return ((estimated - truth).cwiseAbs().array() / truth.array()).maxCoeff();
}

// A camera tilted 25° about its x axis and 20° about y, 150 mm back from the desired pose, that
// moves by small steps (a few mm and a fraction of a degree, as the servo commands them).
struct TiltedPath {
  Eigen::Isometry3d pose;  // c*Tc
  Vector6d step;           // v·T, ω·T of each period
};

TiltedPath MakeTiltedPath() {
  TiltedPath path;
  path.pose = Eigen::Isometry3d::Identity();
  path.pose.linear() = (Eigen::AngleAxisd(25.0 * M_PI / 180.0, Eigen::Vector3d::UnitX()) *
                        Eigen::AngleAxisd(-20.0 * M_PI / 180.0, Eigen::Vector3d::UnitY()))
                           .toRotationMatrix();
  path.pose.translation() = Eigen::Vector3d(0.05, -0.08, -0.15);
  path.step << 3e-3, -2e-3, 4e-3, 0.2 * M_PI / 180.0, -0.1 * M_PI / 180.0, 0.3 * M_PI / 180.0;
  return path;
}

TEST(PlaneDepthEstimatorTest, StartsAtTheDesiredPlaneAndReturnsThereOnReset) {
  const Intrinsics k = ThesisCamera();
  PlaneDepthEstimator estimator(k, kDesiredDepth);
  EXPECT_TRUE(estimator.plane().isApprox(Eigen::Vector3d(0.0, 0.0, 1.0 / kDesiredDepth)));
  DepthImage depth(k.height, k.width);
  estimator.FillDepth(depth);
  EXPECT_NEAR(depth.minCoeff(), kDesiredDepth, 1e-12);
  EXPECT_NEAR(depth.maxCoeff(), kDesiredDepth, 1e-12);

  TiltedPath path = MakeTiltedPath();
  GrayImage gray;
  DepthImage truth;
  for (int i = 0; i < 5; ++i) {
    RenderPlanarTexture(k, kDesiredDepth, path.pose, &gray, &truth);
    estimator.Update(gray, i == 0 ? Vector6d::Zero() : path.step);
    path.pose = path.pose * ExpMap(path.step, 1.0);
  }
  EXPECT_FALSE(estimator.plane().isApprox(Eigen::Vector3d(0.0, 0.0, 1.0 / kDesiredDepth), 1e-3));
  estimator.Reset();
  EXPECT_TRUE(estimator.plane().isApprox(Eigen::Vector3d(0.0, 0.0, 1.0 / kDesiredDepth)));
}

TEST(PlaneDepthEstimatorTest, ConvergesToTheSceneDepthOfATiltedCameraThatMoves) {
  const Intrinsics k = ThesisCamera();
  PlaneDepthEstimator estimator(k, kDesiredDepth);
  TiltedPath path = MakeTiltedPath();
  GrayImage gray;
  DepthImage truth;
  DepthImage estimated(k.height, k.width);
  estimator.FillDepth(estimated);
  RenderPlanarTexture(k, kDesiredDepth, path.pose, &gray, &truth);
  // The constant Z* is far off there: the estimate has something to learn.
  const double initial_error = WorstRelativeDepthError(estimated, truth);
  EXPECT_GT(initial_error, 0.3);
  double final_error = initial_error;
  for (int i = 0; i < 30; ++i) {
    RenderPlanarTexture(k, kDesiredDepth, path.pose, &gray, &truth);
    // Each image comes with the step that brought the camera there from the one before.
    estimator.Update(gray, i == 0 ? Vector6d::Zero() : path.step);
    estimator.FillDepth(estimated);
    final_error = WorstRelativeDepthError(estimated, truth);
    path.pose = path.pose * ExpMap(path.step, 1.0);
  }
  // The linearisation of each pair leaves a few percent at the image corners (measured 5.8 %).
  EXPECT_LT(final_error, 0.08) << "initial " << initial_error;
}

TEST(PlaneDepthEstimatorTest, APureRotationLeavesThePlaneWhereTheStepTakesIt) {
  // No translation, no depth information: the estimate only turns with the camera (θ' = Rᵀθ), so
  // the depth it gives stays what the starting plane gives in the rotated camera.
  const Intrinsics k = ThesisCamera();
  PlaneDepthEstimator estimator(k, kDesiredDepth);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  Vector6d step = Vector6d::Zero();
  step.tail<3>() << 0.3 * M_PI / 180.0, -0.2 * M_PI / 180.0, 0.5 * M_PI / 180.0;
  GrayImage gray;
  DepthImage truth;
  DepthImage estimated(k.height, k.width);
  for (int i = 0; i < 10; ++i) {
    RenderPlanarTexture(k, kDesiredDepth, pose, &gray, &truth);
    estimator.Update(gray, i == 0 ? Vector6d::Zero() : step);
    if (i < 9) pose = pose * ExpMap(step, 1.0);
  }
  estimator.FillDepth(estimated);
  EXPECT_LT(WorstRelativeDepthError(estimated, truth), 1e-3);
}

}  // namespace
}  // namespace pvsim::vision
