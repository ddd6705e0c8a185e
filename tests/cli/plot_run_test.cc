// tools/plot_run.py on runs made here: valid, non-blank PNGs per run and for a comparison, sweep
// tables, and one clear line with exit 2 on a folder that is not a run.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include "cli/command_runner.h"
#include "cli/png_check.h"

namespace pvsim::cli {
namespace {

namespace fs = std::filesystem;
using testing::CommandOutput;
using testing::ExpectValidPng;
using ::testing::HasSubstr;
using testing::LineCount;
using testing::PvsimBinary;
using testing::ReadFileText;
using testing::RunCommand;
using testing::TemporaryFolder;

const char* const kRunPlots[] = {"velocity.png", "pose_error.png", "feature_error.png"};

CommandOutput Plot(const std::string& arguments) {
  return RunCommand("tools/plot_run.py " + arguments);
}

class PlotRunTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    folder_ = std::make_unique<TemporaryFolder>("plot_run_test");
    const std::string common = " run --quiet --set stop.max_iterations=15 --out ";
    lwt_exit_ = RunCommand(PvsimBinary() + common + (*folder_ / "lwt") + " --set features.type=lwt")
                    .exit_code;
    pvs_exit_ = RunCommand(PvsimBinary() + common + (*folder_ / "pvs") + " --set features.type=pvs")
                    .exit_code;
  }
  static void TearDownTestSuite() { folder_.reset(); }

  void SetUp() override {
    ASSERT_TRUE(lwt_exit_ == 0 || lwt_exit_ == 1);
    ASSERT_TRUE(pvs_exit_ == 0 || pvs_exit_ == 1);
  }

  static std::unique_ptr<TemporaryFolder> folder_;
  static int lwt_exit_;
  static int pvs_exit_;
};

std::unique_ptr<TemporaryFolder> PlotRunTest::folder_;
int PlotRunTest::lwt_exit_ = -1;
int PlotRunTest::pvs_exit_ = -1;

TEST_F(PlotRunTest, WritesTheThreePlotsOfARun) {
  const CommandOutput plot = Plot(*folder_ / "lwt");
  ASSERT_EQ(plot.exit_code, 0) << plot.err;
  for (const char* name : kRunPlots) {
    ExpectValidPng(folder_->path() / "lwt" / name);
    EXPECT_THAT(plot.out, HasSubstr(name));
  }
}

TEST_F(PlotRunTest, ComparesSeveralRunsInOneFigure) {
  const std::string out = *folder_ / "figures/pvs_vs_lwt.png";
  const CommandOutput plot = Plot((*folder_ / "pvs") + " " + (*folder_ / "lwt") + " --out " + out);
  ASSERT_EQ(plot.exit_code, 0) << plot.err;
  ExpectValidPng(out);
  for (const char* run : {"pvs", "lwt"}) {
    for (const char* name : kRunPlots) ExpectValidPng(folder_->path() / run / name);
  }
}

TEST_F(PlotRunTest, RejectsAFolderThatIsNotARun) {
  const TemporaryFolder other("plot_run_test_not_a_run");
  std::ofstream(other / "notes.txt") << "hello\n";
  const CommandOutput plot = Plot(other.path().string());
  EXPECT_EQ(plot.exit_code, 2);
  EXPECT_EQ(LineCount(plot.err), 1);
  EXPECT_THAT(plot.err, HasSubstr("plot_run.py: error: " + other.path().string() +
                                  ": not a pvsim run (no log.csv) nor a sweep"));
  // Nothing is written, not even for the valid run named with it.
  const CommandOutput mixed = Plot(other.path().string() + " " + (*folder_ / "pvs") + " --out " +
                                   (other / "comparison.png"));
  EXPECT_EQ(mixed.exit_code, 2);
  EXPECT_FALSE(fs::exists(other / "comparison.png"));
  EXPECT_EQ(std::distance(fs::directory_iterator(other.path()), fs::directory_iterator()), 1);
}

TEST_F(PlotRunTest, PlotsTheConvergenceRateOfASweep) {
  const TemporaryFolder sweep("plot_run_test_sweep");
  std::ofstream trials(sweep / "trials.csv");
  trials << "trial,controller,level,offset_t_norm_mm,offset_r_norm_deg,outcome,passed,detail\n";
  for (int trial = 0; trial < 40; ++trial) {
    const int level = trial % 4;
    for (const char* controller : {"pvs", "lwt"}) {
      const bool lwt = std::string(controller) == "lwt";
      const bool passed = (trial / 4) % 10 < (lwt ? 10 - 2 * level : 10 - 3 * level);
      trials << trial << "," << controller << "," << level << "," << 10.0 * level + 5.0 << ","
             << 4.0 * level + 2.0 << ","
             << (trial == 7 ? "unreachable"
                 : passed   ? "converged"
                            : "stalled")
             << "," << (passed && trial != 7 ? 1 : 0) << ",\"why, quoted\"\n";
    }
  }
  trials.close();
  const CommandOutput plot = Plot(sweep.path().string());
  ASSERT_EQ(plot.exit_code, 0) << plot.err;
  ExpectValidPng(sweep.path() / "convergence.png");

  // A results.csv without the needed columns and no trials.csv: one line, exit 2.
  const TemporaryFolder bad("plot_run_test_bad_sweep");
  std::ofstream(bad / "results.csv") << "controller,rate\nlwt,0.5\n";
  const CommandOutput failed = Plot(bad.path().string());
  EXPECT_EQ(failed.exit_code, 2);
  EXPECT_EQ(LineCount(failed.err), 1);
  EXPECT_THAT(failed.err, HasSubstr("results.csv: lacks the columns"));
}

}  // namespace
}  // namespace pvsim::cli
