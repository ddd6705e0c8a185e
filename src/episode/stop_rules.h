// The stop rules of an episode: when the servo is done, and with which outcome. They judge only
// what the servo itself can know (its image error, its own motion, its linear model), never the
// true pose, so that a run on a real robot could use the same rules.
#pragma once

#include <string>

#include "episode/outcome.h"
#include "spec/episode_spec.h"

namespace pvsim::episode {

/// What the servo knows after rendering and computing the features of one iteration.
struct ServoSample {
  int iteration = 0;        // since the episode start, from 0
  double error_norm = 0.0;  // ‖e‖ of the features in force
  double error_rms = 0.0;   // ‖e‖/√N, gray levels
  double coverage = 1.0;    // fraction of the image showing the target
  double step_mm = 0.0;     // camera motion since the previous iteration
  double step_deg = 0.0;
  bool joint_blocked = false;  // a joint at a position limit refused the last commanded motion
  // The features or the gains changed at this iteration (a scale-space stage or the gain
  // schedule's phase began), so progress is judged anew from here.
  bool phase_began = false;
  // A coarser stage of the scale space is in force: the servo cannot be done yet.
  bool final_stage = true;
  bool interrupted = false;
};

/// The servo's evidence that it is near the goal, asked for only when its camera has stopped.
struct NearEvidence {
  double correction_mm = 0.0;   // ‖translation‖ of the undamped Gauss–Newton step H⁻¹Lᵀe
  double correction_deg = 0.0;  // ‖rotation‖ of that step
  // Zero-mean normalised cross-correlation of s and s*: 1 when the images match up to a gain
  // and an offset of the light; a camera resting in a far local minimum of the cost sees
  // another image.
  double similarity = 1.0;
};

/// The progress bookkeeping the rules read; UpdateStopHistory() updates it once per iteration.
struct StopHistory {
  double phase_initial_error = 0.0;  // ‖e‖ when the current phase began
  double best_error = 0.0;           // the least ‖e‖ of the phase, improved by 0.5 % steps
  int iterations_since_best = 0;
  double largest_step_since_best_mm = 0.0;  // how far the camera moved while e did not improve
  double largest_step_since_best_deg = 0.0;
  int still_iterations = 0;    // consecutive steps below stop.min_step_mm and min_step_deg
  int blocked_iterations = 0;  // consecutive iterations with a blocked joint
};

/// Why an episode stops; `stop` false while it runs on.
struct StopDecision {
  bool stop = false;
  Outcome outcome = Outcome::kMaxIterations;
  std::string detail;
};

/// Folds one iteration's sample into the history.
void UpdateStopHistory(const spec::StopSpec& rules, const ServoSample& sample, StopHistory& history);

/// The camera has stopped moving (still for the window), or sits at the error's noise floor: the
/// only states in which `converged` is possible, and so the only ones that need NearEvidence.
bool CameraAtRest(const spec::StopSpec& rules, const StopHistory& history);

/// The rules in order: numerical failure, target lost, divergence, the error threshold, settled,
/// joint limit, noise floor, stall, interrupt, iteration cap. `near` is called only when
/// CameraAtRest. A pure function of its arguments.
template <typename NearFn>
StopDecision EvaluateStopRules(const spec::StopSpec& rules, const StopHistory& history,
                               const ServoSample& sample, NearFn&& near);

/// The rules with the evidence already at hand (or not needed); the template above forwards here.
StopDecision EvaluateStopRules(const spec::StopSpec& rules, const StopHistory& history,
                               const ServoSample& sample, const NearEvidence* near);

template <typename NearFn>
StopDecision EvaluateStopRules(const spec::StopSpec& rules, const StopHistory& history,
                               const ServoSample& sample, NearFn&& near) {
  if (sample.final_stage && CameraAtRest(rules, history)) {
    const NearEvidence evidence = near();
    return EvaluateStopRules(rules, history, sample, &evidence);
  }
  return EvaluateStopRules(rules, history, sample, static_cast<const NearEvidence*>(nullptr));
}

}  // namespace pvsim::episode
