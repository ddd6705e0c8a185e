// Codecs of spec values: strict type and range checks with "file: field: problem" errors, and
// writers.
#include "spec/spec_codecs.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <set>

#include "core/errors.h"

namespace pvsim {
namespace spec {
namespace internal {
namespace {

/// True when `text` reads entirely as a decimal or YAML special number.
bool ParsesAsNumber(const std::string& text) {
  if (text == ".inf" || text == "+.inf" || text == "-.inf" || text == ".nan") return true;
  if (text.empty()) return false;
  char* end = nullptr;
  std::strtod(text.c_str(), &end);
  return end == text.c_str() + text.size();
}

// `!!str 320` is the string "320": YAML's explicit tag outranks how the text looks.
bool TaggedAsString(const YAML::Node& node) { return node.Tag() == "tag:yaml.org,2002:str"; }

/// The number held by a scalar node, or nothing when it is not a number.
std::optional<double> AsNumber(const YAML::Node& node) {
  if (!node.IsScalar() || node.Scalar().empty() || TaggedAsString(node)) return std::nullopt;
  try {
    return node.as<double>();
  } catch (const YAML::Exception&) {
    return std::nullopt;
  }
}

std::string DescribeIntRange(std::int64_t min, std::int64_t max) {
  if (max == std::numeric_limits<std::int64_t>::max()) return ">= " + std::to_string(min);
  return "in [" + std::to_string(min) + ", " + std::to_string(max) + "]";
}

// `text` cut to 80 bytes and on one line, so that an error quoting a value stays one short line
// whatever the value (a list of a million items, a block of text).
std::string OneShortLine(const std::string& text) {
  constexpr std::size_t kMaxBytes = 80;
  std::size_t cut = std::min(text.size(), kMaxBytes);
  while (cut > 0 && cut < text.size() && (static_cast<unsigned char>(text[cut]) & 0xC0) == 0x80) {
    --cut;  // not inside a UTF-8 sequence
  }
  std::string line;
  for (std::size_t i = 0; i < cut; ++i) line += text[i] == '\n' ? "\\n" : text.substr(i, 1);
  return cut < text.size() ? line + "..." : line;
}

}  // namespace

void ReadContext::Fail(const std::string& problem) const { throw InputError(file, field, problem); }

ReadContext ReadContext::Child(const std::string& suffix) const {
  ReadContext child = *this;
  child.field += suffix;
  return child;
}

std::string Limits::Describe() const {
  const bool has_lo = std::isfinite(lo);
  const bool has_hi = std::isfinite(hi);
  if (has_lo && has_hi) {
    return std::string("in ") + (lo_open ? "(" : "[") + FormatNumber(lo) + ", " + FormatNumber(hi) +
           (hi_open ? ")" : "]");
  }
  if (has_lo) return (lo_open ? "> " : ">= ") + FormatNumber(lo);
  if (has_hi) return (hi_open ? "< " : "<= ") + FormatNumber(hi);
  return "";
}

bool Limits::Contains(double value) const {
  const bool above = lo_open ? value > lo : value >= lo;
  const bool below = hi_open ? value < hi : value <= hi;
  return above && below;
}

std::string Echo(const YAML::Node& node) {
  if (!node.IsDefined() || node.IsNull()) return "nothing";
  if (node.IsScalar()) {
    const std::string& text = node.Scalar();
    const bool plain = node.Tag() != "!" && !TaggedAsString(node);
    if (plain && (ParsesAsNumber(text) || text == "true" || text == "false")) {
      return OneShortLine(text);
    }
    std::string quoted = "\"";
    for (const char c : text) {
      if (c == '"' || c == '\\') quoted += '\\';
      quoted += c;
    }
    return OneShortLine(quoted + "\"");
  }
  // Only the first items of a long list are emitted: emitting two million takes seconds.
  constexpr std::size_t kMaxItems = 16;
  YAML::Emitter out;
  out.SetSeqFormat(YAML::Flow);
  out.SetMapFormat(YAML::Flow);
  if (node.IsSequence() && node.size() > kMaxItems) {
    YAML::Node head(YAML::NodeType::Sequence);  // a new node: assigning to a copy would alias
    for (std::size_t i = 0; i < kMaxItems; ++i) head.push_back(node[i]);
    head.push_back("...");
    out << head;
  } else {
    out << node;
  }
  return OneShortLine(out.c_str());
}

std::string FormatNumber(double value) {
  if (std::isnan(value)) return ".nan";
  if (std::isinf(value)) return value > 0 ? ".inf" : "-.inf";
  char buffer[40];
  for (int precision = 15; precision <= 17; ++precision) {
    std::snprintf(buffer, sizeof(buffer), "%.*g", precision, value);
    if (std::strtod(buffer, nullptr) == value) break;
  }
  return buffer;
}

std::size_t EditDistance(std::string_view a, std::string_view b) {
  // d[i][j]: distance between the first i characters of a and the first j of b.
  std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
  for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) {
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
      }
    }
  }
  return d[a.size()][b.size()];
}

