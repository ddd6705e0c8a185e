// `pvsim sweep SPEC --trials N --seed S [--jobs J] [--shard i/n] --out DIR`: Monte-Carlo episodes
// over random start offsets (and lighting), every controller on the same draws, resumable.
#include <unistd.h>

#include <atomic>
#include <charconv>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <memory>
#include <string>
#include <system_error>
#include <vector>

#include "cli/commands.h"
#include "core/errors.h"
#include "spec/spec_loader.h"
#include "sweeps/sweep_runner.h"

namespace pvsim::cli {
namespace {

std::atomic<bool> sweep_interrupted{false};

void OnSweepSignal(int) { sweep_interrupted.store(true); }

struct SweepArguments {
  std::string spec_path;
  std::vector<std::string> sets;
  // The whole numbers as given, read by WholeNumberFlag.
  std::string trials;
  std::string seed;
  std::string jobs = "1";
  std::string shard = "0/1";
  std::string out;
  std::string limit = "0";
  bool quiet = false;
};

// A flag's whole number, read as the spec reads one: decimal digits after an optional '-', checked
// against [min, max] on its 64-bit value before it is narrowed. CLI11 read 0x10 as 16 and ' 3' as
// 3, and took a --seed beyond 64 bits.
std::int64_t WholeNumberFlag(const char* flag, const std::string& text, std::int64_t min,
                             std::int64_t max) {
  std::int64_t value = 0;
  const char* last = text.data() + text.size();
  const auto [end, error] = std::from_chars(text.data(), last, value);
  const std::string range = "[" + std::to_string(min) + ", " + std::to_string(max) + "]";
  if (text.empty() || end != last || (error != std::errc() && error != std::errc::result_out_of_range)) {
    throw InputError("command line", flag, "expected a whole number in " + range + ", got '" + text + "'");
  }
  if (error == std::errc::result_out_of_range || value < min || value > max) {
    throw InputError("command line", flag, "must be in " + range + ", got " + text);
  }
  return value;
}

std::string Clock(double seconds) {
  if (!std::isfinite(seconds)) return "--:--";
  const long total = std::lround(seconds);
  char text[32];
  if (total >= 3600) {
    std::snprintf(text, sizeof(text), "%ld:%02ld:%02ld", total / 3600, total / 60 % 60, total % 60);
  } else {
    std::snprintf(text, sizeof(text), "%ld:%02ld", total / 60, total % 60);
  }
  return text;
}

/// A progress bar redrawn in place on a terminal, or a plain line every 30 s (logs, batch jobs).
class SweepProgressDisplay : public sweeps::SweepProgressObserver {
 public:
  explicit SweepProgressDisplay(bool terminal) : terminal_(terminal) {}

  void OnProgress(const sweeps::SweepProgress& p) override {
    last_ = p;
    const bool last = p.run_now == p.to_run;
    if (terminal_) {
      Draw(p);
      if (last) std::fprintf(stderr, "\n");
      open_line_ = !last;
      return;
    }
    const auto now = std::chrono::steady_clock::now();
    if (!last && now - last_line_ < std::chrono::seconds(30)) {
      pending_ = true;
      return;
    }
    last_line_ = now;
    Print(p);
  }

  /// Ends the display of a run that stopped early: closes the bar's line, or prints the last state.
  void Finish() {
    if (open_line_) std::fprintf(stderr, "\n");
    if (pending_ && !terminal_) Print(last_);
    open_line_ = pending_ = false;
  }

 private:
  static void Draw(const sweeps::SweepProgress& p) {
    constexpr int kWidth = 30;
    const int filled = p.total > 0 ? kWidth * p.done / p.total : kWidth;
    const std::string bar = std::string(filled, '#') + std::string(kWidth - filled, '.');
    std::fprintf(stderr, "\r  [%s] %d/%d episodes  %.2f/s  passed %d/%d  left %s ", bar.c_str(),
                 p.done, p.total, p.rate, p.passed, p.run_now, Clock(p.remaining_s).c_str());
  }

  void Print(const sweeps::SweepProgress& p) {
    pending_ = false;
    std::fprintf(stderr, "pvsim sweep: %d/%d episodes, %.2f/s, passed %d/%d, elapsed %s, left %s\n",
                 p.done, p.total, p.rate, p.passed, p.run_now, Clock(p.elapsed_s).c_str(),
                 Clock(p.remaining_s).c_str());
  }

