// Levenberg–Marquardt (and Gauss–Newton) photometric control law with its gain schedules
// (docs/method.md#control-law).
#pragma once

#include <memory>

#include "control/control_law.h"

namespace pvsim::control {

/// λ (1/s) and μ (dimensionless) of one control update.
struct Gains {
  double lambda = 0.0;
  double mu = 0.0;
};

/// What the last update achieved, for the schedules that adapt to it.
struct UpdateOutcome {
  double cost_ratio = 1.0;  // the cost ½‖e‖² after the step over the cost before
  bool saturated = false;   // the twist was scaled down to the speed limits
};

/// How λ and μ evolve over an episode.
class GainSchedule {
 public:
  virtual ~GainSchedule() = default;
  /// The gains of update `iteration` (0-based) for an error of norm `error_norm` (feature units).
  virtual Gains At(double error_norm, int iteration) const = 0;
  /// What the last update achieved; schedules that adapt override this, the others ignore it.
  virtual void Observe(const UpdateOutcome& /*outcome*/) {}
  /// Back to the gains of a fresh start (the law restarts, e.g. at a new scale-space stage).
  virtual void Reset() {}
  /// A new scale-space stage begins, after Reset(); `final_stage`: the last, sharp one.
  virtual void BeginStage(bool /*final_stage*/) {}
  /// Whether At() depends on Observe(): the law then reports every update's outcome.
  virtual bool adaptive() const { return false; }
};

/// Constant λ and μ.
class FixedGains : public GainSchedule {
 public:
  explicit FixedGains(Gains gains) : gains_(gains) {}
  Gains At(double, int) const override { return gains_; }

 private:
  Gains gains_;
};

/// ViSP's photometric servoing example: λ constant (30 s⁻¹ there), μ = `early_mu` (0.01) for
/// updates 0…89 and 1e-4 from update 90 on (0-based; docs/method.md#control-law).
class VispGains : public GainSchedule {
 public:
  static constexpr int kSwitchIteration = 90;
  static constexpr double kLateMu = 1e-4;

  VispGains(double lambda, double early_mu) : lambda_(lambda), early_mu_(early_mu) {}
  Gains At(double, int iteration) const override {
    return {lambda_, iteration < kSwitchIteration ? early_mu_ : kLateMu};
  }

 private:
  double lambda_;
  double early_mu_;
};

/// The thesis's adaptive gains, as printed: λ = 10^(log10(Ne) − 7.5), μ = 10^(2·log10(Ne) − 21), Ne
/// = ‖e‖, i.e. λ = Ne·10^−7.5 and μ = Ne²·10^−21 (both depend on the scale of the features).
class ThesisGains : public GainSchedule {
 public:
  Gains At(double error_norm, int iteration) const override;
};

/// ViSP's two phases, switched when the first is done rather than at a fixed update
/// (docs/method.md#control-law): λ constant; μ = `damped_mu` (ViSP's 0.01) while the damped steps
/// make progress, and kLateMu (ViSP's 1e-4) from the update after the cost fell by less than
/// kStallDecrease in each of kStallUpdates unsaturated updates in a row. A step held back by the
/// speed limits says nothing about the damping, so saturated updates do not count. Each restart
/// (a new scale-space stage) begins damped again.
///
/// The damped phase removes the strongly observed error first; once it only crawls along the
/// weakly observed direction (a translation the image confuses with a rotation), the undamped step
/// follows the valley that direction leaves. ViSP's fixed 90 updates spend most of that phase
/// crawling (docs/time-to-converge.md). Starting undamped, or adapting μ to
/// Levenberg–Marquardt's gain ratio from the first update, walks the weak direction away from the
/// goal on far starts; adapting μ to the gain ratio after the switch freezes the camera under a
/// moving light, whose cost changes whatever the step.
///
/// A switch can come too early: at the start of a blurred stage far from the goal the damped cost
/// may fall slowly while the undamped step would climb it and walk the camera away. So on a stage
/// that is not the last, once the cost rises kRevertRise above its lowest since the switch, the
/// schedule goes back to the damped phase, which then needs kStallUpdates more slow updates per
/// return before it switches again; at most kMaxReverts returns a stage. The last, sharp stage
/// starts near the goal, where the cost's ripple (a sparse texture's, a moving light's) would hold
/// the camera in the damped crawl: it switches for good (docs/time-to-converge.md).
class AdaptiveGains : public GainSchedule {
 public:
  static constexpr double kStallDecrease = 0.05;  // fraction of the cost per update
  static constexpr int kStallUpdates = 3;
  static constexpr double kRevertRise = 0.1;  // fraction of the lowest cost since the switch
  static constexpr int kMaxReverts = 2;       // returns to the damped phase per stage
  static constexpr double kLateMu = VispGains::kLateMu;

