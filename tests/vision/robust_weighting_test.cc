// Tukey's biweight on a MAD scale: weights against values worked by hand and against a plain
// sort-based implementation, the weighted normal equations against dense products, outliers
// rejected in a linear fit, and no allocation.
#define EIGEN_RUNTIME_NO_MALLOC
#include "support/allocation_guard.h"

#include "vision/robust_weighting.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <Eigen/Dense>

PVSIM_INSTALL_ALLOCATION_COUNTER();

namespace pvsim::vision {
namespace {

Eigen::VectorXd Vector(const std::vector<double>& values) {
  return Eigen::Map<const Eigen::VectorXd>(values.data(), static_cast<Eigen::Index>(values.size()));
}

void ExpectWeights(const TukeyWeighting& tukey, const std::vector<double>& expected) {
  ASSERT_EQ(tukey.weights().size(), static_cast<Eigen::Index>(expected.size()));
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_NEAR(tukey.weights()[static_cast<Eigen::Index>(i)], expected[i], 1e-12) << i;
  }
}

// By hand: e = (1, 2, 3, 4, 100), median 3, residuals (−2, −1, 0, 1, 97), |r| sorted (0, 1, 1, 2,
// 97), MAD 1, σ = 1.4826, cσ = 6.94613; w = (1 − (r/cσ)²)²: 0.841065, 0.958978, 1, 0.958978, 0.
TEST(TukeyWeightingTest, WeightsAreTheOnesWorkedByHand) {
  TukeyWeighting tukey(8);
  tukey.Compute(Vector({1, 2, 3, 4, 100}));
  EXPECT_DOUBLE_EQ(tukey.centre(), 3.0);
  EXPECT_DOUBLE_EQ(tukey.scale(), 1.4826);
  ExpectWeights(tukey, {0.8410654987788637, 0.9589776806798669, 1.0, 0.9589776806798669, 0.0});
  // Even count: median (1 + 2)/2 = 1.5, residuals (−1.5, −0.5, 0.5, 8.5), MAD (0.5 + 1.5)/2 = 1.
  tukey.Compute(Vector({0, 1, 2, 10}));
  EXPECT_DOUBLE_EQ(tukey.centre(), 1.5);
  EXPECT_DOUBLE_EQ(tukey.scale(), 1.4826);
  ExpectWeights(tukey, {0.9089079321686213, 0.9896638767940387, 0.9896638767940387, 0.0});
  // MAD 0 (four residuals of 0): σ = √(π/2) · mean |r| = 1.25331 · 1; w(5) = 0.0755842.
  tukey.Compute(Vector({0, 0, 0, 0, 5}));
  EXPECT_NEAR(tukey.scale(), 1.2533141373155001, 1e-15);
  ExpectWeights(tukey, {1, 1, 1, 1, 0.07558424185019491});
  // A floor above the MAD's scale: σ = 10, w(97) still 0, w(−2) = (1 − (2/46.851)²)².
  TukeyWeighting floored(8, 10.0);
  floored.Compute(Vector({1, 2, 3, 4, 100}));
  EXPECT_DOUBLE_EQ(floored.scale(), 10.0);
  ExpectWeights(floored, {0.996358700789402, 0.9990890525447665, 1.0, 0.9990890525447665, 0.0});
  // No residual at all: every weight 1.
  tukey.Compute(Vector({2, 2, 2}));
  ExpectWeights(tukey, {1, 1, 1});
}

// The same definition, written plainly: full sorts for the medians.
std::vector<double> SortedWeights(const Eigen::VectorXd& e) {
  std::vector<double> values(e.data(), e.data() + e.size());
  const auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const std::size_t n = v.size();
    return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  };
  const double m = median(values);
  std::vector<double> absolute;
  for (const double value : values) absolute.push_back(std::abs(value - m));
  const double sigma = 1.4826 * median(absolute);
  std::vector<double> weights;
  for (const double value : values) {
    const double u = (value - m) / (4.6851 * sigma);
    weights.push_back(std::abs(u) < 1 ? (1 - u * u) * (1 - u * u) : 0.0);
  }
  return weights;
}

TEST(TukeyWeightingTest, AgreesWithASortBasedImplementation) {
  std::mt19937_64 random(7);
  std::student_t_distribution<double> heavy(2.0);
  TukeyWeighting tukey(1001);
  for (const Eigen::Index n : {1001, 1000, 37}) {
    Eigen::VectorXd e(n);
    for (Eigen::Index i = 0; i < n; ++i) e[i] = 3.0 + 2.0 * heavy(random);
    tukey.Compute(e);
    ExpectWeights(tukey, SortedWeights(e));
    const auto rejected = (tukey.weights().array() == 0.0).count();
    EXPECT_GT(rejected, 0) << n;  // t(2)'s tails reach beyond 4.7 σ
  }
}

