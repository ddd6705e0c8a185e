// Tests of the luminance feature: s over the border-cropped image, L_I on an analytic image, the
// modes.
#include "vision/luminance_feature.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "core/errors.h"

namespace pvsim::vision {
namespace {

// I(u, v) = a + b·u + c·v + d·u² + k·v²: all three filters differentiate it exactly.
constexpr double kA = 20.0, kB = 0.8, kC = -0.35, kD = 0.004, kK = -0.0025;

GrayImage QuadraticImage(int width, int height) {
  GrayImage image(height, width);
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) image(v, u) = kA + kB * u + kC * v + kD * u * u + kK * v * v;
  }
  return image;
}

Intrinsics TestIntrinsics() {
  Intrinsics k = Intrinsics::FromFovy(64, 48, 0.6);
  k.cx = 31.2;  // off-centre, so that x and y are not symmetric
  k.cy = 24.9;
  return k;
}

// Hand-computed row of L_I (docs/method.md#features) for pixel (u, v).
Vector6d ReferenceRow(const Intrinsics& k, int u, int v, double Z) {
  const double Ix = k.fx * (kB + 2.0 * kD * u);
  const double Iy = k.fy * (kC + 2.0 * kK * v);
  const double x = (u - k.cx) / k.fx, y = (v - k.cy) / k.fy;
  Vector6d row;
  row << Ix / Z, Iy / Z, -(x * Ix + y * Iy) / Z, -x * y * Ix - (1.0 + y * y) * Iy,
      (1.0 + x * x) * Ix + x * y * Iy, x * Iy - y * Ix;
  return row;
}

class LuminanceFeatureGradientTest : public ::testing::TestWithParam<GradientFilter> {};

TEST_P(LuminanceFeatureGradientTest, RowsMatchHandComputedReferenceOnAnalyticImage) {
  const Intrinsics k = TestIntrinsics();
  const GrayImage image = QuadraticImage(k.width, k.height);
  DepthImage depth(k.height, k.width);
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) depth(v, u) = 0.6 + 0.002 * u + 0.003 * v;
  }
  for (DepthMode mode : {DepthMode::kConstant, DepthMode::kRendered}) {
    LuminanceOptions options;
    options.border = 5;
    options.gradient = GetParam();
    options.depth = mode;
    options.desired_depth = 0.7;
    LuminanceFeature feature(k, options);
    ASSERT_EQ(feature.dimension(), (64 - 10) * (48 - 10));
    InteractionMatrix L(feature.dimension(), 6);
    feature.ComputeInteraction(Frame{&image, &depth, k}, L);
    double worst = 0.0;
    for (int v = 5; v < 43; ++v) {
      for (int u = 5; u < 59; ++u) {
        const double Z = mode == DepthMode::kConstant ? 0.7 : depth(v, u);
        const Vector6d reference = ReferenceRow(k, u, v, Z);
        const Vector6d row = L.row((v - 5) * 54 + (u - 5)).transpose();
        worst = std::max(worst,
                         (row - reference).cwiseAbs().maxCoeff() / reference.cwiseAbs().maxCoeff());
      }
    }
    EXPECT_LE(worst, 1e-12) << ToString(GetParam()) << " depth mode " << static_cast<int>(mode);
  }
}

INSTANTIATE_TEST_SUITE_P(EveryFilter, LuminanceFeatureGradientTest,
                         ::testing::Values(GradientFilter::kVisp7, GradientFilter::kCentral,
                                           GradientFilter::kSobel, GradientFilter::kCentral8),
                         [](const ::testing::TestParamInfo<GradientFilter>& info) {
                           return std::string(ToString(info.param));
                         });

TEST(LuminanceFeatureTest, FeaturesAreTheBorderCroppedPixelsRowMajor) {
  const Intrinsics k = TestIntrinsics();
  GrayImage image(k.height, k.width);
  for (Eigen::Index i = 0; i < image.size(); ++i) image.data()[i] = static_cast<double>(i % 251);
  LuminanceOptions options;
  options.border = 10;
  LuminanceFeature feature(k, options);
  Eigen::VectorXd s(feature.dimension());
  feature.ComputeFeatures(image, s);
  EXPECT_EQ(s.size(), 44 * 28);
  EXPECT_EQ(s(0), image(10, 10));
  EXPECT_EQ(s(43), image(10, 53));
  EXPECT_EQ(s(44), image(11, 10));
  EXPECT_EQ(s(s.size() - 1), image(37, 53));
}

TEST(LuminanceFeatureTest, SevenTapFilterIsVispsOnAnArbitraryImage) {
  const Intrinsics k = TestIntrinsics();
  std::mt19937 generator(3);
  std::uniform_real_distribution<double> gray(0.0, 255.0);
  GrayImage image(k.height, k.width);
  for (Eigen::Index i = 0; i < image.size(); ++i) image.data()[i] = gray(generator);
  std::vector<double> du(10), dv(10);
  ComputeGradientRow(image, GradientFilter::kVisp7, 20, 30, 10, du.data(), dv.data());
  for (int i = 0; i < 10; ++i) {
    const int u = 30 + i, v = 20;
    const double ref_u = (2047.0 * (image(v, u + 1) - image(v, u - 1)) +
                          913.0 * (image(v, u + 2) - image(v, u - 2)) +
                          112.0 * (image(v, u + 3) - image(v, u - 3))) /
                         8418.0;
    const double ref_v = (2047.0 * (image(v + 1, u) - image(v - 1, u)) +
                          913.0 * (image(v + 2, u) - image(v - 2, u)) +
                          112.0 * (image(v + 3, u) - image(v - 3, u))) /
                         8418.0;
    EXPECT_NEAR(du[i], ref_u, 1e-12);
    EXPECT_NEAR(dv[i], ref_v, 1e-12);
  }
}

