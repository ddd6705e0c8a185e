// The sweep loop: a shared queue of (trial, controller) episodes, worker threads each with their
// own renderers over shared const Worlds, and the records appended as episodes finish.
#include "episode/sweep_runner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include "core/errors.h"
#include "episode/episode_runner.h"
#include "episode/scenario.h"
#include "episode/spec_loader.h"
#include "episode/sweep_draws.h"
#include "render/renderer.h"
#include "world/world.h"

namespace pvsim::episode {
namespace {

using Clock = std::chrono::steady_clock;

bool IsIdentity(const LightRandomization& random) {
  const LightRandomization identity;
  return random.diffuse == identity.diffuse && random.ambient == identity.ambient &&
         random.specular == identity.specular && random.pos == identity.pos &&
         random.dir_deg == identity.dir_deg && random.attenuation == identity.attenuation &&
         random.cutoff_deg == identity.cutoff_deg && random.exponent == identity.exponent;
}

// Controllers whose world options agree share one World (and, per thread, one Renderer).
std::string WorldKey(const world::WorldOptions& options) {
  std::ostringstream key;
  key.precision(17);
  key << options.scene_path << '\n'
      << options.arm_path << '\n'
      << options.camera_name << '\n'
      << options.width << 'x' << options.height << '\n'
      << options.fovy_deg << '\n'
      << options.texture_path << '\n'
      << options.target_body << '\n'
      << options.target_texture;
  return key.str();
}

/// One episode to run: a trial of the shard under one controller.
struct WorkItem {
  int trial = 0;
  std::size_t controller = 0;
};

}  // namespace

void CheckSweepOptions(const SweepOptions& options) {
  if (options.trials < 1) {
    throw InputError("command line", "--trials",
                     "must be at least 1, got " + std::to_string(options.trials));
  }
  if (options.seed < 0) {
    throw InputError("command line", "--seed", "must be ≥ 0, got " + std::to_string(options.seed));
  }
  if (options.jobs < 1 || options.jobs > 1024) {
    throw InputError("command line", "--jobs",
                     "must be in [1, 1024], got " + std::to_string(options.jobs));
  }
  if (options.shard_count < 1 || options.shard_index < 0 ||
      options.shard_index >= options.shard_count) {
    throw InputError("command line", "--shard",
                     "index out of range: " + std::to_string(options.shard_index) + "/" +
                         std::to_string(options.shard_count) + " (expected i/n with 0 ≤ i < n)");
  }
  if (options.limit < 0) {
    throw InputError("command line", "--limit",
                     "must be ≥ 0, got " + std::to_string(options.limit));
  }
  if (options.out_dir.empty()) throw InputError("command line", "--out", "is required");
}

std::vector<std::pair<std::string, EpisodeSpec>> SweepControllerSpecs(const EpisodeSpec& spec) {
  std::vector<std::pair<std::string, EpisodeSpec>> controllers;
  if (spec.sweep.controllers.empty()) {
    const std::string name = spec.source.path.empty()
                                 ? std::string("default")
                                 : std::filesystem::path(spec.source.path).stem().string();
    controllers.emplace_back(name, spec);
    return controllers;
  }
  for (const SweepController& controller : spec.sweep.controllers) {
    controllers.emplace_back(controller.name, ApplyController(spec, controller));
  }
  return controllers;
}

SweepReport RunSweep(const EpisodeSpec& spec, const SweepOptions& options,
                     SweepProgressObserver* progress, const std::atomic<bool>* interrupt) {
  const Clock::time_point start = Clock::now();
  CheckSweepOptions(options);
  const std::vector<std::pair<std::string, EpisodeSpec>> controllers = SweepControllerSpecs(spec);
  if (spec.sweep.random_lighting) {
    for (const auto& [name, controller_spec] : controllers) {
      if (IsIdentity(controller_spec.lighting.randomize)) {
        throw InputError(spec.source.FileOf("sweep.random_lighting"), "sweep.random_lighting",
                         "is true but lighting.randomize has no range to draw from (controller \"" +
                             name + "\"): set e.g. lighting.randomize.diffuse: [0.7, 1.3]");
      }
    }
  }

  SweepManifest manifest;
  manifest.version = PVSIM_VERSION_STRING;
  manifest.spec_path = spec.source.label();
  manifest.spec_yaml = WriteResolvedSpec(spec);
  manifest.seed = options.seed;
  manifest.trials = options.trials;
  manifest.shard_index = options.shard_index;
  manifest.shard_count = options.shard_count;
  for (const auto& controller : controllers) manifest.controllers.push_back(controller.first);
  manifest.sweep = spec.sweep;
  manifest.sweep.controllers.clear();
  SweepDirectory directory(options.out_dir, manifest);

  SweepReport report;
  report.shard_trials = manifest.ShardTrials();
  report.controllers = manifest.controllers;
  // Plain ints, not a structured binding: the workers' lambda captures them (C++17).
  const int begin = report.shard_trials.first;
  const int end = report.shard_trials.second;
  report.episodes = (end - begin) * static_cast<int>(controllers.size());

  std::set<std::pair<int, std::string>> finished;
  for (const TrialRecord& record : directory.previous())
    finished.emplace(record.draw.trial, record.controller);
  report.skipped = static_cast<int>(finished.size());
  std::vector<WorkItem> work;
  for (int trial = begin; trial < end; ++trial) {
    for (std::size_t c = 0; c < controllers.size(); ++c) {
      if (!finished.count({trial, controllers[c].first})) work.push_back({trial, c});
    }
  }
  if (options.limit > 0 && work.size() > static_cast<std::size_t>(options.limit)) {
    work.resize(static_cast<std::size_t>(options.limit));
  }

  // The controllers' keys, for the records' `pvsim run --set` lines.
  std::vector<std::map<std::string, std::string>> controller_sets(controllers.size());
  for (std::size_t c = 0; c < spec.sweep.controllers.size(); ++c)
    controller_sets[c] = spec.sweep.controllers[c].set;

  std::vector<TrialDraw> draws;
  for (int trial = begin; trial < end; ++trial)
    draws.push_back(DrawTrial(spec.sweep, options.seed, trial));

  // The Worlds are read-only and shared; each worker renders through its own Renderers.
  std::vector<std::unique_ptr<world::World>> worlds;
  std::vector<std::size_t> world_of(controllers.size());
  if (!work.empty()) {
    std::map<std::string, std::size_t> world_index;
    for (std::size_t c = 0; c < controllers.size(); ++c) {
      const world::WorldOptions world_options = MakeWorldOptions(controllers[c].second);
      const auto [found, inserted] = world_index.emplace(WorldKey(world_options), worlds.size());
      if (inserted) worlds.push_back(std::make_unique<world::World>(world_options));
      world_of[c] = found->second;
    }
  }

  const int threads =
      static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(options.jobs), work.size()));
  // llvmpipe starts one rasteriser thread per core in every context; with one worker per core those
  // threads only compete, so each worker renders on its own thread.
  if (threads > 1 && std::getenv("LP_NUM_THREADS") == nullptr) ::setenv("LP_NUM_THREADS", "1", 0);

  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  std::exception_ptr first_error;
  std::mutex error_mutex, renderer_mutex, progress_mutex;
  SweepProgress state;
  state.done = report.skipped;
  state.total = report.episodes;
  state.to_run = static_cast<int>(work.size());
  const Clock::time_point work_start = Clock::now();

  auto run_worker = [&]() {
    try {
      std::vector<std::unique_ptr<render::Renderer>> renderers(worlds.size());
      while (!failed.load()) {
        if (interrupt && interrupt->load()) break;
        const std::size_t index = next.fetch_add(1);
        if (index >= work.size()) break;
        const WorkItem& item = work[index];
        const auto& [name, controller_spec] = controllers[item.controller];
        const TrialDraw& draw = draws[static_cast<std::size_t>(item.trial - begin)];
        const EpisodeSpec trial_spec = MakeTrialSpec(controller_spec, options.seed, draw);
        const std::size_t w = world_of[item.controller];
        if (!renderers[w]) {
          const std::lock_guard<std::mutex> lock(
              renderer_mutex);  // GL set-up, one context at a time
          renderers[w] = std::make_unique<render::Renderer>(worlds[w]->model());
        }

        TrialRecord record;
        std::unique_ptr<Episode> episode;
        try {
          episode = std::make_unique<Episode>(trial_spec, *worlds[w], *renderers[w]);
        } catch (const InputError& error) {
          // The draw's start pose is out of the arm's reach: a result of the draw, not a bad spec.
          if (error.field().rfind("start.", 0) != 0) throw;
          record = MakeUnreachableRecord(options.seed, name, draw, error.problem());
        }
        if (episode) {
          const EpisodeResult result = episode->Run(nullptr, interrupt);
          episode.reset();
          if (result.outcome == Outcome::kInterrupted) break;  // not a result: left for a rerun
          record = MakeTrialRecord(options.seed, name, draw, result);
        }
        record.run_sets = TrialSetArguments(options.seed, draw);
        for (const auto& [key, value] : controller_sets[item.controller])
          record.run_sets.push_back(key + "=" + value);
        directory.Append(record);

        const std::lock_guard<std::mutex> lock(progress_mutex);
        ++state.done;
        ++state.run_now;
        if (record.passed) ++state.passed;
        state.elapsed_s = std::chrono::duration<double>(Clock::now() - work_start).count();
        state.rate = state.elapsed_s > 0.0 ? state.run_now / state.elapsed_s : 0.0;
        state.remaining_s = state.rate > 0.0 ? (state.to_run - state.run_now) / state.rate
                                             : std::numeric_limits<double>::quiet_NaN();
        if (progress) progress->OnProgress(state);
      }
    } catch (...) {
      const std::lock_guard<std::mutex> lock(error_mutex);
      if (!first_error) first_error = std::current_exception();
      failed.store(true);
    }
  };

  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(run_worker);
  if (threads > 0) run_worker();
  for (std::thread& thread : pool) thread.join();
  if (first_error) std::rethrow_exception(first_error);

  const std::vector<TrialRecord> records = directory.Records();
  report.ran = state.run_now;
  report.complete = static_cast<int>(records.size()) == report.episodes;
  report.results =
      SummarizeSweep(records, spec.sweep, manifest.controllers, options.seed, end - begin);
  directory.Finish(report.results);
  report.wall_time_s = std::chrono::duration<double>(Clock::now() - start).count();
  return report;
}

}  // namespace pvsim::episode
