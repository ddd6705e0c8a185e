// Tests of the stop rules, outcome by outcome, on synthetic servo histories: each rule fires on
// the evidence it names and on nothing less.
#include "servo/stop_rules.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

namespace pvsim::servo {
namespace {

// Evidence of a camera that has arrived: tiny Gauss–Newton correction, images alike.
NearEvidence Arrived() { return {0.001, 0.0001, 0.999}; }

// Runs the rules over a sequence of samples, from iteration 0, as the loop does; returns the first
// decision that stops, or the last one. `near` answers every evidence request.
struct Trace {
  StopDecision decision;
  int stopped_at = -1;
  int evidence_requests = 0;
};

Trace Replay(const StopSpec& rules, std::vector<ServoSample> samples, NearEvidence near) {
  Trace trace;
  StopHistory history;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    samples[k].iteration = static_cast<int>(k);
    UpdateStopHistory(rules, samples[k], history);
    trace.decision = EvaluateStopRules(rules, history, samples[k], [&] {
      ++trace.evidence_requests;
      return near;
    });
    if (trace.decision.stop) {
      trace.stopped_at = static_cast<int>(k);
      break;
    }
  }
  return trace;
}

// A servo whose error falls by `rate` per iteration while its camera moves `step_mm` each time.
std::vector<ServoSample> Moving(int count, double rate, double step_mm, double step_deg) {
  std::vector<ServoSample> samples(count);
  double error = 1000.0;
  for (ServoSample& sample : samples) {
    sample.error_norm = error;
    sample.error_rms = error / 100.0;
    sample.step_mm = step_mm;
    sample.step_deg = step_deg;
    error *= rate;
  }
  return samples;
}

TEST(StopRulesTest, ProgressingServoRunsToTheIterationCap) {
  StopSpec rules;
  rules.max_iterations = 50;
  const Trace trace = Replay(rules, Moving(100, 0.99, 1.0, 0.1), Arrived());
  EXPECT_EQ(trace.decision.outcome, Outcome::kMaxIterations);
  EXPECT_EQ(trace.stopped_at, 50);
  EXPECT_EQ(trace.evidence_requests, 0) << "a moving camera needs no evidence";
}

TEST(StopRulesTest, SettledCameraNearTheGoalConverges) {
  StopSpec rules;
  std::vector<ServoSample> samples = Moving(40, 0.9, 1.0, 0.1);
  for (int k = 20; k < 40; ++k) samples[k].step_mm = samples[k].step_deg = 0.0;
  const Trace trace = Replay(rules, samples, Arrived());
  EXPECT_EQ(trace.decision.outcome, Outcome::kConverged);
  EXPECT_EQ(trace.stopped_at, 20 + rules.stagnation_window - 1);
}

TEST(StopRulesTest, SettledCameraWithMuchLeftToCorrectKeepsGoing) {
  StopSpec rules;
  rules.max_iterations = 60;
  std::vector<ServoSample> samples = Moving(80, 0.999, 0.0, 0.0);
  const NearEvidence crawling{3.0, 0.2, 0.99};  // LM damping throttled a weak direction
  const Trace trace = Replay(rules, samples, crawling);
  EXPECT_EQ(trace.decision.outcome, Outcome::kMaxIterations);
  EXPECT_GT(trace.evidence_requests, 0);
}

// The false `converged` of issue 12: a camera at rest in a far local minimum, where the cost's
// gradient and hence the Gauss–Newton correction vanish, sees an image unlike I*.
TEST(StopRulesTest, RestInAFarLocalMinimumIsNeverConverged) {
  StopSpec rules;
  std::vector<ServoSample> samples = Moving(60, 0.99, 0.0, 0.0);
  const NearEvidence far_minimum{0.001, 0.0001, 0.35};
  const Trace trace = Replay(rules, samples, far_minimum);
  EXPECT_TRUE(trace.decision.stop);
  EXPECT_NE(trace.decision.outcome, Outcome::kConverged);
  EXPECT_EQ(trace.decision.outcome, Outcome::kStalled);
  // Nor by the noise-floor route: steps above the still minima, error flat.
  const Trace floor_trace =
      Replay(rules, Moving(300, 1.0, 2.0 * rules.min_step_mm, 0.0), far_minimum);
  EXPECT_NE(floor_trace.decision.outcome, Outcome::kConverged);
}

TEST(StopRulesTest, JitterAtTheNoiseFloorNearTheGoalConverges) {
  StopSpec rules;
  // Steps just above the still minima but below 10× them, error flat: the noise floor.
  std::vector<ServoSample> samples = Moving(200, 1.0, 2.0 * rules.min_step_mm, 0.0);
  const Trace trace = Replay(rules, samples, Arrived());
  EXPECT_EQ(trace.decision.outcome, Outcome::kConverged);
  EXPECT_EQ(trace.stopped_at, 4 * rules.stagnation_window);
}

// A noisy camera's servo that filters its estimate (control.noise_filter): the camera keeps
// jittering by more than 10x the step minima, but once the filtered estimate stays within its noise
// for the stagnation window the servo is done; far from the goal's image it is not.
TEST(StopRulesTest, AFilteredEstimateWithinItsNoiseForTheWindowConverges) {
  StopSpec rules;
  std::vector<ServoSample> samples = Moving(60, 1.0, 0.2, 0.02);
  for (std::size_t k = 30; k < samples.size(); ++k) samples[k].within_noise = true;
  samples[35].within_noise = false;  // the count starts again
  const NearEvidence uncertain{0.3, 0.02, 0.999};  // a correction above the settle limits
  const Trace trace = Replay(rules, samples, uncertain);
  EXPECT_EQ(trace.decision.outcome, Outcome::kConverged);
  EXPECT_EQ(trace.stopped_at, 35 + rules.stagnation_window);
  const Trace far = Replay(rules, samples, NearEvidence{0.3, 0.02, 0.95});
  EXPECT_NE(far.decision.outcome, Outcome::kConverged);
  EXPECT_FALSE(far.decision.stop);
}

TEST(StopRulesTest, MovingWithoutProgressStallsAfterTheStallWindow) {
  StopSpec rules;
  const Trace trace = Replay(rules, Moving(500, 1.0, 2.0, 0.2), Arrived());
  EXPECT_EQ(trace.decision.outcome, Outcome::kStalled);
  EXPECT_EQ(trace.stopped_at, rules.stall_window);
}

// The ViSP schedule's crawl: no progress for 90 updates, then the μ switch begins a new phase,
// and progress resumes; the stall window counts from the phase start, not from the episode's.
TEST(StopRulesTest, ANewPhaseRestartsTheStallWindow) {
  StopSpec rules;
  rules.stall_window = 60;
  rules.max_iterations = 300;
  std::vector<ServoSample> samples = Moving(300, 1.0, 2.0, 0.2);
  samples[55].phase_began = true;
  for (int k = 100; k < 300; ++k) samples[k].error_norm = 1000.0 * std::pow(0.98, k - 99);
  const Trace trace = Replay(rules, samples, Arrived());
  EXPECT_EQ(trace.decision.outcome, Outcome::kMaxIterations);
  samples[55].phase_began = false;
  EXPECT_EQ(Replay(rules, samples, Arrived()).decision.outcome, Outcome::kStalled);
}

// A coarse stage of the scale space ends by the schedule, never by converging or stalling.
TEST(StopRulesTest, CoarseStagesNeitherConvergeNorStall) {
  StopSpec rules;
  rules.max_iterations = 300;
  std::vector<ServoSample> samples = Moving(300, 1.0, 0.0, 0.0);
  for (ServoSample& sample : samples) sample.final_stage = false;
  const Trace trace = Replay(rules, samples, Arrived());
  EXPECT_EQ(trace.decision.outcome, Outcome::kMaxIterations);
  EXPECT_EQ(trace.evidence_requests, 0);
}

TEST(StopRulesTest, GrowingErrorDiverges) {
  StopSpec rules;
  const Trace trace = Replay(rules, Moving(100, 1.2, 2.0, 0.2), Arrived());
  EXPECT_EQ(trace.decision.outcome, Outcome::kDiverged);
  // 1.2^k > 10 from k = 13 on.
  EXPECT_EQ(trace.stopped_at, 13);
}

TEST(StopRulesTest, LostTargetStopsAtOnce) {
  StopSpec rules;
  std::vector<ServoSample> samples = Moving(20, 0.9, 1.0, 0.1);
  samples[7].coverage = rules.min_coverage * 0.99;
  const Trace trace = Replay(rules, samples, Arrived());
  EXPECT_EQ(trace.decision.outcome, Outcome::kTargetLost);
  EXPECT_EQ(trace.stopped_at, 7);
}

TEST(StopRulesTest, NonFiniteErrorIsANumericalFailure) {
  StopSpec rules;
  std::vector<ServoSample> samples = Moving(20, 0.9, 1.0, 0.1);
  samples[4].error_norm = std::numeric_limits<double>::quiet_NaN();
  const Trace trace = Replay(rules, samples, Arrived());
  EXPECT_EQ(trace.decision.outcome, Outcome::kNumericalFailure);
  EXPECT_EQ(trace.stopped_at, 4);
}

TEST(StopRulesTest, JointBlockedForTheWindowIsAJointLimit) {
  StopSpec rules;
  std::vector<ServoSample> samples = Moving(200, 0.999, 1.0, 0.1);
  for (int k = 5; k < 200; ++k) samples[k].joint_blocked = true;
  const Trace trace = Replay(rules, samples, Arrived());
  EXPECT_EQ(trace.decision.outcome, Outcome::kJointLimit);
  EXPECT_EQ(trace.stopped_at, 5 + rules.joint_limit_window - 1);
}

// A joint held at its limit for less than the window, while the servo goes on (the arm
// swings through a reconfiguration with the joint at its limit), does not end the episode; nor do
// blocked stretches that add up to more than the window but are each shorter.
TEST(StopRulesTest, JointBlockedForLessThanTheWindowRunsOn) {
  StopSpec rules;
  rules.max_iterations = 399;
  std::vector<ServoSample> samples = Moving(400, 0.999, 1.0, 0.1);
  for (int k = 5; k < 5 + rules.joint_limit_window - 1; ++k) samples[k].joint_blocked = true;
  for (int k = 150; k < 150 + rules.joint_limit_window - 1; ++k) samples[k].joint_blocked = true;
  const Trace trace = Replay(rules, samples, Arrived());
  EXPECT_EQ(trace.decision.outcome, Outcome::kMaxIterations);
  EXPECT_EQ(trace.stopped_at, 399);
  // One more blocked iteration in the second stretch makes it a joint limit there.
  samples[150 + rules.joint_limit_window - 1].joint_blocked = true;
  const Trace blocked = Replay(rules, samples, Arrived());
  EXPECT_EQ(blocked.decision.outcome, Outcome::kJointLimit);
  EXPECT_EQ(blocked.stopped_at, 150 + rules.joint_limit_window - 1);
}

TEST(StopRulesTest, InterruptStopsTheNextIteration) {
  StopSpec rules;
  std::vector<ServoSample> samples = Moving(20, 0.9, 1.0, 0.1);
  samples[3].interrupted = true;
  const Trace trace = Replay(rules, samples, Arrived());
  EXPECT_EQ(trace.decision.outcome, Outcome::kInterrupted);
  EXPECT_EQ(trace.stopped_at, 3);
}

TEST(StopRulesTest, ErrorThresholdConvergesOnlyInTheFinalStage) {
  StopSpec rules;
  rules.error_threshold = 5.0;  // RMS: Moving's rms is error/100, reached when error ≤ 500
  std::vector<ServoSample> samples = Moving(20, 0.9, 1.0, 0.1);
  const Trace trace = Replay(rules, samples, Arrived());
  EXPECT_EQ(trace.decision.outcome, Outcome::kConverged);
  EXPECT_EQ(trace.stopped_at, 7);  // 1000·0.9^7 = 478
  for (ServoSample& sample : samples) sample.final_stage = false;
  rules.max_iterations = 19;
  EXPECT_EQ(Replay(rules, samples, Arrived()).decision.outcome, Outcome::kMaxIterations);
}

// Every Outcome comes out of some rule: an outcome added without one fails here.
TEST(StopRulesTest, EveryOutcomeIsProducedByARule) {
  StopSpec rules;
  rules.max_iterations = 30;
  std::vector<Outcome> produced;
  auto run = [&](std::vector<ServoSample> samples, NearEvidence near) {
    produced.push_back(Replay(rules, std::move(samples), near).decision.outcome);
  };
  run(Moving(40, 0.99, 1.0, 0.1), Arrived());  // max_iterations
  std::vector<ServoSample> settle = Moving(40, 0.9, 0.0, 0.0);
  run(settle, Arrived());                     // converged
  run(Moving(40, 1.2, 1.0, 0.1), Arrived());  // diverged
  std::vector<ServoSample> lost = Moving(40, 0.9, 1.0, 0.1);
  lost[2].coverage = 0.0;
  run(lost, Arrived());  // target_lost
  std::vector<ServoSample> nan = Moving(40, 0.9, 1.0, 0.1);
  nan[2].error_norm = std::nan("");
  run(nan, Arrived());  // numerical_failure
  std::vector<ServoSample> blocked = Moving(40, 0.999, 1.0, 0.1);
  for (ServoSample& sample : blocked) sample.joint_blocked = true;
  rules.joint_limit_window = 10;
  run(blocked, Arrived());  // joint_limit
  rules.joint_limit_window = StopSpec{}.joint_limit_window;
  run(Moving(40, 0.999, 0.0, 0.0), {0.0, 0.0, 0.1});  // stalled (far local minimum)
  std::vector<ServoSample> interrupted = Moving(40, 0.9, 1.0, 0.1);
  interrupted[1].interrupted = true;
  run(interrupted, Arrived());  // interrupted
  for (Outcome outcome : {Outcome::kConverged, Outcome::kMaxIterations, Outcome::kStalled,
                          Outcome::kDiverged, Outcome::kTargetLost, Outcome::kJointLimit,
                          Outcome::kNumericalFailure, Outcome::kInterrupted}) {
    EXPECT_NE(std::find(produced.begin(), produced.end(), outcome), produced.end())
        << ToString(outcome);
  }
}

}  // namespace
}  // namespace pvsim::servo
