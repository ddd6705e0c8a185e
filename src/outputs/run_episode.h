// What `pvsim run` does with a loaded spec, shared by the command line and the Python module: the
// World, Renderer and Episode of one episode, its run directory (optional) and its summary.
#pragma once

#include <atomic>
#include <string>

#include "episode/episode_runner.h"
#include "spec/episode_spec.h"

namespace pvsim::outputs {

/// What one run produced.
struct EpisodeRunOutput {
  episode::EpisodeResult result;  // `passed` is false when the run was interrupted
  std::string summary_json;       // the text of summary.json
  std::string out_dir;            // the published run directory; empty when none was written
  int video_frames = 0;           // frames written to video.mp4 (0: no video)
  int video_width = 0;            // px of a video frame
  int video_height = 0;
  std::string video_codec;
};

/// Runs one episode of `spec`. With a non-empty `out_dir`, writes the run directory there
/// atomically (spec.yaml, log.csv, summary.json and, with `video`, video.mp4). `progress` (may be
/// null) sees every iteration; `interrupt`, when set, stops the episode as interrupted.
/// @throws InputError on a spec value that does not fit the scene, an unreachable pose, a bad
/// `out_dir`, or `video` without `out_dir`.
EpisodeRunOutput RunEpisode(const spec::EpisodeSpec& spec, const std::string& out_dir, bool video,
                            episode::EpisodeObserver* progress = nullptr,
                            const std::atomic<bool>* interrupt = nullptr);

}  // namespace pvsim::outputs
