// The sweep loop: a shared queue of (trial, controller) episodes, workers (forked processes, or
// threads) each with their own renderers over shared const Worlds, and the records appended as
// episodes finish.
#include "sweeps/sweep_runner.h"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <exception>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <string_view>
#include <thread>

#include "core/errors.h"
#include "episode/episode_runner.h"
#include "episode/scenario.h"
#include "render/renderer.h"
#include "spec/spec_loader.h"
#include "spec/stage_options.h"
#include "sweeps/sweep_draws.h"
#include "sweeps/worker_processes.h"
#include "world/world.h"

namespace pvsim::sweeps {
namespace {

using Clock = std::chrono::steady_clock;

bool IsIdentity(const world::LightRandomization& random) {
  const world::LightRandomization identity;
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
      << options.camera.name << '\n'
      << options.camera.width << 'x' << options.camera.height << '\n'
      << options.camera.fovy_deg << '\n'
      << options.target.texture << '\n'
      << options.timestep << '\n'
      << options.target_body << '\n'
      << options.target_texture;
  return key.str();
}

/// One episode to run: a trial of the shard under one controller.
struct WorkItem {
  int trial = 0;
  std::size_t controller = 0;
};

using ControllerSpecs = std::vector<std::pair<std::string, spec::EpisodeSpec>>;

void CheckRandomLighting(const spec::EpisodeSpec& spec, const ControllerSpecs& controllers) {
  if (!spec.sweep.random_lighting) return;
  for (const auto& [name, controller_spec] : controllers) {
    if (IsIdentity(controller_spec.lighting.randomize)) {
      throw InputError(spec.source.FileOf("sweep.random_lighting"), "sweep.random_lighting",
                       "is true but lighting.randomize has no range to draw from (controller \"" +
                           name + "\"): set e.g. lighting.randomize.diffuse: [0.7, 1.3]");
    }
  }
}

SweepManifest MakeManifest(const spec::EpisodeSpec& spec, const SweepOptions& options,
                           const ControllerSpecs& controllers) {
  SweepManifest manifest;
  manifest.version = PVSIM_VERSION_STRING;
  manifest.spec_path = spec.source.label();
  manifest.spec_yaml = spec::WriteResolvedSpec(spec);
  manifest.seed = options.seed;
  manifest.trials = options.trials;
  manifest.shard_index = options.shard_index;
  manifest.shard_count = options.shard_count;
  for (const auto& controller : controllers) manifest.controllers.push_back(controller.first);
  manifest.sweep = spec.sweep;
  manifest.sweep.controllers.clear();
  return manifest;
}

// The shard's episodes that the directory holds no record of, at most `limit` (0: all).
std::vector<WorkItem> PendingWork(const std::set<std::pair<int, std::string>>& finished,
                                  std::pair<int, int> trials, const ControllerSpecs& controllers,
                                  int limit) {
  std::vector<WorkItem> work;
  for (int trial = trials.first; trial < trials.second; ++trial) {
    for (std::size_t c = 0; c < controllers.size(); ++c) {
      if (!finished.count({trial, controllers[c].first})) work.push_back({trial, c});
    }
  }
  if (limit > 0 && work.size() > static_cast<std::size_t>(limit)) {
    work.resize(static_cast<std::size_t>(limit));
  }
  return work;
}

// The read-only Worlds of the controllers: one per distinct set of world options.
struct SharedWorlds {
  std::vector<std::unique_ptr<world::World>> worlds;
  std::vector<std::size_t> world_of;  // per controller, its index in `worlds`

  explicit SharedWorlds(const ControllerSpecs& controllers) : world_of(controllers.size()) {
    std::map<std::string, std::size_t> world_index;
    for (std::size_t c = 0; c < controllers.size(); ++c) {
      const world::WorldOptions world_options = spec::MakeWorldOptions(controllers[c].second);
      const auto [found, inserted] = world_index.emplace(WorldKey(world_options), worlds.size());
      if (inserted) worlds.push_back(std::make_unique<world::World>(world_options));
      world_of[c] = found->second;
    }
  }
  SharedWorlds() = default;
};

// The workers of one sweep: they take episodes from a shared queue, each rendering through
// its own Renderers, and append each record to the directory as it finishes.
class SweepWorkers {
 public:
  SweepWorkers(const SweepOptions& options, const ControllerSpecs& controllers,
               const std::vector<std::map<std::string, std::string>>& controller_sets,
               const std::vector<TrialDraw>& draws, int first_trial,
               const std::vector<WorkItem>& work, const SharedWorlds& worlds,
               SweepDirectory& directory, SweepProgressObserver* progress,
               const std::atomic<bool>* interrupt)
      : options_(options),
        controllers_(controllers),
        controller_sets_(controller_sets),
        draws_(draws),
        first_trial_(first_trial),
        work_(work),
        worlds_(worlds),
        directory_(directory),
        progress_(progress),
        interrupt_(interrupt) {}

