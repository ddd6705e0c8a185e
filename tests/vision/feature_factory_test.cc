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

void ExpectInputError(const FeatureSpec& spec, const std::string& message) {
  try {
    MakeFeature(spec, kCamera);
    ADD_FAILURE() << "no InputError, expected: " << message;
  } catch (const InputError& error) {
    EXPECT_EQ(std::string(error.what()), message);
  }
}

TEST(FeatureFactoryTest, BuildsEveryListedKind) {
  for (const std::string& type : FeatureTypes()) {
    FeatureSpec spec;
    spec.type = type;
    const std::unique_ptr<Feature> feature = MakeFeature(spec, kCamera);
    ASSERT_NE(feature, nullptr);
    EXPECT_EQ(feature->dimension(), 300 * 220) << type;  // lwt, J = 2: 300×220 is a multiple of 4
  }
  FeatureSpec spec;
  EXPECT_NE(dynamic_cast<LuminanceFeature*>(MakeFeature(spec, kCamera).get()), nullptr);
  spec.type = "lwt";
  spec.subbands = {{"A2", 2.0}};
  const std::unique_ptr<Feature> lwt = MakeFeature(spec, kCamera);
  ASSERT_NE(dynamic_cast<LwtFeature*>(lwt.get()), nullptr);
  EXPECT_EQ(lwt->dimension(), 75 * 55);
  EXPECT_EQ(dynamic_cast<LwtFeature*>(lwt.get())->subbands()[0].weight, 2.0);
}

TEST(FeatureFactoryTest, UnknownTypeNamesTheValidOnes) {
  FeatureSpec spec;
  spec.type = "dct";
  ExpectInputError(spec, "spec: features.type: unknown feature type 'dct'; valid: pvs, lwt");
}

TEST(FeatureFactoryTest, BadFieldsNameTheFieldAndTheProblem) {
  FeatureSpec spec;
  spec.gradient = "prewitt";
  ExpectInputError(
      spec,
      "spec: features.gradient: unknown filter 'prewitt'; valid: visp, central, sobel, central8");
  spec = FeatureSpec();
  spec.depth = "stereo";
  ExpectInputError(spec, "spec: features.depth: unknown value 'stereo'; valid: constant, rendered");
  spec = FeatureSpec();
  spec.interaction = "average";
  ExpectInputError(
      spec, "spec: features.interaction: unknown value 'average'; valid: desired, current, mean");
  spec = FeatureSpec();
  spec.border = 2;
  ExpectInputError(spec, "spec: features.border: must be >= 3 for the visp gradient, got 2");
  spec.border = 120;
  ExpectInputError(spec, "spec: features.border: leaves no pixel of the 320x240 image, got 120");
  spec = FeatureSpec();
  spec.desired_depth = -1.0;
  ExpectInputError(spec, "spec: target.depth: must be > 0, got -1");
  spec = FeatureSpec();
  spec.type = "lwt";
  spec.levels = 6;
  ExpectInputError(spec, "spec: features.levels: must be in 1..5, got 6");
  spec.levels = 2;
  spec.filter = "db4";
  ExpectInputError(
      spec, "spec: features.filter: unknown filter 'db4'; valid: haar, cdf53, cdf97, thesis");
  spec.filter = "cdf53";
  spec.subbands = {{"Q1", 1.0}};
  ExpectInputError(spec,
                   "spec: features.subbands: unknown subband 'Q1'; valid: A<J>, H<j>, V<j>, D<j> "
                   "with 1 <= j <= J");
  spec.subbands = {{"A1", 1.0}};
  ExpectInputError(
      spec,
      "spec: features.subbands: subband 'A1' does not exist with levels = 2 (A only at level J)");
  spec.subbands = {{"H3", 1.0}};
  ExpectInputError(
      spec,
      "spec: features.subbands: subband 'H3' does not exist with levels = 2 (A only at level J)");
  spec.subbands = {{"D1", 0.0}};
  ExpectInputError(spec, "spec: features.subbands: weight of D1 must be > 0, got 0");
}

TEST(FeatureFactoryTest, SubbandNamesRoundTrip) {
  for (const char* name : {"A2", "H1", "V3", "D5"}) {
    Subband subband;
    ASSERT_TRUE(ParseSubband(name, &subband));
    EXPECT_EQ(SubbandName(subband), name);
  }
  Subband subband;
  EXPECT_TRUE(ParseSubband("A_2", &subband));
  EXPECT_EQ(subband.level, 2);
  EXPECT_FALSE(ParseSubband("A", &subband));
  EXPECT_FALSE(ParseSubband("A12", &subband));
  EXPECT_FALSE(ParseSubband("H0", &subband));
}

}  // namespace
}  // namespace pvsim::vision
