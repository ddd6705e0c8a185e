// Fuzz target of the integer codecs of the spec: one YAML value, decoded by Int and Int64 over
// several ranges; a value is accepted exactly when it is a whole decimal number inside the range,
// as an independent 128-bit reading of its digits says, and then as that number, written back as
// it was read.
#include <climits>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>

#include <yaml-cpp/yaml.h>

#include "fuzz/fuzz_support.h"
#include "spec/spec_codecs.h"

namespace {

namespace codecs = pvsim::spec::internal;

// Wide enough for every int64 and a few more digits (a GCC and clang extension).
__extension__ typedef __int128 Int128;

// The number `text` spells as optional '-' and decimal digits, or nothing; digits beyond what a
// 128-bit integer holds saturate, which is outside every range below.
std::optional<Int128> ReferenceValue(const std::string& text) {
  std::size_t i = text.empty() || text[0] != '-' ? 0 : 1;
  if (i == text.size()) return std::nullopt;
  constexpr Int128 kSaturated = static_cast<Int128>(1) << 100;
  Int128 magnitude = 0;
  for (; i < text.size(); ++i) {
    if (text[i] < '0' || text[i] > '9') return std::nullopt;
    magnitude = magnitude >= kSaturated ? kSaturated : magnitude * 10 + (text[i] - '0');
  }
  return text[0] == '-' ? -magnitude : magnitude;
}

template <typename T>
void Check(const YAML::Node& node, const codecs::Codec<T>& codec, std::int64_t min,
           std::int64_t max) {
  const codecs::ReadContext context{"run.yaml", "stop.max_iterations", {}};
  const bool plain_scalar = node.IsScalar() && node.Tag() != "tag:yaml.org,2002:str";
  const std::optional<Int128> expected =
      plain_scalar ? ReferenceValue(node.Scalar()) : std::nullopt;
  const bool in_range = expected && *expected >= min && *expected <= max;
  try {
    const T value = codec.decode(node, context);
    if (!in_range || static_cast<Int128>(value) != *expected) {
      std::fprintf(stderr, "pvsim fuzz (integer): \"%s\" read as %lld in [%lld, %lld]\n",
                   node.IsScalar() ? node.Scalar().c_str() : "(not a scalar)",
                   static_cast<long long>(value), static_cast<long long>(min),
                   static_cast<long long>(max));
      std::abort();
    }
    YAML::Emitter out;
    codec.emit(out, value);
    if (codec.decode(YAML::Load(out.c_str()), context) != value) {
      std::fprintf(stderr, "pvsim fuzz (integer): %s does not read back\n", out.c_str());
      std::abort();
    }
  } catch (const pvsim::InputError& error) {
    pvsim::fuzz::CheckRefusal(error, {"run.yaml"});
    if (in_range) {
      std::fprintf(stderr, "pvsim fuzz (integer): refused a value in range: %s\n", error.what());
      std::abort();
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > 256) return -1;  // a longer value only repeats digits
  YAML::Node node;
  try {
    node = YAML::Load(std::string(reinterpret_cast<const char*>(data), size));
  } catch (const YAML::Exception&) {
    return 0;  // the spec's own reader refuses malformed YAML (the spec target)
  }
  try {
    Check(node, codecs::Int(1, pvsim::spec::kMaxIterationCount), 1,
          pvsim::spec::kMaxIterationCount);
    Check(node, codecs::Int(1, INT_MAX), 1, INT_MAX);
    Check(node, codecs::Int(INT_MIN, INT_MAX), INT_MIN, INT_MAX);
    Check(node, codecs::Int64(0, INT64_MAX), 0, INT64_MAX);
    Check(node, codecs::Int64(INT64_MIN, INT64_MAX), INT64_MIN, INT64_MAX);
  } catch (const std::exception& error) {
    pvsim::fuzz::Unexpected("integer", error);
  }
  return 0;
}
