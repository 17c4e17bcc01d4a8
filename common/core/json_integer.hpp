#pragma once
// A whole number read from JSON text that came from outside (a job spec off
// the bus, a result, a stored sweep, a planner case file). nlohmann's get<int>
// converts a floating-point value with a plain cast, undefined behaviour out
// of range (found by tests/fuzz: "campaign_seed": 4.4e91); this accepts only
// an integer literal within Int's range and otherwise throws
// std::invalid_argument naming the field and the allowed range.
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>

#include <nlohmann/json.hpp>

namespace cafarm {

template <class Int>
Int json_integer(const nlohmann::json& object, const char* key) {
  static_assert(std::is_integral_v<Int> && !std::is_same_v<Int, bool>);
  const nlohmann::json& value = object.at(key);
  using Limits = std::numeric_limits<Int>;
  bool in_range = false;
  if (value.is_number_unsigned()) {
    in_range = value.get<std::uint64_t>() <= static_cast<std::uint64_t>(Limits::max());
  } else if (value.is_number_integer()) {
    const std::int64_t v = value.get<std::int64_t>();
    in_range = Limits::is_signed ? v >= static_cast<std::int64_t>(Limits::min()) &&
                                       v <= static_cast<std::int64_t>(Limits::max())
                                 : v >= 0;
  }
  if (!in_range)
    throw std::invalid_argument(std::string(key) + ": a whole number in [" + std::to_string(Limits::min()) + ", " +
                                std::to_string(Limits::max()) + "], got " + value.dump().substr(0, 64));
  return value.get<Int>();
}

}  // namespace cafarm
