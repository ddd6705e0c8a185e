// Tests of the scale space: the blur's moments, and the blurred features' interaction matrix
// against finite differences on an analytic plane.
#include "vision/scale_space.h"

#include <gtest/gtest.h>

#include <cmath>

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
  // A surround's blur takes the cascade from lower σ, with the same variance.
  for (double sigma : {2.0, 2.5, 2.98}) {
    double variance = 0.0;
    const std::vector<int> radii = ScaleSpaceBlur::BoxRadii(sigma, 2.0);
    ASSERT_EQ(radii.size(), 3U) << sigma;
    for (const int radius : radii) {
      const double width = 2.0 * radius + 1.0;
      variance += (width * width - 1.0) / 12.0;
    }
    EXPECT_NEAR(std::sqrt(variance), sigma, 0.35) << sigma;
  }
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

class BlurredFeatureTest : public ::testing::TestWithParam<FeatureType> {};

// Z* (m) of every feature here.
constexpr double kDepth = 0.8;

// The spec of a kind with the current image's interaction matrix.
FeatureSpec CurrentSpec(FeatureType type) {
  FeatureSpec spec;
  spec.type = type;
  spec.interaction = InteractionMode::kCurrent;
  return spec;
}

TEST_P(BlurredFeatureTest, InteractionPredictsFiniteDifferencesAtEveryScale) {
  const Intrinsics k = SmallCamera();
  const FeatureSpec spec = CurrentSpec(GetParam());
  for (double sigma : {1.0, 2.0, 8.0, 16.0}) {
    const std::unique_ptr<BlurredFeature> feature = MakeBlurredFeature(spec, k, kDepth, sigma);
    const testing::FiniteDifferenceAgreement agreement =
        testing::CompareWithFiniteDifferences(*feature, k);
    EXPECT_GE(agreement.cosine, 0.99) << "sigma " << sigma;
    EXPECT_LE(agreement.relative, 0.1) << "sigma " << sigma;
  }
}

TEST_P(BlurredFeatureTest, InteractionPredictsFiniteDifferencesWithASurround) {
  const Intrinsics k = SmallCamera();
  const FeatureSpec spec = CurrentSpec(GetParam());
  for (double sigma : {2.0, 8.0, 16.0}) {
    const std::unique_ptr<BlurredFeature> feature =
        MakeBlurredFeature(spec, k, kDepth, sigma, BlurredGrid::kBlockPerSigma, 3.0);
    const testing::FiniteDifferenceAgreement agreement =
        testing::CompareWithFiniteDifferences(*feature, k);
    EXPECT_GE(agreement.cosine, 0.99) << "sigma " << sigma;
    EXPECT_LE(agreement.relative, 0.1) << "sigma " << sigma;
  }
}

TEST_P(BlurredFeatureTest, NormalisedContrastInteractionPredictsFiniteDifferences) {
  const Intrinsics k = SmallCamera();
  const FeatureSpec spec = CurrentSpec(GetParam());
  for (double sigma : {2.0, 8.0, 16.0}) {
    const std::unique_ptr<BlurredFeature> feature = MakeBlurredFeature(
        spec, k, kDepth, sigma, BlurredGrid::kBlockPerSigma, BlurredFeature::kNoSurround, true);
    const testing::FiniteDifferenceAgreement agreement =
        testing::CompareWithFiniteDifferences(*feature, k);
    EXPECT_GE(agreement.cosine, 0.99) << "sigma " << sigma;
    EXPECT_LE(agreement.relative, 0.1) << "sigma " << sigma;
  }
}

INSTANTIATE_TEST_SUITE_P(Kinds, BlurredFeatureTest, ::testing::ValuesIn(EnumValues<FeatureType>()),
                         [](const ::testing::TestParamInfo<FeatureType>& info) {
                           return std::string(ToString(info.param));
                         });

