// Spec loading in layers (defaults, file, --set), cross-key validation, controllers and the
// resolved writer.
#include "spec/spec_loader.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <sstream>

#include <yaml-cpp/eventhandler.h>

#include "control/dynamic_motion.h"
#include "core/errors.h"
#include "spec/spec_codecs.h"
#include "spec/spec_keys.h"
#include "spec/stage_options.h"

namespace pvsim {
namespace spec {
namespace {

namespace fs = std::filesystem;
using internal::EmitValueText;
using internal::FindKey;
using internal::FlatEntry;
using internal::Flatten;
using internal::FormatNumber;
using internal::KeyRow;
using internal::KeyTable;
using internal::ReadContext;

/// Where the values of one layer come from: its rank (later layers win), file label, field prefix
/// and the directories its relative paths resolve against.
struct Origin {
  int layer = 0;
  std::string file;
  std::string prefix;  // shown before the key in errors, e.g. "sweep.controllers[1].set."
  std::vector<fs::path> bases;
};

/// Which layer set each key in one load or override step; unset keys fall back to the base origin,
/// named as the base spec's source says (an earlier --set gave some of them).
class Provenance {
 public:
  /// `earlier` (may be null) records where the base spec's keys were given.
  explicit Provenance(Origin fallback, const SpecSource* earlier = nullptr)
      : fallback_(std::move(fallback)), earlier_(earlier) {}

  void Set(const std::string& key, const Origin& origin) { origins_[key] = origin; }
  bool IsSet(const std::string& key) const { return origins_.count(key) > 0; }
  Origin Of(const std::string& key) const {
    const auto found = origins_.find(key);
    if (found != origins_.end()) return found->second;
    Origin origin = fallback_;
    if (earlier_ != nullptr) origin.file = earlier_->FileOf(key);
    return origin;
  }

  /// The error context of a problem between `keys`: the one set last (the first on ties).
  ReadContext Blame(std::initializer_list<const char*> keys) const {
    const char* blamed = *keys.begin();
    for (const char* key : keys) {
      if (Of(key).layer > Of(blamed).layer) blamed = key;
    }
    const Origin origin = Of(blamed);
    return ReadContext{origin.file, origin.prefix + blamed, origin.bases};
  }

