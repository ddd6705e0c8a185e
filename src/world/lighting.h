// Time-varying lighting of an episode: light values, validated schedules of changes, seeded
// randomisation around the authored values, and the named presets, applied to a private model copy.
#pragma once

#include <mujoco/mujoco.h>

#include <array>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "core/enum_names.h"
#include "core/types.h"
#include "world/world.h"

namespace pvsim {
namespace world {

/// A MuJoCo light parameter that a change may drive (docs/method.md#lighting;
/// lighting.changes[].field).
enum class LightField {
  kDiffuse,
  kAmbient,
  kSpecular,
  kPos,
  kDir,
  kAttenuation,
  kCutoff,
  kExponent,
  kActive,
  kCastShadow
};
inline constexpr int kLightFieldCount = 10;

/// The time profile of a change (lighting.changes[].kind).
enum class ChangeKind { kStep, kRamp, kSine };

/// Named lighting scenarios of the scene (lighting.preset).
enum class LightingPreset { kNominal, kThesisVariation, kDim, kFlicker, kMovingShadow };

}  // namespace world

template <>
struct EnumNames<world::LightField> {
  static constexpr std::array<const char*, 10> kNames = {
      "diffuse",     "ambient", "specular", "pos",    "dir",
      "attenuation", "cutoff",  "exponent", "active", "castshadow"};
};
template <>
struct EnumNames<world::ChangeKind> {
  static constexpr std::array<const char*, 3> kNames = {"step", "ramp", "sine"};
};
template <>
struct EnumNames<world::LightingPreset> {
  static constexpr std::array<const char*, 5> kNames = {"nominal", "thesis-variation", "dim",
                                                        "flicker", "moving-shadow"};
};

namespace world {

/// Number of values of a field: 3 for colours, pos, dir and attenuation, 1 otherwise.
int LightFieldSize(LightField field);

/// The name a change uses for MuJoCo's headlight (which takes ambient, diffuse, specular, active
/// only).
inline constexpr const char* kHeadlightName = "headlight";

/// One timed change of one parameter: an entry of the spec's lighting.changes (the spec's are
/// absolute) or of a preset (which may set `gain`).
/// Changes apply in order, each on top of the value left by the ones before it (the base value
/// first). step: `value` from `start` on. ramp: nothing before `start`, `from`→`to` linearly over
/// [start, end], `to` after `end`. sine: before + amplitude·sin(2π(t − start)/period) on [start,
/// end], nothing outside.
struct LightChange {
  /// A light of the scene, kHeadlightName, or a mocap body of the scene (field pos only, world
  /// frame, m), e.g. the occluder of the moving-shadow preset.
  std::string light;
  LightField field = LightField::kDiffuse;
  ChangeKind kind = ChangeKind::kStep;
  double start = 0.0;                                    // s, episode time when the change begins
  double end = std::numeric_limits<double>::infinity();  // s; ramp: `to` reached; sine: stops
  std::vector<double> value;                             // step: LightFieldSize(field) values
  std::vector<double> from;                              // ramp: value at `start`
  std::vector<double> to;                                // ramp: value at `end`
  std::vector<double> amplitude;                         // sine
  double period = 1.0;                                   // s, sine only
  /// Relative change (colours, attenuation, cutoff, exponent only): step and ramp values are gains
  /// on the value before this change, and a sine gives before·(1 + amplitude·sin(...)). Presets use
  /// it so that they compose with randomised authored values; the spec's changes are absolute.
  bool gain = false;
};

bool operator==(const LightChange& a, const LightChange& b);
inline bool operator!=(const LightChange& a, const LightChange& b) { return !(a == b); }

/// A closed interval [min, max]: a randomisation's range, and the spec's sweep ranges.
struct Range {
  double min = 0.0;
  double max = 0.0;
};
inline bool operator==(const Range& a, const Range& b) { return a.min == b.min && a.max == b.max; }
inline bool operator!=(const Range& a, const Range& b) { return !(a == b); }

/// Random perturbation of every scene light around its authored values, drawn once per episode (the
/// spec's lighting.randomize). Identity ranges (gain 1, offset 0) leave a field unchanged.
struct LightRandomization {
  std::int64_t seed_offset = 0;  // draws use seed + seed_offset
  Range diffuse{1.0, 1.0};       // gain on the authored colour (one gain for r, g, b)
  Range ambient{1.0, 1.0};       // gain
  Range specular{1.0, 1.0};      // gain
  Range pos{0.0, 0.0};           // m, offset per axis
  Range dir_deg{0.0, 0.0};       // deg, tilt of the direction about a random perpendicular axis
  Range attenuation{1.0, 1.0};   // gain on the three coefficients
  Range cutoff_deg{0.0, 0.0};    // deg, offset (the result is kept in [0, 90])
  Range exponent{1.0, 1.0};      // gain (the result is kept at most kMaxSpotExponent)
};

/// What an episode does to the lights: the spec's lighting block (docs/method.md#lighting).
struct LightingOptions {
  LightingPreset preset = LightingPreset::kNominal;
  std::vector<LightChange> changes;  // applied on top of the preset, in order
  LightRandomization randomize;
};

/// OpenGL's largest spot exponent; larger values are an error that leaves the previous exponent in
/// use.
inline constexpr double kMaxSpotExponent = 128.0;

/// The editable parameters of one light (or of the headlight, which uses colours and `active`).
struct LightParameters {
  std::array<double, 3> diffuse{};      // rgb
  std::array<double, 3> ambient{};      // rgb
  std::array<double, 3> specular{};     // rgb
  std::array<double, 3> pos{};          // m, in the light's body frame (the world for scene lights)
  std::array<double, 3> dir{};          // unit vector, in the light's body frame
  std::array<double, 3> attenuation{};  // constant, linear, quadratic coefficients
  double cutoff = 0.0;                  // deg, spot half-angle
  double exponent = 0.0;                // spot exponent, in [0, kMaxSpotExponent]
  double active = 1.0;                  // 0 or 1
  double castshadow = 0.0;              // 0 or 1

