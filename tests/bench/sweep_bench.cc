// Sweep throughput: episodes per second of `pvsim sweep` at one and two worker threads, on the
// convergence spec's easiest level (camera mode, LWT-PVS), so that every episode converges.
#include <benchmark/benchmark.h>

#include <unistd.h>

#include <filesystem>
#include <string>

#include "spec/spec_loader.h"
#include "sweeps/sweep_runner.h"

namespace pvsim::episode {
namespace {

// Each benchmark iteration sweeps 24 fresh trials with state.range(0) workers. Run each argument
// in a process of its own that has made no renderer (docs/sweeps.md): the workers are then forked
// processes, as in `pvsim sweep --jobs`.
void BM_SweepThroughput(benchmark::State& state) {
  constexpr int kTrials = 24;
  const spec::EpisodeSpec spec = spec::LoadSpec(
      std::string(PVSIM_SOURCE_DIR) + "/scenes/sweeps/convergence.yaml",
      {"sweep.translation_mm=[0, 22]", "sweep.rotation_deg=[0, 9.4]", "sweep.levels=1",
       "sweep.controllers=[{name: lwt-pvs, set: {features.type: lwt}}]"},
      PVSIM_SOURCE_DIR);
  const std::filesystem::path out =
      std::filesystem::temp_directory_path() / ("pvsim_sweep_bench_" + std::to_string(::getpid()));
  double episode_s = 0.0;
  for (auto _ : state) {
    std::filesystem::remove_all(out);
    sweeps::SweepOptions options;
    options.trials = kTrials;
    options.seed = 1;
    options.jobs = static_cast<int>(state.range(0));
    options.out_dir = out.string();
    const sweeps::SweepReport report = sweeps::RunSweep(spec, options);
    benchmark::DoNotOptimize(report.ran);
    episode_s += report.results.groups.back().wall_time_s.median;
  }
  std::filesystem::remove_all(out);
  state.SetItemsProcessed(state.iterations() * kTrials);
  state.counters["episode_median_s"] = episode_s / static_cast<double>(state.iterations());
}
BENCHMARK(BM_SweepThroughput)->Arg(1)->Arg(2)->Unit(benchmark::kSecond)->UseRealTime();

}  // namespace
}  // namespace pvsim::episode
