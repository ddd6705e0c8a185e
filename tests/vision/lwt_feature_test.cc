// Tests of the LWT feature: region cropping, subband gathering, L = T(L_I), normalisation and its
// L.
#include "vision/lwt_feature.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "core/errors.h"
#include "vision/planar_texture.h"
#include "vision/simd.h"

namespace pvsim::vision {
namespace {

Intrinsics ThesisCamera(int width = 160, int height = 120) {
  Intrinsics k = Intrinsics::FromFovy(width, height, 2.0 * std::atan(0.5 * height / 435.0));
  return k;  // fx = fy = 435 px at 160×120, the thesis camera at half resolution
}

GrayImage RandomImage(const Intrinsics& k, unsigned seed) {
  std::mt19937 generator(seed);
  std::uniform_real_distribution<double> gray(0.0, 255.0);
  GrayImage image(k.height, k.width);
  for (Eigen::Index i = 0; i < image.size(); ++i) image.data()[i] = gray(generator);
  return image;
}

TEST(LwtFeatureTest, RegionIsTheBorderedImageCroppedRightAndBottomToAMultipleOf2J) {
  const Intrinsics k = Intrinsics::FromFovy(320, 240, 0.27);
  LwtOptions options;
  options.levels = 3;
  LwtFeature feature(k, options);
  EXPECT_EQ(feature.region().row, 10);
  EXPECT_EQ(feature.region().col, 10);
  EXPECT_EQ(feature.region().rows, 216);      // 220 → multiple of 8
  EXPECT_EQ(feature.region().cols, 296);      // 300 → multiple of 8
  EXPECT_EQ(feature.dimension(), 216 * 296);  // every subband
  options.subbands = {{Subband{SubbandKind::kA, 3}, 1.0}, {Subband{SubbandKind::kD, 1}, 2.0}};
  LwtFeature two(k, options);
  EXPECT_EQ(two.dimension(), 27 * 37 + 108 * 148);
  EXPECT_EQ(two.subband_offset(1), 27 * 37);
}

TEST(LwtFeatureTest, FeaturesAreWeightedSubbandsOfTheTransformedRegion) {
  const Intrinsics k = ThesisCamera();
  const GrayImage image = RandomImage(k, 4);
  LwtOptions options;
  options.levels = 2;
  options.filter = LiftingFilter::kCdf97;
  options.subbands = {{Subband{SubbandKind::kV, 1}, 0.5}, {Subband{SubbandKind::kA, 2}, 3.0}};
  LwtFeature feature(k, options);
  Eigen::VectorXd s(feature.dimension());
  feature.ComputeFeatures(image, s);
  Image region = image.block(10, 10, 100, 140);
  LiftingTransform transform(100, 140, 2, LiftingFilter::kCdf97);
  transform.Forward(region);
  const SubbandBlock v1 = transform.Block({SubbandKind::kV, 1});
  const SubbandBlock a2 = transform.Block({SubbandKind::kA, 2});
  EXPECT_DOUBLE_EQ(s(0), 0.5 * region(v1.row, v1.col));
  EXPECT_DOUBLE_EQ(s(v1.cols + 2), 0.5 * region(v1.row + 1, v1.col + 2));
  const Eigen::Index a_first = static_cast<Eigen::Index>(v1.rows) * v1.cols;
  EXPECT_DOUBLE_EQ(s(a_first + 3), 3.0 * region(a2.row, a2.col + 3));
  EXPECT_DOUBLE_EQ(s(s.size() - 1), 3.0 * region(a2.rows - 1, a2.cols - 1));
}

TEST(LwtFeatureTest, InteractionIsTheTransformOfEachColumnOfTheLuminanceInteraction) {
  const Intrinsics k = ThesisCamera();
  const GrayImage image = RandomImage(k, 5);
  LwtOptions options;
  options.levels = 2;
  options.filter = LiftingFilter::kHaar;
  LwtFeature feature(k, options);
  InteractionMatrix L(feature.dimension(), 6);
  const Frame frame{&image, nullptr, k};
  feature.ComputeInteraction(frame, L);
  // Column k of L_I as an image of the region, transformed, compared with the gathered subband A2.
  LuminanceInteraction rows(k, feature.region(), GradientFilter::kVisp7, DepthMode::kConstant, 0.8);
  InteractionMatrix L_I(feature.region().size(), 6);
  rows.ComputeRows(frame, 0, feature.region().rows, L_I.data(), 6, 1);
  LiftingTransform transform(100, 140, 2, LiftingFilter::kHaar);
  for (int c = 0; c < 6; ++c) {
    Image column =
        Eigen::Map<const Eigen::VectorXd, 0, Eigen::InnerStride<6>>(L_I.data() + c, L_I.rows())
            .reshaped<Eigen::RowMajor>(100, 140);
    transform.Forward(column);
    EXPECT_DOUBLE_EQ(L(0, c), column(0, 0));
    EXPECT_DOUBLE_EQ(L(25 * 35 + 2, c), column(25, 2));  // first row of H2: rows 25.., cols 0..35
  }
}

TEST(LwtFeatureTest, NormalisedFeaturesAreUnchangedByGainAndOffset) {
  const Intrinsics k = ThesisCamera();
  const GrayImage image = RandomImage(k, 6);
  const GrayImage changed = 1.7 * image.array() + 23.0;
  for (LiftingFilter filter : {LiftingFilter::kHaar, LiftingFilter::kCdf53, LiftingFilter::kCdf97,
                               LiftingFilter::kThesis}) {
    LwtOptions options;
    options.filter = filter;
    options.normalise = true;
    LwtFeature feature(k, options);
    Eigen::VectorXd s(feature.dimension()), s_changed(feature.dimension());
    feature.ComputeFeatures(image, s);
    feature.ComputeFeatures(changed, s_changed);
    EXPECT_LE((s - s_changed).cwiseAbs().maxCoeff(), 1e-10) << ToString(filter);
    EXPECT_GT(s.cwiseAbs().maxCoeff(), 0.5);
  }
}

TEST(LwtFeatureTest, NormalisedInteractionKeepsEachSubbandCentredAndOfUnitVariance) {
  const Intrinsics k = ThesisCamera();
  const GrayImage image = RandomImage(k, 7);
  LwtOptions options;
  options.normalise = true;
  LwtFeature feature(k, options);
  InteractionMatrix L(feature.dimension(), 6);
  Eigen::VectorXd z(feature.dimension());
  feature.ComputeFeatures(image, z);
  feature.ComputeInteraction(Frame{&image, nullptr, k}, L);
  for (std::size_t b = 0; b < feature.subbands().size(); ++b) {
    const Eigen::Index first = feature.subband_offset(b);
    const Eigen::Index n = feature.subband_offset(b + 1) - first;
    // Σz = 0 and zᵀz = n for every image, so their time derivatives 1ᵀL_z and zᵀL_z vanish.
    EXPECT_NEAR(z.segment(first, n).sum(), 0.0, 1e-9);
    EXPECT_NEAR(z.segment(first, n).squaredNorm(), static_cast<double>(n), 1e-8 * n);
    const double scale = L.middleRows(first, n).cwiseAbs().maxCoeff();
    EXPECT_LE(L.middleRows(first, n).colwise().sum().cwiseAbs().maxCoeff(), 1e-9 * scale * n);
    EXPECT_LE((z.segment(first, n).transpose() * L.middleRows(first, n)).cwiseAbs().maxCoeff(),
              1e-9 * scale * n);
  }
}

// The current-mode Update (the one-pass stream of every filter, non-normalised; the general path
// of Feature when normalised) against the unfused reference: ComputeFeatures and
// ComputeInteraction (the whole-image transforms) of the same frame, e = s − s*, H = LᵀL and
// g = Lᵀe by Eigen, on random images of odd and even sizes, J = 1..4, every filter, every kernel
// level, constant and rendered depth, all subbands or a weighted subset, L at the current image or
// the mean ½(L + L*) (fused through the mean gradient with constant depth).
using StreamParam = std::tuple<LiftingFilter, int, bool>;  // filter, J, odd image size

// Every kernel level with L at the current image, and the best one with the mean L.
std::vector<std::pair<simd::Level, InteractionMode>> LevelsAndModes() {
  return {{simd::Level::kBaseline, InteractionMode::kCurrent},
          {simd::Level::kAvx2, InteractionMode::kCurrent},
          {simd::Level::kAvx512, InteractionMode::kCurrent},
          {simd::Level::kBaseline, InteractionMode::kMean},
          {simd::Level::kAvx512, InteractionMode::kMean}};
}

class LwtFeatureStreamTest : public ::testing::TestWithParam<StreamParam> {
 protected:
  void TearDown() override { simd::ResetLevel(); }
};

TEST_P(LwtFeatureStreamTest, UpdateEqualsTheUnfusedReference) {
  const auto [filter, levels, odd] = GetParam();
  const Intrinsics k = odd ? ThesisCamera(147, 113) : ThesisCamera(180, 136);
  std::mt19937 generator(17u + levels);
  std::uniform_real_distribution<double> depth_value(0.5, 1.5);
  DepthImage depth(k.height, k.width);
  for (Eigen::Index i = 0; i < depth.size(); ++i) depth.data()[i] = depth_value(generator);
  const GrayImage desired = RandomImage(k, 21u + levels), current = RandomImage(k, 22u + levels);
  for (const bool normalise : {false, true}) {
    for (const DepthMode depth_mode : {DepthMode::kConstant, DepthMode::kRendered}) {
      for (const bool subset : {false, true}) {
        for (const auto& [level, mode] : LevelsAndModes()) {
          simd::ForceLevel(level);
          LwtOptions options;
          options.levels = levels;
          options.filter = filter;
          options.normalise = normalise;
          if (subset) {  // weighted, out of order, both channels of the first and last levels
            options.subbands.push_back({Subband{SubbandKind::kD, 1}, 0.5});
            options.subbands.push_back({Subband{SubbandKind::kA, levels}, 2.0});
            options.subbands.push_back({Subband{SubbandKind::kH, levels}, 1.5});
            options.subbands.push_back({Subband{SubbandKind::kV, 1}, 0.25});
          }
          options.luminance.depth = depth_mode;
          options.luminance.interaction = mode;
          LwtFeature feature(k, options), reference(k, options);
          const Frame desired_frame{&desired, &depth, k}, frame{&current, &depth, k};
          feature.SetDesired(desired_frame);
          feature.Update(frame);
          feature.Update(frame);  // a second pass through the stream gives the same
          const int n = feature.dimension();
          Eigen::VectorXd s_star(n), s(n);
          InteractionMatrix L(n, 6);
          reference.ComputeFeatures(desired, s_star);
          reference.ComputeFeatures(current, s);
          reference.ComputeInteraction(frame, L);
          if (mode == InteractionMode::kMean) {
            InteractionMatrix L_star(n, 6);
            reference.ComputeInteraction(desired_frame, L_star);
            L = 0.5 * (L + L_star);
          }
          const Eigen::VectorXd e = s - s_star;
          const Matrix6d H = L.transpose() * L;
          const Vector6d g = L.transpose() * e;
          const std::string what = std::string(ToString(filter)) + " J" + std::to_string(levels) +
                                   (normalise ? " normalised" : "") +
                                   (depth_mode == DepthMode::kRendered ? " rendered" : "") +
                                   (subset ? " subset " : " all ") + simd::LevelName(level) +
                                   " " + ToString(mode);
          EXPECT_LE((feature.features() - s).norm(), 1e-12 * s.norm()) << what;
          EXPECT_LE((feature.error() - e).norm(), 1e-12 * e.norm()) << what;
          EXPECT_LE((feature.interaction() - L).norm(), 1e-12 * L.norm()) << what;
          EXPECT_LE((feature.gradient() - g).norm(), 1e-12 * g.norm()) << what;
          for (int a = 0; a < 6; ++a) {
            for (int b = 0; b < 6; ++b) {
              EXPECT_NEAR(feature.hessian()(a, b), H(a, b), 1e-12 * std::sqrt(H(a, a) * H(b, b)))
                  << what << " H(" << a << "," << b << ")";
            }
          }
        }
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(
    EveryFilterLevelAndParity, LwtFeatureStreamTest,
    ::testing::Combine(::testing::Values(LiftingFilter::kHaar, LiftingFilter::kCdf53,
                                         LiftingFilter::kCdf97, LiftingFilter::kThesis),
                       ::testing::Values(1, 2, 3, 4), ::testing::Bool()),
    [](const ::testing::TestParamInfo<StreamParam>& info) {
      return std::string(ToString(std::get<0>(info.param))) + "_J" +
             std::to_string(std::get<1>(info.param)) + (std::get<2>(info.param) ? "_odd" : "_even");
    });

// Finite differences on the analytic plane: central differences of s along each DoF against L·v.
struct FdCase {
  const char* name;
  std::vector<SubbandSelection> subbands;
  bool normalise;
  DepthMode depth;
};

class LwtFeatureFiniteDifferenceTest : public ::testing::TestWithParam<FdCase> {};

TEST_P(LwtFeatureFiniteDifferenceTest, InteractionPredictsTheChangeOnAnAnalyticPlane) {
  const FdCase& param = GetParam();
  const Intrinsics k = ThesisCamera(160, 120);
  const double Z = 0.8;
  LwtOptions options;
  options.levels = 2;
  options.subbands = param.subbands;
  options.normalise = param.normalise;
  options.luminance.depth = param.depth;
  options.luminance.desired_depth = Z;
  LwtFeature feature(k, options);
  GrayImage gray, gray_plus, gray_minus;
  DepthImage depth, depth_plus, depth_minus;
  testing::RenderPlanarTexture(k, Z, Eigen::Isometry3d::Identity(), &gray, &depth);
  InteractionMatrix L(feature.dimension(), 6);
  feature.ComputeInteraction(Frame{&gray, &depth, k}, L);
  Eigen::VectorXd s_plus(feature.dimension()), s_minus(feature.dimension());
  for (int dof = 0; dof < 6; ++dof) {
    Vector6d v = Vector6d::Zero();
    v(dof) = dof < 3 ? 0.5e-3 : 0.05 * M_PI / 180.0;  // 0.5 mm or 0.05° per unit time
    testing::RenderPlanarTexture(k, Z, ExpMap(v, 1.0), &gray_plus, &depth_plus);
    testing::RenderPlanarTexture(k, Z, ExpMap(v, -1.0), &gray_minus, &depth_minus);
    feature.ComputeFeatures(gray_plus, s_plus);
    feature.ComputeFeatures(gray_minus, s_minus);
    const Eigen::VectorXd measured = 0.5 * (s_plus - s_minus);
    const Eigen::VectorXd predicted = L * v;
    const double cosine = measured.dot(predicted) / (measured.norm() * predicted.norm());
    const double relative = (measured - predicted).norm() / predicted.norm();
    EXPECT_GE(cosine, 0.95) << param.name << " dof " << dof;
    EXPECT_LE(relative, 0.15) << param.name << " dof " << dof;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Subbands, LwtFeatureFiniteDifferenceTest,
    ::testing::Values(
        FdCase{"A2", {{Subband{SubbandKind::kA, 2}, 1.0}}, false, DepthMode::kConstant},
        FdCase{"details",
               {{Subband{SubbandKind::kH, 1}, 1.0},
                {Subband{SubbandKind::kV, 1}, 1.0},
                {Subband{SubbandKind::kD, 1}, 1.0},
                {Subband{SubbandKind::kH, 2}, 1.0},
                {Subband{SubbandKind::kV, 2}, 1.0},
                {Subband{SubbandKind::kD, 2}, 1.0}},
               false,
               DepthMode::kConstant},
        FdCase{"all", {}, false, DepthMode::kConstant},
        FdCase{"all_rendered_depth", {}, false, DepthMode::kRendered},
        FdCase{"normalised_all", {}, true, DepthMode::kConstant},
        FdCase{"normalised_A2", {{Subband{SubbandKind::kA, 2}, 1.0}}, true, DepthMode::kRendered}),
    [](const ::testing::TestParamInfo<FdCase>& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace pvsim::vision
