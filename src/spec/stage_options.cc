// The spec's blocks converted into the stages' own option types.
#include "spec/stage_options.h"

#include <cmath>

namespace pvsim::episode {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

}  // namespace

world::WorldOptions MakeWorldOptions(const EpisodeSpec& spec, int min_offscreen_width,
                                     int min_offscreen_height) {
  world::WorldOptions options;
  options.scene_path = spec.scene;
  options.arm_path = spec.arm;
  options.camera_name = spec.camera.name;
  options.width = spec.camera.width;
  options.height = spec.camera.height;
  options.fovy_deg = spec.camera.fovy_deg;
  options.texture_path = spec.target.texture;
  options.min_offscreen_width = min_offscreen_width;
  options.min_offscreen_height = min_offscreen_height;
  options.timestep = spec.motion.timestep;
  options.spec_file = spec.source.label();
  options.field_files = spec.source.files;
  return options;
}

world::StartOffset MakeStartOffset(const StartSpec& start) {
  world::StartOffset offset;
  offset.translation = start.translation;
  offset.rotation = start.rotation_deg * (M_PI / 180.0);
  offset.frame = start.frame == StartFrame::kObject ? world::OffsetFrame::kObject
                                                    : world::OffsetFrame::kCamera;
  offset.rotation_convention = start.rotation == RotationConvention::kRxyz
                                   ? world::RotationConvention::kRxyz
                                   : world::RotationConvention::kThetaU;
  return offset;
}

vision::FeatureSpec MakeVisionFeatureSpec(const EpisodeSpec& spec) {
  const FeatureSpec& features = spec.features;
  vision::FeatureSpec vision_spec;
  vision_spec.type = ToString(features.type);
  vision_spec.border = features.border;
  vision_spec.gradient =
      features.gradient == GradientFilter::kVisp7 ? "visp" : ToString(features.gradient);
  vision_spec.depth = ToString(features.depth);
  vision_spec.interaction = ToString(features.interaction);
  vision_spec.desired_depth = spec.target.depth;
  vision_spec.levels = features.levels;
  vision_spec.filter = ToString(features.filter);
  for (std::size_t i = 0; i < features.subbands.size(); ++i) {
    vision_spec.subbands.push_back(
        {features.subbands[i].name(), i < features.weights.size() ? features.weights[i] : 1.0});
  }
  vision_spec.normalise = features.normalize;
  return vision_spec;
}

control::ControlSpec MakeControlSpec(const EpisodeSpec& spec) {
  control::ControlSpec control_spec;
  control_spec.law = ToString(spec.control.law);
  control_spec.gains = ToString(spec.control.gains);
  control_spec.lambda = spec.control.lambda;
  control_spec.mu = spec.control.mu;
  control_spec.period = spec.control.period;
  control_spec.max_linear_speed = spec.control.max_linear_speed;
  control_spec.max_angular_speed = spec.control.max_angular_speed_deg / kRadToDeg;
  control_spec.chatter_damping = spec.control.chatter_damping;
  control_spec.spec_file = spec.source.label();
  return control_spec;
}

control::MotionOptions MakeMotionOptions(const EpisodeSpec& spec) {
  control::MotionOptions options;
  options.mode = ToString(spec.motion.mode);
  options.servo = ToString(spec.motion.servo);
  options.gravity_compensation = spec.motion.gravity_compensation;
  options.mapping.manipulability_threshold = spec.motion.manipulability_threshold;
  options.mapping.max_damping = spec.motion.dls_damping;
  options.spec_file = spec.source.label();
  return options;
}

}  // namespace pvsim::episode
