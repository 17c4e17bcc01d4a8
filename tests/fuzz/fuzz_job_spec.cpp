// A job spec as a worker receives it off the bus (worker/worker.cpp
// read_batch_spec, once per group of a batch): parsed, echoed and validated,
// without running a job. Any text is a job or
// a std::exception, which the worker turns into an error result.
#include <cstddef>
#include <cstdint>
#include <exception>
#include <string>

#include <nlohmann/json.hpp>

#include "sim/job.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // The worker refuses specs over bus::kMaxSpecText (64 KiB) unparsed; 4096 bytes keep the fuzzer fast
  // (a resolved deliberative table, about 6 kB, is the only longer spec and has no deeper syntax).
  if (size > 4096) return 0;
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const cafarm::JobSpec spec = nlohmann::json::parse(text).get<cafarm::JobSpec>();
    (void)nlohmann::json(spec).dump();
    cafarm::validate(spec);
  } catch (const std::exception&) {
  }
  return 0;
}
