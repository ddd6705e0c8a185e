// A sweep's output folder: its manifest (what identifies the sweep), the append-only trial log that
// survives a kill, and the result files.
#pragma once

#include <cstdint>
#include <filesystem>
#include <mutex>
#include <string>
#include <vector>

#include "spec/episode_spec.h"
#include "sweeps/sweep_record.h"
#include "sweeps/sweep_stats.h"

namespace pvsim::sweeps {

/// What identifies a sweep (or one shard of it); a rerun into the same folder, and every shard of a
/// merge, must agree on it. Written as DIR/sweep.json.
struct SweepManifest {
  std::string version;    // pvsim version that started the folder (informational)
  std::string spec_path;  // the spec as given on the command line (informational)
  std::string spec_yaml;  // the resolved spec (WriteResolvedSpec): the sweep's identity
  std::int64_t seed = 0;  // --seed
  int trials = 0;         // --trials, of the whole sweep
  int shard_index = 0;    // --shard i/n: i, 0-based
  int shard_count = 1;    // n
  std::vector<std::string> controllers;  // names, in spec order
  spec::SweepSpec sweep;                 // ranges and levels (its controllers list is left empty)

  /// Trials [first, second) that this shard runs: contiguous blocks, sizes differing by at most
  /// one.
  std::pair<int, int> ShardTrials() const;
};

/// The trials [begin, end) of shard `index` of `count` over `trials` trials.
/// @throws InternalError unless 0 ≤ index < count and trials ≥ 0.
std::pair<int, int> ShardTrials(int trials, int index, int count);

/// The first line where two resolved specs differ, comment lines (source, --set) ignored, e.g.
/// "line 12: '  lambda: 30' vs '  lambda: 20'"; empty when they describe the same spec.
std::string SpecDifference(const std::string& spec_yaml, const std::string& other_spec_yaml);

/// Reads DIR/sweep.json.
/// @throws InputError naming the file when it is missing or malformed.
SweepManifest ReadManifest(const std::string& dir);

/// Reads a trials.jsonl file. A last line without its newline (a write cut short by a kill) is
/// dropped, and when `repair` is set, cut from the file.
/// @throws InputError(path, "line N", ...) on any other malformed line, or a repeated (trial,
/// controller) whose results differ.
std::vector<TrialRecord> ReadTrialRecords(const std::string& path, bool repair);

/// @throws InputError(path, "trial N", ...) when `record`'s level is not the one its trial has in
/// `manifest`'s sweep (trials cycle the levels).
void CheckRecordLevel(const SweepManifest& manifest, const TrialRecord& record,
                      const std::string& path);

/// Sorts records by trial, then by the order of `controllers`.
void SortRecords(std::vector<TrialRecord>& records, const std::vector<std::string>& controllers);

/// Writes sweep.json, spec.yaml, trials.jsonl and trials.csv (records sorted), and
/// results.{csv,json,md} into `dir` (which must exist), each file atomically.
void WriteSweepFolder(const std::string& dir, const SweepManifest& manifest,
                      std::vector<TrialRecord> records, const SweepResults& results);

/// An open sweep folder: created for a new sweep, or checked against the manifest and loaded for a
/// resumed one; then trial records are appended one whole line at a time, from any thread.
class SweepDirectory {
 public:
  /// Opens `dir` for `manifest`, creating it (and parents) when needed; holds an exclusive lock on
  /// it.
  /// @throws InputError("--out", ...) when the folder holds another sweep (spec, seed, trials or
  /// shard differ), is a non-empty folder that is not a sweep, is locked by another process, or
  /// cannot be written.
  SweepDirectory(const std::string& dir, const SweepManifest& manifest);
  ~SweepDirectory();

  SweepDirectory(const SweepDirectory&) = delete;
  SweepDirectory& operator=(const SweepDirectory&) = delete;

  /// The records found in the folder when it was opened (those of a resumed sweep).
  const std::vector<TrialRecord>& previous() const { return previous_; }

  /// Appends one record to trials.jsonl and trials.csv, each as a single write of a whole line.
  /// Thread safe. @throws InputError when the write fails.
  void Append(const TrialRecord& record);

  /// Every record so far (previous and appended), sorted.
  std::vector<TrialRecord> Records() const;

  /// Closes the logs and rewrites the folder's files sorted, with `results` (WriteSweepFolder).
  void Finish(const SweepResults& results);

  const std::string& dir() const { return dir_; }
  const SweepManifest& manifest() const { return manifest_; }

  /// Takes back a sweep this object started (not a resumed one) after a refusal: the files it
  /// wrote, its lock and the folders it made, so that the corrected command starts afresh.
  void Discard();

  /// In a forked sweep worker: closes its inherited handle on the folder's lock. The lock is the
  /// sweep process's; a worker killed with it can outlive it by a moment, and its handle would
  /// keep the folder locked against an immediate rerun ("in use by another pvsim sweep").
  void CloseInheritedLock() { lock_.Close(); }

 private:
  void CloseLogs();
  // Locks the folder and starts a new sweep in it or resumes the one there.
  void Open();
  // Checks the folder's sweep against the manifest and loads its records.
  void Resume();

  std::string dir_;
  SweepManifest manifest_;
  std::vector<TrialRecord> previous_;
  std::vector<TrialRecord> appended_;
  std::vector<std::filesystem::path> created_folders_;  // made by this object, innermost first
  bool started_ = false;        // this object started the sweep (the folder held none)
  bool lock_created_ = false;   // and made its .lock
  /// A POSIX file descriptor closed on destruction (also when the constructor throws).
  class Descriptor {
   public:
    Descriptor() = default;
    ~Descriptor() { Close(); }
    Descriptor(const Descriptor&) = delete;
    Descriptor& operator=(const Descriptor&) = delete;
    void Reset(int fd) {
      Close();
      fd_ = fd;
    }
    void Close();
    int get() const { return fd_; }

   private:
    int fd_ = -1;
  };

  mutable std::mutex mutex_;  // guards appended_ and the two log descriptors
  Descriptor lock_;           // DIR/.lock, held with flock(LOCK_EX) while the folder is open
  Descriptor jsonl_;          // DIR/trials.jsonl, O_APPEND
  Descriptor csv_;            // DIR/trials.csv, O_APPEND
};

}  // namespace pvsim::sweeps
