// How an episode ended (docs/usage.md): its outcome, written out as the strings of the spec, and
// its result (errors, timings), everything a sweep record needs without the loop or the stages.
#pragma once

#include <string>

#include "core/enum_names.h"
#include "core/types.h"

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

}  // namespace pvsim::episode

/// The strings of the outcomes (docs/usage.md#outcomes): ToString(Outcome::kMaxIterations) ==
/// "max_iterations".
template <>
struct pvsim::EnumNames<pvsim::episode::Outcome> {
  static constexpr std::array<const char*, 8> kNames = {
      "converged",   "max_iterations", "stalled",           "diverged",
      "target_lost", "joint_limit",    "numerical_failure", "interrupted"};
};

namespace pvsim::episode {

/// The pose error c*Tc in human units (docs/conventions.md#pose-error): translation in mm, θu
/// rotation in degrees.
struct PoseErrorReport {
  Eigen::Vector3d translation_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d rotation_deg = Eigen::Vector3d::Zero();
  double translation_norm_mm = 0.0;
  double rotation_norm_deg = 0.0;
};

/// Per-iteration medians of the loop's stages, ms.
struct StageTimings {
  double render = 0.0;
  double features = 0.0;
  double control = 0.0;
  double physics = 0.0;
  double total = 0.0;
};

/// What an episode did: its outcome, the pass verdict on the final pose error, and the timing
/// split.
struct EpisodeResult {
  Outcome outcome = Outcome::kMaxIterations;
  bool passed = false;
  int iterations = 0;  // control updates made (log rows − 1: the last row is the final state)
  PoseErrorReport initial_error;
  PoseErrorReport final_error;
  double initial_error_norm = 0.0;  // ‖e‖ at the start
  double final_error_norm = 0.0;    // ‖e‖ at the end
  StageTimings timing_ms;
  double wall_time_s = 0.0;
  std::string detail;  // one sentence on why the episode stopped
};

}  // namespace pvsim::episode