// How much a smooth light gain field (brighter by 8 % across the image, the order of the thesis
// variation's spot) moves a coarse stage's features, as a multiple of what a 2 mm camera shift
// does.
double GainFieldAgainstShift(BlurredFeature& feature, const Intrinsics& k) {
  GrayImage gray, lit, shifted;
  DepthImage depth;
  testing::RenderPlanarTexture(k, 0.8, Eigen::Isometry3d::Identity(), &gray, &depth);
  lit = gray;
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) lit(v, u) *= 1.0 + 0.08 * u / (k.width - 1);
  }
  Eigen::Isometry3d moved = Eigen::Isometry3d::Identity();
  moved.translation() = Eigen::Vector3d(2e-3, 0.0, 0.0);
  testing::RenderPlanarTexture(k, 0.8, moved, &shifted, &depth);
  const int n = feature.dimension();
  Eigen::VectorXd s(n), s_lit(n), s_shifted(n);
  feature.ComputeFeatures(gray, s);
  feature.ComputeFeatures(lit, s_lit);
  feature.ComputeFeatures(shifted, s_shifted);
  return (s_lit - s).norm() / (s_shifted - s).norm();
}

TEST(BlurredFeatureTest, SurroundTakesTheLightsGainFieldOutOfACoarseStage) {
  const Intrinsics k = SmallCamera();
  const FeatureSpec spec = CurrentSpec(FeatureType::kLwt);
  const std::unique_ptr<BlurredFeature> gaussian = MakeBlurredFeature(spec, k, kDepth, 16.0);
  const std::unique_ptr<BlurredFeature> banded =
      MakeBlurredFeature(spec, k, kDepth, 16.0, BlurredGrid::kBlockPerSigma, 3.0);
  const double gaussian_ratio = GainFieldAgainstShift(*gaussian, k);
  const double banded_ratio = GainFieldAgainstShift(*banded, k);
  EXPECT_GT(gaussian_ratio, 1.0) << "the gain field should dominate the plain coarse stage";
  EXPECT_LT(banded_ratio, 0.25 * gaussian_ratio);
}

// A contrast-normalised stage's features are centred, of unit RMS, and the same for the image
// under a light gain and offset (PVS: an affine map of every pixel, kept by the blur); without the
// normalisation the gain moves them.
TEST(BlurredFeatureTest, NormalisedContrastIgnoresALightGainAndOffset) {
  const Intrinsics k = SmallCamera();
  const FeatureSpec spec = CurrentSpec(FeatureType::kPvs);
  const std::unique_ptr<BlurredFeature> normalised = MakeBlurredFeature(
      spec, k, kDepth, 8.0, BlurredGrid::kBlockPerSigma, BlurredFeature::kNoSurround, true);
  const std::unique_ptr<BlurredFeature> plain = MakeBlurredFeature(spec, k, kDepth, 8.0);
  GrayImage gray;
  DepthImage depth;
  testing::RenderPlanarTexture(k, 0.8, Eigen::Isometry3d::Identity(), &gray, &depth);
  const GrayImage lit = (0.6 * gray.array() + 20.0).matrix();
  const int n = normalised->dimension();
  Eigen::VectorXd s(n), s_lit(n), plain_s(n), plain_lit(n);
  normalised->ComputeFeatures(gray, s);
  normalised->ComputeFeatures(lit, s_lit);
  plain->ComputeFeatures(gray, plain_s);
  plain->ComputeFeatures(lit, plain_lit);
  EXPECT_NEAR(s.mean(), 0.0, 1e-12);
  EXPECT_NEAR(s.norm() / std::sqrt(n), 1.0, 1e-12);
  EXPECT_LT((s_lit - s).norm(), 1e-9 * s.norm());
  EXPECT_GT((plain_lit - plain_s).norm(), 0.1 * plain_s.norm());
}

TEST(BlurredFeatureFactoryTest, NormalisedSubbandsAreRefused) {
  FeatureSpec spec = CurrentSpec(FeatureType::kLwt);
  spec.normalize = true;
  EXPECT_THROW(MakeBlurredFeature(spec, SmallCamera(), kDepth, 8.0), pvsim::InputError);
}

TEST(BlurredFeatureFactoryTest, SurroundRatiosBetweenZeroAndOneOrTooWideAreRefused) {
  const FeatureSpec spec = CurrentSpec(FeatureType::kPvs);
  for (const double ratio : {0.5, 1.0, -2.0}) {
    try {
      MakeBlurredFeature(spec, SmallCamera(), kDepth, 8.0, BlurredGrid::kBlockPerSigma, ratio);
      ADD_FAILURE() << "ratio " << ratio << " accepted";
    } catch (const pvsim::InputError& error) {
      EXPECT_NE(std::string(error.what()).find("schedule.surround_ratio"), std::string::npos);
    }
  }
  // On every pixel (block_per_sigma 0) a 16 px stage's surround of 8σ = 128 px exceeds the blur.
  EXPECT_THROW(MakeBlurredFeature(spec, SmallCamera(), kDepth, 16.0, 0.0, 8.0), pvsim::InputError);
  EXPECT_NO_THROW(MakeBlurredFeature(spec, SmallCamera(), kDepth, 16.0, 0.0, 3.0));
}

