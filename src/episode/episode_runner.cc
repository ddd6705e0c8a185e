// The closed loop of one episode: the plant, the servo fed each frame, the stop rules asked each
// iteration, the log; nothing is allocated per iteration.
#include "episode/episode_runner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

#include "core/errors.h"

namespace pvsim::episode {
namespace {

using Clock = std::chrono::steady_clock;

// The camera's motion from pose `from` to pose `to` as a step of the law (v·T, ω·T in the camera
// frame at `from`: m and θu in rad).
Vector6d CameraStep(const Eigen::Isometry3d& from, const Eigen::Isometry3d& to) {
  Vector6d step;
  step.head<3>() = from.linear().transpose() * (to.translation() - from.translation());
  step.tail<3>() = ThetaUFromRotation(from.linear().transpose() * to.linear());
  return step;
}

double Milliseconds(Clock::time_point from, Clock::time_point to) {
  return std::chrono::duration<double, std::milli>(to - from).count();
}

double Median(std::vector<double>& values, int count) {
  if (count <= 0) return 0.0;
  const auto middle = values.begin() + count / 2;
  std::nth_element(values.begin(), middle, values.begin() + count);
  return *middle;
}

// control.noise_filter: auto filters when the camera adds shot or read noise.
// The noise filter acts on the plain features' correction, so it is not combined with the robust
// weighting: `auto` then leaves it off, `on` is refused.
bool FiltersNoise(const spec::EpisodeSpec& spec) {
  const bool robust = spec.features.robust != vision::RobustEstimator::kNone;
  switch (spec.noise_filter) {
    case servo::NoiseFilterMode::kOn:
      if (robust) {
        throw InputError(spec.source.FileOf("control.noise_filter"), "control.noise_filter",
                         "on is not combined with features.robust (the filter acts on the "
                         "unweighted correction); use off or auto");
      }
      return true;
    case servo::NoiseFilterMode::kOff:
      return false;
    case servo::NoiseFilterMode::kAuto:
      break;
  }
  return !robust && spec.camera_model.AddsNoise();
}

bool PassesCriteria(const PoseErrorReport& error, const spec::PassSpec& pass) {
  return (error.translation_mm.array().abs() <= pass.translation_mm).all() &&
         (error.rotation_deg.array().abs() <= pass.rotation_deg).all();
}

}  // namespace

PoseErrorReport MakePoseErrorReport(const Eigen::Isometry3d& w_T_desired,
                                    const Eigen::Isometry3d& w_T_current) {
  const Eigen::Isometry3d c_star_T_c = world::PoseError(w_T_desired, w_T_current);
  PoseErrorReport report;
  report.translation_mm = c_star_T_c.translation() * 1e3;
  report.rotation_deg = ThetaUFromRotation(c_star_T_c.linear()) * kRadToDeg;
  report.translation_norm_mm = report.translation_mm.norm();
  report.rotation_norm_deg = report.rotation_deg.norm();
  return report;
}

// The stages it builds (scenario, lighting, law, motion) name the spec file in their input errors;
// the handler names where the key was given instead when that was elsewhere (`--set`).
Episode::Episode(const spec::EpisodeSpec& spec, const world::World& world,
                 render::Renderer& renderer) try
    : spec_(spec),
      world_(world),
      renderer_(renderer),
      state_(world),
      scenario_(SolveScenario(spec, world, state_)),
      lighting_(world, spec.lighting, spec.stop.max_iterations * spec.control.period,
                static_cast<std::uint64_t>(spec.seed), spec.source.label()),
      servo_(spec.features, spec.control, spec.schedule, world.intrinsics(), spec.target.depth,
             spec.source.label(), FiltersNoise(spec)),
      motion_(control::MakeMotion(spec.motion, world, spec.source.label())),
      desired_(world.intrinsics().width, world.intrinsics().height),
      current_(world.intrinsics().width, world.intrinsics().height),
      camera_model_(spec.camera_model, world.intrinsics(), static_cast<std::uint64_t>(spec.seed)),
      occluder_(spec.occluder, world.intrinsics(), spec.target.depth, state_.TargetPose(world),
                spec.source.label()),
      log_schema_(world.arm_dof(), world::LightValueNames(world.model()),
                  spec.camera_model.DelaysFrames()),
      log_(log_schema_.names(), spec.stop.max_iterations + 1) {
  world::CurrentLightValues(lighting_.model(), state_.data(), light_values_);
  PVSIM_THROW_UNLESS(static_cast<int>(light_values_.size()) == log_schema_.light_value_count(),
                     light_values_.size(), log_schema_.light_value_count());
  request_.gray = true;
  request_.depth = spec.features.depth == vision::DepthMode::kRendered;
  request_.psf_sigma_px = spec.camera.psf_sigma_px;
  // A free-flying camera has no arm: the arm that follows it by IK (for outside views) lags it
  // and would otherwise cross its view (a link covered 60 % of a thesis-2 frame).
  if (spec.motion.mode == control::MotionMode::kCamera)
    request_.hidden_geoms = world.arm_geom_ids();
  request_.boxes.reserve(1);  // the occluder's, when it is in the scene: no allocation later
  // I* under the scene's nominal lighting (the World's model), at the desired joint angles.
  state_.SetJointPositions(world_, scenario_.desired.q);
  renderer_.Render(world_.model(), state_.data(), world_.camera_id(), request_, desired_);
  camera_model_.ExposeMean(spec.camera_model.DesiredExposures(), desired_.gray,
                           request_.depth ? &desired_.depth : nullptr);
  camera_model_.MarkRestart();
  desired_frame_ = vision::Frame{&desired_.gray, request_.depth ? &desired_.depth : nullptr,
                                 world.intrinsics()};
  current_frame_ = vision::Frame{&current_.gray, request_.depth ? &current_.depth : nullptr,
                                 world.intrinsics()};
  if (spec.camera_model.SpansTime()) {
    const int height = world.intrinsics().height;
    shutter_ = std::make_unique<render::ShutterSchedule>(spec.camera_model, height);
    // Samples come every physics step in dynamic mode, every period in the others.
    const double interval = spec.motion.mode == control::MotionMode::kDynamic
                                ? std::min(world.model()->opt.timestep, spec.control.period)
                                : spec.control.period;
    trace_ = std::make_unique<control::MotionTrace>(
        world, static_cast<int>(std::ceil(shutter_->span_s() / interval)) + 3);
    motion_->SetTrace(trace_.get());
    subframe_ = render::RenderedImages(world.intrinsics().width, height);
    traced_state_.q = world::JointVector::Zero(world.arm_dof());
  }
  if (spec.camera_model.DelaysFrames()) {
    frame_delay_ = std::make_unique<render::FrameDelay>(
        spec.camera_model, world.intrinsics().width, world.intrinsics().height);
  }
  if (spec.camera_model.undistort && spec.camera_model.HasDistortion()) {
    undistorted_desired_ = GrayImage::Zero(world.intrinsics().height, world.intrinsics().width);
    undistorted_current_ = undistorted_desired_;
    camera_model_.UndistortImage(desired_.gray, undistorted_desired_);
    desired_frame_.gray = &undistorted_desired_;
    current_frame_.gray = &undistorted_current_;
  }
  servo_.SetDesired(desired_frame_);
} catch (const InputError& error) {
  if (error.file() != spec.source.label()) throw;
  throw InputError(spec.source.FileOf(error.field()), error.field(), error.problem());
}

Episode::~Episode() = default;

servo::NearEvidence Episode::NearGoalEvidence() const {
  servo::NearEvidence near;
  const Vector6d correction = servo_.GaussNewtonCorrection();
  near.correction_mm = correction.head<3>().norm() * 1e3;
  near.correction_deg = correction.tail<3>().norm() * kRadToDeg;
  near.similarity = servo_.ImageCorrelation();
  return near;
}

void Episode::WriteLogRow(const IterationRecord& record) {
  const world::JointVector q = state_.JointPositions(world_);
  const world::JointVector qdot = state_.JointVelocities(world_);
  const world::JointVector& commanded = motion_report_.commanded_qdot;
  world::CurrentLightValues(lighting_.model(), state_.data(), light_values_);
  LogRowArrays arrays;
  arrays.q = q.data();
  arrays.qdot_cmd =
      record.final || commanded.size() != world_.arm_dof() ? nullptr : commanded.data();
  arrays.qdot = qdot.data();
  arrays.light_values = light_values_.data();
  log_schema_.Fill(record, arrays, log_.AppendRow());
}

EpisodeResult Episode::Run(EpisodeObserver* observer, const std::atomic<bool>* interrupt) {
  Reset(observer, interrupt);
  while (!done()) Step();
  return result();
}

void Episode::Reset(EpisodeObserver* observer, const std::atomic<bool>* interrupt) {
  loop_.start = Clock::now();
  loop_.observer = observer;
  loop_.interrupt = interrupt;
  mjData* data = state_.data();

  log_.Clear();
  state_.SetJointPositions(world_, scenario_.start.q);
  if (trace_) trace_->Clear();
  motion_->Reset(lighting_.model(), data);
  motion_report_ = control::MotionReport{};
  camera_model_.Restart();
  servo_.Reset();

  // Sized by the first Reset only: later ones reuse the storage.
  for (std::vector<double>* times : {&loop_.render_ms, &loop_.features_ms, &loop_.control_ms,
                                     &loop_.physics_ms, &loop_.total_ms}) {
    times->assign(spec_.stop.max_iterations + 1, 0.0);
  }
  loop_.sensed_poses.assign(spec_.stop.max_iterations + 1, Eigen::Isometry3d::Identity());
  loop_.previous_frame_iteration = 0;
  loop_.started = true;
  loop_.k = 0;
  loop_.result = EpisodeResult{};
  // Where the arm carries the camera, SolveScenario took the start in I*'s posture.
  loop_.result.start_branch = spec_.motion.mode == control::MotionMode::kCamera
                                  ? StartBranch::kUnchecked
                                  : StartBranch::kDesired;
  loop_.previous_step.setZero();
  loop_.history = servo::StopHistory{};
  loop_.decision = servo::StopDecision{};
  Sense();
}

Eigen::Isometry3d Episode::CameraPose() const { return motion_->CameraPose(state_.data()); }

void Episode::Sense() {
  mjData* data = state_.data();
  const int k = loop_.k;
  // Phase 1: the lights of this instant, the render, the features at the stage's blur.
  const Clock::time_point t0 = Clock::now();
  const double time = k * spec_.control.period;
  lighting_.Update(time, data);  // recomputes the kinematics, hence PrepareRender after it
  Capture(k);
  const Clock::time_point t1 = Clock::now();
  // Phase 2 with it: the scale space moves to its next stage when the servo is done with this one.
  // The frame was captured at frame_iteration_ <= k; between its capture and the last frame's, and
  // since its capture, the camera moved as the arm's joints measure it, which is not the step just
  // commanded when the frame is late or the arm lags its command.
  loop_.sensed_poses[k] = motion_->CameraPose(data);
  servo_.Update(current_frame_, loop_.previous_step,
                CameraStep(loop_.sensed_poses[loop_.previous_frame_iteration],
                           loop_.sensed_poses[frame_iteration_]),
                CameraStep(loop_.sensed_poses[frame_iteration_], loop_.sensed_poses[k]));
  loop_.previous_frame_iteration = frame_iteration_;
  const Clock::time_point t2 = Clock::now();

  // Phase 3: what the servo knows, and the stop rules on it.
  IterationRecord& record = loop_.record;
  record = IterationRecord{};
  record.time_s = time;
  record.frame_time_s = frame_iteration_ * spec_.control.period;
  servo::ServoSample& sample = record.servo;
  sample.iteration = k;
  sample.error_norm = servo_.error_norm();
  sample.error_rms = servo_.error_rms();
  const Eigen::Isometry3d& w_T_cam = loop_.sensed_poses[k];
  record.pose_error = MakePoseErrorReport(scenario_.w_T_desired, w_T_cam);
  sample.coverage = TargetCoverage(world_, scenario_, w_T_cam);
  if (k == 0) {
    loop_.result.initial_error = record.pose_error;
    loop_.result.initial_error_norm = sample.error_norm;
  }
  const Eigen::Isometry3d& previous_pose = loop_.sensed_poses[k > 0 ? k - 1 : 0];
  sample.step_mm = (w_T_cam.translation() - previous_pose.translation()).norm() * 1e3;
  sample.step_deg =
      ThetaUFromRotation(previous_pose.linear().transpose() * w_T_cam.linear()).norm() * kRadToDeg;
  sample.joint_blocked = motion_report_.joint_limit;
  sample.phase_began = servo_.phase_began();
  sample.final_stage = servo_.final_stage();
  sample.within_noise = servo_.CorrectionWithinNoise();
  sample.filter_settling = servo_.NoiseFilterSettling();
  sample.interrupted = loop_.interrupt && loop_.interrupt->load();
  servo::UpdateStopHistory(spec_.stop, sample, loop_.history);
  loop_.decision = servo::EvaluateStopRules(spec_.stop, loop_.history, sample,
                                            [this] { return NearGoalEvidence(); });
  const Clock::time_point t3 = Clock::now();
  loop_.render_ms[k] = Milliseconds(t0, t1);
  loop_.features_ms[k] = Milliseconds(t1, t2);
  loop_.sense_ms = Milliseconds(t0, t3);
  if (loop_.decision.stop) EndIteration(0.0, 0.0, 0.0);
}

void Episode::Capture(int k) {
  if (!frame_delay_) {
    RenderThroughCamera(current_, k * spec_.control.period);
    frame_iteration_ = k;
  } else {
    if (frame_delay_->CapturesAt(k))
      RenderThroughCamera(frame_delay_->CaptureSlot(k), k * spec_.control.period);
    const render::RenderedImages& delivered = frame_delay_->FrameFor(k);
    // Same sizes: the copies reuse current_'s storage.
    current_.gray = delivered.gray;
    if (request_.depth) current_.depth = delivered.depth;
    if (request_.rgb) current_.rgb = delivered.rgb;
    frame_iteration_ = frame_delay_->CaptureIterationFor(k);
  }
  if (current_frame_.gray == &undistorted_current_)
    camera_model_.UndistortImage(current_.gray, undistorted_current_);
}

void Episode::RenderThroughCamera(render::RenderedImages& frame, double time) {
  if (shutter_) {
    RenderOverExposure(frame, time);
  } else {
    motion_->PrepareRender(state_.data());
    RenderScene(frame, time);
  }
  camera_model_.Expose(frame.gray, request_.depth ? &frame.depth : nullptr);
}

void Episode::RenderOverExposure(render::RenderedImages& frame, double time) {
  mjData* data = state_.data();
  const world::JointVector present = world::ArmJointPositions(world_, data);
  const double now = trace_->newest_time();
  const auto& renders = shutter_->renders();
  for (int i = 0; i < static_cast<int>(renders.size()); ++i) {
    const double age = renders[i].age_s;
    trace_->StateAt(now - age, traced_state_);
    for (int j = 0; j < world_.arm_dof(); ++j)
      data->qpos[world_.qpos_addresses()[j]] = traced_state_.q[j];
    // Before the episode the scene is as at its start, lights and occluder included.
    const double then = std::max(0.0, time - age);
    lighting_.Update(then, data);  // the lights then, and the kinematics of the joints
    motion_->PlaceCameraForRender(data, traced_state_.w_T_cam);
    RenderScene(subframe_, then);
    shutter_->Accumulate(i, subframe_, request_.depth, frame);
  }
  for (int j = 0; j < world_.arm_dof(); ++j) data->qpos[world_.qpos_addresses()[j]] = present[j];
  lighting_.Update(time, data);
  motion_->PrepareRender(data);
}

void Episode::RenderScene(render::RenderedImages& images, double time) {
  mjData* data = state_.data();
  request_.boxes.clear();
  world::OccluderBox box;
  if (occluder_.At(time, &box)) {
    const auto gray = static_cast<float>(spec_.occluder.gray);
    request_.boxes.push_back({box.w_T_box, box.half_size, Eigen::Vector4f(gray, gray, gray, 1.0f)});
  }
  renderer_.Render(lighting_.model(), data, world_.camera_id(), request_, images);
}

bool Episode::Step(const Vector6d* v_c) {
  PVSIM_THROW_UNLESS(!done(), "Step() before Reset() or after the episode stopped", loop_.k);
  mjData* data = state_.data();
  const double period = spec_.control.period;
  IterationRecord& record = loop_.record;
  servo::StopDecision& decision = loop_.decision;

  // Phase 4: the law's twist (or the caller's), and the motion that follows it over one period.
  const Clock::time_point t3 = Clock::now();
  if (v_c) {
    record.twist = *v_c;
  } else {
    record.twist = servo_.ComputeTwist();
  }
  if (!record.twist.allFinite()) {
    decision = {
        true, Outcome::kNumericalFailure,
        v_c ? "the twist given was not finite" : "the control law returned a non-finite twist"};
    record.twist.setZero();
  }
  loop_.previous_step = record.twist * period;
  const Clock::time_point t4 = Clock::now();
  motion_->SetErrorGradient(v_c ? Vector6d::Zero() : servo_.feature().gradient());
  if (!decision.stop)
    motion_report_ = motion_->Advance(lighting_.model(), data, record.twist, period);
  const Clock::time_point t5 = Clock::now();
  if (!decision.stop &&
      !Eigen::Map<const Eigen::VectorXd>(data->qpos, world_.model()->nq).allFinite()) {
    decision = {true, Outcome::kNumericalFailure, "the simulation state is not finite"};
  }
  EndIteration(Milliseconds(t3, t4), Milliseconds(t4, t5), Milliseconds(t3, Clock::now()));
  if (!decision.stop) {
    ++loop_.k;
    Sense();
  }
  return decision.stop;
}

void Episode::EndIteration(double control_ms, double physics_ms, double act_ms) {
  // Phase 5: the log row, the timings, the observers.
  const Clock::time_point t5 = Clock::now();
  const int k = loop_.k;
  IterationRecord& record = loop_.record;
  const servo::StopDecision& decision = loop_.decision;
  EpisodeResult& episode_result = loop_.result;
  record.lambda = servo_.last_step().lambda;
  record.mu = servo_.last_step().mu;
  record.blur_sigma_px = servo_.blur_sigma_px();
  record.manipulability = motion_report_.mapping.manipulability;
  record.velocity_scale = motion_report_.min_velocity_scale;
  record.following_error = motion_report_.following_error;
  record.final = decision.stop;
  WriteLogRow(record);
  loop_.control_ms[k] = control_ms;
  loop_.physics_ms[k] = physics_ms;
  loop_.total_ms[k] = loop_.sense_ms + act_ms + Milliseconds(t5, Clock::now());
  if (decision.stop) {
    episode_result.outcome = decision.outcome;
    episode_result.detail = decision.detail;
    episode_result.iterations = k;
    episode_result.final_error = record.pose_error;
    episode_result.final_error_norm = record.servo.error_norm;
    // Medians over the iterations that ran every stage (the last one only rendered).
    const int measured = std::max(1, episode_result.iterations);
    episode_result.timing_ms.render = Median(loop_.render_ms, measured);
    episode_result.timing_ms.features = Median(loop_.features_ms, measured);
    episode_result.timing_ms.control = Median(loop_.control_ms, measured);
    episode_result.timing_ms.physics = Median(loop_.physics_ms, measured);
    episode_result.timing_ms.total = Median(loop_.total_ms, measured);
    episode_result.passed = PassesCriteria(episode_result.final_error, spec_.pass);
    episode_result.wall_time_s = std::chrono::duration<double>(Clock::now() - loop_.start).count();
  }
  record.outcome = episode_result.outcome;
  if (loop_.observer) Notify(*loop_.observer, record);
}

void Episode::Notify(EpisodeObserver& observer, const IterationRecord& record) {
  IterationView view;
  view.record = &record;
  view.current = &current_;
  view.desired = &desired_.gray;
  view.model = lighting_.model();
  view.data = state_.data();
  observer.OnIteration(view);
}

}  // namespace pvsim::episode
