#include "servo/scale_schedule.h"

#include <cmath>

#include "core/errors.h"
#include "core/types.h"

namespace pvsim::servo {
namespace {
// The cost must fall below this fraction of the stage's best to count as progress.
constexpr double kCostProgressFactor = 0.999;
}  // namespace

ScaleSchedule::ScaleSchedule(const ScheduleSpec& spec) : spec_(spec) {
  PVSIM_THROW_UNLESS(!spec_.blur_sigma_px.empty() && spec_.blur_sigma_px.back() == 0.0,
                     spec_.blur_sigma_px.size());
  Reset();
}

void ScaleSchedule::Reset() {
  stage_ = 0;
  stage_iteration_ = 0;
  best_cost_ = 0.0;
  updates_since_best_ = 0;
}

void ScaleSchedule::SkipTo(int stage) {
  PVSIM_THROW_UNLESS(stage >= 0 && stage < stage_count(), stage);
  Reset();
  stage_ = stage;
}

bool ScaleSchedule::Advance(double error_norm, const Vector6d& previous_step) {
  const double cost = 0.5 * error_norm * error_norm;
  if (stage_iteration_ == 0 || cost < kCostProgressFactor * best_cost_) {
    best_cost_ = cost;
    updates_since_best_ = 0;
  } else {
    ++updates_since_best_;
  }
  bool done = false;
  if (!final_stage() && stage_iteration_ > 0) {
    const bool small_step = previous_step.head<3>().norm() * 1e3 < spec_.switch_step_mm &&
                            previous_step.tail<3>().norm() * kRadToDeg < spec_.switch_step_deg;
    done = small_step || updates_since_best_ >= spec_.switch_patience ||
           stage_iteration_ >= spec_.stage_max_iterations;
  }
  if (!done) {
    ++stage_iteration_;
    return false;
  }
  ++stage_;
  stage_iteration_ = 0;
  best_cost_ = 0.0;
  updates_since_best_ = 0;
  return true;
}

}  // namespace pvsim::servo
