#pragma once
// A duration for people to read ("12.3 s", "4 min 10 s", "2 h 5 min"; "?" when
// not finite or negative): the farm's progress and ETA, and the CLI's progress line.
#include <string>

namespace cafarm {

std::string duration_text(double seconds);

}  // namespace cafarm