  // Runs the queue on `threads` threads (this one included); rethrows the first error.
  // `state` carries the counts in and out.
  void RunOnThreads(int threads, SweepProgress& state) {
    state_ = state;
    work_start_ = Clock::now();
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t) pool.emplace_back([this] { WorkOnThread(); });
    if (threads > 0) WorkOnThread();
    for (std::thread& thread : pool) thread.join();
    state = state_;
    if (first_error_) std::rethrow_exception(first_error_);
  }

  // Runs the queue in `processes` forked workers, each with its own renderers and OpenGL driver;
  // this process appends the records they send. Rethrows the first error.
  void RunInProcesses(int processes, SweepProgress& state) {
    state_ = state;
    work_start_ = Clock::now();
    WorkerProcesses workers;
    SharedQueue& queue = workers.queue();
    workers.Run(
        processes,
        [this, &queue](int index, const WorkerProcesses::Send& send) {
          directory_.CloseInheritedLock();
          if (index > 0) render::Renderer::SetLogGlRendererName(false);
          Work(queue.next, queue.stop, &queue.interrupt,
               [&send](const TrialRecord& record) { send(TrialJsonLine(record)); });
        },
        [this](const std::string& line) {
          AppendFinished(ParseTrialJson(line, "a sweep worker's record", run_now_received_++));
        },
        interrupt_);
    state = state_;
  }

 private:
  void WorkOnThread() {
    try {
      Work(next_, failed_, interrupt_,
           [this](const TrialRecord& record) { AppendFinished(record); });
    } catch (...) {
      const std::lock_guard<std::mutex> lock(error_mutex_);
      if (!first_error_) first_error_ = std::current_exception();
      failed_.store(true);
    }
  }

  // Takes episodes from the queue until it is empty, `stop` is set or an episode is interrupted,
  // handing each record to `finished`.
  void Work(std::atomic<std::size_t>& next, const std::atomic<bool>& stop,
            const std::atomic<bool>* interrupt,
            const std::function<void(const TrialRecord&)>& finished) {
    std::vector<std::unique_ptr<render::Renderer>> renderers(worlds_.worlds.size());
    while (!stop.load()) {
      if (interrupt && interrupt->load()) break;
      const std::size_t index = next.fetch_add(1);
      if (index >= work_.size()) break;
      const std::optional<TrialRecord> record = RunOne(work_[index], renderers, interrupt);
      if (!record) break;
      finished(*record);
    }
  }

  // Runs one episode; its record, or nothing when it was interrupted (left for a rerun).
  std::optional<TrialRecord> RunOne(const WorkItem& item,
                                    std::vector<std::unique_ptr<render::Renderer>>& renderers,
                                    const std::atomic<bool>* interrupt) {
    const auto& [name, controller_spec] = controllers_[item.controller];
    const TrialDraw& draw = draws_[static_cast<std::size_t>(item.trial - first_trial_)];
    const spec::EpisodeSpec trial_spec = MakeTrialSpec(controller_spec, options_.seed, draw);
    const std::size_t w = worlds_.world_of[item.controller];
    if (!renderers[w]) {
      const std::lock_guard<std::mutex> lock(renderer_mutex_);  // GL set-up, one context at a time
      renderers[w] = std::make_unique<render::Renderer>(worlds_.worlds[w]->model());
    }

    TrialRecord record;
    std::unique_ptr<episode::Episode> episode;
    try {
      episode = std::make_unique<episode::Episode>(trial_spec, *worlds_.worlds[w], *renderers[w]);
    } catch (const InputError& error) {
      // The draw's start pose is out of the arm's reach: a result of the draw, not a bad spec.
      if (error.field().rfind("start.", 0) != 0) throw;
      record = MakeUnreachableRecord(options_.seed, name, draw, error.problem());
    }
    if (episode) {
      const episode::EpisodeResult result = episode->Run(nullptr, interrupt);
      episode.reset();
      if (result.outcome == episode::Outcome::kInterrupted) return std::nullopt;
      record = MakeTrialRecord(options_.seed, name, draw, result);
    }
    record.run_sets = TrialSetArguments(options_.seed, draw);
    for (const auto& [key, value] : controller_sets_[item.controller])
      record.run_sets.push_back(key + "=" + value);
    return record;
  }

