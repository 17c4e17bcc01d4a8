// A result as the coordinator receives it off the bus (farm.idl Result and
// JobResult: typed fields, any bits; coordinator/coordinator.cpp accept):
// checked for impossible values and times (bus::result_sample_problems) and,
// when it passes, made canonical. Two properties: any
// field values are a result or a rejection (no crash, no exception), and the
// canonical text of an accepted result reads back to the same result (the
// store keeps only that text for the digest).
#include <cstddef>
#include <cstdint>
#include <cmath>
#include <cstdlib>
#include <string>

#include <nlohmann/json.hpp>

#include "evaluation/digest.hpp"
#include "fuzz_fields.hpp"
#include "samples.hpp"
#include "sim/job.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  cafarm::fuzz::Fields f(data, size);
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
  // The whole result sample (issue 26, item 2): its time inside run_job against its lease's age too.
  cafarm::bus::Result sample;
  sample.ok = true;
  sample.result = r;
  sample.elapsed_s = f.next<double>();
  const double lease_age_s = f.next<double>();
  const bool refused = !cafarm::bus::result_sample_problems(sample, lease_age_s).empty();
  const bool possible_time = std::isfinite(sample.elapsed_s) && sample.elapsed_s >= 0.0 &&
                             sample.elapsed_s <= cafarm::bus::longest_elapsed_s(lease_age_s);
  if (refused != (!cafarm::result_problems(r).empty() || !possible_time))
    std::abort();  // refused exactly for an impossible result or a time it cannot have taken
  if (refused) return 0;
  const std::string text = cafarm::canonical_result(r);
  if (!(nlohmann::json::parse(text).get<cafarm::JobResult>() == r)) std::abort();  // the stored text must be the result
  return 0;
}
