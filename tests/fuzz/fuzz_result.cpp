// A result text as the coordinator receives it off the bus
// (coordinator/coordinator.cpp accept): parsed, made canonical and checked for
// impossible values. Any text is a result or a std::exception (a rejection).
#include <cstddef>
#include <cstdint>
#include <exception>
#include <string>

#include <nlohmann/json.hpp>

#include "evaluation/digest.hpp"
#include "sim/job.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // The coordinator refuses longer result texts unparsed (bus::kMaxResultText, 64 KiB).
  if (size > 64 * 1024) return 0;
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const cafarm::JobResult result = nlohmann::json::parse(text).get<cafarm::JobResult>();
    (void)cafarm::canonical_result(result);
    (void)cafarm::result_problems(result);
  } catch (const std::exception&) {
  }
  return 0;
}
