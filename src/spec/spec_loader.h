// Loading an EpisodeSpec from YAML and --set overrides, applying sweep controllers, and writing it
// back.
#pragma once

#include <cstddef>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "spec/episode_spec.h"

namespace pvsim {
namespace spec {

/// The embedded default spec: the "small" case of docs/cases.md, LWT-PVS in dynamic mode, nominal
/// lighting.
const std::string& DefaultSpecYaml();

/// The largest spec file LoadSpec reads (bytes). Real specs are a few kB; YAML parsing takes about
/// 2 s per MB, so that a larger bound would let one file keep pvsim busy for many seconds.
inline constexpr std::size_t kMaxSpecBytes = std::size_t{1} << 20;

/// Loads a spec: the YAML file at `path` (empty: the embedded default), then each "key=value" of
/// `sets` in order, every other key defaulted. Relative paths resolve against the spec file's
/// directory, then `data_dir` (for --set: the working directory, then `data_dir`) and must exist;
/// the result holds absolute paths and records its source.
/// @throws InputError naming the file ("--set" for overrides), the dotted field and the problem;
/// also when the file is not a regular file (FIFO, device) or holds more than kMaxSpecBytes.
EpisodeSpec LoadSpec(const std::string& path, const std::vector<std::string>& sets,
                     const std::string& data_dir);

/// Splits one --set argument "a.b=value" into the key and its value read as YAML.
/// @throws InputError("--set", argument, ...) without '=' or when the value is not YAML.
std::pair<std::string, YAML::Node> ParseSetArgument(const std::string& argument);

/// `spec` with `overrides` (dotted key or section → YAML value) applied and everything
/// re-validated. Relative paths resolve against the working directory, then the spec's data
/// directory. When features.levels changes and the subbands (weights) were the full default set,
/// they follow it.
/// @throws InputError(file, key, problem).
EpisodeSpec ApplyOverrides(const EpisodeSpec& spec,
                           const std::map<std::string, YAML::Node>& overrides,
                           const std::string& file = "--set");

/// `spec` with the `set` of one of its sweep controllers applied (checked already at load).
EpisodeSpec ApplyController(const EpisodeSpec& spec, const SweepController& controller);

/// The resolved spec as YAML: every key with its value, in table order; loading it gives an equal
/// spec.
std::string WriteResolvedSpec(const EpisodeSpec& spec);

/// The key table as text, one key per line: dotted name, type and constraint, default, description.
std::string DescribeKeys();

}  // namespace spec
}  // namespace pvsim
