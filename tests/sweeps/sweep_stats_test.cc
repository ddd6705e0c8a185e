// Sweep statistics: Wilson intervals and percentiles against reference values, grouping by
// controller and level with unreachable starts kept out of the rate, and the three result tables.
#include "sweeps/sweep_stats.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "core/errors.h"

namespace pvsim::sweeps {
namespace {

TEST(SweepStatsTest, WilsonIntervalMatchesReferenceValues) {
  // Reference values computed independently (numpy) from the Wilson score formula at z = 1.95996.
  const ProportionInterval none = WilsonInterval(0, 10);
  EXPECT_NEAR(none.low, 0.0, 1e-12);
  EXPECT_NEAR(none.high, 0.2775327998628892, 1e-12);
  const ProportionInterval half = WilsonInterval(5, 10);
  EXPECT_NEAR(half.low, 0.236593090512564, 1e-12);
  EXPECT_NEAR(half.high, 0.7634069094874361, 1e-12);
  const ProportionInterval all = WilsonInterval(10, 10);
  EXPECT_NEAR(all.low, 0.7224672001371107, 1e-12);
  EXPECT_NEAR(all.high, 1.0, 1e-12);
  const ProportionInterval some = WilsonInterval(7, 20);
  EXPECT_NEAR(some.low, 0.18119182410108206, 1e-12);
  EXPECT_NEAR(some.high, 0.5671457233147638, 1e-12);
}

TEST(SweepStatsTest, WilsonIntervalOfNoTrialsIsEverythingAndBadCountsThrow) {
  const ProportionInterval empty = WilsonInterval(0, 0);
  EXPECT_EQ(empty.low, 0.0);
  EXPECT_EQ(empty.high, 1.0);
  EXPECT_THROW(WilsonInterval(3, 2), InternalError);
  EXPECT_THROW(WilsonInterval(-1, 2), InternalError);
}

TEST(SweepStatsTest, PercentileInterpolatesLikeNumpyAndSkipsNaN) {
  EXPECT_DOUBLE_EQ(Percentile({1, 2, 3, 4}, 0.5), 2.5);
  EXPECT_DOUBLE_EQ(Percentile({1, 2, 3, 4}, 0.95), 3.85);
  EXPECT_DOUBLE_EQ(Percentile({3, 1, 2, 10, 7}, 0.5), 3.0);
  EXPECT_DOUBLE_EQ(Percentile({3, 1, 2, 10, 7}, 0.95), 9.4);
  EXPECT_DOUBLE_EQ(Percentile({3, std::nan(""), 1}, 0.5), 2.0);
  EXPECT_DOUBLE_EQ(Percentile({4}, 0.95), 4.0);
  EXPECT_TRUE(std::isnan(Percentile({}, 0.5)));
  EXPECT_THROW(Percentile({1}, 1.5), InternalError);
}

TrialRecord Record(const std::string& controller, int trial, int level, const std::string& outcome,
                   bool passed, double translation_mm, int iterations) {
  TrialRecord record;
  record.seed = 1;
  record.controller = controller;
  record.draw.trial = trial;
  record.draw.level = level;
  record.reachable = outcome != kUnreachableOutcome;
  episode::EpisodeResult& result = record.result;
  if (record.reachable) result.outcome = ParseEnum<episode::Outcome>(outcome).value();
  result.passed = passed;
  result.iterations = iterations;
  result.final_error.translation_norm_mm = translation_mm;
  result.final_error.rotation_norm_deg = translation_mm / 10.0;
  result.wall_time_s = iterations * 0.01;
  if (!record.reachable) {
    result.final_error.translation_norm_mm = std::numeric_limits<double>::quiet_NaN();
    result.final_error.rotation_norm_deg = std::numeric_limits<double>::quiet_NaN();
  }
  return record;
}

spec::SweepSpec TwoLevels() {
  spec::SweepSpec sweep;
  sweep.translation_mm = {0.0, 100.0};
  sweep.rotation_deg = {0.0, 40.0};
  sweep.levels = 2;
  return sweep;
}

std::vector<TrialRecord> ExampleRecords() {
  return {Record("a", 0, 0, "converged", true, 0.1, 50),
          Record("b", 0, 0, "converged", true, 0.2, 60),
          Record("a", 1, 1, "diverged", false, 80.0, 30),
          Record("b", 1, 1, "converged", true, 0.3, 90),
          Record("a", 2, 0, "converged", true, 0.3, 70),
          Record("b", 2, 0, "max_iterations", false, 5.0, 400),
          Record("a", 3, 1, kUnreachableOutcome, false, 0, 0),
          Record("b", 3, 1, kUnreachableOutcome, false, 0, 0),
          Record("a", 4, 0, "converged", true, 0.2, 40)};  // b's trial 4 is missing
}

TEST(SweepStatsTest, GroupsByControllerAndLevelAndLeavesUnreachableStartsOutOfTheRate) {
  const SweepResults results = SummarizeSweep(ExampleRecords(), TwoLevels(), {"a", "b"}, 1, 5);
  EXPECT_EQ(results.trials, 5);
  EXPECT_EQ(results.complete_trials, 4);  // trial 4 lacks b
  ASSERT_EQ(results.groups.size(), 6u);   // (2 levels + all) × 2 controllers

  const GroupResult& a0 = results.groups[0];
  EXPECT_EQ(a0.controller, "a");
  EXPECT_EQ(a0.level, 0);
  EXPECT_EQ(a0.translation_mm.max, 50.0);
  EXPECT_EQ(a0.episodes, 3);
  EXPECT_EQ(a0.ran, 3);
  EXPECT_EQ(a0.passed, 3);
  EXPECT_DOUBLE_EQ(a0.rate, 1.0);
  EXPECT_DOUBLE_EQ(a0.translation_error_mm.median, 0.2);
  EXPECT_DOUBLE_EQ(a0.iterations.median, 50.0);

  const GroupResult& a1 = results.groups[1];
  EXPECT_EQ(a1.level, 1);
  EXPECT_EQ(a1.translation_mm.min, 50.0);
  EXPECT_EQ(a1.episodes, 2);
  EXPECT_EQ(a1.unreachable, 1);
  EXPECT_EQ(a1.ran, 1);
  EXPECT_EQ(a1.passed, 0);
  EXPECT_DOUBLE_EQ(a1.rate, 0.0);
  EXPECT_EQ(a1.outcomes.at("diverged"), 1);
  EXPECT_EQ(a1.outcomes.at(kUnreachableOutcome), 1);
  EXPECT_DOUBLE_EQ(a1.translation_error_mm.median, 80.0);  // the unreachable NaN is not a value

  const GroupResult& a_all = results.groups[2];
  EXPECT_EQ(a_all.level, -1);
  EXPECT_EQ(a_all.ran, 4);
  EXPECT_EQ(a_all.passed, 3);
  EXPECT_DOUBLE_EQ(a_all.rate, 0.75);
  EXPECT_NEAR(a_all.interval.low, WilsonInterval(3, 4).low, 1e-15);

  const GroupResult& b0 = results.groups[3];
  EXPECT_EQ(b0.controller, "b");
  EXPECT_EQ(b0.ran, 2);
  EXPECT_DOUBLE_EQ(b0.rate, 0.5);
  EXPECT_DOUBLE_EQ(b0.iterations.p95, 60.0 + 0.95 * 340.0);
}

TEST(SweepStatsTest, UnknownControllerOrLevelIsAnInternalError) {
  EXPECT_THROW(
      SummarizeSweep({Record("c", 0, 0, "converged", true, 0.1, 5)}, TwoLevels(), {"a"}, 1, 1),
      InternalError);
  EXPECT_THROW(
      SummarizeSweep({Record("a", 0, 2, "converged", true, 0.1, 5)}, TwoLevels(), {"a"}, 1, 1),
      InternalError);
}

TEST(SweepStatsTest, TablesHoldOneRowPerGroupAndWriteMissingValuesAsEmpty) {
  const SweepResults results = SummarizeSweep({Record("a", 0, 0, "converged", true, 0.1, 5),
                                               Record("a", 1, 1, kUnreachableOutcome, false, 0, 0)},
                                              TwoLevels(), {"a"}, 7, 2);
  const std::string csv = ResultsCsv(results);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 4);  // header + 3 groups
  EXPECT_EQ(csv.rfind("controller,level,t_min_mm,t_max_mm,r_min_deg,r_max_deg,", 0), 0u);
  EXPECT_NE(csv.find("\na,0,0,50,0,20,1,0,1,1,1,"), std::string::npos) << csv;
  EXPECT_NE(csv.find("\na,1,50,100,20,40,1,1,0,0,,0,1,"), std::string::npos)
      << csv;  // no rate: empty

