// The log's column table: the header follows it, every named column holds the value its name says
// (so two swapped columns fail), and the columns tools/plot_run.py reads are columns of the table.
#include "episode/log_schema.h"

#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace pvsim::episode {
namespace {

constexpr int kArmDof = 7;

// A schema for a 7-joint arm and two light values, and one row with a distinct value in every
// field.
struct FilledRow {
  FilledRow() : schema(kArmDof, {"key.diffuse.r", "occluder.pos.z"}), row(schema.names().size()) {
    record.servo.iteration = 3;
    record.time_s = 0.12;
    record.servo.error_norm = 4.0;  // cost ½‖e‖² = 8
    record.servo.error_rms = 0.5;
    record.lambda = 15.0;
    record.mu = 0.01;
    record.blur_sigma_px = 24.0;
    record.twist << 0.1, 0.2, 0.3, 0.4, 0.5, 0.6;
    for (int i = 0; i < kArmDof; ++i) {
      q[i] = 1.0 + i;
      qdot_cmd[i] = 10.0 + i;
      qdot[i] = 20.0 + i;
    }
    arrays.q = q;
    arrays.qdot_cmd = qdot_cmd;
    arrays.qdot = qdot;
    record.pose_error.translation_mm << 31.0, 32.0, 33.0;
    record.pose_error.translation_norm_mm = 34.0;
    record.pose_error.rotation_deg << 41.0, 42.0, 43.0;
    record.pose_error.rotation_norm_deg = 44.0;
    record.servo.coverage = 0.75;
    record.manipulability = 0.09;
    record.velocity_scale = 0.8;
    record.following_error = 0.003;
    arrays.light_values = lights;
    schema.Fill(record, arrays, row.data());
  }

  double at(const std::string& name) const {
    const std::vector<std::string>& names = schema.names();
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (names[i] == name) return row[i];
    }
    ADD_FAILURE() << "no column " << name;
    return 0.0;
  }

  LogSchema schema;
  IterationRecord record;
  LogRowArrays arrays;
  double q[kArmDof], qdot_cmd[kArmDof], qdot[kArmDof];
  double lights[2] = {0.7, 1.25};
  std::vector<double> row;
};

TEST(LogSchemaTest, HeaderIsTheTableInOrder) {
  const LogSchema schema(6, {"key.diffuse.r"});
  const std::vector<std::string> expected = {"iteration",
                                             "time_s",
                                             "error_norm",
                                             "error_rms",
                                             "cost",
                                             "lambda",
                                             "mu",
                                             "blur_sigma_px",
                                             "v_x",
                                             "v_y",
                                             "v_z",
                                             "w_x",
                                             "w_y",
                                             "w_z",
                                             "q_1",
                                             "q_2",
                                             "q_3",
                                             "q_4",
                                             "q_5",
                                             "q_6",
                                             "qdot_cmd_1",
                                             "qdot_cmd_2",
                                             "qdot_cmd_3",
                                             "qdot_cmd_4",
                                             "qdot_cmd_5",
                                             "qdot_cmd_6",
                                             "qdot_1",
                                             "qdot_2",
                                             "qdot_3",
                                             "qdot_4",
                                             "qdot_5",
                                             "qdot_6",
                                             "t_x_mm",
                                             "t_y_mm",
                                             "t_z_mm",
                                             "t_norm_mm",
                                             "r_x_deg",
                                             "r_y_deg",
                                             "r_z_deg",
                                             "r_norm_deg",
                                             "coverage",
                                             "manipulability",
                                             "velocity_scale",
                                             "following_error",
                                             "light.key.diffuse.r"};
  EXPECT_EQ(schema.names(), expected);
  EXPECT_EQ(schema.offset(LogColumn::kJointPosition), 14);
  EXPECT_EQ(schema.offset(LogColumn::kTx), 14 + 3 * 6);
  EXPECT_EQ(schema.offset(LogColumn::kLightValue), 44);
}

