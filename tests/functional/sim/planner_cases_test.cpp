// Functional test of the §5.5.1 case collection: planner inputs at the first
// alert of the baseline's NMAC encounters.
#include <gtest/gtest.h>

#include "pinned_digests.hpp"
#include "sim/encounter_run.hpp"
#include "sim/planner_cases.hpp"

namespace cafarm {
namespace {

constexpr const char* kSweep =
    "name = \"t\"\nlogics = [\"CAS-30-500\"]\n[encounters]\ncount = 190\nseed = 1\n"
    "[[conditions]]\nname = \"non-cooperative-1\"\nfield_of_regard = true\nnoise_level = 1.0\n";

TEST(PlannerCases, OneCasePerAlertedNmacTakenAtTheFirstAlert) {
  const Sweep sweep = parse_sweep(kSweep, "test");
  const auto outcomes = run_sweep_in_process(sweep, InProcessOptions{});
  std::size_t expected = 0;
  for (const auto& o : outcomes) expected += o.result.alert && o.result.nmac;
  ASSERT_GT(expected, 0u) << "the sample needs at least one alerted NMAC";
  const auto cases = first_alert_cases(sweep, outcomes);
  ASSERT_EQ(cases.size(), expected);
  for (const auto& c : cases) {
    const JobResult& r = outcomes[static_cast<std::size_t>(c.id)].result;
    EXPECT_TRUE(r.alert && r.nmac) << "job " << c.id;
    // The host position of the case is the host's at the first alert.
    JobTrace trace;
    run_job(sweep.job(static_cast<std::uint64_t>(c.id)), &trace);
    std::size_t first = 0;
    while (!trace.equipped[first].logic.alert) ++first;
    EXPECT_DOUBLE_EQ(trace.equipped[first].time_s, r.first_alert_s);
    EXPECT_TRUE(c.inputs.host.position_m.isApprox(trace.equipped[first].host.position_m)) << "job " << c.id;
    EXPECT_TRUE(planner::initially_feasible(c.inputs, planner::PlannerParams{})) << "job " << c.id;
  }
}

// The same cases, byte for byte, as the ones pinned (tests/pinned_digests.hpp: a change of the
// simulation, the collection or the JSON moves it; the update procedure is there).
TEST(PinnedSweepDigest, PlannerCasesOf190Encounters) {
  const Sweep sweep = parse_sweep(kSweep, "test");
  const std::string now =
      pinned::sha256_of(planner::case_set_to_json(first_alert_cases(sweep, run_sweep_in_process(sweep, {}))));
  EXPECT_EQ(now, pinned::kPlannerCases190.sha256) << pinned::kPlannerCases190.name << ": now: " << now;
}

}  // namespace
}  // namespace cafarm
