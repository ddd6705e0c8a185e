// How an episode ended (docs/usage.md): its result (the stop rules' outcome, the errors, the
// timings), everything a sweep record needs without the loop or the stages.
#pragma once

#include <string>

#include "core/enum_names.h"
#include "core/types.h"
#include "servo/stop_rules.h"

namespace pvsim::episode {

/// The reason an episode stopped, as the stop rules decide it (the servo stage's own type).
using servo::Outcome;

/// The pose error c*Tc in human units (docs/conventions.md#pose-error): translation in mm, θu
/// rotation in degrees.
struct PoseErrorReport {
  Eigen::Vector3d translation_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d rotation_deg = Eigen::Vector3d::Zero();
  double translation_norm_mm = 0.0;
  double rotation_norm_deg = 0.0;
};

/// The arm's start posture against I*'s (docs/arms.md#the-start-posture): on the desired joints'
/// branch when the straight camera path from them reaches the start. Unchecked in camera mode,
/// whose arm is hidden from the wrist camera and does not carry it. The arm's modes now start every
/// episode in I*'s posture or refuse the start; kOther is read from records written before.
enum class StartBranch { kUnchecked, kDesired, kOther };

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
  StartBranch start_branch = StartBranch::kUnchecked;
};

}  // namespace pvsim::episode

/// The branches as summaries and sweep records name them ("" for unchecked: null in JSON, an empty
/// CSV field).
template <>
struct pvsim::EnumNames<pvsim::episode::StartBranch> {
  static constexpr std::array<const char*, 3> kNames = {"", "desired", "other"};
};