TEST(TukeyWeightingTest, WeightedNormalEquationsAreLtWLAndLtWe) {
  std::mt19937_64 random(3);
  std::normal_distribution<double> normal;
  const Eigen::Index n = 1000;  // not a multiple of the block of rows
  InteractionMatrix L(n, 6);
  Eigen::VectorXd e(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (int j = 0; j < 6; ++j) L(i, j) = normal(random);
    e[i] = (i % 10 == 0 ? 50.0 : 1.0) * normal(random);
  }
  TukeyWeighting tukey(n);
  tukey.Compute(e);
  Matrix6d H;
  Vector6d g;
  tukey.NormalEquations(L, e, &H, &g);
  const Eigen::VectorXd w = tukey.weights();
  const Matrix6d dense_H = L.transpose() * w.asDiagonal() * L;
  const Vector6d dense_g = L.transpose() * w.asDiagonal() * e;
  EXPECT_LT((H - dense_H).norm(), 1e-10 * dense_H.norm());
  EXPECT_LT((g - dense_g).norm(), 1e-10 * dense_g.norm());
  EXPECT_NEAR(tukey.WeightedNorm(e), std::sqrt((w.array() * e.array().square()).sum()), 1e-12);
}

// A linear model e = L x + 0.1 n (n ~ N(0, 1)) of 3000 rows with normal L, where the rows that
// `corrupted(i)` names show `corruption(i, Lᵢ x, n)` instead.
struct LinearModel {
  InteractionMatrix L = InteractionMatrix(3000, 6);
  Eigen::VectorXd e = Eigen::VectorXd(3000);
};
template <typename Corrupted, typename Corruption>
LinearModel MakeLinearModel(std::uint64_t seed, const Vector6d& x, Corrupted corrupted,
                            Corruption corruption) {
  std::mt19937_64 random(seed);
  std::normal_distribution<double> normal;
  LinearModel model;
  for (Eigen::Index i = 0; i < model.e.size(); ++i) {
    for (int j = 0; j < 6; ++j) model.L(i, j) = normal(random);
    const double motion = model.L.row(i).dot(x);
    const double noise = normal(random);
    model.e[i] = corrupted(i) ? corruption(motion, noise) : motion + 0.1 * noise;
  }
  return model;
}

// 30 % of the rows overwritten by an occluder-like offset: iteratively reweighted least squares
// with the weights finds x, the plain fit does not.
TEST(TukeyWeightingTest, ReweightedFitIgnoresACoveredThirdOfTheRows) {
  Vector6d x;
  x << 0.5, -1.0, 0.25, 2.0, -0.75, 1.5;
  const Eigen::Index covered = 900;
  const auto [L, e] = MakeLinearModel(
      11, x, [&](Eigen::Index i) { return i < covered; },
      [](double, double noise) { return 40.0 + 5.0 * noise; });  // unrelated to x
  const Vector6d plain = (L.transpose() * L).ldlt().solve(L.transpose() * e);
  EXPECT_GT((plain - x).norm(), 1.0);
  TukeyWeighting tukey(e.size());
  Vector6d estimate = plain;
  for (int iteration = 0; iteration < 20; ++iteration) {
    const Eigen::VectorXd residual = e - L * estimate;
    tukey.Compute(residual);
    Matrix6d H;
    Vector6d g;
    tukey.NormalEquations(L, residual, &H, &g);
    estimate += H.ldlt().solve(g);
  }
  EXPECT_LT((estimate - x).norm(), 0.02);
  EXPECT_EQ((tukey.weights().head(covered).array() > 0.0).count(), 0);
}

// Fit reweighs the residual itself: with a third of the rows showing the opposite motion, their e
// is as large as the others', so the weights of e cannot tell them apart (H⁻¹g about x/3); the
// weights of the residual can, and the refits reach x.
TEST(TukeyWeightingTest, FitReweighsTheResidual) {
  Vector6d x;
  x << -0.3, 0.8, 1.2, -2.0, 0.4, 0.9;
  const auto [L, e] = MakeLinearModel(
      5, x, [](Eigen::Index i) { return i % 3 == 0; },
      [](double motion, double noise) { return -motion + 0.1 * noise; });
  TukeyWeighting tukey(e.size());
  Matrix6d H;
  Vector6d g;
  tukey.Fit(L, e, 0, &H, &g);  // the weights of e alone: the plain weighted fit of e
  const double once = (H.ldlt().solve(g) - x).norm();
  tukey.Fit(L, e, 10, &H, &g);
  const double refitted = (H.ldlt().solve(g) - x).norm();
  EXPECT_GT(once, 0.5 * x.norm());
  EXPECT_LT(refitted, 0.02);
}

TEST(TukeyWeightingTest, ComputeAndNormalEquationsAllocateNothing) {
  const Eigen::Index n = 5000;
  InteractionMatrix L = InteractionMatrix::Ones(n, 6);
  Eigen::VectorXd e = Eigen::VectorXd::LinSpaced(n, -3.0, 9.0);
  TukeyWeighting tukey(n);
  Matrix6d H;
  Vector6d g;
  pvsim::testing::AllocationGuard guard;
  tukey.Compute(e);
  tukey.NormalEquations(L, e, &H, &g);
  tukey.Fit(L, e, 3, &H, &g);
  tukey.WeightedNorm(e);
  EXPECT_EQ(guard.allocations(), 0);
}

}  // namespace
}  // namespace pvsim::vision
