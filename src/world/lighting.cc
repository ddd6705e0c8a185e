// Light values, schedule validation and evaluation, seeded randomisation and the episode's model
// copy.
#include "world/lighting.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/errors.h"

namespace pvsim::world {
namespace {

bool IsColour(LightField field) {
  return field == LightField::kDiffuse || field == LightField::kAmbient ||
         field == LightField::kSpecular;
}

bool IsOnOff(LightField field) {
  return field == LightField::kActive || field == LightField::kCastShadow;
}

// Fields whose values can be scaled by a gain.
bool TakesGain(LightField field) {
  return IsColour(field) || field == LightField::kAttenuation || field == LightField::kCutoff ||
         field == LightField::kExponent;
}

std::string FormatNumber(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

std::string FormatValues(const std::vector<double>& values) {
  if (values.size() == 1) return FormatNumber(values[0]);
  std::string text = "[";
  for (std::size_t i = 0; i < values.size(); ++i) {
    text += (i ? ", " : "") + FormatNumber(values[i]);
  }
  return text + "]";
}

std::string Join(const std::vector<std::string>& names) {
  std::string joined;
  for (const std::string& name : names) joined += (joined.empty() ? "" : ", ") + name;
  return joined.empty() ? std::string("none") : joined;
}

std::string LightName(const mjModel* model, int id) {
  const char* name = mj_id2name(model, mjOBJ_LIGHT, id);
  return name && *name ? std::string(name) : "light" + std::to_string(id);
}

// The body of each mocap id.
std::vector<int> MocapBodies(const mjModel* model) {
  std::vector<int> bodies(model->nmocap, -1);
  for (int b = 0; b < model->nbody; ++b) {
    if (model->body_mocapid[b] >= 0) bodies[model->body_mocapid[b]] = b;
  }
  return bodies;
}

std::string MocapName(const mjModel* model, int mocap_id) {
  const int body = MocapBodies(model)[mocap_id];
  const char* name = mj_id2name(model, mjOBJ_BODY, body);
  return name && *name ? std::string(name) : "body" + std::to_string(body);
}

int FindMocap(const mjModel* model, const std::string& name) {
  const int body = mj_name2id(model, mjOBJ_BODY, name.c_str());
  return body < 0 ? -1 : model->body_mocapid[body];
}

// Reads three floats or doubles into an array of doubles.
template <typename T>
std::array<double, 3> Read3(const T* source) {
  return {static_cast<double>(source[0]), static_cast<double>(source[1]),
          static_cast<double>(source[2])};
}

template <typename T>
void Write3(const std::array<double, 3>& values, T* destination) {
  for (int k = 0; k < 3; ++k) destination[k] = static_cast<T>(values[k]);
}

// Keeps a field's values where MuJoCo and OpenGL accept them after a change.
void ClampField(LightField field, double* values) {
  const int n = LightFieldSize(field);
  for (int k = 0; k < n; ++k) {
    if (IsColour(field) || field == LightField::kAttenuation) {
      values[k] = std::max(values[k], 0.0);
    } else if (field == LightField::kCutoff) {
      values[k] = std::clamp(values[k], 0.0, 180.0);
    } else if (field == LightField::kExponent) {
      values[k] = std::clamp(values[k], 0.0, kMaxSpotExponent);
    } else if (IsOnOff(field)) {
      values[k] = values[k] >= 0.5 ? 1.0 : 0.0;
    }
  }
}

// Checks one value list of a change (`name` is its key: value, from, to or amplitude).
void CheckValues(const LightChange& change, const std::vector<double>& values,
                 const std::string& name, const std::string& spec_file, const std::string& prefix) {
  const std::string field = prefix + name;
  const int expected = LightFieldSize(change.field);
  const std::string field_name = ToString(change.field);
  if (static_cast<int>(values.size()) != expected) {
    throw InputError(spec_file, field,
                     "expected " + std::to_string(expected) +
                         (expected == 1 ? " number" : " numbers") + " for " + field_name +
                         ", got " + std::to_string(values.size()));
  }
  for (double v : values) {
    if (!std::isfinite(v)) {
      throw InputError(spec_file, field, "must be finite, got " + FormatValues(values));
    }
  }
  if (name == "amplitude") return;  // offsets around the value before: any sign
  const bool negative = std::any_of(values.begin(), values.end(), [](double v) { return v < 0.0; });
  if (change.gain) {
    if (negative)
      throw InputError(spec_file, field, "gains must be >= 0, got " + FormatValues(values));
    return;
  }
  if (IsColour(change.field) && negative) {
    throw InputError(spec_file, field, "colours must be >= 0, got " + FormatValues(values));
  }
  if (change.field == LightField::kAttenuation && negative) {
    throw InputError(spec_file, field, "attenuation must be >= 0, got " + FormatValues(values));
  }
  if (change.field == LightField::kExponent && (values[0] < 0.0 || values[0] > kMaxSpotExponent)) {
    throw InputError(spec_file, field,
                     "exponent must be in [0, 128] (OpenGL's range), got " + FormatValues(values));
  }
  if (change.field == LightField::kCutoff && (values[0] < 0.0 || values[0] > 180.0)) {
    throw InputError(spec_file, field,
                     "cutoff must be in [0, 180] deg, got " + FormatValues(values));
  }
  if (IsOnOff(change.field) && values[0] != 0.0 && values[0] != 1.0) {
    throw InputError(spec_file, field, field_name + " must be 0 or 1, got " + FormatValues(values));
  }
  if (change.field == LightField::kDir && values[0] == 0.0 && values[1] == 0.0 &&
      values[2] == 0.0) {
    throw InputError(spec_file, field, "a light direction must not be zero");
  }
}

// Rotates the unit vector `d` by `angle` (rad) about the axis perpendicular to it at `azimuth`
// (rad).
std::array<double, 3> Tilt(const std::array<double, 3>& d_array, double angle, double azimuth) {
  Eigen::Vector3d d(d_array[0], d_array[1], d_array[2]);
  const double norm = d.norm();
  if (norm == 0.0 || angle == 0.0) return d_array;
  d /= norm;
  // A basis of the plane perpendicular to d, fixed by d alone.
  int smallest = 0;
  d.cwiseAbs().minCoeff(&smallest);
  const Eigen::Vector3d e1 = d.cross(Eigen::Vector3d::Unit(smallest)).normalized();
  const Eigen::Vector3d e2 = d.cross(e1);
  const Eigen::Vector3d axis = std::cos(azimuth) * e1 + std::sin(azimuth) * e2;
  const Eigen::Vector3d tilted = std::cos(angle) * d + std::sin(angle) * axis.cross(d);
  return {tilted.x(), tilted.y(), tilted.z()};
}

double Draw(const Range& range, std::mt19937_64& generator) {
  return range.min + (range.max - range.min) * UniformUnit(generator);
}

void CheckRange(const Range& range, const std::string& name, bool gain, double lo, double hi,
                const std::string& spec_file) {
  const std::string field = "lighting.randomize." + name;
  const std::string shown = "[" + FormatNumber(range.min) + ", " + FormatNumber(range.max) + "]";
  if (!std::isfinite(range.min) || !std::isfinite(range.max)) {
    throw InputError(spec_file, field, "must be finite, got " + shown);
  }
  if (range.min > range.max) throw InputError(spec_file, field, "min must be <= max, got " + shown);
  if (gain && range.min < 0.0)
    throw InputError(spec_file, field, "gains must be >= 0, got " + shown);
  if (range.min < lo || range.max > hi) {
    throw InputError(
        spec_file, field,
        "must lie in [" + FormatNumber(lo) + ", " + FormatNumber(hi) + "], got " + shown);
  }
}

}  // namespace

int LightFieldSize(LightField field) {
  switch (field) {
    case LightField::kDiffuse:
    case LightField::kAmbient:
    case LightField::kSpecular:
    case LightField::kPos:
    case LightField::kDir:
    case LightField::kAttenuation:
      return 3;
    case LightField::kCutoff:
    case LightField::kExponent:
    case LightField::kActive:
    case LightField::kCastShadow:
      return 1;
  }
  PVSIM_THROW_UNLESS(false, static_cast<int>(field));
}

double* LightParameters::Field(LightField field) {
  return const_cast<double*>(static_cast<const LightParameters*>(this)->Field(field));
}

const double* LightParameters::Field(LightField field) const {
  switch (field) {
    case LightField::kDiffuse:
      return diffuse.data();
    case LightField::kAmbient:
      return ambient.data();
    case LightField::kSpecular:
      return specular.data();
    case LightField::kPos:
      return pos.data();
    case LightField::kDir:
      return dir.data();
    case LightField::kAttenuation:
      return attenuation.data();
    case LightField::kCutoff:
      return &cutoff;
    case LightField::kExponent:
      return &exponent;
    case LightField::kActive:
      return &active;
    case LightField::kCastShadow:
      return &castshadow;
  }
  PVSIM_THROW_UNLESS(false, static_cast<int>(field));
}

LightValues LightValues::Read(const mjModel* model) {
  LightValues values;
  values.lights.resize(model->nlight);
  for (int i = 0; i < model->nlight; ++i) {
    LightParameters& light = values.lights[i];
    light.diffuse = Read3(model->light_diffuse + 3 * i);
    light.ambient = Read3(model->light_ambient + 3 * i);
    light.specular = Read3(model->light_specular + 3 * i);
    light.pos = Read3(model->light_pos + 3 * i);
    light.dir = Read3(model->light_dir + 3 * i);
    light.attenuation = Read3(model->light_attenuation + 3 * i);
    light.cutoff = model->light_cutoff[i];
    light.exponent = model->light_exponent[i];
    light.active = model->light_active[i] ? 1.0 : 0.0;
    light.castshadow = model->light_castshadow[i] ? 1.0 : 0.0;
  }
  values.headlight.ambient = Read3(model->vis.headlight.ambient);
  values.headlight.diffuse = Read3(model->vis.headlight.diffuse);
  values.headlight.specular = Read3(model->vis.headlight.specular);
  values.headlight.active = model->vis.headlight.active ? 1.0 : 0.0;
  const std::vector<int> bodies = MocapBodies(model);
  values.mocap_pos.resize(model->nmocap);
  for (int m = 0; m < model->nmocap; ++m)
    values.mocap_pos[m] = Read3(model->body_pos + 3 * bodies[m]);
  return values;
}

void ApplyLightValues(const LightValues& values, mjModel* model, mjData* data) {
  PVSIM_THROW_UNLESS(static_cast<int>(values.lights.size()) == model->nlight, values.lights.size(),
                     model->nlight);
  PVSIM_THROW_UNLESS(static_cast<int>(values.mocap_pos.size()) == model->nmocap,
                     values.mocap_pos.size(), model->nmocap);
  for (int i = 0; i < model->nlight; ++i) {
    const LightParameters& light = values.lights[i];
    Write3(light.diffuse, model->light_diffuse + 3 * i);
    Write3(light.ambient, model->light_ambient + 3 * i);
    Write3(light.specular, model->light_specular + 3 * i);
    Write3(light.pos, model->light_pos + 3 * i);
    const double norm = std::sqrt(light.dir[0] * light.dir[0] + light.dir[1] * light.dir[1] +
                                  light.dir[2] * light.dir[2]);
    if (norm > 0.0) {
      for (int k = 0; k < 3; ++k) model->light_dir[3 * i + k] = light.dir[k] / norm;
    }
    Write3(light.attenuation, model->light_attenuation + 3 * i);
    model->light_cutoff[i] = static_cast<float>(light.cutoff);
    model->light_exponent[i] = static_cast<float>(light.exponent);
    model->light_active[i] = light.active >= 0.5 ? 1 : 0;
    model->light_castshadow[i] = light.castshadow >= 0.5 ? 1 : 0;
  }
  Write3(values.headlight.ambient, model->vis.headlight.ambient);
  Write3(values.headlight.diffuse, model->vis.headlight.diffuse);
  Write3(values.headlight.specular, model->vis.headlight.specular);
  model->vis.headlight.active = values.headlight.active >= 0.5 ? 1 : 0;
  if (data == nullptr) return;
  for (int m = 0; m < model->nmocap; ++m) Write3(values.mocap_pos[m], data->mocap_pos + 3 * m);
  // Light positions and directions reach the renderer through data->light_xpos/xdir, which
  // mj_camlight computes from the (edited) model and the bodies' poses; mocap bodies need the
  // kinematics first.
  mj_kinematics(model, data);
  mj_comPos(model, data);
  mj_camlight(model, data);
}

std::vector<std::string> LightValueNames(const mjModel* model) {
  static constexpr std::array<const char*, 3> kRgb = {"r", "g", "b"};
  static constexpr std::array<const char*, 3> kXyz = {"x", "y", "z"};
  static constexpr std::array<const char*, 3> kCoefficients = {"c0", "c1", "c2"};
  std::vector<std::string> names;
  auto add3 = [&names](const std::string& prefix, const std::array<const char*, 3>& suffixes) {
    for (const char* suffix : suffixes) names.push_back(prefix + "." + suffix);
  };
  for (int i = 0; i < model->nlight; ++i) {
    const std::string light = LightName(model, i);
    add3(light + ".diffuse", kRgb);
    add3(light + ".ambient", kRgb);
    add3(light + ".specular", kRgb);
    add3(light + ".pos", kXyz);
    add3(light + ".dir", kXyz);
    add3(light + ".attenuation", kCoefficients);
    for (const char* field : {"cutoff", "exponent", "active", "castshadow"}) {
      names.push_back(light + "." + field);
    }
  }
  add3(std::string(kHeadlightName) + ".ambient", kRgb);
  add3(std::string(kHeadlightName) + ".diffuse", kRgb);
  add3(std::string(kHeadlightName) + ".specular", kRgb);
  names.push_back(std::string(kHeadlightName) + ".active");
  for (int m = 0; m < model->nmocap; ++m) add3(MocapName(model, m) + ".pos", kXyz);
  return names;
}

void CurrentLightValues(const mjModel* model, const mjData* data, std::vector<double>& values) {
  const std::size_t count = 22 * static_cast<std::size_t>(model->nlight) + 10 + 3 * model->nmocap;
  if (values.size() != count) values.resize(count);
  double* out = values.data();
  auto put3 = [&out](const auto* source) {
    for (int k = 0; k < 3; ++k) *out++ = static_cast<double>(source[k]);
  };
  for (int i = 0; i < model->nlight; ++i) {
    put3(model->light_diffuse + 3 * i);
    put3(model->light_ambient + 3 * i);
    put3(model->light_specular + 3 * i);
    put3(model->light_pos + 3 * i);
    put3(model->light_dir + 3 * i);
    put3(model->light_attenuation + 3 * i);
    *out++ = model->light_cutoff[i];
    *out++ = model->light_exponent[i];
    *out++ = model->light_active[i];
    *out++ = model->light_castshadow[i];
  }
  put3(model->vis.headlight.ambient);
  put3(model->vis.headlight.diffuse);
  put3(model->vis.headlight.specular);
  *out++ = model->vis.headlight.active;
  if (model->nmocap == 0) return;
  if (data != nullptr) {
    for (int m = 0; m < model->nmocap; ++m) put3(data->mocap_pos + 3 * m);
  } else {
    for (int b = 0; b < model->nbody; ++b) {
      if (model->body_mocapid[b] >= 0) {
        double* slot = values.data() + (count - 3 * model->nmocap) + 3 * model->body_mocapid[b];
        for (int k = 0; k < 3; ++k) slot[k] = model->body_pos[3 * b + k];
      }
    }
  }
}

namespace {

// The kind, gain, times and values of one change (its target already resolved).
void CheckTimesAndValues(const LightChange& change, const std::string& spec_file,
                         const std::string& prefix) {
  const std::string field_name = ToString(change.field);
  if (IsOnOff(change.field) && change.kind != ChangeKind::kStep) {
    throw InputError(
        spec_file, prefix + "kind",
        "only step changes can switch " + field_name + ", got " + ToString(change.kind));
  }
  if (change.gain && !TakesGain(change.field)) {
    throw InputError(spec_file, prefix + "gain",
                     "a gain applies to colours, attenuation, cutoff and "
                     "exponent, not to " +
                         field_name);
  }
  if (!(std::isfinite(change.start) && change.start >= 0.0)) {
    throw InputError(spec_file, prefix + "start",
                     "must be a finite time >= 0 s, got " + FormatNumber(change.start));
  }
  switch (change.kind) {
    case ChangeKind::kStep:
      CheckValues(change, change.value, "value", spec_file, prefix);
      break;
    case ChangeKind::kRamp:
      if (!(std::isfinite(change.end) && change.end > change.start)) {
        throw InputError(spec_file, prefix + "end",
                         "a ramp must end after it starts (start " + FormatNumber(change.start) +
                             " s), got " + FormatNumber(change.end));
      }
      CheckValues(change, change.from, "from", spec_file, prefix);
      CheckValues(change, change.to, "to", spec_file, prefix);
      break;
    case ChangeKind::kSine:
      if (!(change.end > change.start)) {
        throw InputError(spec_file, prefix + "end",
                         "a sine must end after it starts (start " + FormatNumber(change.start) +
                             " s), got " + FormatNumber(change.end));
      }
      if (!(std::isfinite(change.period) && change.period > 0.0)) {
        throw InputError(spec_file, prefix + "period",
                         "must be > 0 s, got " + FormatNumber(change.period));
      }
      CheckValues(change, change.amplitude, "amplitude", spec_file, prefix);
      break;
  }
}

}  // namespace

LightSchedule::Resolved LightSchedule::Resolve(const mjModel* model, const LightChange& change,
                                               const std::string& spec_file,
                                               const std::string& prefix) {
  const std::string field_name = ToString(change.field);
  Resolved entry;
  entry.change = change;
  const int light_id = mj_name2id(model, mjOBJ_LIGHT, change.light.c_str());
  const int mocap_id = FindMocap(model, change.light);
  if (light_id >= 0) {
    entry.target = Target::kLight;
    entry.index = light_id;
    if ((change.field == LightField::kPos || change.field == LightField::kDir) &&
        model->light_mode[light_id] != mjCAMLIGHT_FIXED) {
      throw InputError(spec_file, prefix + "field",
                       "light '" + change.light + "' tracks a body; its " + field_name +
                           " can change only in mode fixed");
    }
  } else if (change.light == kHeadlightName) {
    entry.target = Target::kHeadlight;
    if (!IsColour(change.field) && change.field != LightField::kActive) {
      throw InputError(
          spec_file, prefix + "field",
          "the headlight has no " + field_name + " (it takes ambient, diffuse, specular, active)");
    }
  } else if (mocap_id >= 0) {
    entry.target = Target::kMocap;
    entry.index = mocap_id;
    if (change.field != LightField::kPos) {
      throw InputError(
          spec_file, prefix + "field",
          "'" + change.light + "' is a mocap body, which takes pos only, got " + field_name);
    }
  } else {
    std::vector<std::string> names;
    for (int id = 0; id < model->nlight; ++id) names.push_back(LightName(model, id));
    names.emplace_back(kHeadlightName);
    std::vector<std::string> bodies;
    for (int m = 0; m < model->nmocap; ++m) bodies.push_back(MocapName(model, m));
    throw InputError(spec_file, prefix + "light",
                     "no light '" + change.light + "' (lights: " + Join(names) +
                         (bodies.empty() ? "" : "; mocap bodies: " + Join(bodies)) + ")");
  }
  return entry;
}

bool operator==(const LightChange& a, const LightChange& b) {
  return a.light == b.light && a.field == b.field && a.kind == b.kind && a.start == b.start &&
         a.end == b.end && a.value == b.value && a.from == b.from && a.to == b.to &&
         a.amplitude == b.amplitude && a.period == b.period && a.gain == b.gain;
}

void LightSchedule::Append(const mjModel* model, const std::vector<LightChange>& changes,
                           const std::string& spec_file, const std::string& key) {
  std::vector<Resolved> resolved;
  bool moves_geometry = moves_geometry_;
  for (std::size_t i = 0; i < changes.size(); ++i) {
    const LightChange& change = changes[i];
    const std::string prefix = key + "[" + std::to_string(i) + "].";
    Resolved entry = Resolve(model, change, spec_file, prefix);
    CheckTimesAndValues(change, spec_file, prefix);
    if (entry.target == Target::kMocap || change.field == LightField::kPos ||
        change.field == LightField::kDir) {
      moves_geometry = true;
    }
    resolved.push_back(std::move(entry));
  }
  changes_.insert(changes_.end(), resolved.begin(), resolved.end());
  moves_geometry_ = moves_geometry;
}

void LightSchedule::Evaluate(double t, const LightValues& base, LightValues& out) const {
  PVSIM_THROW_UNLESS(
      out.lights.size() == base.lights.size() && out.mocap_pos.size() == base.mocap_pos.size(),
      out.lights.size(), base.lights.size());
  std::copy(base.lights.begin(), base.lights.end(), out.lights.begin());
  out.headlight = base.headlight;
  std::copy(base.mocap_pos.begin(), base.mocap_pos.end(), out.mocap_pos.begin());
  for (const Resolved& entry : changes_) {
    const LightChange& change = entry.change;
    double* values = nullptr;
    switch (entry.target) {
      case Target::kLight:
        values = out.lights[entry.index].Field(change.field);
        break;
      case Target::kHeadlight:
        values = out.headlight.Field(change.field);
        break;
      case Target::kMocap:
        values = out.mocap_pos[entry.index].data();
        break;
    }
    const int n = LightFieldSize(change.field);
    switch (change.kind) {
      case ChangeKind::kStep:
        if (t < change.start) continue;
        for (int k = 0; k < n; ++k) {
          values[k] = change.gain ? values[k] * change.value[k] : change.value[k];
        }
        break;
      case ChangeKind::kRamp: {
        if (t < change.start) continue;
        const double s = std::clamp((t - change.start) / (change.end - change.start), 0.0, 1.0);
        for (int k = 0; k < n; ++k) {
          const double x = change.from[k] + s * (change.to[k] - change.from[k]);
          values[k] = change.gain ? values[k] * x : x;
        }
        break;
      }
      case ChangeKind::kSine: {
        if (t < change.start || t > change.end) continue;
        const double wave = std::sin(2.0 * M_PI * (t - change.start) / change.period);
        for (int k = 0; k < n; ++k) {
          values[k] = change.gain ? values[k] * (1.0 + change.amplitude[k] * wave)
                                  : values[k] + change.amplitude[k] * wave;
        }
        break;
      }
    }
    if (entry.target != Target::kMocap) ClampField(change.field, values);
  }
}

void ValidateLightRandomization(const LightRandomization& r, const std::string& spec_file) {
  const double inf = std::numeric_limits<double>::infinity();
  CheckRange(r.diffuse, "diffuse", true, 0.0, inf, spec_file);
  CheckRange(r.ambient, "ambient", true, 0.0, inf, spec_file);
  CheckRange(r.specular, "specular", true, 0.0, inf, spec_file);
  CheckRange(r.pos, "pos", false, -inf, inf, spec_file);
  CheckRange(r.dir_deg, "dir_deg", false, 0.0, 90.0, spec_file);
  CheckRange(r.attenuation, "attenuation", true, 0.0, inf, spec_file);
  CheckRange(r.cutoff_deg, "cutoff_deg", false, -180.0, 180.0, spec_file);
  CheckRange(r.exponent, "exponent", true, 0.0, inf, spec_file);
}

double UniformUnit(std::mt19937_64& generator) {
  // 53 random bits fill a double's mantissa exactly: multiples of 2^-53 in [0, 1).
  return static_cast<double>(generator() >> 11) * 0x1.0p-53;
}

std::vector<LightDraw> DrawLightRandomization(int light_count, const LightRandomization& r,
                                              std::mt19937_64& generator) {
  std::vector<LightDraw> draws(light_count);
  for (LightDraw& draw : draws) {
    draw.diffuse_gain = Draw(r.diffuse, generator);
    draw.ambient_gain = Draw(r.ambient, generator);
    draw.specular_gain = Draw(r.specular, generator);
    for (double& offset : draw.pos_offset) offset = Draw(r.pos, generator);
    draw.dir_tilt_deg = Draw(r.dir_deg, generator);
    draw.dir_azimuth = 2.0 * M_PI * UniformUnit(generator);
    draw.attenuation_gain = Draw(r.attenuation, generator);
    draw.cutoff_offset_deg = Draw(r.cutoff_deg, generator);
    draw.exponent_gain = Draw(r.exponent, generator);
  }
  return draws;
}

void ApplyLightDraws(const std::vector<LightDraw>& draws, LightValues& values) {
  PVSIM_THROW_UNLESS(draws.size() == values.lights.size(), draws.size(), values.lights.size());
  for (std::size_t i = 0; i < draws.size(); ++i) {
    const LightDraw& draw = draws[i];
    LightParameters& light = values.lights[i];
    for (int k = 0; k < 3; ++k) {
      light.diffuse[k] *= draw.diffuse_gain;
      light.ambient[k] *= draw.ambient_gain;
      light.specular[k] *= draw.specular_gain;
      light.pos[k] += draw.pos_offset[k];
      light.attenuation[k] *= draw.attenuation_gain;
    }
    light.dir = Tilt(light.dir, draw.dir_tilt_deg * M_PI / 180.0, draw.dir_azimuth);
    // OpenGL takes a spot cutoff in [0, 90] or exactly 180 (no cone), which stays as authored.
    if (light.cutoff != 180.0)
      light.cutoff = std::clamp(light.cutoff + draw.cutoff_offset_deg, 0.0, 90.0);
    light.exponent = std::min(light.exponent * draw.exponent_gain, kMaxSpotExponent);
  }
}

EpisodeLighting::EpisodeLighting(const World& world, const LightingOptions& options,
                                 double duration, std::uint64_t seed, const std::string& spec_file)
    : model_(mj_copyModel(nullptr, world.model())) {
  PVSIM_THROW_UNLESS(model_ != nullptr, "mj_copyModel failed");
  ValidateLightRandomization(options.randomize, spec_file);
  schedule_.Append(model_.get(), PresetChanges(world, options.preset, duration, spec_file),
                   spec_file, "lighting.preset");
  schedule_.Append(model_.get(), options.changes, spec_file);
  nominal_ = LightValues::Read(world.model());
  std::mt19937_64 generator(seed + static_cast<std::uint64_t>(options.randomize.seed_offset));
  draws_ = DrawLightRandomization(model_->nlight, options.randomize, generator);
  base_ = nominal_;
  ApplyLightDraws(draws_, base_);
  current_ = nominal_;
}

void EpisodeLighting::Update(double t, mjData* data) {
  schedule_.Evaluate(t, base_, current_);
  ApplyLightValues(current_, model_.get(), data);
}

void EpisodeLighting::SetNominal(mjData* data) {
  current_ = nominal_;
  ApplyLightValues(current_, model_.get(), data);
}

}  // namespace pvsim::world
