// Cost of one control iteration's vision work (no rendering): features, L, H = LᵀL, g = Lᵀe, LM
// solve.
#include <benchmark/benchmark.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <memory>

#include "vision/feature_factory.h"
#include "vision/lifting_transform.h"
#include "vision/planar_texture.h"
#include "support/rendered_pair.h"
#include "vision/plane_registration.h"
#include "vision/scale_space.h"
#include "vision/simd.h"

namespace pvsim::vision {
namespace {

// The thesis camera (fx = fy = 870 px at 320×240) scaled to width×(3/4·width).
Intrinsics Camera(int width) {
  const int height = width * 3 / 4;
  const double fy = 870.0 * height / 240.0;
  return Intrinsics::FromFovy(width, height, 2.0 * std::atan(0.5 * height / fy));
}

// Args: image width; the feature, made for Camera(width).
void RunIteration(benchmark::State& state, const std::unique_ptr<Feature>& feature) {
  const Intrinsics k = Camera(static_cast<int>(state.range(0)));
  GrayImage desired, current;
  DepthImage desired_depth, current_depth;
  testing::RenderPlanarTexture(k, 0.8, Eigen::Isometry3d::Identity(), &desired, &desired_depth);
  Vector6d offset;
  offset << 0.004, -0.003, 0.01, 0.01, -0.015, 0.02;
  testing::RenderPlanarTexture(k, 0.8, ExpMap(offset, 1.0), &current, &current_depth);
  feature->SetDesired(Frame{&desired, &desired_depth, k});
  const Frame frame{&current, &current_depth, k};
  const double mu = 0.01, lambda = 1.0;
  Vector6d v_c = Vector6d::Zero();
  for (auto _ : state) {
    feature->Update(frame);
    const Matrix6d& H = feature->hessian();
    Matrix6d damped = H;
    damped.diagonal() *= 1.0 + mu;
    v_c.noalias() = -lambda * damped.ldlt().solve(feature->gradient());
    benchmark::DoNotOptimize(v_c.data());
    benchmark::ClobberMemory();
  }
  state.counters["rows"] = feature->dimension();
  state.counters["ns_per_row"] = benchmark::Counter(
      static_cast<double>(feature->dimension()) * static_cast<double>(state.iterations()),
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

// Z* (m) of every feature here.
constexpr double kDepth = 0.8;

// Args: image width; the spec: type, interaction mode.
void RunIteration(benchmark::State& state, const FeatureSpec& spec) {
  RunIteration(state, MakeFeature(spec, Camera(static_cast<int>(state.range(0))), kDepth));
}

// (a) PVS, gradient and L at the current image: s, e, L, H, g and the 6×6 LM solve.
void BM_VisionPvsCurrent(benchmark::State& state) {
  FeatureSpec spec;
  spec.type = FeatureType::kPvs;
  spec.interaction = InteractionMode::kCurrent;
  RunIteration(state, spec);
}

// (b)'s feature: LWT-PVS, J = 2, every subband, L at the current image (seven transforms).
FeatureSpec LwtCurrentJ2All() {
  FeatureSpec spec;
  spec.type = FeatureType::kLwt;
  spec.levels = 2;
  spec.interaction = InteractionMode::kCurrent;
  return spec;
}

// (b) on the best kernels this CPU has.
void BM_VisionLwtCurrentJ2All(benchmark::State& state) { RunIteration(state, LwtCurrentJ2All()); }

// (b) with the default's interaction, the mean ½(L + L*): the same pass on the mean gradient.
void BM_VisionLwtMeanJ2All(benchmark::State& state) {
  FeatureSpec spec = LwtCurrentJ2All();
  spec.interaction = InteractionMode::kMean;
  RunIteration(state, spec);
}

// The same as the episode runs it: L not stored (Feature::DeferInteraction), only e, H and g.
void BM_VisionLwtMeanJ2AllDeferredL(benchmark::State& state) {
  FeatureSpec spec = LwtCurrentJ2All();
  spec.interaction = InteractionMode::kMean;
  std::unique_ptr<Feature> feature =
      MakeFeature(spec, Camera(static_cast<int>(state.range(0))), kDepth);
  feature->DeferInteraction(true);
  RunIteration(state, feature);
}

// (c) PVS with L and H computed once at the desired image: s, e, g and the solve.
void BM_VisionPvsDesired(benchmark::State& state) {
  FeatureSpec spec;
  spec.type = FeatureType::kPvs;
  spec.interaction = InteractionMode::kDesired;
  RunIteration(state, spec);
}

// (b) at a blurred stage of the scale space (Args: width, σ px, block_per_sigma × 100): the image
// and the six L_I columns block-averaged onto the stage's grid and blurred there, seven LWT
// transforms of the coarse planes.
void BM_VisionLwtBlurredStage(benchmark::State& state) {
  RunIteration(
      state, MakeBlurredFeature(LwtCurrentJ2All(), Camera(static_cast<int>(state.range(0))), kDepth,
                                static_cast<double>(state.range(1)),
                                static_cast<double>(state.range(2)) / 100.0));
}

// The same stage seeing G_σ − G_3σ, as under illumination compensation (Args: width, σ,
// 100·block_per_sigma).
void BM_VisionLwtBlurredStageWithSurround(benchmark::State& state) {
  RunIteration(
      state, MakeBlurredFeature(LwtCurrentJ2All(), Camera(static_cast<int>(state.range(0))), kDepth,
                                static_cast<double>(state.range(1)),
                                static_cast<double>(state.range(2)) / 100.0, 3.0));
}

// One Gaussian blur of a width×(3/4·width) image at σ px (Args: width, σ).
void BM_VisionScaleSpaceBlur(benchmark::State& state) {
  const Intrinsics k = Camera(static_cast<int>(state.range(0)));
  ScaleSpaceBlur blur(k.width, k.height);
  const Image source = 128.0 * (Image::Random(k.height, k.width).array() + 1.0);
  Image out(k.height, k.width);
  for (auto _ : state) {
    blur.Apply(source, static_cast<double>(state.range(1)), out);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
}

// LWT-PVS normalised, for comparison with (b).
void BM_VisionLwtCurrentJ2AllNormalised(benchmark::State& state) {
  FeatureSpec spec;
  spec.type = FeatureType::kLwt;
  spec.interaction = InteractionMode::kCurrent;
  spec.normalize = true;
  RunIteration(state, spec);
}

// (a) on the baseline (SSE2) kernels, for the gain of the AVX2 + FMA ones.
void BM_VisionPvsCurrentBaselineKernels(benchmark::State& state) {
  simd::ForceLevel(simd::Level::kBaseline);
  FeatureSpec spec;
  spec.type = FeatureType::kPvs;
  spec.interaction = InteractionMode::kCurrent;
  RunIteration(state, spec);
  simd::ResetLevel();
}

// (b) on the baseline kernels.
void BM_VisionLwtCurrentJ2AllBaselineKernels(benchmark::State& state) {
  simd::ForceLevel(simd::Level::kBaseline);
  RunIteration(state, LwtCurrentJ2All());
  simd::ResetLevel();
}

// (b) on the AVX2 kernels, for the gain of the AVX-512 ones (the same as (b) on a CPU without
// AVX-512).
void BM_VisionLwtCurrentJ2AllAvx2Kernels(benchmark::State& state) {
  simd::ForceLevel(simd::Level::kAvx2);
  RunIteration(state, LwtCurrentJ2All());
  simd::ResetLevel();
}

// One J = 2 cdf53 forward transform of the LWT region (width − 20)×(3/4·width − 20) through the
// public Forward (which splits and copies each level; the LWT feature writes its input split and
// skips the first level's copies), plus one copy of the region: (b) does seven transforms.
void BM_VisionLiftingForwardJ2(benchmark::State& state) {
  const int width = static_cast<int>(state.range(0));
  const int rows = width * 3 / 4 - 20, cols = width - 20;
  LiftingTransform transform(rows - rows % 4, cols - cols % 4, 2, LiftingFilter::kCdf53);
  const Image source = Image::Random(transform.rows(), transform.cols());
  Image image = source;
  for (auto _ : state) {
    image = source;
    transform.Forward(image);
    benchmark::DoNotOptimize(image.data());
    benchmark::ClobberMemory();
  }
}

// schedule.registration's cost at the thesis camera (320×240), on a brick wall rendered through the
// arm and OSMesa 378 mm and 33° from the goal (a start of the texture benchmark): Arg 0 the whole
// search (the first registration of an episode), Arg 1 the refinement alone from the true pose
// moved by 2 mm and 0.2° (the check on arrival); Arg 2 the whole search on gravel tilted 45.5° with
// 59 % of I* in view (another start of the benchmark), where the grid finds nothing confident and
// the finer pass runs; Arg 3 the whole search on a sparse start tilted 36°, which only the
// rotations pass registers.
void BM_PlaneRegistration(benchmark::State& state) {
  static const pvsim::testing::RenderedPair brick = pvsim::testing::RenderPair(
      "brick", pvsim::testing::ThetaUOffset({-30.35, 17.58, -65.62}, {-16.81, 21.72, 18.43}));
  static const pvsim::testing::RenderedPair gravel = pvsim::testing::RenderPair(
      "gravel", pvsim::testing::ThetaUOffset({63.83, -77.23, 28.58}, {45.25, -5.08, 8.41}));
  static const pvsim::testing::RenderedPair sparse = pvsim::testing::RenderPair(
      "sparse", pvsim::testing::ThetaUOffset({-6.441, 54.071, 70.232}, {14.374, -33.330, 21.188}));
  const pvsim::testing::RenderedPair& pair =
      state.range(0) == 3 ? sparse : state.range(0) == 2 ? gravel : brick;
  PlaneRegistration registration(Camera(320), kDepth);
  registration.SetDesired(pair.desired);
  Vector6d near;
  near << 0.002, 0.0, 0.0, 0.0, 0.2 / kRadToDeg, 0.0;
  const Eigen::Isometry3d guess = ExpMap(near, 1.0) * pair.current_T_desired;
  PlaneRegistrationResult result;
  for (auto _ : state) {
    result = state.range(0) == 1 ? registration.Refine(pair.current, guess)
                                 : registration.Register(pair.current);
    benchmark::DoNotOptimize(result.correlation);
  }
  const Eigen::Isometry3d error = result.current_T_desired.inverse() * pair.current_T_desired;
  state.counters["correlation"] = result.correlation;
  state.counters["error_mm"] = error.translation().norm() * 1e3;
}
BENCHMARK(BM_PlaneRegistration)
    ->Arg(0)
    ->Arg(1)
    ->Arg(2)
    ->Arg(3)
    ->Unit(benchmark::kMillisecond);

BENCHMARK(BM_VisionPvsCurrent)
    ->Arg(160)
    ->Arg(320)
    ->Arg(640)
    ->Arg(1280)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_VisionLwtCurrentJ2All)
    ->Arg(160)
    ->Arg(320)
    ->Arg(640)
    ->Arg(1280)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_VisionLwtMeanJ2All)->Arg(320)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_VisionLwtMeanJ2AllDeferredL)->Arg(320)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_VisionPvsDesired)
    ->Arg(160)
    ->Arg(320)
    ->Arg(640)
    ->Arg(1280)
    ->Unit(benchmark::kMillisecond);
// Args: width, σ (px), schedule.block_per_sigma × 100 (0: every pixel).
BENCHMARK(BM_VisionLwtBlurredStage)
    ->ArgsProduct({{320}, {24, 16, 8, 4, 2, 1}, {100, 150}})
    ->Args({320, 48, 100})
    ->Args({320, 24, 0})
    ->Args({320, 2, 0})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_VisionLwtBlurredStageWithSurround)
    ->ArgsProduct({{320}, {48, 24, 4}, {100}})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_VisionScaleSpaceBlur)->Args({320, 24})->Args({320, 2})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_VisionLwtCurrentJ2AllNormalised)->Arg(320)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_VisionPvsCurrentBaselineKernels)->Arg(320)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_VisionLwtCurrentJ2AllBaselineKernels)->Arg(320)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_VisionLwtCurrentJ2AllAvx2Kernels)->Arg(320)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_VisionLiftingForwardJ2)->Arg(320)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace pvsim::vision
