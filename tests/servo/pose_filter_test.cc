// Tests of the PoseFilter on a linear feature model s = L x + n with white noise of a known σ: the
// noise it measures, the spread of its estimate against the steady-state Kalman formula, and its
// restarts.
#include "servo/pose_filter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/types.h"

namespace pvsim::servo {
namespace {

constexpr int kFeatures = 2000;
constexpr double kSigma = 3.0;  // noise per feature

struct LinearModel {
  explicit LinearModel(unsigned seed) : random(seed) {
    std::normal_distribution<double> normal;
    L = InteractionMatrix(kFeatures, 6);
    for (Eigen::Index i = 0; i < L.size(); ++i) L.data()[i] = 100.0 * normal(random);
    // A weak direction, as the photometric features have: the last column nearly the first.
    L.col(5) = L.col(0) + 0.05 * L.col(5);
    H = L.transpose() * L;
    s = Eigen::VectorXd::Zero(kFeatures);
  }
  // One frame at the pose error x: s = L x + n, e = s (s* = 0).
  void Frame(const Vector6d& x) {
    std::normal_distribution<double> normal(0.0, kSigma);
    s = L * x;
    for (Eigen::Index i = 0; i < s.size(); ++i) s[i] += normal(random);
    g = L.transpose() * s;
  }
  void Feed(PoseFilter& filter, const Vector6d& x, const Vector6d& step) {
    previous = s;
    Frame(x);
    filter.Update(s, L, H, g, s.squaredNorm(), step);
  }
  std::mt19937 random;
  InteractionMatrix L;
  Matrix6d H;
  Eigen::VectorXd s, previous;
  Vector6d g;
};

TEST(PoseFilterTest, TheFrameNoiseItMeasuresIsTheNoiseOfTheFeatures) {
  LinearModel model(3);
  PoseFilter filter(kFeatures);
  Vector6d x;
  x << 1e-3, -2e-3, 0.5e-3, 1e-3, 0.0, -1e-3;
  double sum = 0.0;
  constexpr int kFrames = 200;
  Vector6d step = Vector6d::Zero();
  model.Feed(filter, x, step);
  for (int k = 0; k < kFrames; ++k) {
    // The camera moves between frames: the step's ‖L u‖² is taken out of the difference.
    step << 1e-4 * std::sin(k), 2e-4, 0.0, 0.0, 1e-4, 0.0;
    x += step;
    model.Feed(filter, x, step);
    sum += filter.frame_noise_variance();
  }
  // Each value is a mean over 2000 squared differences: its relative standard error is √(2/N).
  const double standard_error = kSigma * kSigma * std::sqrt(2.0 / kFeatures / kFrames);
  EXPECT_NEAR(sum / kFrames, kSigma * kSigma, 5.0 * standard_error);
}

TEST(PoseFilterTest, AtRestItsEstimateSpreadsAsTheSteadyStateKalmanGainSays) {
  // A static pose error seen through noise: once settled, x̂ − x has the covariance
  // K/(2 − K)·σ²H⁻¹ of a first-order average with gain K, so (x̂ − x)ᵀH(x̂ − x)/σ² averages
  // 6·K/(2 − K); a single frame's correction would average 6.
  LinearModel model(5);
  Vector6d x;
  x << 2e-3, 1e-3, -1e-3, 0.0, 2e-3, 1e-3;
  double sum = 0.0;
  int samples = 0;
  for (int run = 0; run < 20; ++run) {
    PoseFilter filter(kFeatures);
    for (int k = 0; k < 400; ++k) {
      model.Feed(filter, x, Vector6d::Zero());
      if (k >= 200) {
        EXPECT_TRUE(filter.settled());
        const Vector6d error = filter.estimate() - x;
        sum += error.dot(model.H * error) / (kSigma * kSigma);
        ++samples;
      }
    }
    EXPECT_NEAR(filter.gain(), PoseFilter::kSteadyGain, 1e-3);
  }
  const double gain = PoseFilter::kSteadyGain;
  const double expected = 6.0 * gain / (2.0 - gain);
  // Successive samples are correlated over about 1/K frames: 20 runs give about 20 · 200·K / 2
  // independent ones; 30 % is beyond 4 standard errors of their mean.
  EXPECT_NEAR(sum / samples, expected, 0.3 * expected);
}

TEST(PoseFilterTest, StepsItIsToldOfMoveTheEstimateAndAJumpRestartsIt) {
  LinearModel model(7);
  PoseFilter filter(kFeatures);
  Vector6d x;
  x << 1e-3, 1e-3, 0.0, 0.0, 0.0, 0.0;
  for (int k = 0; k < 100; ++k) model.Feed(filter, x, Vector6d::Zero());
  ASSERT_TRUE(filter.settled());
  EXPECT_TRUE(filter.EstimateWithinNoise() == false);  // 1 mm is far beyond the averaged noise
  // Steps that the motion follows: the filter tracks them. Each step leaves kStepShare of itself
  // uncertain, so the gain rises to what that process noise gives, q = q₀ + share²·uᵀHu/σ² with
  // K = (p + q)/(p + q + 1), p the last K, from the steady gain's q₀ = K²/(1 − K).
  Vector6d step;
  step << -1e-4, -1e-4, 0.0, 0.0, 0.0, 0.0;
  const double steady = PoseFilter::kSteadyGain;
  const double step_noise = PoseFilter::kStepShare * PoseFilter::kStepShare *
                            step.dot(model.H * step) / (kSigma * kSigma);
  double gain = filter.gain();
  for (int k = 0; k < 10; ++k) {
    x += step;
    model.Feed(filter, x, step);
    const double prior = gain + steady * steady / (1.0 - steady) + step_noise;
    gain = prior / (prior + 1.0);
    // The noise variance is measured, not σ² itself: a few per cent off.
    EXPECT_NEAR(filter.gain(), gain, 0.05 * gain) << k;
  }
  EXPECT_GT(filter.gain(), 1.2 * steady);
  // Where the steps took the pose error, within the filter's own uncertainty (its H-metric error
  // over σ² below the 99 % χ² point times its p).
  const Vector6d tracking = filter.estimate() - x;
  EXPECT_LT(tracking.dot(model.H * tracking) / (kSigma * kSigma), 16.81 * filter.gain());
  // A jump the filter is not told of, far beyond the noise: it starts again from a frame alone
  // once that frame's error is the one it reads through L, one frame later.
  x(0) += 20e-3;
  model.Feed(filter, x, Vector6d::Zero());
  model.Feed(filter, x, Vector6d::Zero());
  EXPECT_EQ(filter.gain(), 1.0);
  // That frame's correction: the last frame's error through this L (s* = 0), moved by no step.
  const Vector6d frame_correction =
      model.H.ldlt().solve(Vector6d(model.L.transpose() * model.previous));
  EXPECT_TRUE(filter.estimate().isApprox(frame_correction, 1e-9))
      << filter.estimate().transpose() << " vs " << frame_correction.transpose();
}

// Features whose L carries the noise of their own rows, as the image gradient in L carries the
// noise of the wavelet coefficients it is made from: L_i = L0_i + n_i aᵀ, so at the goal
// E[Lᵀe] = N σ² a and the frames' own corrections H⁻¹g average to about H̄⁻¹Nσ²a, H̄ = E[LᵀL] =
// H0 + Nσ²aaᵀ, not 0. The filter, which reads the last frame's error through this frame's L,
// averages to 0: the goal stays the loop's fixed point.
TEST(PoseFilterTest, ANoiseCorrelatedInteractionMatrixDoesNotBiasTheEstimate) {
  LinearModel model(13);
  const InteractionMatrix clean = model.L;
  Vector6d a;
  a << 20.0, -10.0, 0.0, 5.0, 0.0, 10.0;
  const Vector6d x = Vector6d::Zero();
  PoseFilter filter(kFeatures);
  std::normal_distribution<double> normal(0.0, kSigma);
  Eigen::VectorXd noise(kFeatures);
  Vector6d frame_sum = Vector6d::Zero();
  Vector6d filter_sum = Vector6d::Zero();
  int settled = 0;
  constexpr int kFrames = 1500;
  for (int k = 0; k < kFrames; ++k) {
    for (Eigen::Index i = 0; i < noise.size(); ++i) noise[i] = normal(model.random);
    model.previous = model.s;
    model.s = clean * x + noise;
    model.L = clean + noise * a.transpose();
    model.H = model.L.transpose() * model.L;
    model.g = model.L.transpose() * model.s;
    filter.Update(model.s, model.L, model.H, model.g, model.s.squaredNorm(), Vector6d::Zero());
    frame_sum += model.H.ldlt().solve(model.g);
    if (k >= 100) {
      filter_sum += filter.estimate();
      ++settled;
    }
  }
  const Matrix6d H0 = clean.transpose() * clean;
  const double noise_energy = kFeatures * kSigma * kSigma;
  const Matrix6d mean_H = H0 + noise_energy * a * a.transpose();
  const Vector6d bias = mean_H.ldlt().solve(Vector6d(noise_energy * a));
  // One frame's correction scatters by σ√diag(H⁻¹); over the frames its mean by that over √n (the
  // filter's mean, of correlated values, by at most ten times that).
  const Vector6d spread = kSigma * H0.inverse().diagonal().cwiseSqrt();
  const Vector6d frame_mean = frame_sum / kFrames;
  const Vector6d filter_mean = filter_sum / settled;
  ASSERT_GT(bias.cwiseAbs().maxCoeff(), 20.0 * spread.maxCoeff() / std::sqrt(kFrames));
  for (int axis = 0; axis < 6; ++axis) {
    // H⁻¹g's mean is H̄⁻¹E[g] to first order in the scatter of H.
    EXPECT_NEAR(frame_mean(axis), bias(axis),
                0.05 * bias.cwiseAbs().maxCoeff() + 5.0 * spread(axis) / std::sqrt(kFrames))
        << axis;
    EXPECT_NEAR(filter_mean(axis), x(axis), 10.0 * spread(axis) / std::sqrt(kFrames)) << axis;
  }
}

TEST(PoseFilterTest, AtTheGoalItsEstimateIsWithinItsNoise) {
  LinearModel model(11);
  PoseFilter filter(kFeatures);
  int within = 0;
  for (int k = 0; k < 300; ++k) {
    model.Feed(filter, Vector6d::Zero(), Vector6d::Zero());
    if (k >= 100) within += filter.EstimateWithinNoise() ? 1 : 0;
  }
  // The settled estimate spreads by about K/(2 − K)·R, half its nominal p·R = K·R: the statistic is
  // about χ²₆/2, below 6 with a probability of 0.94.
  EXPECT_GE(within, 160);
}

}  // namespace
}  // namespace pvsim::servo
