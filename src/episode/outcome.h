// How an episode ended (SPEC §6), written out as the strings of the spec.
#pragma once

namespace pvsim::episode {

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

/// The SPEC §6 string of an outcome, e.g. "max_iterations".
const char* ToString(Outcome outcome);

}  // namespace pvsim::episode