TEST(BlurredGridTest, BlocksAsWideAsSigmaWhileTheGridKeepsItsSamples) {
  const Intrinsics k = Intrinsics::FromFovy(320, 240, 2.0 * std::atan(120.0 / 870.0));
  const PixelRegion region{3, 3, 234, 314};
  const BlurredGrid two = BlurredGrid::For(k, region, 2.0, 7, 4);
  EXPECT_EQ(two.block_px, 2);
  EXPECT_EQ(two.coarse_rows, 117);
  EXPECT_EQ(two.coarse_cols, 157);
  EXPECT_EQ(two.coarse_border, 4);
  // 24 px blocks would leave 234 / 24 = 9 rows: the blocks shrink until 24 samples remain inside
  // f's border of one.
  const BlurredGrid wide = BlurredGrid::For(k, region, 24.0, 7, 4);
  EXPECT_EQ(wide.block_px, 9);
  EXPECT_EQ(wide.coarse_rows - 2 * wide.coarse_border, 24);
  EXPECT_EQ(BlurredGrid::For(k, region, 1.5, 7, 4).block_px, 1);
  EXPECT_EQ(BlurredGrid::For(k, region, 1.5, 7, 4, 1.5).block_px, 2);
  EXPECT_EQ(BlurredGrid::For(k, region, 0.5, 7, 4).block_px, 1);
  // A transform that needs 32 samples keeps the blocks smaller still.
  EXPECT_EQ(BlurredGrid::For(k, region, 24.0, 7, 32).block_px, 6);
  for (const double sigma : {0.5, 1.5, 2.0, 5.5, 24.0}) {
    const BlurredGrid grid = BlurredGrid::For(k, region, sigma, 7, 4);
    const double d = grid.block_px;
    const double variance = (d * d - 1.0) / 12.0 + std::pow(grid.coarse_sigma_px * d, 2);
    EXPECT_NEAR(std::sqrt(variance), sigma, 1e-12) << sigma;
    // The coarse pinhole projects a point where the full one does, in coarse samples.
    const double x = 0.07;
    const double u = k.fx * x + k.cx;
    const double coarse_u = (u - region.col - 0.5 * (d - 1.0)) / d;
    EXPECT_NEAR(grid.coarse_intrinsics.fx * x + grid.coarse_intrinsics.cx, coarse_u, 1e-12);
  }
}

TEST(BlurredFeatureTest, CoarseGridSeesTheBlockAveragesOfTheImage) {
  // A linear ramp survives block averaging and a Gaussian unchanged away from the edges (both are
  // symmetric with unit mass), so each coarse sample of PVS (no f border beyond one sample) is the
  // ramp at its block's centre.
  const Intrinsics k = SmallCamera();
  FeatureSpec spec = CurrentSpec(FeatureType::kPvs);
  spec.border = 4;
  const std::unique_ptr<BlurredFeature> feature = MakeBlurredFeature(spec, k, kDepth, 2.0);
  const BlurredGrid& grid = feature->grid();
  ASSERT_EQ(grid.block_px, 2);
  GrayImage ramp(k.height, k.width);
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) ramp(v, u) = 20.0 + 0.5 * u + 0.25 * v;
  }
  Eigen::VectorXd s(feature->dimension());
  feature->ComputeFeatures(ramp, s);
  const int inside_cols = grid.coarse_cols - 2 * grid.coarse_border;
  ASSERT_EQ(s.size(), inside_cols * (grid.coarse_rows - 2 * grid.coarse_border));
  const int i = grid.coarse_rows / 2, j = grid.coarse_cols / 2;
  const double u = grid.region.col + j * 2 + 0.5, v = grid.region.row + i * 2 + 0.5;
  const int index = (i - grid.coarse_border) * inside_cols + (j - grid.coarse_border);
  EXPECT_NEAR(s[index], 20.0 + 0.5 * u + 0.25 * v, 1e-9);
}

}  // namespace
}  // namespace pvsim::vision
