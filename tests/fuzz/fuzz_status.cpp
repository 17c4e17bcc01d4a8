// A worker status as the coordinator receives it off the bus (farm.idl
// WorkerStatus: any bits in its numbers; coordinator/coordinator.cpp
// handle_status): checked by bus::status_problems before it touches a
// decision or the store (issue 26, item 1: a NaN busy time stopped the
// coordinator). Two properties: any field values are a sample or a refusal
// with messages (no crash, no exception), and a sample that passes has
// numbers the store and the coordinator can use.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <limits>

#include "fuzz_fields.hpp"
#include "samples.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  cafarm::fuzz::Fields f(data, size);
  cafarm::bus::WorkerStatus s;
  s.worker_id = "fuzzed-worker";
  s.pid = f.next<std::int32_t>();
  s.protocol = f.next<std::int32_t>();
  s.capacity = f.next<std::uint32_t>();
  s.jobs_done = f.next<std::uint64_t>();
  s.jobs_failed = f.next<std::uint64_t>();
  s.busy_s = f.next<double>();
  s.state = static_cast<cafarm::bus::WorkerState>(f.next<std::uint8_t>());  // any octet, as on the wire
  const auto problems = cafarm::bus::status_problems(s);
  for (const auto& p : problems)
    if (p.empty()) std::abort();  // a refusal names the field
  if (!problems.empty()) return 0;
  const bool usable = s.pid > 0 && std::isfinite(s.busy_s) && s.busy_s >= 0.0 && s.busy_s <= cafarm::bus::kMaxBusyS &&
                      s.jobs_failed <= s.jobs_done &&
                      s.jobs_done <= static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()) &&
                      static_cast<unsigned>(s.state) <= static_cast<unsigned>(cafarm::bus::WorkerState::stopping);
  if (!usable) std::abort();  // passed with a number the store or a decision cannot take
  return 0;
}
