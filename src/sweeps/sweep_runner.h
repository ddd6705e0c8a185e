// Monte-Carlo sweeps: every trial's draws under every controller, on worker processes (or threads)
// with their own renderers, recorded as they finish so that a rerun resumes.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "spec/episode_spec.h"
#include "sweeps/sweep_directory.h"
#include "sweeps/sweep_stats.h"

namespace pvsim::sweeps {

/// The command-line side of a sweep (docs/usage.md): how many trials, the seed, workers, shard and
/// folder.
/// At most this many trials a sweep: its draws and pending work are made up front (a sweep of
/// 2^31 - 1 trials ended in std::bad_alloc after writing its folder).
inline constexpr int kMaxSweepTrials = 1000000;
/// At most this many workers.
inline constexpr int kMaxSweepJobs = 1024;

struct SweepOptions {
  int trials = 0;         // of the whole sweep, in [1, kMaxSweepTrials]
  std::int64_t seed = 0;  // ≥ 0; the draws are a function of (seed, trial) only
  int jobs = 1;           // workers, ≥ 1
  int shard_index = 0;    // 0-based, < shard_count
  int shard_count = 1;    // ≥ 1
  std::string out_dir;    // the sweep folder
  int limit = 0;          // > 0: run at most this many episodes now (the rest on a rerun)
  // Run the workers as forked processes, each with its own OpenGL driver (true), or as threads of
  // this one (false). Threads are used anyway once this process has made a renderer, which a
  // forked child could not use.
  bool worker_processes = true;
};

/// Reads a shard "i/n" (decimal digits only, 0 <= i < n checked by CheckSweepOptions) into
/// `index` and `count`, for the command line and the Python module alike.
/// @throws InputError(file, field, ...) on anything else ("0/1/2", "0/1abc", " 0/1", "+0/1").
void ParseShard(const std::string& text, const std::string& file, const std::string& field,
                int& index, int& count);

/// Checks the options; messages name the command-line flag.
/// @throws InputError("command line", "--trials" | "--seed" | "--jobs" | "--shard" | "--limit" |
/// "--out", problem).
void CheckSweepOptions(const SweepOptions& options);

/// The controllers of a sweep: (name, spec with the controller applied), in spec order; the spec
/// itself, named after its file (or "default"), when sweep.controllers is empty.
std::vector<std::pair<std::string, spec::EpisodeSpec>> SweepControllerSpecs(
    const spec::EpisodeSpec& spec);

/// Where a running sweep is, reported after every finished episode.
struct SweepProgress {
  int done = 0;              // episodes of the shard finished, earlier runs included
  int total = 0;             // episodes of the shard (trials × controllers)
  int run_now = 0;           // episodes finished by this run
  int to_run = 0;            // episodes this run set out to do
  int passed = 0;            // of run_now, how many met their pass criteria
  double elapsed_s = 0.0;    // s since this run's episodes began
  double rate = 0.0;         // episodes per second in this run
  double remaining_s = 0.0;  // s, estimated time left for this run (NaN before the first episode)
};

/// Receives progress from the workers (in this process), one call at a time.
class SweepProgressObserver {
 public:
  virtual ~SweepProgressObserver() = default;
  virtual void OnProgress(const SweepProgress& progress) = 0;
};

/// What a sweep run did.
struct SweepReport {
  std::pair<int, int> shard_trials;  // [begin, end) of this shard
  int episodes = 0;                  // of the shard
  int skipped = 0;                   // finished by earlier runs
  int ran = 0;                       // finished by this run
  bool complete = false;             // every episode of the shard is recorded
  double wall_time_s = 0.0;
  SweepResults results;  // of every record of the shard
  std::vector<std::string> controllers;
};

/// Runs the shard's trials under every controller of `spec` into options.out_dir, skipping episodes
/// recorded by an earlier run, then writes trials.{jsonl,csv} sorted and results.{csv,json,md}. An
/// unreachable start is recorded with outcome "unreachable"; an interrupted episode (via
/// `interrupt`) or one beyond options.limit is left for a rerun. Each worker rasterises in its own
/// thread unless LP_NUM_THREADS says otherwise (render::Renderer).
/// @throws InputError on bad options, a folder of another sweep, a random_lighting sweep without
/// lighting.randomize ranges, or an input error of the spec that no draw can avoid.
SweepReport RunSweep(const spec::EpisodeSpec& spec, const SweepOptions& options,
                     SweepProgressObserver* progress = nullptr,
                     const std::atomic<bool>* interrupt = nullptr);

}  // namespace pvsim::sweeps
