// Servo: the features of each scale-space stage, the illumination compensation, the scale schedule
// and the control law behind one object fed one image per iteration (as ViSP's vpServo holds the
// features, s* and the law of a task).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "control/control_law.h"
#include "core/types.h"
#include "servo/pose_filter.h"
#include "servo/scale_schedule.h"
#include "vision/blurred_feature.h"
#include "vision/feature.h"
#include "vision/feature_factory.h"
#include "vision/frame.h"
#include "vision/illumination_compensation.h"
#include "vision/plane_depth_estimator.h"
#include "vision/plane_registration.h"
#include "vision/robust_weighting.h"

namespace pvsim::servo {

/// A photometric visual servo: given I* once and I every iteration, the camera twist that moves I
/// towards I*. It knows nothing of the robot or of the true pose. The constructor sizes
/// everything; Update and ComputeTwist allocate nothing.
///
/// @code
///   servo.SetDesired(desired);            // I* (kept by the caller): s* of the first stage
///   servo.Update(current, Vector6d::Zero());
///   while (...) {
///     v_c = servo.ComputeTwist();         // move the camera by v_c over one period T
///     servo.Update(current, v_c * T);     // the next image, and the step just commanded
///   }
/// @endcode
///
/// Update computes s, e, L, H and g of I (compensated, blurred as the stage says) and moves the
/// scale space to its next stage when the servo is done with the current one: s* and the features
/// are then recomputed and the law restarts.
class Servo {
 public:
  /// The most weighted refits of the gain field a robust, compensated servo makes each frame: the
  /// plain fit is biased by an occluder's pixels, and from that start a planar field under a 30 %
  /// plate takes about ten to settle (tests/vision/illumination_compensation_test.cc).
  static constexpr int kRobustGainFieldRefits = 10;
  /// schedule.registration: the stages take over from the registered pose at the first of σ at
  /// most this (px), whose basin holds the registration's error.
  static constexpr double kHandoverSigmaPx = 4.0;
  /// The pose-based move to the registered pose at this rate (1/s; at most 0.5/control.period):
  /// ω = g·θu, and the target's middle moves straight to the image centre; saturated as the law's
  /// twists. A move not done after schedule.stage_max_iterations updates hands over.
  static constexpr double kApproachGain = 5.0;
  /// The camera has arrived at the registered pose when the step left is below these; it then
  /// registers again from there.
  static constexpr double kArrivedM = 2e-3;
  static constexpr double kArrivedRad = 0.2 / kRadToDeg;
  /// A registration that leaves less than these to move hands over at once.
  static constexpr double kHandoverM = 5e-3;
  static constexpr double kHandoverRad = 0.5 / kRadToDeg;
  /// Registrations at most an episode; a registration below this correlation, or seeing less of
  /// I* than this share, is not followed. From the texture benchmark's hardest starts the right
  /// ones correlate above 0.97 over 55-94 % of I*; one that is roughly right (0.8-0.9) still
  /// brings the camera near enough for the next registration to be right.
  static constexpr int kMaxRegistrations = 3;
  static constexpr double kMinRegistrationCorrelation = 0.8;
  static constexpr double kMinRegistrationOverlap = 0.5;
  /// On the move, at this update after a registration (but the last an episode allows), the goal
  /// followed is refined from the view where the steps put it. The goal holds when that
  /// refinement follows and moves it by at most kMaxGoalShiftShare of the distance left
  /// (kMinGoalShiftM at least). When it does not, the registration may have matched a part of I*
  /// that the views on its path do not: the search runs from the view there, and a pose it finds
  /// that correlates better than the registration followed becomes the goal.
  static constexpr int kGoalCheckUpdate = 8;
  static constexpr double kMaxGoalShiftShare = 0.1;
  static constexpr double kMinGoalShiftM = 0.01;

  /// Builds the sharp features, the blurred ones of each stage, the compensation and the law.
  /// `desired_depth` is Z* (m); `file` is named in the law's input errors. With `filter_noise`
  /// the sharp stage's law acts on the PoseFilter's estimate of the correction rather than on
  /// each frame's own (for a noisy camera).
  /// @throws InputError when a features, control or schedule value does not fit the camera.
  Servo(const vision::FeatureSpec& features, const control::ControlSpec& control,
        const ScheduleSpec& schedule, const Intrinsics& intrinsics, double desired_depth,
        const std::string& file, bool filter_noise = false);
  ~Servo();
  Servo(const Servo&) = delete;
  Servo& operator=(const Servo&) = delete;

