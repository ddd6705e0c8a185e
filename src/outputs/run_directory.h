// A run directory (docs/usage.md#the-run-directory): resolved spec, log.csv, summary.json and
// optional extras, published atomically.
#pragma once

#include <string>

#include "episode/episode_log.h"
#include "episode/episode_runner.h"
#include "spec/episode_spec.h"

namespace pvsim::outputs {

/// The summary.json text of a finished episode (docs/usage.md#the-run-directory).
std::string SummaryJson(const spec::EpisodeSpec& spec, const episode::EpisodeResult& result,
                        const std::string& gl_renderer);

/// Whether `dir` is a folder that pvsim run wrote: a summary.json with a version and an outcome,
/// spec.yaml and log.csv, and no entry but those, video.mp4 and tools/plot_run.py's plots. When it
/// is not, `why` (if given) says what is there instead, e.g. "is a file".
bool IsRunDirectory(const std::string& dir, std::string* why = nullptr);

/// Builds a run directory under a temporary sibling name and renames it into place when complete,
/// so that `out_dir` is never a half-written run. Only an older run at `out_dir`
/// (IsRunDirectory) is replaced. While it exists, the sibling file `.NAME.lock` is locked
/// (flock), so that a second run on the same `out_dir` is refused instead of replacing the first's
/// output.
class RunDirectory {
 public:
  /// Creates the temporary sibling of `out_dir` (and missing parent folders), and removes the
  /// temporary siblings that runs of processes no longer alive left behind.
  /// @throws InputError("--out") when they cannot be created, when something other than an older
  /// run is at `out_dir`, or when another run on `out_dir` is in progress.
  explicit RunDirectory(const std::string& out_dir);
  /// Removes the temporary folder if Publish() was never called.
  ~RunDirectory();

  RunDirectory(const RunDirectory&) = delete;
  RunDirectory& operator=(const RunDirectory&) = delete;

  /// Path of `name` inside the temporary folder, for writers of extra files (video).
  std::string PathOf(const std::string& name) const;
  /// Writes a text file into the temporary folder.
  void WriteText(const std::string& name, const std::string& content) const;
  /// Renames the temporary folder to `out_dir`, replacing an older run there.
  /// @throws InputError("--out") when something other than an older run has appeared there.
  void Publish();

  const std::string& out_dir() const { return out_dir_; }

 private:
  void Unlock();

  std::string out_dir_;
  std::string staging_dir_;
  std::string lock_path_;
  int lock_fd_ = -1;
  bool published_ = false;
};

}  // namespace pvsim::outputs
