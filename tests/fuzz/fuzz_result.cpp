// A result as the coordinator receives it off the bus (farm.idl JobResult:
// typed fields, any bits; coordinator/coordinator.cpp accept): checked for
// impossible values and, when it passes, made canonical. Two properties: any
// field values are a result or a rejection (no crash, no exception), and the
// canonical text of an accepted result reads back to the same result (the
// store keeps only that text for the digest).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>

#include <nlohmann/json.hpp>

#include "evaluation/digest.hpp"
#include "sim/job.hpp"

namespace {

// Takes the next field's bytes from the input (zeros once it is used up).
class Fields {
 public:
  Fields(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  template <typename T>
  T next() {
    unsigned char bytes[sizeof(T)] = {};
    for (unsigned char& b : bytes) b = at_ < size_ ? data_[at_++] : 0;
    T value;
    std::memcpy(&value, bytes, sizeof(T));
    return value;
  }
  bool flag() { return (next<std::uint8_t>() & 1u) != 0; }  // the deserializer admits only 0 and 1

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t at_ = 0;
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Fields f(data, size);
  cafarm::JobResult r;
  r.nmac_unequipped = f.flag();
  r.nmac = f.flag();
  r.alert = f.flag();
  r.outcome = static_cast<cafarm::Outcome>(f.next<std::uint8_t>());  // any octet, as on the wire
  r.min_horizontal_m = f.next<double>();
  r.min_vertical_m = f.next<double>();
  r.min_horizontal_unequipped_m = f.next<double>();
  r.min_vertical_unequipped_m = f.next<double>();
  r.conflicts = f.next<std::int32_t>();
  r.clear_of_conflict = f.flag();
  r.feedback_availability = f.next<double>();
  r.feedback_error = f.next<double>();
  r.first_alert_s = f.next<double>();
  r.first_alert_tcpa_s = f.next<double>();
  r.first_alert_range_h_m = f.next<double>();
  r.first_alert_range_v_m = f.next<double>();
  r.host_turning = f.flag();
  r.host_horizontally_accelerating = f.flag();
  r.host_vertically_accelerating = f.flag();
  r.intruder_turning = f.flag();
  r.intruder_horizontally_accelerating = f.flag();
  r.intruder_vertically_accelerating = f.flag();
  if (!cafarm::result_problems(r).empty()) return 0;  // refused
  const std::string text = cafarm::canonical_result(r);
  if (!(nlohmann::json::parse(text).get<cafarm::JobResult>() == r)) std::abort();  // the stored text must be the result
  return 0;
}
