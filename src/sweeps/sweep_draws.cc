// Sweep draws from a counter-based generator (SplitMix64 keyed by seed and trial), so every trial
// is reproducible on its own.
#include "sweeps/sweep_draws.h"

#include <cmath>
#include <cstdio>
#include <map>

#include "core/errors.h"
#include "spec/spec_loader.h"

namespace pvsim::sweeps {
namespace {

constexpr std::uint64_t kGolden = 0x9E3779B97F4A7C15ULL;
constexpr std::uint64_t kOffsetStream = 1;    // start offset draws
constexpr std::uint64_t kLightingStream = 2;  // lighting seed draw

// SplitMix64's output function: a bijective 64-bit mixer.
std::uint64_t Mix(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

/// A SplitMix64 sequence keyed by (seed, trial, stream); the same key always gives the same
/// numbers, on every platform (no standard-library distributions, whose output is
/// implementation-defined).
class TrialRandom {
 public:
  TrialRandom(std::int64_t seed, int trial, std::uint64_t stream)
      : state_(Mix(Mix(static_cast<std::uint64_t>(seed) + kGolden) ^
                   Mix(static_cast<std::uint64_t>(trial) * kGolden + stream))) {}

  std::uint64_t Next() {
    state_ += kGolden;
    return Mix(state_);
  }
  /// Uniform in [0, 1), 53 random bits.
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }
  /// Uniform in [range.min, range.max].
  double Uniform(const world::Range& range) {
    return range.min + (range.max - range.min) * Uniform();
  }
  /// Uniform on the unit sphere (Archimedes: z uniform in [−1, 1], azimuth uniform).
  Eigen::Vector3d Direction() {
    const double z = 2.0 * Uniform() - 1.0;
    const double azimuth = 2.0 * M_PI * Uniform();
    const double radius = std::sqrt(std::max(0.0, 1.0 - z * z));
    return {radius * std::cos(azimuth), radius * std::sin(azimuth), z};
  }

 private:
  std::uint64_t state_;
};

world::Range Bin(const world::Range& range, int level, int levels) {
  const double width = range.max - range.min;
  return {range.min + width * level / levels,
          level + 1 == levels ? range.max : range.min + width * (level + 1) / levels};
}

std::string Number(double value) {
  char text[40];
  std::snprintf(text, sizeof(text), "%.17g", value);
  return text;
}

std::string VectorText(const Eigen::Vector3d& v) {
  return "[" + Number(v.x()) + ", " + Number(v.y()) + ", " + Number(v.z()) + "]";
}

}  // namespace

LevelBin MakeLevelBin(const spec::SweepSpec& sweep, int level) {
  PVSIM_THROW_UNLESS(level >= 0 && level < sweep.levels, level, sweep.levels);
  return {Bin(sweep.translation_mm, level, sweep.levels),
          Bin(sweep.rotation_deg, level, sweep.levels)};
}

int LevelOfTrial(const spec::SweepSpec& sweep, int trial) {
  PVSIM_THROW_UNLESS(trial >= 0 && sweep.levels >= 1, trial, sweep.levels);
  return trial % sweep.levels;
}

TrialDraw DrawTrial(const spec::SweepSpec& sweep, std::int64_t seed, int trial) {
  TrialDraw draw;
  draw.trial = trial;
  draw.level = LevelOfTrial(sweep, trial);
  const LevelBin bin = MakeLevelBin(sweep, draw.level);
  TrialRandom random(seed, trial, kOffsetStream);
  draw.translation_norm_mm = random.Uniform(bin.translation_mm);
  draw.translation_m = random.Direction() * (draw.translation_norm_mm * 1e-3);
  draw.rotation_norm_deg = random.Uniform(bin.rotation_deg);
  draw.rotation_deg = random.Direction() * draw.rotation_norm_deg;
  draw.random_lighting = sweep.random_lighting;
  if (draw.random_lighting) {
    // A stream of its own, so switching random lighting on leaves the start offsets unchanged.
    TrialRandom lighting(seed, trial, kLightingStream);
    draw.lighting_seed_offset = static_cast<std::int64_t>(lighting.Next() >> 2);  // in [0, 2^62)
  }
  return draw;
}

std::vector<std::string> TrialSetArguments(std::int64_t seed, const TrialDraw& draw) {
  std::vector<std::string> sets = {
      "seed=" + std::to_string(seed), "start.translation=" + VectorText(draw.translation_m),
      "start.rotation_deg=" + VectorText(draw.rotation_deg), "start.rotation=thetau"};
  if (draw.random_lighting) {
    sets.push_back("lighting.randomize.seed_offset=" + std::to_string(draw.lighting_seed_offset));
  }
  return sets;
}

spec::EpisodeSpec MakeTrialSpec(const spec::EpisodeSpec& controller_spec, std::int64_t seed,
                                const TrialDraw& draw) {
  // The keys a draw sets are written once, as the --set arguments that repeat the trial, and
  // applied as `pvsim run --set` applies them; every number in them round-trips exactly.
  std::map<std::string, YAML::Node> overrides;
  for (const std::string& argument : TrialSetArguments(seed, draw))
    overrides.insert(spec::ParseSetArgument(argument));
  return spec::ApplyOverrides(controller_spec, overrides);
}

}  // namespace pvsim::sweeps
