// The world's options gathered from a spec's scene, arm, camera, target and motion.timestep keys:
// the one stage whose options come from several of the spec's blocks.
#pragma once

#include "spec/episode_spec.h"
#include "world/lighting.h"
#include "world/world.h"

namespace pvsim::spec {

/// The world options a spec asks for; `min_offscreen_*` grow the buffer for extra views (px).
world::WorldOptions MakeWorldOptions(const EpisodeSpec& spec, int min_offscreen_width = 0,
                                     int min_offscreen_height = 0);

}  // namespace pvsim::spec
