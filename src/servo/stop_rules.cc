// The stop rules: the progress bookkeeping of each iteration and the rules in their order.
#include "servo/stop_rules.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace pvsim::servo {
namespace {

// The error must fall by this factor to count as progress.
constexpr double kProgressFactor = 0.995;
// At the image-noise floor the camera jitters by a few times the step minima while e stays put.
constexpr double kNoiseFloorStepFactor = 10.0;
// Iterations without progress, in stagnation windows, after which a jittering camera is at its
// noise floor.
constexpr int kNoiseFloorWindows = 4;

StopDecision Stop(Outcome outcome, std::string detail) {
  return {true, outcome, std::move(detail)};
}

bool AtNoiseFloor(const StopSpec& rules, const StopHistory& history) {
  return history.largest_step_since_best_mm < kNoiseFloorStepFactor * rules.min_step_mm &&
         history.largest_step_since_best_deg < kNoiseFloorStepFactor * rules.min_step_deg;
}

bool Settled(const StopSpec& rules, const StopHistory& history) {
  return history.still_iterations >= rules.stagnation_window;
}

bool FilterAtNoise(const StopSpec& rules, const StopHistory& history) {
  return history.within_noise_iterations >= rules.stagnation_window;
}

bool NoiseFloorReached(const StopSpec& rules, const StopHistory& history) {
  return history.iterations_since_best >= kNoiseFloorWindows * rules.stagnation_window &&
         AtNoiseFloor(rules, history);
}

std::string Describe(const NearEvidence& near) {
  std::ostringstream out;
  out.precision(3);
  out << "Gauss-Newton correction " << near.correction_mm << " mm / " << near.correction_deg
      << " deg, similarity " << near.similarity;
  return out.str();
}

}  // namespace

void UpdateStopHistory(const StopSpec& rules, const ServoSample& sample, StopHistory& history) {
  if (sample.iteration == 0 || sample.phase_began) {
    if (sample.iteration == 0) history = StopHistory{};
    history.phase_initial_error = sample.error_norm;
    history.best_error = sample.error_norm;
    history.iterations_since_best = 0;
    history.largest_step_since_best_mm = 0.0;
    history.largest_step_since_best_deg = 0.0;
  } else if (sample.error_norm < history.best_error * kProgressFactor) {
    history.best_error = sample.error_norm;
    history.iterations_since_best = 0;
    history.largest_step_since_best_mm = 0.0;
    history.largest_step_since_best_deg = 0.0;
  } else {
    ++history.iterations_since_best;
    history.largest_step_since_best_mm =
        std::max(history.largest_step_since_best_mm, sample.step_mm);
    history.largest_step_since_best_deg =
        std::max(history.largest_step_since_best_deg, sample.step_deg);
  }
  const bool still = sample.iteration > 0 && sample.step_mm < rules.min_step_mm &&
                     sample.step_deg < rules.min_step_deg;
  history.still_iterations = still ? history.still_iterations + 1 : 0;
  history.blocked_iterations = sample.joint_blocked ? history.blocked_iterations + 1 : 0;
  history.within_noise_iterations = sample.within_noise ? history.within_noise_iterations + 1 : 0;
}

bool CameraAtRest(const StopSpec& rules, const StopHistory& history) {
  return Settled(rules, history) || NoiseFloorReached(rules, history) ||
         FilterAtNoise(rules, history);
}

StopDecision EvaluateStopRules(const StopSpec& rules, const StopHistory& history,
                               const ServoSample& sample, const NearEvidence* near) {
  if (!std::isfinite(sample.error_norm))
    return Stop(Outcome::kNumericalFailure, "the feature error is not finite");
  if (sample.coverage < rules.min_coverage) {
    return Stop(Outcome::kTargetLost,
                "the target covers " + std::to_string(sample.coverage) + " of the image");
  }
  if (sample.iteration > 0 && history.phase_initial_error > 0.0 &&
      sample.error_norm > rules.divergence_factor * history.phase_initial_error) {
    return Stop(Outcome::kDiverged,
                "the error grew past stop.divergence_factor times its value at the phase start");
  }
  if (sample.final_stage && rules.error_threshold > 0.0 &&
      sample.error_rms <= rules.error_threshold)
    return Stop(Outcome::kConverged, "the RMS error reached stop.error_threshold");
  // A singular H tells nothing of the distance left, so it does not hold the camera back.
  const bool little_left =
      near && (!std::isfinite(near->correction_mm) || !std::isfinite(near->correction_deg) ||
               (near->correction_mm < rules.settle_correction_mm &&
                near->correction_deg < rules.settle_correction_deg));
  const bool sees_the_goal = near && near->similarity >= rules.min_similarity;
  if (sample.final_stage && Settled(rules, history) && little_left) {
    if (sees_the_goal) {
      return Stop(Outcome::kConverged,
                  "the camera settled (steps below stop.min_step_mm and stop.min_step_deg; " +
                      Describe(*near) + ")");
    }
    return Stop(Outcome::kStalled,
                "the camera settled in a local minimum: s and s* correlate below "
                "stop.min_similarity (" +
                    Describe(*near) + ")");
  }
  if (history.blocked_iterations >= rules.joint_limit_window)
    return Stop(Outcome::kJointLimit, "a joint stayed blocked at a position limit");
  if (sample.final_stage && NoiseFloorReached(rules, history) && little_left && sees_the_goal) {
    return Stop(Outcome::kConverged,
                "the error reached its noise floor (camera steps below 10x the step minima; " +
                    Describe(*near) + ")");
  }
  if (sample.final_stage && FilterAtNoise(rules, history) && sees_the_goal) {
    return Stop(Outcome::kConverged,
                "the servo's pose estimate, filtered over frames, stayed within its noise (" +
                    Describe(*near) + ")");
  }
  // A settling noise filter still averages towards the goal, a few frames' worth a frame, while
  // the noise holds the error's norm up: no stall until it has settled.
  if (sample.final_stage && history.iterations_since_best >= rules.stall_window &&
      !AtNoiseFloor(rules, history) && !sample.filter_settling) {
    return Stop(Outcome::kStalled,
                "the error stopped decreasing while the camera kept moving (stop.stall_window)");
  }
  if (sample.interrupted) return Stop(Outcome::kInterrupted, "interrupted");
  if (sample.iteration >= rules.max_iterations)
    return Stop(Outcome::kMaxIterations, "stop.max_iterations reached");
  return {};
}

}  // namespace pvsim::servo
