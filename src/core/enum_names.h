// The one enum-name facility: each stage names its enums' values here, as specs and logs spell
// them.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

namespace pvsim {

/// The spec strings of an enum, indexed by the enum's value; each stage specialises it beside its
/// enum, in namespace pvsim:
///
///     template <>
///     struct EnumNames<control::MotionMode> {
///       static constexpr std::array<const char*, 3> kNames = {"camera", "kinematic", "dynamic"};
///     };
template <typename E>
struct EnumNames;

/// The spec string of an enum value, e.g. ToString(vision::FeatureType::kLwt) == "lwt".
template <typename E>
const char* ToString(E value) {
  return EnumNames<E>::kNames[static_cast<std::size_t>(value)];
}

/// The enum value whose spec string is `text`, or nothing.
template <typename E>
std::optional<E> ParseEnum(std::string_view text) {
  const auto& names = EnumNames<E>::kNames;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (text == names[i]) return static_cast<E>(i);
  }
  return std::nullopt;
}

/// Every spec string of E joined by `separator`, e.g. "lm, gn".
template <typename E>
std::string JoinEnumNames(std::string_view separator = ", ") {
  std::string joined;
  for (const char* name : EnumNames<E>::kNames) {
    if (!joined.empty()) joined += separator;
    joined += name;
  }
  return joined;
}

/// Every value of E, in the order of its names.
template <typename E>
constexpr std::array<E, EnumNames<E>::kNames.size()> EnumValues() {
  std::array<E, EnumNames<E>::kNames.size()> values{};
  for (std::size_t i = 0; i < values.size(); ++i) values[i] = static_cast<E>(i);
  return values;
}

}  // namespace pvsim
