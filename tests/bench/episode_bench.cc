// The whole closed-loop iteration (render + features + control + physics) of the default episode.
#include <benchmark/benchmark.h>

#include "episode/episode_runner.h"
#include "episode/spec_loader.h"

namespace pvsim::episode {
namespace {

// Each benchmark iteration runs 40 control iterations of the small case (LWT-PVS, dynamic mode
// unless the argument selects PVS); ms_per_iteration is the closed-loop period's cost.
void BM_ClosedLoopIteration(benchmark::State& state) {
  const bool pvs = state.range(0) == 1;
  const EpisodeSpec spec =
      LoadSpec("", {"stop.max_iterations=40", pvs ? "features.type=pvs" : "features.type=lwt"},
               PVSIM_SOURCE_DIR);
  const world::World world(MakeWorldOptions(spec));
  render::Renderer renderer(world.model());
  Episode episode(spec, world, renderer);
  double render_ms = 0, features_ms = 0, physics_ms = 0, total_ms = 0;
  for (auto _ : state) {
    const EpisodeResult result = episode.Run();
    benchmark::DoNotOptimize(result.final_error_norm);
    render_ms += result.timing_ms.render;
    features_ms += result.timing_ms.features;
    physics_ms += result.timing_ms.physics;
    total_ms += result.timing_ms.total;
  }
  const double runs = static_cast<double>(state.iterations());
  state.counters["ms_per_iteration"] = total_ms / runs;
  state.counters["render_ms"] = render_ms / runs;
  state.counters["features_ms"] = features_ms / runs;
  state.counters["physics_ms"] = physics_ms / runs;
}
BENCHMARK(BM_ClosedLoopIteration)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace pvsim::episode
