// The named lighting presets of the scene, built as schedules of changes relative to the authored
// values.
#include <cmath>

#include "core/errors.h"
#include "world/lighting.h"

namespace pvsim::world {
namespace {

LightChange Step(const std::string& light, LightField field, std::vector<double> value, bool gain,
                 double start = 0.0) {
  LightChange change;
  change.light = light;
  change.field = field;
  change.kind = ChangeKind::kStep;
  change.start = start;
  change.value = std::move(value);
  change.gain = gain;
  return change;
}

LightChange Ramp(const std::string& light, LightField field, double start, double end,
                 std::vector<double> from, std::vector<double> to, bool gain) {
  LightChange change;
  change.light = light;
  change.field = field;
  change.kind = ChangeKind::kRamp;
  change.start = start;
  change.end = end;
  change.from = std::move(from);
  change.to = std::move(to);
  change.gain = gain;
  return change;
}

std::vector<double> Point(const Eigen::Vector3d& p) { return {p.x(), p.y(), p.z()}; }

// Fails unless the scene has the light or mocap body a preset drives.
void Require(const World& world, LightingPreset preset, const std::string& name, bool mocap,
             const std::string& spec_file) {
  const mjModel* m = world.model();
  const int body = mocap ? mj_name2id(m, mjOBJ_BODY, name.c_str()) : -1;
  const bool found = mocap ? body >= 0 && m->body_mocapid[body] >= 0
                           : mj_name2id(m, mjOBJ_LIGHT, name.c_str()) >= 0;
  if (!found) {
    throw InputError(spec_file, "lighting.preset",
                     std::string(ToString(preset)) + " needs a " +
                         (mocap ? "mocap body '" : "light '") + name + "' in " +
                         world.options().scene_path);
  }
}

// The moving-shadow preset: the key light casts shadows and an occluder flies through its path.
std::vector<LightChange> MovingShadowChanges(const World& world, const Eigen::Isometry3d& w_T_o,
                                             double duration, const std::string& spec_file) {
  // The target's frame: x along its width, y down its rows, z into the table
  // (docs/conventions.md#frames).
  auto on_target = [&w_T_o](double x, double y, double height) {
    return w_T_o * Eigen::Vector3d(x, y, -height);
  };
  const LightingPreset preset = LightingPreset::kMovingShadow;
  std::vector<LightChange> changes;
  Require(world, preset, "key", false, spec_file);
  Require(world, preset, kOccluderName, true, spec_file);
  changes.push_back(Step("key", LightField::kCastShadow, {1.0}, false));
  // MuJoCo's shadow also removes the shadowing light's ambient term, which no occluder blocks:
  // the key's ambient moves to the headlight (ambient only), so that only its direct light is
  // shadowed.
  const mjModel* m = world.model();
  const int key = mj_name2id(m, mjOBJ_LIGHT, "key");
  std::vector<double> ambient(3), black = {0.0, 0.0, 0.0};
  for (int c = 0; c < 3; ++c) {
    ambient[c] = m->light_ambient[3 * key + c] +
                 (m->vis.headlight.active ? m->vis.headlight.ambient[c] : 0.0);
  }
  changes.push_back(Step("key", LightField::kAmbient, black, false));
  changes.push_back(Step(kHeadlightName, LightField::kAmbient, ambient, false));
  if (!m->vis.headlight.active) {
    changes.push_back(Step(kHeadlightName, LightField::kDiffuse, black, false));
    changes.push_back(Step(kHeadlightName, LightField::kSpecular, black, false));
    changes.push_back(Step(kHeadlightName, LightField::kActive, {1.0}, false));
  }
  // The occluder flies at a fixed height through the key light's path, offset against the
  // light's tilt so that it stays outside the camera's view while its shadow crosses the
  // target.
  const Eigen::Vector3d dir =
      Eigen::Vector3d(m->light_dir[3 * key], m->light_dir[3 * key + 1], m->light_dir[3 * key + 2])
          .normalized();
  const Eigen::Vector3d up = -w_T_o.linear().col(2);  // away from the target's face
  const double along = -dir.dot(up);                  // > 0 for a light from above
  if (!(along > 0.1)) {
    throw InputError(spec_file, "lighting.preset",
                     "moving-shadow needs the key light to shine onto the target");
  }
  // A point p at height h above the plane throws its shadow at p + h·dir/along.
  const double h = kOccluderHeight;
  const Eigen::Vector3d shift = h * dir / along;
  const Eigen::Vector3d start = on_target(-kOccluderSweep, 0.0, 0.0) - shift;
  const Eigen::Vector3d end = on_target(kOccluderSweep, 0.0, 0.0) - shift;
  changes.push_back(
      Ramp(kOccluderName, LightField::kPos, 0.0, duration, Point(start), Point(end), false));
  return changes;
}

}  // namespace

std::vector<LightChange> PresetChanges(const World& world, LightingPreset preset, double duration,
                                       const std::string& spec_file) {
  if (preset == LightingPreset::kNominal) return {};
  if (!(std::isfinite(duration) && duration > 0.0)) {
    throw InputError(spec_file, "lighting.preset", "needs an episode duration > 0 s");
  }
  WorldState state(world);
  const Eigen::Isometry3d w_T_o = state.TargetPose(world);
  // The target's frame: x along its width, y down its rows, z into the table
  // (docs/conventions.md#frames).
  auto on_target = [&w_T_o](double x, double y, double height) {
    return w_T_o * Eigen::Vector3d(x, y, -height);
  };
  std::vector<LightChange> changes;
  switch (preset) {
    case LightingPreset::kNominal:
      break;
    case LightingPreset::kThesisVariation: {
      Require(world, preset, "key", false, spec_file);
      Require(world, preset, "spot", false, spec_file);
      changes.push_back(
          Ramp("key", LightField::kDiffuse, 0.0, 0.3 * duration, {1.0, 1.0, 1.0},
               {kThesisVariationKeyGain, kThesisVariationKeyGain, kThesisVariationKeyGain}, true));
      const double d = kThesisVariationSpotDiffuse;
      changes.push_back(Step("spot", LightField::kDiffuse, {d, d, d}, false));
      changes.push_back(Step("spot", LightField::kActive, {1.0}, false));
      changes.push_back(Step("spot", LightField::kExponent, {kThesisVariationSpotExponent}, false));
      // The spot's centre sweeps the target along its width, at a fixed height above it.
      const double half = kThesisVariationSpotSweep;
      changes.push_back(Ramp("spot", LightField::kPos, 0.0, duration,
                             Point(on_target(-half, 0.0, kThesisVariationSpotHeight)),
                             Point(on_target(half, 0.0, kThesisVariationSpotHeight)), false));
      break;
    }
    case LightingPreset::kDim:
      Require(world, preset, "key", false, spec_file);
      changes.push_back(Step("key", LightField::kDiffuse, {0.5, 0.5, 0.5}, true));
      changes.push_back(Step("key", LightField::kAmbient, {0.5, 0.5, 0.5}, true));
      break;
    case LightingPreset::kFlicker: {
      Require(world, preset, "key", false, spec_file);
      LightChange flicker;
      flicker.light = "key";
      flicker.field = LightField::kDiffuse;
      flicker.kind = ChangeKind::kSine;
      flicker.amplitude = {kFlickerAmplitude, kFlickerAmplitude, kFlickerAmplitude};
      flicker.period = 1.0 / kFlickerFrequency;
      flicker.gain = true;
      changes.push_back(flicker);
      break;
    }
    case LightingPreset::kMovingShadow:
      return MovingShadowChanges(world, w_T_o, duration, spec_file);
  }
  return changes;
}

}  // namespace pvsim::world
