// One episode as `pvsim run` runs it: world, renderer, episode, optional video and run directory.
#include "outputs/run_episode.h"

#include <memory>
#include <optional>

#include "core/errors.h"
#include "episode/scenario.h"
#include "outputs/run_directory.h"
#include "outputs/video_writer.h"
#include "spec/spec_loader.h"
#include "spec/stage_options.h"

namespace pvsim::outputs {
namespace {

/// Passes every iteration to each of two observers (either may be null).
class ObserverPair : public episode::EpisodeObserver {
 public:
  ObserverPair(episode::EpisodeObserver* first, episode::EpisodeObserver* second)
      : first_(first), second_(second) {}
  void OnIteration(const episode::IterationView& view) override {
    if (first_) first_->OnIteration(view);
    if (second_) second_->OnIteration(view);
  }

 private:
  episode::EpisodeObserver* first_;
  episode::EpisodeObserver* second_;
};

}  // namespace

EpisodeRunOutput RunEpisode(const spec::EpisodeSpec& spec, const std::string& out_dir, bool video,
                            episode::EpisodeObserver* progress,
                            const std::atomic<bool>* interrupt) {
  if (video && out_dir.empty()) {
    throw InputError("run", "video", "needs a run directory (out) to write video.mp4 into");
  }
  if (video) CheckVideoFrameFits(spec);       // before its buffers are sized from it
  std::optional<RunDirectory> run_directory;  // removed again unless the run completes
  if (!out_dir.empty()) run_directory.emplace(out_dir);

  // The video's outside view is rendered by the same renderer at panel size: grow its off-screen
  // buffer.
  const VideoLayout layout = MakeVideoLayout(spec.video, spec.camera.width, spec.camera.height);
  const world::World world(
      video ? spec::MakeWorldOptions(spec, layout.panel_width, layout.panel_height)
            : spec::MakeWorldOptions(spec));
  render::Renderer renderer(world.model());
  episode::Episode episode(spec, world, renderer);
  std::unique_ptr<VideoWriter> video_writer;
  if (video) {
    video_writer = std::make_unique<VideoWriter>(run_directory->PathOf("video.mp4"), spec.video,
                                                 world, renderer, episode.scenario());
  }

  ObserverPair observers(progress, video_writer.get());
  EpisodeRunOutput output;
  output.result = episode.Run(&observers, interrupt);
  // The pose may lie within the criteria when the user stops a run, but the episode did not finish:
  // exit 0 would tell scripts that it passed.
  if (output.result.outcome == episode::Outcome::kInterrupted) output.result.passed = false;
  if (video_writer) {
    video_writer->Close();
    output.video_frames = video_writer->frames_written();
    output.video_width = video_writer->layout().frame_width;
    output.video_height = video_writer->layout().frame_height;
    output.video_codec = video_writer->codec();
  }
  output.summary_json = SummaryJson(spec, output.result, renderer.gl_renderer());
  if (run_directory) {
    run_directory->WriteText("spec.yaml", spec::WriteResolvedSpec(spec));
    run_directory->WriteText("log.csv", episode.log().ToCsv());
    run_directory->WriteText("summary.json", output.summary_json);
    run_directory->Publish();
    output.out_dir = run_directory->out_dir();
  }
  return output;
}

}  // namespace pvsim::outputs
