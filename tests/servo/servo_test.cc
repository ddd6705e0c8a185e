// Tests of the Servo on an analytic textured plane: its estimate of the pose error, the order of
// the scale-space stages and of the gain schedule's phases, and no allocation per update.
#define EIGEN_RUNTIME_NO_MALLOC
#include "servo/servo.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "core/errors.h"
#include "core/types.h"
#include "support/allocation_guard.h"
#include "vision/planar_texture.h"

PVSIM_INSTALL_ALLOCATION_COUNTER();

namespace pvsim::servo {
namespace {

constexpr double kDesiredDepth = 0.8;  // m, Z*

Intrinsics SmallCamera() { return Intrinsics::FromFovy(160, 120, 2.0 * std::atan(60.0 / 435.0)); }

// I* (the plane seen from the desired camera) and I from the camera at c*Tc.
struct Views {
  GrayImage desired, current;
  DepthImage desired_depth, current_depth;
  vision::Frame desired_frame, current_frame;
  Eigen::Isometry3d cstar_T_c;

  Views(const Intrinsics& k, const Eigen::Isometry3d& cstar_T_c) : cstar_T_c(cstar_T_c) {
    vision::testing::RenderPlanarTexture(k, kDesiredDepth, Eigen::Isometry3d::Identity(), &desired,
                                         &desired_depth);
    vision::testing::RenderPlanarTexture(k, kDesiredDepth, cstar_T_c, &current, &current_depth);
    desired_frame = vision::Frame{&desired, nullptr, k};
    current_frame = vision::Frame{&current, nullptr, k};
  }

