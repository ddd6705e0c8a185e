// The coarse-to-fine schedule of the Gaussian scale space: which blur is in force, and when the
// servo is done with it.
#pragma once

#include "core/types.h"
#include "spec/episode_spec.h"

namespace pvsim::episode {

/// Walks schedule.blur_sigma_px from its first σ to 0. A stage that is not the last ends when the
/// commanded step (v·T, ω·T) falls below schedule.switch_step_mm and _deg, when the cost has not
/// fallen below 0.999× the stage's best for schedule.switch_patience updates, or after
/// schedule.stage_max_iterations updates; the last stage ends only by the stop rules.
class ScaleSchedule {
 public:
  explicit ScaleSchedule(const spec::ScheduleSpec& spec);

  /// Back to the first stage.
  void Reset();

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
  spec::ScheduleSpec spec_;
  int stage_ = 0;
  int stage_iteration_ = 0;
  double best_cost_ = 0.0;
  int updates_since_best_ = 0;
};

}  // namespace pvsim::episode
