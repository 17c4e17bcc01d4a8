#pragma once
// One way to refuse a parameters struct: every model's constructor passes the
// messages of its validate() here, and a non-empty list becomes one
// std::invalid_argument naming each offending field.
#include <algorithm>
#include <cstddef>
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

// Edits between two names (insertions, deletions, substitutions and swaps of
// two neighbours, each 1: "noise_levle" is 1 from "noise_level"), for the
// "did you mean" of a refused name.
inline std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
  for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i)
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t substitution = d[i - 1][j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      std::size_t best = std::min(substitution, std::min(d[i - 1][j], d[i][j - 1]) + 1);
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) best = std::min(best, d[i - 2][j - 2] + 1);
      d[i][j] = best;
    }
  return d[a.size()][b.size()];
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
