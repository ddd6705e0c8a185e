// The columns of an episode's log.csv: one table of names, units and meanings from which the
// header, the writing of each row, `pvsim report` and tools/plot_run.py's checks all read.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "core/types.h"
#include "episode/iteration_record.h"

namespace pvsim::episode {

/// Every column (or group of columns) of the log, in log order.
enum class LogColumn {
  kIteration,
  kTime,
  kFrameTime,  // only when the camera delays frames
  kErrorNorm,
  kErrorRms,
  kCost,
  kLambda,
  kMu,
  kBlurSigma,
  kVx,
  kVy,
  kVz,
  kWx,
  kWy,
  kWz,
  kJointPosition,           // one column per joint
  kCommandedJointVelocity,  // one column per joint
  kJointVelocity,           // one column per joint
  kTx,
  kTy,
  kTz,
  kTranslationNorm,
  kRx,
  kRy,
  kRz,
  kRotationNorm,
  kCoverage,
  kManipulability,
  kVelocityScale,
  kFollowingError,
  kLightValue,  // one column per scalar light value
  kCount,
};

/// How many log columns one table entry stands for.
enum class LogRepeat { kOnce, kPerJoint, kPerLightValue, kWhenFramesDelayed };

/// The per-joint and per-light values of one log row, read in place from the episode's state
/// (sizes: the schema's arm_dof and light_value_count).
struct LogRowArrays {
  const double* q = nullptr;             // rad (or m)
  const double* qdot_cmd = nullptr;      // rad/s; null: none commanded (zeros)
  const double* qdot = nullptr;          // rad/s
  const double* light_values = nullptr;  // the scalar light values in force
};

/// One entry of the column table.
struct LogColumnInfo {
  LogColumn column;
  const char* name;  // the header name; per joint a prefix ("q_" → q_1 …), per light value a
                     // prefix before the value's name ("light." → light.sun.diffuse_r …)
  LogRepeat repeat;
  const char* unit;                                     // "" when unitless
  const char* meaning;                                  // one phrase
  // index: joint or light value, else 0
  double (*value)(const IterationRecord& record, const LogRowArrays& arrays, int index);
};

/// The column table, in log order.
extern const std::array<LogColumnInfo, static_cast<std::size_t>(LogColumn::kCount)> kLogColumns;

/// The table entry of `column`.
const LogColumnInfo& Info(LogColumn column);

/// The header name of a column that is logged once (not per joint or light value).
const char* LogColumnName(LogColumn column);

/// The log's columns for one arm and one scene's lights: the header and where each entry's
/// columns start.
class LogSchema {
 public:
  /// @param light_value_names the scene's scalar light values (world::LightValueNames).
  /// @param frames_delayed whether the log has the LogRepeat::kWhenFramesDelayed columns (a camera
  /// with latency or a frame period longer than the control period).
  LogSchema(int arm_dof, std::vector<std::string> light_value_names, bool frames_delayed = false);

  int arm_dof() const { return arm_dof_; }
  int light_value_count() const { return static_cast<int>(light_value_names_.size()); }
  /// The header names, in log order.
  const std::vector<std::string>& names() const { return names_; }
  /// The first column of an entry (its only one for LogRepeat::kOnce).
  int offset(LogColumn column) const { return offsets_[static_cast<std::size_t>(column)]; }
  /// Writes `record` and `arrays` into `row` (names().size() doubles); allocates nothing.
  void Fill(const IterationRecord& record, const LogRowArrays& arrays, double* row) const;

 private:
  int Count(LogRepeat repeat) const;

  int arm_dof_;
  std::vector<std::string> light_value_names_;
  bool frames_delayed_;
  std::vector<std::string> names_;
  std::array<int, static_cast<std::size_t>(LogColumn::kCount)> offsets_{};
};

}  // namespace pvsim::episode