TEST(LogSchemaTest, EveryNamedColumnHoldsItsValue) {
  const FilledRow filled;
  const std::map<std::string, double> expected = {{"iteration", 3.0},
                                                  {"time_s", 0.12},
                                                  {"error_norm", 4.0},
                                                  {"error_rms", 0.5},
                                                  {"cost", 8.0},
                                                  {"lambda", 15.0},
                                                  {"mu", 0.01},
                                                  {"blur_sigma_px", 24.0},
                                                  {"v_x", 0.1},
                                                  {"v_y", 0.2},
                                                  {"v_z", 0.3},
                                                  {"w_x", 0.4},
                                                  {"w_y", 0.5},
                                                  {"w_z", 0.6},
                                                  {"t_x_mm", 31.0},
                                                  {"t_y_mm", 32.0},
                                                  {"t_z_mm", 33.0},
                                                  {"t_norm_mm", 34.0},
                                                  {"r_x_deg", 41.0},
                                                  {"r_y_deg", 42.0},
                                                  {"r_z_deg", 43.0},
                                                  {"r_norm_deg", 44.0},
                                                  {"coverage", 0.75},
                                                  {"manipulability", 0.09},
                                                  {"velocity_scale", 0.8},
                                                  {"following_error", 0.003},
                                                  {"light.key.diffuse.r", 0.7},
                                                  {"light.occluder.pos.z", 1.25}};
  for (const auto& [name, value] : expected) EXPECT_EQ(filled.at(name), value) << name;
  for (int i = 0; i < kArmDof; ++i) {
    const std::string joint = std::to_string(i + 1);
    EXPECT_EQ(filled.at("q_" + joint), 1.0 + i);
    EXPECT_EQ(filled.at("qdot_cmd_" + joint), 10.0 + i);
    EXPECT_EQ(filled.at("qdot_" + joint), 20.0 + i);
  }
  // Every column was checked: the map, three per joint.
  EXPECT_EQ(filled.schema.names().size(), expected.size() + 3 * kArmDof);
}

TEST(LogSchemaTest, ADelayedCameraAddsTheFramesCaptureTimeAfterTheTime) {
  const LogSchema plain(6, {});
  const LogSchema delayed(6, {}, true);
  std::vector<std::string> expected = plain.names();
  expected.insert(expected.begin() + 2, "frame_time_s");
  EXPECT_EQ(delayed.names(), expected);
  EXPECT_EQ(delayed.offset(LogColumn::kFrameTime), 2);
  EXPECT_EQ(delayed.offset(LogColumn::kErrorNorm), 3);
  IterationRecord record;
  LogRowArrays arrays;
  double zeros[6] = {};
  arrays.q = zeros;
  arrays.qdot = zeros;
  record.time_s = 0.2;
  record.frame_time_s = 0.12;
  std::vector<double> row(delayed.names().size());
  delayed.Fill(record, arrays, row.data());
  EXPECT_EQ(row[1], 0.2);
  EXPECT_EQ(row[2], 0.12);
}

TEST(LogSchemaTest, NoCommandedVelocitiesLogZeros) {
  FilledRow filled;
  filled.arrays.qdot_cmd = nullptr;
  filled.schema.Fill(filled.record, filled.arrays, filled.row.data());
  for (int i = 1; i <= kArmDof; ++i) EXPECT_EQ(filled.at("qdot_cmd_" + std::to_string(i)), 0.0);
  EXPECT_EQ(filled.at("qdot_1"), 20.0);
}

TEST(LogSchemaTest, NamesOfSingleColumnsAreTheirHeaderNames) {
  EXPECT_STREQ(LogColumnName(LogColumn::kTime), "time_s");
  EXPECT_STREQ(LogColumnName(LogColumn::kManipulability), "manipulability");
  for (std::size_t i = 0; i < kLogColumns.size(); ++i) {
    EXPECT_EQ(static_cast<std::size_t>(kLogColumns[i].column), i) << kLogColumns[i].name;
    EXPECT_NE(std::string(kLogColumns[i].meaning), "") << kLogColumns[i].name;
  }
}

// tools/plot_run.py reads log.csv by header name; every name it reads must be one the table writes.
TEST(LogSchemaTest, PlotRunReadsOnlyColumnsOfTheTable) {
  std::ifstream in(std::string(PVSIM_SOURCE_DIR) + "/tools/plot_run.py");
  ASSERT_TRUE(in);
  std::stringstream text;
  text << in.rdbuf();
  const std::string script = text.str();
  const LogSchema schema(6, {});
  const std::set<std::string> columns(schema.names().begin(), schema.names().end());
  int checked = 0;
  for (const char* list : {"LOG_COLUMNS", "LOG_COLUMNS_OPTIONAL"}) {
    std::smatch match;
    ASSERT_TRUE(std::regex_search(script, match,
                                  std::regex(std::string("\\n") + list + " = \\(([^)]*)\\)")))
        << list;
    const std::string body = match[1];
    const std::regex quoted("\"([^\"]+)\"");
    for (auto it = std::sregex_iterator(body.begin(), body.end(), quoted);
         it != std::sregex_iterator(); ++it) {
      EXPECT_EQ(columns.count((*it)[1]), 1u) << list << ": " << (*it)[1];
      ++checked;
    }
  }
  EXPECT_EQ(checked, 16);
}

}  // namespace
}  // namespace pvsim::episode
