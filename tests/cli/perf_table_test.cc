// tools/perf_table.py on saved benchmark runs (tests/data/bench/): medians, machine, load and the
// pvsim / ViSP peer ratio, the block of docs/performance.md it rewrites and nothing else, and its
// refusals.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "cli/command_runner.h"

namespace pvsim::cli {
namespace {

using testing::CommandOutput;
using ::testing::HasSubstr;
using ::testing::Not;
using testing::ReadFileText;
using testing::RunCommand;
using testing::TemporaryFolder;

// The fixture's three repetitions per row: the medians below are their middle values.
const char* const kRun = "tests/data/bench/perf_table_run.json";
// A plain `pvsim_bench --benchmark_format=json` output: median aggregates only, no ViSP peer, none
// of the facts perf_table.py adds to the context.
const char* const kRunWithoutVisp = "tests/data/bench/perf_table_run_without_visp.json";

CommandOutput Table(const std::string& arguments) {
  return RunCommand("/usr/bin/python3 tools/perf_table.py " + arguments);
}

// The table of kRun, printed once for the tests that read it.
class PerfTableTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { printed_ = Table(std::string("--no-run ") + kRun); }
  void SetUp() override { ASSERT_EQ(printed_.exit_code, 0) << printed_.err; }

  static CommandOutput printed_;
};

CommandOutput PerfTableTest::printed_;

TEST_F(PerfTableTest, PrintsTheMediansOfTheRepetitions) {
  EXPECT_THAT(printed_.out,
              HasSubstr("| render gray + depth, without the uniform-light planes and the "
                        "front-to-back order | `BM_RenderGrayAndDepth/320/0/1` | 3.60 ms | 1.40 ms | "
                        " |"));
  EXPECT_THAT(printed_.out,
              HasSubstr("`BM_VisionPvsCurrent/320` | 0.173 ms | 0.172 ms | ≤ 0.3 ms: met"));
  // Microseconds in the JSON, milliseconds in the table.
  EXPECT_THAT(printed_.out, HasSubstr("`BM_VisionPvsDesired/320` | 0.074 ms | 0.073 ms |"));
  // Closed-loop rows show the per-iteration counter, not the 40-iteration episode's time.
  EXPECT_THAT(printed_.out, HasSubstr("`BM_ClosedLoopIteration/0` | 5.30 ms (render 4.25, features "
                                      "0.64, physics 0.31) |  | ≤ 2 ms: missed |"));
  // The default episode's row: the median of its repetitions (2.1, 1.9, 2.0 ms).
  EXPECT_THAT(printed_.out, HasSubstr("`BM_ClosedLoopIteration/3` | 2.00 ms (render 1.00, features "
                                      "0.45, physics 0.30) |"));
  EXPECT_THAT(printed_.out, HasSubstr("`BM_VispPeerIteration/1` | 6.40 ms (image 4.00, features "
                                      "1.50, control 0.90) |"));
  EXPECT_THAT(printed_.out, HasSubstr("`BM_VispPeerIteration/0` | 8.40 ms (image 4.00, features "
                                      "1.50, control 2.90) |"));
}

TEST_F(PerfTableTest, StatesTheMachineTheLoadAndTheDate) {
  EXPECT_THAT(printed_.out,
              HasSubstr("Medians of 3 repetitions of `pvsim_bench` (Google Benchmark), "
                        "2026-12-12 10:00 UTC, on AMD EPYC, 2 cores / 2 logical CPUs, "
                        "nproc 2, Release build; load average 0.05 0.10 0.20 (1, 5, "
                        "15 min) before the run, 0.90 0.40 0.25 after."));
}

TEST_F(PerfTableTest, GivesTheRatioOfThePeerToPvsimFromTheSameRun) {
  EXPECT_THAT(printed_.out, HasSubstr("(`BM_VispPeerIteration/1`), same run: 6.40 ms / 5.30 ms = "
                                      "**1.21×** (target ≥ 2.5×: missed); against the example's "
                                      "own form (`BM_VispPeerIteration/0`) 1.58×."));
  EXPECT_THAT(printed_.out, HasSubstr("The default episode's iteration (`BM_ClosedLoopIteration/3`) "
                                      "against the same peer: 6.40 ms / 2.00 ms = **3.20×** (target "
                                      "≥ 3×: met)."));
}

TEST_F(PerfTableTest, RewritesOnlyTheMarkedBlock) {
  const TemporaryFolder folder("perf_table_test");
  const std::string page = folder / "performance.md";
  const std::string before = "# Performance\n\n## The performance table\n\nkept above\n";
  const std::string after = "\nkept below\n";
  {
    std::ofstream out(page);
    out << before << "<!-- perf_table: begin (regenerated) -->\nold table\n<!-- perf_table: end -->"
        << after;
  }
  const CommandOutput output = Table(std::string("--no-run ") + kRun + " --write " + page);
  ASSERT_EQ(output.exit_code, 0) << output.err;
  EXPECT_EQ(output.out, "");
  EXPECT_EQ(ReadFileText(page), before + "<!-- perf_table: begin (regenerated) -->\n" +
                                    printed_.out + "<!-- perf_table: end -->" + after);
}

TEST_F(PerfTableTest, TabulatesAPlainBenchmarkOutputWithoutThePeer) {
  const CommandOutput output = Table(std::string("--no-run ") + kRunWithoutVisp);
  ASSERT_EQ(output.exit_code, 0) << output.err;
  EXPECT_THAT(output.out,
              HasSubstr("The median aggregates of `pvsim_bench` (Google Benchmark), "
                        "2026-12-12 10:00 UTC, on 2 CPUs (CPU model not recorded in the "
                        "JSON); load average 0.05 0.10 0.20 (1, 5, 15 min)."));
  EXPECT_THAT(output.out, HasSubstr("`BM_ClosedLoopIteration/0` | 5.30 ms (render 4.25"));
  EXPECT_THAT(output.out, Not(HasSubstr("`BM_VispPeerIteration/")));
  EXPECT_THAT(output.out, HasSubstr("The ViSP peer (`BM_VispPeerIteration`) is not in this run"));
}

TEST_F(PerfTableTest, RefusesAFileWithoutTheMarkers) {
  const TemporaryFolder folder("perf_table_test");
  const std::string page = folder / "performance.md";
  { std::ofstream(page) << "# no block here\n"; }
  const CommandOutput output = Table(std::string("--no-run ") + kRun + " --write " + page);
  EXPECT_EQ(output.exit_code, 2);
  EXPECT_THAT(output.err, HasSubstr("no '<!-- perf_table: begin"));
  EXPECT_EQ(ReadFileText(page), "# no block here\n");
}

TEST_F(PerfTableTest, RefusesAMissingRun) {
  const CommandOutput output = Table("--no-run tests/data/bench/no_such_run.json");
  EXPECT_EQ(output.exit_code, 2);
  EXPECT_THAT(output.err, HasSubstr("perf_table: tests/data/bench/no_such_run.json:"));
}

}  // namespace
}  // namespace pvsim::cli