std::optional<std::string> Suggest(std::string_view word,
                                   const std::vector<std::string>& candidates) {
  const std::size_t threshold = std::max<std::size_t>(1, std::min<std::size_t>(3, word.size() / 3));
  std::optional<std::string> best;
  std::size_t best_distance = threshold + 1;
  for (const std::string& candidate : candidates) {
    const std::size_t distance = EditDistance(word, candidate);
    if (distance < best_distance) {
      best_distance = distance;
      best = candidate;
    }
  }
  return best;
}

void EmitNumber(YAML::Emitter& out, double value) { out << FormatNumber(value); }

void EmitNumbers(YAML::Emitter& out, const std::vector<double>& values) {
  out << YAML::Flow << YAML::BeginSeq;
  for (const double value : values) EmitNumber(out, value);
  out << YAML::EndSeq;
}

double DecodeNumber(const YAML::Node& node, const ReadContext& context, const Limits& limits,
                    bool allow_infinite) {
  const std::optional<double> value = AsNumber(node);
  if (!value || std::isnan(*value)) context.Fail("expected a number, got " + Echo(node));
  if (std::isinf(*value) && !allow_infinite) context.Fail("must be finite, got " + Echo(node));
  if (!limits.Contains(*value))
    context.Fail("must be " + limits.Describe() + ", got " + Echo(node));
  return *value;
}

std::vector<double> DecodeNumbers(const YAML::Node& node, const ReadContext& context, int size,
                                  const Limits& limits) {
  const std::string expected = size >= 0
                                   ? "expected a list of " + std::to_string(size) + " numbers, got "
                                   : std::string("expected a non-empty list of numbers, got ");
  if (!node.IsSequence() || node.size() == 0 ||
      (size >= 0 && node.size() != static_cast<std::size_t>(size))) {
    context.Fail(expected + Echo(node));
  }
  std::vector<double> values;
  for (std::size_t i = 0; i < node.size(); ++i) {
    const std::optional<double> value = AsNumber(node[i]);
    if (!value || !std::isfinite(*value)) context.Fail(expected + Echo(node));
    values.push_back(DecodeNumber(node[i], context.Child("[" + std::to_string(i) + "]"), limits));
  }
  return values;
}

Codec<std::int64_t> Int64(std::int64_t min, std::int64_t max) {
  Codec<std::int64_t> codec;
  codec.type = "integer " + DescribeIntRange(min, max);
  codec.decode = [min, max](const YAML::Node& node, const ReadContext& context) {
    std::int64_t value = 0;
    const std::string text =
        node.IsScalar() && !TaggedAsString(node) ? node.Scalar() : std::string();
    const char* first = text.data();
    const char* last = text.data() + text.size();
    const auto [end, error] = std::from_chars(first, last, value);
    const bool whole_text = !text.empty() && end == last;
    // Digits beyond int64 are a number out of range, not something other than an integer.
    if (whole_text && error == std::errc::result_out_of_range) {
      context.Fail("must be " + DescribeIntRange(min, max) + ", got " + Echo(node));
    }
    if (!whole_text || error != std::errc()) {
      context.Fail("expected an integer, got " + Echo(node));
    }
    if (value < min || value > max) {
      context.Fail("must be " + DescribeIntRange(min, max) + ", got " + text);
    }
    return value;
  };
  codec.emit = [](YAML::Emitter& out, const std::int64_t& value) { out << std::to_string(value); };
  return codec;
}

