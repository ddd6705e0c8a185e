// The LM/GN law on synthetic normal equations: GN step, gradient limit, schedules, saturation,
// factory.
#include "control/levenberg_marquardt_law.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <tuple>
#include <vector>

#include "core/errors.h"

namespace pvsim::control {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// A random symmetric positive-definite H with a spread of scales, as LᵀL of photometric features
// has.
Matrix6d RandomHessian(std::mt19937& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::Matrix<double, 20, 6> L;
  for (int r = 0; r < L.rows(); ++r) {
    for (int c = 0; c < 6; ++c) L(r, c) = normal(rng) * std::pow(10.0, c / 2.0);
  }
  return L.transpose() * L;
}

Vector6d RandomVector(std::mt19937& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Vector6d g;
  for (int i = 0; i < 6; ++i) g[i] = normal(rng);
  return g;
}

ControlSpec Unsaturated(ControlLawKind law, GainScheduleKind gains) {
  ControlSpec spec;
  spec.law = law;
  spec.gains = gains;
  spec.max_linear_speed = kInf;
  spec.max_angular_speed_deg = kInf;
  return spec;
}

TEST(LevenbergMarquardtLawTest, GaussNewtonIsMinusLambdaHInverseG) {
  std::mt19937 rng(1);
  ControlSpec spec = Unsaturated(ControlLawKind::kGn, GainScheduleKind::kFixed);
  spec.lambda = 12.5;
  spec.mu = 0.3;  // ignored by gn
  const auto law = MakeControlLaw(spec);
  for (int trial = 0; trial < 20; ++trial) {
    const Matrix6d H = RandomHessian(rng);
    const Vector6d g = RandomVector(rng);
    const Vector6d expected = -spec.lambda * H.inverse() * g;
    const Vector6d v = law->ComputeTwist(H, g, 1.0, trial);
    EXPECT_LT((v - expected).norm(), 1e-9 * expected.norm()) << trial;
    EXPECT_EQ(law->last_step().mu, 0.0);
    EXPECT_TRUE(law->last_step().solved);
  }
}

TEST(LevenbergMarquardtLawTest, LmMatchesFormula) {
  std::mt19937 rng(2);
  ControlSpec spec = Unsaturated(ControlLawKind::kLm, GainScheduleKind::kFixed);
  spec.lambda = 7.0;
  spec.mu = 0.25;
  const auto law = MakeControlLaw(spec);
  const Matrix6d H = RandomHessian(rng);
  const Vector6d g = RandomVector(rng);
  const Matrix6d damped = H + spec.mu * Matrix6d(H.diagonal().asDiagonal());
  const Vector6d expected = -spec.lambda * damped.inverse() * g;
  const Vector6d v = law->ComputeTwist(H, g, 1.0, 0);
  EXPECT_LT((v - expected).norm(), 1e-9 * expected.norm());
}

TEST(LevenbergMarquardtLawTest, LargeMuTendsToScaledGradientDescent) {
  std::mt19937 rng(3);
  const Matrix6d H = RandomHessian(rng);
  const Vector6d g = RandomVector(rng);
  // μ → ∞: (H + μ·diag H)⁻¹ g → diag(H)⁻¹ g / μ, the diagonally scaled steepest-descent direction.
  const Vector6d descent = -(H.diagonal().cwiseInverse().asDiagonal() * g).normalized();
  double previous_angle = M_PI;
  for (const double mu : {1.0, 1e2, 1e4, 1e6, 1e8}) {
    ControlSpec spec = Unsaturated(ControlLawKind::kLm, GainScheduleKind::kFixed);
    spec.mu = mu;
    const Vector6d v = MakeControlLaw(spec)->ComputeTwist(H, g, 1.0, 0);
    const double angle = std::acos(std::clamp(v.normalized().dot(descent), -1.0, 1.0));
    EXPECT_LE(angle, previous_angle + 1e-12) << mu;
    previous_angle = angle;
  }
  EXPECT_LT(previous_angle, 1e-6);
}

TEST(LevenbergMarquardtLawTest, ViSPScheduleSwitchesMuAtUpdate90) {
  const VispGains visp(30.0, 0.01);
  for (int iteration : {0, 1, 89}) {
    EXPECT_EQ(visp.At(123.0, iteration).lambda, 30.0);
    EXPECT_EQ(visp.At(123.0, iteration).mu, 0.01) << iteration;
  }
  for (int iteration : {90, 91, 500}) {
    EXPECT_EQ(visp.At(123.0, iteration).lambda, 30.0);
    EXPECT_EQ(visp.At(123.0, iteration).mu, 1e-4) << iteration;
  }
  // Through the factory with ViSP's λ = 30 s⁻¹ (the default is half that) and the default
  // μ = 0.01: the law reports what it used.
  ControlSpec spec = Unsaturated(ControlLawKind::kLm, GainScheduleKind::kVisp);
  spec.lambda = 30.0;
  const auto law = MakeControlLaw(spec);
  const Matrix6d H = Matrix6d::Identity();
  law->ComputeTwist(H, Vector6d::Ones(), 1.0, 89);
  EXPECT_EQ(law->last_step().mu, 0.01);
  const Vector6d late = law->ComputeTwist(H, Vector6d::Ones(), 1.0, 90);
  EXPECT_EQ(law->last_step().mu, 1e-4);
  EXPECT_EQ(law->last_step().lambda, 30.0);
  EXPECT_NEAR(late[0], -30.0 / (1.0 + 1e-4), 1e-12);
}

TEST(LevenbergMarquardtLawTest, ThesisScheduleFollowsPrintedFormula) {
  const ThesisGains thesis;
  for (const double ne : {1.0, 10.0, 3.3e3, 1e5, 2.5e6}) {
    const Gains gains = thesis.At(ne, 7);
    EXPECT_NEAR(gains.lambda, ne * std::pow(10.0, -7.5), 1e-12 * gains.lambda) << ne;
    EXPECT_NEAR(gains.mu, ne * ne * 1e-21, 1e-12 * gains.mu) << ne;
  }
  EXPECT_NEAR(thesis.At(1e5, 0).lambda, std::pow(10.0, -2.5), 1e-15);
  EXPECT_NEAR(thesis.At(1e5, 0).mu, 1e-11, 1e-24);
  EXPECT_EQ(thesis.At(0.0, 0).lambda, 0.0);
}

UpdateOutcome Outcome(double cost_ratio, bool saturated = false) {
  UpdateOutcome outcome;
  outcome.cost_ratio = cost_ratio;
  outcome.saturated = saturated;
  return outcome;
}

TEST(LevenbergMarquardtLawTest, AdaptiveScheduleLeavesTheDampedPhaseWhenTheCostStalls) {
  AdaptiveGains gains(15.0, 0.01);
  EXPECT_EQ(gains.At(1.0, 0).mu, 0.01);
  EXPECT_EQ(gains.At(1.0, 500).mu, 0.01);  // the update count plays no part
  EXPECT_EQ(gains.At(1.0, 0).lambda, 15.0);
  // Two slow updates, then a fast one: the count starts again.
  gains.Observe(Outcome(0.99));
  gains.Observe(Outcome(1.3));  // a cost that rose is slow too
  gains.Observe(Outcome(0.5));
  gains.Observe(Outcome(1.0 - AdaptiveGains::kStallDecrease));  // the threshold: progress
  EXPECT_TRUE(gains.damped());
  // Saturated steps are held back by the speed limits, not by the damping: they never count.
  for (int update = 0; update < 10; ++update) gains.Observe(Outcome(0.999, true));
  gains.Observe(Outcome(std::nan("")));  // an undefined ratio changes nothing
  EXPECT_TRUE(gains.damped());
  for (int update = 0; update < AdaptiveGains::kStallUpdates - 1; ++update) {
    gains.Observe(Outcome(0.999));
    EXPECT_EQ(gains.At(1.0, 0).mu, 0.01) << update;
  }
  gains.Observe(Outcome(0.999));
  EXPECT_FALSE(gains.damped());
  EXPECT_EQ(gains.At(1.0, 0).mu, VispGains::kLateMu);
  EXPECT_EQ(gains.At(1.0, 0).lambda, 15.0);
  gains.Reset();
  EXPECT_TRUE(gains.damped());
  EXPECT_EQ(gains.At(1.0, 0).mu, 0.01);
}

// Observes `count` updates of one cost ratio.
void ObserveRepeated(AdaptiveGains& gains, int count, double cost_ratio) {
  for (int update = 0; update < count; ++update) gains.Observe(Outcome(cost_ratio));
}

TEST(LevenbergMarquardtLawTest, AdaptiveScheduleReturnsToTheDampedPhaseWhenTheCostClimbs) {
  AdaptiveGains gains(15.0, 0.01);
  ObserveRepeated(gains, AdaptiveGains::kStallUpdates, 0.999);
  ASSERT_FALSE(gains.damped());
  // The rise counts from the lowest cost since the switch: a fall first, then two rises of 5 %
  // (1.1025 of the low, above 1 + kRevertRise = 1.1); one such rise alone is not enough.
  gains.Observe(Outcome(0.5));
  gains.Observe(Outcome(1.05));
  EXPECT_FALSE(gains.damped());
  gains.Observe(Outcome(0.9));  // a new low: the rise starts again
  gains.Observe(Outcome(1.05));
  EXPECT_FALSE(gains.damped());
  gains.Observe(Outcome(1.05));
  EXPECT_TRUE(gains.damped());
  EXPECT_EQ(gains.At(1.0, 0).mu, 0.01);
  // Back in the damped phase the switch needs kStallUpdates more slow updates per return.
  ObserveRepeated(gains, 2 * AdaptiveGains::kStallUpdates - 1, 0.999);
  EXPECT_TRUE(gains.damped());
  gains.Observe(Outcome(0.999));
  EXPECT_FALSE(gains.damped());
  for (int revert = 1; revert < AdaptiveGains::kMaxReverts; ++revert) {
    gains.Observe(Outcome(1.0 + 2.0 * AdaptiveGains::kRevertRise));
    EXPECT_TRUE(gains.damped()) << revert;
    ObserveRepeated(gains, (revert + 2) * AdaptiveGains::kStallUpdates, 0.999);
    EXPECT_FALSE(gains.damped()) << revert;
  }
  // After kMaxReverts returns the late phase holds, whatever the cost does, until a restart.
  gains.Observe(Outcome(5.0));
  gains.Observe(Outcome(5.0));
  EXPECT_FALSE(gains.damped());
  EXPECT_EQ(gains.At(1.0, 0).mu, VispGains::kLateMu);
  gains.Reset();
  EXPECT_TRUE(gains.damped());
  ObserveRepeated(gains, AdaptiveGains::kStallUpdates, 0.999);
  gains.Observe(Outcome(1.0 + 2.0 * AdaptiveGains::kRevertRise));
  EXPECT_TRUE(gains.damped());  // a restart gives back every return
  // The last, sharp stage switches for good.
  gains.Reset();
  gains.BeginStage(/*final_stage=*/true);
  ObserveRepeated(gains, AdaptiveGains::kStallUpdates, 0.999);
  ASSERT_FALSE(gains.damped());
  ObserveRepeated(gains, 3, 1.0 + 2.0 * AdaptiveGains::kRevertRise);
  EXPECT_FALSE(gains.damped());
  gains.Reset();
  gains.BeginStage(/*final_stage=*/false);
  ObserveRepeated(gains, AdaptiveGains::kStallUpdates, 0.999);
  gains.Observe(Outcome(1.0 + 2.0 * AdaptiveGains::kRevertRise));
  EXPECT_TRUE(gains.damped());
}

TEST(LevenbergMarquardtLawTest, LawTellsItsScheduleWhichStageBegins) {
  auto schedule = std::make_unique<AdaptiveGains>(15.0, 0.01);
  AdaptiveGains& gains = *schedule;
  LevenbergMarquardtLaw law(std::move(schedule), false, TwistLimits{kInf, kInf});
  const Matrix6d H = Matrix6d::Identity();
  const Vector6d g = Vector6d::Ones();
  for (const bool final_stage : {true, false}) {
    law.BeginStage(final_stage);
    // Slow updates switch to the late phase, then the cost climbs 21 % in one update.
    double norm = 1.0;
    for (int update = 0; update <= AdaptiveGains::kStallUpdates; ++update, norm *= 0.9995) {
      law.ComputeTwist(H, g, norm, update);
    }
    ASSERT_FALSE(gains.damped()) << final_stage;
    law.ComputeTwist(H, g, 1.1 * norm, AdaptiveGains::kStallUpdates + 1);
    law.ComputeTwist(H, g, 1.1 * norm, AdaptiveGains::kStallUpdates + 2);
    EXPECT_EQ(gains.damped(), !final_stage) << final_stage;
  }
}

// Records what the law feeds an adaptive schedule, with fixed gains.
class RecordingGains : public GainSchedule {
 public:
  Gains At(double, int) const override { return {10.0, 0.05}; }
  void Observe(const UpdateOutcome& outcome) override { outcomes.push_back(outcome); }
  bool adaptive() const override { return true; }
  std::vector<UpdateOutcome> outcomes;
};

TEST(LevenbergMarquardtLawTest, LawReportsEachUpdatesCostRatioAndSaturation) {
  std::mt19937 rng(8);
  const Matrix6d H = RandomHessian(rng);
  const Vector6d g = RandomVector(rng);
  for (const double limit : {kInf, 1e-6}) {
    auto recording = std::make_unique<RecordingGains>();
    RecordingGains& recorded = *recording;
    LevenbergMarquardtLaw law(std::move(recording), false, TwistLimits{limit, limit});
    const std::vector<double> error_norms = {4.0, 3.0, 3.0, 6.0};
    for (std::size_t update = 0; update < error_norms.size(); ++update) {
      law.ComputeTwist(H, g, error_norms[update], static_cast<int>(update));
    }
    // One outcome per update after the first: the ratio of the costs ½‖e‖², not of the norms.
    ASSERT_EQ(recorded.outcomes.size(), 3u);
    const std::vector<double> expected = {9.0 / 16.0, 1.0, 4.0};
    for (std::size_t i = 0; i < expected.size(); ++i) {
      EXPECT_DOUBLE_EQ(recorded.outcomes[i].cost_ratio, expected[i]) << i;
      EXPECT_EQ(recorded.outcomes[i].saturated, limit < kInf) << i;
    }
    // A restart forgets the last update: the next one reports nothing.
    law.Reset();
    law.ComputeTwist(H, g, 1.0, 0);
    EXPECT_EQ(recorded.outcomes.size(), 3u);
    // An update the law could not solve is not compared with the next.
    law.ComputeTwist(Matrix6d::Zero(), g, 1.0, 1);
    law.ComputeTwist(H, g, 1.0, 2);
    EXPECT_EQ(recorded.outcomes.size(), 4u);
  }
}

// An averaged correction is applied undamped: −λ·c whatever the schedule's μ, logged as μ = 0,
// while the schedule still observes the cost as for ComputeTwist.
TEST(LevenbergMarquardtLawTest, ACorrectionIsAppliedUndampedAtTheSchedulesLambda) {
  std::mt19937 rng(3);
  ControlSpec spec = Unsaturated(ControlLawKind::kLm, GainScheduleKind::kFixed);
  spec.lambda = 15.0;
  spec.mu = 0.5;
  const auto law = MakeControlLaw(spec);
  for (int trial = 0; trial < 5; ++trial) {
    const Vector6d correction = RandomVector(rng);
    const Vector6d v = law->ComputeTwistForCorrection(correction, 1.0, trial);
    EXPECT_LT((v + spec.lambda * correction).norm(), 1e-12 * correction.norm()) << trial;
    EXPECT_EQ(law->last_step().mu, 0.0);
    EXPECT_TRUE(law->last_step().solved);
  }
  auto recording = std::make_unique<RecordingGains>();
  RecordingGains& recorded = *recording;
  LevenbergMarquardtLaw recorded_law(std::move(recording), false, TwistLimits{kInf, kInf});
  recorded_law.ComputeTwistForCorrection(RandomVector(rng), 4.0, 0);
  recorded_law.ComputeTwistForCorrection(RandomVector(rng), 2.0, 1);
  ASSERT_EQ(recorded.outcomes.size(), 1u);
  EXPECT_DOUBLE_EQ(recorded.outcomes[0].cost_ratio, 0.25);
}

TEST(LevenbergMarquardtLawTest, SaturationScalesUniformlyAndKeepsDirection) {
  const TwistLimits limits{0.1, 0.5};
  Vector6d twist;
  twist << 0.3, 0.0, -0.4, 0.2, 0.1, 0.0;  // ‖v‖ = 0.5 (5× over), ‖ω‖ = 0.224 (under)
  Vector6d saturated = twist;
  const double scale = SaturateTwist(limits, saturated);
  EXPECT_NEAR(scale, 0.2, 1e-15);
  EXPECT_NEAR(saturated.head<3>().norm(), 0.1, 1e-15);
  EXPECT_LT((saturated - 0.2 * twist).norm(), 1e-15);

  twist << 0.01, 0.02, 0.0, 3.0, -4.0, 0.0;  // ‖ω‖ = 5 (10× over)
  saturated = twist;
  EXPECT_NEAR(SaturateTwist(limits, saturated), 0.1, 1e-15);
  EXPECT_NEAR(saturated.tail<3>().norm(), 0.5, 1e-15);
  EXPECT_LT((saturated - 0.1 * twist).norm(), 1e-15);

  twist << 1.0, 0.0, 0.0, 0.0, 2.0, 0.0;  // both over: the stricter limit wins
  saturated = twist;
  EXPECT_NEAR(SaturateTwist(limits, saturated), 0.1, 1e-15);
  EXPECT_LE(saturated.tail<3>().norm(), 0.5 + 1e-15);
  EXPECT_LE(saturated.head<3>().norm(), 0.1 + 1e-15);

  twist << 0.01, 0.0, 0.0, 0.0, 0.1, 0.0;  // under both: untouched
  saturated = twist;
  EXPECT_EQ(SaturateTwist(limits, saturated), 1.0);
  EXPECT_EQ(saturated, twist);
}

TEST(LevenbergMarquardtLawTest, LawSaturatesItsTwist) {
  ControlSpec spec;
  spec.law = ControlLawKind::kGn;
  spec.gains = GainScheduleKind::kFixed;
  spec.lambda = 30.0;
  spec.max_linear_speed = 0.05;
  spec.max_angular_speed_deg = kInf;
  const auto law = MakeControlLaw(spec);
  const Vector6d v = law->ComputeTwist(Matrix6d::Identity(), Vector6d::Ones(), 1.0, 0);
  EXPECT_NEAR(v.head<3>().norm(), 0.05, 1e-15);
  EXPECT_NEAR(law->last_step().saturation_scale, 0.05 / (30.0 * std::sqrt(3.0)), 1e-15);
  EXPECT_LT((v.normalized() + Vector6d::Ones().normalized()).norm(), 1e-15);
}

TEST(LevenbergMarquardtLawTest, SingularHessianCommandsNothing) {
  const auto law = MakeControlLaw(Unsaturated(ControlLawKind::kGn, GainScheduleKind::kFixed));
  const Vector6d v = law->ComputeTwist(Matrix6d::Zero(), Vector6d::Ones(), 1.0, 0);
  EXPECT_FALSE(law->last_step().solved);
  EXPECT_EQ(v, Vector6d::Zero());
}

TEST(LevenbergMarquardtLawTest, FactoryRejectsBadGainsNamingTheKey) {
  ControlSpec spec;
  spec.gains = GainScheduleKind::kFixed;
  spec.lambda = -3.0;
  EXPECT_THAT([&] { MakeControlLaw(spec, "run.yaml"); },
              ::testing::ThrowsMessage<InputError>(::testing::HasSubstr(
                  "run.yaml: control.lambda: must be > 0 and finite, got -3")));
  spec.lambda = 60.0;
  spec.law = ControlLawKind::kGn;
  EXPECT_THAT([&] { MakeControlLaw(spec); },
              ::testing::ThrowsMessage<InputError>(::testing::HasSubstr("control.lambda: lambda")));
  spec = ControlSpec();
  spec.max_angular_speed_deg = 0.0;
  EXPECT_THAT([&] { MakeControlLaw(spec); },
              ::testing::ThrowsMessage<InputError>(
                  ::testing::HasSubstr("spec: control.max_angular_speed_deg: must be > 0 deg/s")));
}

TEST(LevenbergMarquardtLawTest, DefaultsAreTheOnesUsersRun) {
  // The control block of every spec that does not set it (docs/wide-basin.md).
  const ControlSpec spec;
  EXPECT_EQ(spec.law, ControlLawKind::kLm);
  EXPECT_EQ(spec.gains, GainScheduleKind::kAdaptive);
  EXPECT_EQ(spec.lambda, 15.0);
  EXPECT_EQ(spec.max_linear_speed, 0.25);
  EXPECT_EQ(spec.max_angular_speed_deg, 30.0);
}

// Every law × schedule of the registry: a descent direction, zero at zero error, finite and
// bounded.
class EveryLawTest : public ::testing::TestWithParam<std::tuple<ControlLawKind, GainScheduleKind>> {
};

TEST_P(EveryLawTest, DescendsAndStopsAtZeroError) {
  ControlSpec spec;
  spec.law = std::get<0>(GetParam());
  spec.gains = std::get<1>(GetParam());
  const auto law = MakeControlLaw(spec);
  std::mt19937 rng(4);
  for (int trial = 0; trial < 10; ++trial) {
    const Matrix6d H = RandomHessian(rng);
    const Vector6d g = RandomVector(rng);
    const double error_norm = 1e4 * (trial + 1);
    const Vector6d v = law->ComputeTwist(H, g, error_norm, trial * 20);
    ASSERT_TRUE(v.allFinite());
    EXPECT_LT(v.dot(g), 0.0) << "not a descent direction";
    EXPECT_LE(v.head<3>().norm(), spec.max_linear_speed * (1.0 + 1e-12));
    EXPECT_LE(v.tail<3>().norm(), spec.max_angular_speed_deg * M_PI / 180.0 * (1.0 + 1e-12));
    EXPECT_EQ(law->ComputeTwist(H, Vector6d::Zero(), 0.0, trial), Vector6d::Zero());
  }
  law->Reset();
  EXPECT_EQ(law->last_step().lambda, 0.0);
}

INSTANTIATE_TEST_SUITE_P(Registry, EveryLawTest,
                         ::testing::Combine(::testing::ValuesIn(EnumValues<ControlLawKind>()),
                                            ::testing::ValuesIn(EnumValues<GainScheduleKind>())),
                         [](const auto& info) {
                           return std::string(ToString(std::get<0>(info.param))) + "_" +
                                  ToString(std::get<1>(info.param));
                         });

}  // namespace
}  // namespace pvsim::control