 private:
  Origin fallback_;
  const SpecSource* earlier_;
  std::map<std::string, Origin> origins_;
};

std::vector<fs::path> BasesOf(const SpecSource& source) {
  std::vector<fs::path> bases;
  if (!source.directory.empty()) bases.emplace_back(source.directory);
  if (!source.data_dir.empty()) bases.emplace_back(source.data_dir);
  return bases;
}

std::vector<fs::path> SetBases(const std::string& data_dir) {
  std::vector<fs::path> bases = {fs::current_path()};
  if (!data_dir.empty()) bases.emplace_back(data_dir);
  return bases;
}

std::string Trim(const std::string& text) {
  const std::size_t first = text.find_first_not_of(" \t");
  if (first == std::string::npos) return "";
  const std::size_t last = text.find_last_not_of(" \t");
  return text.substr(first, last - first + 1);
}

std::string FlowText(const YAML::Node& node) {
  YAML::Emitter out;
  out.SetSeqFormat(YAML::Flow);
  out.SetMapFormat(YAML::Flow);
  out << node;
  return out.c_str();
}

void ReadEntries(const std::vector<FlatEntry>& entries, const Origin& origin, EpisodeSpec& spec,
                 Provenance& provenance) {
  for (const FlatEntry& entry : entries) {
    const KeyRow* row = FindKey(entry.key);
    PVSIM_THROW_UNLESS(row != nullptr, entry.key);
    row->read(entry.value, ReadContext{origin.file, origin.prefix + entry.key, origin.bases}, spec);
    provenance.Set(entry.key, origin);
    if (origin.file == spec.source.label()) {
      spec.source.files.erase(entry.key);
    } else {
      spec.source.files[entry.key] = origin.file;
    }
  }
}

/// Keeps the default "every subband, weight 1" when only features.levels (or the subbands) changed.
void FollowLevels(const EpisodeSpec& before, EpisodeSpec& spec, const Provenance& provenance) {
  const vision::FeatureSpec& old = before.features;
  vision::FeatureSpec& features = spec.features;
  if (!provenance.IsSet("features.subbands") && old.subbands == AllSubbands(old.levels)) {
    features.subbands = AllSubbands(features.levels);
  }
  const bool old_weights_default =
      old.weights.size() == old.subbands.size() &&
      std::all_of(old.weights.begin(), old.weights.end(), [](double w) { return w == 1.0; });
  if (!provenance.IsSet("features.weights") && old_weights_default) {
    features.weights.assign(features.subbands.size(), 1.0);
  }
}

std::string SubbandNames(const std::vector<vision::Subband>& subbands) {
  std::string names;
  for (const vision::Subband& subband : subbands) {
    names += (names.empty() ? "" : ", ") + vision::SubbandName(subband);
  }
  return names;
}

/// Checks the constraints that involve several keys; each error blames the key set last.
void Validate(const EpisodeSpec& spec, const Provenance& provenance) {
  const vision::FeatureSpec& features = spec.features;
  const std::vector<vision::Subband> valid = AllSubbands(features.levels);
  for (const vision::Subband& subband : features.subbands) {
    if (std::find(valid.begin(), valid.end(), subband) == valid.end()) {
      provenance.Blame({"features.subbands", "features.levels"})
          .Fail("subband " + vision::SubbandName(subband) +
                " does not exist with features.levels = " + std::to_string(features.levels) +
                " (valid: " + SubbandNames(valid) + ")");
    }
  }
  if (features.weights.size() != features.subbands.size()) {
    provenance.Blame({"features.weights", "features.subbands", "features.levels"})
        .Fail("features.weights has " + std::to_string(features.weights.size()) +
              " entries but features.subbands has " + std::to_string(features.subbands.size()));
  }
  const int crop_width = spec.camera.width - 2 * features.border;
  const int crop_height = spec.camera.height - 2 * features.border;
  if (crop_width < 8 || crop_height < 8) {
    provenance.Blame({"features.border", "camera.width", "camera.height"})
        .Fail("a border of " + std::to_string(features.border) + " px leaves " +
              std::to_string(crop_width) + "x" + std::to_string(crop_height) + " px of the " +
              std::to_string(spec.camera.width) + "x" + std::to_string(spec.camera.height) +
              " image (at least 8x8 needed)");
  }
  if (features.type == FeatureType::kLwt &&
      (std::min(crop_width, crop_height) >> features.levels) < 2) {
    provenance.Blame({"features.levels", "features.border", "camera.width", "camera.height"})
        .Fail(std::to_string(features.levels) + " levels shrink the " + std::to_string(crop_width) +
              "x" + std::to_string(crop_height) + " px feature image below 2 px");
  }
  // The feature kind's own checks (the gradient filter's border, ...) run here too, so that their
  // errors name the spec file and the layer that set the field, not a generic "spec".
  Intrinsics image;
  image.width = spec.camera.width;
  image.height = spec.camera.height;
  try {
    vision::ValidateFeatureSpec(spec.features, image);
  } catch (const InputError& error) {
    // The key the check names, or the gradient it measured against when that was given later;
    // not features.type, which only chose the kind (a border of 0 is the border's problem).
    provenance.Blame({error.field().c_str(), "features.gradient"}).Fail(error.problem());
  }
  if (spec.motion.mode == MotionMode::kDynamic) {
    const double ratio = spec.control.period / spec.motion.timestep;
    const std::string periods = "control.period (" + FormatNumber(spec.control.period) + " s)";
    const std::string steps = "motion.timestep (" + FormatNumber(spec.motion.timestep) + " s)";
    if (ratio < 1.0 - 1e-9 || std::abs(ratio - std::round(ratio)) > 1e-6 * ratio) {
      provenance.Blame({"control.period", "motion.timestep", "motion.mode"})
          .Fail(periods + " must be a whole multiple of " + steps + " in dynamic mode");
    }
    // Every physics step of a period runs before the next interrupt check.
    if (ratio > control::kMaxPhysicsStepsPerPeriod) {
      provenance.Blame({"control.period", "motion.timestep", "motion.mode"})
          .Fail(periods + " is " + FormatNumber(std::round(ratio)) + " steps of " + steps +
                "; at most " + std::to_string(control::kMaxPhysicsStepsPerPeriod) +
                " per period in dynamic mode");
    }
  }
}

EpisodeSpec ApplyEntries(const EpisodeSpec& base, const std::vector<FlatEntry>& entries,
                         const Origin& origin, bool check_controllers);

/// Applies every controller's set to `spec` (reporting errors under sweep.controllers[i].set.) and
/// rewrites each value in its canonical form (absolute paths, shortest numbers).
void CheckControllers(EpisodeSpec& spec, const Provenance& provenance) {
  const Origin origin = provenance.Of("sweep.controllers");
  for (std::size_t i = 0; i < spec.sweep.controllers.size(); ++i) {
    SweepController& controller = spec.sweep.controllers[i];
    const Origin layer{origin.layer + 1, origin.file,
                       origin.prefix + "sweep.controllers[" + std::to_string(i) + "].set.",
                       origin.bases};
    std::vector<FlatEntry> entries;
    for (const auto& [key, text] : controller.set) entries.push_back({key, YAML::Load(text), 0});
    const EpisodeSpec applied = ApplyEntries(spec, entries, layer, /*check_controllers=*/false);
    for (auto& [key, text] : controller.set) text = EmitValueText(*FindKey(key), applied);
  }
}

EpisodeSpec ApplyEntries(const EpisodeSpec& base, const std::vector<FlatEntry>& entries,
                         const Origin& origin, bool check_controllers) {
  Provenance provenance(Origin{0, base.source.label(), "", BasesOf(base.source)}, &base.source);
  EpisodeSpec spec = base;
  ReadEntries(entries, origin, spec, provenance);
  FollowLevels(base, spec, provenance);
  Validate(spec, provenance);
  if (check_controllers) CheckControllers(spec, provenance);
  return spec;
}

std::string ReadSpecFile(const std::string& path) {
  std::error_code error;
  const fs::file_status status = fs::status(path, error);
  if (fs::is_directory(status)) throw InputError(path, "", "is a directory, not a spec file");
  // A FIFO would block the open and a device (/dev/zero) never end: only regular files are read.
  if (fs::exists(status) && !fs::is_regular_file(status)) {
    throw InputError(path, "", "is not a regular file (a device, FIFO or socket), not a spec file");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "", "cannot open the spec file");
  std::string text;
  std::array<char, 1 << 16> buffer;
  while (in.read(buffer.data(), buffer.size()) || in.gcount() > 0) {
    text.append(buffer.data(), static_cast<std::size_t>(in.gcount()));
    if (text.size() > kMaxSpecBytes) {
      throw InputError(path, "",
                       "is larger than " + std::to_string(kMaxSpecBytes >> 20) +
                           " MiB, too large for a spec file");
    }
  }
  return text;
}

// Counts the documents of a YAML stream through yaml-cpp's event parser, building nothing.
class DocumentCounter : public YAML::EventHandler {
 public:
  void OnDocumentStart(const YAML::Mark& mark) override { starts_.push_back(mark); }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
  void OnAlias(const YAML::Mark&, YAML::anchor_t) override {}
  void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t,
                const std::string&) override {}
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                       YAML::EmitterStyle::value) override {}
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                  YAML::EmitterStyle::value) override {}
  void OnMapEnd() override {}

