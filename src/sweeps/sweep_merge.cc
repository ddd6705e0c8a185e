// Merging shard folders: the manifests must describe one sweep, and a record present twice must
// agree.
#include "sweeps/sweep_merge.h"

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <map>

#include "core/errors.h"

namespace pvsim::sweeps {
namespace {

namespace fs = std::filesystem;

std::string JoinNames(const std::vector<std::string>& names) {
  std::string text;
  for (const std::string& name : names) text += (text.empty() ? "" : ", ") + name;
  return text;
}

// Throws unless `other` (the manifest of folder `dir`) describes the same sweep as `first` (of
// `first_dir`).
void CheckSameSweep(const SweepManifest& first, const std::string& first_dir,
                    const SweepManifest& other, const std::string& dir) {
  const std::string file = (fs::path(dir) / "sweep.json").string();
  const std::string versus = " than " + first_dir;
  const std::string difference = SpecDifference(first.spec_yaml, other.spec_yaml);
  if (!difference.empty()) {
    throw InputError(file, "spec_yaml",
                     "a different spec" + versus + " (resolved spec " + difference +
                         "): these are not shards of one sweep");
  }
  if (other.seed != first.seed) {
    throw InputError(file, "seed",
                     "seed " + std::to_string(other.seed) + ", not " + std::to_string(first.seed) +
                         " as in " + first_dir);
  }
  if (other.trials != first.trials) {
    throw InputError(file, "trials",
                     std::to_string(other.trials) + " trials, not " + std::to_string(first.trials) +
                         " as in " + first_dir);
  }
  if (other.controllers != first.controllers) {
    throw InputError(file, "controllers",
                     "[" + JoinNames(other.controllers) + "], not [" +
                         JoinNames(first.controllers) + "] as in " + first_dir);
  }
}

std::string Describe(const TrialRecord& record) {
  return record.outcome() + ", " + std::to_string(record.result.iterations) + " iterations";
}

}  // namespace

namespace {
// Adds the records of an earlier merge in `out` to `merged`, appends the new ones and writes the
// results.
void MergeInto(SweepDirectory& out, const std::string& out_dir, const SweepManifest& first,
               std::map<std::pair<int, std::string>, std::pair<TrialRecord, std::string>>& merged,
               MergeReport& report);
}  // namespace

MergeReport MergeSweeps(const std::vector<std::string>& dirs, const std::string& out_dir) {
  if (dirs.empty())
    throw InputError("command line", "DIR", "give at least one sweep folder to merge");
  if (out_dir.empty()) throw InputError("command line", "--out", "is required");
  const SweepManifest first = ReadManifest(dirs.front());

  std::map<std::pair<int, std::string>, std::pair<TrialRecord, std::string>>
      merged;  // → record, folder
  MergeReport report;
  for (const std::string& dir : dirs) {
    const SweepManifest manifest = ReadManifest(dir);
    CheckSameSweep(first, dirs.front(), manifest, dir);
    const std::string path = (fs::path(dir) / "trials.jsonl").string();
    const auto [begin, end] = manifest.ShardTrials();
    for (TrialRecord& record : ReadTrialRecords(path, /*repair=*/false)) {
      const std::string where = "trial " + std::to_string(record.draw.trial);
      if (record.seed != first.seed || record.draw.trial < begin || record.draw.trial >= end) {
        throw InputError(path, where, "outside the folder's shard or seed");
      }
      if (std::find(first.controllers.begin(), first.controllers.end(), record.controller) ==
          first.controllers.end()) {
        throw InputError(path, where,
                         "controller \"" + record.controller + "\" is not one of the sweep's [" +
                             JoinNames(first.controllers) + "]");
      }
      CheckRecordLevel(first, record, path);
      const auto key = std::make_pair(record.draw.trial, record.controller);
      const auto found = merged.find(key);
      if (found == merged.end()) {
        merged.emplace(key, std::make_pair(std::move(record), dir));
        continue;
      }
      if (!SameResult(found->second.first, record)) {
        throw InputError(path, where,
                         "controller \"" + record.controller + "\" gave " + Describe(record) +
                             " here but " + Describe(found->second.first) + " in " +
                             found->second.second + ": the shards disagree");
      }
      ++report.duplicates;
    }
  }

  report.manifest = first;
  report.manifest.shard_index = 0;
  report.manifest.shard_count = 1;
  SweepDirectory out(out_dir,
                     report.manifest);  // checks an earlier sweep there and locks the folder
  try {
    MergeInto(out, out_dir, first, merged, report);
  } catch (const InputError&) {
    out.Discard();  // a refused merge leaves no new folder behind
    throw;
  }
  return report;
}

namespace {

void MergeInto(SweepDirectory& out, const std::string& out_dir, const SweepManifest& first,
               std::map<std::pair<int, std::string>, std::pair<TrialRecord, std::string>>& merged,
               MergeReport& report) {
  for (const TrialRecord& record : out.previous()) {
    const auto found = merged.find({record.draw.trial, record.controller});
    if (found == merged.end()) {
      merged.emplace(std::make_pair(record.draw.trial, record.controller),
                     std::make_pair(record, out_dir));
    } else if (!SameResult(found->second.first, record)) {
      throw InputError((fs::path(out_dir) / "trials.jsonl").string(),
                       "trial " + std::to_string(record.draw.trial),
                       "controller \"" + record.controller + "\" gave " + Describe(record) +
                           " there but " + Describe(found->second.first) + " in " +
                           found->second.second);
    }
  }
  std::vector<TrialRecord> records;
  for (auto& [key, value] : merged) records.push_back(value.first);
  std::map<std::pair<int, std::string>, bool> previous;
  for (const TrialRecord& record : out.previous())
    previous[{record.draw.trial, record.controller}] = true;
  for (const TrialRecord& record : records) {
    if (!previous.count({record.draw.trial, record.controller})) out.Append(record);
  }
  report.records = static_cast<int>(records.size());
  // In 64 bits: a manifest may claim up to 2^31 - 1 trials, times every controller.
  report.complete =
      static_cast<std::int64_t>(report.records) ==
      static_cast<std::int64_t>(first.trials) * static_cast<std::int64_t>(first.controllers.size());
  report.results =
      SummarizeSweep(out.Records(), first.sweep, first.controllers, first.seed, first.trials);
  out.Finish(report.results);
}

}  // namespace

}  // namespace pvsim::sweeps
