// Tests of the Feature interface over every registered kind: steady-state updates allocate nothing,
// the modes agree, and L predicts finite differences on an analytic plane.
#define EIGEN_RUNTIME_NO_MALLOC
#include "vision/feature.h"

#include <gtest/gtest.h>

#include <string>

#include "support/allocation_guard.h"
#include "vision/feature_factory.h"
#include "vision/planar_texture.h"
#include "vision/simd.h"

PVSIM_INSTALL_ALLOCATION_COUNTER();

namespace pvsim::vision {
namespace {

Intrinsics SmallCamera() { return Intrinsics::FromFovy(160, 120, 2.0 * std::atan(60.0 / 435.0)); }

// Every kind of the registry in several configurations, so that a new kind is covered once listed.
std::vector<FeatureSpec> RegistrySpecs() {
  std::vector<FeatureSpec> specs;
  for (const FeatureType type : EnumValues<FeatureType>()) {
    for (const InteractionMode interaction : EnumValues<InteractionMode>()) {
      for (const DepthMode depth : EnumValues<DepthMode>()) {
        FeatureSpec spec;
        spec.type = type;
        spec.interaction = interaction;
        spec.depth = depth;
        specs.push_back(spec);
      }
    }
  }
  FeatureSpec normalised;
  normalised.type = FeatureType::kLwt;
  normalised.interaction = InteractionMode::kCurrent;
  normalised.normalize = true;
  normalised.filter = LiftingFilter::kCdf97;
  normalised.subbands = {{SubbandKind::kA, 2}, {SubbandKind::kD, 1}};
  normalised.weights = {1.0, 0.5};
  specs.push_back(normalised);
  FeatureSpec sobel;
  sobel.type = FeatureType::kPvs;
  sobel.interaction = InteractionMode::kCurrent;
  sobel.gradient = GradientFilter::kSobel;
  sobel.border = 1;
  specs.push_back(sobel);
  return specs;
}

std::string SpecName(const ::testing::TestParamInfo<FeatureSpec>& info) {
  return std::string(ToString(info.param.type)) + "_" + ToString(info.param.interaction) + "_" +
         ToString(info.param.depth) + (info.param.normalize ? "_normalised" : "") + "_" +
         ToString(info.param.gradient) + "_" + std::to_string(info.index);
}

// The planar texture seen from Z = 0.8 m (the desired view) and after the camera motion v for 1 s.
struct DesiredAndMoved {
  GrayImage desired, current;
  DepthImage desired_depth, current_depth;
};

DesiredAndMoved RenderDesiredAndMoved(const Intrinsics& k, const Vector6d& v) {
  DesiredAndMoved views;
  testing::RenderPlanarTexture(k, 0.8, Eigen::Isometry3d::Identity(), &views.desired,
                               &views.desired_depth);
  testing::RenderPlanarTexture(k, 0.8, ExpMap(v, 1.0), &views.current, &views.current_depth);
  return views;
}

class FeatureRegistryTest : public ::testing::TestWithParam<FeatureSpec> {};

TEST_P(FeatureRegistryTest, SteadyStateUpdatesAllocateNothing) {
  ASSERT_TRUE(pvsim::testing::AllocationGuard::counter_installed());
  const Intrinsics k = SmallCamera();
  const std::unique_ptr<Feature> feature = MakeFeature(GetParam(), k, 0.8);
  Vector6d v;
  v << 0.01, -0.005, 0.02, 0.02, -0.03, 0.05;
  const DesiredAndMoved views = RenderDesiredAndMoved(k, v);
  const Frame desired_frame{&views.desired, &views.desired_depth, k};
  const Frame current_frame{&views.current, &views.current_depth, k};
  feature->SetDesired(desired_frame);
  feature->Update(current_frame);  // warm-up
  const Matrix6d H = feature->hessian();
  const Vector6d g = feature->gradient();
  {
    pvsim::testing::AllocationGuard guard;
    for (int i = 0; i < 3; ++i) feature->Update(current_frame);
    EXPECT_EQ(guard.allocations(), 0);
  }
  EXPECT_EQ(feature->hessian(), H);  // deterministic
  EXPECT_EQ(feature->gradient(), g);
  EXPECT_GT(H.trace(), 0.0);
  EXPECT_GT(g.norm(), 0.0);
  // The allocation counter does see allocations (the guard cannot pass vacuously).
  pvsim::testing::AllocationGuard guard;
  Eigen::internal::set_is_malloc_allowed(true);
  const Eigen::VectorXd copy = feature->error();
  EXPECT_GE(guard.allocations(), 1);
  EXPECT_EQ(copy.size(), feature->dimension());
}

TEST_P(FeatureRegistryTest, InteractionPredictsFiniteDifferencesOnAnAnalyticPlane) {
  const Intrinsics k = SmallCamera();
  const std::unique_ptr<Feature> feature = MakeFeature(GetParam(), k, 0.8);
  const testing::FiniteDifferenceAgreement agreement =
      testing::CompareWithFiniteDifferences(*feature, k);
  EXPECT_GE(agreement.cosine, 0.95);
  EXPECT_LE(agreement.relative, 0.15);
}

// The fused update paths (closed-form moments, planes summed while gathered) must give the normal
// equations of the very L and e they report, on either kernel level.
TEST_P(FeatureRegistryTest, UpdateGivesTheNormalEquationsOfItsOwnLAndE) {
  const Intrinsics k = SmallCamera();
  Vector6d v;
  v << 0.01, -0.005, 0.02, 0.02, -0.03, 0.05;
  const DesiredAndMoved views = RenderDesiredAndMoved(k, v);
  for (simd::Level level : {simd::Level::kBaseline, simd::DetectedLevel()}) {
    simd::ForceLevel(level);
    const std::unique_ptr<Feature> feature = MakeFeature(GetParam(), k, 0.8);
    feature->SetDesired(Frame{&views.desired, &views.desired_depth, k});
    feature->Update(Frame{&views.current, &views.current_depth, k});
    const InteractionMatrix& L = feature->interaction();
    const Matrix6d H = L.transpose() * L;
    const Vector6d g = L.transpose() * feature->error();
    EXPECT_LE((feature->hessian() - H).norm(), 1e-12 * H.norm()) << simd::LevelName(level);
    EXPECT_LE((feature->gradient() - g).norm(), 1e-12 * g.norm()) << simd::LevelName(level);
    EXPECT_EQ(feature->hessian(), feature->hessian().transpose());
  }
  simd::ResetLevel();
}

// A deferred L changes nothing the update gives (the same bits of s, e, H, g), and interaction()
// then computes the L that a writing update stores, without allocating.
TEST_P(FeatureRegistryTest, DeferredInteractionIsTheStoredOneWhenAsked) {
  const Intrinsics k = SmallCamera();
  Vector6d v;
  v << -0.01, 0.006, -0.02, 0.03, 0.02, -0.04;
  const DesiredAndMoved views = RenderDesiredAndMoved(k, v);
  const Frame desired_frame{&views.desired, &views.desired_depth, k};
  const Frame current_frame{&views.current, &views.current_depth, k};
  const std::unique_ptr<Feature> writing = MakeFeature(GetParam(), k, 0.8);
  const std::unique_ptr<Feature> deferring = MakeFeature(GetParam(), k, 0.8);
  deferring->DeferInteraction(true);
  for (Feature* feature : {writing.get(), deferring.get()}) {
    feature->SetDesired(desired_frame);
    feature->Update(desired_frame);  // an L of another frame first, which must not be kept
    feature->Update(current_frame);
  }
  EXPECT_EQ(deferring->features(), writing->features());
  EXPECT_EQ(deferring->error(), writing->error());
  EXPECT_EQ(deferring->hessian(), writing->hessian());
  EXPECT_EQ(deferring->gradient(), writing->gradient());
  const InteractionMatrix& L = writing->interaction();
  {
    pvsim::testing::AllocationGuard guard;
    const InteractionMatrix& deferred = deferring->interaction();
    EXPECT_EQ(guard.allocations(), 0);
    EXPECT_LE((deferred - L).norm(), 1e-12 * L.norm());
  }
  EXPECT_EQ(&deferring->interaction(), &deferring->interaction());  // computed once, then kept
}

// The AVX2 + FMA kernels and the baseline ones compute the same quantities up to rounding.
TEST_P(FeatureRegistryTest, KernelLevelsAgree) {
  if (simd::DetectedLevel() == simd::Level::kBaseline) GTEST_SKIP() << "no AVX2 + FMA here";
  const Intrinsics k = SmallCamera();
  Vector6d v;
  v << -0.01, 0.006, -0.02, 0.03, 0.02, -0.04;
  const DesiredAndMoved views = RenderDesiredAndMoved(k, v);
  Matrix6d H[2];
  Vector6d g[2];
  InteractionMatrix L[2];
  for (int i = 0; i < 2; ++i) {
    simd::ForceLevel(i == 0 ? simd::Level::kBaseline : simd::Level::kAvx2);
    const std::unique_ptr<Feature> feature = MakeFeature(GetParam(), k, 0.8);
    feature->SetDesired(Frame{&views.desired, &views.desired_depth, k});
    feature->Update(Frame{&views.current, &views.current_depth, k});
    H[i] = feature->hessian();
    g[i] = feature->gradient();
    L[i] = feature->interaction();
  }
  simd::ResetLevel();
  EXPECT_LE((H[1] - H[0]).norm(), 1e-12 * H[0].norm());
  EXPECT_LE((g[1] - g[0]).norm(), 1e-12 * g[0].norm());
  // L to 1e-11: normalisation subtracts each subband's mean row and z-projection from L_w, which
  // cancels most of it and lifts the relative rounding (measured 1.2e-12 for cdf97 A2 + D1).
  EXPECT_LE((L[1] - L[0]).norm(), 1e-11 * L[0].norm());
}

INSTANTIATE_TEST_SUITE_P(EveryKind, FeatureRegistryTest, ::testing::ValuesIn(RegistrySpecs()),
                         SpecName);

TEST(FeatureTest, DesiredModeKeepsLAndHFixedAcrossUpdates) {
  const Intrinsics k = SmallCamera();
  FeatureSpec spec;
  spec.type = FeatureType::kPvs;
  spec.interaction = InteractionMode::kDesired;
  const std::unique_ptr<Feature> feature = MakeFeature(spec, k, 0.8);
  GrayImage desired, a, b;
  DepthImage depth;
  testing::RenderPlanarTexture(k, 0.8, Eigen::Isometry3d::Identity(), &desired, &depth);
  Vector6d v;
  v << 0.003, 0.0, 0.0, 0.0, 0.01, 0.0;
  testing::RenderPlanarTexture(k, 0.8, ExpMap(v, 1.0), &a, &depth);
  testing::RenderPlanarTexture(k, 0.8, ExpMap(v, 2.0), &b, &depth);
  feature->SetDesired(Frame{&desired, nullptr, k});
  feature->Update(Frame{&a, nullptr, k});
  const Matrix6d H = feature->hessian();
  const InteractionMatrix L = feature->interaction();
  feature->Update(Frame{&b, nullptr, k});
  EXPECT_EQ(feature->hessian(), H);
  EXPECT_EQ(feature->interaction(), L);
  const Vector6d g = L.transpose() * feature->error();
  EXPECT_LE((feature->gradient() - g).norm(), 1e-12 * g.norm());
}

}  // namespace
}  // namespace pvsim::vision