  const std::vector<YAML::Mark>& starts() const { return starts_; }

 private:
  std::vector<YAML::Mark> starts_;  // where each document began
};

// `text` as one YAML document: the spec file `label`, or the value of --set `field`.
YAML::Node ParseDocument(const std::string& text, const std::string& label,
                         const std::string& field = "") {
  const auto syntax_error = [&](const YAML::Mark& mark, const std::string& problem) {
    return InputError(
        label, field,
        (field.empty() ? "YAML syntax error at line " + std::to_string(mark.line + 1) +
                             ", column " + std::to_string(mark.column + 1) + ": "
                       : "the value is not valid YAML: ") +
            problem);
  };
  try {
    // YAML::Load would read the first document and silently drop the rest, and yaml-cpp 0.7's
    // LoadAll never returns on a stray ',' (",", ",%": the parser starts an empty document at the
    // same place over and over, filling the memory): documents are counted, at most two.
    std::istringstream stream(text);
    YAML::Parser parser(stream);
    DocumentCounter counter;
    while (counter.starts().size() < 2 && parser.HandleNextDocument(counter)) {
    }
    if (counter.starts().size() == 2) {
      const YAML::Mark& second = counter.starts()[1];
      if (second.pos == counter.starts()[0].pos) {
        throw syntax_error(second,
                           "a token that starts no node (a ',' outside a [list] or {map}?)");
      }
      throw InputError(label, field,
                       std::string(field.empty() ? "holds" : "the value holds") +
                           " more than one YAML document (the second at line " +
                           std::to_string(second.line + 1) + ", after '---' or '...'); a " +
                           (field.empty() ? "spec" : "value") + " is one document");
    }
    return YAML::Load(text);
  } catch (const YAML::ParserException& error) {
    throw syntax_error(error.mark, error.msg);
  } catch (const YAML::Exception& error) {
    throw InputError(label, field, std::string("cannot read YAML: ") + error.what());
  }
}

}  // namespace