Codec<int> Int(int min, int max) {
  // The range is checked on the int64 value, so that 2^32 + 1 is refused, not read as 1.
  const Codec<std::int64_t> wide = Int64(min, max);
  Codec<int> codec;
  codec.type = wide.type;
  codec.decode = [wide](const YAML::Node& node, const ReadContext& context) {
    return static_cast<int>(wide.decode(node, context));
  };
  codec.emit = [](YAML::Emitter& out, const int& value) { out << std::to_string(value); };
  return codec;
}

Codec<double> Real(const Limits& limits) {
  Codec<double> codec;
  codec.type = "number";
  if (!limits.Describe().empty()) codec.type += " " + limits.Describe();
  codec.decode = [limits](const YAML::Node& node, const ReadContext& context) {
    return DecodeNumber(node, context, limits);
  };
  codec.emit = [](YAML::Emitter& out, const double& value) { EmitNumber(out, value); };
  return codec;
}

Codec<bool> Bool() {
  Codec<bool> codec;
  codec.type = "true|false";
  codec.decode = [](const YAML::Node& node, const ReadContext& context) {
    if (node.IsScalar() && !TaggedAsString(node)) {
      try {
        return node.as<bool>();
      } catch (const YAML::Exception&) {
      }
    }
    context.Fail("expected true or false, got " + Echo(node));
  };
  codec.emit = [](YAML::Emitter& out, const bool& value) { out << (value ? "true" : "false"); };
  return codec;
}

Codec<std::string> Name() {
  Codec<std::string> codec;
  codec.type = "non-empty string";
  codec.decode = [](const YAML::Node& node, const ReadContext& context) {
    if (!node.IsScalar() || node.Scalar().empty()) {
      context.Fail("expected a non-empty string, got " + Echo(node));
    }
    return node.Scalar();
  };
  codec.emit = [](YAML::Emitter& out, const std::string& value) {
    out << YAML::DoubleQuoted << value;
  };
  return codec;
}

Codec<std::string> ExistingFile() {
  Codec<std::string> codec;
  codec.type = "path of an existing file";
  codec.decode = [](const YAML::Node& node, const ReadContext& context) {
    if (!node.IsScalar() || node.Scalar().empty()) {
      context.Fail("expected a file path, got " + Echo(node));
    }
    const std::filesystem::path path(node.Scalar());
    std::vector<std::filesystem::path> tried;
    if (path.is_absolute() || context.path_bases.empty()) {
      tried.push_back(std::filesystem::absolute(path));
    } else {
      for (const std::filesystem::path& base : context.path_bases) {
        tried.push_back(std::filesystem::absolute(base / path));
      }
    }
    std::string tried_text;
    for (const std::filesystem::path& candidate : tried) {
      const std::filesystem::path normal = candidate.lexically_normal();
      std::error_code error;
      const std::filesystem::file_status status = std::filesystem::status(normal, error);
      if (error == std::errc::too_many_symbolic_link_levels) {
        context.Fail(normal.string() + " is a loop of symbolic links");  // not "file not found"
      }
      if (std::filesystem::is_regular_file(status)) {
        if (std::filesystem::file_size(normal, error) > kMaxInputFileBytes) {
          context.Fail(normal.string() + " is larger than " +
                       std::to_string(kMaxInputFileBytes >> 20) + " MiB");
        }
        return normal.string();
      }
      // A folder, FIFO, device or socket is there but is no file to read (/dev/zero never ends).
      if (std::filesystem::exists(status)) {
        context.Fail(normal.string() + " is not a regular file (a folder, FIFO, device or socket)");
      }
      tried_text += (tried_text.empty() ? "" : ", ") + normal.string();
    }
    context.Fail("file not found: " + Echo(node) + " (tried " + tried_text + ")");
  };
  codec.emit = [](YAML::Emitter& out, const std::string& value) {
    out << YAML::DoubleQuoted << value;
  };
  return codec;
}