// The detail subbands of LWT-PVS live at 0.5–1.5 rad/px; there the eighth-order difference must
// read the derivative of a sinusoid almost exactly, where ViSP's smoothing filter is far short.
TEST(LuminanceFeatureTest, EighthOrderDifferenceIsExactIntoTheDetailBands) {
  const Intrinsics k = TestIntrinsics();
  for (double omega : {0.25, 0.5, 1.0, 1.25}) {
    GrayImage image(k.height, k.width);
    for (int v = 0; v < k.height; ++v) {
      for (int u = 0; u < k.width; ++u) {
        image(v, u) = 100.0 + 50.0 * std::sin(omega * u + 0.3) + 40.0 * std::cos(omega * v - 0.7);
      }
    }
    std::vector<double> du(40), dv(40), visp_du(40), visp_dv(40);
    const int row = 24, u0 = 12;
    ComputeGradientRow(image, GradientFilter::kCentral8, row, u0, 40, du.data(), dv.data());
    ComputeGradientRow(image, GradientFilter::kVisp7, row, u0, 40, visp_du.data(), visp_dv.data());
    double worst = 0.0, visp_worst = 0.0;
    for (int i = 0; i < 40; ++i) {
      const int u = u0 + i;
      const double exact_u = 50.0 * omega * std::cos(omega * u + 0.3);
      const double exact_v = -40.0 * omega * std::sin(omega * row - 0.7);
      worst = std::max({worst, std::abs(du[i] - exact_u) / (50.0 * omega),
                        std::abs(dv[i] - exact_v) / (40.0 * omega)});
      visp_worst = std::max(visp_worst, std::abs(visp_du[i] - exact_u) / (50.0 * omega));
    }
    // 1 − H(ω)/ω of the eighth-order difference: 6e-5 at 0.5, 1.2e-3 at 1, 6e-3 at 1.25 rad/px.
    EXPECT_LE(worst, omega <= 1.0 ? 2e-3 : 7e-3) << "omega " << omega;
    if (omega >= 0.5) {
      EXPECT_GE(visp_worst, 0.1) << "omega " << omega;
    }
  }
}

GrayImage RandomImage(const Intrinsics& k, unsigned seed) {
  std::mt19937 generator(seed);
  std::uniform_real_distribution<double> gray(0.0, 255.0);
  GrayImage image(k.height, k.width);
  for (Eigen::Index i = 0; i < image.size(); ++i) image.data()[i] = gray(generator);
  return image;
}

TEST(LuminanceFeatureTest, UpdateGivesErrorInteractionAndNormalEquationsPerMode) {
  const Intrinsics k = TestIntrinsics();
  const GrayImage desired = RandomImage(k, 1), current = RandomImage(k, 2);
  for (InteractionMode mode :
       {InteractionMode::kDesired, InteractionMode::kCurrent, InteractionMode::kMean}) {
    LuminanceOptions options;
    options.interaction = mode;
    LuminanceFeature feature(k, options);
    const int n = feature.dimension();
    Eigen::VectorXd s(n), s_star(n);
    InteractionMatrix L(n, 6), L_star(n, 6);
    feature.ComputeFeatures(current, s);
    feature.ComputeFeatures(desired, s_star);
    feature.ComputeInteraction(Frame{&current, nullptr, k}, L);
    feature.ComputeInteraction(Frame{&desired, nullptr, k}, L_star);
    const InteractionMatrix expected_L = mode == InteractionMode::kDesired ? L_star
                                         : mode == InteractionMode::kCurrent
                                             ? L
                                             : InteractionMatrix(0.5 * (L + L_star));
    feature.SetDesired(Frame{&desired, nullptr, k});
    feature.Update(Frame{&current, nullptr, k});
    EXPECT_EQ(feature.features(), s);
    EXPECT_EQ(feature.desired_features(), s_star);
    EXPECT_EQ(feature.error(), s - s_star);
    EXPECT_LE((feature.interaction() - expected_L).norm(), 1e-12 * expected_L.norm());
    const Matrix6d H = expected_L.transpose() * expected_L;
    const Vector6d g = expected_L.transpose() * (s - s_star);
    EXPECT_LE((feature.hessian() - H).norm(), 1e-12 * H.norm()) << static_cast<int>(mode);
    EXPECT_LE((feature.gradient() - g).norm(), 1e-12 * g.norm()) << static_cast<int>(mode);
  }
}

TEST(LuminanceFeatureTest, RejectsMisuse) {
  const Intrinsics k = TestIntrinsics();
  const GrayImage image = RandomImage(k, 1);
  LuminanceOptions options;
  LuminanceFeature feature(k, options);
  EXPECT_THROW(feature.Update(Frame{&image, nullptr, k}), InternalError);  // no SetDesired
  options.depth = DepthMode::kRendered;
  LuminanceFeature needs_depth(k, options);
  InteractionMatrix L(needs_depth.dimension(), 6);
  EXPECT_THROW(needs_depth.ComputeInteraction(Frame{&image, nullptr, k}, L), InternalError);
  const GrayImage small(10, 10);
  Eigen::VectorXd s(feature.dimension());
  EXPECT_THROW(feature.ComputeFeatures(small, s), InternalError);
  options.border = 2;  // the 7-tap filter reads 3 pixels out
  EXPECT_THROW(LuminanceFeature(k, options), InternalError);
}

}  // namespace
}  // namespace pvsim::vision
