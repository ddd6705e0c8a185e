// The world's options gathered from the spec's blocks.
#include "spec/stage_options.h"

namespace pvsim::spec {
world::WorldOptions MakeWorldOptions(const EpisodeSpec& spec, int min_offscreen_width,
                                     int min_offscreen_height) {
  world::WorldOptions options;
  options.scene_path = spec.scene;
  options.arm_path = spec.arm;
  options.arm_home = spec.arm_home;
  options.arm_base = spec.arm_base;
  options.camera = spec.camera;
  options.target = spec.target;
  options.min_offscreen_width = min_offscreen_width;
  options.min_offscreen_height = min_offscreen_height;
  options.timestep = spec.motion.timestep;
  options.spec_file = spec.source.label();
  options.field_files = spec.source.files;
  return options;
}

}  // namespace pvsim::spec