Codec<std::string> OptionalExistingFile() {
  Codec<std::string> codec = ExistingFile();
  codec.type += ", or \"\" for none";
  codec.decode = [file = codec.decode](const YAML::Node& node, const ReadContext& context) {
    if (node.IsNull() || (node.IsScalar() && node.Scalar().empty())) return std::string();
    return file(node, context);
  };
  return codec;
}

Codec<Eigen::Vector3d> Vector3() {
  Codec<Eigen::Vector3d> codec;
  codec.type = "[x, y, z]";
  codec.decode = [](const YAML::Node& node, const ReadContext& context) {
    const std::vector<double> values = DecodeNumbers(node, context, 3, Limits::Any());
    return Eigen::Vector3d(values[0], values[1], values[2]);
  };
  codec.emit = [](YAML::Emitter& out, const Eigen::Vector3d& value) {
    EmitNumbers(out, {value.x(), value.y(), value.z()});
  };
  return codec;
}

Codec<std::array<double, 5>> Distortion() {
  Codec<std::array<double, 5>> codec;
  codec.type = "[k1, k2, p1, p2, k3]";
  codec.decode = [](const YAML::Node& node, const ReadContext& context) {
    const std::vector<double> values = DecodeNumbers(node, context, 5, Limits::Any());
    std::array<double, 5> coefficients{};
    std::copy(values.begin(), values.end(), coefficients.begin());
    return coefficients;
  };
  codec.emit = [](YAML::Emitter& out, const std::array<double, 5>& value) {
    EmitNumbers(out, std::vector<double>(value.begin(), value.end()));
  };
  return codec;
}

Codec<Range> RangeOf(const Limits& limits) {
  Codec<Range> codec;
  codec.type = "[min, max]";
  if (!limits.Describe().empty()) codec.type += ", each " + limits.Describe();
  codec.decode = [limits](const YAML::Node& node, const ReadContext& context) {
    if (!node.IsSequence() || node.size() != 2 || !AsNumber(node[0]) || !AsNumber(node[1])) {
      context.Fail("expected a list [min, max] of 2 numbers, got " + Echo(node));
    }
    Range range;
    range.min = DecodeNumber(node[0], context.Child("[0]"), limits);
    range.max = DecodeNumber(node[1], context.Child("[1]"), limits);
    if (range.min > range.max) context.Fail("min must be <= max, got " + Echo(node));
    return range;
  };
  codec.emit = [](YAML::Emitter& out, const Range& value) {
    EmitNumbers(out, {value.min, value.max});
  };
  return codec;
}

std::optional<vision::Subband> ParseSubband(std::string_view text) {
  if (text.size() < 2) return std::nullopt;
  const std::optional<vision::SubbandKind> kind = ParseEnum<vision::SubbandKind>(text.substr(0, 1));
  if (!kind) return std::nullopt;
  int level = 0;
  const char* first = text.data() + 1;
  const char* last = text.data() + text.size();
  const auto [end, error] = std::from_chars(first, last, level);
  // Only the canonical spelling ("H1", not "H01", "H+1" or "h1") names a subband.
  if (error != std::errc() || end != last || level < 1 || text[1] == '0') return std::nullopt;
  return vision::Subband{*kind, level};
}