  /// The first of the LightFieldSize(field) values of `field`.
  double* Field(LightField field);
  const double* Field(LightField field) const;
};

/// Every light value a schedule may change: the scene lights, the headlight and the mocap bodies'
/// positions.
struct LightValues {
  std::vector<LightParameters> lights;           // nlight, in id order
  LightParameters headlight;                     // mjModel::vis.headlight
  std::vector<std::array<double, 3>> mocap_pos;  // nmocap, world frame, m

  /// The values held by `model`; mocap positions are the bodies' authored ones (body_pos).
  static LightValues Read(const mjModel* model);
};

/// Writes `values` into `model` (lights, headlight; directions normalised) and the mocap positions
/// into `data`, then recomputes the world-frame light and body positions of `data` (mj_kinematics,
/// mj_comPos, mj_camlight) so that the next render sees them. `data` may be null (model only).
void ApplyLightValues(const LightValues& values, mjModel* model, mjData* data);

/// Names of the numbers CurrentLightValues reports, e.g. "key.diffuse.r", "key.pos.x",
/// "key.attenuation.c0", "key.cutoff", "headlight.active", "occluder.pos.z": per light (id order)
/// diffuse, ambient, specular (.r .g .b), pos, dir (.x .y .z), attenuation (.c0 .c1 .c2), cutoff,
/// exponent, active, castshadow; then the headlight's ambient, diffuse, specular and active; then
/// each mocap body's pos. Unnamed lights are called "light<id>".
std::vector<std::string> LightValueNames(const mjModel* model);

/// The current light values of `model` (and mocap positions of `data`, or the authored ones when
/// `data` is null), in the order of LightValueNames, into `values` (resized only when its size
/// differs).
void CurrentLightValues(const mjModel* model, const mjData* data, std::vector<double>& values);

/// A validated list of changes, resolved against a model once, evaluated at episode times.
class LightSchedule {
 public:
  LightSchedule() = default;

  /// Checks `changes` against `model` and appends them after the changes already held. Errors name
  /// `key` + "[i]." + the offending field, e.g. "lighting.changes[2].value".
  /// @throws InputError(spec_file, key[i].field, problem) for an unknown light or a field the
  /// target
  ///   lacks, a wrong number of values, a negative colour or attenuation, an exponent outside
  ///   [0, 128], a cutoff outside [0, 180], an on/off value other than 0 or 1, a zero direction, a
  ///   non-step change of an on/off field, a negative or non-finite start, a ramp that does not end
  ///   after it starts, a sine with a non-positive period or an end before its start, or a gain on
  ///   a field that takes none.
  void Append(const mjModel* model, const std::vector<LightChange>& changes,
              const std::string& spec_file, const std::string& key = "lighting.changes");

  /// `out` = `base` with every change evaluated at episode time `t` (s) on top, in order.
  /// `out` must have the shape of `base`; no allocation when it has.
  void Evaluate(double t, const LightValues& base, LightValues& out) const;

  /// True when some change moves a mocap body, pos or dir (the kinematics must follow).
  bool moves_geometry() const { return moves_geometry_; }
  int size() const { return static_cast<int>(changes_.size()); }
  bool empty() const { return changes_.empty(); }