const std::string& DefaultSpecYaml() {
  // Restates the defaults that make the case; every other key keeps its EpisodeSpec default.
  static const std::string text =
      R"(# pvsim embedded default episode: the "small" case of docs/cases.md with the thesis
# camera (320x240, fy = 870 px) and target (Z* = 0.8 m), LWT-PVS, the arm in dynamic mode.
camera:
  width: 320
  height: 240
target:
  depth: 0.8
start:
  translation: [0.01, 0.01, 0.02]
  rotation_deg: [5, 5, 5]
  frame: object
  rotation: rxyz
features:
  type: lwt
motion:
  mode: dynamic
lighting:
  preset: nominal
)";
  return text;
}

std::pair<std::string, YAML::Node> ParseSetArgument(const std::string& argument) {
  const std::size_t equals = argument.find('=');
  const std::string key = Trim(argument.substr(0, equals));
  if (equals == std::string::npos || key.empty()) {
    throw InputError("--set", Trim(argument), "expected key=value, e.g. --set control.lambda=5");
  }
  return {key, ParseDocument(argument.substr(equals + 1), "--set", key)};
}

EpisodeSpec LoadSpec(const std::string& path, const std::vector<std::string>& sets,
                     const std::string& data_dir) {
  SpecSource source;
  source.path = path;
  source.sets = sets;
  if (!data_dir.empty()) source.data_dir = fs::absolute(data_dir).lexically_normal().string();
  if (!path.empty()) {
    source.directory = fs::absolute(path).parent_path().lexically_normal().string();
  }
  const std::string label = source.label();

  EpisodeSpec spec;
  spec.source = source;
  const std::vector<fs::path> default_bases =
      source.data_dir.empty() ? std::vector<fs::path>{} : std::vector<fs::path>{source.data_dir};
  Provenance provenance(Origin{0, label, "", default_bases});

  const Origin file_origin{1, label, "", path.empty() ? default_bases : BasesOf(source)};
  const YAML::Node document =
      ParseDocument(path.empty() ? DefaultSpecYaml() : ReadSpecFile(path), label);
  std::vector<FlatEntry> entries;
  Flatten(document, "", ReadContext{label, "", file_origin.bases}, entries);
  ReadEntries(entries, file_origin, spec, provenance);

  for (std::size_t i = 0; i < sets.size(); ++i) {
    const auto [key, value] = ParseSetArgument(sets[i]);
    const Origin set_origin{static_cast<int>(2 + i), "--set", "", SetBases(source.data_dir)};
    std::vector<FlatEntry> set_entries;
    Flatten(value, key, ReadContext{"--set", "", set_origin.bases}, set_entries);
    ReadEntries(set_entries, set_origin, spec, provenance);
  }

  FollowLevels(EpisodeSpec{}, spec, provenance);
  // Keys nobody set keep their defaults, read again so that they are checked and paths resolved.
  for (const KeyRow& row : KeyTable()) {
    if (provenance.IsSet(row.name)) continue;
    try {
      row.read(YAML::Load(EmitValueText(row, spec)), ReadContext{label, row.name, default_bases},
               spec);
    } catch (const InputError& error) {
      throw InputError(error.file(), error.field(),
                       error.problem() + " (the default; set " + row.name + " to change it)");
    }
  }
  Validate(spec, provenance);
  CheckControllers(spec, provenance);
  return spec;
}

