// Monte-Carlo sweep draws: each trial's level, random start offset and lighting seed, a pure
// function of (seed, trial).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "spec/episode_spec.h"

namespace pvsim::sweeps {

/// The ranges of one difficulty level: the level's equal-width bins of sweep.translation_mm and
/// sweep.rotation_deg.
struct LevelBin {
  world::Range translation_mm;  // mm, bin of the start translation norm
  world::Range rotation_deg;    // deg, bin of the start rotation angle (θu norm)
};

/// Bin `level` (0-based, < sweep.levels) of the sweep's ranges; the last bin ends exactly at max.
LevelBin MakeLevelBin(const spec::SweepSpec& sweep, int level);

/// The level of trial `trial`: trials cycle through the levels, trial % sweep.levels.
int LevelOfTrial(const spec::SweepSpec& sweep, int trial);

/// One trial's random start offset and lighting seed, shared by every controller of the sweep.
struct TrialDraw {
  int trial = 0;                                            // 0-based index in the sweep
  int level = 0;                                            // 0-based difficulty level
  Eigen::Vector3d translation_m = Eigen::Vector3d::Zero();  // start.translation, m
  Eigen::Vector3d rotation_deg = Eigen::Vector3d::Zero();   // start.rotation_deg as θu, deg
  double translation_norm_mm = 0.0;                         // ‖translation‖, mm, inside the bin
  double rotation_norm_deg = 0.0;                           // ‖θu‖, deg, inside the bin
  bool random_lighting = false;                             // lighting_seed_offset is in use
  std::int64_t lighting_seed_offset = 0;                    // lighting.randomize.seed_offset, ≥ 0
};

/// Draws trial `trial` of a sweep seeded `seed`: magnitudes uniform in the level's bins, directions
/// uniform on the sphere, and (with sweep.random_lighting) a lighting seed offset of its own. The
/// result depends on (sweep ranges, seed, trial) only, never on shards, jobs or earlier draws.
/// @throws InternalError when trial < 0.
TrialDraw DrawTrial(const spec::SweepSpec& sweep, std::int64_t seed, int trial);

/// The `--set` arguments that make `pvsim run` repeat a trial on the sweep's spec (controller keys
/// not included), with every number written to round-trip exactly: seed = the sweep seed, the drawn
/// start offset read as a θu rotation (start.rotation = thetau; start.frame is kept), and the drawn
/// lighting seed offset when the draw has one.
std::vector<std::string> TrialSetArguments(std::int64_t seed, const TrialDraw& draw);

/// The episode spec of one trial: `controller_spec` (the sweep spec with a controller applied) with
/// TrialSetArguments(seed, draw) applied.
/// @throws InputError when the spec refuses a drawn value.
spec::EpisodeSpec MakeTrialSpec(const spec::EpisodeSpec& controller_spec, std::int64_t seed,
                                const TrialDraw& draw);

}  // namespace pvsim::sweeps
