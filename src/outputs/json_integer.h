// Exact integer reads from pvsim's JSON files (sweep.json, trials.jsonl): nlohmann's get<int>()
// truncates 2.5, wraps 4294967297 to 1 and is undefined behaviour for 1e300.
#pragma once

#include <cstdint>
#include <limits>
#include <string>

#include <nlohmann/json.hpp>

#include "core/errors.h"

namespace pvsim::outputs {

/// `value` as a T when it is a JSON integer that T holds exactly.
/// @throws InputError(file, field, problem) for any other value (2.5, 1e300, 2^31 for an int,
/// "3").
template <typename T>
T ExactJsonInteger(const nlohmann::json& value, const std::string& file, const std::string& field) {
  static_assert(std::numeric_limits<T>::is_integer && std::numeric_limits<T>::is_signed);
  const auto lowest = static_cast<std::int64_t>(std::numeric_limits<T>::lowest());
  const auto highest = static_cast<std::int64_t>(std::numeric_limits<T>::max());
  const std::string range = "an integer in [" + std::to_string(lowest) + ", " +
                            std::to_string(highest) + "], got " + value.dump().substr(0, 80);
  if (value.is_number_unsigned()) {
    if (value.get<std::uint64_t>() > static_cast<std::uint64_t>(highest)) {
      throw InputError(file, field, "expected " + range);
    }
    return static_cast<T>(value.get<std::uint64_t>());
  }
  if (!value.is_number_integer()) throw InputError(file, field, "expected " + range);
  const std::int64_t integer = value.get<std::int64_t>();
  if (integer < lowest || integer > highest) throw InputError(file, field, "expected " + range);
  return static_cast<T>(integer);
}

}  // namespace pvsim::outputs
