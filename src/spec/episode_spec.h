// The episode spec: plain, fully defaulted value structs that describe one episode (docs/usage.md).
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "control/control_law.h"
#include "control/motion.h"
#include "core/enum_names.h"
#include "render/camera_model.h"
#include "servo/pose_filter.h"
#include "servo/scale_schedule.h"
#include "servo/stop_rules.h"
#include "vision/feature_factory.h"
#include "world/camera_poses.h"
#include "world/lighting.h"
#include "world/occluder.h"
#include "world/world.h"

namespace pvsim {
namespace spec {

// The spec's blocks are the stages' own types; each stage names its enums' values in
// EnumNames<E>::kNames (core/enum_names.h), as specs and logs write them.

// The camera and target blocks are the world stage's own options; so are the start offset's frame
// and rotation convention (docs/conventions.md).
using world::ArmBaseOptions;
using world::CameraOptions;
using world::OffsetFrame;
using world::RotationConvention;
using world::StartOffset;
using world::TargetOptions;
// The lighting block is the world stage's own options (docs/method.md#lighting; I* always uses the
// nominal lighting), so it needs no translation.
using world::ChangeKind;
using world::LightChange;
using world::LightField;
using world::LightFieldSize;
using world::LightingPreset;
using world::LightRandomization;
using world::Range;
using LightingSpec = world::LightingOptions;
// The features block is the vision stage's own options (docs/method.md#features); Z* is
// target.depth.
using vision::AllSubbands;
using vision::FeatureType;
using vision::IlluminationModel;
// The control and motion blocks are the control stage's own options (docs/method.md#control-law).
using control::ControlLawKind;
using control::GainScheduleKind;
using control::MotionMode;
using control::ServoMode;
// The schedule and stop blocks are the servo stage's own options (docs/wide-basin.md).
using servo::NoiseFilterMode;
using servo::ScheduleSpec;
using servo::StopSpec;

/// True for the on/off fields (active, castshadow), whose values are 0 or 1.
bool IsBooleanLightField(LightField field);

/// True for the colour fields (diffuse, ambient, specular), whose values must be non-negative.
bool IsColourLightField(LightField field);

/// A named controller of a sweep: dotted keys and their YAML values, applied on top of the spec.
struct SweepController {
  std::string name;
  std::map<std::string, std::string> set;  // dotted key → canonical YAML text of the value
};
bool operator==(const SweepController& a, const SweepController& b);
inline bool operator!=(const SweepController& a, const SweepController& b) { return !(a == b); }

/// The largest value of an iteration count (stop.max_iterations, the stop windows, the stage caps):
/// the episode allocates its log and timings for max_iterations + 1 rows at its start, so this
/// bounds that memory (docs/reliability.md), and a window beyond it could never end an episode.
inline constexpr int kMaxIterationCount = 1000000;
/// The most stages schedule.blur_sigma_px may list: each blurred stage keeps a feature of its own,
/// the size of the image's buffers.
inline constexpr int kMaxScaleStages = 16;

/// The pass criteria on the final pose error, per axis.
struct PassSpec {
  double translation_mm = 0.5;
  double rotation_deg = 0.05;
};

/// The optional video of the run.
struct VideoSpec {
  int width = 640;  // px of the composed frame, even
  int fps = 25;
  int every = 1;  // control iterations per video frame
};

/// Monte-Carlo sweep settings: offset ranges and the controllers compared on the same draws.
struct SweepSpec {
  Range translation_mm{0.0, 50.0};  // norm of the start translation offset
  Range rotation_deg{0.0, 20.0};    // norm of the start rotation offset
  int levels = 1;                   // equal-width difficulty bins of the ranges, trials cycle them
  bool random_lighting = false;     // draw lighting.randomize per trial
  std::vector<SweepController> controllers;  // empty: the spec itself is the only controller
};

/// Where a spec came from; not part of the spec's value (operator== ignores it).
struct SpecSource {
  std::string path;               // the spec file as given, empty for the embedded default
  std::vector<std::string> sets;  // the --set arguments, in order
  std::string directory;          // absolute directory of the spec file (empty for the default)
  std::string data_dir;           // absolute pvsim data directory used to resolve paths
  std::string controller;         // the sweep controller applied on top, if any
  /// The keys whose value came from elsewhere than the spec file (`--set`), with that source's
  /// label, so that an error found after loading names where the value was given.
  std::map<std::string, std::string> files;

  /// The file name used in error messages: the path as given, or "<default>".
  std::string label() const { return path.empty() ? std::string("<default>") : path; }
  /// The file to name in an error about `field` (a dotted key, maybe with a suffix such as
  /// "[0].light"): the source that gave that key's value, else label().
  std::string FileOf(std::string_view field) const;
};

/// Everything that defines one episode; a value type, fully defaulted, unchanged during a run.
struct EpisodeSpec {
  std::int64_t seed = 1;
  std::string scene = "scenes/ur10e_target.xml";  // absolute once loaded
  std::string arm;  // imported arm's MJCF replacing the scene's; empty: the scene's (absolute)
  std::vector<double> arm_home;  // rad, one per arm joint: where the IK starts; empty: the scene's
  ArmBaseOptions arm_base;       // the arm's base moved from where its file puts it
  CameraOptions camera;
  // The camera's lens, sensor and timing (the `camera.*` keys after psf_sigma_px), the render
  // stage's own options.
  render::CameraModelOptions camera_model;
  // The world stage's default keeps the scene's flat gray texture; an episode images the thesis's
  // cat unless its spec names another (absolute once loaded).
  TargetOptions target{"textures/chelsea.png"};
  // A plate that slides between the camera and the target during the episode; none by default.
  world::OccluderOptions occluder;
  // The world stage's default is no offset; an episode starts from the "small" case of
  // docs/cases.md.
  StartOffset start{Eigen::Vector3d(0.01, 0.01, 0.02), Eigen::Vector3d(5.0, 5.0, 5.0)};
  vision::FeatureSpec features;
  control::ControlSpec control;
  // Whether the servo filters its pose-error estimate over frames (docs/camera.md): by default
  // when the camera adds noise.
  servo::NoiseFilterMode noise_filter = servo::NoiseFilterMode::kAuto;
  control::MotionOptions motion;
  LightingSpec lighting;
  ScheduleSpec schedule;
  StopSpec stop;
  PassSpec pass;
  VideoSpec video;
  SweepSpec sweep;
  SpecSource source;  // provenance, not a key
};

/// True when every key of the key table has the same value (SpecSource is ignored).
bool operator==(const EpisodeSpec& a, const EpisodeSpec& b);
inline bool operator!=(const EpisodeSpec& a, const EpisodeSpec& b) { return !(a == b); }

}  // namespace spec
}  // namespace pvsim