  /// I* and its depth (null: the features' constant depth); the images must outlive the servo's
  /// use of them. Computes s* of the stage in force.
  void SetDesired(const vision::Frame& desired);
  /// Back to the first stage and a fresh law, with s* of that stage (a new episode starts).
  void Reset();
  /// The features of `current` at the stage in force, then the schedule: a stage the servo is
  /// done with gives way to the next. `previous_step` is the camera step commanded last (v·T in
  /// m, ω·T in rad; zero at the start); `frame_step` the camera's motion between the last frame's
  /// capture and this one's, as the arm measures it (the same as previous_step for a camera that
  /// follows its twist and a frame captured the instant it is used; not with a frame delay).
  /// The noise filter follows frame_step; the schedule and the depth estimate the commanded step.
  /// `unseen_step` is the camera's motion since this frame's capture, which the frame does not
  /// show yet (zero without latency): with control.latency_compensation the law's correction is
  /// moved by it. (Moving the noise filter's estimate too was measured worse: docs/camera.md.)
  void Update(const vision::Frame& current, const Vector6d& previous_step,
              const Vector6d& frame_step, const Vector6d& unseen_step);
  void Update(const vision::Frame& current, const Vector6d& previous_step) {
    Update(current, previous_step, previous_step, Vector6d::Zero());
  }
  /// The law's camera twist (v m/s, ω rad/s, camera frame) from the last Update.
  Vector6d ComputeTwist();

  /// ‖e‖ of the last Update, and its RMS per feature (gray levels); with features.robust, the
  /// weighted norm √(Σ wᵢeᵢ²), the error of the problem the servo solves.
  double error_norm() const { return error_norm_; }
  double error_rms() const;
  /// The undamped Gauss–Newton correction H⁻¹Lᵀe of the last Update: the servo's own estimate of
  /// the pose error left (m, rad); with the noise filter at work, its estimate over frames.
  Vector6d GaussNewtonCorrection() const;
  /// The noise filter is at work (filter_noise, at the sharp stage), has settled, and its
  /// estimate of the correction is indistinguishable from 0 at its own uncertainty.
  bool CorrectionWithinNoise() const {
    return Filtering() && filter_.settled() && filter_.EstimateWithinNoise();
  }
  /// The noise filter is at work and has not settled yet.
  bool NoiseFilterSettling() const { return Filtering() && !filter_.settled(); }
  /// The noise filter's gain at the last Update (1 when it is not at work).
  double noise_filter_gain() const { return Filtering() ? filter_.gain() : 1.0; }
  /// Zero-mean normalised cross-correlation of s and s* (0 when either is flat): 1 when the
  /// images match up to a gain and an offset of the light. With the noise filter at work, corrected
  /// for the image noise's share of their variances.
  double ImageCorrelation() const;

  /// The features or the gains changed at the last Update (a scale-space stage or the gain
  /// schedule's phase began), so progress is judged anew from there.
  bool phase_began() const { return phase_began_; }
  /// The sharp stage, the last, is in force (not during the registration's move).
  bool final_stage() const { return !registering_ && schedule_.final_stage(); }
  /// schedule.registration: the camera is on its pose-based move to a registered pose.
  bool registering() const { return registering_; }
  /// The registrations counted against kMaxRegistrations since the episode began (a search after a
  /// failed check counts when its pose becomes the goal), and the last one's result.
  int registrations() const { return registrations_; }
  const vision::PlaneRegistrationResult& last_registration() const { return registration_; }
  /// The blur of the stage in force, px (0: the sharp image).
  double blur_sigma_px() const { return schedule_.sigma_px(); }
  /// The iteration of the gain schedule in the current phase (what the law is given).
  int law_iteration() const { return law_iteration_; }
  /// The gains of the law's last twist.
  const control::ControlStep& last_step() const { return law_->last_step(); }
  /// The features of the stage in force. The sharp stage's L is computed when interaction() asks
  /// for it (vision::Feature::DeferInteraction), from the last Update's images, which must still
  /// hold that frame.
  const vision::Feature& feature() const { return *active_feature_; }

