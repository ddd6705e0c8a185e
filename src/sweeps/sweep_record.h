// One finished sweep episode (a trial under one controller) and its JSON-line and CSV forms.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "episode/outcome.h"
#include "sweeps/sweep_draws.h"

namespace pvsim::sweeps {

/// The outcome of a trial whose start pose the arm cannot reach (IK failure or collision): the
/// episode never ran. Not one of the Outcome values, which describe episodes that ran.
inline constexpr const char* kUnreachableOutcome = "unreachable";

/// What one episode of a sweep did, keyed by (trial, controller).
struct TrialRecord {
  std::int64_t seed = 0;   // the sweep seed
  std::string controller;  // sweep controller name
  TrialDraw draw;          // trial index, level, start offset, lighting seed
  // False when the start pose is unreachable: the episode never ran, `result` holds NaN errors,
  // no iterations, no time, and in `detail` why the start is unreachable.
  bool reachable = true;
  episode::EpisodeResult result;  // of the episode's Run(), when reachable
  /// `pvsim run SPEC --set ...` arguments that repeat this episode on the sweep's spec: the draw's
  /// (TrialSetArguments) then the controller's keys. Informational: not part of the result.
  std::vector<std::string> run_sets;

  /// The outcome as records write it: an Outcome's name, or kUnreachableOutcome.
  std::string outcome() const;
};

/// The record of a trial that ran under `controller`.
TrialRecord MakeTrialRecord(std::int64_t seed, const std::string& controller, const TrialDraw& draw,
                            const episode::EpisodeResult& result);

/// The record of a trial whose start pose is unreachable; `problem` says why.
TrialRecord MakeUnreachableRecord(std::int64_t seed, const std::string& controller,
                                  const TrialDraw& draw, const std::string& problem);

/// One line of trials.jsonl: the record as a single-line JSON object ending in '\n'. Numbers are
/// written so that ParseTrialJson gives them back exactly.
std::string TrialJsonLine(const TrialRecord& record);

/// Reads one line of trials.jsonl back.
/// @throws InputError(file, "line N", problem) when the line is not a trial record.
TrialRecord ParseTrialJson(const std::string& line, const std::string& file, int line_number);

/// The header line of trials.csv, ending in '\n'.
std::string TrialCsvHeader();

/// `text` as one CSV field: quotes doubled and newlines folded to spaces inside double quotes,
/// which enclose it when `always_quote` or when it holds a comma, a quote or a newline.
std::string CsvField(const std::string& text, bool always_quote);

/// One row of trials.csv, ending in '\n'.
std::string TrialCsvRow(const TrialRecord& record);

/// True when two records describe the same episode with the same result; wall time and stage
/// timings (which vary from run to run) are ignored.
bool SameResult(const TrialRecord& a, const TrialRecord& b);

}  // namespace pvsim::sweeps
