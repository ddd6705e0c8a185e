// Tests of the scale space: the blur's moments, and the blurred features' interaction matrix
// against finite differences on an analytic plane.
#include "vision/scale_space.h"

#include <gtest/gtest.h>

#include "core/errors.h"
#include "vision/blurred_feature.h"
#include "vision/feature_factory.h"
#include "vision/planar_texture.h"

namespace pvsim::vision {
namespace {

TEST(ScaleSpaceBlurTest, BoxRadiiGiveTheGaussiansVariance) {
  for (double sigma : {3.0, 4.0, 8.0, 16.0, 24.0, 37.5}) {
    double variance = 0.0;
    for (const int radius : ScaleSpaceBlur::BoxRadii(sigma)) {
      const double width = 2.0 * radius + 1.0;
      variance += (width * width - 1.0) / 12.0;
    }
    // One pass count is rounded: the variance is σ² within one box-width step.
    EXPECT_NEAR(std::sqrt(variance), sigma, 0.35) << sigma;
  }
  EXPECT_TRUE(ScaleSpaceBlur::BoxRadii(2.0).empty());
}

// The blur of an impulse far from the borders: unit mass, centred, standard deviation σ per axis.
TEST(ScaleSpaceBlurTest, ImpulseResponseHasUnitMassAndStandardDeviationSigma) {
  const int width = 241;
  const int height = 201;
  ScaleSpaceBlur blur(width, height);
  Image impulse = Image::Zero(height, width);
  impulse(100, 120) = 1.0;
  Image out(height, width);
  for (double sigma : {0.0, 1.0, 2.0, 4.0, 8.0, 16.0}) {
    blur.Apply(impulse, sigma, out);
    double mass = 0.0, mean_u = 0.0, mean_v = 0.0;
    for (int v = 0; v < height; ++v) {
      for (int u = 0; u < width; ++u) {
        mass += out(v, u);
        mean_u += u * out(v, u);
        mean_v += v * out(v, u);
      }
    }
    mean_u /= mass;
    mean_v /= mass;
    double var_u = 0.0, var_v = 0.0;
    for (int v = 0; v < height; ++v) {
      for (int u = 0; u < width; ++u) {
        var_u += (u - mean_u) * (u - mean_u) * out(v, u) / mass;
        var_v += (v - mean_v) * (v - mean_v) * out(v, u) / mass;
      }
    }
    EXPECT_NEAR(mass, 1.0, 1e-9) << sigma;
    EXPECT_NEAR(mean_u, 120.0, 1e-9) << sigma;
    EXPECT_NEAR(mean_v, 100.0, 1e-9) << sigma;
    EXPECT_NEAR(std::sqrt(var_u), sigma, 0.1 + 0.02 * sigma) << sigma;
    EXPECT_NEAR(std::sqrt(var_v), sigma, 0.1 + 0.02 * sigma) << sigma;
  }
}

TEST(ScaleSpaceBlurTest, ConstantImageStaysConstantUpToTheBorders) {
  ScaleSpaceBlur blur(50, 40);
  const Image flat = Image::Constant(40, 50, 77.0);
  Image out(40, 50);
  blur.Apply(flat, 24.0, out);
  EXPECT_LT((out.array() - 77.0).abs().maxCoeff(), 1e-9);
}

Intrinsics SmallCamera() { return Intrinsics::FromFovy(160, 120, 2.0 * std::atan(60.0 / 435.0)); }

class BlurredFeatureTest : public ::testing::TestWithParam<const char*> {};

TEST_P(BlurredFeatureTest, InteractionPredictsFiniteDifferencesAtEveryScale) {
  const Intrinsics k = SmallCamera();
  FeatureSpec spec;
  spec.type = GetParam();
  const std::unique_ptr<BlurredFeature> feature = MakeBlurredFeature(spec, k);
  for (double sigma : {0.0, 2.0, 8.0, 16.0}) {
    feature->set_sigma_px(sigma);
    const testing::FiniteDifferenceAgreement agreement =
        testing::CompareWithFiniteDifferences(*feature, k);
    EXPECT_GE(agreement.cosine, 0.99) << "sigma " << sigma;
    EXPECT_LE(agreement.relative, 0.1) << "sigma " << sigma;
  }
}

INSTANTIATE_TEST_SUITE_P(Kinds, BlurredFeatureTest, ::testing::Values("pvs", "lwt"));

TEST(BlurredFeatureFactoryTest, NormalisedSubbandsAreRefused) {
  FeatureSpec spec;
  spec.type = "lwt";
  spec.normalise = true;
  EXPECT_THROW(MakeBlurredFeature(spec, SmallCamera()), pvsim::InputError);
}

}  // namespace
}  // namespace pvsim::vision