  // A servo with I* set.
  std::unique_ptr<Servo> MakeServo(const ScheduleSpec& schedule,
                                   const control::ControlSpec& control = {},
                                   const vision::FeatureSpec& features = {},
                                   bool filter_noise = false) const {
    auto servo = std::make_unique<Servo>(features, control, schedule, desired_frame.intrinsics,
                                         kDesiredDepth, "spec", filter_noise);
    servo->SetDesired(desired_frame);
    return servo;
  }
};

// The stages of `blur_sigma_px`, each but the last ended after `stage_max_iterations` updates.
// The stages alone (registration tests turn it on).
ScheduleSpec Stages(std::vector<double> blur_sigma_px, int stage_max_iterations = 250) {
  ScheduleSpec schedule;
  schedule.registration = false;
  schedule.blur_sigma_px = std::move(blur_sigma_px);
  schedule.stage_max_iterations = stage_max_iterations;
  return schedule;
}

Eigen::Isometry3d Translated(double x, double y, double z) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(x, y, z);
  return pose;
}

// A step larger than schedule.switch_step_mm and _deg, so that only the stage cap ends a stage.
const Vector6d kLargeStep = Vector6d::Constant(0.01);

TEST(ServoTest, AtTheGoalTheImagesMatchAndTheCorrectionVanishes) {
  const Intrinsics k = SmallCamera();
  const Views views(k, Eigen::Isometry3d::Identity());
  const std::unique_ptr<Servo> made = views.MakeServo(Stages({0.0}));
  Servo& servo = *made;
  servo.Update(views.current_frame, Vector6d::Zero());
  EXPECT_EQ(servo.error_norm(), 0.0);
  EXPECT_NEAR(servo.ImageCorrelation(), 1.0, 1e-12);
  EXPECT_LT(servo.GaussNewtonCorrection().norm(), 1e-12);
  EXPECT_LT(servo.ComputeTwist().norm(), 1e-12);
}

TEST(ServoTest, TheGaussNewtonCorrectionEstimatesASmallPoseError) {
  // The camera 2 mm off along x: the undamped correction, the servo's own estimate, is close
  // to that (the linear model holds at this distance), and the images still correlate highly.
  const Intrinsics k = SmallCamera();
  const Views views(k, Translated(0.002, 0.0, 0.0));
  const std::unique_ptr<Servo> made = views.MakeServo(Stages({0.0}));
  Servo& servo = *made;
  servo.Update(views.current_frame, Vector6d::Zero());
  EXPECT_GT(servo.error_norm(), 0.0);
  const Vector6d correction = servo.GaussNewtonCorrection();
  EXPECT_NEAR(correction.head<3>().norm(), 0.002, 0.0005);
  EXPECT_GT(servo.ImageCorrelation(), 0.9);
  EXPECT_LT(servo.ImageCorrelation(), 1.0);
}

TEST(ServoTest, AStageAtItsCapGivesWayToTheNextWithAFreshLaw) {
  const Intrinsics k = SmallCamera();
  const Views views(k, Translated(0.002, 0.001, 0.0));
  ScheduleSpec schedule = Stages({4.0, 0.0}, 3);
  schedule.block_per_sigma = 1.0;
  const std::unique_ptr<Servo> made = views.MakeServo(schedule);
  Servo& servo = *made;
  const Eigen::Index blurred_dimension = servo.feature().features().size();
  for (int update = 0; update < 3; ++update) {
    servo.Update(views.current_frame, kLargeStep);
    EXPECT_EQ(servo.blur_sigma_px(), 4.0) << update;
    EXPECT_FALSE(servo.final_stage()) << update;
    EXPECT_FALSE(servo.phase_began()) << update;
    EXPECT_EQ(servo.law_iteration(), update);
    servo.ComputeTwist();
  }
  servo.Update(views.current_frame, kLargeStep);
  EXPECT_EQ(servo.blur_sigma_px(), 0.0);
  EXPECT_TRUE(servo.final_stage());
  EXPECT_TRUE(servo.phase_began());
  EXPECT_EQ(servo.law_iteration(), 0);
  EXPECT_GT(servo.error_norm(), 0.0);
  // The blurred stage's features live on a grid of 4 px blocks, the sharp stage's on the pixels.
  EXPECT_GT(servo.feature().features().size(), 4 * blurred_dimension);
  // The last stage ends only by the stop rules.
  for (int update = 0; update < 5; ++update) servo.Update(views.current_frame, kLargeStep);
  EXPECT_TRUE(servo.final_stage());
  EXPECT_EQ(servo.law_iteration(), 5);
  // Reset: the first stage again.
  servo.Reset();
  servo.Update(views.current_frame, Vector6d::Zero());
  EXPECT_EQ(servo.blur_sigma_px(), 4.0);
  EXPECT_EQ(servo.law_iteration(), 0);
}

// schedule.registration with a view that does not correlate with I* (a uniform image): the servo
// does not follow the registration and hands over to the whole schedule from its first stage.
TEST(ServoTest, AnImageThatDoesNotRegisterHandsOverToTheFirstStage) {
  const Intrinsics k = SmallCamera();
  const Views views(k, Translated(0.002, 0.001, 0.0));
  ScheduleSpec schedule = Stages({8.0, 4.0, 0.0});
  schedule.registration = true;
  const std::unique_ptr<Servo> made = views.MakeServo(schedule);
  Servo& servo = *made;
  EXPECT_TRUE(servo.registering());
  EXPECT_FALSE(servo.final_stage());
  const GrayImage uniform = GrayImage::Constant(k.height, k.width, 128.0);
  servo.Update(vision::Frame{&uniform, nullptr, k}, Vector6d::Zero());
  EXPECT_FALSE(servo.registering());
  EXPECT_EQ(servo.registrations(), 1);
  EXPECT_LT(servo.last_registration().correlation, Servo::kMinRegistrationCorrelation);
  EXPECT_EQ(servo.blur_sigma_px(), 8.0);
  EXPECT_TRUE(servo.phase_began());
  EXPECT_EQ(servo.law_iteration(), 0);
  // Reset: registering again.
  servo.Reset();
  EXPECT_TRUE(servo.registering());
  EXPECT_EQ(servo.registrations(), 0);
}

// schedule.registration on the move: at update Servo::kGoalCheckUpdate after a registration the
// goal followed is refined from the view there; the camera does not move (steps of zero), so the
// goal should stay the first view's pose error. Seen again from the same view, it holds and the
// servo follows on without searching. A view from elsewhere (the camera nearer its goal) moves it
// too far: the search from there finds the nearer pose, which correlates better, and that becomes
// the goal. From a view where nothing is found (a uniform image) the goal is kept.
TEST(ServoTest, OnTheMoveAGoalThatDoesNotHoldGivesWayToABetterSearch) {
  const Intrinsics k = SmallCamera();
  const Views far(k, Translated(0.03, -0.02, 0.04));
  const Views near(k, Translated(0.01, -0.01, 0.02));
  ScheduleSpec schedule = Stages({8.0, 4.0, 0.0});
  schedule.registration = true;
  const GrayImage uniform = GrayImage::Constant(k.height, k.width, 128.0);
  const vision::Frame blank{&uniform, nullptr, k};
  enum class Then { kSameView, kNearerView, kBlankView };
  for (const Then then : {Then::kSameView, Then::kNearerView, Then::kBlankView}) {
    const std::unique_ptr<Servo> made = far.MakeServo(schedule);
    Servo& servo = *made;
    servo.Update(far.current_frame, Vector6d::Zero());
    ASSERT_TRUE(servo.registering());
    ASSERT_EQ(servo.registrations(), 1);
    const double first_correlation = servo.last_registration().correlation;
    const double first_goal_m = servo.last_registration().current_T_desired.translation().norm();
    // The goal: the camera's pose error (c T c*), 54 mm and no rotation.
    EXPECT_NEAR(first_goal_m, far.cstar_T_c.translation().norm(), 0.015);
    const vision::Frame& view = then == Then::kSameView     ? far.current_frame
                                : then == Then::kNearerView ? near.current_frame
                                                            : blank;
    for (int update = 1; update < Servo::kGoalCheckUpdate; ++update) {
      servo.Update(view, Vector6d::Zero());
      ASSERT_EQ(servo.registrations(), 1) << "checked before update " << Servo::kGoalCheckUpdate;
    }
    servo.Update(view, Vector6d::Zero());
    EXPECT_TRUE(servo.registering());
    if (then == Then::kNearerView) {
      EXPECT_EQ(servo.registrations(), 2);
      EXPECT_GT(servo.last_registration().correlation, first_correlation);
      EXPECT_NEAR(servo.last_registration().current_T_desired.translation().norm(),
                  near.cstar_T_c.translation().norm(), 2e-3);
    } else {
      EXPECT_EQ(servo.registrations(), 1) << "the goal was replaced";
      EXPECT_EQ(servo.last_registration().correlation, first_correlation);
      EXPECT_EQ(servo.last_registration().current_T_desired.translation().norm(), first_goal_m);
    }
  }
}

// schedule.registration on a camera too small for the search (24 px high): as with a view that
// does not register, the stages run from the first; a camera of 32 px a side registers.
TEST(ServoTest, ACameraTooSmallForTheSearchRunsTheStagesAlone) {
  ScheduleSpec schedule = Stages({4.0, 0.0});
  schedule.registration = true;
  const Intrinsics small = Intrinsics::FromFovy(162, 24, 2.0 * std::atan(12.0 / 435.0));
  EXPECT_FALSE(vision::PlaneRegistration::SupportedCamera(small));
  const Servo stages(vision::FeatureSpec{}, control::ControlSpec{}, schedule, small, kDesiredDepth,
                     "spec");
  EXPECT_FALSE(stages.registering());
  const Intrinsics smallest = Intrinsics::FromFovy(32, 32, 2.0 * std::atan(16.0 / 435.0));
  EXPECT_TRUE(vision::PlaneRegistration::SupportedCamera(smallest));
  const Servo registering(vision::FeatureSpec{}, control::ControlSpec{}, schedule, smallest,
                          kDesiredDepth, "spec");
  EXPECT_TRUE(registering.registering());
}

TEST(ServoTest, ViSPsGainsBeginTheirLatePhaseAtUpdate90) {
  const Intrinsics k = SmallCamera();
  const Views views(k, Translated(0.001, 0.0, 0.0));
  for (const control::GainScheduleKind gains :
       {control::GainScheduleKind::kVisp, control::GainScheduleKind::kFixed}) {
    control::ControlSpec control;
    control.gains = gains;
    const std::unique_ptr<Servo> made = views.MakeServo(Stages({0.0}), control);
    Servo& servo = *made;
    for (int update = 0; update <= 95; ++update) {
      servo.Update(views.current_frame, kLargeStep);
      EXPECT_EQ(servo.law_iteration(), update);
      const bool late_phase_begins = gains == control::GainScheduleKind::kVisp && update == 90;
      EXPECT_EQ(servo.phase_began(), late_phase_begins) << update;
      servo.ComputeTwist();
      // ViSP's μ: 0.01 before update 90, 1e-4 from it on.
      if (gains == control::GainScheduleKind::kVisp) {
        EXPECT_EQ(servo.last_step().mu, update < 90 ? control.mu : 1e-4) << update;
      }
    }
  }
}

TEST(ServoTest, TheSharpStageCanStartInTheLatePhase) {
  const Intrinsics k = SmallCamera();
  const Views views(k, Translated(0.001, 0.0, 0.0));
  ScheduleSpec schedule = Stages({4.0, 0.0}, 2);
  schedule.late_gains_when_sharp = true;
  control::ControlSpec visp;
  visp.gains = control::GainScheduleKind::kVisp;
  const std::unique_ptr<Servo> made = views.MakeServo(schedule, visp);
  Servo& servo = *made;
  servo.Update(views.current_frame, kLargeStep);
  EXPECT_EQ(servo.law_iteration(), 0);
  servo.Update(views.current_frame, kLargeStep);
  servo.Update(views.current_frame, kLargeStep);
  ASSERT_TRUE(servo.final_stage());
  EXPECT_EQ(servo.law_iteration(), 90);
  EXPECT_TRUE(servo.phase_began());
  servo.ComputeTwist();
  EXPECT_EQ(servo.last_step().mu, 1e-4);
}

TEST(ServoTest, UpdatesAndTwistsAllocateNothing) {
  const Intrinsics k = SmallCamera();
  const Views views(k, Translated(0.002, 0.001, 0.0));
  for (const vision::IlluminationModel illumination :
       {vision::IlluminationModel::kNone, vision::IlluminationModel::kQuadratic}) {
    for (const vision::DepthMode depth :
         {vision::DepthMode::kConstant, vision::DepthMode::kEstimated}) {
      // σ = −1: the sharp stage with the noise filter (control.noise_filter), which also reads L;
      // σ = −2: the sharp stage with the robust weighting (features.robust), which does too.
      for (const double sigma : {4.0, 0.0, -1.0, -2.0}) {
        const bool filter_noise = sigma == -1.0;
        vision::FeatureSpec features;
        features.illumination = illumination;
        features.depth = depth;
        if (sigma == -2.0) features.robust = vision::RobustEstimator::kTukey;
        const std::unique_ptr<Servo> made =
            views.MakeServo(sigma > 0.0 ? Stages({sigma, 0.0}) : Stages({0.0}),
                            control::ControlSpec{}, features, filter_noise);
        Servo& servo = *made;
        servo.Update(views.current_frame, kLargeStep);  // warm-up
        servo.ComputeTwist();
        pvsim::testing::AllocationGuard guard;
        for (int update = 0; update < 3; ++update) {
          servo.Update(views.current_frame, kLargeStep);
          servo.ComputeTwist();
          servo.GaussNewtonCorrection();
          servo.ImageCorrelation();
        }
        EXPECT_EQ(guard.allocations(), 0)
            << ToString(illumination) << " " << ToString(depth) << " sigma " << sigma;
        EXPECT_EQ(servo.blur_sigma_px(), std::max(sigma, 0.0));
      }
    }
  }
}

}  // namespace
}  // namespace pvsim::servo
