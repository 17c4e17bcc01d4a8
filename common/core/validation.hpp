#pragma once
// One way to refuse a parameters struct: every model's constructor passes the
// messages of its validate() here, and a non-empty list becomes one
// std::invalid_argument naming each offending field.
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace cafarm {

// Shortest decimal text of a value for a message: 30 -> "30", 2.5 -> "2.5".
inline std::string number_text(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

// Appends `message` (naming the field and its allowed range) unless ok.
inline void check(std::vector<std::string>& errors, bool ok, const std::string& message) {
  if (!ok) errors.push_back(message);
}

// Appends "<field> = <value> <unit>: allowed [lo, hi]" unless value is finite
// and within the range; `lo_open` makes the lower end exclusive, "(lo, hi]".
inline void check_range(std::vector<std::string>& errors, const std::string& field, double value, double lo,
                        double hi, bool lo_open = false, const std::string& unit = "") {
  const bool ok = value == value && value >= lo && value <= hi && (!lo_open || value > lo);
  check(errors, ok,
        field + " = " + number_text(value) + (unit.empty() ? "" : " " + unit) + ": allowed " + (lo_open ? "(" : "[") +
            number_text(lo) + ", " + number_text(hi) + "]");
}

// The messages joined with "; " (one line, e.g. after a logic name).
inline std::string joined_messages(const std::vector<std::string>& errors) {
  std::string out;
  for (std::size_t i = 0; i < errors.size(); ++i) out += (i ? "; " : "") + errors[i];
  return out;
}

inline void require_valid(const std::vector<std::string>& errors, std::string_view what) {
  if (errors.empty()) return;
  std::ostringstream out;
  out << "invalid " << what << ":";
  for (const auto& m : errors) out << "\n  " << m;
  throw std::invalid_argument(out.str());
}

}  // namespace cafarm
