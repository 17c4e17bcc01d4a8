// A sweep file as `cafarm run` / `simulate --sweep` read it (common/sweep/):
// any text is either a sweep or a std::exception naming what is wrong; never a
// crash, a hang or undefined behaviour.
#include <cstddef>
#include <cstdint>
#include <exception>
#include <string_view>

#include "sweep/sweep.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const cafarm::Sweep sweep = cafarm::parse_sweep(text, "fuzz");
    // What the coordinator does next with a sweep it accepted: its JSON for the store.
    (void)cafarm::sweep_from_json(cafarm::sweep_to_json(sweep));
  } catch (const std::exception&) {
    // refused with a message: the expected answer to most inputs
  }
  return 0;
}
