// Joining the folders of a sweep's shards into one result set (`pvsim merge`).
#pragma once

#include <string>
#include <vector>

#include "sweeps/sweep_directory.h"
#include "sweeps/sweep_stats.h"

namespace pvsim::sweeps {

/// What a merge produced.
struct MergeReport {
  SweepManifest manifest;  // of the merged folder: shard 0/1
  int records = 0;         // distinct (trial, controller) records
  int duplicates = 0;      // records found in more than one folder, with equal results
  bool complete = false;   // every trial has a record for every controller
  SweepResults results;
};

/// Merges the sweep folders `dirs` into `out_dir` (created if needed; an earlier merge of the same
/// sweep there is merged too), which then reads as the unsharded sweep: sweep.json (shard 0/1),
/// spec.yaml, trials.{jsonl,csv} and results.{csv,json,md}. A rerun of `pvsim sweep` with the
/// sweep's arguments and --out `out_dir` fills in any missing trials.
/// @throws InputError when `dirs` is empty, a folder is not a sweep, the folders' specs, seeds,
/// trial counts or controllers disagree, or one (trial, controller) has different results in two
/// folders.
MergeReport MergeSweeps(const std::vector<std::string>& dirs, const std::string& out_dir);

}  // namespace pvsim::sweeps
