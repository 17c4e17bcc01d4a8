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

}  // namespace cafarm
