// `pvsim report RUN_DIR`: a one-screen summary of a run from its files, and exit 2 on a folder that
// is not a run.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include "cli/command_runner.h"

namespace pvsim::cli {
namespace {

namespace fs = std::filesystem;
using testing::CommandOutput;
using ::testing::HasSubstr;
using testing::LineCount;
using testing::PvsimBinary;
using testing::ReadFileText;
using testing::RunCommand;
using testing::TemporaryFolder;

class ReportTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    folder_ = std::make_unique<TemporaryFolder>("report_test");
    filmed_exit_ =
        RunCommand(PvsimBinary() + " run --quiet --video --set stop.max_iterations=10 --out " +
                   (*folder_ / "filmed"))
            .exit_code;
    plain_exit_ = RunCommand(PvsimBinary() + " run --quiet --set stop.max_iterations=10 --out " +
                             (*folder_ / "plain"))
                      .exit_code;
  }
  static void TearDownTestSuite() { folder_.reset(); }

  static CommandOutput Report(const std::string& directory) {
    return RunCommand(PvsimBinary() + " report '" + directory + "'");
  }

  static std::unique_ptr<TemporaryFolder> folder_;
  static int filmed_exit_;
  static int plain_exit_;
};

std::unique_ptr<TemporaryFolder> ReportTest::folder_;
int ReportTest::filmed_exit_ = -1;
int ReportTest::plain_exit_ = -1;

TEST_F(ReportTest, SummarisesARunOnOneScreen) {
  ASSERT_TRUE(filmed_exit_ == 0 || filmed_exit_ == 1);
  const std::string run = *folder_ / "filmed";
  const CommandOutput report = Report(run);
  ASSERT_EQ(report.exit_code, 0) << report.err;
  EXPECT_EQ(report.err, "");
  EXPECT_LE(LineCount(report.out), 24);

  const nlohmann::json summary = nlohmann::json::parse(ReadFileText(run + "/summary.json"));
  const std::string outcome = summary.at("outcome").get<std::string>();
  EXPECT_THAT(report.out,
              HasSubstr("outcome     " + outcome + " after " +
                        std::to_string(summary.at("iterations").get<int>()) + " iterations"));
  EXPECT_THAT(report.out, HasSubstr(summary.at("passed").get<bool>() ? "PASSED" : "FAILED"));
  char final_norm[64];
  std::snprintf(final_norm, sizeof final_norm, "(|t| %.4f)",
                summary.at("final_error").at("translation_norm_mm").get<double>());
  EXPECT_THAT(report.out, HasSubstr(final_norm));
  char total[64];
  std::snprintf(total, sizeof total, "timing      %.3f ms per iteration",
                summary.at("timing_ms").at("total").get<double>());
  EXPECT_THAT(report.out, HasSubstr(total));
  EXPECT_THAT(report.out, HasSubstr("11 log rows"));  // 10 updates and the final state
  for (const char* file : {"spec.yaml", "log.csv", "summary.json", "video.mp4"}) {
    EXPECT_THAT(report.out, HasSubstr(file));
  }
  EXPECT_THAT(report.out, ::testing::Not(HasSubstr("no video")));
}

TEST_F(ReportTest, SaysWhenThereIsNoVideo) {
  ASSERT_TRUE(plain_exit_ == 0 || plain_exit_ == 1);
  const CommandOutput report = Report(*folder_ / "plain");
  ASSERT_EQ(report.exit_code, 0) << report.err;
  EXPECT_THAT(report.out, HasSubstr("(no video: run with --video)"));
}

TEST_F(ReportTest, RejectsAFolderThatIsNotARun) {
  const TemporaryFolder other("report_test_not_a_run");
  std::ofstream(other / "notes.txt") << "hello\n";
  const CommandOutput report = Report(other.path().string());
  EXPECT_EQ(report.exit_code, 2);
  EXPECT_EQ(report.out, "");
  EXPECT_EQ(LineCount(report.err), 1);
  EXPECT_THAT(report.err, HasSubstr(other.path().string() + ": summary.json: not a run directory"));
}

TEST_F(ReportTest, RejectsAMissingFolder) {
  const CommandOutput report = Report(*folder_ / "no_such_run");
  EXPECT_EQ(report.exit_code, 2);
  EXPECT_EQ(LineCount(report.err), 1);
  EXPECT_THAT(report.err, HasSubstr("no_such_run: not a run directory (no such folder)"));
}

TEST_F(ReportTest, RejectsACorruptSummary) {
  ASSERT_TRUE(plain_exit_ == 0 || plain_exit_ == 1);
  const TemporaryFolder broken("report_test_broken");
  fs::copy_file(*folder_ / "plain/log.csv", broken / "log.csv");
  std::ofstream(broken / "summary.json") << "{\"outcome\": ";
  const CommandOutput report = Report(broken.path().string());
  EXPECT_EQ(report.exit_code, 2);
  EXPECT_EQ(LineCount(report.err), 1);
  EXPECT_THAT(report.err, HasSubstr("summary.json: not valid JSON"));
}

}  // namespace
}  // namespace pvsim::cli
