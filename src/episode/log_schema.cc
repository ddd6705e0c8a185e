// The log's column table and the layout of one arm's and one scene's columns.
#include "episode/log_schema.h"

#include <algorithm>
#include <iterator>

#include "core/errors.h"

namespace pvsim::episode {

// Each entry's getter reads the field its name says; tests/episode/log_schema_test.cc fills every
// field with a distinct value and checks each column by name, so a swapped getter fails it.
const std::array<LogColumnInfo, static_cast<std::size_t>(LogColumn::kCount)> kLogColumns = {{
    {LogColumn::kIteration, "iteration", LogRepeat::kOnce, "", "control iteration k, from 0",
     [](const LogRowValues& r, int) { return static_cast<double>(r.iteration); }},
    {LogColumn::kTime, "time_s", LogRepeat::kOnce, "s", "episode time k·T",
     [](const LogRowValues& r, int) { return r.time_s; }},
    {LogColumn::kFrameTime, "frame_time_s", LogRepeat::kWhenFramesDelayed, "s",
     "capture time of the frame the features came from (camera latency, frame period)",
     [](const LogRowValues& r, int) { return r.frame_time_s; }},
    {LogColumn::kErrorNorm, "error_norm", LogRepeat::kOnce, "", "‖e‖ of the features in force",
     [](const LogRowValues& r, int) { return r.error_norm; }},
    {LogColumn::kErrorRms, "error_rms", LogRepeat::kOnce, "gray levels", "‖e‖/√N",
     [](const LogRowValues& r, int) { return r.error_rms; }},
    {LogColumn::kCost, "cost", LogRepeat::kOnce, "", "½‖e‖²",
     [](const LogRowValues& r, int) { return 0.5 * r.error_norm * r.error_norm; }},
    {LogColumn::kLambda, "lambda", LogRepeat::kOnce, "1/s", "the law's gain λ",
     [](const LogRowValues& r, int) { return r.lambda; }},
    {LogColumn::kMu, "mu", LogRepeat::kOnce, "", "the law's Levenberg–Marquardt damping μ",
     [](const LogRowValues& r, int) { return r.mu; }},
    {LogColumn::kBlurSigma, "blur_sigma_px", LogRepeat::kOnce, "px",
     "the scale-space stage's blur σ (0: sharp)",
     [](const LogRowValues& r, int) { return r.blur_sigma_px; }},
    {LogColumn::kVx, "v_x", LogRepeat::kOnce, "m/s", "camera twist, camera frame",
     [](const LogRowValues& r, int) { return r.twist[0]; }},
    {LogColumn::kVy, "v_y", LogRepeat::kOnce, "m/s", "camera twist, camera frame",
     [](const LogRowValues& r, int) { return r.twist[1]; }},
    {LogColumn::kVz, "v_z", LogRepeat::kOnce, "m/s", "camera twist, camera frame",
     [](const LogRowValues& r, int) { return r.twist[2]; }},
    {LogColumn::kWx, "w_x", LogRepeat::kOnce, "rad/s", "camera twist, camera frame",
     [](const LogRowValues& r, int) { return r.twist[3]; }},
    {LogColumn::kWy, "w_y", LogRepeat::kOnce, "rad/s", "camera twist, camera frame",
     [](const LogRowValues& r, int) { return r.twist[4]; }},
    {LogColumn::kWz, "w_z", LogRepeat::kOnce, "rad/s", "camera twist, camera frame",
     [](const LogRowValues& r, int) { return r.twist[5]; }},
    {LogColumn::kJointPosition, "q_", LogRepeat::kPerJoint, "rad", "joint position",
     [](const LogRowValues& r, int i) { return r.q[i]; }},
    {LogColumn::kCommandedJointVelocity, "qdot_cmd_", LogRepeat::kPerJoint, "rad/s",
     "commanded joint velocity (0 on the final row)",
     [](const LogRowValues& r, int i) { return r.qdot_cmd ? r.qdot_cmd[i] : 0.0; }},
    {LogColumn::kJointVelocity, "qdot_", LogRepeat::kPerJoint, "rad/s", "joint velocity",
     [](const LogRowValues& r, int i) { return r.qdot[i]; }},
    {LogColumn::kTx, "t_x_mm", LogRepeat::kOnce, "mm", "pose error c*Tc, translation",
     [](const LogRowValues& r, int) { return r.translation_mm[0]; }},
    {LogColumn::kTy, "t_y_mm", LogRepeat::kOnce, "mm", "pose error c*Tc, translation",
     [](const LogRowValues& r, int) { return r.translation_mm[1]; }},
    {LogColumn::kTz, "t_z_mm", LogRepeat::kOnce, "mm", "pose error c*Tc, translation",
     [](const LogRowValues& r, int) { return r.translation_mm[2]; }},
    {LogColumn::kTranslationNorm, "t_norm_mm", LogRepeat::kOnce, "mm", "‖translation error‖",
     [](const LogRowValues& r, int) { return r.translation_norm_mm; }},
    {LogColumn::kRx, "r_x_deg", LogRepeat::kOnce, "deg", "pose error c*Tc, θu rotation",
     [](const LogRowValues& r, int) { return r.rotation_deg[0]; }},
    {LogColumn::kRy, "r_y_deg", LogRepeat::kOnce, "deg", "pose error c*Tc, θu rotation",
     [](const LogRowValues& r, int) { return r.rotation_deg[1]; }},
    {LogColumn::kRz, "r_z_deg", LogRepeat::kOnce, "deg", "pose error c*Tc, θu rotation",
     [](const LogRowValues& r, int) { return r.rotation_deg[2]; }},
    {LogColumn::kRotationNorm, "r_norm_deg", LogRepeat::kOnce, "deg", "‖θu error‖",
     [](const LogRowValues& r, int) { return r.rotation_norm_deg; }},
    {LogColumn::kCoverage, "coverage", LogRepeat::kOnce, "", "fraction of the image on the target",
     [](const LogRowValues& r, int) { return r.coverage; }},
    {LogColumn::kManipulability, "manipulability", LogRepeat::kOnce, "", "√det(JJᵀ) of the arm",
     [](const LogRowValues& r, int) { return r.manipulability; }},
    {LogColumn::kVelocityScale, "velocity_scale", LogRepeat::kOnce, "",
     "smallest joint-velocity scale factor of the last period (1: unsaturated)",
     [](const LogRowValues& r, int) { return r.velocity_scale; }},
    {LogColumn::kFollowingError, "following_error", LogRepeat::kOnce, "rad",
     "largest |q_ref − q| of the last period (dynamic mode)",
     [](const LogRowValues& r, int) { return r.following_error; }},
    {LogColumn::kLightValue, "light.", LogRepeat::kPerLightValue, "",
     "a scalar light value in force (colour channel, position, …)",
     [](const LogRowValues& r, int i) { return r.light_values[i]; }},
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

void LogSchema::Fill(const LogRowValues& values, double* row) const {
  for (const LogColumnInfo& info : kLogColumns) {
    double* out = row + offset(info.column);
    const int count = Count(info.repeat);
    for (int i = 0; i < count; ++i) out[i] = info.value(values, i);
  }
}

}  // namespace pvsim::episode
