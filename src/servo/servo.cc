#include "servo/servo.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/errors.h"

namespace pvsim::servo {

Servo::Servo(const vision::FeatureSpec& features, const control::ControlSpec& control,
             const ScheduleSpec& schedule, const Intrinsics& intrinsics, double desired_depth,
             const std::string& file, bool filter_noise)
    : feature_(vision::MakeFeature(features, intrinsics, desired_depth)),
      law_(control::MakeControlLaw(control, file)),
      schedule_(schedule),
      phase_switch_iteration_(control::GainPhaseSwitch(control)),
      late_gains_when_sharp_(schedule.late_gains_when_sharp),
      compensate_latency_(control.latency_compensation),
      filter_noise_(filter_noise),
      max_linear_speed_(control.max_linear_speed),
      max_angular_speed_(control.max_angular_speed_deg / kRadToDeg),
      desired_depth_value_(desired_depth),
      // At most half the way each period: a rate beyond 2/T would overshoot.
      approach_rate_(std::min(kApproachGain, 0.5 / control.period)),
      approach_update_cap_(schedule.stage_max_iterations) {
  // The surround is the blurred stages' defence against light changes; under constant light it
  // only narrows the basin (thesis-1 stalls with it), so it follows the compensation.
  const bool compensated = features.illumination != vision::IlluminationModel::kNone;
  const double surround_ratio =
      compensated ? schedule.surround_ratio : vision::BlurredFeature::kNoSurround;
  for (const double sigma : schedule.blur_sigma_px) {
    stage_features_.push_back(
        sigma > 0.0 ? vision::MakeBlurredFeature(features, intrinsics, desired_depth, sigma,
                                                 schedule.block_per_sigma, surround_ratio,
                                                 schedule.normalize_contrast)
                    : nullptr);
  }
  // The servo reads e, H and g; L only when a caller asks through feature() (the Python binding),
  // computed then from the last Update's images, so the sharp stage's fused update need not store
  // it every iteration.
  feature_->DeferInteraction(true);
  active_feature_ = feature_.get();
  if (filter_noise_) filter_ = PoseFilter(feature_->dimension());
  if (features.depth == vision::DepthMode::kEstimated) {
    depth_estimator_ = std::make_unique<vision::PlaneDepthEstimator>(intrinsics, desired_depth);
    estimated_depth_ = DepthImage::Constant(intrinsics.height, intrinsics.width, desired_depth);
    // I* is taken at the desired pose, where the target is fronto-parallel at Z*.
    desired_depth_ = estimated_depth_;
  }
  if (features.robust == vision::RobustEstimator::kTukey) {
    Eigen::Index largest = feature_->dimension();
    for (const auto& stage : stage_features_) {
      if (stage) largest = std::max<Eigen::Index>(largest, stage->dimension());
    }
    weighting_ = std::make_unique<vision::TukeyWeighting>(largest, features.robust_min_scale);
    robust_refits_ = features.robust_refits;
  }
  if (compensated) {
    const int degree = vision::GainFieldDegree(features.illumination);
    // A robust servo fits its gain field robustly too: an occluder's pixels would otherwise bias
    // the gain divided out of the whole view (docs/camera.md#auto-gain).
    const int gain_refits = weighting_ ? kRobustGainFieldRefits : 0;
    compensation_ = std::make_unique<vision::IlluminationCompensation>(
        intrinsics, degree, features.border, gain_refits, features.robust_min_scale);
    // At a blurred stage a polynomial gain field would absorb the image itself (little but its
    // low frequencies is left), so those stages divide out one constant gain only.
    blurred_compensation_ = std::make_unique<vision::IlluminationCompensation>(
        intrinsics, 0, features.border, gain_refits, features.robust_min_scale);
    compensated_ = GrayImage::Zero(intrinsics.height, intrinsics.width);
  }
  // A camera too small for the search is as a view the registration finds nothing in: the whole
  // schedule runs.
  if (schedule.registration && vision::PlaneRegistration::SupportedCamera(intrinsics)) {
    // Under compensated light the registration divides out the light's smooth gain field too.
    registrar_ =
        std::make_unique<vision::PlaneRegistration>(intrinsics, desired_depth, compensated);
    registering_ = true;
    while (schedule.blur_sigma_px[handover_stage_] > kHandoverSigmaPx) ++handover_stage_;
  }
}

Servo::~Servo() = default;

void Servo::SetDesired(const vision::Frame& desired) {
  PVSIM_THROW_UNLESS(desired.gray != nullptr, "SetDesired without an image");
  desired_ = desired;
  if (depth_estimator_) desired_.depth = &desired_depth_;
  if (registrar_) registrar_->SetDesired(*desired.gray);
  BeginStage();
}

void Servo::Reset() {
  schedule_.Reset();
  law_->BeginStage(schedule_.final_stage());
  filter_.Reset();
  if (depth_estimator_) depth_estimator_->Reset();
  registering_ = registrar_ != nullptr;
  registrations_ = 0;
  approach_updates_ = 0;
  registration_ = vision::PlaneRegistrationResult{};
  BeginStage();
}

namespace {
// The transform of a camera step (translation, θu) from one frame to the next.
Eigen::Isometry3d StepTransform(const Vector6d& step) {
  Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
  motion.linear() = RotationFromThetaU(step.tail<3>());
  motion.translation() = step.head<3>();
  return motion;
}

bool Within(const Eigen::Isometry3d& pose, double metres, double radians) {
  return pose.translation().norm() < metres &&
         ThetaUFromRotation(pose.linear()).norm() < radians;
}
}  // namespace

bool Servo::Followable(const vision::PlaneRegistrationResult& registration) {
  return registration.correlation >= kMinRegistrationCorrelation &&
         registration.overlap >= kMinRegistrationOverlap;
}

bool Servo::UpdateRegistration(const vision::Frame& current, const Vector6d& frame_step) {
  if (registrations_ > 0) current_T_goal_ = StepTransform(frame_step).inverse() * current_T_goal_;
  if (registrations_ > 0 && !Within(current_T_goal_, kArrivedM, kArrivedRad)) {
    // A move the arm cannot finish (out of reach, held by a limit or a singularity) gives way to
    // the stages after a stage's cap of updates; the stop rules judge it from there.
    if (++approach_updates_ >= approach_update_cap_) {
      HandOver(handover_stage_);
      return false;
    }
    return approach_updates_ != kGoalCheckUpdate || CheckGoal(current);
  }
  approach_updates_ = 0;
  // Arrived: what is left is small, so a refinement from the pose followed suffices unless the
  // motion went astray.
  if (registrations_ > 0) registration_ = registrar_->Refine(*current.gray, current_T_goal_);
  if (registrations_ == kMaxRegistrations) {
    // The last check: near enough, the fine stages; else registrations that keep moving the goal
    // (a target that is not the plane they model, as a relief) are not trusted to have brought
    // the camera into the fine stages' basin, and the whole schedule runs.
    const bool near = Followable(registration_) &&
                      Within(registration_.current_T_desired, kHandoverM, kHandoverRad);
    HandOver(near ? handover_stage_ : 0);
    return false;
  }
  // Not found from the start: the whole schedule; not found again on arrival: the pose reached
  // is kept.
  if (registrations_ == 0) return RegisterAnew(current, 0);
  if (!Followable(registration_)) return RegisterAnew(current, handover_stage_);
  ++registrations_;
  return FollowRegistration();
}

bool Servo::CheckGoal(const vision::Frame& current) {
  if (registrations_ == kMaxRegistrations) return true;
  const vision::PlaneRegistrationResult check =
      registrar_->Refine(*current.gray, current_T_goal_);
  const double shift_m =
      (check.current_T_desired.translation() - current_T_goal_.translation()).norm();
  const double allowed_m =
      std::max(kMaxGoalShiftShare * current_T_goal_.translation().norm(), kMinGoalShiftM);
  // The goal holds: the camera keeps following it as the steps moved it.
  if (Followable(check) && shift_m <= allowed_m) return true;
  // It does not: a search from this view replaces it when it finds a pose that correlates better
  // than the registration followed. Else the camera follows on: on a repeating pattern or a sparse
  // one, a roughly right goal's refinement can wander or fail from a view on the way, and following
  // the goal to the end brings the camera near enough for the next registration to be right.
  const vision::PlaneRegistrationResult found = registrar_->Register(*current.gray);
  if (!Followable(found) || found.correlation <= registration_.correlation) return true;
  registration_ = found;
  ++registrations_;
  return FollowRegistration();
}

bool Servo::RegisterAnew(const vision::Frame& current, int stage_if_not_found) {
  registration_ = registrar_->Register(*current.gray);
  ++registrations_;
  if (!Followable(registration_)) {
    HandOver(stage_if_not_found);
    return false;
  }
  return FollowRegistration();
}

bool Servo::FollowRegistration() {
  current_T_goal_ = registration_.current_T_desired;
  approach_updates_ = 0;
  if (Within(current_T_goal_, kHandoverM, kHandoverRad)) {
    HandOver(handover_stage_);
    return false;
  }
  return true;
}

void Servo::HandOver(int stage) {
  registering_ = false;
  schedule_.SkipTo(stage);
  law_->BeginStage(schedule_.final_stage());
  BeginStage();
}

Vector6d Servo::ApproachTwist() const {
  // The goal where the camera is now: it moved by unseen_step_ since the frame.
  const Eigen::Isometry3d goal = StepTransform(unseen_step_).inverse() * current_T_goal_;
  // The point the desired camera looks at, P* = (0, 0, Z*) of its frame, is seen here at P; the
  // twist moves P along a straight line to (0, 0, Z*) of this frame (Ṗ = −v − ω × P = −g (P − P*))
  // while the camera turns to the desired orientation: a line between two points of the view
  // keeps the target's middle in view, where a straight path of the camera may lose it.
  const Eigen::Vector3d ahead(0.0, 0.0, desired_depth_value_);
  const Eigen::Vector3d seen = goal * ahead;
  Vector6d twist;
  twist.tail<3>() = approach_rate_ * ThetaUFromRotation(goal.linear());
  twist.head<3>() = approach_rate_ * (seen - ahead) - twist.tail<3>().cross(seen);
  const double scale = std::max({1.0, twist.head<3>().norm() / max_linear_speed_,
                                 twist.tail<3>().norm() / max_angular_speed_});
  return twist / scale;
}

void Servo::BeginStage() {
  PVSIM_THROW_UNLESS(desired_.gray != nullptr, "the servo has no desired image");
  vision::Feature* blurred = stage_features_[schedule_.stage()].get();
  active_feature_ = blurred ? blurred : feature_.get();
  active_feature_->SetDesired(desired_);
}

void Servo::ComputeFeatures(const vision::Frame& current) {
  vision::Frame frame = current;
  if (depth_estimator_) frame.depth = &estimated_depth_;
  if (compensation_) {
    vision::IlluminationCompensation& fit =
        schedule_.sigma_px() > 0.0 ? *blurred_compensation_ : *compensation_;
    fit.Compensate(*current.gray, *desired_.gray, compensated_);
    frame.gray = &compensated_;
  }
  active_feature_->Update(frame);
  const Eigen::VectorXd& e = active_feature_->error();
  if (!weighting_) {
    error_norm_ = e.norm();
    return;
  }
  weighting_->Fit(active_feature_->interaction(), e, robust_refits_, &weighted_H_, &weighted_g_);
  error_norm_ = weighting_->WeightedNorm(e);
}

void Servo::Update(const vision::Frame& current, const Vector6d& previous_step,
                   const Vector6d& frame_step, const Vector6d& unseen_step) {
  unseen_step_ = unseen_step;
  if (depth_estimator_) {
    depth_estimator_->Update(*current.gray, previous_step);
    depth_estimator_->FillDepth(estimated_depth_);
  }
  const bool was_registering = registering_;
  if (registering_ && UpdateRegistration(current, frame_step)) {
    // On the move: the features of the first stage for the log and the stop rules, whose
    // progress is judged anew every update until the stages take over.
    ComputeFeatures(current);
    phase_began_ = true;
    law_iteration_ = 0;
    return;
  }
  ComputeFeatures(current);
  phase_began_ = was_registering;
  if (was_registering) {
    schedule_.Advance(error_norm_, Vector6d::Zero());  // the handover stage's first update
  } else if (schedule_.Advance(error_norm_, previous_step)) {
    BeginStage();
    ComputeFeatures(current);
    schedule_.Advance(error_norm_, Vector6d::Zero());
    law_->BeginStage(schedule_.final_stage());
    phase_began_ = true;
  }
  const bool two_phases = phase_switch_iteration_ >= 0;
  law_iteration_ = schedule_.stage_iteration() - 1;
  if (late_gains_when_sharp_ && two_phases && schedule_.final_stage() &&
      schedule_.stage_count() > 1) {
    law_iteration_ += phase_switch_iteration_;
  }
  phase_began_ = phase_began_ || (two_phases && law_iteration_ == phase_switch_iteration_);
  if (Filtering()) {
    if (phase_began_) filter_.Reset();
    filter_.Update(active_feature_->features(), active_feature_->interaction(),
                   active_feature_->hessian(), active_feature_->gradient(),
                   error_norm_ * error_norm_, frame_step);
  }
}

Vector6d Servo::ComputeTwist() {
  if (registering_) return ApproachTwist();
  if (Filtering())
    return law_->ComputeTwistForCorrection(filter_.estimate(), error_norm_, law_iteration_);
  if (!compensate_latency_ || unseen_step_.isZero(0.0))
    return law_->ComputeTwist(hessian(), gradient(), error_norm_, law_iteration_);
  // c = H⁻¹g grows by a step u: the correction at the pose of now is H⁻¹(g + H u).
  return law_->ComputeTwist(hessian(), Vector6d(gradient() + hessian() * unseen_step_), error_norm_,
                            law_iteration_);
}

double Servo::error_rms() const {
  return error_norm_ / std::sqrt(std::max<Eigen::Index>(1, active_feature_->error().size()));
}

Vector6d Servo::GaussNewtonCorrection() const {
  if (Filtering()) return filter_.estimate();
  return hessian().ldlt().solve(gradient());
}

double Servo::ImageCorrelation() const {
  const Eigen::VectorXd& s = active_feature_->features();
  const Eigen::VectorXd& s_star = active_feature_->desired_features();
  const double mean = s.mean();
  const double star_mean = s_star.mean();
  double cross = 0.0;
  double own = 0.0;
  double star = 0.0;
  for (Eigen::Index i = 0; i < s.size(); ++i) {
    const double a = s[i] - mean;
    const double b = s_star[i] - star_mean;
    cross += a * b;
    own += a * a;
    star += b * b;
  }
  if (Filtering()) {
    // Noise in s and s* lowers their correlation even at the goal; without it (Spearman's
    // correction for attenuation) the variance of s loses the frame noise measured between frames,
    // and that of s* what the fit's residual leaves beyond it (at most as much: I* is one exposure
    // or the mean of several). A far local minimum's residual is mostly not noise, hence the bound.
    const double count = static_cast<double>(s.size());
    const double frame_noise = filter_.frame_noise_variance();
    const double desired_noise =
        std::clamp(filter_.residual_variance() - frame_noise, 0.0, frame_noise);
    own -= std::min(count * frame_noise, 0.5 * own);
    star -= std::min(count * desired_noise, 0.5 * star);
    return own > 0.0 && star > 0.0 ? std::min(1.0, cross / std::sqrt(own * star)) : 0.0;
  }
  return own > 0.0 && star > 0.0 ? cross / std::sqrt(own * star) : 0.0;
}

}  // namespace pvsim::servo
