// Rendering cost: gray + depth readback of the wrist camera at several sizes, with and without multisampling.
#include <benchmark/benchmark.h>

#include "render/renderer.h"
#include "support/scene.h"
#include "world/camera_poses.h"
#include "world/inverse_kinematics.h"

namespace pvsim::render {
namespace {

// Args: image width (height = 3/4 of it), off-screen multisamples.
void BM_RenderGrayAndDepth(benchmark::State& state) {
  const int width = static_cast<int>(state.range(0));
  const int height = width * 3 / 4;
  world::WorldOptions options = testing::ThesisWorldOptions();
  options.width = width;
  options.height = height;
  options.min_offscreen_width = width;
  options.min_offscreen_height = height;
  options.offscreen_samples = static_cast<int>(state.range(1));
  const world::World world(options);
  world::WorldState world_state(world);
  world::SolveCameraPose(world, world_state,
                         world::DesiredCameraPose(world_state.TargetPose(world), testing::kThesisDepth),
                         world.home());
  Renderer renderer(world.model());
  RenderedImages images(width, height);
  RenderRequest request;
  request.depth = true;
  for (auto _ : state) {
    renderer.Render(world.model(), world_state.data(), world.camera_id(), request, images);
    benchmark::DoNotOptimize(images.gray.data());
  }
  state.counters["pixels"] = width * height;
}
BENCHMARK(BM_RenderGrayAndDepth)
    ->ArgsProduct({{320, 640, 1280}, {0, 4}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace pvsim::render
