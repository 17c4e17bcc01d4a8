// Golden-encounter regression suite: pinned jobs (encounter, condition, logic)
// whose full results are stored in tests/data/golden/jobs.json. Every result
// must come out as stored: flags, counts and outcomes exactly, real numbers to
// a relative 1e-9 (the file keeps 17 digits; on one machine the runs are
// bit-identical, which the digest tests check, but this file is compared on
// other machines too, whose libm may round a last bit differently). Any change
// in behaviour anywhere in the simulation stack shows here, job by job, with
// the field that moved.
//
// When a change is MEANT to alter results, regenerate the file and say so in
// the commit:
//   CAFARM_GOLDEN_WRITE=tests/data/golden/jobs.json build/bin/cafarm_functional_tests
//     --gtest_filter=Golden.WriteWhenAsked   (one command line)
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "sim/job.hpp"

namespace cafarm {
namespace {

std::string golden_path() { return std::string(CAFARM_SOURCE_DIR) + "/tests/data/golden/jobs.json"; }

ConditionSpec condition(const std::string& name, bool field_of_regard, double noise_level) {
  ConditionSpec c;
  c.name = name;
  c.field_of_regard = field_of_regard;
  c.noise = noise_level > 0.0;
  c.noise_level = noise_level;
  return c;
}

JobSpec spec(std::uint64_t encounter, const ConditionSpec& c, const std::string& logic) {
  JobSpec s;
  s.campaign_seed = 1;
  s.encounter_index = encounter;
  s.condition = c;
  s.logic = logic;
  return s;
}

// The pinned jobs: the first 16 encounters of campaign seed 1 under the ideal
// condition and the two Table 4.5 conditions, unequipped-only ("none") and with
// the baseline at 10 Hz and 2 Hz; plus, with the baseline, encounters picked
// (by a scan on 2026-12-14) for the outcomes of Table 4.1 the first 16 lack:
// correct rejections, induced NMACs, late alerts and missed detections (the file's "outcomes" field counts them).
std::vector<JobSpec> golden_specs() {
  const std::vector<ConditionSpec> conditions = {condition("ideal", false, 0.0), condition("cooperative-1", false, 1.0),
                                                 condition("non-cooperative-1", true, 1.0)};
  const std::vector<std::string> logics = {"none", "CAS-30-500", "CAS-30-500@2Hz"};
  std::vector<JobSpec> specs;
  for (std::uint64_t e = 0; e < 16; ++e)
    for (const ConditionSpec& c : conditions)
      for (const std::string& l : logics) specs.push_back(spec(e, c, l));
  const std::vector<std::pair<int, std::vector<std::uint64_t>>> rare = {
      {1, {19, 20, 347, 1488, 77, 1946, 2912, 3580}},                 // cooperative-1: CR x2, IN x2, LA x4
      {2, {19, 20, 1488, 3047, 16, 49, 92, 168, 41, 56, 88, 166}}};  // non-cooperative-1: CR x2, IN x2, LA x4, MD x4
  for (const auto& [c, encounters] : rare)
    for (std::uint64_t e : encounters) specs.push_back(spec(e, conditions[static_cast<std::size_t>(c)], "CAS-30-500"));
  // The deliberative logic (Chapter 6, planner solver sqp): the first 8
  // encounters in the ideal condition and 4 under the non-cooperative one.
  for (std::uint64_t e = 0; e < 12; ++e) specs.push_back(spec(e, e < 8 ? conditions[0] : conditions[2], "CAS-30-500-TP"));
  // The improved deliberative logic (docs/deliberative.md, issue 9): the same
  // 12 jobs, then encounters where its fallback or its volume decide (55 and
  // 77 ideal, 853 cooperative-1).
  const std::vector<std::pair<int, std::uint64_t>> improved = {
      {0, 0}, {0, 1}, {0, 2}, {0, 3}, {0, 4}, {0, 5}, {0, 6}, {0, 7}, {2, 8}, {2, 9}, {2, 10}, {2, 11},
      {0, 55}, {0, 77}, {1, 853}};
  for (const auto& [c, e] : improved) specs.push_back(spec(e, conditions[static_cast<std::size_t>(c)], "CAS-30-500-TPX"));
  return specs;
}

TEST(Golden, WriteWhenAsked) {
  const char* out = std::getenv("CAFARM_GOLDEN_WRITE");
  if (out == nullptr) GTEST_SKIP() << "set CAFARM_GOLDEN_WRITE=FILE to regenerate the golden jobs";
  nlohmann::json jobs = nlohmann::json::array();
  nlohmann::json outcomes = nlohmann::json::object();
  for (const JobSpec& s : golden_specs()) {
    const JobResult r = run_job(s);
    jobs.push_back({{"spec", s}, {"result", r}});
    if (s.logic != "none") outcomes[outcome_name(r.outcome)] = outcomes.value(outcome_name(r.outcome), 0) + 1;
  }
  const nlohmann::json root{{"description",
                             "Golden-encounter regression suite (tests/functional/sim/golden_test.cpp): pinned "
                             "jobs and their exact results."},
                            {"outcomes", outcomes},
                            {"jobs", jobs}};
  std::ofstream f(out);
  ASSERT_TRUE(f) << "cannot write " << out;
  f << root.dump(1) << "\n";
}

TEST(Golden, EveryPinnedJobGivesItsStoredResult) {
  std::ifstream f(golden_path());
  ASSERT_TRUE(f) << "missing " << golden_path();
  std::stringstream text;
  text << f.rdbuf();
  const nlohmann::json root = nlohmann::json::parse(text.str());
  const nlohmann::json& jobs = root.at("jobs");
  ASSERT_EQ(jobs.size(), golden_specs().size()) << "the file and golden_specs() disagree: regenerate";
  int checked = 0;
  for (const nlohmann::json& job : jobs) {
    const JobSpec spec = job.at("spec").get<JobSpec>();
    const nlohmann::json expected = job.at("result");
    const nlohmann::json actual = run_job(spec);
    const std::string where = "encounter " + std::to_string(spec.encounter_index) + ", " + spec.condition.name +
                              ", " + spec.logic;
    for (auto it = expected.begin(); it != expected.end(); ++it) {
      ASSERT_TRUE(actual.contains(it.key())) << where << ": no field " << it.key();
      const nlohmann::json& a = actual.at(it.key());
      if (it.value().is_number_float() && a.is_number()) {
        const double want = it.value().get<double>(), got = a.get<double>();
        EXPECT_LE(std::fabs(got - want), 1e-9 * std::max(1.0, std::fabs(want)))
            << where << ": field " << it.key() << " = " << got << ", stored " << want;
      } else {
        EXPECT_EQ(a, it.value()) << where << ": field " << it.key();
      }
    }
    EXPECT_EQ(actual.size(), expected.size()) << where << ": the result has new fields: regenerate";
    // Every real result passes the checks the coordinator applies to results from the bus.
    const std::vector<std::string> problems = result_problems(actual.get<JobResult>());
    EXPECT_TRUE(problems.empty()) << where << ": " << (problems.empty() ? "" : problems.front());
    ++checked;
  }
  EXPECT_EQ(checked, 16 * 3 * 3 + 20 + 12 + 15);
}

TEST(Golden, FileCoversTheOutcomes) {
  // The suite is only worth its name if it exercises the outcome classes: counted
  // from the pinned jobs' own results (not the file's summary, which could disagree),
  // the logics' jobs only (the unequipped run has no alert: CR, MD).
  std::ifstream f(golden_path());
  ASSERT_TRUE(f);
  std::stringstream text;
  text << f.rdbuf();
  const nlohmann::json root = nlohmann::json::parse(text.str());
  std::map<std::string, int> counted;
  for (const nlohmann::json& job : root.at("jobs"))
    if (job.at("spec").at("logic") != "none") ++counted[job.at("result").at("outcome").get<std::string>()];
  for (const char* o : {"CR", "CD", "FA", "MD", "IN", "LA"}) EXPECT_GT(counted[o], 0) << o;
  // The summary the file carries says the same.
  for (const auto& [o, n] : counted) EXPECT_EQ(root.at("outcomes").value(o, 0), n) << o;
}

}  // namespace
}  // namespace cafarm