  const nlohmann::json json = nlohmann::json::parse(ResultsJson(results));
  EXPECT_EQ(json["seed"], 7);
  ASSERT_EQ(json["groups"].size(), 3u);
  EXPECT_TRUE(json["groups"][1]["rate"].is_null());
  EXPECT_EQ(json["groups"][2]["level"], "all");
  EXPECT_EQ(json["groups"][0]["rate"], 1.0);

  const std::string md = ResultsMarkdown(results);
  EXPECT_NE(md.find("| a | 0 | 0–50 | 0–20 | 1 | 0 | 1 | 100.0 % |"), std::string::npos) << md;
  EXPECT_NE(md.find("| a | 1 | 50–100 | 20–40 | 0 | 1 | 0 | — |"), std::string::npos) << md;
}

// trials.csv quotes every text field, results.csv only those that need it; both keep a field on
// one line and double its quotes.
TEST(CsvFieldTest, QuotesAlwaysOrWhenNeeded) {
  EXPECT_EQ(CsvField("lwt-pvs", false), "lwt-pvs");
  EXPECT_EQ(CsvField("lwt-pvs", true), "\"lwt-pvs\"");
  EXPECT_EQ(CsvField("a,b", false), "\"a,b\"");
  EXPECT_EQ(CsvField("say \"hi\"", false), "\"say \"\"hi\"\"\"");
  EXPECT_EQ(CsvField("two\nlines", false), "\"two lines\"");
  EXPECT_EQ(CsvField("two\nlines", true), "\"two lines\"");
}

}  // namespace
}  // namespace pvsim::sweeps