  // Appends a finished trial to the sweep's log and counts it in the progress.
  void AppendFinished(const TrialRecord& record) {
    directory_.Append(record);
    CountFinished(record.result.passed);
  }

  void CountFinished(bool passed) {
    const std::lock_guard<std::mutex> lock(progress_mutex_);
    ++state_.done;
    ++state_.run_now;
    if (passed) ++state_.passed;
    state_.elapsed_s = std::chrono::duration<double>(Clock::now() - work_start_).count();
    state_.rate = state_.elapsed_s > 0.0 ? state_.run_now / state_.elapsed_s : 0.0;
    state_.remaining_s = state_.rate > 0.0 ? (state_.to_run - state_.run_now) / state_.rate
                                           : std::numeric_limits<double>::quiet_NaN();
    if (progress_) progress_->OnProgress(state_);
  }

  const SweepOptions& options_;
  const ControllerSpecs& controllers_;
  const std::vector<std::map<std::string, std::string>>& controller_sets_;
  const std::vector<TrialDraw>& draws_;
  const int first_trial_;
  const std::vector<WorkItem>& work_;
  const SharedWorlds& worlds_;
  SweepDirectory& directory_;
  SweepProgressObserver* progress_;
  const std::atomic<bool>* interrupt_;
  std::atomic<std::size_t> next_{0};
  std::atomic<bool> failed_{false};
  int run_now_received_ = 1;  // the line number of the next record a worker process sends
  std::exception_ptr first_error_;
  std::mutex error_mutex_, renderer_mutex_, progress_mutex_;
  SweepProgress state_;
  Clock::time_point work_start_;
};

}  // namespace

void ParseShard(const std::string& text, const std::string& file, const std::string& field,
                int& index, int& count) {
  const std::size_t slash = text.find('/');
  const auto whole_number = [](std::string_view digits, int& value) {
    const char* last = digits.data() + digits.size();
    const auto [end, error] = std::from_chars(digits.data(), last, value);
    return !digits.empty() && digits[0] != '-' && error == std::errc() && end == last;
  };
  const std::string_view all(text);
  if (slash == std::string::npos || !whole_number(all.substr(0, slash), index) ||
      !whole_number(all.substr(slash + 1), count)) {
    throw InputError(file, field, "expected i/n with 0 ≤ i < n (e.g. 0/4), got '" + text + "'");
  }
}

