// The twist saturation and the factory of control laws, the only place that lists the kinds.
#include "control/control_law.h"

#include <cmath>

#include "control/levenberg_marquardt_law.h"
#include "core/errors.h"

namespace pvsim::control {

double SaturateTwist(const TwistLimits& limits, Vector6d& v_c) {
  const double linear = v_c.head<3>().norm();
  const double angular = v_c.tail<3>().norm();
  double scale = 1.0;
  if (linear > limits.max_linear_speed) scale = limits.max_linear_speed / linear;
  if (angular * scale > limits.max_angular_speed) scale = limits.max_angular_speed / angular;
  v_c *= scale;
  return scale;
}

int GainPhaseSwitch(const ControlSpec& spec) {
  return spec.gains == GainScheduleKind::kVisp ? VispGains::kSwitchIteration : -1;
}

std::unique_ptr<ControlLaw> MakeControlLaw(const ControlSpec& spec, const std::string& file) {
  if (!(spec.lambda > 0.0) || !std::isfinite(spec.lambda)) {
    throw InputError(file, "control.lambda",
                     "must be > 0 and finite, got " + RefusedValueText(spec.lambda));
  }
  if (!(spec.mu >= 0.0) || !std::isfinite(spec.mu)) {
    throw InputError(file, "control.mu",
                     "must be >= 0 and finite, got " + RefusedValueText(spec.mu));
  }
  if (!(spec.period > 0.0) || !std::isfinite(spec.period)) {
    throw InputError(file, "control.period", "must be > 0 s, got " + RefusedValueText(spec.period));
  }
  if (!(spec.max_linear_speed > 0.0)) {
    throw InputError(
        file, "control.max_linear_speed",
        "must be > 0 m/s (inf: no limit), got " + RefusedValueText(spec.max_linear_speed));
  }
  if (!(spec.max_angular_speed_deg > 0.0)) {
    throw InputError(
        file, "control.max_angular_speed_deg",
        "must be > 0 deg/s (inf: no limit), got " + RefusedValueText(spec.max_angular_speed_deg));
  }

  // Gauss–Newton shrinks the error by (1 − λ·Δt) per update in the linear regime: λ·Δt ≥ 2
  // diverges.
  const bool gauss_newton = spec.law == ControlLawKind::kGn;
  if (gauss_newton && spec.gains != GainScheduleKind::kThesis && spec.lambda * spec.period >= 2.0) {
    throw InputError(file, "control.lambda",
                     "lambda * period = " + RefusedValueText(spec.lambda * spec.period) +
                         " >= 2 makes Gauss-Newton updates diverge (lambda is per second)");
  }

  std::unique_ptr<GainSchedule> schedule;
  switch (spec.gains) {
    case GainScheduleKind::kFixed:
      schedule = std::make_unique<FixedGains>(Gains{spec.lambda, spec.mu});
      break;
    case GainScheduleKind::kVisp:
      schedule = std::make_unique<VispGains>(spec.lambda, spec.mu);
      break;
    case GainScheduleKind::kThesis:
      schedule = std::make_unique<ThesisGains>();
      break;
    case GainScheduleKind::kAdaptive:
      schedule = std::make_unique<AdaptiveGains>(spec.lambda, spec.mu);
      break;
  }
  PVSIM_THROW_UNLESS(schedule != nullptr, static_cast<int>(spec.gains));
  const TwistLimits limits{spec.max_linear_speed, spec.max_angular_speed_deg / kRadToDeg};
  return std::make_unique<LevenbergMarquardtLaw>(std::move(schedule), gauss_newton, limits,
                                                 spec.chatter_damping);
}

}  // namespace pvsim::control