  AdaptiveGains(double lambda, double damped_mu) : lambda_(lambda), damped_mu_(damped_mu) {}
  Gains At(double, int) const override { return {lambda_, damped_ ? damped_mu_ : kLateMu}; }
  void Observe(const UpdateOutcome& outcome) override;
  void Reset() override {
    damped_ = true;
    slow_updates_ = 0;
    rise_since_low_ = 1.0;
    reverts_ = 0;
  }
  void BeginStage(bool final_stage) override { returns_allowed_ = !final_stage; }
  bool adaptive() const override { return true; }
  /// Whether the first, damped phase is in force.
  bool damped() const { return damped_; }

 private:
  double lambda_;
  double damped_mu_;
  bool damped_ = true;
  int slow_updates_ = 0;  // consecutive unsaturated damped updates that lowered the cost too little
  double rise_since_low_ = 1.0;  // undamped phase: the cost over its lowest since the switch
  int reverts_ = 0;              // returns to the damped phase in this stage
  bool returns_allowed_ = true;  // false on the last stage
};

/// v_c = −λ (H + μ·diag(H))⁻¹ g with g = Lᵀe, then saturated (docs/method.md#control-law);
/// Gauss–Newton when μ is forced to 0. λ is a rate (1/s): over one period Δt the camera moves λ·Δt
/// times the (damped) Gauss–Newton step, so ViSP's λ = 30 s⁻¹ at Δt = 0.04 s is a per-update gain
/// of 1.2.
class LevenbergMarquardtLaw : public ControlLaw {
 public:
  /// A twist that reverses the previous one (negative dot product) means the step overshot the
  /// cost's valley: with chatter damping the gain then halves, down to kMinGainScale of λ, and
  /// recovers by kGainRecovery per agreeing update, so that the twist cannot flip sign at the
  /// speed limit from update to update.
  static constexpr double kMinGainScale = 1.0 / 16.0;
  static constexpr double kGainRecovery = 1.25;

  /// @param gauss_newton forces μ = 0 whatever the schedule says.
  LevenbergMarquardtLaw(std::unique_ptr<GainSchedule> schedule, bool gauss_newton,
                        TwistLimits limits, bool chatter_damping = false);

  Vector6d ComputeTwist(const Matrix6d& H, const Vector6d& g, double error_norm,
                        int iteration) override;
  /// μ = 0 for this update (logged so), λ as the schedule says.
  Vector6d ComputeTwistForCorrection(const Vector6d& correction, double error_norm,
                                     int iteration) override;
  void Reset() override {
    last_step_ = ControlStep{};
    previous_twist_.setZero();
    gain_scale_ = 1.0;
    schedule_->Reset();
    previous_ = PreviousUpdate{};
  }
  void BeginStage(bool final_stage) override {
    Reset();
    schedule_->BeginStage(final_stage);
  }
  const ControlStep& last_step() const override { return last_step_; }

 private:
  // The schedule's observation of the last update and the gains of this one (last_step_).
  void BeginUpdate(double error_norm, int iteration);
  // Chatter damping, saturation, and what the next update observes.
  Vector6d FinishUpdate(Vector6d v_c, double error_norm);

  std::unique_ptr<GainSchedule> schedule_;
  bool gauss_newton_;
  TwistLimits limits_;
  bool chatter_damping_;
  ControlStep last_step_;
  Vector6d previous_twist_ = Vector6d::Zero();
  double gain_scale_ = 1.0;  // in [kMinGainScale, 1]: the chatter damping's share of λ
  // The last update, for an adaptive schedule.
  struct PreviousUpdate {
    bool valid = false;
    double cost = 0.0;  // ½‖e‖²
    bool saturated = false;
  };
  PreviousUpdate previous_;
};

}  // namespace pvsim::control
