// The one table of spec keys (name, type, default, constraint, doc) and the YAML walk that finds
// them.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "spec/episode_spec.h"
#include "spec/spec_codecs.h"

namespace pvsim {
namespace spec {
namespace internal {

/// One spec key: its dotted name, how to read, write and compare it. The default is EpisodeSpec{}'s
/// value.
struct KeyRow {
  std::string name;  // dotted, equal to the member path in EpisodeSpec, e.g. "control.lambda"
  std::string type;  // readable type and constraint, e.g. "number > 0"
  std::string doc;   // one line, with units
  /// Reads the key's value from `node` into `spec`; throws InputError through `context`.
  std::function<void(const YAML::Node& node, const ReadContext& context, EpisodeSpec& spec)> read;
  /// Writes the key's value of `spec` as one YAML value.
  std::function<void(YAML::Emitter& out, const EpisodeSpec& spec)> emit;
  /// True when both specs hold the same value for this key.
  std::function<bool(const EpisodeSpec& a, const EpisodeSpec& b)> equal;
};

/// Every key, grouped by section in the order the resolved spec lists them.
const std::vector<KeyRow>& KeyTable();

/// The row of a dotted key, or nullptr.
const KeyRow* FindKey(const std::string& name);

/// True when `name` is a section (a strict dotted prefix of some key), e.g. "lighting.randomize".
bool IsSection(const std::string& name);

/// The "did you mean" text for an unknown dotted key: " (did you mean control.lambda?)" or "".
std::string SuggestKey(const std::string& name);

/// One leaf value found in a YAML document: its dotted key, the value, and its line (1-based, 0
/// unknown).
struct FlatEntry {
  std::string key;
  YAML::Node value;
  int line = 0;
};

/// Collects the leaf keys of `node`, found at dotted `path` ("" = the document root), into
/// `entries`. Maps may nest sections or use dotted keys. Errors name context.file and context.field
/// + the key: unknown keys (with a suggestion), duplicates, and sections that are not maps.
void Flatten(const YAML::Node& node, const std::string& path, const ReadContext& context,
             std::vector<FlatEntry>& entries);

/// The value of one key of `spec` as flow-style YAML text.
std::string EmitValueText(const KeyRow& row, const EpisodeSpec& spec);

}  // namespace internal
}  // namespace spec
}  // namespace pvsim
