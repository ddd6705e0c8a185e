// A run directory (SPEC §6): resolved spec, log.csv, summary.json and optional extras, published
// atomically.
#pragma once

#include <string>

#include "episode/episode_log.h"
#include "episode/episode_runner.h"
#include "episode/episode_spec.h"

namespace pvsim::episode {

/// The summary.json text of a finished episode (SPEC §6 fields and a few more).
std::string SummaryJson(const EpisodeSpec& spec, const EpisodeResult& result,
                        const std::string& gl_renderer);

/// Builds a run directory under a temporary sibling name and renames it into place when complete,
/// so that `out_dir` is never a half-written run. An older run at `out_dir` is replaced.
class RunDirectory {
 public:
  /// Creates the temporary sibling of `out_dir` (and missing parent folders).
  /// @throws InputError("--out") when they cannot be created.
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
  void Publish();

  const std::string& out_dir() const { return out_dir_; }

 private:
  std::string out_dir_;
  std::string staging_dir_;
  bool published_ = false;
};

}  // namespace pvsim::episode
