// The ETA of `cafarm simulate --sweep` (sim/in_process.hpp): from the
// observed cost of each (condition, logic) and the jobs left of each, so a
// cheap group done early does not make the expensive rest look short.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <optional>
#include <set>
#include <vector>

#include "sim/in_process.hpp"
#include "sweep/sweep.hpp"

namespace cafarm {
namespace {

TEST(InProcessOrder, EveryGroupsFirstEncounterRunsFirstThenEveryOtherJobOnce) {
  const Sweep sweep = parse_sweep(
      "name = \"order\"\nlogics = [\"none\", \"CAS-30-500\"]\n[encounters]\ncount = 4\nseed = 1\n"
      "[[conditions]]\nname = \"a\"\n[[conditions]]\nname = \"b\"\nnoise_level = 1.0\n",
      "test");
  std::vector<std::uint64_t> order;
  for (std::uint64_t k = 0; k < sweep.job_count(); ++k) order.push_back(run_order(sweep, k));
  EXPECT_EQ(std::vector<std::uint64_t>(order.begin(), order.begin() + 4), (std::vector<std::uint64_t>{0, 4, 8, 12}));
  EXPECT_EQ(std::set<std::uint64_t>(order.begin(), order.end()).size(), sweep.job_count());
  EXPECT_EQ(*std::max_element(order.begin(), order.end()), sweep.job_count() - 1);
  const Sweep one = parse_sweep("name = \"one\"\nlogics = [\"none\"]\n[encounters]\ncount = 1\nseed = 1\n"
                                "[[conditions]]\nname = \"a\"\n",
                                "test");
  EXPECT_EQ(run_order(one, 0), 0u);
}

// Two groups of very different cost: the unequipped reference (no logic) and
// the planning logic, last in the sweep. A rate of jobs per second would
// read the cheap half as most of the work (3 to 46 times short before issue 27);
// the estimate is at least a third of the time that was left (the ratio of the
// costs is about 50).
TEST(InProcessEta, TwoGroupsOfVeryDifferentCostAreEstimatedByTheirOwnCost) {
  const Sweep sweep = parse_sweep(
      "name = \"eta\"\nlogics = [\"none\", \"CAS-30-500-TP\"]\n[encounters]\ncount = 24\nseed = 4\n"
      "[[conditions]]\nname = \"a\"\n",
      "test");
  using Clock = std::chrono::steady_clock;
  struct Sample {
    Clock::time_point at;
    std::uint64_t done;
    std::optional<double> eta_s;
  };
  std::vector<Sample> samples;
  InProcessOptions options;
  options.threads = 1;
  options.progress = [&](std::uint64_t done, std::uint64_t total, std::optional<double> eta_s) {
    if (done < total) samples.push_back({Clock::now(), done, eta_s});
  };
  const std::vector<JobOutcome> outcomes = run_sweep_in_process(sweep, options);
  const Clock::time_point end = Clock::now();
  double cheap_s = 0.0, dear_s = 0.0;
  for (std::uint64_t job = 0; job < outcomes.size(); ++job)
    (job < sweep.encounter_count ? cheap_s : dear_s) += outcomes[job].elapsed_s;
  ASSERT_GT(dear_s, 10.0 * cheap_s) << "the two groups must differ in cost for this test to mean anything";
  int judged = 0;
  for (const Sample& s : samples) {
    // Until three of the planning logic's jobs are measured: its first (run second) is one
    // sample, and the dearest (the planner's one-time set-up), so under load it alone may
    // make the estimate several times the rest's cost. A rate of jobs per second is still
    // 6 times short there (the 24 cheap and 3 dear jobs done against 21 dear ones left).
    if (s.done < sweep.encounter_count + 3) continue;
    // The last jobs: too few to judge (one planning encounter costs from under a millisecond to
    // tens of them, so the mean of the group says little of the last few).
    if (s.done + 8 > sweep.job_count()) continue;
    ASSERT_TRUE(s.eta_s.has_value()) << s.done;
    const double left_s = std::chrono::duration<double>(end - s.at).count();
    EXPECT_GT(*s.eta_s, left_s / 3.0) << "at " << s.done << " jobs done: ETA " << *s.eta_s << " s, left " << left_s << " s";
    // Above it the bound is wider: the last six of these planning encounters have no alert and
    // cost a fraction of the mean of those before them, so a mean-cost estimate overshoots
    // near the end (up to 4 times, seen with both cores loaded), as it should.
    EXPECT_LT(*s.eta_s, left_s * 10.0) << "at " << s.done << " jobs done: ETA " << *s.eta_s << " s, left " << left_s << " s";
    ++judged;
  }
  EXPECT_GT(judged, 0) << samples.size() << " progress calls";
}

}  // namespace
}  // namespace cafarm
