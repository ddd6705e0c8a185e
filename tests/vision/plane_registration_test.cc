// The global registration against the renderer: starts as far as the convergence sweep's hardest
// level, on textures where a descent on the image fails from there (a repetitive pattern, fine
// random texture, a text page), rendered through the arm and OSMesa; the registered pose is
// compared with the true one, c T c* = (c*Tc)⁻¹ from the camera poses the arm reaches.
#include "vision/plane_registration.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "support/rendered_pair.h"
#include "support/scene.h"

namespace pvsim::vision {
namespace {

using pvsim::testing::RenderedPair;
using pvsim::testing::RenderPair;
using pvsim::testing::ThetaUOffset;

struct HardStart {
  std::string texture;
  world::StartOffset offset;
};

// Starts of the texture benchmark's draws (seed 2612) from which the default servo stalls
// hundreds of millimetres away: 74–96 mm and 33–45° offsets, the camera 280–440 mm from its goal.
std::vector<HardStart> HardStarts() {
  return {
      {"brick", ThetaUOffset({-30.35, 17.58, -65.62}, {-16.81, 21.72, 18.43})},
      {"brick", ThetaUOffset({-33.95, -46.96, 76.60}, {12.63, -23.51, 36.28})},
      {"gravel", ThetaUOffset({-30.35, 17.58, -65.62}, {-16.81, 21.72, 18.43})},
      {"text-page", ThetaUOffset({-33.95, -46.96, 76.60}, {12.63, -23.51, 36.28})},
  };
}

// The registered pose within `metres` and `degrees` of the true c T c*.
void ExpectPoseWithin(const PlaneRegistrationResult& result, const RenderedPair& pair,
                      double metres, double degrees) {
  const Eigen::Isometry3d error = result.current_T_desired.inverse() * pair.current_T_desired;
  EXPECT_LT(error.translation().norm(), metres);
  EXPECT_LT(Eigen::AngleAxisd(error.linear()).angle() * kRadToDeg, degrees);
}

TEST(PlaneRegistrationTest, FindsFarStartsOnTexturesWithoutCoarseStructure) {
  for (const HardStart& start : HardStarts()) {
    SCOPED_TRACE(start.texture);
    const RenderedPair pair = RenderPair(start.texture, start.offset);
    const world::World world(pvsim::testing::ThesisWorldOptions());
    PlaneRegistration registration(world.intrinsics(), pvsim::testing::kThesisDepth);
    registration.SetDesired(pair.desired);
    const PlaneRegistrationResult result = registration.Register(pair.current);
    // The camera starts 280–440 mm and 33–45° from its goal; the registration leaves a few mm.
    EXPECT_GT(pair.current_T_desired.translation().norm(), 0.25);
    ExpectPoseWithin(result, pair, 5e-3, 0.5);
    EXPECT_GT(result.correlation, 0.8);
    EXPECT_GT(result.overlap, 0.5);  // the servo follows from 0.5
    EXPECT_TRUE(result.searched);
  }
}

// A start of the benchmark's hardest level that the grid alone misses: the target tilted 45.5° in
// view, 59 % of I* seen. No hypothesis of the 7° grid comes near it (on gravel the best refines to
// 0.23 and 380 mm off, on text-page to 0.75 and 130 mm off with the rotation turned by 180°); the
// finer pass finds it, on gravel from the tilts between the grid's, on text-page from a second
// shift peak of the repeated lines.
TEST(PlaneRegistrationTest, AFinerPassFindsATiltedStartTheGridMisses) {
  const world::StartOffset offset = ThetaUOffset({63.83, -77.23, 28.58}, {45.25, -5.08, 8.41});
  for (const std::string texture : {"gravel", "text-page"}) {
    SCOPED_TRACE(texture);
    const RenderedPair pair = RenderPair(texture, offset);
    const world::World world(pvsim::testing::ThesisWorldOptions());
    PlaneRegistration registration(world.intrinsics(), pvsim::testing::kThesisDepth);
    registration.SetDesired(pair.desired);
    const PlaneRegistrationResult result = registration.Register(pair.current);
    const double tilt_deg = std::acos(pair.current_T_desired.linear()(2, 2)) * kRadToDeg;
    EXPECT_GT(tilt_deg, 45.0);
    ExpectPoseWithin(result, pair, 5e-3, 0.5);
    EXPECT_GT(result.correlation, 0.95);
    EXPECT_TRUE(result.searched);
  }
}

// A start of sparse (a mid-gray field with a few discs), tilted 36°, 84 % of I* in view, that the
// grid and the finer pass both miss: the discs' spectra are nearly round, so the highest peak of
// the log-polar correlation is the wrong rotation (the best refinement of both passes ends at ZNCC
// 0.00, 291 mm off). The rotations pass's lower peaks hold the right one.
TEST(PlaneRegistrationTest, ARotationsPassFindsASparseStartWhoseSpectraMislead) {
  const world::StartOffset offset =
      ThetaUOffset({-6.441, 54.071, 70.232}, {14.374, -33.330, 21.188});
  const RenderedPair pair = RenderPair("sparse", offset);
  const world::World world(pvsim::testing::ThesisWorldOptions());
  PlaneRegistration registration(world.intrinsics(), pvsim::testing::kThesisDepth);
  registration.SetDesired(pair.desired);
  const PlaneRegistrationResult result = registration.Register(pair.current);
  ExpectPoseWithin(result, pair, 5e-3, 0.5);
  EXPECT_GT(result.correlation, 0.95);
  EXPECT_GT(result.overlap, 0.8);
  EXPECT_TRUE(result.searched);
}

// A start of sparse tilted 29°, 70 % of I* in view (the texture benchmark's trial 62), where over
// half of I* wrong poses that lay a disc on one of I*'s correlate above the confidence rule's 0.95:
// from the first of them the servo stalled 792 mm away. The true pose's hypothesis ranks 97th of
// the grid's, and refined it correlates above every wrong one. 80 % of I*'s squared deviations are
// held by 1.2 % of its pixels; gravel's by a third.
TEST(PlaneRegistrationTest, ASparseTargetRefinesEveryPassAndKeepsTheBest) {
  const RenderedPair pair =
      RenderPair("sparse", ThetaUOffset({16.614, 58.017, -61.395}, {-12.027, -26.302, 22.975}));
  const world::World world(pvsim::testing::ThesisWorldOptions());
  PlaneRegistration registration(world.intrinsics(), pvsim::testing::kThesisDepth);
  registration.SetDesired(pair.desired);
  EXPECT_TRUE(registration.SparseDetail());
  const PlaneRegistrationResult result = registration.Register(pair.current);
  EXPECT_GT(pair.current_T_desired.translation().norm(), 0.25);
  ExpectPoseWithin(result, pair, 5e-3, 0.5);
  EXPECT_GT(result.correlation, 0.99);
  EXPECT_TRUE(result.searched);

  PlaneRegistration detailed(world.intrinsics(), pvsim::testing::kThesisDepth);
  detailed.SetDesired(RenderPair("gravel", HardStarts()[0].offset).desired);
  EXPECT_FALSE(detailed.SparseDetail());
}

// Cameras whose sides are not multiples of 4 (318×238 and 250×190, downsampled to 158×118 and
// 124×94: the sides rounded down to even, the intrinsics scaled by the exact ratio), with the thesis
// camera's 15.7° vertical field of view, from a far brick start. The scene's off-screen buffer
// (320×240) holds no camera wide enough to be downsampled by more than 2; the factor is checked
// alone.
TEST(PlaneRegistrationTest, FindsAFarStartThroughCamerasOfOtherSizes) {
  for (const auto& [width, height] : {std::pair{318, 238}, std::pair{250, 190}}) {
    SCOPED_TRACE(std::to_string(width) + "x" + std::to_string(height));
    world::WorldOptions options = pvsim::testing::ThesisWorldOptions();
    options.camera.width = width;
    options.camera.height = height;
    const RenderedPair pair = RenderPair("brick", HardStarts()[0].offset, options);
    const world::World world(options);
    PlaneRegistration registration(world.intrinsics(), pvsim::testing::kThesisDepth);
    registration.SetDesired(pair.desired);
    const PlaneRegistrationResult result = registration.Register(pair.current);
    ExpectPoseWithin(result, pair, 5e-3, 0.5);
    EXPECT_GT(result.correlation, 0.8);
  }
  const auto camera = [](int width, int height) {
    return Intrinsics::FromFovy(width, height, 0.27);
  };
  EXPECT_EQ(PlaneRegistration::DownsampleFactor(camera(320, 240)), 2);
  EXPECT_EQ(PlaneRegistration::DownsampleFactor(camera(512, 384)), 2);
  EXPECT_EQ(PlaneRegistration::DownsampleFactor(camera(660, 500)), 3);
  EXPECT_EQ(PlaneRegistration::DownsampleFactor(camera(1920, 1080)), 8);
  EXPECT_TRUE(PlaneRegistration::SupportedCamera(camera(1920, 1080)));  // 240×134
  EXPECT_FALSE(PlaneRegistration::SupportedCamera(camera(4096, 64)));   // 16 × 4: too thin
  EXPECT_FALSE(PlaneRegistration::SupportedCamera(camera(31, 240)));
}

// A start near its goal (the convergence sweep's level 1: 30 mm, 12°) on a repetitive pattern, where
// a shifted copy of the pattern also correlates: the refined start is confident, so Register ends
// without the tilt search and returns the true pose, not an alias.
TEST(PlaneRegistrationTest, ANearStartIsTheStartRefinedWithoutASearch) {
  const RenderedPair pair = RenderPair("brick", ThetaUOffset({12.0, -20.0, 19.0}, {6.0, -8.0, 6.0}));
  const world::World world(pvsim::testing::ThesisWorldOptions());
  PlaneRegistration registration(world.intrinsics(), pvsim::testing::kThesisDepth);
  registration.SetDesired(pair.desired);
  const PlaneRegistrationResult result = registration.Register(pair.current);
  EXPECT_GT(pair.current_T_desired.translation().norm(), 0.02);
  ExpectPoseWithin(result, pair, 1e-3, 0.1);
  EXPECT_GE(result.correlation, PlaneRegistration::kConfidentCorrelation);
  EXPECT_FALSE(result.searched);
}

// A spot of light on the start view (the image multiplied by 1 + 1.5 exp(−r²/2s²), s = 80 px,
// off-centre, as the thesis variation's spot brightens part of the view): a low-contrast texture's
// match then correlates poorly as a whole, and without the normalisation the servo would not follow
// it; divided by their local means, both images match again.
TEST(PlaneRegistrationTest, NormalisedLightFindsAStartUnderASpot) {
  const HardStart start = {"grass-low-contrast", HardStarts()[0].offset};
  const RenderedPair pair = RenderPair(start.texture, start.offset);
  GrayImage lit = pair.current;
  for (Eigen::Index v = 0; v < lit.rows(); ++v) {
    for (Eigen::Index u = 0; u < lit.cols(); ++u) {
      const double r2 = std::pow(u - 220.0, 2) + std::pow(v - 80.0, 2);
      lit(v, u) *= 1.0 + 1.5 * std::exp(-r2 / (2.0 * 80.0 * 80.0));
    }
  }
  const world::World world(pvsim::testing::ThesisWorldOptions());
  PlaneRegistration plain(world.intrinsics(), pvsim::testing::kThesisDepth);
  plain.SetDesired(pair.desired);
  const double plain_correlation = plain.Register(lit).correlation;
  EXPECT_LT(plain_correlation, 0.8);
  PlaneRegistration normalised(world.intrinsics(), pvsim::testing::kThesisDepth, true);
  normalised.SetDesired(pair.desired);
  const PlaneRegistrationResult result = normalised.Register(lit);
  ExpectPoseWithin(result, pair, 5e-3, 0.5);
  EXPECT_GT(result.correlation, 0.8);
  EXPECT_GT(result.overlap, 0.5);
  EXPECT_GT(result.correlation, plain_correlation + 0.1);
}

// The check on arrival: the refinement alone, from a pose 3 mm and 0.3° off the true one, returns
// the true one.
TEST(PlaneRegistrationTest, RefinementFromANearbyPoseFindsTheTrueOne) {
  const RenderedPair pair = RenderPair("gravel", HardStarts()[1].offset);
  const world::World world(pvsim::testing::ThesisWorldOptions());
  PlaneRegistration registration(world.intrinsics(), pvsim::testing::kThesisDepth);
  registration.SetDesired(pair.desired);
  Vector6d near;
  near << 0.002, -0.002, 0.001, 0.2 / kRadToDeg, 0.0, -0.2 / kRadToDeg;
  const Eigen::Isometry3d guess = ExpMap(near, 1.0) * pair.current_T_desired;
  const PlaneRegistrationResult result = registration.Refine(pair.current, guess);
  ExpectPoseWithin(result, pair, 1e-3, 0.1);
  EXPECT_GT(result.correlation, 0.95);
}

TEST(PlaneRegistrationTest, ReportsNoMatchForAnImageOfSomethingElse) {
  const RenderedPair pair = RenderPair("brick", HardStarts()[0].offset);
  const world::World world(pvsim::testing::ThesisWorldOptions());
  PlaneRegistration registration(world.intrinsics(), pvsim::testing::kThesisDepth);
  registration.SetDesired(pair.desired);
  // A uniform image: nothing correlates (the zero-variance guard's −1).
  const PlaneRegistrationResult flat =
      registration.Register(GrayImage::Constant(pair.current.rows(), pair.current.cols(), 128.0));
  EXPECT_LT(flat.correlation, 0.1);
  // Another texture's view: the best homography correlates far less than the true match does.
  const RenderedPair other = RenderPair("gravel", HardStarts()[0].offset);
  const PlaneRegistrationResult unrelated = registration.Register(other.current);
  EXPECT_LT(unrelated.correlation, 0.5);
}

}  // namespace
}  // namespace pvsim::vision
