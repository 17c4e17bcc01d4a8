// The store's private helpers shared by its source files (store_internal.hpp).
#include "store_internal.hpp"

#include <chrono>
#include <iomanip>
#include <limits>
#include <random>
#include <sstream>
#include <type_traits>

namespace cafarm::store::detail {

double unix_now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

JobState state_from(const std::string& s) {
  if (s == "leased") return JobState::leased;
  if (s == "done") return JobState::done;
  if (s == "failed") return JobState::failed;
  return JobState::pending;
}

const std::string& result_columns() {
  static const std::string columns = [] {
    std::string out;
    JobResult r;
    for_each_result_field(r, [&](const char* name, const auto&) { out += (out.empty() ? "" : ", ") + std::string(name); });
    return out;
  }();
  return columns;
}

JobResult result_from_row(const Stmt& row, int first) {
  JobResult r;
  static const JobResult defaults;
  int column = first;
  for_each_result_field(r, defaults, [&](const char* name, auto& value, const auto& fallback) {
    using T = std::decay_t<decltype(value)>;
    if (row.null(column) && !r.alert && result_field_describes_alert(name))
      value = fallback;
    else if constexpr (std::is_same_v<T, Outcome>)
      value = outcome_from_name(row.text(column));
    else if constexpr (std::is_same_v<T, bool>)
      value = row.i64(column) != 0;
    else if constexpr (std::is_same_v<T, int>)
      value = static_cast<int>(row.i64(column));
    else
      value = row.null(column) ? std::numeric_limits<double>::quiet_NaN() : row.f64(column);
    ++column;
  });
  return r;
}

std::string random_token() {
  std::random_device rd;
  std::mt19937_64 g((static_cast<std::uint64_t>(rd()) << 32) ^ rd() ^
                    static_cast<std::uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count()));
  std::ostringstream s;
  s << std::hex << std::setw(16) << std::setfill('0') << g();
  return s.str();
}

}  // namespace cafarm::store::detail
