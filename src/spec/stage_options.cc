// The spec's blocks converted into the stages' own option types.
#include "spec/stage_options.h"

#include <cmath>

namespace pvsim::episode {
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
  offset.frame = start.frame;
  offset.rotation_convention = start.rotation;
  return offset;
}

}  // namespace pvsim::episode
