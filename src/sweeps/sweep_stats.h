// Sweep statistics: convergence rates with Wilson intervals and error percentiles per controller
// and level, and their CSV, JSON and markdown tables.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "spec/episode_spec.h"
#include "sweeps/sweep_record.h"

namespace pvsim::sweeps {

/// A confidence interval [low, high] of a proportion.
struct ProportionInterval {
  double low = 0.0;
  double high = 1.0;
};

/// The Wilson score interval of `successes` out of `n` at normal quantile `z` (1.96: 95 %); [0, 1]
/// when n = 0.
/// @throws InternalError unless 0 ≤ successes ≤ n.
ProportionInterval WilsonInterval(int successes, int n, double z = 1.959963984540054);

/// The `p`-quantile (0 ≤ p ≤ 1) of `values` by linear interpolation between order statistics
/// (Hyndman–Fan type 7, as numpy's default); NaN entries are skipped, NaN when none is left.
double Percentile(std::vector<double> values, double p);

/// Median and 95th percentile of one quantity over a group's episodes.
struct Spread {
  double median = 0.0;
  double p95 = 0.0;
};

/// The results of one controller at one level (level −1: every level together).
struct GroupResult {
  std::string controller;
  int level = -1;                       // 0-based, or −1 for all levels
  world::Range translation_mm;          // the level's bin of the start translation norm
  world::Range rotation_deg;            // the level's bin of the start rotation angle
  int episodes = 0;                     // records in the group
  int unreachable = 0;                  // of which the start pose was unreachable
  int ran = 0;                          // episodes − unreachable: the rate's denominator
  int passed = 0;                       // ran and met the pass criteria ("converged" for the rate)
  double rate = 0.0;                    // passed / ran (NaN when ran = 0)
  ProportionInterval interval;          // 95 % Wilson interval of the rate
  std::map<std::string, int> outcomes;  // outcome string → count, unreachable included
  Spread translation_error_mm;          // final ‖t‖ over the episodes that ran
  Spread rotation_error_deg;            // final ‖θu‖
  Spread iterations;
  Spread wall_time_s;
};

/// Everything results.{csv,json,md} hold.
struct SweepResults {
  std::int64_t seed = 0;
  int trials = 0;           // trials the result set should hold (the sweep's or the shard's)
  int complete_trials = 0;  // trials with a record for every controller
  std::vector<GroupResult> groups;  // per controller in order: each level, then all levels (−1)
};

/// Groups `records` by controller (in the order of `controllers`) and level of `sweep`.
/// @throws InternalError when a record names an unknown controller or level.
SweepResults SummarizeSweep(const std::vector<TrialRecord>& records, const spec::SweepSpec& sweep,
                            const std::vector<std::string>& controllers, std::int64_t seed,
                            int trials);

/// results.csv: a header and one row per group.
std::string ResultsCsv(const SweepResults& results);
/// results.json: the seed, trial counts and one object per group (NaN written as null).
std::string ResultsJson(const SweepResults& results);
/// results.md: a markdown table, one row per group, rates in percent with their interval.
std::string ResultsMarkdown(const SweepResults& results);

}  // namespace pvsim::sweeps
