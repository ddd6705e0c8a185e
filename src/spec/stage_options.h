// How a spec configures each stage: the options of the world, the lighting, the features, the
// control law and the motion, converted from the spec's blocks.
#pragma once

#include "control/control_law.h"
#include "control/motion.h"
#include "spec/episode_spec.h"
#include "vision/feature_factory.h"
#include "world/camera_poses.h"
#include "world/lighting.h"
#include "world/world.h"

namespace pvsim::episode {

/// The world options a spec asks for; `min_offscreen_*` grow the buffer for extra views (px).
world::WorldOptions MakeWorldOptions(const EpisodeSpec& spec, int min_offscreen_width = 0,
                                     int min_offscreen_height = 0);

/// The SPEC §2 start offset of a spec (rotation converted to radians).
world::StartOffset MakeStartOffset(const StartSpec& start);

/// The feature options of the spec's features block (and Z* from target.depth).
vision::FeatureSpec MakeVisionFeatureSpec(const EpisodeSpec& spec);
/// The control law's options of the spec's control block.
control::ControlSpec MakeControlSpec(const EpisodeSpec& spec);
/// The motion's options of the spec's motion block.
control::MotionOptions MakeMotionOptions(const EpisodeSpec& spec);

}  // namespace pvsim::episode
