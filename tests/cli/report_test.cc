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
#include <utility>
#include <vector>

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

// A copy of the plain run whose `name` is replaced by `content`.
std::string BrokenCopy(const TemporaryFolder& folder, const std::string& plain, const char* name,
                       const std::string& content) {
  for (const char* file : {"spec.yaml", "log.csv", "summary.json"})
    fs::copy_file(plain + "/" + file, folder / file);
  std::ofstream(folder / name, std::ios::trunc) << content;
  return folder.path().string();
}

TEST_F(ReportTest, RejectsALogWithARepeatedOrNamelessColumn) {
  ASSERT_TRUE(plain_exit_ == 0 || plain_exit_ == 1);
  const std::string plain = *folder_ / "plain";
  const std::string header = ReadFileText(plain + "/log.csv").substr(0, 200);
  ASSERT_THAT(header, HasSubstr("v_x,v_y,v_z"));
  // Rows of the real width under a header naming v_x twice: the column would be twice as long.
  std::string log = ReadFileText(plain + "/log.csv");
  std::string repeated = log;
  repeated.replace(repeated.find("v_y"), 3, "v_x");
  std::string nameless = log;
  nameless.replace(nameless.find("v_y"), 3, "");
  for (const auto& [content, expected] : {std::pair{repeated, "repeats the column name 'v_x'"},
                                          std::pair{nameless, "has no name in the header"}}) {
    const TemporaryFolder broken("report_test_columns");
    const CommandOutput report = Report(BrokenCopy(broken, plain, "log.csv", content));
    EXPECT_EQ(report.exit_code, 2) << report.err << report.out;
    EXPECT_EQ(report.out, "");
    EXPECT_EQ(LineCount(report.err), 1) << report.err;
    EXPECT_THAT(report.err, HasSubstr("log.csv: column "));
    EXPECT_THAT(report.err, HasSubstr(expected));
  }
}

// Nothing bounded what the report read: each file has a cap above what a run writes, checked
// before it is read, and the log's rows and columns are bounded too.
TEST_F(ReportTest, RefusesFilesLargerThanAnyRunWritesBeforeReadingThem) {
  ASSERT_TRUE(plain_exit_ == 0 || plain_exit_ == 1);
  const std::string plain = *folder_ / "plain";
  struct Case {
    const char* file;
    std::uintmax_t sparse_bytes;  // 0: `content` as written
    std::string content;
    std::string expected;
  };
  std::string wide;
  for (int column = 0; column < 4097; ++column) wide += "c" + std::to_string(column) + ",";
  wide.back() = '\n';
  std::string long_log = "time_s\n";
  for (int row = 0; row < 1000002; ++row) long_log += "0\n";
  const std::vector<Case> cases = {
      {"log.csv", (std::uintmax_t{4} << 30) + 1, "",
       "log.csv: is larger than 4096 MiB, more than any run writes"},
      {"summary.json", (std::uintmax_t{1} << 20) + 1, "",
       "summary.json: is larger than 1 MiB, more than any run writes"},
      {"log.csv", 0, wide, "log.csv: header: has 4097 columns, more than 4096"},
      {"log.csv", 0, long_log,
       "log.csv: line 1000003: more than 1000001 rows, more than stop.max_iterations allows"},
  };
  for (const Case& c : cases) {
    const TemporaryFolder broken("report_test_caps");
    const std::string run = BrokenCopy(broken, plain, c.file, c.content);
    if (c.sparse_bytes > 0) fs::resize_file(broken / c.file, c.sparse_bytes);  // nothing written
    const CommandOutput report = Report(run);
    EXPECT_EQ(report.exit_code, 2) << report.err << report.out;
    EXPECT_EQ(report.out, "");
    EXPECT_EQ(LineCount(report.err), 1) << report.err;
    EXPECT_THAT(report.err, HasSubstr(c.expected));
  }
}

TEST_F(ReportTest, RejectsASummaryFieldOfTheWrongTypeByName) {
  ASSERT_TRUE(plain_exit_ == 0 || plain_exit_ == 1);
  const std::string plain = *folder_ / "plain";
  const nlohmann::json summary = nlohmann::json::parse(ReadFileText(plain + "/summary.json"));
  const std::vector<std::pair<std::string, nlohmann::json>> cases = {
      {"final_error", 5},
      {"iterations", "ten"},
      {"timing_ms", nlohmann::json::array({1, 2})},
      {"passed", "yes"},
  };
  for (const auto& [field, value] : cases) {
    nlohmann::json changed = summary;
    changed[field] = value;
    const TemporaryFolder broken("report_test_types");
    const CommandOutput report = Report(BrokenCopy(broken, plain, "summary.json", changed.dump()));
    EXPECT_EQ(report.exit_code, 2) << field << ": " << report.err << report.out;
    EXPECT_EQ(LineCount(report.err), 1) << field << ": " << report.err;
    EXPECT_THAT(report.err, HasSubstr("summary.json: " + field + ": expected")) << field;
    EXPECT_THAT(report.err, ::testing::Not(HasSubstr("json.exception"))) << field;
  }
  nlohmann::json nested = summary;
  nested["final_error"]["translation_mm"] = {1, "two", 3};
  const TemporaryFolder broken("report_test_nested");
  const CommandOutput report = Report(BrokenCopy(broken, plain, "summary.json", nested.dump()));
  EXPECT_EQ(report.exit_code, 2);
  EXPECT_THAT(
      report.err,
      HasSubstr("summary.json: final_error.translation_mm[1]: expected a number, got string"));
}

}  // namespace
}  // namespace pvsim::cli
