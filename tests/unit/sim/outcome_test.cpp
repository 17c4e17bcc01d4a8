// Unit tests of the outcome classification, thesis Table 4.1, and of the
// consistency checks on a result (result_problems).
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include <nlohmann/json.hpp>

#include "sim/job.hpp"

namespace cafarm {
namespace {

TEST(Outcome, TruthTableOfTable4_1) {
  //                          necessary alert, alert, NMAC
  EXPECT_EQ(classify_outcome(false, false, false), Outcome::cr);  // correct rejection
  EXPECT_EQ(classify_outcome(true, true, false), Outcome::cd);    // correct detection
  EXPECT_EQ(classify_outcome(false, true, false), Outcome::fa);   // false alarm
  EXPECT_EQ(classify_outcome(true, false, true), Outcome::md);    // missed detection
  EXPECT_EQ(classify_outcome(false, true, true), Outcome::in);    // induced NMAC
  EXPECT_EQ(classify_outcome(true, true, true), Outcome::la);     // late alert
  // The two combinations that cannot occur keep NM = MD + IN + LA and A = CD + FA + IN + LA.
  EXPECT_EQ(classify_outcome(true, false, false), Outcome::cr);
  EXPECT_EQ(classify_outcome(false, false, true), Outcome::md);
}

TEST(Outcome, NamesRoundTripThroughJson) {
  for (Outcome o : {Outcome::cr, Outcome::cd, Outcome::fa, Outcome::md, Outcome::in, Outcome::la}) {
    JobResult r;
    r.outcome = o;
    EXPECT_EQ(nlohmann::json(r).get<JobResult>().outcome, o) << outcome_name(o);
  }
  EXPECT_STREQ(outcome_name(Outcome::la), "LA");
}

}  // namespace
}  // namespace cafarm

namespace cafarm {
namespace {

// The checks the coordinator applies to results from the bus (issue 13): each
// impossible field named; a consistent result passes.
TEST(ResultProblems, ImpossibleResultsAreNamedAndConsistentOnesPass) {
  JobResult ok;
  ok.nmac_unequipped = true;
  ok.alert = true;
  ok.conflicts = 1;
  ok.first_alert_s = 12.3;
  ok.feedback_availability = 0.8;
  ok.outcome = classify_outcome(true, true, false);
  EXPECT_TRUE(result_problems(ok).empty());
  JobResult quiet;  // no alert, no NMAC: CR
  EXPECT_TRUE(result_problems(quiet).empty()) << result_problems(quiet).front();

  auto first_problem = [](JobResult r) {
    const auto p = result_problems(r);
    return p.empty() ? std::string() : p.front();
  };
  JobResult forged = ok;  // the forged CR with an NMAC and an alert
  forged.outcome = Outcome::cr;
  forged.nmac = true;
  EXPECT_NE(first_problem(forged).find("outcome CR disagrees"), std::string::npos);
  JobResult r = ok;
  r.conflicts = -5;
  EXPECT_NE(first_problem(r).find("conflicts = -5"), std::string::npos);
  r = ok;
  r.feedback_availability = 7.5;
  EXPECT_NE(first_problem(r).find("feedback_availability"), std::string::npos);
  r = ok;
  r.feedback_error = std::nan("");
  EXPECT_NE(first_problem(r).find("feedback_error"), std::string::npos);
  r = ok;
  r.min_vertical_m = -1.0;
  EXPECT_NE(first_problem(r).find("min_vertical_m"), std::string::npos);
  r = quiet;
  r.first_alert_s = 3.0;
  EXPECT_NE(first_problem(r).find("first_alert_s"), std::string::npos);
}

}  // namespace
// Whole numbers off the bus are checked before they are converted (tests/fuzz
// found "campaign_seed": 4.4e91, a float-to-integer cast out of range).
TEST(JobSpecJson, WholeNumbersOutOfRangeOrNotWholeAreRefusedNamingTheField) {
  JobSpec spec;
  spec.campaign_seed = 7;
  spec.encounter_index = 3;
  spec.logic = "CAS-30-500";
  const nlohmann::json good = spec;
  EXPECT_EQ(good.get<JobSpec>().campaign_seed, 7u);
  for (const char* bad : {"4.4e91", "1.5", "-1", "18446744073709551616", "\"7\""}) {
    nlohmann::json j = good;
    j["campaign_seed"] = nlohmann::json::parse(bad);
    try {
      (void)j.get<JobSpec>();
      ADD_FAILURE() << bad << " was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("campaign_seed: a whole number in [0, 18446744073709551615]"),
                std::string::npos)
          << e.what();
    }
  }
  JobResult result;
  nlohmann::json r = result;
  r["conflicts"] = 3e10;
  EXPECT_THROW((void)r.get<JobResult>(), std::invalid_argument);
}

// A missed detection (no alert) has no first alert, no conflict to clear and
// no feedback: those fields are null in the JSON outputs, not 0 as if
// measured, and read back as the placeholders the canonical text writes.
TEST(ResultOutput, FieldsWithoutValueAreNullAndReadBackAsThePlaceholders) {
  JobResult md;
  md.nmac_unequipped = true;
  md.nmac = true;
  md.outcome = Outcome::md;
  md.min_horizontal_m = 12.5;
  const nlohmann::json j = result_output_json(md);
  for (const char* key : {"first_alert_s", "first_alert_tcpa_s", "first_alert_range_h_m", "first_alert_range_v_m",
                          "feedback_availability", "feedback_error", "clear_of_conflict"}) {
    EXPECT_TRUE(j.at(key).is_null()) << key << " = " << j.at(key);
    EXPECT_FALSE(result_field_has_value(md, key)) << key;
  }
  for (const char* key : {"min_horizontal_m", "min_vertical_m", "conflicts", "nmac", "outcome", "host_turning"}) {
    EXPECT_FALSE(j.at(key).is_null()) << key;
    EXPECT_TRUE(result_field_has_value(md, key)) << key;
  }
  EXPECT_EQ(j.get<JobResult>(), md);
  EXPECT_EQ(nlohmann::json(md).at("first_alert_tcpa_s"), 0.0);  // the canonical form keeps the placeholder

  // An alerted run has every value, a first alert at tcpa 0 too.
  JobResult cd = md;
  cd.nmac = false;
  cd.alert = true;
  cd.conflicts = 1;
  cd.outcome = Outcome::cd;
  cd.first_alert_s = 20.0;
  EXPECT_TRUE(result_field_has_value(cd, "first_alert_tcpa_s"));
  EXPECT_EQ(result_output_json(cd), nlohmann::json(cd));
  // A run without an alert that holds another value than the placeholder keeps it.
  JobResult odd = md;
  odd.clear_of_conflict = false;
  EXPECT_TRUE(result_field_has_value(odd, "clear_of_conflict"));
  EXPECT_EQ(result_output_json(odd).at("clear_of_conflict"), false);
  // null is no value only where a field can lack one.
  nlohmann::json bad = result_output_json(md);
  bad["min_horizontal_m"] = nullptr;
  EXPECT_ANY_THROW((void)bad.get<JobResult>());
}

}  // namespace cafarm