  bool terminal_;
  bool open_line_ = false;  // the bar is drawn without its newline
  bool pending_ = false;    // a state not printed yet (plain lines)
  sweeps::SweepProgress last_;
  std::chrono::steady_clock::time_point last_line_ = std::chrono::steady_clock::now();
};

int RunSweepCommand(const SweepArguments& arguments, const CommandContext& context) {
  sweeps::SweepOptions options;
  // The shard first, as Python's sweep reads it before CheckSweepOptions looks at the trials.
  sweeps::ParseShard(arguments.shard, "command line", "--shard", options.shard_index,
                     options.shard_count);
  constexpr std::int64_t kMaxInt = std::numeric_limits<int>::max();
  options.trials = static_cast<int>(
      WholeNumberFlag("--trials", arguments.trials, 1, sweeps::kMaxSweepTrials));
  options.seed =
      WholeNumberFlag("--seed", arguments.seed, 0, std::numeric_limits<std::int64_t>::max());
  options.jobs =
      static_cast<int>(WholeNumberFlag("--jobs", arguments.jobs, 1, sweeps::kMaxSweepJobs));
  options.out_dir = arguments.out;
  options.limit = static_cast<int>(WholeNumberFlag("--limit", arguments.limit, 0, kMaxInt));
  sweeps::CheckSweepOptions(options);  // before the spec loads, so flag errors come first
  const spec::EpisodeSpec spec =
      spec::LoadSpec(arguments.spec_path, arguments.sets, context.data_dir);

  SweepProgressDisplay display(::isatty(STDERR_FILENO) != 0);
  std::signal(SIGINT, OnSweepSignal);
  std::signal(SIGTERM, OnSweepSignal);  // Slurm's time limit: stop cleanly, resume later
  const sweeps::SweepReport report =
      sweeps::RunSweep(spec, options, arguments.quiet ? nullptr : &display, &sweep_interrupted);
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  if (!arguments.quiet) {
    display.Finish();
    std::printf("pvsim sweep: %s, seed %lld, trials %d-%d of %d (shard %d/%d), controllers:",
                spec.source.label().c_str(), static_cast<long long>(options.seed),
                report.shard_trials.first, report.shard_trials.second - 1, options.trials,
                options.shard_index, options.shard_count);
    for (const std::string& name : report.controllers) std::printf(" %s", name.c_str());
    std::printf("\n  episodes    %d ran now, %d from earlier runs, %d of %d recorded%s; %.1f s\n",
                report.ran, report.skipped, report.ran + report.skipped, report.episodes,
                report.complete ? "" : " (incomplete: rerun the same command to resume)",
                report.wall_time_s);
    std::printf(
        "  outputs     %s/{sweep.json, spec.yaml, trials.jsonl, trials.csv, results.csv, "
        "results.json, results.md}\n",
        arguments.out.c_str());
    // One shard's table is a fraction of the sweep's: pvsim merge prints the whole one.
    if (options.shard_count == 1)
      std::printf("\n%s", sweeps::ResultsMarkdown(report.results).c_str());
  }
  return report.complete ? 0 : 1;
}

}  // namespace

void AddSweepCommand(CLI::App& app, CommandContext& context) {
  auto arguments = std::make_shared<SweepArguments>();
  CLI::App* command = app.add_subcommand("sweep",
                                         "Monte-Carlo episodes from random start offsets; exit 0 "
                                         "complete, 1 stopped early, 2 bad input");
  command->add_option("spec", arguments->spec_path, "Sweep spec (YAML, with a sweep: section)")
      ->required();
  command->add_option("--set", arguments->sets,
                      "Override a spec key: key=value (value read as YAML)");
  command->add_option("--trials", arguments->trials, "Trials of the whole sweep (levels cycle)")
      ->required();
  command->add_option("--seed", arguments->seed, "Seed of the draws (replaces the spec's seed)")
      ->required();
  command->add_option("--jobs", arguments->jobs,
                      "Worker processes, each with its own renderer (default 1)");
  command->add_option("--shard", arguments->shard,
                      "Run shard i of n (0-based, contiguous trials; default 0/1)");
  command
      ->add_option("--out", arguments->out,
                   "Sweep folder (created, or resumed with the same arguments)")
      ->required();
  command->add_option("--limit", arguments->limit, "Run at most this many episodes now (0: all)");
  command->add_flag("--quiet", arguments->quiet, "No progress and no summary");
  command->callback(
      [arguments, &context] { context.exit_code = RunSweepCommand(*arguments, context); });
}

}  // namespace pvsim::cli