Codec<std::vector<vision::Subband>> Subbands() {
  using vision::Subband;
  Codec<std::vector<Subband>> codec;
  codec.type = "list of subbands A<J>, H<j>, V<j>, D<j>";
  codec.decode = [](const YAML::Node& node, const ReadContext& context) {
    if (!node.IsSequence() || node.size() == 0) {
      context.Fail("expected a non-empty list of subband names (A2, H1, V1, D1, ...), got " +
                   Echo(node));
    }
    std::vector<Subband> subbands;
    for (std::size_t i = 0; i < node.size(); ++i) {
      const ReadContext item = context.Child("[" + std::to_string(i) + "]");
      const std::optional<Subband> subband =
          node[i].IsScalar() ? ParseSubband(node[i].Scalar()) : std::nullopt;
      if (!subband) {
        item.Fail("must be a subband name (A<J>, H<j>, V<j> or D<j>, e.g. H1), got " +
                  Echo(node[i]));
      }
      if (std::find(subbands.begin(), subbands.end(), *subband) != subbands.end()) {
        item.Fail("duplicate subband " + vision::SubbandName(*subband));
      }
      subbands.push_back(*subband);
    }
    return subbands;
  };
  codec.emit = [](YAML::Emitter& out, const std::vector<Subband>& value) {
    out << YAML::Flow << YAML::BeginSeq;
    for (const Subband& subband : value) out << vision::SubbandName(subband);
    out << YAML::EndSeq;
  };
  return codec;
}

Codec<std::vector<double>> Numbers(const Limits& limits) {
  Codec<std::vector<double>> codec;
  codec.type = "list of numbers";
  if (!limits.Describe().empty()) codec.type += " " + limits.Describe();
  codec.decode = [limits](const YAML::Node& node, const ReadContext& context) {
    return DecodeNumbers(node, context, -1, limits);
  };
  codec.emit = [](YAML::Emitter& out, const std::vector<double>& value) {
    EmitNumbers(out, value);
  };
  return codec;
}