void CheckSweepOptions(const SweepOptions& options) {
  if (options.trials < 1 || options.trials > kMaxSweepTrials) {
    throw InputError("command line", "--trials",
                     "must be in [1, " + std::to_string(kMaxSweepTrials) + "], got " +
                         std::to_string(options.trials));
  }
  if (options.seed < 0) {
    throw InputError("command line", "--seed", "must be ≥ 0, got " + std::to_string(options.seed));
  }
  if (options.jobs < 1 || options.jobs > kMaxSweepJobs) {
    throw InputError("command line", "--jobs",
                     "must be in [1, " + std::to_string(kMaxSweepJobs) + "], got " +
                         std::to_string(options.jobs));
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

std::vector<std::pair<std::string, spec::EpisodeSpec>> SweepControllerSpecs(
    const spec::EpisodeSpec& spec) {
  std::vector<std::pair<std::string, spec::EpisodeSpec>> controllers;
  if (spec.sweep.controllers.empty()) {
    const std::string name = spec.source.path.empty()
                                 ? std::string("default")
                                 : std::filesystem::path(spec.source.path).stem().string();
    controllers.emplace_back(name, spec);
    return controllers;
  }
  for (const spec::SweepController& controller : spec.sweep.controllers) {
    controllers.emplace_back(controller.name, spec::ApplyController(spec, controller));
  }
  return controllers;
}

namespace {
// The sweep's episodes run into an open `directory`, and its results written.
SweepReport RunSweepIn(SweepDirectory& directory, const spec::EpisodeSpec& spec,
                       const SweepOptions& options, const ControllerSpecs& controllers,
                       SweepProgressObserver* progress, const std::atomic<bool>* interrupt);
}  // namespace

SweepReport RunSweep(const spec::EpisodeSpec& spec, const SweepOptions& options,
                     SweepProgressObserver* progress, const std::atomic<bool>* interrupt) {
  const Clock::time_point start = Clock::now();
  CheckSweepOptions(options);
  const ControllerSpecs controllers = SweepControllerSpecs(spec);
  CheckRandomLighting(spec, controllers);
  const SweepManifest manifest = MakeManifest(spec, options, controllers);
  SweepDirectory directory(options.out_dir, manifest);
  try {
    SweepReport report = RunSweepIn(directory, spec, options, controllers, progress, interrupt);
    report.wall_time_s = std::chrono::duration<double>(Clock::now() - start).count();
    return report;
  } catch (const InputError&) {
    // A refused spec (a key the World or an episode refuses) leaves no sweep behind, so that the
    // corrected command starts afresh instead of meeting "the spec differs".
    directory.Discard();
    throw;
  }
}

namespace {

SweepReport RunSweepIn(SweepDirectory& directory, const spec::EpisodeSpec& spec,
                       const SweepOptions& options, const ControllerSpecs& controllers,
                       SweepProgressObserver* progress, const std::atomic<bool>* interrupt) {
  const SweepManifest& manifest = directory.manifest();
  SweepReport report;
  report.shard_trials = manifest.ShardTrials();
  report.controllers = manifest.controllers;
  // Not a structured binding: C++17 lets no lambda capture one (clang refuses the sort's below).
  const int begin = report.shard_trials.first;
  const int end = report.shard_trials.second;
  report.episodes = (end - begin) * static_cast<int>(controllers.size());

  std::set<std::pair<int, std::string>> finished;
  for (const TrialRecord& record : directory.previous())
    finished.emplace(record.draw.trial, record.controller);
  report.skipped = static_cast<int>(finished.size());
  std::vector<WorkItem> work =
      PendingWork(finished, report.shard_trials, controllers, options.limit);

  // The controllers' keys, for the records' `pvsim run --set` lines.
  std::vector<std::map<std::string, std::string>> controller_sets(controllers.size());
  for (std::size_t c = 0; c < spec.sweep.controllers.size(); ++c)
    controller_sets[c] = spec.sweep.controllers[c].set;

  std::vector<TrialDraw> draws;
  for (int trial = begin; trial < end; ++trial)
    draws.push_back(DrawTrial(spec.sweep, options.seed, trial));
  // The largest offsets first: their episodes run longest, and a long one started last would
  // leave the other workers idle at the tail.
  std::stable_sort(work.begin(), work.end(), [&draws, begin](const WorkItem& a, const WorkItem& b) {
    return draws[static_cast<std::size_t>(a.trial - begin)].level >
           draws[static_cast<std::size_t>(b.trial - begin)].level;
  });

  // The Worlds are read-only and shared; each worker renders through its own Renderers.
  const SharedWorlds worlds = work.empty() ? SharedWorlds() : SharedWorlds(controllers);

  const int workers =
      static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(options.jobs), work.size()));
  SweepProgress state;
  state.done = report.skipped;
  state.total = report.episodes;
  state.to_run = static_cast<int>(work.size());
  SweepWorkers pool(options, controllers, controller_sets, draws, begin, work, worlds, directory,
                    progress, interrupt);
  if (workers > 0 && options.worker_processes && CanForkWorkers()) {
    pool.RunInProcesses(workers, state);
  } else {
    pool.RunOnThreads(workers, state);
  }

  const std::vector<TrialRecord> records = directory.Records();
  report.ran = state.run_now;
  report.complete = static_cast<int>(records.size()) == report.episodes;
  report.results =
      SummarizeSweep(records, spec.sweep, manifest.controllers, options.seed, end - begin);
  directory.Finish(report.results);
  return report;
}

}  // namespace

}  // namespace pvsim::sweeps
