// The coarse-to-fine schedule of the Gaussian scale space: which blur is in force, and when the
// servo is done with it.
#pragma once

#include <vector>

#include "core/types.h"

namespace pvsim::servo {

/// The Gaussian scale space annealed during the episode (docs/wide-basin.md): both images are
/// blurred by G_σ before their features, σ running through `blur_sigma_px` coarse to fine. A stage
/// ends when the servo is done with it: its commanded step is small, its cost stopped falling, or
/// it ran its cap. [0] is the thesis's plain servo.
struct ScheduleSpec {
  std::vector<double> blur_sigma_px = {48.0, 32.0, 24.0, 16.0, 8.0, 4.0, 0.0};  // px
  double switch_step_mm = 0.1;     // mm per update: a commanded step below this and
  double switch_step_deg = 0.01;   // deg per update: below this ends the stage
  int switch_patience = 16;        // updates without the cost falling below 0.999× the stage best
  int stage_max_iterations = 250;  // updates at most in a stage that is not the last
  double block_per_sigma = 1.0;  // a blurred stage's grid: blocks of ⌊this·σ⌋ px (0: every px)
  // Under illumination compensation (features.illumination not none) a blurred stage sees
  // G_σ − G_kσ with k this (0: G_σ alone): the light changes' smooth gain fields, which the one
  // gain divided out at those stages leaves, go with the surround.
  double surround_ratio = 3.0;
  // With control.gains: visp, the sharp stage after coarse ones starts in ViSP's late phase
  // (μ = 1e-4): the coarse stages leave the camera near the goal, where the damped phase only
  // crawls (about 90 updates fewer, docs/wide-basin.md). The default gains (adaptive) end that
  // crawl themselves in every stage; other schedules ignore this.
  bool late_gains_when_sharp = false;
  // A blurred stage's features centred and scaled to unit RMS (a zero-mean normalised cost): a
  // loss of contrast, as when the camera backs away from a sparse texture, then lowers no cost.
  bool normalize_contrast = false;
  // Before the schedule, the servo registers I with I* globally (vision::PlaneRegistration) and
  // moves the camera to the registered pose, then hands over to the first stage of σ at most
  // Servo::kHandoverSigmaPx; a first registration that does not correlate hands over to the first
  // stage, a later one to that stage of σ at most kHandoverSigmaPx. False: the stages alone, from
  // the first.
  bool registration = true;
};

/// Walks schedule.blur_sigma_px from its first σ to 0. A stage that is not the last ends when the
/// commanded step (v·T, ω·T) falls below schedule.switch_step_mm and _deg, when the cost has not
/// fallen below 0.999× the stage's best for schedule.switch_patience updates, or after
/// schedule.stage_max_iterations updates; the last stage ends only by the stop rules.
class ScaleSchedule {
 public:
  explicit ScaleSchedule(const ScheduleSpec& spec);

  /// Back to the first stage.
  void Reset();
  /// To `stage` (its first update next), as if the stages before it had ended.
  void SkipTo(int stage);

  /// Feeds the error of the current update; true when the stage just ended and the next began:
  /// the caller then blurs both images anew, recomputes the error and feeds it again (a stage's
  /// first update never ends it). `previous_step` is the last commanded step (v·T in m, ω·T in
  /// rad).
  bool Advance(double error_norm, const Vector6d& previous_step);

  double sigma_px() const { return spec_.blur_sigma_px[stage_]; }
  int stage() const { return stage_; }
  int stage_count() const { return static_cast<int>(spec_.blur_sigma_px.size()); }
  bool final_stage() const { return stage_ + 1 == stage_count(); }
  /// Updates fed to the current stage, the current one included.
  int stage_iteration() const { return stage_iteration_; }

 private:
  ScheduleSpec spec_;
  int stage_ = 0;
  int stage_iteration_ = 0;
  double best_cost_ = 0.0;
  int updates_since_best_ = 0;
};

}  // namespace pvsim::servo
