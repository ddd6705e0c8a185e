// Tests of the feature registry: every listed kind builds, and each bad field names itself and the
// choices.
#include "vision/feature_factory.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/errors.h"
#include "vision/luminance_feature.h"
#include "vision/lwt_feature.h"

namespace pvsim::vision {
namespace {

const Intrinsics kCamera = Intrinsics::FromFovy(320, 240, 0.2742);

constexpr double kDesiredDepth = 0.8;  // m, Z*

void ExpectInputError(const FeatureSpec& spec, const std::string& message,
                      double desired_depth = kDesiredDepth) {
  try {
    MakeFeature(spec, kCamera, desired_depth);
    ADD_FAILURE() << "no InputError, expected: " << message;
  } catch (const InputError& error) {
    EXPECT_EQ(std::string(error.what()), message);
  }
}

TEST(FeatureFactoryTest, BuildsEveryListedKind) {
  for (const FeatureType type : EnumValues<FeatureType>()) {
    FeatureSpec spec;
    spec.type = type;
    const std::unique_ptr<Feature> feature = MakeFeature(spec, kCamera, kDesiredDepth);
    ASSERT_NE(feature, nullptr);
    // lwt, J = 2: 300×220 is a multiple of 4
    EXPECT_EQ(feature->dimension(), 300 * 220) << ToString(type);
  }
  FeatureSpec spec;
  spec.type = FeatureType::kPvs;
  EXPECT_NE(dynamic_cast<LuminanceFeature*>(MakeFeature(spec, kCamera, kDesiredDepth).get()),
            nullptr);
  spec.type = FeatureType::kLwt;
  spec.subbands = {{SubbandKind::kA, 2}};
  spec.weights = {2.0};
  const std::unique_ptr<Feature> lwt = MakeFeature(spec, kCamera, kDesiredDepth);
  ASSERT_NE(dynamic_cast<LwtFeature*>(lwt.get()), nullptr);
  EXPECT_EQ(lwt->dimension(), 75 * 55);
  EXPECT_EQ(dynamic_cast<LwtFeature*>(lwt.get())->subbands()[0].weight, 2.0);
}

TEST(FeatureFactoryTest, DefaultsAreTheSpecDefaults) {
  // The defaults users run (scenes/default.yaml leaves features.* unset but features.type).
  const FeatureSpec spec;
  EXPECT_EQ(spec.type, FeatureType::kLwt);
  EXPECT_EQ(spec.gradient, GradientFilter::kVisp7);
  EXPECT_EQ(spec.interaction, InteractionMode::kMean);
  EXPECT_EQ(spec.subbands, AllSubbands(spec.levels));
  EXPECT_EQ(spec.weights.size(), spec.subbands.size());
}

TEST(FeatureFactoryTest, BadFieldsNameTheFieldAndTheProblem) {
  FeatureSpec spec;
  spec.type = FeatureType::kPvs;
  spec.border = 2;
  ExpectInputError(spec, "spec: features.border: must be >= 3 for the visp7 gradient, got 2");
  spec.border = 120;
  ExpectInputError(spec, "spec: features.border: leaves no pixel of the 320x240 image, got 120");
  spec = FeatureSpec();
  ExpectInputError(spec, "spec: target.depth: must be > 0, got -1", -1.0);
  spec = FeatureSpec();
  spec.levels = 6;
  ExpectInputError(spec, "spec: features.levels: must be in 1..5, got 6");
  spec.levels = 2;
  spec.weights = {1.0};
  ExpectInputError(spec, "spec: features.weights: has 1 entries but features.subbands has 7");
  spec.subbands = {{SubbandKind::kA, 1}};
  ExpectInputError(
      spec,
      "spec: features.subbands: subband 'A1' does not exist with levels = 2 (A only at level J)");
  spec.subbands = {{SubbandKind::kH, 3}};
  ExpectInputError(
      spec,
      "spec: features.subbands: subband 'H3' does not exist with levels = 2 (A only at level J)");
  spec.subbands = {{SubbandKind::kD, 1}};
  spec.weights = {0.0};
  ExpectInputError(spec, "spec: features.subbands: weight of D1 must be > 0, got 0");
}

TEST(FeatureFactoryTest, SubbandNames) {
  EXPECT_EQ(SubbandName({SubbandKind::kA, 2}), "A2");
  EXPECT_EQ(SubbandName({SubbandKind::kH, 1}), "H1");
  EXPECT_EQ(SubbandName({SubbandKind::kV, 3}), "V3");
  EXPECT_EQ(SubbandName({SubbandKind::kD, 5}), "D5");
}

}  // namespace
}  // namespace pvsim::vision
