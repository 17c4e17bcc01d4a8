// `cafarm trace` (sim/trace.hpp): a trace is the job that was run. For one
// golden job of every (logic, outcome) pair, the summary computed from the
// trace's own steps (separations, NMAC, first alert) equals the job's result,
// and the result is unchanged by tracing; the CSV, JSON and DAIDALUS forms
// hold what they say.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "sim/trace.hpp"

namespace cafarm {
namespace {

// One golden job per (logic, outcome) pair (tests/data/golden/jobs.json).
std::vector<std::pair<JobSpec, std::string>> jobs_of_every_outcome() {
  std::ifstream f(std::string(CAFARM_SOURCE_DIR) + "/tests/data/golden/jobs.json");
  std::stringstream text;
  text << f.rdbuf();
  const nlohmann::json root = nlohmann::json::parse(text.str());
  std::set<std::pair<std::string, std::string>> seen;
  std::vector<std::pair<JobSpec, std::string>> out;
  for (const nlohmann::json& job : root.at("jobs")) {
    const JobSpec spec = job.at("spec").get<JobSpec>();
    const std::string outcome = job.at("result").at("outcome").get<std::string>();
    if (seen.insert({spec.logic, outcome}).second) out.emplace_back(spec, outcome);
  }
  return out;
}

std::vector<std::string> split(const std::string& line, char sep) {
  std::vector<std::string> fields;
  std::stringstream s(line);
  std::string field;
  while (std::getline(s, field, sep)) fields.push_back(field);
  if (!line.empty() && line.back() == sep) fields.emplace_back();
  return fields;
}

TEST(Trace, SummaryFromTheStepsIsTheJobsResultForEveryOutcomeClass) {
  const auto jobs = jobs_of_every_outcome();
  std::set<std::string> outcomes;
  for (const auto& [spec, stored_outcome] : jobs) {
    const std::string where = spec.logic + ", encounter " + std::to_string(spec.encounter_index) + ", " +
                              spec.condition.name;
    JobTrace trace;
    const JobResult traced = run_job(spec, &trace);
    EXPECT_EQ(traced, run_job(spec)) << where << ": tracing changed the result";
    EXPECT_EQ(outcome_name(traced.outcome), stored_outcome) << where;
    outcomes.insert(stored_outcome);

    const long steps = std::lround(trace.encounter.host_nominal.duration_s() / spec.step_s) + 1;
    ASSERT_EQ(static_cast<long>(trace.unequipped.size()), steps) << where;
    ASSERT_EQ(static_cast<long>(trace.equipped.size()), steps) << where;
    const TraceSummary u = trace_summary(trace.unequipped);
    const TraceSummary e = trace_summary(trace.equipped);
    EXPECT_EQ(u.nmac, traced.nmac_unequipped) << where;
    EXPECT_EQ(u.min_horizontal_m, traced.min_horizontal_unequipped_m) << where;
    EXPECT_EQ(u.min_vertical_m, traced.min_vertical_unequipped_m) << where;
    EXPECT_EQ(e.nmac, traced.nmac) << where;
    EXPECT_EQ(e.alert, traced.alert) << where;
    EXPECT_EQ(e.first_alert_s, traced.first_alert_s) << where;
    EXPECT_EQ(e.min_horizontal_m, traced.min_horizontal_m) << where;
    EXPECT_EQ(e.min_vertical_m, traced.min_vertical_m) << where;
    EXPECT_EQ(classify_outcome(u.nmac, e.alert, e.nmac), traced.outcome) << where;

    // The host flies the nominal command unless the logic resolves.
    for (const RunSample& s : trace.equipped) {
      if (s.logic.mode == LogicMode::conflict_detection) {
        ASSERT_EQ(s.flown.track_rad, s.nominal.track_rad) << where << " at " << s.time_s << " s";
      }
    }
    // Planning logics show a plan at their planning updates while resolving, none otherwise.
    const bool planning = spec.logic.find("-TP") != std::string::npos;
    EXPECT_EQ(!trace.plans.empty(), planning && traced.alert) << where;
    for (const PlanSnapshot& p : trace.plans) {
      ASSERT_FALSE(p.samples.empty()) << where;
      EXPECT_EQ(p.samples.front().t_s, p.time_s) << where;
      EXPECT_TRUE(p.flown == "plan" || p.flown == "reactive" || p.flown == "command") << where << ": " << p.flown;
      EXPECT_GE(p.time_s, traced.first_alert_s) << where;
      for (const PlanSnapshotSample& s : p.samples) {
        EXPECT_GT(s.volume_horizontal_m, 0.0) << where;
        EXPECT_GT(s.volume_vertical_m, 0.0) << where;
      }
      // The volume grows along the plan (eq. 5.2.11, growth factor > 1).
      EXPECT_GT(p.samples.back().volume_horizontal_m, p.samples.front().volume_horizontal_m) << where;
    }
  }
  // The golden set covers every class of Table 4.1.
  EXPECT_EQ(outcomes, (std::set<std::string>{"CR", "CD", "FA", "MD", "IN", "LA"}));
}

TEST(Trace, CsvHasOneRowPerStepOfEachRunAndEmptyFieldsWhereNothingIsKnown) {
  const auto jobs = jobs_of_every_outcome();
  const JobSpec& spec = jobs.front().first.logic == "none" ? jobs[1].first : jobs.front().first;
  JobTrace trace;
  run_job(spec, &trace);
  std::ostringstream out;
  write_trace_csv(out, trace, TraceRuns::both);
  std::istringstream in(out.str());
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> header = split(line, ',');
  ASSERT_EQ(header.front(), "run");
  std::map<std::string, std::size_t> column;
  for (std::size_t i = 0; i < header.size(); ++i) column[header[i]] = i;
  for (const char* name : {"time_s", "host_n_m", "intruder_d_m", "track_status", "track_n_m", "mode", "alert",
                           "horizontal_separation_m", "vertical_separation_m", "nmac", "flown_track_rad"})
    EXPECT_TRUE(column.count(name)) << "no column " << name;
  std::size_t rows = 0, unequipped_rows = 0;
  while (std::getline(in, line)) {
    const std::vector<std::string> f = split(line, ',');
    ASSERT_EQ(f.size(), header.size()) << line;
    const bool equipped = f[0] == "equipped";
    unequipped_rows += !equipped;
    // The unequipped run has no tracker and no logic: empty, not 0.
    if (!equipped) {
      EXPECT_EQ(f[column["mode"]], "") << line;
    }
    if (equipped && f[column["track_status"]] == "no_track") {
      EXPECT_EQ(f[column["track_n_m"]], "") << line;
    }
    // Numbers read back exactly (shortest round-trip form).
    const std::size_t k = equipped ? rows - unequipped_rows : rows;
    const RunSample& s = equipped ? trace.equipped[k] : trace.unequipped[k];
    EXPECT_EQ(std::stod(f[column["host_n_m"]]), s.host.position_m.x()) << line;
    ++rows;
  }
  EXPECT_EQ(rows, trace.unequipped.size() + trace.equipped.size());
  EXPECT_EQ(unequipped_rows, trace.unequipped.size());
}

TEST(Trace, JsonHoldsSpecResultRunsAndPlans) {
  JobSpec spec;
  spec.campaign_seed = 1;
  spec.encounter_index = 0;
  spec.logic = "CAS-30-500-TP";
  JobTrace trace;
  const JobResult result = run_job(spec, &trace);
  ASSERT_TRUE(result.alert) << "encounter 0 of seed 1 alerts (golden suite)";
  const nlohmann::json j = trace_json(spec, result, trace, TraceRuns::equipped);
  EXPECT_EQ(j.at("spec").get<JobSpec>(), spec);
  EXPECT_EQ(j.at("result").get<JobResult>(), result);
  EXPECT_FALSE(j.contains("unequipped"));
  EXPECT_EQ(j.at("equipped").at("time_s").size(), trace.equipped.size());
  EXPECT_EQ(j.at("plans").size(), trace.plans.size());
  EXPECT_EQ(j.at("plans").at(0).at("samples").at(0).at("host_m").size(), 3u);
}

TEST(Trace, DaaIsTheDaidalusScenarioFormatInItsEuclideanFrame) {
  JobSpec spec;
  spec.campaign_seed = 1;
  spec.encounter_index = 3;
  spec.logic = "CAS-30-500";
  JobTrace trace;
  run_job(spec, &trace);
  std::ostringstream out;
  write_trace_daa(out, trace, true, 1.0, spec.step_s);
  std::istringstream in(out.str());
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "NAME sx sy sz vx vy vz time");
  std::getline(in, line);
  EXPECT_EQ(line, "[none] [m] [m] [m] [m/s] [m/s] [m/s] [s]");
  std::size_t rows = 0;
  while (std::getline(in, line)) {
    const std::vector<std::string> f = split(line, ',');
    ASSERT_EQ(f.size(), 8u) << line;
    const std::size_t k = (rows / 2) * 10;  // 1 s rows of 0.1 s steps
    const RunSample& s = trace.equipped.at(k);
    const bool ownship = rows % 2 == 0;
    EXPECT_EQ(f[0], ownship ? "Ownship" : "Intruder");
    const Vec3& p = ownship ? s.host.position_m : s.intruder.position_m;
    const Vec3& v = ownship ? s.host.velocity_mps : s.intruder.velocity_mps;
    // x east, y north, z up.
    EXPECT_EQ(std::stod(f[1]), p.y()) << line;
    EXPECT_EQ(std::stod(f[2]), p.x()) << line;
    EXPECT_EQ(std::stod(f[3]), -p.z()) << line;
    EXPECT_EQ(std::stod(f[6]), -v.z()) << line;
    EXPECT_EQ(std::stod(f[7]), s.time_s) << line;
    ++rows;
  }
  EXPECT_EQ(rows, 2 * (trace.equipped.size() / 10 + 1));
  std::ostringstream refused;
  try {
    write_trace_daa(refused, trace, true, 0.25, spec.step_s);
    FAIL() << "a daa step that is not a multiple of the simulation step was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("multiple of the simulation step"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace cafarm

namespace cafarm {
namespace {

// Improvements::fast_detection steps the baseline's detection at 10 Hz: until
// its first alert the host flies the nominal trajectory and the track is the
// same noise sequence, so every job alerts exactly when the 10 Hz reactive
// logic does (the equal-detection comparison of docs/deliberative.md), and
// differently from the 2 Hz detection somewhere in a noisy set.
TEST(FastDetection, AlertsExactlyWhenTheTenHertzReactiveLogicDoes) {
  ConditionSpec noisy;
  noisy.name = "cooperative-3";
  noisy.noise = true;
  noisy.noise_level = 3.0;
  int alerts = 0, earlier_than_two_hertz = 0;
  for (std::uint64_t e = 0; e < 60; ++e) {
    JobSpec spec;
    spec.encounter_index = e;
    spec.condition = noisy;
    spec.logic = "CAS-30-500";
    const JobResult reactive = run_job(spec);
    spec.logic = "CAS-30-500-TPX+detect10";
    const JobResult fast = run_job(spec);
    spec.logic = "CAS-30-500-TPX";
    const JobResult slow = run_job(spec);
    EXPECT_EQ(fast.alert, reactive.alert) << "encounter " << e;
    EXPECT_EQ(fast.first_alert_s, reactive.first_alert_s) << "encounter " << e;
    alerts += fast.alert;
    earlier_than_two_hertz += fast.alert && (!slow.alert || fast.first_alert_s < slow.first_alert_s);
  }
  EXPECT_GT(alerts, 10);
  EXPECT_GT(earlier_than_two_hertz, 0) << "10 Hz detection never alerted before the 2 Hz one";
}

}  // namespace
}  // namespace cafarm

namespace cafarm {
namespace {

// Improvements::track_loss_clearance ("+blind") only acts on a lost or
// re-acquired track: without a field of regard (every measurement valid, no
// Predicted_Track) every job equals the logic without it, bit for bit; with
// one it changes some jobs of a noisy set.
TEST(TrackLossClearance, ChangesNothingWithoutAFieldOfRegardAndSomethingWithOne) {
  ConditionSpec cooperative;
  cooperative.name = "cooperative-3";
  cooperative.noise = true;
  cooperative.noise_level = 3.0;
  ConditionSpec non_cooperative = cooperative;
  non_cooperative.name = "non-cooperative-3";
  non_cooperative.field_of_regard = true;
  int changed = 0;
  for (std::uint64_t e = 0; e < 30; ++e) {
    JobSpec spec;
    spec.encounter_index = e;
    spec.condition = cooperative;
    spec.logic = "CAS-30-500-TPX+detect10";
    const JobResult plain = run_job(spec);
    spec.logic = "CAS-30-500-TPX+detect10+blind";
    const JobResult blind = run_job(spec);
    EXPECT_EQ(blind, plain) << "encounter " << e;  // JobResult compares every field exactly
    spec.condition = non_cooperative;
    const JobResult blind_for = run_job(spec);
    spec.logic = "CAS-30-500-TPX+detect10";
    const JobResult plain_for = run_job(spec);
    changed += !(blind_for == plain_for);
  }
  EXPECT_GT(changed, 0) << "+blind changed no job with a field of regard";
}

}  // namespace
}  // namespace cafarm

namespace cafarm {
namespace {

RunSample sample_at(double t, const Vec3& host_m, bool alert) {
  RunSample s{};
  s.time_s = t;
  s.host.position_m = host_m;
  s.logic.alert = alert;
  return s;
}

TEST(RouteDeviation, MeanAndMaxOfTheDistanceFromTheUnequippedRunAfterTheFirstAlert) {
  JobTrace trace;
  for (int k = 0; k < 6; ++k) {
    const Vec3 route(100.0 * k, 0.0, -1000.0);
    trace.unequipped.push_back(sample_at(0.1 * k, route, false));
    // Equal until the alert at step 2; then 3 m east and 4 m up (5 m), then 6 / 8 m (10 m) at the last step.
    const double scale = k < 2 ? 0.0 : (k == 5 ? 2.0 : 1.0);
    trace.equipped.push_back(sample_at(0.1 * k, route + scale * Vec3(0.0, 3.0, -4.0), k >= 2 && k <= 3));
  }
  const RouteDeviation d = route_deviation(trace);
  EXPECT_TRUE(d.alert);
  EXPECT_DOUBLE_EQ(d.mean_m, (5.0 + 5.0 + 5.0 + 10.0) / 4.0);  // steps 2..5: from the first alert to the end
  EXPECT_DOUBLE_EQ(d.max_m, 10.0);
  EXPECT_DOUBLE_EQ(d.mean_vertical_m, (4.0 + 4.0 + 4.0 + 8.0) / 4.0);
  for (auto& s : trace.equipped) s.logic.alert = false;
  EXPECT_FALSE(route_deviation(trace).alert);
}

}  // namespace
}  // namespace cafarm
