// The stop rules of an episode: when the servo is done, and with which outcome. They judge only
// what the servo itself can know (its image error, its own motion, its linear model), never the
// true pose, so that a run on a real robot could use the same rules. Their options, the spec's
// `stop` block, sit beside them.
#pragma once

#include <array>
#include <string>

#include "core/enum_names.h"

namespace pvsim::servo {

/// The reason an episode stopped; the servo's own view, independent of the pass criteria.
enum class Outcome {
  kConverged,         // the camera settled: its motion stayed below the step minima for the window
  kMaxIterations,     // stop.max_iterations reached while still moving
  kStalled,           // the error stopped decreasing while the camera kept moving (a limit cycle)
  kDiverged,          // ‖e‖ grew past stop.divergence_factor times its start value
  kTargetLost,        // the target covered less than stop.min_coverage of the image
  kJointLimit,        // a joint stayed blocked at a position limit for the stagnation window
  kNumericalFailure,  // NaN or infinity in the error, the twist or the state
  kInterrupted,       // the user interrupted the run (SIGINT)
};

}  // namespace pvsim::servo

/// The strings of the outcomes (docs/usage.md#outcomes): ToString(Outcome::kMaxIterations) ==
/// "max_iterations".
template <>
struct pvsim::EnumNames<pvsim::servo::Outcome> {
  static constexpr std::array<const char*, 8> kNames = {
      "converged",   "max_iterations", "stalled",           "diverged",
      "target_lost", "joint_limit",    "numerical_failure", "interrupted"};
};

namespace pvsim::servo {

/// When an episode stops and with which outcome.
struct StopSpec {
  int max_iterations = 1000;     // the scale space's stages take 250-450 updates from far starts
  double error_threshold = 0.0;  // gray levels, RMS of e; converged at or below (0 = never)
  double min_step_mm = 0.005;    // mm per iteration; camera steps below both minima: settled
                                 // (10× them while the error stays put: its noise floor)
  double min_step_deg = 0.0005;  // deg per iteration
  int stagnation_window = 10;    // iterations the step must stay below the minima
  // Iterations of a phase (a scale-space stage, or a phase of the gain schedule) in which the
  // error may fail to improve by 0.5 % before the servo counts as stalled: a servo damped by LM
  // crawls through its weakly observed directions for tens of updates before the error moves.
  int stall_window = 100;
  // Consecutive iterations a joint may stay blocked at a position limit before the episode ends
  // as joint_limit: a stall's patience, since the mapping re-solves the twist over the free joints
  // and the arm may swing through a reconfiguration with the joint held at its limit (from
  // thesis-2's start under the varying light the UR10e's elbow stays folded at 180° for 50
  // updates while the shoulder turns over by 131°, and then converges).
  int joint_limit_window = 100;
  // Still steps mean converged only while s and s* correlate at least this well (zero-mean
  // normalised): a camera at rest in a far local minimum sees another image. Every passed episode
  // of the committed sweeps ended above 0.9995; far minima 500–680 mm away reached 0.95–0.964.
  double min_similarity = 0.99;
  // The servo's own estimate of the pose error left, the undamped Gauss–Newton correction H⁻¹Lᵀe,
  // must be below both of these for still steps to count as converged: LM's damping can throttle
  // a weakly observed direction (a translation the image confuses with a rotation) until the
  // camera crawls, and a crawling camera has not settled.
  double settle_correction_mm = 0.05;    // mm
  double settle_correction_deg = 0.005;  // deg
  double divergence_factor = 10.0;  // diverged when ‖e‖ exceeds this multiple of its start value
  double min_coverage = 0.5;        // target_lost below this fraction of the image on the target
};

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
  // The servo filters its pose-error estimate over frames (a noisy camera), the filter has
  // settled, and its estimate cannot be told from 0 at its own uncertainty: the image noise
  // leaves the servo nothing it could still correct.
  bool within_noise = false;
  // The noise filter is at work and has not settled: it still averages towards where the goal is,
  // and the error's norm, held up by the noise, says nothing of the progress.
  bool filter_settling = false;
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
  int within_noise_iterations = 0;  // consecutive iterations of ServoSample::within_noise
};

/// Why an episode stops; `stop` false while it runs on.
struct StopDecision {
  bool stop = false;
  Outcome outcome = Outcome::kMaxIterations;
  std::string detail;
};

/// Folds one iteration's sample into the history.
void UpdateStopHistory(const StopSpec& rules, const ServoSample& sample, StopHistory& history);

/// The camera has stopped moving (still for the window), sits at the error's noise floor, or the
/// servo's filtered estimate stayed within its noise for the window: the only states in which
/// `converged` is possible, and so the only ones that need NearEvidence.
bool CameraAtRest(const StopSpec& rules, const StopHistory& history);

/// The rules in order: numerical failure, target lost, divergence, the error threshold, settled,
/// joint limit, noise floor, the filtered estimate within its noise, stall, interrupt, iteration
/// cap. `near` is called only when
/// CameraAtRest. A pure function of its arguments.
template <typename NearFn>
StopDecision EvaluateStopRules(const StopSpec& rules, const StopHistory& history,
                               const ServoSample& sample, NearFn&& near);

/// The rules with the evidence already at hand (or not needed); the template above forwards here.
StopDecision EvaluateStopRules(const StopSpec& rules, const StopHistory& history,
                               const ServoSample& sample, const NearEvidence* near);

template <typename NearFn>
StopDecision EvaluateStopRules(const StopSpec& rules, const StopHistory& history,
                               const ServoSample& sample, NearFn&& near) {
  if (sample.final_stage && CameraAtRest(rules, history)) {
    const NearEvidence evidence = near();
    return EvaluateStopRules(rules, history, sample, &evidence);
  }
  return EvaluateStopRules(rules, history, sample, static_cast<const NearEvidence*>(nullptr));
}

}  // namespace pvsim::servo
