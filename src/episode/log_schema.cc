// The log's column table and the layout of one arm's and one scene's columns.
#include "episode/log_schema.h"

#include <algorithm>
#include <iterator>

#include "core/errors.h"

namespace pvsim::episode {

namespace {
using Record = const IterationRecord&;
using Arrays = const LogRowArrays&;
}  // namespace

// Each entry's getter reads the field its name says; tests/episode/log_schema_test.cc fills every
// field with a distinct value and checks each column by name, so a swapped getter fails it.
const std::array<LogColumnInfo, static_cast<std::size_t>(LogColumn::kCount)> kLogColumns = {{
    {LogColumn::kIteration, "iteration", LogRepeat::kOnce, "", "control iteration k, from 0",
     [](Record r, Arrays, int) { return static_cast<double>(r.servo.iteration); }},
    {LogColumn::kTime, "time_s", LogRepeat::kOnce, "s", "episode time k·T",
     [](Record r, Arrays, int) { return r.time_s; }},
    {LogColumn::kFrameTime, "frame_time_s", LogRepeat::kWhenFramesDelayed, "s",
     "capture time of the frame the features came from (camera latency, frame period)",
     [](Record r, Arrays, int) { return r.frame_time_s; }},
    {LogColumn::kErrorNorm, "error_norm", LogRepeat::kOnce, "", "‖e‖ of the features in force",
     [](Record r, Arrays, int) { return r.servo.error_norm; }},
    {LogColumn::kErrorRms, "error_rms", LogRepeat::kOnce, "gray levels", "‖e‖/√N",
     [](Record r, Arrays, int) { return r.servo.error_rms; }},
    {LogColumn::kCost, "cost", LogRepeat::kOnce, "", "½‖e‖²",
     [](Record r, Arrays, int) { return 0.5 * r.servo.error_norm * r.servo.error_norm; }},
    {LogColumn::kLambda, "lambda", LogRepeat::kOnce, "1/s", "the law's gain λ",
     [](Record r, Arrays, int) { return r.lambda; }},
    {LogColumn::kMu, "mu", LogRepeat::kOnce, "", "the law's Levenberg–Marquardt damping μ",
     [](Record r, Arrays, int) { return r.mu; }},
    {LogColumn::kBlurSigma, "blur_sigma_px", LogRepeat::kOnce, "px",
     "the scale-space stage's blur σ (0: sharp)",
     [](Record r, Arrays, int) { return r.blur_sigma_px; }},
    {LogColumn::kVx, "v_x", LogRepeat::kOnce, "m/s", "camera twist, camera frame",
     [](Record r, Arrays, int) { return r.twist[0]; }},
    {LogColumn::kVy, "v_y", LogRepeat::kOnce, "m/s", "camera twist, camera frame",
     [](Record r, Arrays, int) { return r.twist[1]; }},
    {LogColumn::kVz, "v_z", LogRepeat::kOnce, "m/s", "camera twist, camera frame",
     [](Record r, Arrays, int) { return r.twist[2]; }},
    {LogColumn::kWx, "w_x", LogRepeat::kOnce, "rad/s", "camera twist, camera frame",
     [](Record r, Arrays, int) { return r.twist[3]; }},
    {LogColumn::kWy, "w_y", LogRepeat::kOnce, "rad/s", "camera twist, camera frame",
     [](Record r, Arrays, int) { return r.twist[4]; }},
    {LogColumn::kWz, "w_z", LogRepeat::kOnce, "rad/s", "camera twist, camera frame",
     [](Record r, Arrays, int) { return r.twist[5]; }},
    {LogColumn::kJointPosition, "q_", LogRepeat::kPerJoint, "rad", "joint position",
     [](Record, Arrays a, int i) { return a.q[i]; }},
    {LogColumn::kCommandedJointVelocity, "qdot_cmd_", LogRepeat::kPerJoint, "rad/s",
     "commanded joint velocity (0 on the final row)",
     [](Record, Arrays a, int i) { return a.qdot_cmd ? a.qdot_cmd[i] : 0.0; }},
    {LogColumn::kJointVelocity, "qdot_", LogRepeat::kPerJoint, "rad/s", "joint velocity",
     [](Record, Arrays a, int i) { return a.qdot[i]; }},
    {LogColumn::kTx, "t_x_mm", LogRepeat::kOnce, "mm", "pose error c*Tc, translation",
     [](Record r, Arrays, int) { return r.pose_error.translation_mm[0]; }},
    {LogColumn::kTy, "t_y_mm", LogRepeat::kOnce, "mm", "pose error c*Tc, translation",
     [](Record r, Arrays, int) { return r.pose_error.translation_mm[1]; }},
    {LogColumn::kTz, "t_z_mm", LogRepeat::kOnce, "mm", "pose error c*Tc, translation",
     [](Record r, Arrays, int) { return r.pose_error.translation_mm[2]; }},
    {LogColumn::kTranslationNorm, "t_norm_mm", LogRepeat::kOnce, "mm", "‖translation error‖",
     [](Record r, Arrays, int) { return r.pose_error.translation_norm_mm; }},
    {LogColumn::kRx, "r_x_deg", LogRepeat::kOnce, "deg", "pose error c*Tc, θu rotation",
     [](Record r, Arrays, int) { return r.pose_error.rotation_deg[0]; }},
    {LogColumn::kRy, "r_y_deg", LogRepeat::kOnce, "deg", "pose error c*Tc, θu rotation",
     [](Record r, Arrays, int) { return r.pose_error.rotation_deg[1]; }},
    {LogColumn::kRz, "r_z_deg", LogRepeat::kOnce, "deg", "pose error c*Tc, θu rotation",
     [](Record r, Arrays, int) { return r.pose_error.rotation_deg[2]; }},
    {LogColumn::kRotationNorm, "r_norm_deg", LogRepeat::kOnce, "deg", "‖θu error‖",
     [](Record r, Arrays, int) { return r.pose_error.rotation_norm_deg; }},
    {LogColumn::kCoverage, "coverage", LogRepeat::kOnce, "", "fraction of the image on the target",
     [](Record r, Arrays, int) { return r.servo.coverage; }},
    {LogColumn::kManipulability, "manipulability", LogRepeat::kOnce, "", "√det(JJᵀ) of the arm",
     [](Record r, Arrays, int) { return r.manipulability; }},
    {LogColumn::kVelocityScale, "velocity_scale", LogRepeat::kOnce, "",
     "smallest joint-velocity scale factor of the last period (1: unsaturated)",
     [](Record r, Arrays, int) { return r.velocity_scale; }},
    {LogColumn::kFollowingError, "following_error", LogRepeat::kOnce, "rad",
     "largest |q_ref − q| of the last period (dynamic mode)",
     [](Record r, Arrays, int) { return r.following_error; }},
    {LogColumn::kLightValue, "light.", LogRepeat::kPerLightValue, "",
     "a scalar light value in force (colour channel, position, …)",
     [](Record, Arrays a, int i) { return a.light_values[i]; }},
}};

namespace {

constexpr bool TableInEnumOrder() {
  for (std::size_t i = 0; i < kLogColumns.size(); ++i) {
    if (static_cast<std::size_t>(kLogColumns[i].column) != i) return false;
  }
  return true;
}

}  // namespace

const LogColumnInfo& Info(LogColumn column) {
  return kLogColumns[static_cast<std::size_t>(column)];
}

const char* LogColumnName(LogColumn column) {
  const LogColumnInfo& info = Info(column);
  PVSIM_THROW_UNLESS(info.repeat == LogRepeat::kOnce, "a repeated column has no one name",
                     info.name);
  return info.name;
}

LogSchema::LogSchema(int arm_dof, std::vector<std::string> light_value_names, bool frames_delayed)
    : arm_dof_(arm_dof),
      light_value_names_(std::move(light_value_names)),
      frames_delayed_(frames_delayed) {
  PVSIM_THROW_UNLESS(TableInEnumOrder(), kLogColumns.size());
  for (const LogColumnInfo& info : kLogColumns) {
    offsets_[static_cast<std::size_t>(info.column)] = static_cast<int>(names_.size());
    switch (info.repeat) {
      case LogRepeat::kOnce:
        names_.emplace_back(info.name);
        break;
      case LogRepeat::kWhenFramesDelayed:
        if (frames_delayed_) names_.emplace_back(info.name);
        break;
      case LogRepeat::kPerJoint:
        for (int i = 1; i <= arm_dof_; ++i) names_.push_back(info.name + std::to_string(i));
        break;
      case LogRepeat::kPerLightValue:
        std::transform(light_value_names_.begin(), light_value_names_.end(),
                       std::back_inserter(names_),
                       [&info](const std::string& name) { return info.name + name; });
        break;
    }
  }
}

int LogSchema::Count(LogRepeat repeat) const {
  switch (repeat) {
    case LogRepeat::kPerJoint:
      return arm_dof_;
    case LogRepeat::kPerLightValue:
      return light_value_count();
    case LogRepeat::kWhenFramesDelayed:
      return frames_delayed_ ? 1 : 0;
    case LogRepeat::kOnce:
      break;
  }
  return 1;
}

void LogSchema::Fill(const IterationRecord& record, const LogRowArrays& arrays, double* row) const {
  for (const LogColumnInfo& info : kLogColumns) {
    double* out = row + offset(info.column);
    const int count = Count(info.repeat);
    for (int i = 0; i < count; ++i) out[i] = info.value(record, arrays, i);
  }
}

}  // namespace pvsim::episode