EpisodeSpec ApplyOverrides(const EpisodeSpec& spec,
                           const std::map<std::string, YAML::Node>& overrides,
                           const std::string& file) {
  const Origin origin{1, file, "", SetBases(spec.source.data_dir)};
  std::vector<FlatEntry> entries;
  for (const auto& [key, value] : overrides) {
    Flatten(value, key, ReadContext{file, "", origin.bases}, entries);
  }
  EpisodeSpec result = ApplyEntries(spec, entries, origin, /*check_controllers=*/true);
  for (const auto& [key, value] : overrides)
    result.source.sets.push_back(key + "=" + FlowText(value));
  return result;
}

EpisodeSpec ApplyController(const EpisodeSpec& spec, const SweepController& controller) {
  std::string prefix = "sweep.controllers[\"" + controller.name + "\"].set.";
  for (std::size_t i = 0; i < spec.sweep.controllers.size(); ++i) {
    if (spec.sweep.controllers[i].name == controller.name) {
      prefix = "sweep.controllers[" + std::to_string(i) + "].set.";
    }
  }
  const Origin origin{1, spec.source.label(), prefix, BasesOf(spec.source)};
  std::vector<FlatEntry> entries;
  for (const auto& [key, text] : controller.set) {
    Flatten(YAML::Load(text), key, ReadContext{origin.file, prefix, origin.bases}, entries);
  }
  EpisodeSpec result = ApplyEntries(spec, entries, origin, /*check_controllers=*/false);
  result.source.controller = controller.name;
  return result;
}

std::string WriteResolvedSpec(const EpisodeSpec& spec) {
  YAML::Emitter out;
  out.SetIndent(2);
  out << YAML::BeginMap;
  std::vector<std::string> open;  // the sections currently open, outermost first
  for (const KeyRow& row : KeyTable()) {
    std::vector<std::string> parts;
    std::stringstream name(row.name);
    for (std::string part; std::getline(name, part, '.');) parts.push_back(part);
    const std::vector<std::string> sections(parts.begin(), parts.end() - 1);
    std::size_t shared = 0;
    while (shared < open.size() && shared < sections.size() && open[shared] == sections[shared]) {
      ++shared;
    }
    for (; open.size() > shared; open.pop_back()) out << YAML::EndMap;
    for (; open.size() < sections.size(); open.push_back(sections[open.size()])) {
      out << YAML::Key << sections[open.size()] << YAML::Value << YAML::BeginMap;
    }
    out << YAML::Key << parts.back() << YAML::Value;
    row.emit(out, spec);
  }
  for (; !open.empty(); open.pop_back()) out << YAML::EndMap;
  out << YAML::EndMap;
  PVSIM_THROW_UNLESS(out.good(), out.GetLastError());

  std::string header =
      "# pvsim resolved episode spec: every key, defaults filled in, paths absolute.\n";
  header += "# source: " +
            (spec.source.path.empty() ? std::string("embedded default") : spec.source.path) + "\n";
  for (const std::string& set : spec.source.sets) header += "# --set " + set + "\n";
  if (!spec.source.controller.empty()) header += "# controller: " + spec.source.controller + "\n";
  return header + out.c_str() + "\n";
}

std::string DescribeKeys() {
  const EpisodeSpec defaults;
  std::vector<std::array<std::string, 4>> lines = {{"KEY", "TYPE", "DEFAULT", "DESCRIPTION"}};
  for (const KeyRow& row : KeyTable()) {
    lines.push_back({row.name, row.type, EmitValueText(row, defaults), row.doc});
  }
  std::array<std::size_t, 3> widths = {0, 0, 0};
  for (const auto& line : lines) {
    for (std::size_t column = 0; column < widths.size(); ++column) {
      widths[column] = std::max(widths[column], line[column].size());
    }
  }
  std::string text;
  for (const auto& line : lines) {
    for (std::size_t column = 0; column < widths.size(); ++column) {
      text += line[column] + std::string(widths[column] - line[column].size() + 2, ' ');
    }
    text += line[3] + "\n";
  }
  return text;
}

}  // namespace spec
}  // namespace pvsim
