// Typed readers/writers of spec values (codecs), the error context they report through, and text
// helpers.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "spec/episode_spec.h"

namespace pvsim {
namespace spec {
namespace internal {

/// Where a value being read comes from: the file label and dotted field of errors, and path bases.
struct ReadContext {
  std::string file;   // "run.yaml", "--set" or "<default>"
  std::string field;  // dotted key, with [i] for list items
  std::vector<std::filesystem::path>
      path_bases;  // relative paths are tried against these, in order

  /// Throws InputError(file, field, problem).
  [[noreturn]] void Fail(const std::string& problem) const;
  /// The same context for a part of the value: field + suffix (".end", "[2]").
  ReadContext Child(const std::string& suffix) const;
};

/// Reads a T from YAML (checking type and constraint, throwing through the context) and writes it
/// back.
template <typename T>
struct Codec {
  std::string type;  // one-line description for the key listing, e.g. "number > 0"
  std::function<T(const YAML::Node&, const ReadContext&)> decode;
  std::function<void(YAML::Emitter&, const T&)> emit;
};

/// Allowed interval of a number; open or closed at each end.
struct Limits {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;
  bool hi_open = false;

  static Limits Any() { return {}; }
  static Limits Positive() { return {0.0, std::numeric_limits<double>::infinity(), true, false}; }
  static Limits NonNegative() {
    return {0.0, std::numeric_limits<double>::infinity(), false, false};
  }
  static Limits Closed(double lo, double hi) { return {lo, hi, false, false}; }
  static Limits AboveAtMost(double lo, double hi) { return {lo, hi, true, false}; }

  /// The constraint as text: "> 0", ">= 0", "in [1, 5]", "in (0, 0.002]", or "" when unbounded.
  std::string Describe() const;
  /// True when `value` lies in the interval.
  bool Contains(double value) const;
};

/// The offending value as quoted in messages: numbers bare, strings quoted, collections in flow
/// YAML.
std::string Echo(const YAML::Node& node);

/// The shortest decimal text that reads back as exactly `value` (".inf" for infinity).
std::string FormatNumber(double value);

/// Optimal-string-alignment edit distance (insertions, deletions, substitutions, transpositions).
std::size_t EditDistance(std::string_view a, std::string_view b);

/// The candidate closest to `word` if it is close enough to be a likely typo.
std::optional<std::string> Suggest(std::string_view word,
                                   const std::vector<std::string>& candidates);

/// Writes a number as FormatNumber does.
void EmitNumber(YAML::Emitter& out, double value);
/// Writes a list of numbers in flow style.
void EmitNumbers(YAML::Emitter& out, const std::vector<double>& values);

/// Reads one finite number (or ±inf when `allow_infinite`) within `limits`.
double DecodeNumber(const YAML::Node& node, const ReadContext& context, const Limits& limits,
                    bool allow_infinite = false);

/// Reads a list of `size` numbers within `limits` (size < 0: any non-empty length).
std::vector<double> DecodeNumbers(const YAML::Node& node, const ReadContext& context, int size,
                                  const Limits& limits);

/// A whole number in [min, max].
Codec<std::int64_t> Int64(std::int64_t min, std::int64_t max);
/// A whole number in [min, max] that fits an int.
Codec<int> Int(int min, int max);
/// A finite number within `limits`.
Codec<double> Real(const Limits& limits);
/// true or false.
Codec<bool> Bool();
/// A non-empty string.
Codec<std::string> Name();
/// The largest scene, arm or texture file a spec may name (the scene's MJCF, an imported arm's, an
/// image): each is read whole.
inline constexpr std::uintmax_t kMaxInputFileBytes = std::uintmax_t{64} << 20;

/// A regular file of at most kMaxInputFileBytes that must exist; relative paths are tried against
/// the context's bases; yields an absolute path.
Codec<std::string> ExistingFile();
/// ExistingFile, or empty ("" or null) for none.
Codec<std::string> OptionalExistingFile();
/// A list of 3 finite numbers.
Codec<Eigen::Vector3d> Vector3();
/// A list of 5 finite numbers (a lens's distortion coefficients k1, k2, p1, p2, k3).
Codec<std::array<double, 5>> Distortion();
/// A list [min, max] with min <= max, both within `limits`.
Codec<Range> RangeOf(const Limits& limits);
/// The subband a spec names ("A2", "H1"; not "h1" or "H01"), or nothing.
std::optional<vision::Subband> ParseSubband(std::string_view text);
/// A non-empty list of distinct subband names (A2, H1, ...); their levels are checked against the
/// spec.
Codec<std::vector<vision::Subband>> Subbands();
/// A non-empty list of numbers within `limits`.
Codec<std::vector<double>> Numbers(const Limits& limits);
/// A list of lighting changes (docs/method.md#lighting), each a map checked field by field.
Codec<std::vector<LightChange>> LightChanges();

/// One of the spec strings of E.
template <typename E>
Codec<E> Enum() {
  std::string choices;
  for (const char* name : EnumNames<E>::kNames)
    choices += (choices.empty() ? "" : "|") + std::string(name);
  Codec<E> codec;
  codec.type = "one of " + choices;
  codec.decode = [choices](const YAML::Node& node, const ReadContext& context) {
    if (node.IsScalar()) {
      if (const std::optional<E> value = ParseEnum<E>(node.Scalar())) return *value;
    }
    std::string problem = "must be one of " + choices + ", got " + Echo(node);
    if (node.IsScalar()) {
      const std::vector<std::string> names(EnumNames<E>::kNames.begin(),
                                           EnumNames<E>::kNames.end());
      if (const auto suggestion = Suggest(node.Scalar(), names)) {
        problem += " (did you mean " + *suggestion + "?)";
      }
    }
    context.Fail(problem);
  };
  codec.emit = [](YAML::Emitter& out, const E& value) { out << ToString(value); };
  return codec;
}

}  // namespace internal
}  // namespace spec
}  // namespace pvsim
