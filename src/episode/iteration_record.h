// One iteration of the closed loop, filled once by the episode and read where it goes: the stop
// rules (its servo sample), the log row (LogSchema::Fill), the observers (the video overlay, the
// progress line) and the Python binding.
#pragma once

#include "core/types.h"
#include "episode/outcome.h"
#include "servo/stop_rules.h"

namespace pvsim::episode {

/// What iteration k knew and did. The episode fills it as the loop learns each part (phase 3 the
/// servo's sample and the pose error, phase 4 the twist, phase 5 the law's gains, the motion's
/// report and whether it was the last) and hands it on by reference; only the video writer copies
/// it, into the frame its other thread composes.
struct IterationRecord {
  servo::ServoSample servo;  // what the stop rules judge: k, ‖e‖, ‖e‖/√N, coverage, camera step
  double time_s = 0.0;                // episode time k·T
  double frame_time_s = 0.0;          // capture time of the frame the features came from
  double lambda = 0.0;                // 1/s, the law's last gain
  double mu = 0.0;                    // the law's last Levenberg–Marquardt damping
  double blur_sigma_px = 0.0;         // the scale-space stage's blur σ (0: sharp)
  Vector6d twist = Vector6d::Zero();  // v_c: m/s, rad/s, camera frame; zero when none was applied
  PoseErrorReport pose_error;         // c*Tc, the true pose error (the servo never sees it)
  double manipulability = 0.0;        // √det(JJᵀ) of the arm, from the last motion step
  double velocity_scale = 0.0;        // smallest joint-velocity scale factor of that step
  double following_error = 0.0;       // rad, largest |q_ref − q| of that step (dynamic mode)
  bool final = false;                 // the episode stopped here; `outcome` is set
  Outcome outcome = Outcome::kMaxIterations;
};

}  // namespace pvsim::episode
