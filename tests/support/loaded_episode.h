// Test helper: an episode of a repository spec with its world and renderer, for step-wise driving.
#pragma once

#include <string>
#include <vector>

#include "episode/episode_runner.h"
#include "spec/spec_loader.h"
#include "spec/stage_options.h"
#include "support/scene.h"

namespace pvsim::testing {

/// The spec at `spec_path` (repository-relative) with `sets` applied, its world, a renderer and
/// the episode; members in that order, so the episode may refer to the rest.
struct LoadedEpisode {
  LoadedEpisode(const std::string& spec_path, const std::vector<std::string>& sets)
      : spec(spec::LoadSpec(SourcePath(spec_path), sets, PVSIM_SOURCE_DIR)),
        world(spec::MakeWorldOptions(spec)),
        renderer(world.model()),
        episode(spec, world, renderer) {}

  const spec::EpisodeSpec spec;
  const world::World world;
  render::Renderer renderer;
  episode::Episode episode;
};

}  // namespace pvsim::testing
