// The whole closed-loop iteration (render + features + control + physics) of the default episode.
#include <benchmark/benchmark.h>

#include <ctime>
#include <string>
#include <vector>

#include "episode/episode_runner.h"
#include "spec/spec_loader.h"
#include "spec/stage_options.h"

namespace pvsim::episode {
namespace {

// Each benchmark iteration runs 40 control iterations of the small case in dynamic mode; the
// argument selects the thesis's LWT-PVS (sharp image, L at the current one; 0), ViSP's PVS (1), or
// the default LWT-PVS, whose first 40 iterations are blurred stages of its scale space (2); or the
// default episode whole, as `pvsim run` runs it: every stage of the scale space, L the mean, to its
// stop (3). ms_per_iteration is the closed-loop period's cost, the median over the episode's
// iterations (the timing_ms of its summary.json).
void BM_ClosedLoopIteration(benchmark::State& state) {
  const int variant = static_cast<int>(state.range(0));
  std::vector<std::string> sets;
  if (variant != 3) {
    sets = {"stop.max_iterations=40", variant == 1 ? "features.type=pvs" : "features.type=lwt"};
  }
  if (variant < 2) {
    sets.push_back("schedule.blur_sigma_px=[0]");
    sets.push_back("features.interaction=current");
  }
  const spec::EpisodeSpec spec = spec::LoadSpec("", sets, PVSIM_SOURCE_DIR);
  const world::World world(spec::MakeWorldOptions(spec));
  render::Renderer renderer(world.model());
  Episode episode(spec, world, renderer);
  double render_ms = 0, features_ms = 0, physics_ms = 0, total_ms = 0, iterations = 0;
  for (auto _ : state) {
    const EpisodeResult result = episode.Run();
    benchmark::DoNotOptimize(result.final_error_norm);
    render_ms += result.timing_ms.render;
    features_ms += result.timing_ms.features;
    physics_ms += result.timing_ms.physics;
    total_ms += result.timing_ms.total;
    iterations += result.iterations;
  }
  const double runs = static_cast<double>(state.iterations());
  state.counters["ms_per_iteration"] = total_ms / runs;
  state.counters["render_ms"] = render_ms / runs;
  state.counters["features_ms"] = features_ms / runs;
  state.counters["physics_ms"] = physics_ms / runs;
  state.counters["iterations"] = iterations / runs;
}
BENCHMARK(BM_ClosedLoopIteration)
    ->Arg(0)
    ->Arg(1)
    ->Arg(2)
    ->Arg(3)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// What each part of the camera model adds to the closed-loop iteration: the default episode
// (LWT-PVS through the scale space, the arm in dynamic mode) for 40 iterations with one part on;
// the argument selects it (CameraParts()). cpu_ms_per_iteration is the process's CPU time (every
// thread's: llvmpipe renders in threads of its own) per iteration, so a part's cost is its row less
// the first's, on a loaded machine too; ms_per_iteration, render_ms and features_ms are the wall
// medians over the episode's iterations (its summary's timing_ms).
struct CameraPart {
  const char* label;
  std::vector<std::string> sets;
};
const std::vector<CameraPart>& CameraParts() {
  static const std::vector<CameraPart> parts = {
      {"none", {}},
      {"shot + read noise, 8 bits",
       {"camera.full_well_e=10000", "camera.read_noise_gray=2", "camera.quantize=true"}},
      {"lens distortion", {"camera.distortion=[-0.2, 0.1, 0.001, -0.001, 0]"}},
      {"distortion and undistortion",
       {"camera.distortion=[-0.2, 0.1, 0.001, -0.001, 0]", "camera.undistort=true"}},
      {"auto gain", {"camera.auto_gain_target=128"}},
      {"one period of latency", {"camera.latency_periods=1"}},
      {"occluder in view", {"occluder.share=0.3", "occluder.enter_s=0", "occluder.slide_s=0.04"}},
      {"robust features (Tukey)", {"features.robust=tukey"}},
      {"motion blur, 4 subframes", {"camera.exposure_s=0.015", "camera.exposure_subframes=4"}},
      {"motion blur, 8 subframes", {"camera.exposure_s=0.015", "camera.exposure_subframes=8"}},
      {"rolling shutter, 8 bands", {"camera.readout_s=0.025", "camera.readout_bands=8"}},
      {"blur 4 subframes + rolling shutter 8 bands",
       {"camera.exposure_s=0.015", "camera.exposure_subframes=4", "camera.readout_s=0.025",
        "camera.readout_bands=8"}},
  };
  return parts;
}

void BM_CameraPartPerIteration(benchmark::State& state) {
  const CameraPart& part = CameraParts().at(static_cast<std::size_t>(state.range(0)));
  std::vector<std::string> sets = part.sets;
  sets.push_back("stop.max_iterations=40");
  const spec::EpisodeSpec spec = spec::LoadSpec("", sets, PVSIM_SOURCE_DIR);
  const world::World world(spec::MakeWorldOptions(spec));
  render::Renderer renderer(world.model());
  Episode episode(spec, world, renderer);
  double render_ms = 0, features_ms = 0, total_ms = 0, iterations = 0;
  const std::clock_t cpu_start = std::clock();
  for (auto _ : state) {
    const EpisodeResult result = episode.Run();
    benchmark::DoNotOptimize(result.final_error_norm);
    render_ms += result.timing_ms.render;
    features_ms += result.timing_ms.features;
    total_ms += result.timing_ms.total;
    iterations += result.iterations + 1;  // the last one senses only
  }
  const double cpu_ms = 1e3 * static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC;
  const double runs = static_cast<double>(state.iterations());
  state.SetLabel(part.label);
  state.counters["cpu_ms_per_iteration"] = cpu_ms / iterations;
  state.counters["ms_per_iteration"] = total_ms / runs;
  state.counters["render_ms"] = render_ms / runs;
  state.counters["features_ms"] = features_ms / runs;
}
BENCHMARK(BM_CameraPartPerIteration)
    ->DenseRange(0, 11)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace pvsim::episode
