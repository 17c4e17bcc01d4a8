// The results digest against literal values (issue 32, item 1): the text it
// hashes (digest version 2: its version line and the label lines, then
// "<job>\t<canonical result>\n" per job, docs/schema.md "Digest") and the
// canonical result's own text are pinned, so a change of either fails here.
// The update procedure is in tests/pinned_digests.hpp.
#include <gtest/gtest.h>

#include <string>

#include <nlohmann/json.hpp>

#include "evaluation/digest.hpp"
#include "pinned_digests.hpp"
#include "sim/job.hpp"

namespace cafarm {
namespace {

// Three hand-made results: a quiet one, a late alert with values of every form
// the shortest round-trip text takes (integral, long fraction, exponent), a false alarm.
std::vector<JobResult> fixed_results() {
  JobResult quiet;
  quiet.min_horizontal_m = 1852.0;
  quiet.min_vertical_m = 30.48;
  quiet.min_horizontal_unequipped_m = 1852.0;
  quiet.min_vertical_unequipped_m = 30.48;
  JobResult late = quiet;
  late.nmac_unequipped = late.nmac = late.alert = true;
  late.outcome = Outcome::la;
  late.min_horizontal_m = 0.1 + 0.2;
  late.min_vertical_m = 1e-300;
  late.conflicts = 2;
  late.clear_of_conflict = false;
  late.feedback_availability = 0.75;
  late.feedback_error = 123456789012345678.0;
  late.first_alert_s = 12.5;
  late.first_alert_tcpa_s = 17.25;
  late.first_alert_range_h_m = 2500.0;
  late.first_alert_range_v_m = -15.0;
  late.host_turning = late.intruder_vertically_accelerating = true;
  JobResult alarm = quiet;
  alarm.alert = true;
  alarm.outcome = Outcome::fa;
  alarm.conflicts = 1;
  alarm.feedback_availability = 1.0;
  alarm.first_alert_s = 3.0;
  alarm.host_horizontally_accelerating = alarm.intruder_turning = true;
  return {quiet, late, alarm};
}

TEST(PinnedDigest, TheCanonicalResultTextIsPinned) {
  EXPECT_EQ(canonical_result(fixed_results()[1]),
            "{\"alert\":true,\"clear_of_conflict\":false,\"conflicts\":2,\"feedback_availability\":0.75,"
            "\"feedback_error\":1.2345678901234568e+17,\"first_alert_range_h_m\":2500.0,\"first_alert_range_v_m\":-15.0,"
            "\"first_alert_s\":12.5,\"first_alert_tcpa_s\":17.25,\"host_horizontally_accelerating\":false,"
            "\"host_turning\":true,\"host_vertically_accelerating\":false,\"intruder_horizontally_accelerating\":false,"
            "\"intruder_turning\":false,\"intruder_vertically_accelerating\":true,\"min_horizontal_m\":0.30000000000000004,"
            "\"min_horizontal_unequipped_m\":1852.0,\"min_vertical_m\":1e-300,\"min_vertical_unequipped_m\":30.48,"
            "\"nmac\":true,\"nmac_unequipped\":true,\"outcome\":\"LA\"}")
      << "the canonical text moved: every stored digest moves with it (tests/pinned_digests.hpp)";
}

TEST(PinnedDigest, TheDigestOfAFixedInputIsPinned) {
  DigestLabels labels;
  labels.seed = 1;
  labels.encounter_count = 4;
  labels.step_s = 0.1;
  labels.conditions.push_back({"cooperative-1", false, true, 1.0, false, false, nullptr});
  labels.logics.push_back(DigestLabels::logic("CAS-30-500", "baseline", {{"detection.distance_threshold_m", 152.4}}));
  ResultsDigest digest(labels);
  const std::vector<JobResult> results = fixed_results();
  for (std::size_t job = 0; job < results.size(); ++job) digest.add(job, results[job]);
  digest.add(3, "error: the worker running it was lost 3 times");
  const std::string now = digest.hex();
  EXPECT_EQ(now, pinned::kFixedInput.sha256) << pinned::kFixedInput.name << ": now: " << now
                                             << " (update procedure: tests/pinned_digests.hpp)";
}

// The digest is SHA-256 of exactly that text: the same value from the text written out by hand.
TEST(PinnedDigest, IsTheSha256OfTheDocumentedLines) {
  ResultsDigest digest(DigestLabels{});  // its two lines: ["cafarm results digest",2] and ["campaign",0,0,0.0]
  digest.add(7, "{}");
  const std::string now = digest.hex();
  EXPECT_EQ(now, pinned::kDocumentedLines.sha256) << pinned::kDocumentedLines.name << ": now: " << now
                                                  << " (update procedure: tests/pinned_digests.hpp)";
}

}  // namespace
}  // namespace cafarm
