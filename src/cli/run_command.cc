// `pvsim run [SPEC] [--set key=value]... [--out DIR] [--video] [--quiet]`: one episode and its run
// directory.
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "cli/commands.h"
#include "episode/episode_runner.h"
#include "outputs/run_episode.h"
#include "spec/spec_loader.h"

namespace pvsim::cli {
namespace {

std::atomic<bool> interrupted{false};

void OnInterrupt(int) { interrupted.store(true); }

struct RunArguments {
  std::string spec_path;
  std::vector<std::string> sets;
  std::string out;
  bool video = false;
  bool quiet = false;
};

/// A one-line progress display, redrawn in place on a terminal.
class ProgressLine : public episode::EpisodeObserver {
 public:
  explicit ProgressLine(int max_iterations) : max_iterations_(max_iterations) {}
  void OnIteration(const episode::IterationView& view) override {
    const episode::IterationRecord& record = *view.record;
    if (record.servo.iteration % 5 != 0 && !record.final) return;
    std::fprintf(stderr,
                 "\r  iteration %4d/%d  t = %6.2f s  |e| = %10.4g  error %8.3f mm %7.3f deg ",
                 record.servo.iteration, max_iterations_, record.time_s, record.servo.error_norm,
                 record.pose_error.translation_norm_mm, record.pose_error.rotation_norm_deg);
    if (record.final) std::fprintf(stderr, "\n");
  }

 private:
  int max_iterations_;
};

std::string DefaultOutDir(const std::string& spec_path) {
  const std::string stem =
      spec_path.empty() ? "default" : std::filesystem::path(spec_path).stem().string();
  return "runs/" + stem;
}

void PrintSummary(const spec::EpisodeSpec& spec, const outputs::EpisodeRunOutput& output) {
  const episode::EpisodeResult& result = output.result;
  const episode::PoseErrorReport& error = result.final_error;
  std::printf("pvsim run: %s, %s features, %s motion, %s lighting\n", spec.source.label().c_str(),
              ToString(spec.features.type), ToString(spec.motion.mode),
              ToString(spec.lighting.preset));
  std::printf("  outcome     %s after %d iterations (%s)\n", ToString(result.outcome),
              result.iterations, result.detail.c_str());
  std::printf("  start error %8.3f mm  %8.4f deg\n", result.initial_error.translation_norm_mm,
              result.initial_error.rotation_norm_deg);
  std::printf("  final error t = [%.4f, %.4f, %.4f] mm  θu = [%.5f, %.5f, %.5f] deg\n",
              error.translation_mm.x(), error.translation_mm.y(), error.translation_mm.z(),
              error.rotation_deg.x(), error.rotation_deg.y(), error.rotation_deg.z());
  std::printf("  pass        %s (per axis ≤ %g mm and ≤ %g deg)\n",
              result.passed ? "PASSED" : "FAILED", spec.pass.translation_mm,
              spec.pass.rotation_deg);
  std::printf(
      "  timing      %.2f ms per iteration (render %.2f, features %.2f, control %.3f, physics "
      "%.2f); "
      "wall %.1f s\n",
      result.timing_ms.total, result.timing_ms.render, result.timing_ms.features,
      result.timing_ms.control, result.timing_ms.physics, result.wall_time_s);
  const bool video = output.video_frames > 0;
  std::printf("  outputs     %s/{spec.yaml, log.csv, summary.json%s}\n", output.out_dir.c_str(),
              video ? ", video.mp4" : "");
  if (video) {
    std::printf("  video       %d frames, %dx%d px, %d fps, %s\n", output.video_frames,
                output.video_width, output.video_height, spec.video.fps,
                output.video_codec.c_str());
  }
}

int RunEpisodeCommand(const RunArguments& arguments, const CommandContext& context) {
  const spec::EpisodeSpec spec =
      spec::LoadSpec(arguments.spec_path, arguments.sets, context.data_dir);
  const std::string out_dir =
      arguments.out.empty() ? DefaultOutDir(arguments.spec_path) : arguments.out;
  // SIGTERM (kill, a batch system's time limit) stops the episode as Ctrl-C does, so that the run
  // directory is still written.
  std::signal(SIGINT, OnInterrupt);
  std::signal(SIGTERM, OnInterrupt);
  ProgressLine progress(spec.stop.max_iterations);
  const bool show_progress = !arguments.quiet && ::isatty(STDERR_FILENO);
  const outputs::EpisodeRunOutput output =
      outputs::RunEpisode(spec, out_dir, arguments.video, show_progress ? &progress : nullptr, &interrupted);
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  if (!arguments.quiet) PrintSummary(spec, output);
  return output.result.passed ? 0 : 1;
}

}  // namespace

void AddRunCommand(CLI::App& app, CommandContext& context) {
  auto arguments = std::make_shared<RunArguments>();
  CLI::App* command = app.add_subcommand(
      "run", "Run one episode; exit 0 passed, 1 failed its criteria, 2 bad input");
  command->add_option("spec", arguments->spec_path,
                      "Episode spec (YAML); default: the embedded small case");
  command->add_option("--set", arguments->sets,
                      "Override a spec key: key=value (value read as YAML)");
  command->add_option("--out", arguments->out, "Run directory to write (default runs/<spec name>)");
  command->add_flag("--video", arguments->video, "Also write video.mp4");
  command->add_flag("--quiet", arguments->quiet, "No progress line and no summary");
  command->callback(
      [arguments, &context] { context.exit_code = RunEpisodeCommand(*arguments, context); });
}

}  // namespace pvsim::cli
