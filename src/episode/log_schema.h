// The columns of an episode's log.csv: one table of names, units and meanings from which the
// header, the writing of each row, `pvsim report` and tools/plot_run.py's checks all read.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "core/types.h"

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

/// What one logged row holds, gathered by the loop before the row is written; sizes are the arm's
/// joint count and the scene's light value count (LogSchema's).
struct LogRowValues {
  int iteration = 0;
  double time_s = 0.0;
  double frame_time_s = 0.0;  // capture time of the frame the features came from
  double error_norm = 0.0;  // ‖e‖
  double error_rms = 0.0;   // ‖e‖/√N
  double lambda = 0.0;      // 1/s, the law's last gain
  double mu = 0.0;          // the law's last LM damping
  double blur_sigma_px = 0.0;
  Vector6d twist = Vector6d::Zero();  // v_c: m/s, rad/s, camera frame
  const double* q = nullptr;          // rad (or m), arm_dof values
  const double* qdot_cmd = nullptr;   // rad/s, arm_dof values; null: none commanded (zeros)
  const double* qdot = nullptr;       // rad/s, arm_dof values
  Eigen::Vector3d translation_mm = Eigen::Vector3d::Zero();  // c*Tc translation
  double translation_norm_mm = 0.0;
  Eigen::Vector3d rotation_deg = Eigen::Vector3d::Zero();  // c*Tc θu
  double rotation_norm_deg = 0.0;
  double coverage = 0.0;
  double manipulability = 0.0;
  double velocity_scale = 0.0;
  double following_error = 0.0;
  const double* light_values = nullptr;  // light value count values
};

/// One entry of the column table.
struct LogColumnInfo {
  LogColumn column;
  const char* name;  // the header name; per joint a prefix ("q_" → q_1 …), per light value a
                     // prefix before the value's name ("light." → light.sun.diffuse_r …)
  LogRepeat repeat;
  const char* unit;                                     // "" when unitless
  const char* meaning;                                  // one phrase
  double (*value)(const LogRowValues& row, int index);  // index: joint or light value, else 0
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
  /// Writes `values` into `row` (names().size() doubles); allocates nothing.
  void Fill(const LogRowValues& values, double* row) const;

 private:
  int Count(LogRepeat repeat) const;

  int arm_dof_;
  std::vector<std::string> light_value_names_;
  bool frames_delayed_;
  std::vector<std::string> names_;
  std::array<int, static_cast<std::size_t>(LogColumn::kCount)> offsets_{};
};

}  // namespace pvsim::episode
