// Rendering cost: gray + depth readback of the wrist camera at several sizes, with and without
// multisampling and frustum culling, and the cost of the camera model (PSF, supersampling, float
// colour), the lens, sensor and frame delay applied after it (camera_model.h), and the video's
// outside view.
#include <benchmark/benchmark.h>

#include "render/camera_model.h"
#include "render/renderer.h"
#include "support/scene.h"
#include "world/camera_poses.h"
#include "world/inverse_kinematics.h"

namespace pvsim::render {
namespace {

// The wrist camera at the desired pose, at `width` × 3/4 `width`, and a renderer with `options`.
struct BenchScene {
  BenchScene(int width, int samples)
      : world(Options(width, samples)), state(world), images(width, width * 3 / 4) {
    world::SolveCameraPose(world, state,
                           world::DesiredCameraPose(state.TargetPose(world), testing::kThesisDepth),
                           world.home());
  }
  static world::WorldOptions Options(int width, int samples) {
    world::WorldOptions options = testing::ThesisWorldOptions();
    options.camera.width = width;
    options.camera.height = width * 3 / 4;
    options.min_offscreen_width = width;
    options.min_offscreen_height = width * 3 / 4;
    options.offscreen_samples = samples;
    return options;
  }
  world::World world;
  world::WorldState state;
  RenderedImages images;
};

// Args: image width (height = 3/4 of it), off-screen multisamples, renderer speed-ups (0: none, the
// model's own plane grid and no culling; 1: frustum culling and the 3-mm plane grid; 2: the defaults,
// which add coarse planes in frames lit only by directional light and opaque geoms drawn nearest
// first; docs/rendering.md).
void BM_RenderGrayAndDepth(benchmark::State& state) {
  BenchScene scene(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  RendererOptions options;
  options.cull_outside_frustum = state.range(2) != 0;
  if (state.range(2) == 0) options.min_plane_grid_m = 0.0;
  if (state.range(2) < 2) {
    options.uniform_light_plane_grid_m = 0.0;
    options.draw_front_to_back = false;
  }
  Renderer renderer(scene.world.model(), options);
  RenderRequest request;
  request.depth = true;
  for (auto _ : state) {
    renderer.Render(scene.world.model(), scene.state.data(), scene.world.camera_id(), request,
                    scene.images);
    benchmark::DoNotOptimize(scene.images.gray.data());
  }
  state.counters["pixels"] = scene.images.width * scene.images.height;
}
BENCHMARK(BM_RenderGrayAndDepth)
    ->ArgsProduct({{320, 640, 1280}, {0, 4}, {0, 1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The servo pipeline's camera at 320×240: gray (+ depth) with the default PSF; args: supersampling
// k, float colour (0/1), depth (0/1).
void BM_RenderCameraModel(benchmark::State& state) {
  BenchScene scene(320, 0);
  RendererOptions options;
  options.supersampling = static_cast<int>(state.range(0));
  options.float_colour = state.range(1) != 0;
  Renderer renderer(scene.world.model(), options);
  RenderRequest request;
  request.depth = state.range(2) != 0;
  request.psf_sigma_px = kDefaultCameraPsfSigmaPx;
  for (auto _ : state) {
    renderer.Render(scene.world.model(), scene.state.data(), scene.world.camera_id(), request,
                    scene.images);
    benchmark::DoNotOptimize(scene.images.gray.data());
  }
}
BENCHMARK(BM_RenderCameraModel)
    ->Args({1, 0, 0})
    ->Args({1, 0, 1})
    ->Args({1, 1, 0})
    ->Args({2, 0, 0})
    ->Args({3, 0, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The video's outside view (the `outside` camera, RGB only) with the arm at the desired pose; args:
// width (height = 3/4 of it; 320: the default video's panel) and the renderer's plane grid spacing
// in mm (3: the default; 30 shows the target's triangles' share of the view's cost).
void BM_RenderOutside(benchmark::State& state) {
  BenchScene scene(static_cast<int>(state.range(0)), 0);
  RendererOptions options;
  options.min_plane_grid_m = static_cast<double>(state.range(1)) * 1e-3;
  Renderer renderer(scene.world.model(), options);
  RenderRequest request;
  request.gray = false;
  request.rgb = true;
  const int outside = mj_name2id(scene.world.model(), mjOBJ_CAMERA, "outside");
  for (auto _ : state) {
    renderer.Render(scene.world.model(), scene.state.data(), outside, request, scene.images);
    benchmark::DoNotOptimize(scene.images.rgb.data());
  }
}
BENCHMARK(BM_RenderOutside)
    ->ArgsProduct({{160, 320}, {3, 30}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The camera model on one rendered 320×240 wrist frame (each iteration copies the frame first, as
// part 0 alone measures); args: part (0: the copy only; 1: shot + read noise and 8-bit
// quantisation; 2: lens distortion; 3: distortion and undistortion; 4: all of them; 5: a frame
// delivered through a one-period FrameDelay; 6: the auto-gain loop, gain and metering).
void BM_CameraModelPerFrame(benchmark::State& state) {
  BenchScene scene(320, 0);
  Renderer renderer(scene.world.model());
  RenderRequest request;
  request.psf_sigma_px = kDefaultCameraPsfSigmaPx;
  renderer.Render(scene.world.model(), scene.state.data(), scene.world.camera_id(), request,
                  scene.images);
  const int part = static_cast<int>(state.range(0));
  CameraModelOptions options;
  if (part == 1 || part == 4) {
    options.full_well_e = 10000.0;
    options.read_noise_gray = 2.0;
    options.quantize = true;
  }
  if (part >= 2 && part <= 4) options.distortion = {-0.2, 0.1, 0.001, -0.001, 0.0};
  options.undistort = part == 3 || part == 4;
  if (part == 5) options.latency_periods = 1;
  if (part == 6) options.auto_gain_target = 128.0;
  const Intrinsics& k = scene.world.intrinsics();
  CameraModel camera(options, k, 1);
  FrameDelay delay(options, k.width, k.height);
  GrayImage frame = scene.images.gray;
  GrayImage undistorted = frame;
  int iteration = 0;
  for (auto _ : state) {
    if (part == 5) {
      delay.CaptureSlot(iteration).gray = scene.images.gray;
      frame = delay.FrameFor(iteration).gray;
      ++iteration;
    } else {
      frame = scene.images.gray;
      camera.Expose(frame);
      if (options.undistort) camera.UndistortImage(frame, undistorted);
    }
    benchmark::DoNotOptimize(frame.data());
    benchmark::DoNotOptimize(undistorted.data());
  }
}
BENCHMARK(BM_CameraModelPerFrame)->DenseRange(0, 6)->Unit(benchmark::kMicrosecond)->UseRealTime();

}  // namespace
}  // namespace pvsim::render
