// tools/make_results.py on the committed convergence sweeps: every rate it prints in
// docs/RESULTS.md's comparison tables is recounted here from the sweeps' own trials.csv, and its
// figure is a real PNG.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "cli/command_runner.h"
#include "cli/png_check.h"

namespace pvsim::cli {
namespace {

namespace fs = std::filesystem;
using testing::ExpectValidPng;
using testing::ReadFileText;
using testing::RunCommand;
using testing::TemporaryFolder;

const char* const kSweepsFolder = "docs/sweeps";

// Splits one CSV line; fields may be double-quoted and hold commas.
std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> fields(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (c == '"') {
      if (quoted && i + 1 < line.size() && line[i + 1] == '"') {
        fields.back() += '"';
        ++i;
      } else {
        quoted = !quoted;
      }
    } else if (c == ',' && !quoted) {
      fields.emplace_back();
    } else {
      fields.back() += c;
    }
  }
  return fields;
}

// Splits a markdown table row "| a | b |" into its trimmed cells.
std::vector<std::string> SplitTableRow(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream stream(line.substr(1));
  std::string cell;
  while (std::getline(stream, cell, '|')) {
    const auto first = cell.find_first_not_of(' ');
    const auto last = cell.find_last_not_of(' ');
    cells.push_back(first == std::string::npos ? "" : cell.substr(first, last - first + 1));
  }
  return cells;
}

struct Tally {
  int ran = 0;
  int passed = 0;
};

// {(controller, level or "all"): tally} counted from a sweep's trials.csv.
std::map<std::pair<std::string, std::string>, Tally> CountTrials(const fs::path& trials_csv) {
  std::stringstream text(ReadFileText(trials_csv));
  std::string line;
  std::getline(text, line);
  const std::vector<std::string> header = SplitCsvLine(line);
  std::map<std::string, std::size_t> column;
  for (std::size_t i = 0; i < header.size(); ++i) column[header[i]] = i;
  std::map<std::pair<std::string, std::string>, Tally> tallies;
  while (std::getline(text, line)) {
    const std::vector<std::string> fields = SplitCsvLine(line);
    if (fields.size() != header.size() || fields[column.at("outcome")] == "unreachable") continue;
    const std::string& controller = fields[column.at("controller")];
    const bool passed = fields[column.at("passed")] == "1";
    for (const std::string& level : {fields[column.at("level")], std::string("all")}) {
      Tally& tally = tallies[{controller, level}];
      ++tally.ran;
      tally.passed += passed ? 1 : 0;
    }
  }
  return tallies;
}

std::string RatePercent(const Tally& tally) {
  char text[16];
  std::snprintf(text, sizeof text, "%.0f",
                100.0 * static_cast<double>(tally.passed) / static_cast<double>(tally.ran));
  return text;
}

TEST(MakeResultsTest, ConvergenceTablesRecountEveryRateFromTheTrials) {
  const std::map<std::string, std::string> controllers = {
      {"PVS", "pvs"}, {"LWT-PVS (thesis)", "lwt-thesis"}, {"LWT-PVS (default)", "lwt"}};
  ASSERT_TRUE(fs::is_directory(kSweepsFolder));
  TemporaryFolder folder("make_results_test");
  const fs::path out = folder.path() / "RESULTS.md";
  const auto result =
      RunCommand("tools/make_results.py --no-run --runs " + (folder.path() / "runs").string() +
                 " --sweeps " + kSweepsFolder + " --out " + out.string());
  ASSERT_EQ(result.exit_code, 0) << result.err;
  const std::string markdown = ReadFileText(out);

  // One table per sweep, under a heading that names its folder as (`NAME`: ...).
  std::stringstream lines(markdown);
  std::string line;
  std::string sweep;
  std::vector<std::string> header;
  std::map<std::pair<std::string, std::string>, Tally> tallies;
  int checked = 0;
  int sweeps = 0;
  while (std::getline(lines, line)) {
    if (line.rfind("### ", 0) == 0) {
      const std::size_t open = line.find("(`");
      const std::size_t close = line.find("`:", open);
      ASSERT_NE(close, std::string::npos) << line;
      sweep = line.substr(open + 2, close - open - 2);
      tallies = CountTrials(fs::path(kSweepsFolder) / sweep / "trials.csv");
      header.clear();
      ++sweeps;
    } else if (!sweep.empty() && line.rfind("| level | start offset | n |", 0) == 0) {
      header = SplitTableRow(line);
    } else if (line.rfind("|---", 0) == 0) {
      continue;
    } else if (!header.empty() && line.rfind("| ", 0) == 0) {
      const std::vector<std::string> row = SplitTableRow(line);
      ASSERT_EQ(row.size(), header.size());
      for (std::size_t index = 3; index < header.size(); ++index) {
        SCOPED_TRACE(sweep + " " + header[index] + " level " + row[0]);
        ASSERT_EQ(controllers.count(header[index]), 1u) << "unknown column " << header[index];
        const Tally& tally = tallies.at({controllers.at(header[index]), row[0]});
        EXPECT_EQ(row[2], std::to_string(tally.ran));
        EXPECT_EQ(row[index].substr(0, row[index].find(' ')), RatePercent(tally));
        ++checked;
      }
    } else if (!header.empty()) {
      header.clear();
      sweep.clear();
    }
  }
  EXPECT_GE(sweeps, 1) << markdown;
  EXPECT_GE(checked, 3 * 6);  // at least one sweep, five levels and "all", three controllers

  ExpectValidPng(folder.path() / "sweeps" / "convergence.png");
}

// The texture benchmark's tables (tools/texture_results.py): every rate and n recounted from the
// trials.csv of the sweep folder its row and column name.
TEST(MakeResultsTest, TextureTablesRecountEveryRateFromTheTrials) {
  const fs::path benchmark = "docs/texture-benchmark";
  if (!fs::is_directory(benchmark)) GTEST_SKIP() << "no texture benchmark committed";
  const std::map<std::string, std::string> controllers = {
      {"PVS", "pvs"}, {"PVS, default pipeline", "pvs-scale-space"},
      {"LWT-PVS (default)", "lwt"}, {"LWT-PVS, stages only", "lwt-stages"},
      {"LWT-PVS, stages, ViSP's gains", "lwt-visp"},
      {"LWT-PVS, stages, normalised coarse stages", "lwt-normalized"},
      {"LWT-PVS, stages, estimated depth", "lwt-estimated-depth"},
      {"LWT-PVS, stages, rendered depth", "lwt-rendered-depth"}};
  const std::map<std::string, std::string> groups = {
      {"**camera, nominal light**", "camera-nominal"}, {"**camera, varying light**", "camera-varying"},
      {"**dynamic arm, nominal light**", "dynamic-nominal"},
      {"**dynamic arm, varying light**", "dynamic-varying"}};
  TemporaryFolder folder("make_results_textures_test");
  const fs::path out = folder.path() / "RESULTS.md";
  const auto result = RunCommand("tools/make_results.py --no-run --runs " +
                                 (folder.path() / "runs").string() + " --textures " +
                                 benchmark.string() + " --out " + out.string());
  ASSERT_EQ(result.exit_code, 0) << result.err;
  std::stringstream lines(ReadFileText(out));
  std::string line;
  std::string group;
  std::vector<std::string> header;
  int checked = 0;
  while (std::getline(lines, line)) {
    if (groups.count(line) == 1) {
      group = groups.at(line);
      header.clear();
    } else if (!group.empty() && line.rfind("| texture |", 0) == 0) {
      header = SplitTableRow(line);
    } else if (!header.empty() && line.rfind("| ", 0) == 0 && line.rfind("| pooled", 0) != 0) {
      const std::vector<std::string> row = SplitTableRow(line);
      ASSERT_EQ(row.size(), header.size());
      for (std::size_t index = 2; index + 1 < header.size(); index += 3) {
        const std::string title = header[index].substr(0, header[index].size() - 3);
        ASSERT_EQ(controllers.count(title), 1u) << "unknown column " << header[index];
        if (row[index] == "—") continue;
        const auto tallies = CountTrials(benchmark / (group + "-" + row[0]) /
                                         controllers.at(title) / "trials.csv");
        for (int level = 0; level < 2; ++level) {
          SCOPED_TRACE(group + " " + row[0] + " " + header[index + level]);
          const Tally& tally = tallies.at({controllers.at(title), std::to_string(level)});
          const std::string cell = row[index + level];
          EXPECT_EQ(cell.substr(0, cell.find(' ')), RatePercent(tally));
          ++checked;
        }
      }
    } else if (line.rfind("|---", 0) != 0 && !header.empty()) {
      header.clear();
      group.clear();
    }
  }
  EXPECT_GE(checked, 10 * 2);  // ten textures or more, two levels, one controller at least
  ExpectValidPng(folder.path() / "sweeps" / "textures.png");
}

// {trial: {column: value}} of a sweep's trials.csv.
std::map<std::string, std::map<std::string, std::string>> TrialRows(const fs::path& trials_csv) {
  std::stringstream text(ReadFileText(trials_csv));
  std::string line;
  std::getline(text, line);
  const std::vector<std::string> header = SplitCsvLine(line);
  std::map<std::string, std::map<std::string, std::string>> rows;
  while (std::getline(text, line)) {
    const std::vector<std::string> fields = SplitCsvLine(line);
    if (fields.size() != header.size()) continue;
    std::map<std::string, std::string> row;
    for (std::size_t i = 0; i < header.size(); ++i) row[header[i]] = fields[i];
    rows[row.at("trial")] = row;
  }
  return rows;
}

// The dynamic groups' tables against camera mode: each count recounted from the dynamic and camera
// sweeps' trials.csv (outcome, passed, start_branch).
TEST(MakeResultsTest, SameStartTablesRecountTheDynamicAndCameraTrials) {
  const fs::path benchmark = "docs/texture-benchmark";
  if (!fs::is_directory(benchmark)) GTEST_SKIP() << "no texture benchmark committed";
  TemporaryFolder folder("make_results_branch_test");
  const fs::path out = folder.path() / "RESULTS.md";
  const auto result =
      RunCommand("tools/make_results.py --no-run --runs " + (folder.path() / "runs").string() +
                 " --textures " + benchmark.string() + " --out " + out.string());
  ASSERT_EQ(result.exit_code, 0) << result.err;
  std::stringstream lines(ReadFileText(out));
  std::string line;
  std::string light;
  int checked = 0;
  while (std::getline(lines, line)) {
    if (!line.empty() && line[0] != '|') light.clear();  // a table's title or the text after it
    for (const char* name : {"nominal", "varying"}) {
      if (line.rfind(std::string("*dynamic arm, ") + name + " light, against camera mode", 0) == 0)
        light = name;
    }
    if (light.empty() || line.rfind("| ", 0) != 0 || line.rfind("| texture |", 0) == 0) continue;
    const std::vector<std::string> row = SplitTableRow(line);
    ASSERT_EQ(row.size(), 8u) << line;
    const auto dynamic =
        TrialRows(benchmark / ("dynamic-" + light + "-" + row[0]) / "lwt" / "trials.csv");
    const auto camera =
        TrialRows(benchmark / ("camera-" + light + "-" + row[0]) / "lwt" / "trials.csv");
    std::vector<std::string> refused;
    for (int level = 0; level < 2; ++level) {
      int ran = 0, dynamic_passed = 0, camera_passed = 0;
      for (const auto& [trial, fields] : dynamic) {
        if (fields.at("level") != std::to_string(level)) continue;
        if (camera.at(trial).at("outcome") == "unreachable") continue;
        if (fields.at("outcome") == "unreachable" || fields.at("start_branch") == "other") {
          refused.push_back(trial);
          continue;
        }
        ++ran;
        dynamic_passed += fields.at("passed") == "1" ? 1 : 0;
        camera_passed += camera.at(trial).at("passed") == "1" ? 1 : 0;
      }
      SCOPED_TRACE(light + " " + row[0] + " level " + std::to_string(level));
      EXPECT_EQ(row[1 + 3 * level], std::to_string(ran));
      EXPECT_EQ(row[2 + 3 * level], std::to_string(dynamic_passed));
      EXPECT_EQ(row[3 + 3 * level], std::to_string(camera_passed));
      ++checked;
    }
    std::sort(refused.begin(), refused.end(), [](const std::string& a, const std::string& b) {
      return std::stoi(a) < std::stoi(b);
    });
    std::string listed;
    for (const std::string& trial : refused) listed += (listed.empty() ? "" : ", ") + trial;
    EXPECT_EQ(row[7], listed.empty() ? "—" : listed);
  }
  EXPECT_GE(checked, 2 * 3 * 2);  // two lights, three textures, two levels
}

// The camera benchmark's table (tools/camera_results.py): every n and rate, per level and over the
// levels, recounted from the trials.csv of the sweep folder its row names.
TEST(MakeResultsTest, CameraTableRecountsEveryRateFromTheTrials) {
  const fs::path benchmark = "docs/camera-benchmark";
  if (!fs::is_directory(benchmark)) GTEST_SKIP() << "no camera benchmark committed";
  const std::map<std::string, std::string> controllers = {
      {"LWT-PVS, stages only", "lwt"}, {"PVS", "pvs"},
      {"stages without the noise filter, I* of one exposure", "lwt-unfiltered"},
      {"stages dividing out a gain", "lwt-gain"}, {"stages, robust", "lwt-robust"}};
  TemporaryFolder folder("make_results_camera_test");
  const fs::path out = folder.path() / "RESULTS.md";
  const auto result = RunCommand("tools/make_results.py --no-run --runs " +
                                 (folder.path() / "runs").string() + " --camera " +
                                 benchmark.string() + " --out " + out.string());
  ASSERT_EQ(result.exit_code, 0) << result.err;
  std::stringstream lines(ReadFileText(out));
  std::string line;
  bool in_table = false;
  int checked = 0;
  while (std::getline(lines, line)) {
    if (line.rfind("| effect | controller | n (L2/L3/L4) |", 0) == 0) {
      in_table = true;
    } else if (in_table && line.rfind("| ", 0) == 0) {
      const std::vector<std::string> row = SplitTableRow(line);
      ASSERT_GE(row.size(), 7u) << line;
      ASSERT_EQ(controllers.count(row[1]), 1u) << "unknown controller " << row[1];
      const std::string controller = controllers.at(row[1]);
      const auto tallies = CountTrials(benchmark / row[0] / controller / "trials.csv");
      SCOPED_TRACE(row[0] + " " + row[1]);
      EXPECT_EQ(row[2], std::to_string(tallies.at({controller, "0"}).ran) + "/" +
                            std::to_string(tallies.at({controller, "1"}).ran) + "/" +
                            std::to_string(tallies.at({controller, "2"}).ran));
      const std::vector<std::string> levels = {"0", "1", "2", "all"};
      for (std::size_t index = 0; index < levels.size(); ++index) {
        const std::string& cell = row[3 + index];
        EXPECT_EQ(cell.substr(0, cell.find(' ')), RatePercent(tallies.at({controller, levels[index]})))
            << "level " << levels[index];
        ++checked;
      }
    } else if (in_table && line.rfind("|---", 0) != 0) {
      in_table = false;
    }
  }
  EXPECT_GE(checked, 4 * 2);  // one effect at least, two controllers, three levels and all
  ExpectValidPng(folder.path() / "sweeps" / "camera.png");
}

}  // namespace
}  // namespace pvsim::cli