 private:
  // s* at the blur of the schedule's current stage.
  void BeginStage();
  // s, e, L, H, g of `current` (compensated, then blurred as the stage says), error_norm_, and
  // with the robust weighting its weights, H and g.
  void ComputeFeatures(const vision::Frame& current);
  // H and g the law acts on: the weighted ones with features.robust, else the feature's.
  const Matrix6d& hessian() const { return weighting_ ? weighted_H_ : active_feature_->hessian(); }
  const Vector6d& gradient() const { return weighting_ ? weighted_g_ : active_feature_->gradient(); }
  // The noise filter acts at the sharp stage only: the blurred stages see less noise, and their
  // ends are judged on the steps the law commands.
  bool Filtering() const { return filter_noise_ && final_stage(); }
  // schedule.registration: follows the registered pose with the camera's measured motion, and
  // registers anew when the camera has arrived; false once the stages take over.
  bool UpdateRegistration(const vision::Frame& current, const Vector6d& frame_step);
  // The check on the move (kGoalCheckUpdate); false when the new goal is near enough to hand over.
  bool CheckGoal(const vision::Frame& current);
  // A new search from the view `current`; false when it handed over to the stages, at
  // `stage_if_not_found` if the search found nothing to follow.
  bool RegisterAnew(const vision::Frame& current, int stage_if_not_found);
  // Moves to registration_'s pose; false when that is near enough to hand over at once.
  bool FollowRegistration();
  // The registration correlates and overlaps enough to be followed.
  static bool Followable(const vision::PlaneRegistrationResult& registration);
  // The stages take over at `stage`.
  void HandOver(int stage);
  // The pose-based twist towards the registered pose.
  Vector6d ApproachTwist() const;

  std::unique_ptr<vision::Feature> feature_;  // the sharp stage's
  std::unique_ptr<control::ControlLaw> law_;
  // Per stage of the schedule, its blurred features on their own grid (null for σ = 0, which is
  // feature_), and the current stage's.
  std::vector<std::unique_ptr<vision::BlurredFeature>> stage_features_;
  vision::Feature* active_feature_ = nullptr;
  std::unique_ptr<vision::IlluminationCompensation> compensation_;  // null: features see I itself
  std::unique_ptr<vision::IlluminationCompensation> blurred_compensation_;  // one gain
  GrayImage compensated_;  // height x width: I with the fitted gain field divided out
  // features.depth: estimated: the plane, the depth it gives I (height x width), and I*'s (Z*).
  std::unique_ptr<vision::PlaneDepthEstimator> depth_estimator_;
  DepthImage estimated_depth_;
  DepthImage desired_depth_;
  // features.robust: the weights of e and the H = LᵀWL, g = LᵀWe they give (null: none).
  std::unique_ptr<vision::TukeyWeighting> weighting_;
  Matrix6d weighted_H_ = Matrix6d::Zero();
  Vector6d weighted_g_ = Vector6d::Zero();
  int robust_refits_ = 0;
  ScaleSchedule schedule_;
  vision::Frame desired_;
  // The gain schedule's late phase starts at this law iteration (control::GainPhaseSwitch; < 0:
  // one phase only); the sharp stage after coarse ones starts there when the schedule says so.
  int phase_switch_iteration_;
  bool late_gains_when_sharp_;
  bool compensate_latency_;
  bool filter_noise_;
  PoseFilter filter_;
  Vector6d unseen_step_ = Vector6d::Zero();  // the camera's motion since the frame's capture
  // schedule.registration (null: off), the desired camera's registered pose in the frame of the
  // last image, the handover stage and the speed limits of the move.
  std::unique_ptr<vision::PlaneRegistration> registrar_;
  vision::PlaneRegistrationResult registration_;
  Eigen::Isometry3d current_T_goal_ = Eigen::Isometry3d::Identity();
  int handover_stage_ = 0;
  bool registering_ = false;
  int registrations_ = 0;
  double max_linear_speed_;
  double max_angular_speed_;
  double desired_depth_value_;  // Z* (m)
  double approach_rate_;        // kApproachGain, at most 0.5 / control.period
  int approach_update_cap_;     // schedule.stage_max_iterations
  int approach_updates_ = 0;    // since the last registration
  double error_norm_ = 0.0;
  int law_iteration_ = 0;
  bool phase_began_ = false;
};

}  // namespace pvsim::servo
