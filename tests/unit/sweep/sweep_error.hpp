#pragma once
// The message parse_sweep refuses `text` with, or "" when it accepts it.
#include <string>

#include "sweep/sweep.hpp"

namespace cafarm {

inline std::string error_of(const std::string& text) {
  try {
    parse_sweep(text, "test.toml");
  } catch (const SweepError& e) {
    return e.what();
  }
  return "";
}

}  // namespace cafarm