namespace {

// The keys of one lighting change, in the order they are written.
const std::vector<std::string>& ChangeKeys() {
  static const std::vector<std::string> keys = {"light", "field", "kind", "start",     "end",
                                                "value", "from",  "to",   "amplitude", "period"};
  return keys;
}

// The keys a change of each kind takes, beyond light, field and kind; the first ones are required.
struct KindKeys {
  std::vector<std::string> required;
  std::vector<std::string> optional;
};
KindKeys KeysOfKind(ChangeKind kind) {
  switch (kind) {
    case ChangeKind::kStep:
      return {{"value"}, {"start"}};
    case ChangeKind::kRamp:
      return {{"end", "from", "to"}, {"start"}};
    case ChangeKind::kSine:
      return {{"amplitude", "period"}, {"start", "end"}};
  }
  PVSIM_THROW_UNLESS(false, static_cast<int>(kind));
}

// Limits of a field's values (`value`, `from`, `to`).
Limits ValueLimits(LightField field) {
  if (IsColourLightField(field) || field == LightField::kAttenuation ||
      field == LightField::kExponent) {
    return Limits::NonNegative();
  }
  if (field == LightField::kCutoff) return Limits::Closed(0.0, 180.0);
  return Limits::Any();
}

std::vector<double> DecodeLightValue(const YAML::Node& node, const ReadContext& context,
                                     LightField field, bool is_amplitude) {
  if (IsBooleanLightField(field)) {
    if (node.IsScalar() && (node.Scalar() == "0" || node.Scalar() == "1")) {
      return {node.Scalar() == "1" ? 1.0 : 0.0};
    }
    return {Bool().decode(node, context) ? 1.0 : 0.0};
  }
  const Limits limits = is_amplitude
                            ? (IsColourLightField(field) ? Limits::NonNegative() : Limits::Any())
                            : ValueLimits(field);
  if (LightFieldSize(field) == 1) return {DecodeNumber(node, context, limits)};
  std::vector<double> values = DecodeNumbers(node, context, 3, limits);
  if (field == LightField::kDir && !is_amplitude && values[0] == 0.0 && values[1] == 0.0 &&
      values[2] == 0.0) {
    context.Fail("a light direction must not be zero");
  }
  return values;
}

void EmitLightValue(YAML::Emitter& out, LightField field, const std::vector<double>& values) {
  if (IsBooleanLightField(field)) {
    out << (values.at(0) != 0.0 ? "true" : "false");
  } else if (LightFieldSize(field) == 1) {
    EmitNumber(out, values.at(0));
  } else {
    EmitNumbers(out, values);
  }
}

// The keys of one change, each once and each a key changes take.
std::map<std::string, YAML::Node> ChangeEntries(const YAML::Node& node,
                                                const ReadContext& context) {
  if (!node.IsMap()) {
    context.Fail("expected a map {light, field, kind, start, ...}, got " + Echo(node));
  }
  std::map<std::string, YAML::Node> entries;
  for (const auto& entry : node) {
    const std::string key = entry.first.IsScalar() ? entry.first.Scalar() : Echo(entry.first);
    const ReadContext child = context.Child("." + key);
    if (std::find(ChangeKeys().begin(), ChangeKeys().end(), key) == ChangeKeys().end()) {
      const auto suggestion = Suggest(key, ChangeKeys());
      child.Fail(
          "unknown key" + (suggestion ? " (did you mean " + *suggestion + "?)" : std::string()) +
          "; a change takes light, field, kind, start, end, value, from, to, amplitude, period");
    }
    if (!entries.emplace(key, entry.second).second) child.Fail("duplicate key");
  }
  for (const char* key : {"light", "field", "kind"}) {
    if (entries.count(key) == 0) {
      context.Child(std::string(".") + key)
          .Fail("missing (every change needs light, field and kind)");
    }
  }
  return entries;
}

// Every key a change of `kind` needs is there, and none it does not use.
void CheckKindKeys(const std::map<std::string, YAML::Node>& entries, ChangeKind kind,
                   const ReadContext& context) {
  const std::string kind_name = ToString(kind);
  const KindKeys kind_keys = KeysOfKind(kind);
  std::string takes = "light, field, kind";
  for (const auto* list : {&kind_keys.required, &kind_keys.optional}) {
    for (const std::string& key : *list) takes += ", " + key;
  }
  for (const auto& [key, value] : entries) {
    const bool common = key == "light" || key == "field" || key == "kind";
    const bool used = std::find(kind_keys.required.begin(), kind_keys.required.end(), key) !=
                          kind_keys.required.end() ||
                      std::find(kind_keys.optional.begin(), kind_keys.optional.end(), key) !=
                          kind_keys.optional.end();
    if (!common && !used) {
      context.Child("." + key).Fail("not used by a " + kind_name + " change (it takes " + takes +
                                    ")");
    }
  }
  for (const std::string& key : kind_keys.required) {
    if (entries.count(key) == 0) {
      context.Child("." + key).Fail("missing (a " + kind_name + " change takes " + takes + ")");
    }
  }
}

// The times and values of `change` (light, field and kind already read) from its entries.
void DecodeChangeValues(std::map<std::string, YAML::Node>& entries, const ReadContext& context,
                        LightChange& change) {
  if (entries.count("start")) {
    change.start = DecodeNumber(entries["start"], context.Child(".start"), Limits::NonNegative());
  }
  if (entries.count("end")) {
    const ReadContext end_context = context.Child(".end");
    change.end = DecodeNumber(entries["end"], end_context, Limits::Any(),
                              /*allow_infinite=*/change.kind == ChangeKind::kSine);
    if (!(change.end > change.start)) {
      end_context.Fail(std::string("a ") + ToString(change.kind) +
                       " ending before it starts: must be > start (" + FormatNumber(change.start) +
                       "), got " + Echo(entries["end"]));
    }
  }
  if (change.kind != ChangeKind::kSine && change.kind != ChangeKind::kRamp) {
    change.end = std::numeric_limits<double>::infinity();
  }
  if (entries.count("value")) {
    change.value = DecodeLightValue(entries["value"], context.Child(".value"), change.field, false);
  }
  if (entries.count("from")) {
    change.from = DecodeLightValue(entries["from"], context.Child(".from"), change.field, false);
  }
  if (entries.count("to")) {
    change.to = DecodeLightValue(entries["to"], context.Child(".to"), change.field, false);
  }
  if (entries.count("amplitude")) {
    change.amplitude =
        DecodeLightValue(entries["amplitude"], context.Child(".amplitude"), change.field, true);
  }
  if (entries.count("period")) {
    change.period = DecodeNumber(entries["period"], context.Child(".period"), Limits::Positive());
  }
}

LightChange DecodeChange(const YAML::Node& node, const ReadContext& context) {
  std::map<std::string, YAML::Node> entries = ChangeEntries(node, context);
  LightChange change;
  change.light = Name().decode(entries["light"], context.Child(".light"));
  change.field = Enum<LightField>().decode(entries["field"], context.Child(".field"));
  change.kind = Enum<ChangeKind>().decode(entries["kind"], context.Child(".kind"));
  if (IsBooleanLightField(change.field) && change.kind != ChangeKind::kStep) {
    context.Child(".kind").Fail(std::string("must be step for the on/off field ") +
                                ToString(change.field) + ", got " + ToString(change.kind));
  }
  CheckKindKeys(entries, change.kind, context);
  DecodeChangeValues(entries, context, change);
  return change;
}

void EmitChange(YAML::Emitter& out, const LightChange& change) {
  out << YAML::Flow << YAML::BeginMap;
  out << YAML::Key << "light" << YAML::Value << YAML::DoubleQuoted << change.light;
  out << YAML::Key << "field" << YAML::Value << ToString(change.field);
  out << YAML::Key << "kind" << YAML::Value << ToString(change.kind);
  out << YAML::Key << "start" << YAML::Value;
  EmitNumber(out, change.start);
  switch (change.kind) {
    case ChangeKind::kStep:
      out << YAML::Key << "value" << YAML::Value;
      EmitLightValue(out, change.field, change.value);
      break;
    case ChangeKind::kRamp:
      out << YAML::Key << "end" << YAML::Value;
      EmitNumber(out, change.end);
      out << YAML::Key << "from" << YAML::Value;
      EmitLightValue(out, change.field, change.from);
      out << YAML::Key << "to" << YAML::Value;
      EmitLightValue(out, change.field, change.to);
      break;
    case ChangeKind::kSine:
      out << YAML::Key << "end" << YAML::Value;
      EmitNumber(out, change.end);
      out << YAML::Key << "amplitude" << YAML::Value;
      EmitLightValue(out, change.field, change.amplitude);
      out << YAML::Key << "period" << YAML::Value;
      EmitNumber(out, change.period);
      break;
  }
  out << YAML::EndMap;
}

}  // namespace

Codec<std::vector<LightChange>> LightChanges() {
  Codec<std::vector<LightChange>> codec;
  codec.type = "list of {light, field, kind: step|ramp|sine, start, ...}";
  codec.decode = [](const YAML::Node& node, const ReadContext& context) {
    std::vector<LightChange> changes;
    if (node.IsNull()) return changes;
    if (!node.IsSequence()) context.Fail("expected a list of changes, got " + Echo(node));
    for (std::size_t i = 0; i < node.size(); ++i) {
      changes.push_back(DecodeChange(node[i], context.Child("[" + std::to_string(i) + "]")));
    }
    return changes;
  };
  codec.emit = [](YAML::Emitter& out, const std::vector<LightChange>& value) {
    if (value.empty()) {
      out << YAML::Flow << YAML::BeginSeq << YAML::EndSeq;
      return;
    }
    out << YAML::Block << YAML::BeginSeq;
    for (const LightChange& change : value) EmitChange(out, change);
    out << YAML::EndSeq;
  };
  return codec;
}

}  // namespace internal
}  // namespace spec
}  // namespace pvsim