 private:
  enum class Target { kLight, kHeadlight, kMocap };
  struct Resolved {
    LightChange change;
    Target target = Target::kLight;
    int index = -1;  // light id or mocap id
  };
  // `change` with the light, headlight or mocap body it targets in `model`; errors name
  // `prefix` + the field.
  static Resolved Resolve(const mjModel* model, const LightChange& change,
                          const std::string& spec_file, const std::string& prefix);
  std::vector<Resolved> changes_;
  bool moves_geometry_ = false;
};

/// The perturbation drawn for one light.
struct LightDraw {
  double diffuse_gain = 1.0;
  double ambient_gain = 1.0;
  double specular_gain = 1.0;
  std::array<double, 3> pos_offset{};  // m
  double dir_tilt_deg = 0.0;           // angle between the authored and the perturbed direction
  double dir_azimuth = 0.0;            // rad in [0, 2π), the side the direction tilts to
  double attenuation_gain = 1.0;
  double cutoff_offset_deg = 0.0;
  double exponent_gain = 1.0;
};

/// Checks the ranges: min ≤ max, finite, gains ≥ 0, dir_deg within [0, 90].
/// @throws InputError(spec_file, "lighting.randomize.<range>", problem).
void ValidateLightRandomization(const LightRandomization& randomization,
                                const std::string& spec_file);

/// A uniform double in [0, 1) from the top 53 bits of one draw (independent of the standard
/// library's distributions, so results are the same everywhere).
double UniformUnit(std::mt19937_64& generator);

/// Draws one LightDraw per light, `light_count` of them, always consuming 11 numbers per light in a
/// fixed order so that one range does not shift the others' draws.
std::vector<LightDraw> DrawLightRandomization(int light_count,
                                              const LightRandomization& randomization,
                                              std::mt19937_64& generator);

/// Applies the draws to the scene lights of `values` (same count): gains on colours, attenuation
/// and exponent, offsets on pos and cutoff, the tilt on dir.
void ApplyLightDraws(const std::vector<LightDraw>& draws, LightValues& values);

/// The changes of a preset for `world`'s scene (lights "key" and "spot", mocap body "occluder" as
/// needed) and an episode of `duration` s. Gains and steps act on the values before them, so
/// presets compose with randomisation, except where a value is set outright (the spot's colour and
/// path, the occluder's path). nominal: none. thesis-variation: key diffuse gain ramping 1 → 1.3
/// over the first 30 % of the episode; the spot lit (diffuse 0.15, exponent 100) and swept at 1.1 m
/// above the target along its x from −0.15 m to +0.15 m over the whole episode (calibrated: at
/// most 1.0 of light, so no clipping). dim: key diffuse and ambient at 50 %. flicker: key diffuse
/// gain 1 ± 0.15 at 3 Hz. moving-shadow: the key light casts shadows (its ambient moves to the
/// headlight, which MuJoCo does not shadow) and the occluder flies 0.5 m above the target through
/// the key's light, out of the camera's view, so that its shadow crosses the target along x over
/// the whole episode.
/// @throws InputError(spec_file, "lighting.preset", problem) when the scene lacks what the preset
/// needs.
std::vector<LightChange> PresetChanges(const World& world, LightingPreset preset, double duration,
                                       const std::string& spec_file);

/// The key light's diffuse gain the thesis-variation preset reaches.
inline constexpr double kThesisVariationKeyGain = 1.3;
/// The spot's diffuse colour (r = g = b) under the thesis-variation preset.
inline constexpr double kThesisVariationSpotDiffuse = 0.15;
/// The spot's exponent under the thesis-variation preset (higher: a narrower bright patch).
inline constexpr double kThesisVariationSpotExponent = 100.0;
/// The spot's height above the target (m) and the half-length of its sweep along the target's x
/// (m).
inline constexpr double kThesisVariationSpotHeight = 1.1;
inline constexpr double kThesisVariationSpotSweep = 0.15;
/// The flicker preset's relative amplitude and frequency (Hz).
inline constexpr double kFlickerAmplitude = 0.15;
inline constexpr double kFlickerFrequency = 3.0;
/// The mocap body the moving-shadow preset flies, its height above the target (m) and the
/// half-length of its shadow's sweep along the target's x (m).
inline constexpr const char* kOccluderName = "occluder";
inline constexpr double kOccluderHeight = 0.5;
inline constexpr double kOccluderSweep = 0.2;

/// An episode's lighting: its own copy of the World's model whose lights follow the preset, the
/// changes and the randomisation. The World's model is never written.
class EpisodeLighting {
 public:
  /// Copies the model, validates the options and draws the randomisation from seed + seed_offset.
  /// @param duration s, the episode's length, which times the preset.
  /// @throws InputError(spec_file, "lighting.…", problem) on invalid changes, ranges or presets.
  EpisodeLighting(const World& world, const LightingOptions& options, double duration,
                  std::uint64_t seed, const std::string& spec_file);

  EpisodeLighting(const EpisodeLighting&) = delete;
  EpisodeLighting& operator=(const EpisodeLighting&) = delete;

  /// The episode's model: render (and step) with this one.
  const mjModel* model() const { return model_.get(); }
  mjModel* model() { return model_.get(); }

  /// Sets the lights of the model copy (and the mocap bodies of `data`) to their values at episode
  /// time `t` (s) and recomputes `data`'s world-frame lights; no allocation.
  void Update(double t, mjData* data);
  /// Restores the scene's authored lighting, without randomisation (for I*).
  void SetNominal(mjData* data);

  const LightSchedule& schedule() const { return schedule_; }
  /// The scene's authored values.
  const LightValues& nominal() const { return nominal_; }
  /// The authored values with the randomisation applied: what the schedule starts from.
  const LightValues& base() const { return base_; }
  /// The values written by the last Update or SetNominal.
  const LightValues& current() const { return current_; }
  const std::vector<LightDraw>& draws() const { return draws_; }

 private:
  UniqueMjModel model_;
  LightSchedule schedule_;
  LightValues nominal_;
  LightValues base_;
  LightValues current_;
  std::vector<LightDraw> draws_;  // nlight
};

}  // namespace world
}  // namespace pvsim
