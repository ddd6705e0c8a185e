// The control-law interface (camera twist from the normal equations), its spec, and the factory of
// laws.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/enum_names.h"
#include "core/types.h"

namespace pvsim::control {

/// Levenberg–Marquardt or Gauss–Newton (μ = 0 whatever the schedule).
enum class ControlLawKind { kLm, kGn };
/// How λ and μ evolve (docs/method.md#control-law): fixed, ViSP's schedule, the thesis's rule of
/// ‖e‖, or ViSP's two phases switched when the first stalls.
enum class GainScheduleKind { kFixed, kVisp, kThesis, kAdaptive };

}  // namespace pvsim::control

/// The laws as specs name them (control.law).
template <>
struct pvsim::EnumNames<pvsim::control::ControlLawKind> {
  static constexpr std::array<const char*, 2> kNames = {"lm", "gn"};
};
/// The schedules as specs name them (control.gains).
template <>
struct pvsim::EnumNames<pvsim::control::GainScheduleKind> {
  static constexpr std::array<const char*, 4> kNames = {"fixed", "visp", "thesis", "adaptive"};
};

namespace pvsim::control {

/// What the factory builds (docs/method.md#control-law): the law, the gain schedule, the fixed
/// gains and the twist limits. The control.* keys bind to these members, and the defaults are the
/// ones users run.
struct ControlSpec {
  ControlLawKind law = ControlLawKind::kLm;
  // ViSP's two phases, switched when the damped one stalls (docs/time-to-converge.md), at half
  // ViSP's λ = 30/s: λ·T = 0.6 per update keeps the arm's servos out of their torque limits in
  // dynamic mode.
  GainScheduleKind gains = GainScheduleKind::kAdaptive;
  double lambda = 15.0;  // 1/s; `fixed`, `visp` and `adaptive` (before and after the switch)
  double mu = 0.01;      // LM damping; `fixed`, and `visp` and `adaptive` before their switch
  double period = 0.04;  // s between control updates (and renders); gn needs λ·period < 2
  double max_linear_speed = 0.25;       // m/s, ‖v‖ saturation (+inf: none)
  double max_angular_speed_deg = 30.0;  // deg/s, ‖ω‖ saturation (+inf: none)
  bool chatter_damping = false;         // halve λ while the twist keeps reversing
  // A frame older than the update (camera latency): the law's correction is moved by the camera's
  // motion since the frame's capture, so that it acts on the pose of now (a Smith predictor).
  bool latency_compensation = true;
};

/// The gains and saturation of the last ComputeTwist call, for logs.
struct ControlStep {
  double lambda = 0.0;            // 1/s
  double mu = 0.0;                // dimensionless
  double saturation_scale = 1.0;  // factor applied to the whole twist, in (0, 1]
  bool solved = false;            // false when H + μ·diag(H) was not positive definite
};

/// A control law: the camera twist from the normal equations H = LᵀL, g = Lᵀe of any feature.
class ControlLaw {
 public:
  virtual ~ControlLaw() = default;

  /// The commanded camera twist v_c = (v m/s, ω rad/s) in the camera frame, after saturation.
  /// @param H LᵀL (6×6, symmetric positive semi-definite), @param g Lᵀe, @param error_norm ‖e‖,
  /// @param iteration control updates since Reset(), from 0.
  virtual Vector6d ComputeTwist(const Matrix6d& H, const Vector6d& g, double error_norm,
                                int iteration) = 0;

  /// The twist for a correction that already estimates the pose error (a Gauss–Newton
  /// correction averaged over frames, servo::PoseFilter): v_c = −λ·correction, saturated, with no
  /// damping, since the damping's job of holding back the weakly observed directions far from the
  /// goal is done by the averaging. The gains' schedule sees the update as ComputeTwist's.
  virtual Vector6d ComputeTwistForCorrection(const Vector6d& correction, double error_norm,
                                             int iteration) = 0;

  /// Forgets everything learnt from earlier calls (a new episode starts).
  virtual void Reset() = 0;

  /// A new scale-space stage begins (the first included): the law restarts. @param final_stage
  /// whether it is the last, sharp stage, for laws that treat it apart.
  virtual void BeginStage(bool /*final_stage*/) { Reset(); }

  /// The gains and saturation used by the last ComputeTwist.
  virtual const ControlStep& last_step() const = 0;
};

/// Speed limits of the camera twist.
struct TwistLimits {
  double max_linear_speed = 0.5;   // m/s
  double max_angular_speed = 1.0;  // rad/s
};

/// Scales the whole twist by s = min(1, v_max/‖v‖, ω_max/‖ω‖) so that both limits hold and the
/// direction is kept; returns s.
double SaturateTwist(const TwistLimits& limits, Vector6d& v_c);

/// The law iteration at which the spec's gain schedule enters its late phase (ViSP's: μ drops), or
/// -1 when the schedule has one phase only.
int GainPhaseSwitch(const ControlSpec& spec);

/// Builds the law a spec names.
/// @throws InputError (`file`, field control.lambda, control.period, …) naming the violated range.
std::unique_ptr<ControlLaw> MakeControlLaw(const ControlSpec& spec,
                                           const std::string& file = "spec");

}  // namespace pvsim::control
